// SLF compression by local PCA (Kambhatla & Leen 1997; Mueller, Meseth & Klein 2003; full
// references in slf/compress/local_pca.h), with the spatial mip levels "computed manually" as in
// the paper this project implements (DESIGN.md). Container: docs/file-formats.md.
#include "slf/compress/compressor.h"

#include "slf/core/error.h"
#include "slf/core/fault_injection.h"
#include "slf/core/memory_limit.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"
#include "slf/slf/exr_io.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

namespace slf {

namespace {

// Relative ridge added to the normal equations of the rim fill (keeps them solvable for
// clusters whose weights do not span K dimensions, e.g. a single texel).
constexpr double kRimRidge = 1e-9;

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

FitData make_fit_data(const SurfaceLightField& s, const std::vector<std::uint32_t>& columns,
                      const std::vector<std::uint32_t>* count) {
    FitData d;
    d.data = s.data();
    d.stride = s.texel_stride();
    d.columns = columns;
    for (std::size_t t = 0; t < s.texel_count(); ++t)
        if (count ? (*count)[t] > 0 : s.valid(t)) d.rows.push_back(static_cast<std::uint32_t>(t));
    return d;
}

std::size_t fitted_values(const DirectionSet& map) {
    std::size_t n = 0;
    for (std::size_t d = 0; d < map.size(); ++d) n += map.in_domain(d) ? 3 : 0;
    return n;
}

// Refuses, before anything is allocated, a fit this input cannot support or this machine cannot
// hold. Fitted values per texel (dims: 3 per in-disk direction of the parabolic map) cost per
// fitting thread 8 dims^2 bytes (the float product and the float eigen-problem of a cluster's
// covariance) and a 512-row batch, the fixed-point scatter matrices of a group of clusters
// (4 dims^2 bytes each, at most 256 MB in all unless one is larger), the subsample stage's copy
// of its rows, and per cluster an O(dims^3) eigen-solve: on a 16^2
// atlas, --map-side 64 (9684 values) took 2.9 GB and 90 s. A map finer than the default must
// therefore have at least as many valid texels as values: with fewer, every covariance has rank
// below its size, and a finer map adds unknowns but no data. The default map is always allowed
// (small objects of a scene have few texels).
void check_fit_size(const SurfaceLightField& input, const CompressOptions& options) {
    const DirectionSet map = DirectionSet::parabolic(options.map_side);
    const std::size_t dims = fitted_values(map), valid = input.valid_count();
    const std::size_t default_dims = fitted_values(DirectionSet::parabolic(CompressOptions{}.map_side));
    if (dims > default_dims && dims > valid)
        throw Error("--map-side", fmt::format("a parabolic map with at most as many fitted values per texel as the input has "
                                              "valid texels ({}), or the default --map-side {}",
                                              valid, CompressOptions{}.map_side),
                    fmt::format("--map-side {}: {} values per texel", options.map_side, dims));
    const double threads = static_cast<double>(std::max(1, hardware_threads()));
    const double C = options.method == CompressionMethod::Pca ? 1.0 : options.clusters;
    const double K = options.method == CompressionMethod::Vq ? 0.0 : options.components;
    const double resampled = input.directions() == map ? 0.0 : double(input.texel_count()) * double(map.size()) * 3 * 4;
    // A subsample stage copies its rows (local_pca.cpp: stage_data, or reduced_rows in fewer
    // values per row): the largest stage holds warm_start_rows, or under half the rows with
    // growing stages.
    const double warm = static_cast<double>(options.warm_start_rows);
    const double subsample = warm > 0 && double(valid) > 2 * warm
                                 ? (options.warm_start_growth >= 2 ? double(valid) / 2 : warm) * double(dims) * 4
                                 : 0.0;
    // The fit's scatter matrices (fixed point, 8 bytes per upper-triangle entry) for a group of
    // clusters at a time, at most scatter_bytes (256 MB) or one cluster's (FitOptions).
    const double D = double(dims), scatter_one = 4.0 * D * (D + 1);
    const double scatter = std::min(C * scatter_one, std::max(double(options.scatter_bytes), scatter_one));
    // The reduced warm start's second moment (FitOptions::warm_start_residual): a D x D double
    // partial per thread, their sum and its eigenvectors.
    const double reduction = subsample > 0 && options.warm_start_residual > 0 && dims <= FitOptions::kMaxReducedDims
                                 ? (threads + 3) * 8.0 * D * D
                                 : 0.0;
    const double bytes = resampled + subsample + scatter + reduction + threads * (8.0 * D * D + 2048.0 * D) + 2.0 * C * (K + 1) * D * 4 +
                         double(valid) * (K + 2) * 4;
    if (bytes > static_cast<double>(memory_limit_bytes()))
        throw Error("compress", fmt::format("a fit within the memory limit ({} bytes, --max-memory)", memory_limit_bytes()),
                    fmt::format("about {:.0f} bytes for {} values per texel (--map-side {}), {} clusters x {} components, "
                                "{} threads",
                                bytes, dims, options.map_side, C, K, threads));
}

}  // namespace

int full_mip_chain(int width, int height) {
    int levels = 1;
    while (width > 1 || height > 1) width = (width + 1) / 2, height = (height + 1) / 2, ++levels;
    return levels;
}

SurfaceLightField downsample_level(const SurfaceLightField& fine, const std::vector<std::uint32_t>& fine_count,
                                   std::vector<std::uint32_t>& coarse_count) {
    const int fw = fine.width(), fh = fine.height();
    const int cw = (fw + 1) / 2, ch = (fh + 1) / 2;
    SurfaceLightField coarse(cw, ch, fine.directions());
    coarse_count.assign(coarse.texel_count(), 0);
    const std::size_t stride = fine.texel_stride();
    parallel_for(static_cast<std::size_t>(ch), 1, [&](std::size_t y0, std::size_t y1) {
        std::vector<double> acc(stride);
        for (std::size_t y = y0; y < y1; ++y)
            for (int x = 0; x < cw; ++x) {
                std::fill(acc.begin(), acc.end(), 0.0);
                std::uint32_t n = 0;
                for (int dy = 0; dy < 2; ++dy)
                    for (int dx = 0; dx < 2; ++dx) {
                        const int fx = 2 * x + dx, fy = 2 * static_cast<int>(y) + dy;
                        if (fx >= fw || fy >= fh) continue;
                        const std::size_t ft = fine.texel_index(fx, fy);
                        const std::uint32_t w = fine_count[ft];
                        if (w == 0) continue;
                        n += w;
                        const float* v = fine.texel(ft);
                        for (std::size_t i = 0; i < stride; ++i) acc[i] += double(w) * v[i];
                    }
                const std::size_t ct = coarse.texel_index(x, static_cast<int>(y));
                coarse_count[ct] = n;
                coarse.set_valid(ct, n > 0);
                if (n == 0) continue;
                float* out = coarse.texel(ct);
                for (std::size_t i = 0; i < stride; ++i) out[i] = static_cast<float>(acc[i] / n);
            }
    });
    return coarse;
}

void dilate_level(CompressedLevel& level, int components, int rings) {
    const int w = level.width, h = level.height;
    const std::size_t K = static_cast<std::size_t>(components);
    std::vector<std::uint8_t> filled(level.valid.begin(), level.valid.end());
    static constexpr int kOffsets[8][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-1, -1}, {1, -1}, {-1, 1}, {1, 1}};
    for (int r = 0; r < rings; ++r) {
        std::vector<std::uint8_t> next = filled;
        parallel_for(static_cast<std::size_t>(h), 16, [&](std::size_t y0, std::size_t y1) {
            for (std::size_t y = y0; y < y1; ++y)
                for (int x = 0; x < w; ++x) {
                    const std::size_t t = y * static_cast<std::size_t>(w) + x;
                    if (filled[t]) continue;
                    for (const auto& o : kOffsets) {
                        const int nx = x + o[0], ny = static_cast<int>(y) + o[1];
                        if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
                        const std::size_t s = static_cast<std::size_t>(ny) * w + nx;
                        if (!filled[s]) continue;
                        level.cluster[t] = level.cluster[s];
                        std::copy_n(level.weights.begin() + static_cast<std::ptrdiff_t>(s * K), K,
                                    level.weights.begin() + static_cast<std::ptrdiff_t>(t * K));
                        next[t] = 1;
                        break;
                    }
                }
        });
        if (next == filled) break;
        filled.swap(next);
    }
}

CompressResult compress(const SurfaceLightField& input, const CompressOptions& options, const IterationCallback& on_iteration) {
    const auto t_start = std::chrono::steady_clock::now();
    CompressResult result;
    CompressStats& stats = result.stats;
    if (options.map_side < 2 || options.map_side > 64)
        throw Error("compress", "a parabolic map of 2 to 64 texels a side", std::to_string(options.map_side));
    if (options.levels < 0) throw Error("compress", "0 (full chain) or more mip levels", std::to_string(options.levels));
    if (options.gutter_rings < 0) throw Error("compress", "0 or more gutter rings", std::to_string(options.gutter_rings));
    auto t0 = std::chrono::steady_clock::now();
    check_finite(input, "compress input");
    check_fit_size(input, options);
    stats.seconds_prepare = seconds_since(t0);

    // Resample to the parabolic map the renderer filters.
    const DirectionSet target = DirectionSet::parabolic(options.map_side);
    std::optional<SurfaceLightField> resampled;
    t0 = std::chrono::steady_clock::now();
    if (!(input.directions() == target)) resampled = input.resampled(target);
    const SurfaceLightField& slf = resampled ? *resampled : input;
    stats.seconds_resample = seconds_since(t0);

    const std::size_t D = slf.direction_count(), values = D * 3;
    std::vector<std::uint32_t> columns, rim;
    for (std::size_t d = 0; d < D; ++d)
        for (std::uint32_t c = 0; c < 3; ++c)
            (target.in_domain(d) ? columns : rim).push_back(static_cast<std::uint32_t>(d * 3 + c));

    t0 = std::chrono::steady_clock::now();
    FitData data = make_fit_data(slf, columns, nullptr);
    stats.seconds_prepare += seconds_since(t0);
    stats.valid_texels = data.rows.size();
    stats.weighted_dims = columns.size();
    if (data.rows.empty()) throw Error("compress input", "at least one valid texel", "none");

    FitOptions fo;
    fo.clusters = options.method == CompressionMethod::Pca ? 1 : options.clusters;
    fo.components = options.method == CompressionMethod::Vq ? 0 : options.components;
    fo.seed = options.seed;
    fo.max_iterations = options.max_iterations;
    fo.tolerance = options.tolerance;
    fo.seed_rows = options.seed_rows;
    fo.warm_start_rows = options.warm_start_rows;
    fo.warm_start_max_iterations = options.warm_start_max_iterations;
    fo.warm_start_growth = options.warm_start_growth;
    fo.final_max_iterations = options.final_max_iterations;
    fo.stable_fraction = options.stable_fraction;
    fo.warm_start_residual = options.warm_start_residual;
    fo.shard_rows = options.shard_rows;
    fo.scatter_bytes = options.scatter_bytes;
    fo.checkpoint = options.checkpoint;
    if (!options.initial_cluster.empty()) {
        if (options.initial_cluster.size() != slf.texel_count())
            throw Error("compress warm start", fmt::format("a cluster index per texel of the {} x {} atlas", slf.width(), slf.height()),
                        fmt::format("{} indices", options.initial_cluster.size()));
        fo.initial_assignment.reserve(data.rows.size());
        for (auto t : data.rows) fo.initial_assignment.push_back(options.initial_cluster[t]);
    }
    const std::string method_name = to_string(options.method);
    t0 = std::chrono::steady_clock::now();
    FitResult fit = fit_local_pca(data, fo, [&](const IterationReport& r) {
        progress_message(fmt::format("{} {}x{} {} {}: relative RMS {:.6f}, {} texels moved{}, {:.2f} s{}",
                                     method_name, fo.clusters, fo.components,
                                     r.iteration < 0 ? "warm-start iteration" : "iteration", std::abs(r.iteration),
                                     r.relative_rms, r.moved,
                                     r.reseeded ? fmt::format(", {} clusters re-seeded", r.reseeded) : std::string(),
                                     r.seconds, r.accepted ? "" : " (error rose: discarded, stopping)"));
        if (on_iteration) on_iteration(r);
        fault_point("compress-iteration");  // the kill/resume tests (the checkpoint is written)
    });
    stats.seconds_fit = seconds_since(t0);
    stats.iterations = fit.iterations;
    stats.warm_start_iterations = fit.warm_start_iterations;
    stats.stages = fit.stages;
    stats.seconds_seeding = fit.seconds_seeding;
    stats.warm_start_dims = fit.warm_start_dims;
    stats.seconds_checkpoint = fit.seconds_checkpoint;
    stats.resumed_iterations = fit.resumed_iterations;
    const int C = fo.clusters, K = fo.components;
    const std::size_t Kp = static_cast<std::size_t>(K) + 1;
    const LocalPcaModel& model = fit.model;

    CompressedSlf& out = result.compressed;
    out.method = options.method;
    out.map_side = options.map_side;
    out.clusters = C;
    out.components = K;
    out.atlas_width = slf.width();
    out.atlas_height = slf.height();
    out.encoding = K > 0 ? options.encoding : WeightEncoding::Half;
    out.seed = options.seed;
    out.iterations = 0;
    for (const auto& r : fit.iterations) out.iterations += r.accepted;
    out.provenance = slf.provenance();
    out.fit_relative_rms = std::sqrt(fit.assignment.total_error / std::max(fit.data_energy, std::numeric_limits<double>::min()));

    // Bases over all directions: in-disk values from the fit, rim values by least squares
    // x_rim ~ m_rim + B_rim w over each cluster's texels.
    t0 = std::chrono::steady_clock::now();
    out.bases.assign(static_cast<std::size_t>(C) * Kp * values, 0.0f);
    for (int c = 0; c < C; ++c)
        for (std::size_t j = 0; j < columns.size(); ++j) {
            out.layer(c, 0)[columns[j]] = model.mean_of(c)[j];
            for (int k = 0; k < K; ++k) out.layer(c, k + 1)[columns[j]] = model.basis_of(c, k)[j];
        }
    if (!rim.empty()) {
        std::vector<std::vector<std::uint32_t>> members(static_cast<std::size_t>(C));
        for (std::size_t r = 0; r < data.rows.size(); ++r) members[fit.assignment.cluster[r]].push_back(static_cast<std::uint32_t>(r));
        parallel_for(static_cast<std::size_t>(C), 1, [&](std::size_t c0, std::size_t c1) {
            for (std::size_t c = c0; c < c1; ++c) {
                if (members[c].empty()) continue;
                Eigen::MatrixXd g = Eigen::MatrixXd::Zero(Eigen::Index(Kp), Eigen::Index(Kp));
                Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(Eigen::Index(Kp), Eigen::Index(rim.size()));
                Eigen::VectorXd a(static_cast<Eigen::Index>(Kp));
                for (auto r : members[c]) {
                    a(0) = 1.0;
                    for (int k = 0; k < K; ++k) a(k + 1) = fit.assignment.weights[r * static_cast<std::size_t>(K) + k];
                    g.selfadjointView<Eigen::Lower>().rankUpdate(a);
                    const float* x = slf.texel(data.rows[r]);
                    for (std::size_t j = 0; j < rim.size(); ++j) rhs.col(Eigen::Index(j)) += a * double(x[rim[j]]);
                }
                g = g.selfadjointView<Eigen::Lower>();
                const double ridge = kRimRidge * std::max(g.trace(), 1.0);
                g.diagonal().array() += ridge;
                Eigen::MatrixXd beta = g.ldlt().solve(rhs);  // Kp x rim
                for (std::size_t j = 0; j < rim.size(); ++j)
                    for (std::size_t k = 0; k < Kp; ++k)
                        out.layer(static_cast<int>(c), static_cast<int>(k))[rim[j]] =
                            static_cast<float>(beta(Eigen::Index(k), Eigen::Index(j)));
            }
        });
    }

    stats.seconds_rim = seconds_since(t0);

    // Levels: cluster and float weights per texel.
    t0 = std::chrono::steady_clock::now();
    const int level_count = options.levels > 0 ? std::min(options.levels, full_mip_chain(slf.width(), slf.height()))
                                               : full_mip_chain(slf.width(), slf.height());
    std::vector<std::vector<float>> level_weights(static_cast<std::size_t>(level_count));
    out.levels.resize(static_cast<std::size_t>(level_count));
    auto store_level = [&](int l, int w, int h, const FitData& d, const Assignment& a) {
        CompressedLevel& lv = out.levels[static_cast<std::size_t>(l)];
        lv.width = w, lv.height = h;
        const std::size_t n = lv.texel_count();
        lv.cluster.assign(n, 0);
        lv.valid.assign(n, 0);
        lv.weights.assign(n * static_cast<std::size_t>(K), 0);
        std::vector<float>& wts = level_weights[static_cast<std::size_t>(l)];
        wts.assign(n * static_cast<std::size_t>(K), 0.0f);
        for (std::size_t r = 0; r < d.rows.size(); ++r) {
            const std::size_t t = d.rows[r];
            lv.cluster[t] = a.cluster[r];
            lv.valid[t] = 1;
            std::copy_n(a.weights.begin() + static_cast<std::ptrdiff_t>(r * K), K, wts.begin() + static_cast<std::ptrdiff_t>(t * K));
        }
    };
    store_level(0, slf.width(), slf.height(), data, fit.assignment);
    {
        std::vector<std::uint32_t> count(slf.texel_count()), coarse_count;
        for (std::size_t t = 0; t < count.size(); ++t) count[t] = slf.valid(t) ? 1u : 0u;
        std::optional<SurfaceLightField> fine;
        for (int l = 1; l < level_count; ++l) {
            SurfaceLightField coarse = downsample_level(fine ? *fine : slf, count, coarse_count);
            FitData cd = make_fit_data(coarse, columns, &coarse_count);
            if (!cd.rows.empty()) store_level(l, coarse.width(), coarse.height(), cd, assign_rows_shared(cd, model));
            else store_level(l, coarse.width(), coarse.height(), cd, Assignment{});
            fine = std::move(coarse);
            count.swap(coarse_count);
        }
    }
    fit = FitResult{};
    stats.seconds_levels = seconds_since(t0);

    // Quantisation with per-cluster, per-component ranges over the covered texels of all levels.
    t0 = std::chrono::steady_clock::now();
    if (K > 0 && out.encoding != WeightEncoding::Half) {
        const std::size_t nr = static_cast<std::size_t>(C) * K;
        out.range_lo.assign(nr, std::numeric_limits<float>::infinity());
        out.range_hi.assign(nr, -std::numeric_limits<float>::infinity());
        for (std::size_t l = 0; l < out.levels.size(); ++l) {
            const CompressedLevel& lv = out.levels[l];
            for (std::size_t t = 0; t < lv.texel_count(); ++t) {
                if (!lv.valid[t]) continue;
                for (int k = 0; k < K; ++k) {
                    const std::size_t r = static_cast<std::size_t>(lv.cluster[t]) * K + k;
                    const float w = level_weights[l][t * K + k];
                    out.range_lo[r] = std::min(out.range_lo[r], w);
                    out.range_hi[r] = std::max(out.range_hi[r], w);
                }
            }
        }
        for (std::size_t r = 0; r < nr; ++r)
            if (out.range_lo[r] > out.range_hi[r]) out.range_lo[r] = out.range_hi[r] = 0.0f;
    }
    for (std::size_t l = 0; l < out.levels.size(); ++l) {
        CompressedLevel& lv = out.levels[l];
        const std::vector<float>& wts = level_weights[l];
        if (out.encoding == WeightEncoding::Half)
            for (float w : wts)
                if (std::abs(w) > kHalfMax)
                    throw Error("compress", "weights representable as HALF (|w| <= 65504)",
                                fmt::format("a weight of {}; use 16- or 8-bit quantisation (--bits)", w));
        parallel_for(lv.texel_count(), 4096, [&](std::size_t b, std::size_t e) {
            for (std::size_t t = b; t < e; ++t) {
                if (!lv.valid[t]) continue;
                for (int k = 0; k < K; ++k) {
                    const std::size_t r = static_cast<std::size_t>(lv.cluster[t]) * K + k;
                    const bool ranged = out.encoding != WeightEncoding::Half;
                    lv.weights[t * K + k] = encode_weight(wts[t * K + k], out.encoding, ranged ? out.range_lo[r] : 0.0f,
                                                          ranged ? out.range_hi[r] : 0.0f);
                }
            }
        });
        dilate_level(lv, K, options.gutter_rings);
    }
    stats.seconds_quantise = seconds_since(t0);
    stats.seconds_total = seconds_since(t_start);
    return result;
}

}  // namespace slf
