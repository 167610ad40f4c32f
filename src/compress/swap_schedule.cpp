#include "slf/compress/swap_schedule.h"

#include <algorithm>
#include <utility>

namespace slf {

void use_swap_schedule(CompressOptions& o, int warm_iterations) {
    o.fit.warm_start_rows = kSwapSubsampleRows;
    o.fit.warm_start_max_iterations = o.fit.max_iterations;
    o.fit.final_max_iterations = std::min(o.fit.max_iterations, kSwapFinalIterations);
    o.fit.reduced_max_iterations = 0;
    o.fit.max_iterations = std::min(o.fit.max_iterations, warm_iterations);
}

void use_swap_warm_start(CompressOptions& o, std::vector<std::uint32_t> cluster, int warm_iterations) {
    o.initial_cluster = std::move(cluster);
    o.fit.max_iterations = std::min(o.fit.max_iterations, warm_iterations);
}

}  // namespace slf
