// Local PCA fitting (references in slf/compress/local_pca.h).
#include "slf/compress/local_pca.h"

#include "slf/core/atomic_file.h"
#include "slf/core/blas.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/core/prefetch.h"
#include "slf/core/progress.h"
#include "slf/dist/dist.h"

#include <Eigen/Eigenvalues>
#include <cblas.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>

namespace slf {

namespace {

// Rows per block of the checkpoint's identity digest (fit_identity), digested in parallel and
// combined in block order.
constexpr std::size_t kFitChunkRows = 8192;
// Most rows per SSYRK batch of the cluster fit (consecutive rows of one cluster within one shard;
// a shard's batches add up in double before entering the fixed-point scatter).
constexpr std::size_t kSyrkRows = 512;
// Rows per block in seeding distance updates.
constexpr std::size_t kSeedBlockRows = 1024;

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
constexpr std::size_t kPrefetchRows = 6;

// The hot loops of the reassignment epilogue, compiled twice on x86-64 (AVX2+FMA and the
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
    // Eight partial sums, lane t over j = t mod 8, added in a fixed order: one serial chain of
    // dependent double adds would cost as much as the rest of the epilogue.
    double lane[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    std::size_t j = 0;
    for (; j + 8 <= dims; j += 8)
        for (std::size_t t = 0; t < 8; ++t) lane[t] += double(resid[j + t]) * resid[j + t];
    for (std::size_t t = 0; j < dims; ++j, ++t) lane[t] += double(resid[j]) * resid[j];
    return ((lane[0] + lane[1]) + (lane[2] + lane[3])) + ((lane[4] + lane[5]) + (lane[6] + lane[7]));
}

// The first c < C of least e[c] (as the loop "if (e[c] < e[best]) best = c" finds it): the least
// value by eight running minima, then its first position.
SLF_SIMD_CLONES
std::size_t first_least(const float* __restrict e, std::size_t C) {
    float lane[8];
    for (std::size_t t = 0; t < 8; ++t) lane[t] = e[0];
    std::size_t c = 0;
    for (; c + 8 <= C; c += 8)
        for (std::size_t t = 0; t < 8; ++t) lane[t] = e[c + t] < lane[t] ? e[c + t] : lane[t];
    float least = lane[0];
    for (std::size_t t = 1; t < 8; ++t) least = lane[t] < least ? lane[t] : least;
    for (; c < C; ++c) least = e[c] < least ? e[c] : least;
    for (c = 0; c < C; ++c)
        if (e[c] == least) return c;
    return 0;  // e holds a NaN
}

// Eight floats, one AVX register in the x86-64-v3 clone (two SSE registers in the baseline).
typedef float V8 __attribute__((vector_size(32)));
// (Loads by memcpy and lanes by reference: no V8 crosses a call, whose ABI would differ between
// the clones.)
#define SLF_LOAD8(v, p) std::memcpy(&(v), (p), sizeof(V8))
inline float lanes_total(const V8& a) { return ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7])); }

// Among the clusters cand[0..count) (each `vectors` = K + 1 rows of `padded` floats, a multiple
// of 8, in `packed`: the centred mean, then the basis), the one of least error for the centred
// row x (padded alike), as cluster_errors computes it from the products x . m (basis_dot_mean
// [k C + c], CentredModel's): ties go to the lower cluster index. Its K + 1 products go to best_q;
// q is scratch of K + 1 floats.
SLF_SIMD_CLONES
std::uint32_t least_among(const float* __restrict x, const float* __restrict packed, const std::uint32_t* __restrict cand,
                          std::size_t count, std::size_t vectors, std::size_t padded, const float* __restrict mean_norm,
                          const float* __restrict basis_dot_mean, std::size_t C, float* __restrict q, float* __restrict best_q) {
    const std::size_t K = vectors - 1;
    std::uint32_t best = cand[0];
    float best_e = 0;
    for (std::size_t i = 0; i < count; ++i) {
        const std::uint32_t c = cand[i];
        const float* m = packed + std::size_t{c} * vectors * padded;
        std::size_t v = 0;
        // Four products at a time: four independent chains of adds instead of one.
        for (; v + 4 <= vectors; v += 4, m += 4 * padded) {
            V8 a0 = {}, a1 = {}, a2 = {}, a3 = {};
            for (std::size_t j = 0; j < padded; j += 8) {
                V8 xj, b0, b1, b2, b3;
                SLF_LOAD8(xj, x + j);
                SLF_LOAD8(b0, m + j);
                SLF_LOAD8(b1, m + padded + j);
                SLF_LOAD8(b2, m + 2 * padded + j);
                SLF_LOAD8(b3, m + 3 * padded + j);
                a0 += xj * b0, a1 += xj * b1, a2 += xj * b2, a3 += xj * b3;
            }
            q[v] = lanes_total(a0), q[v + 1] = lanes_total(a1), q[v + 2] = lanes_total(a2), q[v + 3] = lanes_total(a3);
        }
        for (; v < vectors; ++v, m += padded) {
            V8 a = {};
            for (std::size_t j = 0; j < padded; j += 8) {
                V8 xj, b;
                SLF_LOAD8(xj, x + j);
                SLF_LOAD8(b, m + j);
                a += xj * b;
            }
            q[v] = lanes_total(a);
        }
        float e = mean_norm[c] - 2.0f * q[0];
        for (std::size_t k = 0; k < K; ++k) {
            const float w = q[k + 1] - basis_dot_mean[k * C + c];
            e -= w * w;
        }
        if (i == 0 || e < best_e || (e == best_e && c < best)) {
            best = c, best_e = e;
            for (std::size_t u = 0; u < vectors; ++u) best_q[u] = q[u];
        }
    }
    return best;
}

// A model in coordinates centred on the mean of its cluster means, the terms every reassignment
// needs: its products are then of small numbers and the error formula loses less to
// cancellation.
struct CentredModel {
    std::vector<float> centre;          // the mean of the cluster means
    std::vector<float> mean;            // mu_c - centre, row per cluster
    std::vector<float> mean_norm;       // ||mu_c - centre||^2
    std::vector<float> basis_dot_mean;  // [k C + c] = b_ck . (mu_c - centre)
};

CentredModel centred(const LocalPcaModel& model) {
    const std::size_t dims = static_cast<std::size_t>(model.dims), C = static_cast<std::size_t>(model.clusters),
                      K = static_cast<std::size_t>(model.components);
    CentredModel out;
    std::vector<double> acc(dims, 0.0);
    for (std::size_t c = 0; c < C; ++c)
        for (std::size_t j = 0; j < dims; ++j) acc[j] += model.mean_of(static_cast<int>(c))[j];
    out.centre.resize(dims);
    for (std::size_t j = 0; j < dims; ++j) out.centre[j] = static_cast<float>(acc[j] / static_cast<double>(C));
    out.mean.resize(C * dims);
    out.mean_norm.resize(C);
    out.basis_dot_mean.resize(K * C);
    for (std::size_t c = 0; c < C; ++c) {
        float* mc = out.mean.data() + c * dims;
        double nn = 0;
        for (std::size_t j = 0; j < dims; ++j) {
            mc[j] = model.mean_of(static_cast<int>(c))[j] - out.centre[j];
            nn += double(mc[j]) * mc[j];
        }
        out.mean_norm[c] = static_cast<float>(nn);
        for (std::size_t k = 0; k < K; ++k) {
            const float* bk = model.basis_of(static_cast<int>(c), static_cast<int>(k));
            double dot = 0;
            for (std::size_t j = 0; j < dims; ++j) dot += double(bk[j]) * mc[j];
            out.basis_dot_mean[k * C + c] = static_cast<float>(dot);
        }
    }
    return out;
}

// Sizes `a` for n rows of K weights each, total 0; returns the rows' kAssignBlockRows blocks'
// error sums, zero (added in block order at the end).
std::vector<double> sized_for(Assignment& a, std::size_t n, std::size_t K) {
    a.cluster.resize(n);
    a.weights.resize(n * K);
    a.error.resize(n);
    a.total_error = 0;
    return std::vector<double>((n + kAssignBlockRows - 1) / kAssignBlockRows, 0.0);
}

// The `count` clusters of least e (ties: the lower index), least first, into `top`; slots that
// no finite error fills (e holds NaNs) repeat `best`.
// `value` is scratch of `count` floats.
void least_clusters(const float* e, std::size_t C, std::size_t count, std::uint32_t best, std::uint32_t* top, float* value) {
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

}  // namespace

Assignment assign_rows(const FitData& d, const LocalPcaModel& model) {
    Assignment a;
    assign_rows(d, model, a);
    return a;
}

void assign_rows(const FitData& d, const LocalPcaModel& model, Assignment& a) { assign_rows_finding(d, model, a, 0, nullptr); }

void assign_rows_finding(const FitData& d, const LocalPcaModel& model, Assignment& a, std::size_t candidates, std::uint32_t* top) {
    single_threaded_blas();
    const std::size_t n = d.rows.size(), dims = d.dims();
    SLF_CHECK(static_cast<std::size_t>(model.dims) == dims && model.clusters >= 1 && model.components >= 0);
    SLF_CHECK((candidates == 0) == (top == nullptr));
    const int C = model.clusters, K = model.components;
    const std::size_t cols = static_cast<std::size_t>(C) * (K + 1);

    // Centre everything on the mean of the cluster means (CentredModel).
    const CentredModel cm = centred(model);
    const std::vector<float>&centre = cm.centre, &centred_mean = cm.mean, &mean_norm = cm.mean_norm,
                             &basis_dot_mean = cm.basis_dot_mean;
    // M (dims x C(K+1), row-major), component-major columns: column c = mu_c - centre and
    // column (k+1) C + c = b_ck, so that the error of every cluster is a contiguous loop over c.
    const std::size_t Cs = static_cast<std::size_t>(C), Ks = static_cast<std::size_t>(K);
    std::vector<float> m(dims * cols);
    for (std::size_t c = 0; c < Cs; ++c) {
        for (std::size_t j = 0; j < dims; ++j) m[j * cols + c] = centred_mean[c * dims + j];
        for (std::size_t k = 0; k < Ks; ++k) {
            const float* bk = model.basis_of(static_cast<int>(c), static_cast<int>(k));
            for (std::size_t j = 0; j < dims; ++j) m[j * cols + (k + 1) * Cs + c] = bk[j];
        }
    }

    std::vector<double> block_error = sized_for(a, n, Ks);
    const std::size_t blocks = block_error.size();
    parallel_for(blocks, 1, [&](std::size_t b0, std::size_t b1) {
        thread_local std::vector<float> xb, p, e, resid, least;
        xb.resize(kAssignBlockRows * dims);
        p.resize(kAssignBlockRows * cols);
        e.resize(Cs);
        resid.resize(dims);
        least.resize(candidates);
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
                const std::size_t best = first_least(e.data(), Cs);
                // Weights of the chosen cluster from the GEMM; the error is that of the
                // reconstruction with exactly these weights, summed in double.
                float* w = a.weights.data() + (r0 + i) * Ks;
                for (std::size_t k = 0; k < Ks; ++k) w[k] = pi[(k + 1) * Cs + best] - basis_dot_mean[k * Cs + best];
                const double err = residual_energy(x, centred_mean.data() + best * dims, model.basis_of(static_cast<int>(best), 0),
                                                   w, dims, Ks, resid.data());
                a.cluster[r0 + i] = static_cast<std::uint32_t>(best);
                a.error[r0 + i] = err;
                sum += err;
                if (top) least_clusters(e.data(), Cs, candidates, static_cast<std::uint32_t>(best), top + (r0 + i) * candidates, least.data());
            }
            block_error[b] = sum;
        }
    });
    for (double e : block_error) a.total_error += e;
}

void assign_rows_among(const FitData& d, const LocalPcaModel& model, std::size_t candidates, const std::uint32_t* top,
                       Assignment& a) {
    const std::size_t n = d.rows.size(), dims = d.dims();
    SLF_CHECK(static_cast<std::size_t>(model.dims) == dims && model.clusters >= 1 && model.components >= 0 && candidates >= 1);
    const std::size_t Cs = static_cast<std::size_t>(model.clusters), Ks = static_cast<std::size_t>(model.components);
    const std::size_t padded = (dims + 7) / 8 * 8, vectors = Ks + 1;
    const CentredModel cm = centred(model);
    const std::vector<float>&centre = cm.centre, &centred_mean = cm.mean;
    // Per cluster: the centred mean and the K basis vectors, zero-padded rows of `padded` floats.
    std::vector<float> packed(Cs * vectors * padded, 0.0f);
    for (std::size_t c = 0; c < Cs; ++c) {
        float* pc = packed.data() + c * vectors * padded;
        std::copy_n(centred_mean.data() + c * dims, dims, pc);
        for (std::size_t k = 0; k < Ks; ++k) std::copy_n(model.basis_of(static_cast<int>(c), static_cast<int>(k)), dims, pc + (k + 1) * padded);
    }
    std::vector<double> block_error = sized_for(a, n, Ks);
    const std::size_t blocks = block_error.size();
    parallel_for(blocks, 1, [&](std::size_t b0, std::size_t b1) {
        std::vector<float> x(padded, 0.0f), q(vectors), best_q(vectors), resid(dims);
        for (std::size_t b = b0; b < b1; ++b) {
            const std::size_t r0 = b * kAssignBlockRows, r1 = std::min(n, r0 + kAssignBlockRows);
            double sum = 0;
            for (std::size_t r = r0; r < r1; ++r) {
                gather_row(d, r, centre.data(), x.data());
                const std::uint32_t best = least_among(x.data(), packed.data(), top + r * candidates, candidates, vectors, padded,
                                                       cm.mean_norm.data(), cm.basis_dot_mean.data(), Cs, q.data(), best_q.data());
                float* w = a.weights.data() + r * Ks;
                for (std::size_t k = 0; k < Ks; ++k) w[k] = best_q[k + 1] - cm.basis_dot_mean[k * Cs + best];
                const double err = residual_energy(x.data(), centred_mean.data() + best * dims, model.basis_of(static_cast<int>(best), 0), w,
                                                   dims, Ks, resid.data());
                a.cluster[r] = best;
                a.error[r] = err;
                sum += err;
            }
            block_error[b] = sum;
        }
    });
    for (double e : block_error) a.total_error += e;
}

namespace {

// --- the fit over the rows of every process ------------------------------------------------
// The rows of a stage are cut into fixed shards of FitOptions::shard_rows rows, and each process
// of dist::world() works on a contiguous run of whole shards (dist::split over the shards; one
// process: all of them). A process assigns only its rows. The fit's statistics are per-cluster
// counts, sums and scatter matrices, accumulated in fixed point (int64; see the scales below) so
// that their sum is exact: every process adds its rows' contributions in any order, the sums over
// processes are exact integer sums (dist::sum_in_place), and the result is the same bits for any
// process and thread count. The float products that enter the scatter are SSYRKs of batches of at
// most kSyrkRows rows of one cluster within one shard, so their rounding does not depend on the
// process count either. The eigen-solves are split over the processes by cluster.

// d's rows [r.begin, r.end) (the same data, columns and stride; the held rows among them).
FitData slice_rows(const FitData& d, RowRange r) {
    FitData out;
    out.data = d.data;
    out.stride = d.stride;
    out.base = d.base;
    out.columns = d.columns;
    out.rows.assign(d.rows.begin() + static_cast<std::ptrdiff_t>(r.begin), d.rows.begin() + static_cast<std::ptrdiff_t>(r.end));
    out.held_begin = std::clamp(d.held_begin, r.begin, r.end) - r.begin;
    out.held_end = std::clamp(d.held_end, r.begin, r.end) - r.begin;
    if (d.holds_all()) out.held_begin = 0, out.held_end = SIZE_MAX;
    return out;
}

// The values of rows idx (ascending indices into d.rows) restricted to the columns, contiguous
// (idx.size() x dims floats), on every process. shard_rows 0: d holds every row on every process,
// copied here. Otherwise (collective, on every process alike: the data is sharded on some
// process) each process copies those in its rows of the fit, local_rows_of_fit(n, shard_rows),
// which are consecutive in idx and follow those of the lower ranks.
std::vector<float> fetch_rows(const FitData& d, std::span<const std::uint32_t> idx, std::size_t shard_rows) {
    const std::size_t dims = d.dims();
    SLF_CHECK(std::is_sorted(idx.begin(), idx.end()), "fetch_rows: rows not ascending");
    SLF_CHECK(shard_rows > 0 || d.holds_all(), "fetch_rows: sharded data without its shards");
    std::span<const std::uint32_t> mine = idx;
    if (shard_rows > 0) {
        const RowRange own = local_rows_of_fit(d.rows.size(), shard_rows);
        SLF_CHECK(own.size() == 0 || (d.held_begin <= own.begin && own.end <= d.held_end), "rows {} to {} of the fit, {} to {} held",
                  own.begin, own.end, d.held_begin, d.held_end);
        const auto lo = std::lower_bound(idx.begin(), idx.end(), own.begin);
        const auto hi = std::lower_bound(lo, idx.end(), own.end);
        mine = idx.subspan(static_cast<std::size_t>(lo - idx.begin()), static_cast<std::size_t>(hi - lo));
    }
    std::vector<float> out(mine.size() * dims);
    parallel_for(mine.size(), kSeedBlockRows, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) gather_row(d, mine[i], nullptr, out.data() + i * dims);
    });
    if (shard_rows == 0) return out;
    out = dist::allgather<float>(out);
    SLF_CHECK(out.size() == idx.size() * dims, "fetch_rows: {} values for {} rows", out.size(), idx.size());
    return out;
}

// The left-to-right sum, from 0, of every process's values concatenated in rank order.
double ordered_total(std::span<const double> mine) {
    const std::vector<double> all = dist::world().distributed() ? dist::allgather<double>(mine) : std::vector<double>(mine.begin(), mine.end());
    double total = 0;
    for (double v : all) total += v;
    return total;
}

// Energy sum ||x||^2 (in blocks of kAssignBlockRows rows, added in block order over all
// processes) and the largest |x_j| of a stage's rows, from each process's rows `mine`.
struct StageMoments {
    double energy = 0;
    double bound = 0;
    std::vector<float> row_bound;  // per row of `mine`: its largest |x_j|
};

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

// Assigns this process's rows (`mine`, the stage's rows from `first` on) and sets the total
// error to the stage's, the block errors added in block order over all processes, as
// assign_rows adds them on one process.
// With `find`: also each row's `candidates` clusters of least error (assign_rows_finding); with
// `among`: only among those (assign_rows_among).
void assign_local(const FitData& mine, const LocalPcaModel& model, Assignment& a, std::size_t candidates = 0,
                  std::uint32_t* find = nullptr, const std::uint32_t* among = nullptr) {
    if (mine.rows.empty()) {
        a.cluster.clear(), a.weights.clear(), a.error.clear();
    } else if (among) {
        assign_rows_among(mine, model, candidates, among, a);
    } else {
        assign_rows_finding(mine, model, a, find ? candidates : 0, find);
    }
    if (!dist::world().distributed()) return;
    const std::size_t n = mine.rows.size();
    std::vector<double> block_error((n + kAssignBlockRows - 1) / kAssignBlockRows, 0.0);
    for (std::size_t b = 0; b < block_error.size(); ++b) {
        double sum = 0;
        for (std::size_t r = b * kAssignBlockRows; r < std::min(n, (b + 1) * kAssignBlockRows); ++r) sum += a.error[r];
        block_error[b] = sum;
    }
    a.total_error = ordered_total(block_error);
}

// 2^e with which the values of a fixed-point sum whose terms total at most `bound` in
// magnitude are counted: the sum then stays below 2^61 (int64 with room for rounding).
int fixed_point_exponent(double bound) {
    return bound > 0 && std::isfinite(bound) ? std::ilogb(bound) + 1 - 61 : 0;
}

// v / 2^e (scale = 2^-e, so the product is exact) rounded half away from zero, as an int64 in
// two's complement (the sums wrap modulo 2^64 like the int64 sums they stand for).
inline std::uint64_t to_fixed(double v, double scale) {
    const double x = v * scale;
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(x >= 0 ? x + 0.5 : x - 0.5));
}
// The int64 q as a double times `scale` (= 2^e).
inline double from_fixed(std::uint64_t q, double scale) { return static_cast<double>(static_cast<std::int64_t>(q)) * scale; }

// The model fitted to the clustering `cluster` of this process's rows `mine` (the stage's rows
// [first, first + mine.rows.size()), first a multiple of shard_rows), from the fixed-point
// statistics of every process's rows. `stage_rows` and `moments` (the largest |x_j| of the
// stage and of each of this process's rows) size the fixed-point scales. Clusters without rows keep the mean and basis of
// `previous` (if given) or get a zero mean and unit basis. `counts` (if given): the rows per
// cluster over all processes.
LocalPcaModel fit_local(const FitData& mine, std::size_t first, std::size_t shard_rows, std::size_t stage_rows,
                        const StageMoments& moments, const std::vector<std::uint32_t>& cluster, int clusters, int components,
                        const LocalPcaModel* previous, std::size_t scatter_bytes, std::vector<std::uint64_t>* counts = nullptr) {
    single_threaded_blas();
    const std::size_t n = mine.rows.size(), dims = mine.dims();
    SLF_CHECK(cluster.size() == n && clusters >= 1 && components >= 0 && static_cast<std::size_t>(components) <= dims);
    SLF_CHECK(shard_rows > 0 && (n == 0 || first % shard_rows == 0) && moments.row_bound.size() == n);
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

    // The batches: consecutive rows of one cluster within one shard, at most kSyrkRows. Each
    // batch's float and double partials depend only on its rows, so on no process count; they
    // enter the sums in fixed point.
    auto batch_end = [&](std::size_t c, std::size_t o) {
        const std::size_t shard = (first + order[o]) / shard_rows, last = std::min(start[c + 1], o + kSyrkRows);
        std::size_t e = o + 1;
        while (e < last && (first + order[e]) / shard_rows == shard) ++e;
        return e;
    };

    // Counts, sums and largest |x_j| per cluster. A batch's sum counts as round(sum / 2^es):
    // with every |x_j| <= bound, a sum over all the stage's rows stays below 2^61.
    const int es = fixed_point_exponent(double(stage_rows) * moments.bound);
    const double to_es = std::ldexp(1.0, -es);
    const std::size_t w1 = 1 + dims;
    std::vector<std::uint64_t> first_moments(C * w1, 0);
    std::vector<double> cluster_bound(C, 0.0);
    parallel_for(C, 1, [&](std::size_t c0, std::size_t c1) {
        std::vector<float> row(dims);
        std::vector<double> part(dims);
        for (std::size_t c = c0; c < c1; ++c) {
            std::uint64_t* m = first_moments.data() + c * w1;
            m[0] = start[c + 1] - start[c];
            float largest = 0;
            for (std::size_t o = start[c]; o < start[c + 1];) {
                const std::size_t e = batch_end(c, o);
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
    if (counts) {
        counts->resize(C);
        for (std::size_t c = 0; c < C; ++c) (*counts)[c] = first_moments[c * w1];
    }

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
            mean[j] = count > 0 ? static_cast<float>(from_fixed(first_moments[c * w1 + 1 + j], std::ldexp(1.0, es)) / static_cast<double>(count))
                                : (previous ? previous->mean_of(static_cast<int>(c))[j] : 0.0f);
    }
    if (K == 0) return model;

    // Scatter about the cluster's mean, upper triangle packed row by row. A shard's sum of its
    // batches' SSYRKs counts as round(p / 2^ec): |x_j - mu_j| <= 2 bound_c, so a cluster's sum
    // stays below count 4 bound_c^2 (8: room for the float rounding). Clusters go in groups
    // whose scatter matrices fit scatter_bytes (a fixed grouping: every process the same; the
    // result does not depend on it).
    const std::size_t packed = dims * (dims + 1) / 2;
    const std::size_t group = std::clamp<std::size_t>(scatter_bytes / (packed * 8), 1, C);
    std::vector<std::uint64_t> scatter(group * packed);
    std::vector<int> ec(C, 0);
    for (std::size_t c = 0; c < C; ++c)
        ec[c] = fixed_point_exponent(double(first_moments[c * w1]) * 8.0 * cluster_bound[c] * cluster_bound[c]);
    std::vector<float> bases;  // this process's clusters' bases, group after group
    for (std::size_t g0 = 0; g0 < C; g0 += group) {
        const std::size_t gn = std::min(group, C - g0);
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
                        const std::size_t e = batch_end(c, o);
                        std::size_t nb = 0;
                        for (; o < e; ++o, ++nb) {
                            if (o + kPrefetchRows < start[g0 + i1]) prefetch_row(mine, order[o + kPrefetchRows]);
                            gather_row(mine, order[o], nullptr, y.data() + nb * dims);
                            for (std::size_t j = 0; j < dims; ++j) y[nb * dims + j] -= mean[j];
                        }
                        cblas_ssyrk(CblasRowMajor, CblasUpper, CblasTrans, static_cast<int>(dims), static_cast<int>(nb), 1.0f,
                                    y.data(), static_cast<int>(dims), 0.0f, prod.data(), static_cast<int>(dims));
                        for (std::size_t i = 0; i < dims; ++i)
                            for (std::size_t j = i; j < dims; ++j) part[i * dims + j] += prod[i * dims + j];
                    }
                    std::size_t k = 0;
                    for (std::size_t i = 0; i < dims; ++i)
                        for (std::size_t j = i; j < dims; ++j) q[k++] += to_fixed(part[i * dims + j], to_ec);
                }
            }
        });
        dist::sum_in_place(std::span<std::uint64_t>(scatter.data(), gn * packed));

        // The top-K eigenvectors, the group's clusters split over the processes (and their
        // threads). Accumulated exactly, solved in float: the principal subspace is accurate to
        // float round-off. Only the top K eigenvectors are computed (LAPACK SSYEVR); Eigen's full
        // solver is the fallback should LAPACK fail.
        const dist::Range cr = dist::my_range(gn);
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
        if (dist::world().distributed()) {
            const float* mine_first = model.basis.data() + (g0 + cr.begin) * K * dims;
            bases.insert(bases.end(), mine_first, mine_first + cr.size() * K * dims);
        }
    }
    if (dist::world().distributed()) {
        // Each process's bases, group by group: gather them all, then put them in cluster order.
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
    return model;
}

// k-means++ seeds (kmeans_pp_seeds) with their values: rows (indices into d.rows) and their
// values, restricted to the columns (clusters x dims floats). shard_rows as fetch_rows's (0:
// d holds every row on every process; otherwise collective).
struct SeedRows {
    std::vector<std::uint32_t> rows;
    std::vector<float> values;
};
SeedRows kmeans_pp(const FitData& d, int clusters, std::size_t sample_rows, std::uint64_t seed, std::size_t shard_rows);

}  // namespace

RowRange fit_rows_of(std::size_t n, std::size_t shard_rows, int rank, int size) {
    SLF_CHECK(shard_rows > 0 && size > 0 && rank >= 0 && rank < size);
    const std::size_t shards = (n + shard_rows - 1) / shard_rows;
    // The shard boundary nearest to r n / size (r = size: the end), in integers.
    auto boundary = [&](int r) {
        if (r >= size) return shards;
        const std::uint64_t unit = static_cast<std::uint64_t>(size) * shard_rows;
        return std::min<std::size_t>(shards, static_cast<std::size_t>((static_cast<std::uint64_t>(r) * n + unit / 2) / unit));
    };
    return {std::min(n, boundary(rank) * shard_rows), std::min(n, boundary(rank + 1) * shard_rows)};
}

RowRange local_rows_of_fit(std::size_t n, std::size_t shard_rows) {
    return fit_rows_of(n, shard_rows, dist::world().rank, dist::world().size);
}

Assignment assign_rows_shared(const FitData& d, const LocalPcaModel& model) {
    SLF_CHECK(d.holds_all(), "assign_rows_shared: data holding every row");
    Assignment a;
    if (!dist::world().distributed()) {
        assign_rows(d, model, a);
        return a;
    }
    const std::size_t n = d.rows.size();
    const dist::Range blocks = dist::my_range((n + kAssignBlockRows - 1) / kAssignBlockRows);
    assign_local(slice_rows(d, {std::min(n, blocks.begin * kAssignBlockRows), std::min(n, blocks.end * kAssignBlockRows)}), model, a);
    a.cluster = dist::allgather<std::uint32_t>(a.cluster);
    a.weights = dist::allgather<float>(a.weights);
    a.error = dist::allgather<double>(a.error);
    SLF_CHECK(a.cluster.size() == n && a.error.size() == n);
    return a;
}

LocalPcaModel fit_clusters(const FitData& d, const std::vector<std::uint32_t>& cluster, int clusters,
                           int components, const LocalPcaModel* previous) {
    SLF_CHECK(!dist::world().distributed(), "fit_clusters: one process only (the fit's processes use fit_local)");
    const std::size_t n = d.rows.size();
    return fit_local(d, 0, std::max<std::size_t>(n, 1), n, stage_moments(d), cluster, clusters, components, previous,
                     FitOptions::kScatterBytes);
}

std::vector<std::uint32_t> kmeans_pp_seeds(const FitData& d, int clusters, std::size_t sample_rows, std::uint64_t seed) {
    return kmeans_pp(d, clusters, sample_rows, seed, 0).rows;  // data holding every row
}

namespace {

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

// The stage rows of the `take` largest errors over all processes (ties: the lower row), largest
// first; `error` holds this process's rows, the stage's rows from `first` on.
std::vector<std::uint64_t> rows_of_largest_error(const std::vector<double>& error, std::size_t first, std::size_t take) {
    auto before = [](double ea, std::uint64_t a, double eb, std::uint64_t b) { return ea != eb ? ea > eb : a < b; };
    std::vector<std::uint32_t> local(error.size());
    std::iota(local.begin(), local.end(), 0u);
    const std::size_t mine = std::min(take, local.size());
    std::partial_sort(local.begin(), local.begin() + static_cast<std::ptrdiff_t>(mine), local.end(),
                      [&](std::uint32_t a, std::uint32_t b) { return before(error[a], a, error[b], b); });
    std::vector<double> errors(mine);
    std::vector<std::uint64_t> rows(mine);
    for (std::size_t i = 0; i < mine; ++i) errors[i] = error[local[i]], rows[i] = first + local[i];
    if (!dist::world().distributed()) return rows;
    errors = dist::allgather<double>(errors);
    rows = dist::allgather<std::uint64_t>(rows);
    std::vector<std::size_t> at(rows.size());
    std::iota(at.begin(), at.end(), std::size_t(0));
    const std::size_t keep = std::min(take, at.size());
    std::partial_sort(at.begin(), at.begin() + static_cast<std::ptrdiff_t>(keep), at.end(),
                      [&](std::size_t a, std::size_t b) { return before(errors[a], rows[a], errors[b], rows[b]); });
    std::vector<std::uint64_t> out(keep);
    for (std::size_t i = 0; i < keep; ++i) out[i] = rows[at[i]];
    return out;
}

// --- the schedule --------------------------------------------------------------------------

// One stage: the rows it fits (indices into the full FitData's rows; empty with `all`) and its
// iteration limit.
struct Stage {
    std::vector<std::uint32_t> pick;
    bool all = false;
    bool reduced = false;  // fits in the reduced warm start's span
    bool among = false;    // reassigns among each row's candidates (FitOptions::candidates)
    // The last stage, of no iterations, after a stage among candidates: its one reassignment, in
    // all dimensions, is among that stage's candidates too.
    bool among_carried = false;
    int max_iterations = 0;
};

// Rows of a subsample stage, contiguous (rows x dims floats), on every process: the rows picked,
// restricted to the columns (picked_data; fetched from the processes that hold them when the
// data is sharded), or in the reduced coordinates (reduced_rows). The stage's iterations then
// read them in order instead of gathering scattered rows of the whole SLF; copied, the values and
// their order are those of the rows picked, so every sum, and the fit, is the same as over the
// rows in place.
struct StageData {
    std::vector<float> values;
    FitData fit;  // over `values`: columns 0..dims-1, rows 0..n-1
    // Sizes `values` for n rows of `dims` floats and points `fit` at them.
    void resize(std::size_t n, std::size_t dims) {
        values.resize(n * dims);
        fit.data = values.data();
        fit.stride = dims;
        fit.columns.resize(dims);
        std::iota(fit.columns.begin(), fit.columns.end(), 0u);
        fit.rows.resize(n);
        std::iota(fit.rows.begin(), fit.rows.end(), 0u);
    }
};

// The rows `pick` (ascending indices into d.rows) of d; shard_rows as fetch_rows's.
std::unique_ptr<StageData> picked_data(const FitData& d, const std::vector<std::uint32_t>& pick, std::size_t shard_rows) {
    auto sub = std::make_unique<StageData>();
    sub->resize(pick.size(), d.dims());
    sub->values = fetch_rows(d, pick, shard_rows);
    sub->fit.data = sub->values.data();
    return sub;
}

// --- the reduced warm start (FitOptions::warm_start_residual) -------------------------------
// Every process computes the same span from the same rows (the subsample is known to all), in
// fixed blocks added in a fixed order: the result depends on neither the thread nor the
// process count.

// Rows per chunk of the second-moment sum (one task each; chunks added in order).
constexpr std::size_t kReduceChunkRows = 16 * kAssignBlockRows;

struct Reduction {
    int dims = 0;               // d: dimensions kept (0: no reduction)
    std::vector<float> basis;   // d x D, row-major: row j the j-th eigenvector (unit, descending)
};

// The span of the top eigenvectors of sum_r x_r x_r^T over `view`'s rows with a relative RMS
// residual of at most `residual`, at least `min_dims` of them; none when that keeps more than
// 3/4 of the dimensions.
Reduction warm_start_reduction(const FitData& view, double residual, int min_dims) {
    Reduction out;
    const std::size_t n = view.rows.size(), D = view.dims();
    if (residual <= 0 || n == 0 || D < 4 || D > FitOptions::kMaxReducedDims) return out;
    single_threaded_blas();
    // Chunks are summed in chunk order, a group of (thread count) chunks at a time: the partials
    // held at once are bounded, and the order of the sum does not depend on the group size.
    const std::size_t chunks = (n + kReduceChunkRows - 1) / kReduceChunkRows;
    const std::size_t group = static_cast<std::size_t>(std::max(1, hardware_threads()));
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(D), static_cast<Eigen::Index>(D));
    std::vector<std::vector<double>> part(std::min(group, chunks));
    for (std::size_t g0 = 0; g0 < chunks; g0 += group) {
        const std::size_t g1 = std::min(chunks, g0 + group);
        parallel_for(g1 - g0, 1, [&](std::size_t c0, std::size_t c1) {
            // In double: the eigenvalues that decide the residual are a small fraction of the
            // largest, below a float product's rounding.
            std::vector<float> row(D);
            std::vector<double> x(kAssignBlockRows * D);
            for (std::size_t c = g0 + c0; c < g0 + c1; ++c) {
                std::vector<double>& p = part[c - g0];
                p.assign(D * D, 0.0);
                const std::size_t end = std::min(n, (c + 1) * kReduceChunkRows);
                for (std::size_t r0 = c * kReduceChunkRows; r0 < end; r0 += kAssignBlockRows) {
                    const std::size_t nb = std::min(end, r0 + kAssignBlockRows) - r0;
                    for (std::size_t r = 0; r < nb; ++r) {
                        gather_row(view, r0 + r, nullptr, row.data());
                        std::copy(row.begin(), row.end(), x.begin() + static_cast<std::ptrdiff_t>(r * D));
                    }
                    cblas_dsyrk(CblasRowMajor, CblasUpper, CblasTrans, static_cast<int>(D), static_cast<int>(nb), 1.0,
                                x.data(), static_cast<int>(D), 1.0, p.data(), static_cast<int>(D));
                }
            }
        });
        for (std::size_t c = g0; c < g1; ++c)
            for (std::size_t i = 0; i < D; ++i)
                for (std::size_t j = i; j < D; ++j) m(Eigen::Index(i), Eigen::Index(j)) += part[c - g0][i * D + j];
    }
    m = m.selfadjointView<Eigen::Upper>();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m);  // ascending eigenvalues
    if (es.info() != Eigen::Success) return out;
    const Eigen::VectorXd& ev = es.eigenvalues();
    double total = 0;
    for (Eigen::Index i = 0; i < ev.size(); ++i) total += std::max(ev(i), 0.0);
    if (!(total > 0)) return out;
    // The fewest top eigenvectors whose complement holds at most residual^2 of the energy.
    std::size_t keep = D;
    double dropped = 0;
    for (std::size_t i = 0; i < D; ++i) {
        dropped += std::max(ev(Eigen::Index(i)), 0.0);
        if (dropped > residual * residual * total) break;
        keep = D - 1 - i;
    }
    keep = std::max(keep, static_cast<std::size_t>(std::max(min_dims, 1)));
    if (4 * keep > 3 * D) return out;
    out.dims = static_cast<int>(keep);
    out.basis.resize(keep * D);
    for (std::size_t j = 0; j < keep; ++j)
        for (std::size_t i = 0; i < D; ++i)
            out.basis[j * D + i] = static_cast<float>(es.eigenvectors()(Eigen::Index(i), Eigen::Index(D - 1 - j)));
    return out;
}

// Every row of `view` in the reduced coordinates (y = G x, G = red.basis), contiguous
// (rows x d floats, in view's row order): fixed blocks of kAssignBlockRows rows, one SGEMM each.
std::unique_ptr<StageData> reduced_rows(const FitData& view, const Reduction& red) {
    single_threaded_blas();
    auto out = std::make_unique<StageData>();
    const std::size_t n = view.rows.size(), D = view.dims(), d = static_cast<std::size_t>(red.dims);
    out->resize(n, d);
    const std::size_t blocks = (n + kAssignBlockRows - 1) / kAssignBlockRows;
    parallel_for(blocks, 1, [&](std::size_t b0, std::size_t b1) {
        std::vector<float> x(kAssignBlockRows * D);
        for (std::size_t b = b0; b < b1; ++b) {
            const std::size_t r0 = b * kAssignBlockRows, nb = std::min(n, r0 + kAssignBlockRows) - r0;
            for (std::size_t r = 0; r < nb; ++r) gather_row(view, r0 + r, nullptr, x.data() + r * D);
            cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, static_cast<int>(nb), static_cast<int>(d), static_cast<int>(D),
                        1.0f, x.data(), static_cast<int>(D), red.basis.data(), static_cast<int>(D), 0.0f,
                        out->values.data() + r0 * d, static_cast<int>(d));
        }
    });
    return out;
}

// A model of the reduced coordinates as the same model in all D dimensions: mean G^T mu and
// bases G^T b (still orthonormal: G's rows are).
LocalPcaModel lifted(const LocalPcaModel& m, const Reduction& red, std::size_t D) {
    LocalPcaModel out;
    out.clusters = m.clusters, out.components = m.components, out.dims = static_cast<int>(D);
    const std::size_t d = static_cast<std::size_t>(red.dims), vectors = static_cast<std::size_t>(m.clusters) * (1 + m.components);
    out.mean.resize(static_cast<std::size_t>(m.clusters) * D);
    out.basis.resize(static_cast<std::size_t>(m.clusters) * m.components * D);
    parallel_for(vectors, 16, [&](std::size_t v0, std::size_t v1) {
        std::vector<double> acc(D);
        for (std::size_t v = v0; v < v1; ++v) {
            const std::size_t c = v / (1 + m.components), k = v % (1 + m.components);
            const float* src = k == 0 ? m.mean_of(int(c)) : m.basis_of(int(c), int(k - 1));
            float* dst = k == 0 ? out.mean.data() + c * D : out.basis.data() + (c * m.components + (k - 1)) * D;
            std::fill(acc.begin(), acc.end(), 0.0);
            for (std::size_t j = 0; j < d; ++j)
                for (std::size_t i = 0; i < D; ++i) acc[i] += double(src[j]) * red.basis[j * D + i];
            for (std::size_t i = 0; i < D; ++i) dst[i] = static_cast<float>(acc[i]);
        }
    });
    return out;
}

// The iteration state between two iterations of a stage. After an accepted iteration (and at
// the start of a stage with a model) `current` is exactly assign_rows(stage rows, model) and
// prev_error its total error: a checkpoint needs only the model.
struct FitState {
    LocalPcaModel model;
    bool have_model = false;
    Assignment current;
    double prev_error = std::numeric_limits<double>::infinity();
};

// --- checkpoints (docs/file-formats.md, "Compression checkpoints") --------------------------

constexpr char kFitCheckpointMagic[8] = {'S', 'L', 'F', 'F', 'I', 'T', 'C', '1'};
constexpr std::size_t kMaxCheckpointReports = 1 << 20;

std::uint64_t mix64(std::uint64_t h, std::uint64_t v) {
    h ^= v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    h ^= h >> 31;
    h *= 0xbf58476d1ce4e5b9ull;
    return h ^ (h >> 29);
}

template <class T>
std::uint64_t mix_bits(std::uint64_t h, const T& v) {
    static_assert(sizeof(T) <= 8);
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof(T));
    return mix64(h, bits);
}

// A digest of everything the fit's result depends on: the values of every row (in the fit's
// columns), the rows, the columns and the options. Blocks (kFitChunkRows rows, also ended at
// every shard's end) are digested in parallel, each process its rows of the fit, and combined in
// block order: the digest depends on neither the thread nor the process count. Collective.
std::uint64_t fit_identity(const FitData& d, const FitOptions& o) {
    const std::size_t n = d.rows.size(), dims = d.dims();
    // The blocks' first rows, all processes' (the grid of kFitChunkRows and of shard_rows), and
    // this process's blocks [mine_begin, mine_end).
    std::vector<std::size_t> starts;
    for (std::size_t s0 = 0; s0 < n; s0 += o.shard_rows)
        for (std::size_t r = s0; r < std::min(n, s0 + o.shard_rows); r = (r / kFitChunkRows + 1) * kFitChunkRows)
            starts.push_back(r);
    const std::size_t blocks = starts.size();
    starts.push_back(n);
    const RowRange own = local_rows_of_fit(n, o.shard_rows);
    const std::size_t mine_begin = static_cast<std::size_t>(std::lower_bound(starts.begin(), starts.end() - 1, own.begin) - starts.begin());
    const std::size_t mine_end = static_cast<std::size_t>(std::lower_bound(starts.begin(), starts.end() - 1, own.end) - starts.begin());
    std::vector<std::uint64_t> part(mine_end - mine_begin, 0);
    parallel_for(part.size(), 1, [&](std::size_t b0, std::size_t b1) {
        std::vector<float> row(dims);
        for (std::size_t b = mine_begin + b0; b < mine_begin + b1; ++b) {
            std::uint64_t h = 0x6a09e667f3bcc909ull ^ b;
            for (std::size_t r = starts[b]; r < std::min(n, starts[b + 1]); ++r) {
                gather_row(d, r, nullptr, row.data());
                std::uint64_t acc = d.rows[r];
                for (std::size_t j = 0; j + 1 < dims; j += 2) {
                    std::uint32_t a, c;
                    std::memcpy(&a, &row[j], 4);
                    std::memcpy(&c, &row[j + 1], 4);
                    acc = (acc ^ ((std::uint64_t(a) << 32) | c)) * 0x100000001b3ull + 0x9e3779b97f4a7c15ull;
                }
                if (dims % 2) acc = mix_bits(acc, row[dims - 1]);
                h = mix64(h, acc);
            }
            part[b - mine_begin] = h;
        }
    });
    if (dist::world().distributed()) part = dist::allgather<std::uint64_t>(part);
    SLF_CHECK(part.size() == blocks, "fit identity: {} of {} blocks", part.size(), blocks);
    std::uint64_t h = mix64(0x243f6a8885a308d3ull, n);
    for (auto p : part) h = mix64(h, p);
    for (auto c : d.columns) h = mix64(h, c);
    h = mix64(h, static_cast<std::uint64_t>(o.clusters));
    h = mix64(h, static_cast<std::uint64_t>(o.components));
    h = mix64(h, o.seed);
    h = mix64(h, static_cast<std::uint64_t>(o.max_iterations));
    h = mix_bits(h, o.tolerance);
    h = mix64(h, o.seed_rows);
    h = mix64(h, o.warm_start_rows);
    h = mix64(h, static_cast<std::uint64_t>(o.warm_start_max_iterations));
    h = mix64(h, static_cast<std::uint64_t>(o.warm_start_growth));
    h = mix64(h, static_cast<std::uint64_t>(o.final_max_iterations));
    h = mix64(h, static_cast<std::uint64_t>(o.reduced_max_iterations));
    h = mix64(h, static_cast<std::uint64_t>(o.candidates));
    h = mix_bits(h, o.stable_fraction);
    h = mix_bits(h, o.warm_start_residual);
    h = mix64(h, o.shard_rows);
    h = mix64(h, o.initial_assignment.size());
    for (auto c : o.initial_assignment) h = mix64(h, c);
    return h;
}

struct FitCheckpoint {
    std::uint64_t identity = 0;
    std::uint32_t stage = 0;      // the stage to continue; == stage count: the fit is finished
    std::uint32_t iteration = 0;  // iterations of that stage already done
    LocalPcaModel model;
    // Within a stage that reassigns among candidates (Stage::among, iteration > 0), or at the
    // start of the last stage that reassigns among its candidates (Stage::among_carried): that
    // stage's first model, from which the candidates follow (in that stage's dimensions).
    std::optional<LocalPcaModel> stage_model;
    std::vector<IterationReport> reports;  // every finished iteration, all stages, in order
};

template <class T>
void put(std::string& out, const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

std::uint64_t bytes_digest(const char* p, std::size_t n) {
    std::uint64_t h = 1469598103934665603ull;
    for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<unsigned char>(p[i])) * 1099511628211ull;
    return h;
}

constexpr std::size_t kReportBytes = 4 + 4 + 8 + 8 + 8 + 8 + 8 + 8 + 8 + 8 + 1;
constexpr std::size_t kCheckpointHeaderBytes = 8 + 8 + 4 + 4 + 4 + 4 + 4 + 4;

void write_fit_checkpoint(const std::filesystem::path& path, const FitCheckpoint& c) {
    std::string out;
    out.reserve(kCheckpointHeaderBytes + (c.model.mean.size() + c.model.basis.size()) * 4 + c.reports.size() * kReportBytes + 8);
    out.append(kFitCheckpointMagic, 8);
    put(out, c.identity);
    put(out, c.stage);
    put(out, c.iteration);
    put(out, static_cast<std::int32_t>(c.model.clusters));
    put(out, static_cast<std::int32_t>(c.model.components));
    put(out, static_cast<std::int32_t>(c.model.dims));
    put(out, static_cast<std::uint32_t>(c.reports.size()));
    out.append(reinterpret_cast<const char*>(c.model.mean.data()), c.model.mean.size() * 4);
    out.append(reinterpret_cast<const char*>(c.model.basis.data()), c.model.basis.size() * 4);
    if (c.stage_model) {
        out.append(reinterpret_cast<const char*>(c.stage_model->mean.data()), c.stage_model->mean.size() * 4);
        out.append(reinterpret_cast<const char*>(c.stage_model->basis.data()), c.stage_model->basis.size() * 4);
    }
    for (const auto& r : c.reports) {
        put(out, static_cast<std::int32_t>(r.iteration));
        put(out, static_cast<std::int32_t>(r.stage));
        put(out, r.error);
        put(out, r.relative_rms);
        put(out, static_cast<std::uint64_t>(r.moved));
        put(out, static_cast<std::uint64_t>(r.reseeded));
        put(out, r.seconds);
        put(out, r.seconds_fit);
        put(out, r.seconds_assign);
        put(out, static_cast<std::uint64_t>(r.rows));
        put(out, static_cast<std::uint8_t>(r.accepted ? 1 : 0));
    }
    put(out, bytes_digest(out.data(), out.size()));
    ensure_parent_directory(path);
    write_file_atomic(path, out);
}

// The checkpoint at `path` if it is intact and for this identity and shape; otherwise nothing
// (a message says why when a file was there). stage_dims[s]: the dimensions of the model with
// which stage s continues (s = stage count: the finished fit's). A stage's iteration limit is never
// reached in a checkpoint: the writer moves to the next stage at it.
std::optional<FitCheckpoint> read_fit_checkpoint(const std::filesystem::path& path, std::uint64_t identity, int clusters,
                                                 int components, const std::vector<Stage>& stages,
                                                 const std::vector<std::size_t>& stage_dims) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return std::nullopt;
    auto discard = [&](const char* why) -> std::optional<FitCheckpoint> {
        progress_message(fmt::format("{}: checkpoint {}; starting over", path.string(), why));
        return std::nullopt;
    };
    const std::size_t stage_count = stage_dims.size() - 1;
    auto model_bytes = [&](std::size_t dims) { return static_cast<std::size_t>(clusters) * dims * (1 + static_cast<std::size_t>(components)) * 4; };
    auto fixed_bytes = [&](std::size_t dims) { return kCheckpointHeaderBytes + model_bytes(dims) + 8; };
    const std::size_t smallest = fixed_bytes(*std::min_element(stage_dims.begin(), stage_dims.end()));
    const std::size_t largest = fixed_bytes(*std::max_element(stage_dims.begin(), stage_dims.end())) +
                                model_bytes(*std::max_element(stage_dims.begin(), stage_dims.end()));
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (ec || size < smallest || size > largest + kMaxCheckpointReports * kReportBytes) return discard("of another size");
    std::ifstream in(path, std::ios::binary);
    std::string bytes(static_cast<std::size_t>(size), '\0');
    if (!in.read(bytes.data(), static_cast<std::streamsize>(size))) return discard("unreadable");
    std::uint64_t sum = 0;
    std::memcpy(&sum, bytes.data() + size - 8, 8);
    if (std::memcmp(bytes.data(), kFitCheckpointMagic, 8) != 0 || sum != bytes_digest(bytes.data(), bytes.size() - 8))
        return discard("damaged");
    std::size_t at = 8;
    auto get = [&](auto& v) {
        std::memcpy(&v, bytes.data() + at, sizeof v);
        at += sizeof v;
    };
    FitCheckpoint c;
    std::int32_t cl = 0, co = 0, di = 0;
    std::uint32_t count = 0;
    get(c.identity);
    get(c.stage);
    get(c.iteration);
    get(cl);
    get(co);
    get(di);
    get(count);
    if (c.identity != identity || cl != clusters || co != components) return discard("is for other data or settings");
    if (c.stage > stage_count) return discard("damaged");
    // Iterations done within the stage to continue: below its limit, none once the fit is finished
    // (a stage resumed at its limit would hand the next stage a model it never lifted: fuzz_fit_checkpoint).
    if (c.stage < stage_count ? c.iteration > 0 && static_cast<std::int64_t>(c.iteration) >= stages[c.stage].max_iterations
                              : c.iteration != 0)
        return discard("damaged");
    const std::size_t dims = stage_dims[c.stage];
    if (di != static_cast<std::int32_t>(dims)) return discard("is for other data or settings");
    const bool with_stage_model =
        c.stage < stage_count && ((stages[c.stage].among && c.iteration > 0) || (stages[c.stage].among_carried && c.stage > 0));
    const std::size_t stage_model_dims = with_stage_model && stages[c.stage].among_carried ? stage_dims[c.stage - 1] : dims;
    if (size != fixed_bytes(dims) + (with_stage_model ? model_bytes(stage_model_dims) : 0) + std::uintmax_t(count) * kReportBytes)
        return discard("damaged");
    auto get_model = [&](LocalPcaModel& m, std::size_t model_dims) {
        m.clusters = clusters, m.components = components, m.dims = static_cast<int>(model_dims);
        m.mean.resize(static_cast<std::size_t>(clusters) * model_dims);
        m.basis.resize(static_cast<std::size_t>(clusters) * components * model_dims);
        std::memcpy(m.mean.data(), bytes.data() + at, m.mean.size() * 4);
        at += m.mean.size() * 4;
        std::memcpy(m.basis.data(), bytes.data() + at, m.basis.size() * 4);
        at += m.basis.size() * 4;
        for (float v : m.mean)
            if (!std::isfinite(v)) return false;
        for (float v : m.basis)
            if (!std::isfinite(v)) return false;
        return true;
    };
    if (!get_model(c.model, dims)) return discard("damaged");
    if (with_stage_model && !get_model(c.stage_model.emplace(), stage_model_dims)) return discard("damaged");
    c.reports.resize(count);
    for (auto& r : c.reports) {
        std::int32_t it = 0, st = 0;
        std::uint64_t moved = 0, reseeded = 0, rows = 0;
        std::uint8_t accepted = 0;
        get(it), get(st), get(r.error), get(r.relative_rms), get(moved), get(reseeded), get(r.seconds), get(r.seconds_fit),
            get(r.seconds_assign), get(rows), get(accepted);
        if (st < 0 || static_cast<std::size_t>(st) >= stage_count) return discard("damaged");
        r.iteration = it, r.stage = st, r.moved = moved, r.reseeded = reseeded, r.rows = rows, r.accepted = accepted != 0;
    }
    return c;
}

}  // namespace

void remove_fit_checkpoint(const std::filesystem::path& checkpoint) {
    if (checkpoint.empty()) return;
    std::error_code ec;
    std::filesystem::remove(checkpoint, ec);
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
    if (options.candidates < 0 || static_cast<std::size_t>(options.candidates) > FitOptions::kMaxCandidates)
        throw Error("local PCA", fmt::format("0 to {} candidate clusters per row", FitOptions::kMaxCandidates), std::to_string(options.candidates));
    if (options.shard_rows == 0 || options.shard_rows % kAssignBlockRows != 0)
        throw Error("local PCA", fmt::format("rows per shard a positive multiple of {}", kAssignBlockRows), std::to_string(options.shard_rows));
    if (!options.initial_assignment.empty()) {
        if (options.initial_assignment.size() != n)
            throw Error("local PCA", fmt::format("an initial assignment of {} rows", n),
                        fmt::format("{} rows", options.initial_assignment.size()));
        for (auto c : options.initial_assignment)
            if (c >= static_cast<std::uint32_t>(C))
                throw Error("local PCA", fmt::format("initial cluster indices below {}", C), fmt::format("index {}", c));
    }

    FitResult result;
    // This process's rows of the last stage (all rows), and their moments over all processes.
    const RowRange all_local = local_rows_of_fit(n, options.shard_rows);
    SLF_CHECK(all_local.size() == 0 || (d.held_begin <= all_local.begin && all_local.end <= d.held_end),
              "local PCA: rows {} to {} of the fit, {} to {} held", all_local.begin, all_local.end, d.held_begin, d.held_end);
    const FitData d_local = slice_rows(d, all_local);
    const StageMoments all_moments = stage_moments(d_local);
    result.data_energy = all_moments.energy;
    const std::size_t sample_rows = options.seed_rows > 0
                                        ? options.seed_rows
                                        : std::max(FitOptions::kSeedRowsPerCluster * static_cast<std::size_t>(C),
                                                   FitOptions::kMinSeedRows);

    // The schedule: warm-start stages on nested random subsamples (drawn without replacement,
    // deterministic for the seed; not strided, which could alias with periodic structure), then
    // all rows.
    std::vector<Stage> stages;
    const std::size_t warm = options.warm_start_rows;
    const int sub_iterations = options.warm_start_max_iterations > 0 ? options.warm_start_max_iterations : options.max_iterations;
    if (options.initial_assignment.empty() && warm > 0 && n > 2 * warm && static_cast<std::size_t>(C) <= warm) {
        SplitMix64 rng{options.seed ^ 0x5bd1e995u};
        std::vector<std::uint32_t> perm(n);
        std::iota(perm.begin(), perm.end(), 0u);
        std::size_t drawn = 0;
        for (std::size_t size = warm; 2 * size < n;) {
            for (; drawn < size; ++drawn) std::swap(perm[drawn], perm[drawn + rng.below(n - drawn)]);
            Stage s;
            s.pick.assign(perm.begin(), perm.begin() + static_cast<std::ptrdiff_t>(size));
            std::sort(s.pick.begin(), s.pick.end());
            s.max_iterations = sub_iterations;
            stages.push_back(std::move(s));
            if (options.warm_start_growth < 2) break;
            size *= static_cast<std::size_t>(options.warm_start_growth);
        }
    }
    const bool warm_started = !stages.empty();
    if (warm_started && options.reduced_max_iterations > 0 && options.warm_start_residual > 0) {
        Stage all;  // in the reduced span: dropped below when there is no reduction
        all.all = true;
        all.reduced = true;
        all.among = options.candidates > 0;
        all.max_iterations = options.reduced_max_iterations;
        stages.push_back(std::move(all));
    }
    {
        Stage all;
        all.all = true;
        all.max_iterations = !warm_started ? options.max_iterations
                             : options.final_max_iterations > 0 ? options.final_max_iterations
                             : options.final_max_iterations < 0 ? 0  // none: the stages before give the model
                                                                : options.max_iterations;
        stages.push_back(std::move(all));
    }
    // Rows of d beyond this process's are fetched from their holders when any process holds only
    // its shards (fetch_rows): decided alike on every process.
    const bool sharded = dist::world().distributed() && dist::max(d.holds_all() ? 0.0 : 1.0) > 0;
    const std::size_t d_shards = sharded ? options.shard_rows : 0;
    // The first subsample's rows (kept for its stage), and the reduced warm start's span from them.
    std::unique_ptr<StageData> first_picked;
    if (stages.size() > 1) first_picked = picked_data(d, stages[0].pick, d_shards);
    Reduction reduction;
    if (first_picked && options.warm_start_residual > 0)
        reduction = warm_start_reduction(first_picked->fit, options.warm_start_residual, K + 1);
    result.warm_start_dims = reduction.dims;
    if (reduction.dims == 0)
        stages.erase(std::remove_if(stages.begin(), stages.end(), [](const Stage& s) { return s.all && s.reduced; }), stages.end());
    for (std::size_t s = 0; s + 1 < stages.size(); ++s) stages[s].reduced = reduction.dims > 0;
    if (stages.size() >= 2 && stages[stages.size() - 2].among && stages.back().max_iterations == 0) stages.back().among_carried = true;
    result.stages.resize(stages.size());
    std::vector<std::size_t> stage_dims(stages.size() + 1, dims);
    for (std::size_t s = 0; s < stages.size(); ++s)
        if (stages[s].reduced) stage_dims[s] = static_cast<std::size_t>(reduction.dims);

    // Resume from a checkpoint, if there is one for this fit.
    std::uint64_t identity = 0;
    std::optional<FitCheckpoint> resume;
    std::vector<IterationReport> reports;
    if (!options.checkpoint.empty()) {
        const auto t0 = std::chrono::steady_clock::now();
        identity = fit_identity(d, options);
        resume = read_fit_checkpoint(options.checkpoint, identity, C, K, stages, stage_dims);
        result.seconds_checkpoint += seconds_since(t0);
    }
    auto save = [&](std::uint32_t stage, std::uint32_t iteration, const LocalPcaModel& model,
                    const std::optional<LocalPcaModel>& stage_model) {
        if (options.checkpoint.empty() || !dist::world().is_root()) return;  // mpirun: the root writes it
        const auto t0 = std::chrono::steady_clock::now();
        FitCheckpoint c;
        c.identity = identity;
        c.stage = stage;
        c.iteration = iteration;
        c.model = model;
        if (stage < stages.size() && ((stages[stage].among && iteration > 0) || stages[stage].among_carried)) c.stage_model = stage_model;
        c.reports = reports;
        write_fit_checkpoint(options.checkpoint, c);
        result.seconds_checkpoint += seconds_since(t0);
    };

    FitState state;
    std::vector<std::uint32_t> carried_top;  // a stage among candidates' candidates, for the last stage (among_carried)
    std::size_t first_stage = 0;
    int first_iteration = 0;
    if (resume) {
        reports = resume->reports;
        result.resumed_iterations = reports.size();
        for (const auto& r : reports) ++result.stages[static_cast<std::size_t>(r.stage)].iterations;
        state.model = std::move(resume->model);
        state.have_model = true;
        first_stage = resume->stage;
        first_iteration = static_cast<int>(resume->iteration);
        progress_message(fmt::format("{}: resuming the fit after {} iterations", options.checkpoint.string(), reports.size()));
    }

    for (std::size_t s = first_stage; s < stages.size(); ++s) {
        const auto t_stage = std::chrono::steady_clock::now();
        const Stage& stage = stages[s];
        // The stage's rows: `view` holds all of them (seeding and re-seeding read it; sharded
        // data: through fetch_rows), `mine` this process's share (a subsample: every row of it
        // copied out contiguous, or in the reduced coordinates, on every process).
        const bool reduced = stage.reduced;
        std::unique_ptr<StageData> picked_owned;
        if (!stage.all) picked_owned = s == 0 && first_picked ? std::move(first_picked) : picked_data(d, stage.pick, d_shards);
        const FitData& picked = stage.all ? d : picked_owned->fit;
        const std::size_t sn = stage.all ? n : picked.rows.size();
        const RowRange lr = stage.all ? all_local : local_rows_of_fit(sn, options.shard_rows);
        // A reduced stage on all rows holds only this process's rows in the reduced coordinates
        // (`mine`); its `view` stays the data in all dimensions (re-seeding projects the rows).
        std::unique_ptr<StageData> reduced_view;
        if (reduced) reduced_view = reduced_rows(stage.all ? d_local : picked, reduction);
        const FitData& view = reduced && !stage.all ? reduced_view->fit : picked;
        const std::size_t view_shards = stage.all ? d_shards : 0;  // subsample views are whole on every process
        const FitData picked_mine = stage.all ? FitData{} : slice_rows(view, lr);
        const FitData& mine = stage.all ? (reduced ? reduced_view->fit : d_local) : picked_mine;
        const std::size_t stage_dims_now = reduced ? static_cast<std::size_t>(reduction.dims) : dims;
        StageMoments subsample_moments;
        if (!stage.all || reduced) subsample_moments = stage_moments(mine);
        const StageMoments& moments = stage.all && !reduced ? all_moments : subsample_moments;
        // Reported errors are those of the model in all dimensions: in a reduced stage, the
        // fit's error plus the rows' energy outside the span (`outside`).
        const double full_energy = !reduced       ? moments.energy
                                   : stage.all    ? all_moments.energy
                                                  : stage_moments(slice_rows(picked, lr)).energy;
        const double outside = reduced ? std::max(0.0, full_energy - moments.energy) : 0.0;
        const double energy = std::max(full_energy, std::numeric_limits<double>::min());

        // A reduced stage on all rows reassigns each row among its `candidates` clusters of least
        // error under the stage's first model (FitOptions::candidates), found by the exhaustive
        // reassignment that starts the stage.
        // The last stage after it (of no iterations) reassigns among the same candidates.
        const std::size_t candidates = stage.among || stage.among_carried
                                           ? std::min<std::size_t>(static_cast<std::size_t>(options.candidates), static_cast<std::size_t>(C))
                                           : 0;
        std::optional<LocalPcaModel> stage_model;  // the model the candidates follow from (checkpoints)
        std::vector<std::uint32_t> top;
        if (stage.among_carried && !(s == first_stage && resume)) top.swap(carried_top);
        top.resize(candidates * mine.rows.size());
        std::uint32_t* const find = candidates > 0 ? top.data() : nullptr;
        const std::uint32_t* const among = candidates > 0 ? top.data() : nullptr;
        int iteration0 = 0;
        if (stage.among_carried) {
            if (s == first_stage && resume) {  // the candidates again, from the stage before's first model on its rows
                SLF_CHECK(resume->stage_model.has_value(), "local PCA: a checkpoint without the previous stage's first model");
                stage_model = resume->stage_model;
                const std::unique_ptr<StageData> rows = reduced_rows(d_local, reduction);
                Assignment found;
                assign_local(rows->fit, *stage_model, found, candidates, find);
            }
            assign_local(mine, state.model, state.current, candidates, nullptr, among);
            state.prev_error = state.current.total_error;
        } else if (s == first_stage && resume) {
            iteration0 = first_iteration;
            if (candidates > 0 && iteration0 > 0) {  // the candidates of the stage's first model, then the model's assignment among them
                SLF_CHECK(resume->stage_model.has_value(), "local PCA: a checkpoint without the stage's first model");
                stage_model = resume->stage_model;
                assign_local(mine, *stage_model, state.current, candidates, find);
                assign_local(mine, state.model, state.current, candidates, nullptr, among);
            } else {
                assign_local(mine, state.model, state.current, candidates, find);
                if (candidates > 0) stage_model = state.model;
            }
            state.prev_error = state.current.total_error;
        } else if (state.have_model) {
            assign_local(mine, state.model, state.current, candidates, find);  // the previous stage's model on these rows
            if (candidates > 0) stage_model = state.model;
            state.prev_error = state.current.total_error;
        } else if (!options.initial_assignment.empty()) {
            state.current = Assignment{};
            state.current.cluster.assign(options.initial_assignment.begin() + static_cast<std::ptrdiff_t>(lr.begin),
                                         options.initial_assignment.begin() + static_cast<std::ptrdiff_t>(lr.end));
            // Errors only serve to re-seed empty clusters (rows of largest error first): use the
            // distance to the origin, computed only when some cluster starts empty.
            const std::size_t ln = lr.size();
            state.current.error.assign(ln, 0.0);
            std::vector<std::uint64_t> count(static_cast<std::size_t>(C), 0);
            for (auto c : state.current.cluster) ++count[c];
            dist::sum_in_place(count);
            if (std::find(count.begin(), count.end(), std::uint64_t(0)) != count.end())
                parallel_for(ln, kSeedBlockRows, [&](std::size_t b, std::size_t e) {
                    std::vector<float> row(dims);
                    for (std::size_t r = b; r < e; ++r) {
                        gather_row(mine, r, nullptr, row.data());
                        double acc = 0;
                        for (float v : row) acc += double(v) * v;
                        state.current.error[r] = acc;
                    }
                });
        } else {
            SLF_CHECK(view.dims() == stage_dims_now, "local PCA: seeding a stage of {} dimensions from {}", stage_dims_now, view.dims());
            const auto t0 = std::chrono::steady_clock::now();
            SeedRows seeds = kmeans_pp(view, C, sample_rows, options.seed, view_shards);
            LocalPcaModel seed_model;
            seed_model.clusters = C;
            seed_model.components = 0;
            seed_model.dims = static_cast<int>(stage_dims_now);
            seed_model.mean = std::move(seeds.values);
            SLF_CHECK(seed_model.mean.size() == static_cast<std::size_t>(C) * stage_dims_now);
            assign_local(mine, seed_model, state.current);
            result.seconds_seeding = seconds_since(t0);
        }

        bool stage_done = false;
        Assignment spare;
        for (int it = iteration0 + 1; it <= stage.max_iterations && !stage_done; ++it) {
            const auto t0 = std::chrono::steady_clock::now();
            std::vector<std::uint64_t> count;
            LocalPcaModel next = fit_local(mine, lr.begin, options.shard_rows, sn, moments, state.current.cluster, C, K,
                                           state.have_model ? &state.model : nullptr, options.scatter_bytes, &count);
            IterationReport rep;
            rep.seconds_fit = seconds_since(t0);
            // Empty clusters: re-seed each at a distinct row of largest current error. Not among
            // candidates (no row would have the new seed among its own): such a cluster keeps its
            // model, unused unless a later stage's iterations in all dimensions re-seed it.
            std::vector<int> empty;
            for (int c = 0; c < C && candidates == 0; ++c)
                if (count[static_cast<std::size_t>(c)] == 0) empty.push_back(c);
            if (!empty.empty()) {
                const std::vector<std::uint64_t> by_error = rows_of_largest_error(state.current.error, lr.begin, std::min(empty.size(), sn));
                // Their values, fetched in row order (sharded data: from the processes holding them).
                std::vector<std::uint32_t> ascending(by_error.begin(), by_error.end());
                std::sort(ascending.begin(), ascending.end());
                // (A reduced stage on all rows: its view is in all dimensions, the rows projected as its own.)
                const std::vector<float> values = view.dims() == stage_dims_now
                                                      ? fetch_rows(view, ascending, view_shards)
                                                      : reduced_rows(picked_data(view, ascending, view_shards)->fit, reduction)->values;
                const std::size_t sd = stage_dims_now;
                for (std::size_t i = 0; i < by_error.size(); ++i) {
                    const int c = empty[i];
                    const std::size_t at = static_cast<std::size_t>(
                        std::lower_bound(ascending.begin(), ascending.end(), static_cast<std::uint32_t>(by_error[i])) - ascending.begin());
                    std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(at * sd), sd,
                                next.mean.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(c) * sd));
                    for (int k = 0; k < K; ++k)
                        for (std::size_t j = 0; j < sd; ++j)
                            next.basis[(static_cast<std::size_t>(c) * K + k) * sd + j] = j == static_cast<std::size_t>(k) ? 1.0f : 0.0f;
                }
            }
            const auto t1 = std::chrono::steady_clock::now();
            Assignment& assigned = spare;  // its buffers are reused from iteration to iteration
            assign_local(mine, next, assigned, candidates, nullptr, among);
            rep.seconds_assign = seconds_since(t1);
            rep.iteration = it;
            rep.stage = static_cast<int>(s);
            rep.rows = sn;
            rep.error = assigned.total_error + outside;
            rep.relative_rms = std::sqrt(rep.error / energy);
            rep.reseeded = empty.size();
            std::uint64_t moved = 0;
            for (std::size_t r = 0; r < lr.size(); ++r) moved += assigned.cluster[r] != state.current.cluster[r];
            rep.moved = dist::sum(moved);
            rep.seconds = seconds_since(t0);
            if (state.have_model && assigned.total_error > state.prev_error) {
                rep.accepted = false;
                stage_done = true;
            } else {
                state.model = std::move(next);
                state.have_model = true;
                std::swap(state.current, assigned);
                const double before = state.prev_error + outside;
                const bool converged = rep.moved == 0 || rep.error <= 0 ||
                                       (std::isfinite(before) && before - rep.error <= options.tolerance * before) ||
                                       (options.stable_fraction > 0 && double(rep.moved) <= options.stable_fraction * double(sn));
                state.prev_error = state.current.total_error;
                stage_done = converged || it == stage.max_iterations;
            }
            reports.push_back(rep);
            ++result.stages[s].iterations;
            // The reduced stages' model, in all dimensions for the stage on all rows.
            if (stage_done && reduced && stage_dims[s + 1] != stage_dims_now) state.model = lifted(state.model, reduction, dims);
            if (stage_done) save(static_cast<std::uint32_t>(s + 1), 0, state.model, stage_model);
            else save(static_cast<std::uint32_t>(s), static_cast<std::uint32_t>(it), state.model, stage_model);
            if (on_iteration) {
                IterationReport tagged = rep;
                if (!stage.all) tagged.iteration = -rep.iteration;  // negative: warm-start iterations on a subsample
                on_iteration(tagged);
            }
        }
        if (stage.among) carried_top = std::move(top);
        result.stages[s].rows = sn;
        result.stages[s].seconds += seconds_since(t_stage);
    }
    if (first_stage == stages.size()) {  // resumed a finished fit: its assignment again
        assign_local(d_local, state.model, state.current);
        result.stages.back().rows = n;
    }
    if (dist::world().distributed()) {  // every process's rows, in row order
        state.current.cluster = dist::allgather<std::uint32_t>(state.current.cluster);
        state.current.weights = dist::allgather<float>(state.current.weights);
        state.current.error = dist::allgather<double>(state.current.error);
        SLF_CHECK(state.current.cluster.size() == n && state.current.error.size() == n);
    }
    for (const auto& r : reports)
        (stages[static_cast<std::size_t>(r.stage)].all ? result.iterations : result.warm_start_iterations).push_back(r);
    result.model = std::move(state.model);
    result.assignment = std::move(state.current);
    return result;
}

}  // namespace slf
