// Local PCA fitting (references in slf/compress/local_pca.h).
#include "slf/compress/local_pca.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"

#include <Eigen/Eigenvalues>
#include <cblas.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>

namespace slf {

namespace {

// Rows per partial sum when fitting cluster means and covariances: a cluster's rows are split
// into fixed chunks of this size, summed separately and combined in chunk order.
constexpr std::size_t kFitChunkRows = 8192;
// Rows per SSYRK call inside a chunk (the float product is added to a double accumulator).
constexpr std::size_t kSyrkRows = 512;
// Rows per block in seeding distance updates.
constexpr std::size_t kSeedBlockRows = 1024;

void single_threaded_blas() {
    static std::once_flag once;
    std::call_once(once, [] { openblas_set_num_threads(1); });
}

// LAPACK's SSYEVR (MRRR; E. Anderson et al., 1999, "LAPACK Users' Guide"), as exported by
// OpenBLAS (LP64, gfortran calling convention: hidden string lengths last).
extern "C" void ssyevr_(const char* jobz, const char* range, const char* uplo, const int* n, float* a, const int* lda,
                        const float* vl, const float* vu, const int* il, const int* iu, const float* abstol, int* m,
                        float* w, float* z, const int* ldz, int* isuppz, float* work, const int* lwork, int* iwork,
                        const int* liwork, int* info, std::size_t, std::size_t, std::size_t);

// The top `k` eigenvectors (descending eigenvalues) of the symmetric dims x dims matrix `a`
// (column-major, overwritten) into `vectors` (dims x k, column-major). Only the wanted
// eigenvectors are computed: after the tridiagonal reduction, MRRR costs O(dims k) per vector,
// where a full eigendecomposition accumulates all dims vectors. False when LAPACK fails.
bool top_eigenvectors(std::vector<float>& a, int dims, int k, std::vector<float>& vectors) {
    const char jobz = 'V', range = 'I', uplo = 'U';
    const int il = dims - k + 1, iu = dims, lda = dims;
    const float zero = 0.0f;
    int m = 0, info = 0, lwork = -1, liwork = -1, iwork_query = 0;
    float work_query = 0;
    std::vector<float> w(static_cast<std::size_t>(dims)), z(static_cast<std::size_t>(dims) * k);
    std::vector<int> isuppz(2 * static_cast<std::size_t>(k));
    ssyevr_(&jobz, &range, &uplo, &dims, a.data(), &lda, &zero, &zero, &il, &iu, &zero, &m, w.data(), z.data(), &lda,
            isuppz.data(), &work_query, &lwork, &iwork_query, &liwork, &info, 1, 1, 1);
    if (info != 0) return false;
    lwork = std::max(static_cast<int>(work_query), 26 * dims);
    liwork = std::max(iwork_query, 10 * dims);
    std::vector<float> work(static_cast<std::size_t>(lwork));
    std::vector<int> iwork(static_cast<std::size_t>(liwork));
    ssyevr_(&jobz, &range, &uplo, &dims, a.data(), &lda, &zero, &zero, &il, &iu, &zero, &m, w.data(), z.data(), &lda,
            isuppz.data(), work.data(), &lwork, iwork.data(), &liwork, &info, 1, 1, 1);
    if (info != 0 || m != k) return false;
    vectors.resize(static_cast<std::size_t>(dims) * k);
    for (int j = 0; j < k; ++j)  // ascending from LAPACK: reverse
        std::copy_n(z.data() + static_cast<std::size_t>(k - 1 - j) * dims, dims, vectors.data() + static_cast<std::size_t>(j) * dims);
    return true;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// SplitMix64 (S. Vigna): a small deterministic generator, identical on every platform.
struct SplitMix64 {
    std::uint64_t state;
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
    std::uint64_t below(std::uint64_t n) { return static_cast<std::uint64_t>(uniform() * static_cast<double>(n)) % n; }
};

// Copies row r (restricted to the columns) into out, minus `offset` (may be null).
inline void gather_row(const FitData& d, std::size_t r, const float* offset, float* out) {
    const float* src = d.data + static_cast<std::size_t>(d.rows[r]) * d.stride;
    const std::size_t n = d.columns.size();
    if (offset)
        for (std::size_t j = 0; j < n; ++j) out[j] = src[d.columns[j]] - offset[j];
    else
        for (std::size_t j = 0; j < n; ++j) out[j] = src[d.columns[j]];
}

// The two hot loops of the reassignment epilogue, compiled twice on x86-64 (AVX2+FMA and the
// baseline ISA, chosen at load time): both are elementwise over clusters or dimensions.
#if defined(__x86_64__) && defined(__GNUC__)
#define SLF_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define SLF_SIMD_CLONES
#endif

// e[c] = mean_norm[c] - 2 q[c] - sum_k (q[(k+1) C + c] - bm[k C + c])^2 for c < C.
SLF_SIMD_CLONES
void cluster_errors(const float* __restrict q, const float* __restrict mean_norm, const float* __restrict bm,
                    std::size_t C, std::size_t K, float* __restrict e) {
    for (std::size_t c = 0; c < C; ++c) e[c] = mean_norm[c] - 2.0f * q[c];
    for (std::size_t k = 0; k < K; ++k) {
        const float* qk = q + (k + 1) * C;
        const float* bk = bm + k * C;
        for (std::size_t c = 0; c < C; ++c) {
            const float w = qk[c] - bk[c];
            e[c] -= w * w;
        }
    }
}

// ||x - mu - sum_k w_k b_k||^2 with the K basis vectors contiguous from `basis` (dims each);
// the residual is formed in float, its energy summed in double.
SLF_SIMD_CLONES
double residual_energy(const float* __restrict x, const float* __restrict mu, const float* __restrict basis,
                       const float* __restrict w, std::size_t dims, std::size_t K, float* __restrict resid) {
    for (std::size_t j = 0; j < dims; ++j) resid[j] = x[j] - mu[j];
    for (std::size_t k = 0; k < K; ++k) {
        const float* bk = basis + k * dims;
        const float wk = w[k];
        for (std::size_t j = 0; j < dims; ++j) resid[j] -= wk * bk[j];
    }
    double e = 0;
    for (std::size_t j = 0; j < dims; ++j) e += double(resid[j]) * resid[j];
    return e;
}

std::vector<double> global_mean(const FitData& d, double* energy) {
    const std::size_t n = d.rows.size(), dims = d.dims();
    const std::size_t blocks = (n + kFitChunkRows - 1) / kFitChunkRows;
    std::vector<std::vector<double>> sums(blocks, std::vector<double>(dims, 0.0));
    std::vector<double> energies(blocks, 0.0);
    parallel_for(blocks, 1, [&](std::size_t b0, std::size_t b1) {
        std::vector<float> row(dims);
        for (std::size_t b = b0; b < b1; ++b)
            for (std::size_t r = b * kFitChunkRows; r < std::min(n, (b + 1) * kFitChunkRows); ++r) {
                gather_row(d, r, nullptr, row.data());
                for (std::size_t j = 0; j < dims; ++j) {
                    sums[b][j] += row[j];
                    energies[b] += double(row[j]) * row[j];
                }
            }
    });
    std::vector<double> mean(dims, 0.0);
    double e = 0;
    for (std::size_t b = 0; b < blocks; ++b) {
        for (std::size_t j = 0; j < dims; ++j) mean[j] += sums[b][j];
        e += energies[b];
    }
    for (auto& m : mean) m /= static_cast<double>(std::max<std::size_t>(n, 1));
    if (energy) *energy = e;
    return mean;
}

}  // namespace

Assignment assign_rows(const FitData& d, const LocalPcaModel& model) {
    single_threaded_blas();
    const std::size_t n = d.rows.size(), dims = d.dims();
    SLF_CHECK(static_cast<std::size_t>(model.dims) == dims && model.clusters >= 1 && model.components >= 0);
    const int C = model.clusters, K = model.components;
    const std::size_t cols = static_cast<std::size_t>(C) * (K + 1);

    // Centre everything on the mean of the cluster means: the GEMM then works on small numbers
    // and the error formula loses less to cancellation.
    std::vector<float> centre(dims, 0.0f);
    {
        std::vector<double> acc(dims, 0.0);
        for (int c = 0; c < C; ++c)
            for (std::size_t j = 0; j < dims; ++j) acc[j] += model.mean_of(c)[j];
        for (std::size_t j = 0; j < dims; ++j) centre[j] = static_cast<float>(acc[j] / C);
    }
    // M (dims x C(K+1), row-major), component-major columns: column c = mu_c - centre and
    // column (k+1) C + c = b_ck, so that the error of every cluster is a contiguous loop over c.
    const std::size_t Cs = static_cast<std::size_t>(C), Ks = static_cast<std::size_t>(K);
    std::vector<float> m(dims * cols);
    std::vector<float> centred_mean(Cs * dims);  // mu_c - centre, row per cluster
    std::vector<float> mean_norm(Cs);            // ||mu_c - centre||^2
    std::vector<float> basis_dot_mean(Ks * Cs);  // [k C + c] = b_ck . (mu_c - centre)
    for (std::size_t c = 0; c < Cs; ++c) {
        double nn = 0;
        for (std::size_t j = 0; j < dims; ++j) {
            const float v = model.mean_of(static_cast<int>(c))[j] - centre[j];
            centred_mean[c * dims + j] = v;
            m[j * cols + c] = v;
            nn += double(v) * v;
        }
        mean_norm[c] = static_cast<float>(nn);
        for (std::size_t k = 0; k < Ks; ++k) {
            const float* bk = model.basis_of(static_cast<int>(c), static_cast<int>(k));
            double dot = 0;
            for (std::size_t j = 0; j < dims; ++j) {
                m[j * cols + (k + 1) * Cs + c] = bk[j];
                dot += double(bk[j]) * centred_mean[c * dims + j];
            }
            basis_dot_mean[k * Cs + c] = static_cast<float>(dot);
        }
    }

    Assignment a;
    a.cluster.resize(n);
    a.weights.resize(n * Ks);
    a.error.resize(n);
    const std::size_t blocks = (n + kAssignBlockRows - 1) / kAssignBlockRows;
    std::vector<double> block_error(blocks, 0.0);
    parallel_for(blocks, 1, [&](std::size_t b0, std::size_t b1) {
        thread_local std::vector<float> xb, p, e, resid;
        xb.resize(kAssignBlockRows * dims);
        p.resize(kAssignBlockRows * cols);
        e.resize(Cs);
        resid.resize(dims);
        for (std::size_t b = b0; b < b1; ++b) {
            const std::size_t r0 = b * kAssignBlockRows, r1 = std::min(n, r0 + kAssignBlockRows), nb = r1 - r0;
            for (std::size_t i = 0; i < nb; ++i) gather_row(d, r0 + i, centre.data(), xb.data() + i * dims);
            cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, static_cast<int>(nb), static_cast<int>(cols),
                        static_cast<int>(dims), 1.0f, xb.data(), static_cast<int>(dims), m.data(),
                        static_cast<int>(cols), 0.0f, p.data(), static_cast<int>(cols));
            double sum = 0;
            for (std::size_t i = 0; i < nb; ++i) {
                const float* x = xb.data() + i * dims;
                const float* pi = p.data() + i * cols;
                // Squared error of cluster c up to the common ||x||^2:
                //   ||mu_c||^2 - 2 x.mu_c - sum_k (x.b_ck - mu_c.b_ck)^2   (centred coordinates)
                cluster_errors(pi, mean_norm.data(), basis_dot_mean.data(), Cs, Ks, e.data());
                std::size_t best = 0;
                for (std::size_t c = 1; c < Cs; ++c)
                    if (e[c] < e[best]) best = c;
                // Weights of the chosen cluster from the GEMM; the error is that of the
                // reconstruction with exactly these weights, summed in double.
                float* w = a.weights.data() + (r0 + i) * Ks;
                for (std::size_t k = 0; k < Ks; ++k) w[k] = pi[(k + 1) * Cs + best] - basis_dot_mean[k * Cs + best];
                const double err = residual_energy(x, centred_mean.data() + best * dims, model.basis_of(static_cast<int>(best), 0),
                                                   w, dims, Ks, resid.data());
                a.cluster[r0 + i] = static_cast<std::uint32_t>(best);
                a.error[r0 + i] = err;
                sum += err;
            }
            block_error[b] = sum;
        }
    });
    for (double e : block_error) a.total_error += e;
    return a;
}

LocalPcaModel fit_clusters(const FitData& d, const std::vector<std::uint32_t>& cluster, int clusters,
                           int components, const LocalPcaModel* previous) {
    single_threaded_blas();
    const std::size_t n = d.rows.size(), dims = d.dims();
    SLF_CHECK(cluster.size() == n && clusters >= 1 && components >= 0 && static_cast<std::size_t>(components) <= dims);
    const std::size_t C = static_cast<std::size_t>(clusters), K = static_cast<std::size_t>(components);

    // Rows grouped by cluster, ascending within a cluster (counting sort).
    std::vector<std::size_t> start(C + 1, 0);
    for (auto c : cluster) {
        SLF_CHECK(c < C);
        ++start[c + 1];
    }
    for (std::size_t c = 0; c < C; ++c) start[c + 1] += start[c];
    std::vector<std::uint32_t> order(n);
    {
        std::vector<std::size_t> fill(start.begin(), start.end() - 1);
        for (std::size_t r = 0; r < n; ++r) order[fill[cluster[r]]++] = static_cast<std::uint32_t>(r);
    }
    // Work items: fixed chunks of each cluster's rows.
    struct Chunk {
        std::size_t cluster, begin, end;
    };
    std::vector<Chunk> chunks;
    for (std::size_t c = 0; c < C; ++c)
        for (std::size_t b = start[c]; b < start[c + 1]; b += kFitChunkRows)
            chunks.push_back({c, b, std::min(start[c + 1], b + kFitChunkRows)});

    LocalPcaModel model;
    model.clusters = clusters;
    model.components = components;
    model.dims = static_cast<int>(dims);
    model.mean.assign(C * dims, 0.0f);
    model.basis.assign(C * K * dims, 0.0f);

    // Means.
    std::vector<std::vector<double>> part(chunks.size());
    parallel_for(chunks.size(), 1, [&](std::size_t i0, std::size_t i1) {
        std::vector<float> row(dims);
        for (std::size_t i = i0; i < i1; ++i) {
            part[i].assign(dims, 0.0);
            for (std::size_t o = chunks[i].begin; o < chunks[i].end; ++o) {
                gather_row(d, order[o], nullptr, row.data());
                for (std::size_t j = 0; j < dims; ++j) part[i][j] += row[j];
            }
        }
    });
    std::vector<std::vector<double>> mean(C, std::vector<double>(dims, 0.0));
    for (std::size_t i = 0; i < chunks.size(); ++i)
        for (std::size_t j = 0; j < dims; ++j) mean[chunks[i].cluster][j] += part[i][j];
    for (std::size_t c = 0; c < C; ++c) {
        const std::size_t count = start[c + 1] - start[c];
        for (std::size_t j = 0; j < dims; ++j) {
            if (count > 0) mean[c][j] /= static_cast<double>(count);
            else mean[c][j] = previous ? previous->mean_of(static_cast<int>(c))[j] : 0.0;
            model.mean[c * dims + j] = static_cast<float>(mean[c][j]);
        }
    }
    if (K == 0) return model;

    // Covariances (upper triangle of the row-major product, accumulated in double).
    parallel_for(chunks.size(), 1, [&](std::size_t i0, std::size_t i1) {
        std::vector<float> y(kSyrkRows * dims), prod(dims * dims);
        for (std::size_t i = i0; i < i1; ++i) {
            const std::size_t c = chunks[i].cluster;
            part[i].assign(dims * dims, 0.0);
            for (std::size_t o = chunks[i].begin; o < chunks[i].end; o += kSyrkRows) {
                const std::size_t nb = std::min(chunks[i].end, o + kSyrkRows) - o;
                for (std::size_t r = 0; r < nb; ++r) {
                    gather_row(d, order[o + r], nullptr, y.data() + r * dims);
                    for (std::size_t j = 0; j < dims; ++j) y[r * dims + j] -= model.mean[c * dims + j];
                }
                cblas_ssyrk(CblasRowMajor, CblasUpper, CblasTrans, static_cast<int>(dims), static_cast<int>(nb), 1.0f,
                            y.data(), static_cast<int>(dims), 0.0f, prod.data(), static_cast<int>(dims));
                for (std::size_t a = 0; a < dims; ++a)
                    for (std::size_t b = a; b < dims; ++b) part[i][a * dims + b] += prod[a * dims + b];
            }
        }
    });
    std::vector<Eigen::MatrixXd> cov(C, Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(dims), static_cast<Eigen::Index>(dims)));
    for (std::size_t i = 0; i < chunks.size(); ++i) {
        Eigen::MatrixXd& m = cov[chunks[i].cluster];
        for (std::size_t a = 0; a < dims; ++a)
            for (std::size_t b = a; b < dims; ++b) m(Eigen::Index(a), Eigen::Index(b)) += part[i][a * dims + b];
    }
    part.clear();
    parallel_for(C, 1, [&](std::size_t c0, std::size_t c1) {
        for (std::size_t c = c0; c < c1; ++c) {
            const std::size_t count = start[c + 1] - start[c];
            float* basis = model.basis.data() + c * K * dims;
            if (count == 0) {
                for (std::size_t k = 0; k < K; ++k)
                    for (std::size_t j = 0; j < dims; ++j)
                        basis[k * dims + j] = previous ? previous->basis_of(static_cast<int>(c), static_cast<int>(k))[j]
                                                       : (j == k ? 1.0f : 0.0f);
                continue;
            }
            // Accumulated in double, solved in float: the eigenvector accumulation of the
            // solver dominates the fit at small sizes and is about 4x faster in float, while
            // the principal subspace is accurate to float round-off either way.
            // Only the top K eigenvectors are computed (LAPACK SSYEVR); Eigen's full solver is
            // the fallback should LAPACK fail.
            Eigen::MatrixXf m = Eigen::MatrixXd(cov[c].selfadjointView<Eigen::Upper>()).cast<float>();
            std::vector<float> a(m.data(), m.data() + m.size()), top;
            Eigen::MatrixXf v;
            if (top_eigenvectors(a, static_cast<int>(dims), static_cast<int>(K), top)) {
                v = Eigen::Map<const Eigen::MatrixXf>(top.data(), static_cast<Eigen::Index>(dims), static_cast<Eigen::Index>(K));
            } else {
                Eigen::SelfAdjointEigenSolver<Eigen::MatrixXf> solver(m);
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
            cov[c].resize(0, 0);
        }
    });
    return model;
}

std::vector<std::uint32_t> kmeans_pp_seeds(const FitData& d, int clusters, std::size_t sample_rows, std::uint64_t seed) {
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
    std::vector<float> s(m * dims);
    parallel_for(m, kSeedBlockRows, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) gather_row(d, sample[i], nullptr, s.data() + i * dims);
    });
    std::vector<double> dist(m, std::numeric_limits<double>::infinity());
    std::vector<unsigned char> chosen(m, 0);
    std::vector<std::uint32_t> seeds;
    seeds.reserve(C);
    auto add_seed = [&](std::size_t i) {
        chosen[i] = 1;
        seeds.push_back(sample[i]);
        const float* c = s.data() + i * dims;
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
    while (seeds.size() < C) {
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

FitResult fit_local_pca(const FitData& d, const FitOptions& options, const IterationCallback& on_iteration) {
    const std::size_t n = d.rows.size(), dims = d.dims();
    const int C = options.clusters, K = options.components;
    if (C < 1) throw Error("local PCA", "at least 1 cluster", std::to_string(C));
    if (K < 0) throw Error("local PCA", "0 or more components", std::to_string(K));
    if (dims == 0) throw Error("local PCA", "at least one dimension with weight", "none");
    if (static_cast<std::size_t>(C) > n)
        throw Error("local PCA", fmt::format("at most as many clusters as valid texels ({})", n),
                    fmt::format("{} clusters", C));
    if (static_cast<std::size_t>(K) > dims)
        throw Error("local PCA", fmt::format("at most as many components as dimensions D = {}", dims),
                    fmt::format("{} components", K));
    if (options.max_iterations < 1) throw Error("local PCA", "at least 1 iteration", std::to_string(options.max_iterations));

    FitResult result;
    global_mean(d, &result.data_energy);
    const double energy = std::max(result.data_energy, std::numeric_limits<double>::min());
    const std::size_t sample_rows = options.seed_rows > 0
                                        ? options.seed_rows
                                        : std::max(FitOptions::kSeedRowsPerCluster * static_cast<std::size_t>(C),
                                                   FitOptions::kMinSeedRows);
    LocalPcaModel model;
    bool have_model = false;
    Assignment current;
    const std::size_t warm = options.warm_start_rows;
    if (!options.initial_assignment.empty()) {
        if (options.initial_assignment.size() != n)
            throw Error("local PCA", fmt::format("an initial assignment of {} rows", n),
                        fmt::format("{} rows", options.initial_assignment.size()));
        std::vector<std::size_t> count(static_cast<std::size_t>(C), 0);
        for (auto c : options.initial_assignment) {
            if (c >= static_cast<std::uint32_t>(C))
                throw Error("local PCA", fmt::format("initial cluster indices below {}", C), fmt::format("index {}", c));
            ++count[c];
        }
        current.cluster = options.initial_assignment;
        // Errors only serve to re-seed empty clusters (rows of largest error first): use the
        // distance to the origin, computed only when some cluster starts empty.
        current.error.assign(n, 0.0);
        if (std::find(count.begin(), count.end(), std::size_t(0)) != count.end())
            parallel_for(n, kSeedBlockRows, [&](std::size_t b, std::size_t e) {
                std::vector<float> row(dims);
                for (std::size_t r = b; r < e; ++r) {
                    gather_row(d, r, nullptr, row.data());
                    double acc = 0;
                    for (float v : row) acc += double(v) * v;
                    current.error[r] = acc;
                }
            });
    } else if (warm > 0 && n > 2 * warm && static_cast<std::size_t>(C) <= warm) {
        // Warm start on `warm` rows drawn without replacement (deterministic for the seed; not
        // strided, which could alias with periodic structure), then continue on all rows.
        SplitMix64 rng{options.seed ^ 0x5bd1e995u};
        std::vector<std::uint32_t> pick(n);
        std::iota(pick.begin(), pick.end(), 0u);
        for (std::size_t i = 0; i < warm; ++i) std::swap(pick[i], pick[i + rng.below(n - i)]);
        pick.resize(warm);
        std::sort(pick.begin(), pick.end());
        FitData sub;
        sub.data = d.data;
        sub.stride = d.stride;
        sub.columns = d.columns;
        for (auto r : pick) sub.rows.push_back(d.rows[r]);
        FitOptions so = options;
        so.warm_start_rows = 0;
        if (options.warm_start_max_iterations > 0) so.max_iterations = options.warm_start_max_iterations;
        FitResult pre = fit_local_pca(sub, so, [&](const IterationReport& r) {
            if (on_iteration) {
                IterationReport tagged = r;
                tagged.iteration = -r.iteration;  // negative: warm-start iterations
                on_iteration(tagged);
            }
        });
        result.warm_start_iterations = pre.iterations;
        model = std::move(pre.model);
        have_model = true;
        current = assign_rows(d, model);
    } else {
        std::vector<std::uint32_t> seeds = kmeans_pp_seeds(d, C, sample_rows, options.seed);
        LocalPcaModel seed_model;
        seed_model.clusters = C;
        seed_model.components = 0;
        seed_model.dims = static_cast<int>(dims);
        seed_model.mean.resize(static_cast<std::size_t>(C) * dims);
        for (int c = 0; c < C; ++c) gather_row(d, seeds[static_cast<std::size_t>(c)], nullptr, seed_model.mean.data() + c * dims);
        current = assign_rows(d, seed_model);
    }
    double prev_error = have_model ? current.total_error : std::numeric_limits<double>::infinity();

    for (int it = 1; it <= options.max_iterations; ++it) {
        const auto t0 = std::chrono::steady_clock::now();
        LocalPcaModel next = fit_clusters(d, current.cluster, C, K, have_model ? &model : nullptr);
        // Empty clusters: re-seed each at a distinct row of largest current error.
        std::vector<std::size_t> count(static_cast<std::size_t>(C), 0);
        for (auto c : current.cluster) ++count[c];
        std::vector<int> empty;
        for (int c = 0; c < C; ++c)
            if (count[static_cast<std::size_t>(c)] == 0) empty.push_back(c);
        if (!empty.empty()) {
            std::vector<std::uint32_t> by_error(n);
            std::iota(by_error.begin(), by_error.end(), 0u);
            const std::size_t take = std::min(empty.size(), n);
            std::partial_sort(by_error.begin(), by_error.begin() + static_cast<std::ptrdiff_t>(take), by_error.end(),
                              [&](std::uint32_t a, std::uint32_t b) {
                                  return current.error[a] != current.error[b] ? current.error[a] > current.error[b] : a < b;
                              });
            for (std::size_t i = 0; i < take; ++i) {
                const int c = empty[i];
                gather_row(d, by_error[i], nullptr, next.mean.data() + static_cast<std::size_t>(c) * dims);
                for (int k = 0; k < K; ++k)
                    for (std::size_t j = 0; j < dims; ++j)
                        next.basis[(static_cast<std::size_t>(c) * K + k) * dims + j] = j == static_cast<std::size_t>(k) ? 1.0f : 0.0f;
            }
        }
        Assignment assigned = assign_rows(d, next);
        IterationReport rep;
        rep.iteration = it;
        rep.error = assigned.total_error;
        rep.relative_rms = std::sqrt(assigned.total_error / energy);
        rep.reseeded = empty.size();
        for (std::size_t r = 0; r < n; ++r) rep.moved += assigned.cluster[r] != current.cluster[r];
        rep.seconds = seconds_since(t0);
        if (have_model && assigned.total_error > prev_error) {
            rep.accepted = false;
            result.iterations.push_back(rep);
            if (on_iteration) on_iteration(rep);
            break;
        }
        model = std::move(next);
        have_model = true;
        current = std::move(assigned);
        result.iterations.push_back(rep);
        if (on_iteration) on_iteration(rep);
        const bool converged = rep.moved == 0 || rep.error <= 0 ||
                               (std::isfinite(prev_error) && prev_error - rep.error <= options.tolerance * prev_error);
        prev_error = rep.error;
        if (converged) break;
    }
    result.model = std::move(model);
    result.assignment = std::move(current);
    return result;
}

}  // namespace slf
