// The inner loops of local PCA (references in slf/compress/local_pca.h), private to the compress
// module: row gathers (gather_row, prefetch_row), the per-row kernels of the reassignment
// (cluster_errors, first_least, least_among, residual_energy: compiled twice on x86-64, AVX2+FMA
// and the baseline ISA, chosen at load time), the candidate list (least_clusters) and the top
// eigenvectors of a cluster's scatter by LAPACK's SSYEVR (top_eigenvectors).
//
// E. Anderson et al., 1999, "LAPACK Users' Guide" (SSYEVR: the MRRR eigen-solver).
#pragma once

#include "slf/compress/local_pca.h"
#include "slf/core/prefetch.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace slf::local_pca {

// Rows per block in seeding distance updates (and in the parallel gathers of rows).
inline constexpr std::size_t kSeedBlockRows = 1024;

// Copies row r (restricted to the columns) into out, minus `offset` (may be null).
inline void gather_row(const FitData& d, std::size_t r, const float* offset, float* out) {
    const float* src = d.data + static_cast<std::size_t>(d.rows[r] - d.base) * d.stride;
    const std::size_t n = d.columns.size();
    if (offset)
        for (std::size_t j = 0; j < n; ++j) out[j] = src[d.columns[j]] - offset[j];
    else
        for (std::size_t j = 0; j < n; ++j) out[j] = src[d.columns[j]];
}

// Asks for row r's span of columns ahead of its use: the fit visits rows in cluster order, a
// random walk over the data whose loads would otherwise each wait on memory.
[[gnu::always_inline]] inline void prefetch_row(const FitData& d, std::size_t r) {
    if (d.columns.empty()) return;
    const float* src = d.data + static_cast<std::size_t>(d.rows[r] - d.base) * d.stride;
    prefetch_span(src + d.columns.front(), (std::size_t{d.columns.back()} - d.columns.front() + 1) * sizeof(float));
}
// Rows ahead that prefetch_row asks for (a row is about 10 cache lines).
inline constexpr std::size_t kPrefetchRows = 6;

// The top `k` eigenvectors (descending eigenvalues) of the symmetric dims x dims matrix `a`
// (column-major, overwritten) into `vectors` (dims x k, column-major). Only the wanted
// eigenvectors are computed: after the tridiagonal reduction, MRRR costs O(dims k) per vector,
// where a full eigendecomposition accumulates all dims vectors. False when LAPACK fails.
bool top_eigenvectors(std::vector<float>& a, int dims, int k, std::vector<float>& vectors);

// e[c] = mean_norm[c] - 2 q[c] - sum_k (q[(k+1) C + c] - bm[k C + c])^2 for c < C.
void cluster_errors(const float* __restrict q, const float* __restrict mean_norm, const float* __restrict bm, std::size_t C,
                    std::size_t K, float* __restrict e);

// ||x - mu - sum_k w_k b_k||^2 with the K basis vectors contiguous from `basis` (dims each);
// the residual is formed in float, its energy summed in double.
double residual_energy(const float* __restrict x, const float* __restrict mu, const float* __restrict basis, const float* __restrict w,
                       std::size_t dims, std::size_t K, float* __restrict resid);

// The first c < C of least e[c] (as the loop "if (e[c] < e[best]) best = c" finds it).
std::size_t first_least(const float* __restrict e, std::size_t C);

// Among the clusters cand[0..count) (each `vectors` = K + 1 rows of `padded` floats, a multiple
// of 8, in `packed`: the centred mean, then the basis), the one of least error for the centred
// row x (padded alike), as cluster_errors computes it from the products x . m (basis_dot_mean
// [k C + c], CentredModel's): ties go to the lower cluster index. Its K + 1 products go to best_q;
// q is scratch of K + 1 floats.
std::uint32_t least_among(const float* __restrict x, const float* __restrict packed, const std::uint32_t* __restrict cand,
                          std::size_t count, std::size_t vectors, std::size_t padded, const float* __restrict mean_norm,
                          const float* __restrict basis_dot_mean, std::size_t C, float* __restrict q, float* __restrict best_q);

// The `count` clusters of least e (ties: the lower index), least first, into `top`; slots that
// no finite error fills (e holds NaNs) repeat `best`.
// `value` is scratch of `count` floats.
inline void least_clusters(const float* e, std::size_t C, std::size_t count, std::uint32_t best, std::uint32_t* top, float* value) {
    std::size_t filled = 0;
    for (std::size_t c = 0; c < C; ++c) {
        const float v = e[c];
        if (!(filled < count || v < value[count - 1])) continue;
        std::size_t i = filled < count ? filled++ : count - 1;
        for (; i > 0 && v < value[i - 1]; --i) value[i] = value[i - 1], top[i] = top[i - 1];
        value[i] = v, top[i] = static_cast<std::uint32_t>(c);
    }
    if (filled == 0 || top[0] != best) top[0] = best, filled = std::max<std::size_t>(filled, 1);
    for (std::size_t i = filled; i < count; ++i) top[i] = best;
}

}  // namespace slf::local_pca
