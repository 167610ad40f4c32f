// k-means++ seeding of the local PCA fit, private to the compress module.
//
// D. Arthur and S. Vassilvitskii, 2007, "k-means++: The Advantages of Careful Seeding", SODA.
#pragma once

#include "slf/compress/local_pca.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace slf::local_pca {

// k-means++ seeds (kmeans_pp_seeds) with their values: rows (indices into d.rows) and their
// values, restricted to the columns (clusters x dims floats). shard_rows as fetch_rows's (0:
// d holds every row on every process; otherwise collective).
struct SeedRows {
    std::vector<std::uint32_t> rows;
    std::vector<float> values;
};
SeedRows kmeans_pp(const FitData& d, int clusters, std::size_t sample_rows, std::uint64_t seed, std::size_t shard_rows);

}  // namespace slf::local_pca
