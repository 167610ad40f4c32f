// k-means++ seeding (kmeans_seeding.h): a deterministic subsample of the rows, then seeds drawn
// with probability proportional to the squared distance to the nearest seed so far.
#include "kmeans_seeding.h"

#include "local_pca_distributed.h"
#include "local_pca_kernels.h"
#include "slf/core/error.h"
#include "slf/core/hash.h"
#include "slf/core/parallel.h"

#include <algorithm>
#include <limits>
#include <numeric>

namespace slf {

namespace local_pca {

SeedRows kmeans_pp(const FitData& d, int clusters, std::size_t sample_rows, std::uint64_t seed, std::size_t shard_rows) {
    const std::size_t n = d.rows.size(), dims = d.dims(), C = static_cast<std::size_t>(clusters);
    SLF_CHECK(clusters >= 1 && C <= n);
    SplitMix64 rng{seed};
    std::size_t m = std::clamp(sample_rows, C, n);
    std::vector<std::uint32_t> sample(n);
    std::iota(sample.begin(), sample.end(), 0u);
    if (m < n) {
        for (std::size_t i = 0; i < m; ++i) std::swap(sample[i], sample[i + rng.below(n - i)]);
        sample.resize(m);
        std::sort(sample.begin(), sample.end());
    }
    const std::vector<float> s = fetch_rows(d, sample, shard_rows);
    std::vector<double> dist(m, std::numeric_limits<double>::infinity());
    std::vector<unsigned char> chosen(m, 0);
    SeedRows seeds;
    seeds.rows.reserve(C);
    seeds.values.reserve(C * dims);
    auto add_seed = [&](std::size_t i) {
        chosen[i] = 1;
        seeds.rows.push_back(sample[i]);
        const float* c = s.data() + i * dims;
        seeds.values.insert(seeds.values.end(), c, c + dims);
        const std::size_t blocks = (m + kSeedBlockRows - 1) / kSeedBlockRows;
        parallel_for(blocks, 1, [&](std::size_t b0, std::size_t b1) {
            for (std::size_t r = b0 * kSeedBlockRows; r < std::min(m, b1 * kSeedBlockRows); ++r) {
                const float* x = s.data() + r * dims;
                double acc = 0;
                for (std::size_t j = 0; j < dims; ++j) {
                    double t = double(x[j]) - c[j];
                    acc += t * t;
                }
                dist[r] = std::min(dist[r], acc);
            }
        });
    };
    add_seed(rng.below(m));
    while (seeds.rows.size() < C) {
        double total = 0;
        for (std::size_t i = 0; i < m; ++i)
            if (!chosen[i]) total += dist[i];
        std::size_t pick = m;
        if (total > 0) {
            double target = rng.uniform() * total, acc = 0;
            for (std::size_t i = 0; i < m; ++i) {
                if (chosen[i] || dist[i] <= 0) continue;
                acc += dist[i];
                pick = i;
                if (acc > target) break;
            }
        }
        if (pick == m)  // every remaining row duplicates a seed: take the first unchosen one
            for (std::size_t i = 0; i < m && pick == m; ++i)
                if (!chosen[i]) pick = i;
        add_seed(pick);
    }
    return seeds;
}

}  // namespace local_pca

std::vector<std::uint32_t> kmeans_pp_seeds(const FitData& d, int clusters, std::size_t sample_rows, std::uint64_t seed) {
    return local_pca::kmeans_pp(d, clusters, sample_rows, seed, 0).rows;  // data holding every row
}

}  // namespace slf
