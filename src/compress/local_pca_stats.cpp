// The statistics of the local PCA fit (local_pca_stats.h).
#include "local_pca_stats.h"

#include "local_pca_kernels.h"
#include "slf/core/blas.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/dist/dist.h"

#include <Eigen/Eigenvalues>
#include <cblas.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace slf::local_pca {

double ordered_total(std::span<const double> mine) {
    const std::vector<double> all = dist::world().distributed() ? dist::allgather<double>(mine)
                                                                : std::vector<double>(mine.begin(), mine.end());
    double total = 0;
    for (double v : all) total += v;
    return total;
}

StageMoments stage_moments(const FitData& mine) {
    const std::size_t n = mine.rows.size(), dims = mine.dims();
    const std::size_t blocks = (n + kAssignBlockRows - 1) / kAssignBlockRows;
    std::vector<double> energies(blocks, 0.0), bounds(blocks, 0.0);
    StageMoments out;
    out.row_bound.resize(n);
    parallel_for(blocks, 1, [&](std::size_t b0, std::size_t b1) {
        std::vector<float> row(dims);
        for (std::size_t b = b0; b < b1; ++b) {
            double e = 0;
            float m = 0;
            for (std::size_t r = b * kAssignBlockRows; r < std::min(n, (b + 1) * kAssignBlockRows); ++r) {
                gather_row(mine, r, nullptr, row.data());
                float rm = 0;
                for (std::size_t j = 0; j < dims; ++j) {
                    e += double(row[j]) * row[j];
                    rm = std::max(rm, std::abs(row[j]));
                }
                out.row_bound[r] = rm;
                m = std::max(m, rm);
            }
            energies[b] = e;
            bounds[b] = m;
        }
    });
    out.energy = ordered_total(energies);
    double m = 0;
    for (double b : bounds) m = std::max(m, b);
    out.bound = dist::max(m);
    return out;
}

namespace {

// 2^e with which the values of a fixed-point sum whose terms total at most `bound` in
// magnitude are counted: the sum then stays below 2^61 (int64 with room for rounding).
int fixed_point_exponent(double bound) { return bound > 0 && std::isfinite(bound) ? std::ilogb(bound) + 1 - 61 : 0; }

// v / 2^e (scale = 2^-e, so the product is exact) rounded half away from zero, as an int64 in
// two's complement (the sums wrap modulo 2^64 like the int64 sums they stand for).
inline std::uint64_t to_fixed(double v, double scale) {
    const double x = v * scale;
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(x >= 0 ? x + 0.5 : x - 0.5));
}
// The int64 q as a double times `scale` (= 2^e).
inline double from_fixed(std::uint64_t q, double scale) { return static_cast<double>(static_cast<std::int64_t>(q)) * scale; }

// Most rows per SSYRK batch of the cluster fit (consecutive rows of one cluster within one shard;
// a shard's batches add up in double before entering the fixed-point scatter).
constexpr std::size_t kSyrkRows = 512;

// A stage's rows (this process's, [first, first + n)) grouped by cluster, ascending within a
// cluster (counting sort): cluster c's rows are order[start[c]] to order[start[c + 1] - 1].
struct ClusterRows {
    std::vector<std::size_t> start;
    std::vector<std::uint32_t> order;
    std::size_t first = 0, shard_rows = 0;

    // The batches: consecutive rows of one cluster within one shard, at most kSyrkRows. Each
    // batch's float and double partials depend only on its rows, so on no process count; they
    // enter the sums in fixed point. The end of the batch of cluster c from order[o] on.
    std::size_t batch_end(std::size_t c, std::size_t o) const {
        const std::size_t shard = (first + order[o]) / shard_rows, last = std::min(start[c + 1], o + kSyrkRows);
        std::size_t e = o + 1;
        while (e < last && (first + order[e]) / shard_rows == shard) ++e;
        return e;
    }
};

ClusterRows rows_by_cluster(const std::vector<std::uint32_t>& cluster, std::size_t C, std::size_t first, std::size_t shard_rows) {
    const std::size_t n = cluster.size();
    ClusterRows out;
    out.first = first, out.shard_rows = shard_rows;
    std::vector<std::size_t>& start = out.start;
    start.assign(C + 1, 0);
    for (auto c : cluster) {
        SLF_CHECK(c < C);
        ++start[c + 1];
    }
    for (std::size_t c = 0; c < C; ++c) start[c + 1] += start[c];
    std::vector<std::uint32_t>& order = out.order;
    order.resize(n);
    {
        std::vector<std::size_t> fill(start.begin(), start.end() - 1);
        for (std::size_t r = 0; r < n; ++r) order[fill[cluster[r]]++] = static_cast<std::uint32_t>(r);
    }
    return out;
}

// Counts, sums and largest |x_j| per cluster over all processes: cluster c's count at
// sums[c * width], its fixed-point sums (at 2^exponent) after it.
struct FirstMoments {
    int exponent = 0;
    std::size_t width = 0;  // 1 + dims
    std::vector<std::uint64_t> sums;
    std::vector<double> cluster_bound;
};

// A batch's sum counts as round(sum / 2^es): with every |x_j| <= bound, a sum over all the
// stage's rows stays below 2^61. Collective.
FirstMoments first_moments_of(const FitData& mine, const ClusterRows& rows, std::size_t stage_rows, const StageMoments& moments,
                              std::size_t C) {
    const std::size_t dims = mine.dims();
    const std::vector<std::size_t>& start = rows.start;
    const std::vector<std::uint32_t>& order = rows.order;
    FirstMoments out;
    const int es = out.exponent = fixed_point_exponent(double(stage_rows) * moments.bound);
    const double to_es = std::ldexp(1.0, -es);
    const std::size_t w1 = out.width = 1 + dims;
    std::vector<std::uint64_t>& first_moments = out.sums;
    first_moments.assign(C * w1, 0);
    std::vector<double>& cluster_bound = out.cluster_bound;
    cluster_bound.assign(C, 0.0);
    parallel_for(C, 1, [&](std::size_t c0, std::size_t c1) {
        std::vector<float> row(dims);
        std::vector<double> part(dims);
        for (std::size_t c = c0; c < c1; ++c) {
            std::uint64_t* m = first_moments.data() + c * w1;
            m[0] = start[c + 1] - start[c];
            float largest = 0;
            for (std::size_t o = start[c]; o < start[c + 1];) {
                const std::size_t e = rows.batch_end(c, o);
                std::fill(part.begin(), part.end(), 0.0);
                for (; o < e; ++o) {
                    if (o + kPrefetchRows < start[c1]) prefetch_row(mine, order[o + kPrefetchRows]);
                    gather_row(mine, order[o], nullptr, row.data());
                    for (std::size_t j = 0; j < dims; ++j) part[j] += row[j];
                    largest = std::max(largest, moments.row_bound[order[o]]);
                }
                for (std::size_t j = 0; j < dims; ++j) m[1 + j] += to_fixed(part[j], to_es);
            }
            cluster_bound[c] = largest;
        }
    });
    dist::sum_in_place(first_moments);
    dist::max_in_place(cluster_bound);
    return out;
}

// The model with the clusters' means (clusters without rows: `previous`'s, or zero) and zero bases.
LocalPcaModel model_of_means(const FirstMoments& fm, int clusters, int components, std::size_t dims, const LocalPcaModel* previous) {
    const std::size_t C = static_cast<std::size_t>(clusters), K = static_cast<std::size_t>(components);
    const std::size_t w1 = fm.width;
    const std::vector<std::uint64_t>& first_moments = fm.sums;
    const int es = fm.exponent;
    LocalPcaModel model;
    model.clusters = clusters;
    model.components = components;
    model.dims = static_cast<int>(dims);
    model.mean.assign(C * dims, 0.0f);
    model.basis.assign(C * K * dims, 0.0f);
    for (std::size_t c = 0; c < C; ++c) {
        const std::uint64_t count = first_moments[c * w1];
        float* mean = model.mean.data() + c * dims;
        for (std::size_t j = 0; j < dims; ++j)
            mean[j] = count > 0 ? static_cast<float>(from_fixed(first_moments[c * w1 + 1 + j], std::ldexp(1.0, es)) /
                                                     static_cast<double>(count))
                                : (previous ? previous->mean_of(static_cast<int>(c))[j] : 0.0f);
    }
    return model;
}

// The scatter of the clusters [g0, g0 + gn) about their means (model.mean) from this process's
// rows, into `scatter` (gn upper triangles of `packed` entries, packed row by row): a shard's
// sum of its batches' SSYRKs counts as round(p / 2^ec[c]).
void accumulate_scatter(const FitData& mine, const ClusterRows& rows, const LocalPcaModel& model, const std::vector<int>& ec,
                        std::size_t g0, std::size_t gn, std::size_t packed, std::vector<std::uint64_t>& scatter) {
    const std::size_t dims = mine.dims();
    const std::vector<std::size_t>& start = rows.start;
    const std::vector<std::uint32_t>& order = rows.order;
    const std::size_t first = rows.first, shard_rows = rows.shard_rows;
    std::fill(scatter.begin(), scatter.end(), 0);
    parallel_for(gn, 1, [&](std::size_t i0, std::size_t i1) {
        thread_local std::vector<float> y, prod;
        thread_local std::vector<double> part;
        y.resize(kSyrkRows * dims);
        prod.resize(dims * dims);
        part.resize(dims * dims);
        for (std::size_t c = g0 + i0; c < g0 + i1; ++c) {
            const float* mean = model.mean.data() + c * dims;
            std::uint64_t* q = scatter.data() + (c - g0) * packed;
            const double to_ec = std::ldexp(1.0, -ec[c]);
            // The batches of one shard add up in double (in batch order), and each shard's
            // sum enters the fixed-point scatter once.
            for (std::size_t o = start[c]; o < start[c + 1];) {
                const std::size_t shard = (first + order[o]) / shard_rows;
                std::fill(part.begin(), part.end(), 0.0);
                while (o < start[c + 1] && (first + order[o]) / shard_rows == shard) {
                    const std::size_t e = rows.batch_end(c, o);
                    std::size_t nb = 0;
                    for (; o < e; ++o, ++nb) {
                        if (o + kPrefetchRows < start[g0 + i1]) prefetch_row(mine, order[o + kPrefetchRows]);
                        gather_row(mine, order[o], nullptr, y.data() + nb * dims);
                        for (std::size_t j = 0; j < dims; ++j) y[nb * dims + j] -= mean[j];
                    }
                    cblas_ssyrk(CblasRowMajor, CblasUpper, CblasTrans, static_cast<int>(dims), static_cast<int>(nb), 1.0f, y.data(),
                                static_cast<int>(dims), 0.0f, prod.data(), static_cast<int>(dims));
                    for (std::size_t i = 0; i < dims; ++i)
                        for (std::size_t j = i; j < dims; ++j) part[i * dims + j] += prod[i * dims + j];
                }
                std::size_t k = 0;
                for (std::size_t i = 0; i < dims; ++i)
                    for (std::size_t j = i; j < dims; ++j) q[k++] += to_fixed(part[i * dims + j], to_ec);
            }
        }
    });
}

// The top-K eigenvectors of the clusters g0 + cr (this process's share of a group) from their
// summed scatter, into model.basis. Accumulated exactly, solved in float: the principal
// subspace is accurate to float round-off. Only the top K eigenvectors are computed (LAPACK
// SSYEVR); Eigen's full solver is the fallback should LAPACK fail. Clusters without rows keep
// `previous`'s basis (if given) or get the unit basis.
void solve_bases(const std::vector<std::uint64_t>& scatter, const FirstMoments& fm, const std::vector<int>& ec,
                 const LocalPcaModel* previous, std::size_t g0, dist::Range cr, std::size_t packed, LocalPcaModel& model) {
    const std::size_t dims = static_cast<std::size_t>(model.dims), K = static_cast<std::size_t>(model.components);
    const std::size_t w1 = fm.width;
    const std::vector<std::uint64_t>& first_moments = fm.sums;
    parallel_for(cr.size(), 1, [&](std::size_t i0, std::size_t i1) {
        thread_local std::vector<float> a, top;
        for (std::size_t c = g0 + cr.begin + i0; c < g0 + cr.begin + i1; ++c) {
            float* basis = model.basis.data() + c * K * dims;
            if (first_moments[c * w1] == 0) {
                for (std::size_t k = 0; k < K; ++k)
                    for (std::size_t j = 0; j < dims; ++j)
                        basis[k * dims + j] = previous ? previous->basis_of(static_cast<int>(c), static_cast<int>(k))[j]
                                                       : (j == k ? 1.0f : 0.0f);
                continue;
            }
            const std::uint64_t* q = scatter.data() + (c - g0) * packed;
            const double from_ec = std::ldexp(1.0, ec[c]);
            auto fill = [&] {
                a.resize(dims * dims);
                std::size_t k = 0;
                for (std::size_t i = 0; i < dims; ++i)
                    for (std::size_t j = i; j < dims; ++j)
                        a[i * dims + j] = a[j * dims + i] = static_cast<float>(from_fixed(q[k++], from_ec));
            };
            fill();
            Eigen::MatrixXf v;
            if (top_eigenvectors(a, static_cast<int>(dims), static_cast<int>(K), top)) {
                v = Eigen::Map<const Eigen::MatrixXf>(top.data(), static_cast<Eigen::Index>(dims), static_cast<Eigen::Index>(K));
            } else {
                fill();
                Eigen::SelfAdjointEigenSolver<Eigen::MatrixXf> solver(
                    Eigen::Map<const Eigen::MatrixXf>(a.data(), static_cast<Eigen::Index>(dims), static_cast<Eigen::Index>(dims)));
                v = solver.eigenvectors().rowwise().reverse().leftCols(static_cast<Eigen::Index>(K));
            }
            for (std::size_t k = 0; k < K; ++k) {
                Eigen::VectorXd e = v.col(static_cast<Eigen::Index>(k)).cast<double>();
                // Sign convention: the entry of largest magnitude is positive.
                Eigen::Index arg = 0;
                e.cwiseAbs().maxCoeff(&arg);
                if (e(arg) < 0) e = -e;
                e.normalize();
                for (std::size_t j = 0; j < dims; ++j) basis[k * dims + j] = static_cast<float>(e(Eigen::Index(j)));
            }
        }
    });
}

// Each process's bases (`bases`, its clusters of every group of `group` clusters, group after
// group): gathers them all and puts them in cluster order into model.basis. Collective.
void gather_bases(const std::vector<float>& bases, std::size_t group, LocalPcaModel& model) {
    const std::size_t C = static_cast<std::size_t>(model.clusters), K = static_cast<std::size_t>(model.components),
                      dims = static_cast<std::size_t>(model.dims);
    std::vector<std::size_t> sent;
    const std::vector<std::uint8_t> all = dist::allgather(
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bases.data()), bases.size() * sizeof(float)), &sent);
    std::vector<std::size_t> at(sent.size(), 0);
    for (std::size_t r = 1; r < sent.size(); ++r) at[r] = at[r - 1] + sent[r - 1];
    const int P = dist::world().size;
    for (std::size_t g0 = 0; g0 < C; g0 += group) {
        const std::size_t gn = std::min(group, C - g0);
        for (int r = 0; r < P; ++r) {
            const dist::Range cr = dist::split(gn, r, P);
            const std::size_t bytes = cr.size() * K * dims * sizeof(float);
            std::memcpy(model.basis.data() + (g0 + cr.begin) * K * dims, all.data() + at[static_cast<std::size_t>(r)], bytes);
            at[static_cast<std::size_t>(r)] += bytes;
        }
    }
}

}  // namespace

LocalPcaModel fit_local(const FitData& mine, std::size_t first, std::size_t shard_rows, std::size_t stage_rows,
                        const StageMoments& moments, const std::vector<std::uint32_t>& cluster, int clusters, int components,
                        const LocalPcaModel* previous, std::size_t scatter_bytes, std::vector<std::uint64_t>* counts) {
    single_threaded_blas();
    const std::size_t n = mine.rows.size(), dims = mine.dims();
    SLF_CHECK(cluster.size() == n && clusters >= 1 && components >= 0 && static_cast<std::size_t>(components) <= dims);
    SLF_CHECK(shard_rows > 0 && (n == 0 || first % shard_rows == 0) && moments.row_bound.size() == n);
    const std::size_t C = static_cast<std::size_t>(clusters), K = static_cast<std::size_t>(components);

    const ClusterRows rows = rows_by_cluster(cluster, C, first, shard_rows);
    const FirstMoments fm = first_moments_of(mine, rows, stage_rows, moments, C);
    const std::size_t w1 = fm.width;
    if (counts) {
        counts->resize(C);
        for (std::size_t c = 0; c < C; ++c) (*counts)[c] = fm.sums[c * w1];
    }
    LocalPcaModel model = model_of_means(fm, clusters, components, dims, previous);
    if (K == 0) return model;

    // Scatter about the cluster's mean, upper triangle packed row by row (accumulate_scatter):
    // |x_j - mu_j| <= 2 bound_c, so a cluster's sum stays below count 4 bound_c^2 (8: room for
    // the float rounding). Clusters go in groups whose scatter matrices fit scatter_bytes (a
    // fixed grouping: every process the same; the result does not depend on it).
    const std::size_t packed = dims * (dims + 1) / 2;
    const std::size_t group = std::clamp<std::size_t>(scatter_bytes / (packed * 8), 1, C);
    std::vector<std::uint64_t> scatter(group * packed);
    std::vector<int> ec(C, 0);
    for (std::size_t c = 0; c < C; ++c)
        ec[c] = fixed_point_exponent(double(fm.sums[c * w1]) * 8.0 * fm.cluster_bound[c] * fm.cluster_bound[c]);
    std::vector<float> bases;  // this process's clusters' bases, group after group
    for (std::size_t g0 = 0; g0 < C; g0 += group) {
        const std::size_t gn = std::min(group, C - g0);
        accumulate_scatter(mine, rows, model, ec, g0, gn, packed, scatter);
        dist::sum_in_place(std::span<std::uint64_t>(scatter.data(), gn * packed));
        // The group's clusters split over the processes (and their threads).
        const dist::Range cr = dist::my_range(gn);
        solve_bases(scatter, fm, ec, previous, g0, cr, packed, model);
        if (dist::world().distributed()) {
            const float* mine_first = model.basis.data() + (g0 + cr.begin) * K * dims;
            bases.insert(bases.end(), mine_first, mine_first + cr.size() * K * dims);
        }
    }
    if (dist::world().distributed()) gather_bases(bases, group, model);
    return model;
}

}  // namespace slf::local_pca
