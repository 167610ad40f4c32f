// Block-coherent cluster assignment (issue 29): one cluster per B x B texel block of a level, so
// that a BC4/BC5 block never mixes the weights of unrelated clusters and the cluster index costs
// one entry per block instead of one per texel. Each block takes, among the clusters its valid
// texels would choose on their own (their least-error clusters), the one of least total
// reconstruction error over those texels; every texel's weights are then its projection on that
// cluster's basis, B_c^T (x - mu_c), and its error ||x - mu_c - B_c w||^2.
#pragma once

#include "slf/compress/local_pca.h"

#include <cstdint>
#include <vector>

namespace slf {

inline constexpr int kClusterBlockSide = 4;  // the RGTC block side (slf/compress/rgtc.h)

// `a` holds the per-row assignment of `data`'s rows (texel indices of a `width`-wide level,
// ascending; FitData::holds_all), e.g. assign_rows'; replaced by the block-coherent one
// (cluster, weights, error, total_error summed in row order). `block`: the block side (>= 1;
// 1 leaves `a` unchanged). Deterministic for any thread count.
void assign_blocks(const FitData& data, const LocalPcaModel& model, int width, int block, Assignment& a);

// The cluster of each block of a w x h level of per-texel clusters, row-major
// (ceil(w / block) x ceil(h / block)): the cluster of the block's first texel. With
// `coherent`, false is returned when a block's texels disagree.
std::vector<std::uint32_t> block_cluster_map(const std::vector<std::uint32_t>& cluster, int w, int h, int block,
                                             bool* coherent = nullptr);

}  // namespace slf
