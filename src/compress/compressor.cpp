// SLF compression by local PCA (Kambhatla & Leen 1997; Mueller, Meseth & Klein 2003; full
// references in slf/compress/local_pca.h), with the spatial mip levels "computed manually" as in
// the paper this project implements (DESIGN.md). Container: docs/file-formats.md.
#include "slf/compress/compressor.h"

#include "slf/compress/block_clusters.h"
#include "slf/compress/rgtc.h"

#include "slf/core/clock.h"
#include "slf/core/error.h"
#include "slf/core/fault_injection.h"
#include "slf/core/memory_limit.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"
#include "slf/dist/dist.h"
#include "slf/slf/exr_io.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Imath/half.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <optional>

namespace slf {

namespace {

// Relative ridge added to the normal equations of the rim fill (keeps them solvable for
// clusters whose weights do not span K dimensions, e.g. a single texel).
constexpr double kRimRidge = 1e-9;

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
// (small objects of a scene have few texels). `held_texels`: the texels this process holds
// (resampled if the directions differ from the map).
void check_fit_size(std::size_t valid, std::size_t held_texels, const DirectionSet& directions, const CompressOptions& options) {
    const DirectionSet map = DirectionSet::parabolic(options.map_side);
    const std::size_t dims = fitted_values(map);
    const std::size_t default_dims = fitted_values(DirectionSet::parabolic(CompressOptions{}.map_side));
    if (dims > default_dims && dims > valid)
        throw Error("--map-side",
                    fmt::format("a parabolic map with at most as many fitted values per texel as the input has "
                                "valid texels ({}), or the default --map-side {}",
                                valid, CompressOptions{}.map_side),
                    fmt::format("--map-side {}: {} values per texel", options.map_side, dims));
    const double threads = static_cast<double>(std::max(1, hardware_threads()));
    const double C = options.method == CompressionMethod::Pca ? 1.0 : options.fit.clusters;
    const double K = options.method == CompressionMethod::Vq ? 0.0 : options.fit.components;
    const double resampled = directions == map ? 0.0 : double(held_texels) * double(map.size()) * 3 * 4;
    // A subsample stage's rows are held whole by every process (local_pca_schedule.cpp:
    // picked_data, or reduced_rows in fewer values per row): the largest stage holds
    // warm_start_rows, or under half the rows with growing stages.
    const double warm = static_cast<double>(options.fit.warm_start_rows);
    const double subsample = warm > 0 && double(valid) > 2 * warm
                                 ? (options.fit.warm_start_growth >= 2 ? double(valid) / 2 : warm) * double(dims) * 4
                                 : 0.0;
    // The fit's scatter matrices (fixed point, 8 bytes per upper-triangle entry) for a group of
    // clusters at a time, at most scatter_bytes (256 MB) or one cluster's (FitOptions).
    const double D = double(dims), scatter_one = 4.0 * D * (D + 1);
    const double scatter = std::min(C * scatter_one, std::max(double(options.fit.scatter_bytes), scatter_one));
    // The reduced warm start's second moment (FitOptions::warm_start_residual): a D x D double
    // partial per thread, their sum and its eigenvectors.
    const double reduction = subsample > 0 && options.fit.warm_start_residual > 0 && dims <= FitOptions::kMaxReducedDims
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

// Atlas rows [begin, end).
struct RowSpan {
    int begin = 0, end = 0;
    bool empty() const { return end <= begin; }
    bool contains(int y) const { return y >= begin && y < end; }
};

// Every rank's level-0 rows for a fit of `rows` (the valid texels of a `width`-wide atlas of
// `height` rows, ascending) in shards of shard_rows (local_rows_of_fit): `owned` partitions the
// atlas rows in rank order, a rank owning from the row of its first texel of the fit (the first
// rank from row 0) to the next such row (the last rank to the end); a rank without rows of the
// fit owns none. `band`: the rows a rank holds, its owned rows and the next one (which holds the
// rest of its texels of the fit, and which the box filter of the mip levels needs); none for a
// rank without rows of the fit.
struct Level0Rows {
    std::vector<RowSpan> owned, band;
};

Level0Rows level0_rows(const std::vector<std::uint32_t>& rows, int width, int height, std::size_t shard_rows) {
    const int ranks = dist::world().size;
    shard_rows = std::max<std::size_t>(shard_rows, 1);
    const std::size_t n = rows.size();
    std::vector<int> first(static_cast<std::size_t>(ranks), -1);
    for (int r = 0; r < ranks; ++r) {
        const RowRange s = fit_rows_of(n, shard_rows, r, ranks);
        const std::size_t a = s.begin, b = s.end;
        if (a < b) first[static_cast<std::size_t>(r)] = static_cast<int>(rows[a] / static_cast<std::uint32_t>(width));
    }
    Level0Rows out;
    out.owned.resize(static_cast<std::size_t>(ranks));
    out.band.resize(static_cast<std::size_t>(ranks));
    int at = 0;
    bool any = false;
    for (int r = 0; r < ranks; ++r) {
        const std::size_t ur = static_cast<std::size_t>(r);
        if (first[ur] < 0) {
            out.owned[ur] = {at, at};
            continue;
        }
        int next = height;
        for (int q = r + 1; q < ranks; ++q)
            if (first[static_cast<std::size_t>(q)] >= 0) {
                next = first[static_cast<std::size_t>(q)];
                break;
            }
        out.owned[ur] = {any ? first[ur] : 0, next};
        out.band[ur] = {out.owned[ur].begin, std::min(height, next + 1)};
        at = next;
        any = true;
    }
    return out;
}

// The rows this process holds: atlas rows [row0, row0 + rows->height()) of a width x height
// atlas (none: null), the atlas's validity, and what names the input in errors.
struct Source {
    const SurfaceLightField* rows = nullptr;
    int row0 = 0;
    int width = 0, height = 0;
    const std::vector<std::uint8_t>* mask = nullptr;
    DirectionSet directions;
    Provenance provenance;
    std::string where;
};

int held_rows(const Source& src) { return src.rows ? src.rows->height() : 0; }

// check_finite over the rows `mine` of every rank (a partition of the atlas rows): the count
// over all ranks and the first value in atlas order, the message of check_finite on the whole
// SLF. Collective.
void check_finite_rows(const Source& src, RowSpan mine, const std::string& where) {
    const std::size_t stride = src.directions.size() * SurfaceLightField::kChannels;
    const std::size_t row_values = static_cast<std::size_t>(src.width) * stride;
    NonFinite n;
    n.first = std::numeric_limits<std::uint64_t>::max();
    if (!mine.empty()) {
        const NonFinite local = find_non_finite(src.rows->data() + static_cast<std::size_t>(mine.begin - src.row0) * row_values,
                                                static_cast<std::size_t>(mine.end - mine.begin) * row_values);
        if (local.count > 0) n = local, n.first += static_cast<std::uint64_t>(mine.begin) * row_values;
    }
    const std::uint64_t total = dist::sum(n.count);
    if (total == 0) return;
    if (dist::world().distributed()) {
        const std::vector<std::uint64_t> firsts = dist::allgather<std::uint64_t>(std::span<const std::uint64_t>(&n.first, 1));
        const std::vector<float> values = dist::allgather<float>(std::span<const float>(&n.first_value, 1));
        const auto at = static_cast<std::size_t>(std::min_element(firsts.begin(), firsts.end()) - firsts.begin());
        n.first = firsts[at], n.first_value = values[at];
    }
    n.count = total;
    throw non_finite_error(where, n, src.width, stride);
}

// Valid level-0 texels under each texel of the level above (0: none).
std::vector<std::uint32_t> downsample_counts(const std::vector<std::uint32_t>& fine_count, int fw, int fh) {
    const int cw = (fw + 1) / 2, ch = (fh + 1) / 2;
    std::vector<std::uint32_t> out(static_cast<std::size_t>(cw) * static_cast<std::size_t>(ch), 0);
    for (int y = 0; y < ch; ++y)
        for (int x = 0; x < cw; ++x) {
            std::uint32_t n = 0;
            for (int dy = 0; dy < 2; ++dy)
                for (int dx = 0; dx < 2; ++dx) {
                    const int fx = 2 * x + dx, fy = 2 * y + dy;
                    if (fx < fw && fy < fh) n += fine_count[static_cast<std::size_t>(fy) * static_cast<std::size_t>(fw) + fx];
                }
            out[static_cast<std::size_t>(y) * static_cast<std::size_t>(cw) + x] = n;
        }
    return out;
}

// Rows [c0, c1) of the level above a fw x fh level (values averaged over valid level-0 texels,
// weighted by fine_count, the valid level-0 texels under each fine texel), as an SLF of those
// rows; fine_row[y]: fine row y's values (needed for the rows under [c0, c1)). Empty: none.
SurfaceLightField downsample_rows(const std::vector<const float*>& fine_row, int fw, int fh, const std::vector<std::uint32_t>& fine_count,
                                  const DirectionSet& directions, int c0, int c1) {
    if (c1 <= c0) return {};
    const int cw = (fw + 1) / 2;
    SurfaceLightField coarse(cw, c1 - c0, directions);
    const std::size_t stride = coarse.texel_stride();
    parallel_for(static_cast<std::size_t>(c1 - c0), 1, [&](std::size_t y0, std::size_t y1) {
        std::vector<double> acc(stride);
        for (std::size_t yl = y0; yl < y1; ++yl) {
            const int y = c0 + static_cast<int>(yl);
            for (int x = 0; x < cw; ++x) {
                std::fill(acc.begin(), acc.end(), 0.0);
                std::uint32_t n = 0;
                for (int dy = 0; dy < 2; ++dy)
                    for (int dx = 0; dx < 2; ++dx) {
                        const int fx = 2 * x + dx, fy = 2 * y + dy;
                        if (fx >= fw || fy >= fh) continue;
                        const std::uint32_t w = fine_count[static_cast<std::size_t>(fy) * static_cast<std::size_t>(fw) + fx];
                        if (w == 0) continue;
                        n += w;
                        SLF_CHECK(fine_row[static_cast<std::size_t>(fy)], "downsample: fine row {} not held", fy);
                        const float* v = fine_row[static_cast<std::size_t>(fy)] + static_cast<std::size_t>(fx) * stride;
                        for (std::size_t i = 0; i < stride; ++i) acc[i] += double(w) * v[i];
                    }
                const std::size_t ct = coarse.texel_index(x, static_cast<int>(yl));
                coarse.set_valid(ct, n > 0);
                if (n == 0) continue;
                float* out = coarse.texel(ct);
                for (std::size_t i = 0; i < stride; ++i) out[i] = static_cast<float>(acc[i] / n);
            }
        }
    });
    return coarse;
}

template <class T>
std::vector<std::uint8_t> to_bytes(const T* p, std::size_t n) {
    std::vector<std::uint8_t> out(n * sizeof(T));
    if (n) std::memcpy(out.data(), p, out.size());
    return out;
}

// Throws slf::Error for options compress cannot use (fit_local_pca checks the fit's).
void check_compress_options(const CompressOptions& options) {
    if (options.map_side < 2 || options.map_side > 64)
        throw Error("compress", "a parabolic map of 2 to 64 texels a side", std::to_string(options.map_side));
    if (options.levels < 0) throw Error("compress", "0 (full chain) or more mip levels", std::to_string(options.levels));
    if (options.gutter_rings < 0) throw Error("compress", "0 or more gutter rings", std::to_string(options.gutter_rings));
    if (options.cluster_block != 1 && options.cluster_block != kClusterBlockSide)
        throw Error("compress", fmt::format("a cluster block of 1 or {} texels", kClusterBlockSide),
                    std::to_string(options.cluster_block));
    if (options.block_refits < 0) throw Error("compress", "0 or more block refits", std::to_string(options.block_refits));
    if (options.cluster_block > 1 && dist::world().distributed())
        throw Error("compress", "cluster blocks in one process", fmt::format("an MPI job of {} processes", dist::world().size));
}

// The values of the parabolic map `target` (3 per direction): those of in-disk directions are
// the fit's columns, the others the rim's (fill_rim).
void split_columns(const DirectionSet& target, std::vector<std::uint32_t>& columns, std::vector<std::uint32_t>& rim) {
    const std::size_t D = target.size();
    for (std::size_t d = 0; d < D; ++d)
        for (std::uint32_t c = 0; c < 3; ++c) (target.in_domain(d) ? columns : rim).push_back(static_cast<std::uint32_t>(d * 3 + c));
}

// The fit's data: the valid texels `rows` in the fit's columns, of which this process holds
// those of its atlas rows (`slf`: src's rows on the parabolic map, `values` floats per texel).
FitData fit_data_of(const Source& src, const SurfaceLightField* slf, std::size_t values, const std::vector<std::uint32_t>& columns,
                    const std::vector<std::uint32_t>& rows) {
    const int W = src.width;
    FitData data;
    data.data = slf ? slf->data() : nullptr;
    data.stride = values;
    data.base = static_cast<std::uint64_t>(src.row0) * static_cast<std::uint64_t>(W);
    data.columns = columns;
    data.rows = rows;
    {
        const std::uint64_t t_begin = data.base,
                            t_end = data.base + static_cast<std::uint64_t>(held_rows(src)) * static_cast<std::uint64_t>(W);
        data.held_begin = static_cast<std::size_t>(std::lower_bound(rows.begin(), rows.end(), t_begin) - rows.begin());
        data.held_end = static_cast<std::size_t>(std::lower_bound(rows.begin(), rows.end(), t_end) - rows.begin());
        if (data.held_begin == 0 && data.held_end == rows.size()) data.held_end = SIZE_MAX;
    }
    return data;
}

// The fit's options: options.fit with the method's clusters and components, and the warm start's
// cluster per row of the fit (from initial_cluster, per texel of the W x H atlas).
FitOptions fit_options_of(const CompressOptions& options, const FitData& data, int W, int H) {
    SLF_CHECK(options.fit.initial_assignment.empty(),
              "compress: CompressOptions::fit.initial_assignment is set (the warm start is initial_cluster)");
    FitOptions fo = options.fit;
    fo.clusters = options.method == CompressionMethod::Pca ? 1 : options.fit.clusters;
    fo.components = options.method == CompressionMethod::Vq ? 0 : options.fit.components;
    if (!options.initial_cluster.empty()) {
        if (options.initial_cluster.size() != static_cast<std::size_t>(W) * static_cast<std::size_t>(H))
            throw Error("compress warm start", fmt::format("a cluster index per texel of the {} x {} atlas", W, H),
                        fmt::format("{} indices", options.initial_cluster.size()));
        fo.initial_assignment.reserve(data.rows.size());
        for (auto t : data.rows) fo.initial_assignment.push_back(options.initial_cluster[t]);
    }
    return fo;
}

// The fit, each iteration reported (progress_message, on_iteration), and its figures in stats.
FitResult run_fit(const FitData& data, const FitOptions& fo, CompressionMethod method, const IterationCallback& on_iteration,
                  CompressStats& stats) {
    const std::string method_name = to_string(method);
    const auto t0 = std::chrono::steady_clock::now();
    FitResult fit = fit_local_pca(data, fo, [&](const IterationReport& r) {
        progress_message(fmt::format("{} {}x{} {} {}: relative RMS {:.6f}, {} texels moved{}, {:.2f} s{}", method_name, fo.clusters,
                                     fo.components, r.iteration < 0 ? "warm-start iteration" : "iteration", std::abs(r.iteration),
                                     r.relative_rms, r.moved,
                                     r.reseeded ? fmt::format(", {} clusters re-seeded", r.reseeded) : std::string(), r.seconds,
                                     r.accepted ? "" : " (error rose: discarded, stopping)"));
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
    return fit;
}

// The block-coherent assignment of the fit's rows (assign_blocks), then up to block_refits
// refits of the model to it (see CompressOptions::cluster_block). One process.
// The first refit finds each row's `candidates` clusters of least error under its model
// (assign_rows_finding, exhaustive); later refits reassign each row among those (as the fit's
// reduced stage does), C / candidates times fewer products.
void block_fit(const FitData& data, const FitOptions& fo, const CompressOptions& options, int W, FitResult& fit) {
    assign_blocks(data, fit.model, W, options.cluster_block, fit.assignment);
    const std::size_t candidates = static_cast<std::size_t>(std::max(1, fo.candidates));
    std::vector<std::uint32_t> top;
    for (int i = 0; i < options.block_refits; ++i) {
        LocalPcaModel model = fit_clusters(data, fit.assignment.cluster, fo.clusters, fo.components, &fit.model);
        Assignment a;
        if (i == 0) {
            top.assign(data.rows.size() * candidates, 0);
            assign_rows_finding(data, model, a, candidates, top.data());
        } else {
            assign_rows_among(data, model, candidates, top.data(), a);
        }
        assign_blocks(data, model, W, options.cluster_block, a);
        const double before = fit.assignment.total_error;
        progress_message(fmt::format("cluster blocks: refit {}: relative RMS {:.6f}", i + 1,
                                     std::sqrt(a.total_error / std::max(fit.data_energy, std::numeric_limits<double>::min()))));
        if (!(a.total_error < before)) break;
        fit.model = std::move(model);
        fit.assignment = std::move(a);
        if (before - fit.assignment.total_error < fo.tolerance * before) break;
    }
}

// The output's header: method, map, C and K, atlas size, encoding, seed and provenance, the
// fit's accepted iterations on all texels and its relative RMS.
void set_header(CompressedSlf& out, const CompressOptions& options, const Source& src, const FitResult& fit, int C, int K) {
    out.method = options.method;
    out.map_side = options.map_side;
    out.clusters = C;
    out.components = K;
    out.atlas_width = src.width;
    out.atlas_height = src.height;
    out.encoding = K > 0 ? options.encoding : WeightEncoding::Half;
    out.cluster_block = options.cluster_block;
    out.half_bases = options.half_bases;
    out.seed = options.fit.seed;
    out.iterations = 0;
    for (const auto& r : fit.iterations) out.iterations += r.accepted;
    out.provenance = src.provenance;
    out.fit_relative_rms = std::sqrt(fit.assignment.total_error / std::max(fit.data_energy, std::numeric_limits<double>::min()));
}

// The rim values of the bases (out.bases' values `rim`) by least squares x_rim ~ m_rim + B_rim w
// over each cluster's texels: the normal equations summed per shard of the fit (each process
// its own shards' rows, which it holds), the shards' partials added in shard order
// (dist::ordered_sum), so the sums do not depend on the process count.
void fill_rim(CompressedSlf& out, const FitData& data, const FitResult& fit, const std::vector<std::uint32_t>& rim,
              std::size_t shard_rows) {
    const int C = out.clusters, K = out.components;
    const std::size_t Kp = static_cast<std::size_t>(K) + 1;
    const std::size_t n = data.rows.size(), R = rim.size(), Cs = static_cast<std::size_t>(C);
    const std::size_t shard = shard_rows, shards = (n + shard - 1) / shard;
    const RowRange own = local_rows_of_fit(n, shard);
    // This process's shards (none for an empty range, which may start at n).
    const dist::Range mine = own.size() == 0 ? dist::Range{} : dist::Range{own.begin / shard, (own.end + shard - 1) / shard};
    const std::size_t per_cluster = Kp * Kp + Kp * R, width = Cs * per_cluster;
    // Per cluster, its rows of this process's shards, ascending.
    std::vector<std::vector<std::uint32_t>> members(Cs);
    for (std::size_t r = std::min(n, mine.begin * shard); r < std::min(n, mine.end * shard); ++r)
        members[fit.assignment.cluster[r]].push_back(static_cast<std::uint32_t>(r));
    std::vector<double> part(mine.size() * width, 0.0);
    parallel_for(mine.size() * Cs, 1, [&](std::size_t i0, std::size_t i1) {
        Eigen::VectorXd a(static_cast<Eigen::Index>(Kp));
        for (std::size_t i = i0; i < i1; ++i) {
            const std::size_t s = i / Cs, c = i % Cs;
            const std::uint32_t r0 = static_cast<std::uint32_t>((mine.begin + s) * shard);
            const std::uint32_t r1 = static_cast<std::uint32_t>(std::min(n, (mine.begin + s + 1) * shard));
            const auto b = std::lower_bound(members[c].begin(), members[c].end(), r0);
            const auto e = std::lower_bound(b, members[c].end(), r1);
            if (b == e) continue;
            double* p = part.data() + s * width + c * per_cluster;
            Eigen::Map<Eigen::MatrixXd> g(p, Eigen::Index(Kp), Eigen::Index(Kp));
            Eigen::Map<Eigen::MatrixXd> rhs(p + Kp * Kp, Eigen::Index(Kp), Eigen::Index(R));
            for (auto it = b; it != e; ++it) {
                const std::size_t r = *it;
                a(0) = 1.0;
                for (int k = 0; k < K; ++k) a(k + 1) = fit.assignment.weights[r * static_cast<std::size_t>(K) + k];
                g.selfadjointView<Eigen::Lower>().rankUpdate(a);
                const float* x = data.data + static_cast<std::size_t>(data.rows[r] - data.base) * data.stride;
                for (std::size_t j = 0; j < R; ++j) rhs.col(Eigen::Index(j)) += a * double(x[rim[j]]);
            }
        }
    });
    const std::vector<double> total = dist::ordered_sum(part, shards, width);
    std::vector<std::uint64_t> count(Cs, 0);
    for (auto c : fit.assignment.cluster) ++count[c];
    parallel_for(Cs, 1, [&](std::size_t c0, std::size_t c1) {
        for (std::size_t c = c0; c < c1; ++c) {
            if (count[c] == 0) continue;
            const double* p = total.data() + c * per_cluster;
            Eigen::MatrixXd g = Eigen::Map<const Eigen::MatrixXd>(p, Eigen::Index(Kp), Eigen::Index(Kp));
            const Eigen::MatrixXd rhs = Eigen::Map<const Eigen::MatrixXd>(p + Kp * Kp, Eigen::Index(Kp), Eigen::Index(R));
            g = g.selfadjointView<Eigen::Lower>();
            const double ridge = kRimRidge * std::max(g.trace(), 1.0);
            g.diagonal().array() += ridge;
            Eigen::MatrixXd beta = g.ldlt().solve(rhs);  // Kp x rim
            for (std::size_t j = 0; j < R; ++j)
                for (std::size_t k = 0; k < Kp; ++k)
                    out.layer(static_cast<int>(c),
                              static_cast<int>(k))[rim[j]] = static_cast<float>(beta(Eigen::Index(k), Eigen::Index(j)));
        }
    });
}

// Bases over all directions (`values` per layer): in-disk values (the fit's columns) from the
// fit's model, rim values by least squares (fill_rim).
void fill_bases(CompressedSlf& out, const FitData& data, const FitResult& fit, const std::vector<std::uint32_t>& columns,
                const std::vector<std::uint32_t>& rim, std::size_t values, std::size_t shard_rows) {
    const LocalPcaModel& model = fit.model;
    const int C = out.clusters, K = out.components;
    const std::size_t Kp = static_cast<std::size_t>(K) + 1;
    out.bases.assign(static_cast<std::size_t>(C) * Kp * values, 0.0f);
    for (int c = 0; c < C; ++c)
        for (std::size_t j = 0; j < columns.size(); ++j) {
            out.layer(c, 0)[columns[j]] = model.mean_of(c)[j];
            for (int k = 0; k < K; ++k) out.layer(c, k + 1)[columns[j]] = model.basis_of(c, k)[j];
        }
    if (!rim.empty()) fill_rim(out, data, fit, rim, shard_rows);
}

// Every level's float weights (texels x K), beside out.levels' encoded ones (quantise_levels).
using LevelWeights = std::vector<std::vector<float>>;

// Level l (w x h) from the assignment `a` of its valid texels level_rows: clusters, validity and
// float weights (uncovered texels: cluster 0, zero weights).
void store_level(CompressedSlf& out, LevelWeights& level_weights, int l, int w, int h, const std::vector<std::uint32_t>& level_rows,
                 const Assignment& a) {
    const int K = out.components;
    CompressedLevel& lv = out.levels[static_cast<std::size_t>(l)];
    lv.width = w, lv.height = h;
    const std::size_t n = lv.texel_count();
    lv.cluster.assign(n, 0);
    lv.valid.assign(n, 0);
    lv.weights.assign(n * static_cast<std::size_t>(K), 0);
    std::vector<float>& wts = level_weights[static_cast<std::size_t>(l)];
    wts.assign(n * static_cast<std::size_t>(K), 0.0f);
    for (std::size_t r = 0; r < level_rows.size(); ++r) {
        const std::size_t t = level_rows[r];
        lv.cluster[t] = a.cluster[r];
        lv.valid[t] = 1;
        std::copy_n(a.weights.begin() + static_cast<std::ptrdiff_t>(r * K), K, wts.begin() + static_cast<std::ptrdiff_t>(t * K));
    }
}

// The fine level of the chain of spatial levels, as this process holds it: its rows
// [fine_row0, fine_row0 + fine->height()) (none: null), every rank's rows (`owned`), and the
// valid level-0 texels under each texel (`count`).
struct LevelChain {
    std::vector<RowSpan> owned;
    const SurfaceLightField* fine = nullptr;
    int fine_row0 = 0;
    std::optional<SurfaceLightField> fine_store;
    std::vector<std::uint32_t> count;
    int fw = 0, fh = 0;
};

// The fine level's rows, fine_row[y] (null: not held): this process's, and the halo: a rank
// whose first owned row is odd sends it to the owner of the row before, here into `halo`.
// Collective.
std::vector<const float*> fine_rows_with_halo(const LevelChain& chain, int l, std::size_t values, std::vector<float>& halo) {
    const int ranks = dist::world().size, rank = dist::world().rank;
    const SurfaceLightField* fine = chain.fine;
    const int fw = chain.fw, fh = chain.fh, fine_row0 = chain.fine_row0;
    const std::vector<RowSpan>& owned = chain.owned;
    const std::size_t row_values = static_cast<std::size_t>(fw) * values;
    std::vector<const float*> fine_row(static_cast<std::size_t>(fh), nullptr);
    if (fine)
        for (int y = 0; y < fine->height(); ++y)
            fine_row[static_cast<std::size_t>(fine_row0 + y)] = fine->data() + static_cast<std::size_t>(y) * row_values;
    if (dist::world().distributed()) {
        std::vector<std::vector<std::uint8_t>> to_rank(static_cast<std::size_t>(ranks));
        const RowSpan me = owned[static_cast<std::size_t>(rank)];
        if (!me.empty() && me.begin % 2 == 1)
            for (int p = 0; p < ranks; ++p)
                if (owned[static_cast<std::size_t>(p)].contains(me.begin - 1)) {
                    SLF_CHECK(fine_row[static_cast<std::size_t>(me.begin)], "level {}: row {} not held", l - 1, me.begin);
                    to_rank[static_cast<std::size_t>(p)] = to_bytes(fine_row[static_cast<std::size_t>(me.begin)], row_values);
                }
        const auto got = dist::exchange(to_rank);
        for (const auto& part : got)
            if (!part.empty()) {
                SLF_CHECK(part.size() == row_values * sizeof(float) && me.end < fh, "level {}: a halo row of {} bytes", l - 1,
                          part.size());
                halo.resize(row_values);
                std::memcpy(halo.data(), part.data(), part.size());
                fine_row[static_cast<std::size_t>(me.end)] = halo.data();
            }
    }
    return fine_row;
}

// Every rank's rows of the level above: the rows of level l + 1 over its rows of level l.
std::vector<RowSpan> coarse_partition(const std::vector<RowSpan>& owned) {
    std::vector<RowSpan> coarse_owned(owned.size());
    for (std::size_t r = 0; r < owned.size(); ++r)
        coarse_owned[r] = owned[r].empty() ? RowSpan{(owned[r].begin + 1) / 2, (owned[r].begin + 1) / 2}
                                           : RowSpan{(owned[r].begin + 1) / 2, (owned[r].end + 1) / 2};
    return coarse_owned;
}

// The reassignment of level l's valid texels level_rows (of a cw-wide level; this process's rows
// `mine` of it in `coarse`) to the model, every rank getting every texel's result: in
// kAssignBlockRows blocks of the level's valid texels counted from the first (one process's
// blocks), each rank assigns the blocks that start among its own texels [s0, s1), the rows of
// its own in place, and receives the rest of its last block from the ranks after it; its first
// rows, before its first block start, go to the rank assigning the block they belong to.
// Collective.
Assignment assign_level(const SurfaceLightField& coarse, RowSpan mine, int cw, const std::vector<RowSpan>& coarse_owned,
                        const std::vector<std::uint32_t>& level_rows, const std::vector<std::uint32_t>& columns, std::size_t values,
                        const LocalPcaModel& model, int l) {
    const int ranks = dist::world().size, rank = dist::world().rank;
    const int K = model.components;
    const std::size_t n_level = level_rows.size();
    const auto row_at = [&](int y) {
        return static_cast<std::size_t>(
            std::lower_bound(level_rows.begin(), level_rows.end(),
                             static_cast<std::uint32_t>(static_cast<std::size_t>(y) * static_cast<std::size_t>(cw))) -
            level_rows.begin());
    };
    std::vector<RowRange> segment(static_cast<std::size_t>(ranks));
    for (int r = 0; r < ranks; ++r) {
        const RowSpan o = coarse_owned[static_cast<std::size_t>(r)];
        if (!o.empty()) segment[static_cast<std::size_t>(r)] = {row_at(o.begin), row_at(o.end)};
    }
    constexpr std::size_t B = kAssignBlockRows;
    const auto up = [](std::size_t r) { return (r + B - 1) / B * B; };
    // Rank q assigns rows [first, last): from its first block start to the end of its last block.
    const auto assigned = [&](int q) {
        const RowRange sg = segment[static_cast<std::size_t>(q)];
        const std::size_t first = up(sg.begin);
        return first < sg.end ? RowRange{first, std::min(n_level, up(sg.end))} : RowRange{};
    };
    const RowRange own = segment[static_cast<std::size_t>(rank)];
    const RowRange mine_rows = assigned(rank);
    const std::size_t dims = columns.size();
    // Rows [a, b) of this process's own, restricted to the fit's columns, into dst.
    const auto pack = [&](std::size_t a, std::size_t b, float* dst) {
        for (std::size_t r = a; r < b; ++r) {
            const float* x = coarse.texel(level_rows[r] - static_cast<std::size_t>(mine.begin) * static_cast<std::size_t>(cw));
            for (std::size_t j = 0; j < dims; ++j) dst[(r - a) * dims + j] = x[columns[j]];
        }
    };
    // The rest of this process's last block: [tail_begin, mine_rows.end), of which rows from
    // own.end on come from other ranks.
    const std::size_t full_end = mine_rows.size() > 0 ? mine_rows.begin + (std::min(own.end, mine_rows.end) - mine_rows.begin) / B * B
                                                      : 0;
    std::vector<float> tail(mine_rows.size() > 0 ? (mine_rows.end - full_end) * dims : 0);
    if (mine_rows.size() > 0) pack(full_end, std::min(own.end, mine_rows.end), tail.data());
    if (dist::world().distributed()) {
        std::vector<std::vector<std::uint8_t>> to_rank(static_cast<std::size_t>(ranks));
        for (int q = 0; q < ranks; ++q) {
            if (q == rank) continue;
            const RowRange aq = assigned(q);
            const std::size_t a = std::max(own.begin, aq.begin), b = std::min(own.end, aq.end);
            if (a >= b) continue;
            std::vector<std::uint8_t>& bytes = to_rank[static_cast<std::size_t>(q)];
            bytes.resize((b - a) * dims * sizeof(float));
            pack(a, b, reinterpret_cast<float*>(bytes.data()));
        }
        const auto got = dist::exchange(to_rank);
        for (int q = 0; q < ranks; ++q) {
            if (q == rank) continue;
            const RowRange from = segment[static_cast<std::size_t>(q)];
            const std::size_t a = std::max(from.begin, mine_rows.begin), b = std::min(from.end, mine_rows.end);
            const auto& part = got[static_cast<std::size_t>(q)];
            SLF_CHECK(part.size() == (a < b ? (b - a) * dims * sizeof(float) : 0) && (a >= b || a >= full_end),
                      "level {}: {} bytes from rank {}", l, part.size(), q);
            if (!part.empty()) std::memcpy(tail.data() + (a - full_end) * dims, part.data(), part.size());
        }
    }
    Assignment a;
    if (mine_rows.size() > 0) {
        // The whole blocks of its own, in place; then the last block from `tail`.
        FitData in_place;
        in_place.data = coarse.data();
        in_place.stride = values;
        in_place.base = static_cast<std::uint64_t>(mine.begin) * static_cast<std::uint64_t>(cw);
        in_place.columns = columns;
        in_place.rows.assign(level_rows.begin() + static_cast<std::ptrdiff_t>(mine_rows.begin),
                             level_rows.begin() + static_cast<std::ptrdiff_t>(full_end));
        if (!in_place.rows.empty()) assign_rows(in_place, model, a);
        if (full_end < mine_rows.end) {
            FitData last;
            last.data = tail.data();
            last.stride = dims;
            last.columns.resize(dims);
            std::iota(last.columns.begin(), last.columns.end(), 0u);
            last.rows.resize(mine_rows.end - full_end);
            std::iota(last.rows.begin(), last.rows.end(), 0u);
            const Assignment b = assign_rows(last, model);
            a.cluster.insert(a.cluster.end(), b.cluster.begin(), b.cluster.end());
            a.weights.insert(a.weights.end(), b.weights.begin(), b.weights.end());
            a.error.insert(a.error.end(), b.error.begin(), b.error.end());
        }
    }
    if (dist::world().distributed()) {
        a.cluster = dist::allgather<std::uint32_t>(a.cluster);
        a.weights = dist::allgather<float>(a.weights);
    }
    SLF_CHECK(a.cluster.size() == n_level && a.weights.size() == n_level * static_cast<std::size_t>(K),
              "level {}: {} of {} texels assigned", l, a.cluster.size(), n_level);
    return a;
}

// Levels: cluster and float weights per texel, level 0 from the fit's assignment. Level l + 1's
// rows are computed by the ranks owning level l's even rows (the partition halves with each
// level), from their rows and the next rank's first row when that one is odd (sent to them);
// each level's valid texels are reassigned in one process's 256-row blocks, a block by the rank
// holding its start, and every rank gets every texel's result (assign_level). Collective.
LevelWeights compute_levels(CompressedSlf& out, const Source& src, const Level0Rows& l0, const SurfaceLightField* slf,
                            const DirectionSet& target, std::size_t values, const std::vector<std::uint32_t>& columns,
                            const FitData& data, const FitResult& fit, int levels, int cluster_block) {
    const int W = src.width, H = src.height;
    const int level_count = levels > 0 ? std::min(levels, full_mip_chain(W, H)) : full_mip_chain(W, H);
    LevelWeights level_weights(static_cast<std::size_t>(level_count));
    out.levels.resize(static_cast<std::size_t>(level_count));
    store_level(out, level_weights, 0, W, H, data.rows, fit.assignment);
    LevelChain chain;
    chain.count.resize(static_cast<std::size_t>(W) * static_cast<std::size_t>(H));
    for (std::size_t t = 0; t < chain.count.size(); ++t) chain.count[t] = (*src.mask)[t] ? 1u : 0u;
    chain.owned = l0.owned;
    chain.fine = slf;
    chain.fine_row0 = src.row0;
    chain.fw = W, chain.fh = H;
    for (int l = 1; l < level_count; ++l) {
        const int fw = chain.fw, fh = chain.fh;
        const int cw = (fw + 1) / 2, ch = (fh + 1) / 2;
        std::vector<float> halo;
        const std::vector<const float*> fine_row = fine_rows_with_halo(chain, l, values, halo);
        std::vector<RowSpan> coarse_owned = coarse_partition(chain.owned);
        const RowSpan mine = coarse_owned[static_cast<std::size_t>(dist::world().rank)];
        SurfaceLightField coarse = downsample_rows(fine_row, fw, fh, chain.count, target, mine.begin, mine.end);
        std::vector<std::uint32_t> coarse_count = downsample_counts(chain.count, fw, fh);
        std::vector<std::uint32_t> level_rows;
        for (std::size_t t = 0; t < coarse_count.size(); ++t)
            if (coarse_count[t] > 0) level_rows.push_back(static_cast<std::uint32_t>(t));
        Assignment a = assign_level(coarse, mine, cw, coarse_owned, level_rows, columns, values, fit.model, l);
        if (cluster_block > 1 && !level_rows.empty()) {
            FitData fd;
            fd.data = coarse.data();
            fd.stride = values;
            fd.base = static_cast<std::uint64_t>(mine.begin) * static_cast<std::uint64_t>(cw);
            fd.columns = columns;
            fd.rows = level_rows;
            assign_blocks(fd, fit.model, cw, cluster_block, a);
        }
        store_level(out, level_weights, l, cw, ch, level_rows, a);
        chain.fine_store = coarse.texel_count() > 0 ? std::optional<SurfaceLightField>(std::move(coarse)) : std::nullopt;
        chain.fine = chain.fine_store ? &*chain.fine_store : nullptr;
        chain.fine_row0 = mine.begin;
        chain.owned = std::move(coarse_owned);
        chain.count.swap(coarse_count);
        chain.fw = cw, chain.fh = ch;
    }
    return level_weights;
}

constexpr float kGutterBlockImportance = 0.1f;

// Cluster blocks after the gutter dilation: every texel of a block takes the block's cluster
// (that of its covered texels, which assign_blocks made one; without any, that of its first
// filled texel; else 0). A gutter texel filled from a texel of another cluster gets the
// projection of that texel's reconstruction (in-disk values) on the block's cluster.
void cohere_gutter(const CompressedSlf& out, CompressedLevel& lv, const std::vector<std::uint8_t>& filled) {
    const int cb = out.cluster_block, K = out.components, w = lv.width, h = lv.height;
    const DirectionSet map = out.directions();
    std::vector<std::uint32_t> cols;
    for (std::size_t d = 0; d < map.size(); ++d)
        if (map.in_domain(d))
            for (std::uint32_t c = 0; c < 3; ++c) cols.push_back(static_cast<std::uint32_t>(d * 3 + c));
    const bool ranged = out.encoding != WeightEncoding::Half;
    const auto lo = [&](std::uint32_t c, int k) { return ranged ? out.range_lo[static_cast<std::size_t>(c) * K + k] : 0.0f; };
    const auto hi = [&](std::uint32_t c, int k) { return ranged ? out.range_hi[static_cast<std::size_t>(c) * K + k] : 0.0f; };
    const int bw = (w + cb - 1) / cb, bh = (h + cb - 1) / cb;
    parallel_for(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh), 256, [&](std::size_t b0, std::size_t b1) {
        std::vector<float> y(cols.size());
        std::vector<std::size_t> texels;
        for (std::size_t b = b0; b < b1; ++b) {
            const int x0 = static_cast<int>(b % static_cast<std::size_t>(bw)) * cb,
                      y0 = static_cast<int>(b / static_cast<std::size_t>(bw)) * cb;
            texels.clear();
            for (int dy = 0; dy < cb && y0 + dy < h; ++dy)
                for (int dx = 0; dx < cb && x0 + dx < w; ++dx)
                    texels.push_back(static_cast<std::size_t>(y0 + dy) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x0 + dx));
            std::uint32_t bc = 0;
            bool found = false;
            for (std::size_t t : texels)
                if (!found && lv.valid[t]) bc = lv.cluster[t], found = true;
            for (std::size_t t : texels)
                if (!found && filled[t]) bc = lv.cluster[t], found = true;
            for (std::size_t t : texels) {
                const std::uint32_t s = lv.cluster[t];
                if (s == bc) continue;
                SLF_CHECK(!lv.valid[t], "cohere_gutter: a covered texel outside its block's cluster");
                if (filled[t] && K > 0) {
                    std::uint16_t* code = lv.weights.data() + t * static_cast<std::size_t>(K);
                    for (std::size_t j = 0; j < cols.size(); ++j) y[j] = out.layer(static_cast<int>(s), 0)[cols[j]];
                    for (int k = 0; k < K; ++k) {
                        const float wk = decode_weight(code[k], out.encoding, lo(s, k), hi(s, k));
                        const float* bk = out.layer(static_cast<int>(s), k + 1);
                        for (std::size_t j = 0; j < cols.size(); ++j) y[j] += wk * bk[cols[j]];
                    }
                    const float* mb = out.layer(static_cast<int>(bc), 0);
                    for (int k = 0; k < K; ++k) {
                        const float* bk = out.layer(static_cast<int>(bc), k + 1);
                        double p = 0;
                        for (std::size_t j = 0; j < cols.size(); ++j) p += double(bk[cols[j]]) * (y[j] - mb[cols[j]]);
                        float v = static_cast<float>(p);
                        v = ranged ? std::clamp(v, lo(bc, k), hi(bc, k)) : std::clamp(v, -kHalfMax, kHalfMax);
                        code[k] = encode_weight(v, out.encoding, lo(bc, k), hi(bc, k));
                    }
                }
                lv.cluster[t] = bc;
            }
        }
    });
}

// Quantisation of every level's weights with per-cluster, per-component ranges over the covered
// texels of all levels (8 and 16 bits, blocks of 8-bit codes; HALF: unranged), then the gutter
// dilation and, for the block encodings, the blocks of the dilated codes.
void quantise_levels(CompressedSlf& out, const LevelWeights& level_weights, int gutter_rings) {
    const int C = out.clusters, K = out.components;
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
        if (out.cluster_block > 1) {
            std::vector<std::uint8_t> filled;
            dilate_level(lv, K, gutter_rings, &filled);
            cohere_gutter(out, lv, filled);
        } else {
            dilate_level(lv, K, gutter_rings);
        }
        if (is_block_encoding(out.encoding)) {
            // The codes' error in radiance: a code step is (hi - lo) / 255 of a weight on an
            // orthonormal component, so texel t's squared error counts (hi - lo)^2; the gutter
            // (read by filtering at chart borders only) a tenth of that.
            // Targets: the unrounded codes of the covered texels, the dilated codes elsewhere.
            std::vector<float> importance(lv.weights.size(), 0.0f), target(lv.weights.size(), 0.0f);
            for (std::size_t t = 0; t < lv.texel_count(); ++t)
                for (int k = 0; k < K; ++k) {
                    const std::size_t r = static_cast<std::size_t>(lv.cluster[t]) * K + k;
                    const float span = out.range_hi[r] - out.range_lo[r];
                    importance[t * K + k] = span * span * (lv.valid[t] ? 1.0f : kGutterBlockImportance);
                    target[t * K + k] = lv.valid[t] && span > 0
                                            ? std::clamp((wts[t * K + k] - out.range_lo[r]) / span * 255.0f, 0.0f, 255.0f)
                                            : static_cast<float>(lv.weights[t * K + k]);
                }
            encode_level_blocks(lv, out.encoding, K, target, importance);
        }
    }
}

CompressResult compress_rows(const Source& src, const CompressOptions& options, const IterationCallback& on_iteration) {
    const auto t_start = std::chrono::steady_clock::now();
    CompressResult result;
    CompressStats& stats = result.stats;
    check_compress_options(options);
    const int W = src.width, H = src.height, rank = dist::world().rank;
    auto t0 = std::chrono::steady_clock::now();
    // The fit's rows (the valid texels) and every rank's level-0 rows.
    std::vector<std::uint32_t> rows;
    for (std::size_t t = 0; t < src.mask->size(); ++t)
        if ((*src.mask)[t]) rows.push_back(static_cast<std::uint32_t>(t));
    const Level0Rows l0 = level0_rows(rows, W, H, options.fit.shard_rows);
    const RowSpan band = l0.band[static_cast<std::size_t>(rank)];
    SLF_CHECK(band.empty() || (src.row0 <= band.begin && band.end <= src.row0 + held_rows(src)),
              "compress: rows {} to {} needed, {} to {} held", band.begin, band.end, src.row0, src.row0 + held_rows(src));
    check_finite_rows(src, l0.owned[static_cast<std::size_t>(rank)], src.where);
    check_fit_size(rows.size(), static_cast<std::size_t>(held_rows(src)) * static_cast<std::size_t>(W), src.directions, options);
    stats.seconds_prepare = seconds_since(t0);

    // Resample to the parabolic map the renderer filters.
    const DirectionSet target = DirectionSet::parabolic(options.map_side);
    std::optional<SurfaceLightField> resampled;
    t0 = std::chrono::steady_clock::now();
    if (src.rows && !(src.directions == target)) resampled = src.rows->resampled(target);
    const SurfaceLightField* slf = resampled ? &*resampled : src.rows;
    stats.seconds_resample = seconds_since(t0);

    const std::size_t values = target.size() * 3;
    std::vector<std::uint32_t> columns, rim;
    split_columns(target, columns, rim);

    t0 = std::chrono::steady_clock::now();
    const FitData data = fit_data_of(src, slf, values, columns, rows);
    stats.seconds_prepare += seconds_since(t0);
    stats.valid_texels = data.rows.size();
    stats.weighted_dims = columns.size();
    if (data.rows.empty()) throw Error("compress input", "at least one valid texel", "none");

    const FitOptions fo = fit_options_of(options, data, W, H);
    FitResult fit = run_fit(data, fo, options.method, on_iteration, stats);
    if (options.cluster_block > 1) {
        t0 = std::chrono::steady_clock::now();
        block_fit(data, fo, options, W, fit);
        stats.seconds_block_fit = seconds_since(t0);
        stats.seconds_fit += stats.seconds_block_fit;
    }
    CompressedSlf& out = result.compressed;
    set_header(out, options, src, fit, fo.clusters, fo.components);

    t0 = std::chrono::steady_clock::now();
    fill_bases(out, data, fit, columns, rim, values, options.fit.shard_rows);
    stats.seconds_rim = seconds_since(t0);

    t0 = std::chrono::steady_clock::now();
    const LevelWeights level_weights = compute_levels(out, src, l0, slf, target, values, columns, data, fit, options.levels,
                                                      options.cluster_block);
    fit = FitResult{};
    stats.seconds_levels = seconds_since(t0);

    t0 = std::chrono::steady_clock::now();
    quantise_levels(out, level_weights, options.gutter_rings);
    if (out.half_bases)
        for (float& v : out.bases) v = static_cast<float>(Imath::half(v));
    stats.seconds_quantise = seconds_since(t0);
    stats.seconds_total = seconds_since(t_start);
    return result;
}

}  // namespace

SurfaceLightField downsample_level(const SurfaceLightField& fine, const std::vector<std::uint32_t>& fine_count,
                                   std::vector<std::uint32_t>& coarse_count) {
    const int fw = fine.width(), fh = fine.height();
    std::vector<const float*> fine_row(static_cast<std::size_t>(fh));
    for (int y = 0; y < fh; ++y) fine_row[static_cast<std::size_t>(y)] = fine.texel(fine.texel_index(0, y));
    coarse_count = downsample_counts(fine_count, fw, fh);
    return downsample_rows(fine_row, fw, fh, fine_count, fine.directions(), 0, (fh + 1) / 2);
}

void dilate_level(CompressedLevel& level, int components, int rings, std::vector<std::uint8_t>* filled_out) {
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
    if (filled_out) *filled_out = std::move(filled);
}

std::pair<int, int> compress_band_rows(const std::vector<std::uint8_t>& atlas_mask, int width, int height,
                                       const CompressOptions& options) {
    std::vector<std::uint32_t> rows;
    for (std::size_t t = 0; t < atlas_mask.size(); ++t)
        if (atlas_mask[t]) rows.push_back(static_cast<std::uint32_t>(t));
    const RowSpan b = level0_rows(rows, width, height, options.fit.shard_rows).band[static_cast<std::size_t>(dist::world().rank)];
    return {b.begin, b.end};
}

CompressResult compress(const SurfaceLightField& input, const CompressOptions& options, const IterationCallback& on_iteration) {
    Source src;
    src.rows = &input;
    src.width = input.width(), src.height = input.height();
    src.mask = &input.mask();
    src.directions = input.directions();
    src.provenance = input.provenance();
    src.where = "compress input";
    return compress_rows(src, options, on_iteration);
}

CompressResult compress_band(const SlfBand& band, const std::string& where, const CompressOptions& options,
                             const IterationCallback& on_iteration) {
    Source src;
    src.rows = band.slf.texel_count() > 0 ? &band.slf : nullptr;
    src.row0 = band.first_row;
    src.width = band.info.width, src.height = band.info.height;
    src.mask = &band.atlas_mask;
    src.directions = band.info.directions;
    src.provenance = band.info.provenance;
    src.where = where;
    SLF_CHECK(band.atlas_mask.size() == static_cast<std::size_t>(src.width) * static_cast<std::size_t>(src.height),
              "compress: a mask of {} texels for {} x {}", band.atlas_mask.size(), src.width, src.height);
    return compress_rows(src, options, on_iteration);
}

}  // namespace slf
