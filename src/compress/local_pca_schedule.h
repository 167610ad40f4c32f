// The coarse-to-fine schedule of the local PCA fit (FitOptions; references in
// slf/compress/local_pca.h), private to the compress module: its stages and the rows a
// subsample stage holds. fit_local_pca (local_pca_schedule.cpp) runs them: warm-start stages on
// nested random subsamples (in the reduced span of warm_start_reduction.h), a stage on all rows
// in that span, then the last stage on all rows in all dimensions; it writes a checkpoint after
// every iteration (fit_checkpoint.h) and resumes from one.
#pragma once

#include "slf/compress/local_pca.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <numeric>
#include <vector>

namespace slf::local_pca {

// One stage: the rows it fits (indices into the full FitData's rows; empty with `all`) and its
// iteration limit.
struct Stage {
    std::vector<std::uint32_t> pick;
    bool all = false;
    bool reduced = false;  // fits in the reduced warm start's span
    bool among = false;    // reassigns among each row's candidates (FitOptions::candidates)
    // The last stage, of no iterations, after a stage among candidates: its one reassignment, in
    // all dimensions, is among that stage's candidates too.
    bool among_carried = false;
    int max_iterations = 0;
};

// Rows of a subsample stage, contiguous (rows x dims floats), on every process: the rows picked,
// restricted to the columns (picked_data; fetched from the processes that hold them when the
// data is sharded), or in the reduced coordinates (reduced_rows). The stage's iterations then
// read them in order instead of gathering scattered rows of the whole SLF; copied, the values and
// their order are those of the rows picked, so every sum, and the fit, is the same as over the
// rows in place.
struct StageData {
    std::vector<float> values;
    FitData fit;  // over `values`: columns 0..dims-1, rows 0..n-1
    // Sizes `values` for n rows of `dims` floats and points `fit` at them.
    void resize(std::size_t n, std::size_t dims) {
        values.resize(n * dims);
        fit.data = values.data();
        fit.stride = dims;
        fit.columns.resize(dims);
        std::iota(fit.columns.begin(), fit.columns.end(), 0u);
        fit.rows.resize(n);
        std::iota(fit.rows.begin(), fit.rows.end(), 0u);
    }
};

// The rows `pick` (ascending indices into d.rows) of d; shard_rows as fetch_rows's.
std::unique_ptr<StageData> picked_data(const FitData& d, const std::vector<std::uint32_t>& pick, std::size_t shard_rows);

}  // namespace slf::local_pca
