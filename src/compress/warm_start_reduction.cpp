// The reduced warm start of the local PCA fit (warm_start_reduction.h).
#include "warm_start_reduction.h"

#include "local_pca_kernels.h"
#include "slf/core/blas.h"
#include "slf/core/parallel.h"

#include <Eigen/Eigenvalues>
#include <cblas.h>

#include <algorithm>

namespace slf::local_pca {

namespace {

// Rows per chunk of the second-moment sum (one task each; chunks added in order).
constexpr std::size_t kReduceChunkRows = 16 * kAssignBlockRows;

}  // namespace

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
                    cblas_dsyrk(CblasRowMajor, CblasUpper, CblasTrans, static_cast<int>(D), static_cast<int>(nb), 1.0, x.data(),
                                static_cast<int>(D), 1.0, p.data(), static_cast<int>(D));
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
            cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, static_cast<int>(nb), static_cast<int>(d), static_cast<int>(D), 1.0f,
                        x.data(), static_cast<int>(D), red.basis.data(), static_cast<int>(D), 0.0f, out->values.data() + r0 * d,
                        static_cast<int>(d));
        }
    });
    return out;
}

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

}  // namespace slf::local_pca
