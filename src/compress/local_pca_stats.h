// The statistics of the local PCA fit (references in slf/compress/local_pca.h), private to the
// compress module: sums in a fixed order over the processes (ordered_total), a stage's energy
// and value bounds (stage_moments), and the model fitted to a clustering from per-cluster
// counts, sums and scatter matrices in fixed point (fit_local).
//
// The statistics are accumulated in fixed point (int64, at scales that the stage's value bounds
// give) so that their sum is exact: every process adds its rows' contributions in any order,
// the sums over processes are exact integer sums (dist::sum_in_place), and the result is the
// same bits for any process and thread count. The float products that enter the scatter are
// SSYRKs of batches of rows of one cluster within one shard (FitOptions::shard_rows), so their
// rounding does not depend on the process count either. The eigen-solves are split over the
// processes by cluster.
#pragma once

#include "slf/compress/local_pca.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace slf::local_pca {

// The left-to-right sum, from 0, of every process's values concatenated in rank order.
double ordered_total(std::span<const double> mine);

// Energy sum ||x||^2 (in blocks of kAssignBlockRows rows, added in block order over all
// processes) and the largest |x_j| of a stage's rows, from each process's rows `mine`.
struct StageMoments {
    double energy = 0;
    double bound = 0;
    std::vector<float> row_bound;  // per row of `mine`: its largest |x_j|
};

StageMoments stage_moments(const FitData& mine);

// The model fitted to the clustering `cluster` of this process's rows `mine` (the stage's rows
// [first, first + mine.rows.size()), first a multiple of shard_rows), from the fixed-point
// statistics of every process's rows. `stage_rows` and `moments` (the largest |x_j| of the
// stage and of each of this process's rows) size the fixed-point scales. Clusters without rows
// keep the mean and basis of `previous` (if given) or get a zero mean and unit basis. The
// clusters' scatter matrices are held in groups of at most scatter_bytes (the result does not
// depend on it). `counts` (if given): the rows per cluster over all processes. Collective.
LocalPcaModel fit_local(const FitData& mine, std::size_t first, std::size_t shard_rows, std::size_t stage_rows,
                        const StageMoments& moments, const std::vector<std::uint32_t>& cluster, int clusters, int components,
                        const LocalPcaModel* previous, std::size_t scatter_bytes, std::vector<std::uint64_t>* counts = nullptr);

}  // namespace slf::local_pca
