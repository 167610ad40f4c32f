// Block-coherent cluster assignment (slf/compress/block_clusters.h).
#include "slf/compress/block_clusters.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"

#include <algorithm>
#include <numeric>

namespace slf {

namespace {

// Weights of row x (dims values, gathered) on cluster c into w, and the error
// ||x - mu||^2 - ||w||^2 (the basis is orthonormal), from the float residual in double.
double project(const LocalPcaModel& m, const float* x, int c, float* resid, float* w) {
    const std::size_t D = static_cast<std::size_t>(m.dims);
    const float* mu = m.mean_of(c);
    double e = 0;
    for (std::size_t j = 0; j < D; ++j) resid[j] = x[j] - mu[j];
    for (int k = 0; k < m.components; ++k) {
        const float* b = m.basis_of(c, k);
        float s = 0;
        for (std::size_t j = 0; j < D; ++j) s += b[j] * resid[j];
        w[k] = s;
    }
    // The exact residual energy of the reconstruction with these weights.
    for (std::size_t j = 0; j < D; ++j) {
        float r = resid[j];
        for (int k = 0; k < m.components; ++k) r -= w[k] * m.basis_of(c, k)[j];
        e += static_cast<double>(r) * r;
    }
    return e;
}

}  // namespace

void assign_blocks(const FitData& data, const LocalPcaModel& model, int width, int block, Assignment& a) {
    SLF_CHECK(block >= 1 && width >= 1, "cluster blocks of {} texels on a level {} wide", block, width);
    SLF_CHECK(data.holds_all(), "assign_blocks: the rows of every process are needed");
    const std::size_t n = data.rows.size(), K = static_cast<std::size_t>(model.components), D = data.dims();
    SLF_CHECK(a.cluster.size() == n && a.weights.size() == n * K && static_cast<std::size_t>(model.dims) == D,
              "assign_blocks: an assignment of {} rows for {}", a.cluster.size(), n);
    if (block == 1 || n == 0) return;
    a.error.resize(n);
    const std::size_t bw = (static_cast<std::size_t>(width) + block - 1) / block;
    // Rows by block (counting sort: rows ascend, so each block's rows stay ascending).
    std::vector<std::size_t> key(n);
    std::size_t blocks = 0;
    for (std::size_t r = 0; r < n; ++r) {
        const std::uint64_t t = data.rows[r];
        const std::size_t x = static_cast<std::size_t>(t % static_cast<std::uint64_t>(width)),
                          y = static_cast<std::size_t>(t / static_cast<std::uint64_t>(width));
        key[r] = (y / block) * bw + x / block;
        blocks = std::max(blocks, key[r] + 1);
    }
    std::vector<std::size_t> start(blocks + 1, 0), order(n);
    for (std::size_t r = 0; r < n; ++r) ++start[key[r] + 1];
    std::partial_sum(start.begin(), start.end(), start.begin());
    {
        std::vector<std::size_t> at(start.begin(), start.end() - 1);
        for (std::size_t r = 0; r < n; ++r) order[at[key[r]]++] = r;
    }
    parallel_for(blocks, 64, [&](std::size_t b0, std::size_t b1) {
        const std::size_t cap = static_cast<std::size_t>(block) * block;
        std::vector<float> x(cap * D), resid(D), w(K), best_w(cap * K);
        std::vector<double> best_e(cap);
        std::vector<std::uint32_t> cand;
        for (std::size_t b = b0; b < b1; ++b) {
            const std::size_t s = start[b], m = start[b + 1] - s;
            if (m == 0) continue;
            cand.clear();
            for (std::size_t i = 0; i < m; ++i) cand.push_back(a.cluster[order[s + i]]);
            std::sort(cand.begin(), cand.end());
            cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
            if (cand.size() == 1) continue;  // already coherent
            for (std::size_t i = 0; i < m; ++i) {
                const std::size_t r = order[s + i];
                const float* src = data.data + static_cast<std::size_t>(data.rows[r] - data.base) * data.stride;
                for (std::size_t j = 0; j < D; ++j) x[i * D + j] = src[data.columns[j]];
            }
            double least = 0;
            std::uint32_t chosen = cand.front();
            for (std::size_t ci = 0; ci < cand.size(); ++ci) {
                double total = 0;
                for (std::size_t i = 0; i < m; ++i)
                    total += project(model, x.data() + i * D, static_cast<int>(cand[ci]), resid.data(), w.data());
                if (ci == 0 || total < least) least = total, chosen = cand[ci];  // ties: the lower index (sorted)
            }
            for (std::size_t i = 0; i < m; ++i) {
                const std::size_t r = order[s + i];
                if (a.cluster[r] == chosen) continue;
                a.error[r] = project(model, x.data() + i * D, static_cast<int>(chosen), resid.data(), w.data());
                a.cluster[r] = chosen;
                std::copy(w.begin(), w.end(), a.weights.begin() + static_cast<std::ptrdiff_t>(r * K));
            }
        }
    });
    a.total_error = 0;
    for (double e : a.error) a.total_error += e;
}

std::vector<std::uint32_t> block_cluster_map(const std::vector<std::uint32_t>& cluster, int w, int h, int block, bool* coherent) {
    SLF_CHECK(block >= 1 && cluster.size() == static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
    const int bw = (w + block - 1) / block, bh = (h + block - 1) / block;
    std::vector<std::uint32_t> out(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh), 0);
    if (coherent) *coherent = true;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t t = static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
            const std::size_t b = static_cast<std::size_t>(y / block) * static_cast<std::size_t>(bw) +
                                  static_cast<std::size_t>(x / block);
            if (x % block == 0 && y % block == 0) out[b] = cluster[t];
            else if (coherent && cluster[t] != out[b]) *coherent = false;
        }
    return out;
}

}  // namespace slf
