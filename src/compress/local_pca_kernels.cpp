// The inner loops of local PCA (local_pca_kernels.h).
#include "local_pca_kernels.h"

#include <algorithm>
#include <cstring>

namespace slf::local_pca {

// LAPACK's SSYEVR (MRRR; E. Anderson et al., 1999, "LAPACK Users' Guide"), as exported by
// OpenBLAS (LP64, gfortran calling convention: hidden string lengths last).
extern "C" void ssyevr_(const char* jobz, const char* range, const char* uplo, const int* n, float* a, const int* lda, const float* vl,
                        const float* vu, const int* il, const int* iu, const float* abstol, int* m, float* w, float* z, const int* ldz,
                        int* isuppz, float* work, const int* lwork, int* iwork, const int* liwork, int* info, std::size_t, std::size_t,
                        std::size_t);

bool top_eigenvectors(std::vector<float>& a, int dims, int k, std::vector<float>& vectors) {
    const char jobz = 'V', range = 'I', uplo = 'U';
    const int il = dims - k + 1, iu = dims, lda = dims;
    const float zero = 0.0f;
    int m = 0, info = 0, lwork = -1, liwork = -1, iwork_query = 0;
    float work_query = 0;
    std::vector<float> w(static_cast<std::size_t>(dims)), z(static_cast<std::size_t>(dims) * k);
    std::vector<int> isuppz(2 * static_cast<std::size_t>(k));
    ssyevr_(&jobz, &range, &uplo, &dims, a.data(), &lda, &zero, &zero, &il, &iu, &zero, &m, w.data(), z.data(), &lda, isuppz.data(),
            &work_query, &lwork, &iwork_query, &liwork, &info, 1, 1, 1);
    if (info != 0) return false;
    lwork = std::max(static_cast<int>(work_query), 26 * dims);
    liwork = std::max(iwork_query, 10 * dims);
    std::vector<float> work(static_cast<std::size_t>(lwork));
    std::vector<int> iwork(static_cast<std::size_t>(liwork));
    ssyevr_(&jobz, &range, &uplo, &dims, a.data(), &lda, &zero, &zero, &il, &iu, &zero, &m, w.data(), z.data(), &lda, isuppz.data(),
            work.data(), &lwork, iwork.data(), &liwork, &info, 1, 1, 1);
    if (info != 0 || m != k) return false;
    vectors.resize(static_cast<std::size_t>(dims) * k);
    for (int j = 0; j < k; ++j)  // ascending from LAPACK: reverse
        std::copy_n(z.data() + static_cast<std::size_t>(k - 1 - j) * dims, dims, vectors.data() + static_cast<std::size_t>(j) * dims);
    return true;
}

// The hot loops of the reassignment epilogue, compiled twice on x86-64 (AVX2+FMA and the
// baseline ISA, chosen at load time): both are elementwise over clusters or dimensions.
#if defined(__x86_64__) && defined(__GNUC__)
#define SLF_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define SLF_SIMD_CLONES
#endif

SLF_SIMD_CLONES
void cluster_errors(const float* __restrict q, const float* __restrict mean_norm, const float* __restrict bm, std::size_t C,
                    std::size_t K, float* __restrict e) {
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

SLF_SIMD_CLONES
double residual_energy(const float* __restrict x, const float* __restrict mu, const float* __restrict basis, const float* __restrict w,
                       std::size_t dims, std::size_t K, float* __restrict resid) {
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

// The least value by eight running minima, then its first position.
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
namespace {
inline float lanes_total(const V8& a) { return ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7])); }
}  // namespace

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

}  // namespace slf::local_pca
