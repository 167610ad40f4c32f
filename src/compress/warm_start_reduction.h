// The reduced warm start of the local PCA fit (FitOptions::warm_start_residual), private to the
// compress module: the subsample stages fit in the span of the top eigenvectors of the first
// subsample's second moment (uncentred), and their model is lifted back to all dimensions.
//
// Every process computes the same span from the same rows (the subsample is known to all), in
// fixed blocks added in a fixed order: the result depends on neither the thread nor the
// process count.
#pragma once

#include "local_pca_schedule.h"
#include "slf/compress/local_pca.h"

#include <cstddef>
#include <memory>
#include <vector>

namespace slf::local_pca {

struct Reduction {
    int dims = 0;              // d: dimensions kept (0: no reduction)
    std::vector<float> basis;  // d x D, row-major: row j the j-th eigenvector (unit, descending)
};

// The span of the top eigenvectors of sum_r x_r x_r^T over `view`'s rows with a relative RMS
// residual of at most `residual`, at least `min_dims` of them; none when that keeps more than
// 3/4 of the dimensions.
Reduction warm_start_reduction(const FitData& view, double residual, int min_dims);

// Every row of `view` in the reduced coordinates (y = G x, G = red.basis), contiguous
// (rows x d floats, in view's row order): fixed blocks of kAssignBlockRows rows, one SGEMM each.
std::unique_ptr<StageData> reduced_rows(const FitData& view, const Reduction& red);

// A model of the reduced coordinates as the same model in all D dimensions: mean G^T mu and
// bases G^T b (still orthonormal: G's rows are).
LocalPcaModel lifted(const LocalPcaModel& m, const Reduction& red, std::size_t D);

}  // namespace slf::local_pca
