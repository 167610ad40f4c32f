// The compression schedule of a material swap (`slf swap`, bench/swap.cpp): the new material's
// outgoing SLF is compressed either from the previous material's clustering (a warm start) or,
// without one, seeded and iterated on a subsample and finished with a few iterations on all
// texels -- cheaper than the `slf compress` schedule at a fit error a few percent above it
// (bench_swap reports both).
#pragma once

#include "slf/compress/compressor.h"

#include <cstddef>

namespace slf {

// Iterations after a warm start: the previous material's clusters are close to the new optimum;
// most of the remaining gain comes in the first few iterations.
inline constexpr int kSwapWarmIterations = 3;
// Rows of the subsample the clustering is seeded and iterated on without a warm start, and the
// iterations on all texels after it (bench_swap at 1024^2: 2 end 2.9 % above a cold full fit's
// error, 1.2 s sooner than 3, which end 2.6 % above).
inline constexpr std::size_t kSwapSubsampleRows = 65536;
inline constexpr int kSwapFinalIterations = 2;

// Sets `o` (o.fit: clusters, components and max_iterations already chosen) to the swap schedule
// without a warm start: up to o.fit.max_iterations on the subsample, then at most
// kSwapFinalIterations on all texels, at most warm_iterations in all.
void use_swap_schedule(CompressOptions& o, int warm_iterations = kSwapWarmIterations);

// Sets `o` to continue from a previous material's level-0 clustering (`cluster`, one index per
// atlas texel of the same atlas and cluster count): at most warm_iterations iterations.
void use_swap_warm_start(CompressOptions& o, std::vector<std::uint32_t> cluster, int warm_iterations = kSwapWarmIterations);

}  // namespace slf
