// The checkpoint of the local PCA fit (docs/file-formats.md, "Compression checkpoints"),
// private to the compress module: the identity digest of a fit's data and options, and the
// file written after every iteration and read back to resume.
#pragma once

#include "local_pca_schedule.h"
#include "slf/compress/local_pca.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

namespace slf::local_pca {

// A digest of everything the fit's result depends on: the values of every row (in the fit's
// columns), the rows, the columns and the options. Blocks (kFitChunkRows rows, also ended at
// every shard's end) are digested in parallel, each process its rows of the fit, and combined in
// block order: the digest depends on neither the thread nor the process count. Collective.
std::uint64_t fit_identity(const FitData& d, const FitOptions& o);

struct FitCheckpoint {
    std::uint64_t identity = 0;
    std::uint32_t stage = 0;      // the stage to continue; == stage count: the fit is finished
    std::uint32_t iteration = 0;  // iterations of that stage already done
    LocalPcaModel model;
    // Within a stage that reassigns among candidates (Stage::among, iteration > 0), or at the
    // start of the last stage that reassigns among its candidates (Stage::among_carried): that
    // stage's first model, from which the candidates follow (in that stage's dimensions).
    std::optional<LocalPcaModel> stage_model;
    std::vector<IterationReport> reports;  // every finished iteration, all stages, in order
};

// Writes `c` to `path` atomically (temp file + rename).
void write_fit_checkpoint(const std::filesystem::path& path, const FitCheckpoint& c);

// The checkpoint at `path` if it is intact and for this identity and shape; otherwise nothing
// (a message says why when a file was there). stage_dims[s]: the dimensions of the model with
// which stage s continues (s = stage count: the finished fit's). A stage's iteration limit is never
// reached in a checkpoint: the writer moves to the next stage at it.
std::optional<FitCheckpoint> read_fit_checkpoint(const std::filesystem::path& path, std::uint64_t identity, int clusters, int components,
                                                 const std::vector<Stage>& stages, const std::vector<std::size_t>& stage_dims);

}  // namespace slf::local_pca
