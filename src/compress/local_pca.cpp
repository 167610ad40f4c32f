// Local PCA (references in slf/compress/local_pca.h): the reassignment of rows to a model
// (assign_rows, assign_rows_finding, assign_rows_among) and the one-process cluster fit
// (fit_clusters). The parts of the fit: local_pca_kernels.h (inner loops), local_pca_stats.h
// (fixed-point statistics and the cluster fit), kmeans_seeding.h, local_pca_distributed.h (the
// rows of every process), warm_start_reduction.h, fit_checkpoint.h and local_pca_schedule.h
// (the stages and fit_local_pca).
#include "slf/compress/local_pca.h"

#include "local_pca_kernels.h"
#include "local_pca_stats.h"
#include "slf/core/blas.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/dist/dist.h"

#include <cblas.h>

#include <algorithm>

namespace slf {

namespace {

using local_pca::cluster_errors;
using local_pca::first_least;
using local_pca::gather_row;
using local_pca::least_among;
using local_pca::least_clusters;
using local_pca::residual_energy;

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
    const std::vector<float>&centre = cm.centre, &centred_mean = cm.mean, &mean_norm = cm.mean_norm, &basis_dot_mean = cm.basis_dot_mean;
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
            cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, static_cast<int>(nb), static_cast<int>(cols), static_cast<int>(dims),
                        1.0f, xb.data(), static_cast<int>(dims), m.data(), static_cast<int>(cols), 0.0f, p.data(),
                        static_cast<int>(cols));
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
                const double err = residual_energy(x, centred_mean.data() + best * dims, model.basis_of(static_cast<int>(best), 0), w,
                                                   dims, Ks, resid.data());
                a.cluster[r0 + i] = static_cast<std::uint32_t>(best);
                a.error[r0 + i] = err;
                sum += err;
                if (top)
                    least_clusters(e.data(), Cs, candidates, static_cast<std::uint32_t>(best), top + (r0 + i) * candidates, least.data());
            }
            block_error[b] = sum;
        }
    });
    for (double e : block_error) a.total_error += e;
}

void assign_rows_among(const FitData& d, const LocalPcaModel& model, std::size_t candidates, const std::uint32_t* top, Assignment& a) {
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
        for (std::size_t k = 0; k < Ks; ++k)
            std::copy_n(model.basis_of(static_cast<int>(c), static_cast<int>(k)), dims, pc + (k + 1) * padded);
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
                const double err = residual_energy(x.data(), centred_mean.data() + best * dims, model.basis_of(static_cast<int>(best), 0),
                                                   w, dims, Ks, resid.data());
                a.cluster[r] = best;
                a.error[r] = err;
                sum += err;
            }
            block_error[b] = sum;
        }
    });
    for (double e : block_error) a.total_error += e;
}

LocalPcaModel fit_clusters(const FitData& d, const std::vector<std::uint32_t>& cluster, int clusters, int components,
                           const LocalPcaModel* previous) {
    SLF_CHECK(!dist::world().distributed(), "fit_clusters: one process only (the fit's processes use fit_local)");
    const std::size_t n = d.rows.size();
    return local_pca::fit_local(d, 0, std::max<std::size_t>(n, 1), n, local_pca::stage_moments(d), cluster, clusters, components,
                                previous, FitOptions::kScatterBytes);
}

}  // namespace slf
