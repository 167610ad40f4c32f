// Material swap benchmark (issue 6 target: generation + compression of a 512 x 512-texel
// incoming SLF in at most 10 s on 2 cores). The incoming SLF is the synthetic high-frequency one
// (synthetic_incoming.h) over the 768 hemicube directions: baking cushion-box's Li at 512 x 512
// takes far longer than a benchmark run. Stages, all with 2 threads, in one run:
//   Li projected once (per scene), each BTF projected once (per material; also the old
//   interpolate-to-every-incoming-direction projection on a small tile as a baseline, and the
//   projected-BTF cache write/read), then material A -> B: convolution + compression cold
//   (k-means++ seeding) and warm (started from A's texel -> cluster assignment).
// Quality: relative RMS of the decompressed level 0 against the uncompressed generated Lo
// (in-disk directions, valid texels). The load average (/proc/loadavg) is recorded before and
// after: the machine is shared.
#include "bench_util.h"

#include <fmt/format.h>

#include "slf/compress/compressor.h"
#include "slf/core/parallel.h"
#include "slf/directions/resample.h"
#include "slf/generate/generator.h"
#include "slf/generate/projection_cache.h"
#include "slf/generate/spherical_harmonics.h"
#include "slf/generate/synthetic_incoming.h"
#include "slf/material/synthetic.h"

#include <Eigen/Core>

#include <fstream>

using namespace slf;

namespace {

constexpr int kAtlas = 512;  // --atlas N overrides (e.g. 256 for profiling)
constexpr int kBtfSize = 64;
constexpr int kBaselineBtfSize = 8;  // tile of the interpolate-first baseline projection
constexpr int kThreads = 2;
constexpr float kUvScale = 4.0f;
constexpr int kWarmIterations = 3;
constexpr std::size_t kSwapSubsampleRows = 32768;
constexpr double kTargetSwapSeconds = 10;

std::string load_average() {
    std::ifstream in("/proc/loadavg");
    std::string line;
    std::getline(in, line);
    return line;
}

// The previous projection (before this benchmark's commit): BTF interpolated to every incoming
// direction per (spatial texel, view), then a V x D by D x K product per channel.
ProjectedBtf project_btf_interpolating(const Btf& btf, const DirectionSet& incoming, const DirectionSet& views, int order) {
    using M = Eigen::MatrixXf;
    const std::size_t D = incoming.size(), V = views.size(), K = static_cast<std::size_t>(sh::coefficient_count(order));
    // Y^T W (D x K), without the Loewdin step: the baseline's cost is the point, not its values.
    M b(static_cast<Eigen::Index>(D), static_cast<Eigen::Index>(K));
    std::vector<double> row(K);
    for (std::size_t d = 0; d < D; ++d) {
        sh::evaluate(order, incoming.direction(d).cast<double>(), row.data());
        for (std::size_t k = 0; k < K; ++k) b(Eigen::Index(d), Eigen::Index(k)) = static_cast<float>(row[k] * incoming.solid_angle(d));
    }
    ProjectedBtf out;
    out.width = btf.width(), out.height = btf.height(), out.dense_size = K;
    out.transfer.assign(btf.texel_count() * 3 * V * K, 0.0f);
    const Resampler rl(btf.lights(), incoming), rv(btf.views(), views);
    const std::size_t l_in = btf.light_count() * 3;
    parallel_for(btf.texel_count(), 1, [&](std::size_t s0, std::size_t s1) {
        std::vector<float> mixed(l_in), f(V * D * 3);
        M fc(static_cast<Eigen::Index>(V), static_cast<Eigen::Index>(D));
        for (std::size_t s = s0; s < s1; ++s) {
            for (std::size_t v = 0; v < V; ++v) {
                std::fill(mixed.begin(), mixed.end(), 0.0f);
                for (const auto& tap : rv.taps(v))
                    for (std::size_t i = 0; i < l_in; ++i) mixed[i] += tap.weight * btf.slice(s, tap.source)[i];
                rl.apply(mixed.data(), &f[v * D * 3], 3);
            }
            for (int c = 0; c < 3; ++c) {
                for (std::size_t v = 0; v < V; ++v)
                    for (std::size_t d = 0; d < D; ++d) fc(Eigen::Index(v), Eigen::Index(d)) = f[(v * D + d) * 3 + static_cast<std::size_t>(c)];
                Eigen::Map<M> tm(out.transfer.data() + (s * 3 + static_cast<std::size_t>(c)) * V * K, static_cast<Eigen::Index>(V),
                                 static_cast<Eigen::Index>(K));
                tm.noalias() = fc * b;
            }
        }
    });
    return out;
}

nlohmann::json compress_json(const CompressResult& r, double seconds, double quality) {
    nlohmann::json its = nlohmann::json::array();
    for (const auto& it : r.stats.iterations)
        its.push_back({{"iteration", it.iteration}, {"relative_rms", it.relative_rms}, {"moved", it.moved},
                       {"seconds", it.seconds}, {"accepted", it.accepted}});
    return {{"seconds", seconds}, {"seconds_fit", r.stats.seconds_fit}, {"seconds_levels", r.stats.seconds_levels},
            {"seconds_quantise", r.stats.seconds_quantise}, {"warm_start_subsample_iterations", r.stats.warm_start_iterations.size()},
            {"iterations", its}, {"relative_rms_vs_lo", quality}, {"fit_relative_rms", r.compressed.fit_relative_rms}};
}

}  // namespace

int main(int argc, char** argv) {
    const bench::Args args = bench::parse_args(argc, argv);
    int atlas = kAtlas;
    for (int i = 1; i + 1 < argc; i += 2)
        if (std::string(argv[i]) == "--atlas") atlas = std::max(16, std::atoi(argv[i + 1]));
    ThreadLimit limit(kThreads);
    nlohmann::json out;
    out["machine"] = bench::machine_json();
    out["threads"] = kThreads;
    out["load_average_start"] = load_average();
    out["incoming"] = {{"source", "make_synthetic_incoming (baking cushion-box at 512 x 512 is too slow for a benchmark)"},
                       {"atlas", atlas}};
    const DirectionSet incoming = DirectionSet::hemicube(), views = DirectionSet::parabolic(8);
    const BasisSpec basis = BasisSpec::spherical_harmonics(6);
    out["basis"] = basis.name();
    out["directions"] = incoming.name();

    // Per scene: Li, projected once.
    SurfaceLightField li_raw;
    const double t_make_li = bench::time_seconds([&] { li_raw = make_synthetic_incoming(atlas, atlas, incoming); });
    ProjectedIncoming li;
    const double t_li = bench::time_seconds([&] { li = project_incoming(li_raw, basis); });
    li_raw = SurfaceLightField();
    out["once_per_scene"] = {{"seconds_make_incoming", t_make_li}, {"seconds_project_li", t_li}};

    // Per material: the BTF, projected once (and cached).
    const std::string names[2] = {"leather-light", "fabric"};
    ProjectedBtf pb[2];
    nlohmann::json per_material = nlohmann::json::object();
    for (int m = 0; m < 2; ++m) {
        SyntheticBtfOptions bo;
        bo.size = kBtfSize;
        Btf btf;
        const double t_make = bench::time_seconds([&] { btf = make_synthetic_btf(names[m], bo); });
        const double t_proj = bench::time_seconds([&] { pb[m] = project_btf(btf, incoming, views, basis); });
        const auto source = args.work / (names[m] + ".stamp");
        { std::ofstream(source) << names[m]; }
        const auto cache = args.work / (names[m] + ".btf.proj");
        const double t_write = bench::time_seconds([&] { write_btf_projection_cache(cache, pb[m], source); });
        std::optional<ProjectedBtf> back;
        const double t_read = bench::time_seconds([&] { back = read_btf_projection_cache(cache, source, basis, incoming, views); });
        nlohmann::json j = {{"btf_size", kBtfSize}, {"lights", btf.light_count()}, {"seconds_make_btf", t_make},
                            {"seconds_project_btf", t_proj}, {"seconds_cache_write", t_write}, {"seconds_cache_read", t_read},
                            {"cache_bytes", pb[m].bytes()}, {"cache_round_trip_exact", back && back->transfer == pb[m].transfer}};
        if (m == 0) {
            // Baseline: the interpolate-first projection against the new one on a small tile.
            SyntheticBtfOptions small = bo;
            small.size = kBaselineBtfSize;
            Btf tile = make_synthetic_btf(names[m], small);
            const double t_old = bench::time_seconds([&] { (void)project_btf_interpolating(tile, incoming, views, basis.order); });
            const double t_new = bench::time_seconds([&] { (void)project_btf(tile, incoming, views, basis); });
            j["baseline_tile"] = kBaselineBtfSize;
            j["baseline_seconds_interpolate_first"] = t_old;
            j["baseline_seconds_own_light_directions"] = t_new;
            j["baseline_speedup"] = t_old / std::max(t_new, 1e-9);
        }
        per_material[names[m]] = j;
    }
    out["once_per_material"] = per_material;

    // Material A, compressed from scratch: the previous state of the design session.
    SurfaceLightField lo_a;
    const double t_conv_a = bench::time_seconds([&] { lo_a = convolve(li, pb[0], {kUvScale}); });
    CompressOptions co;
    CompressResult ra;
    const double t_comp_a = bench::time_seconds([&] { ra = compress(lo_a, co); });
    const double q_a = relative_rms_error(ra.compressed.decompress(0), lo_a);
    out["material_a"] = {{"name", names[0]}, {"seconds_convolve", t_conv_a}, {"compress", compress_json(ra, t_comp_a, q_a)}};
    lo_a = SurfaceLightField();

    // Swap to material B: cold, then warm from A's clustering.
    SurfaceLightField lo_b;
    const double t_conv_b = bench::time_seconds([&] { lo_b = convolve(li, pb[1], {kUvScale}); });
    CompressResult cold, warm;
    const double t_cold = bench::time_seconds([&] { cold = compress(lo_b, co); });
    const double q_cold = relative_rms_error(cold.compressed.decompress(0), lo_b);
    CompressOptions wo = co;
    wo.initial_cluster = ra.compressed.levels[0].cluster;
    wo.max_iterations = kWarmIterations;
    const double t_warm = bench::time_seconds([&] { warm = compress(lo_b, wo); });
    const double q_warm = relative_rms_error(warm.compressed.decompress(0), lo_b);
    // Swap preset without a usable previous clustering: seeding and most iterations on a
    // subsample of B itself, then a few iterations on all texels.
    CompressOptions so = co;
    so.warm_start_rows = kSwapSubsampleRows;
    so.warm_start_max_iterations = co.max_iterations;
    so.max_iterations = kWarmIterations;
    CompressResult sub;
    const double t_sub = bench::time_seconds([&] { sub = compress(lo_b, so); });
    const double q_sub = relative_rms_error(sub.compressed.decompress(0), lo_b);
    out["swap_subsample"] = {{"subsample_rows", kSwapSubsampleRows}, {"max_iterations", kWarmIterations},
                             {"compress", compress_json(sub, t_sub, q_sub)}, {"seconds_swap", t_conv_b + t_sub},
                             {"met", t_conv_b + t_sub <= kTargetSwapSeconds}};
    const double swap_cold = t_conv_b + t_cold, swap_warm = t_conv_b + t_warm;
    out["swap"] = {{"from", names[0]}, {"to", names[1]}, {"clusters", co.clusters}, {"components", co.components},
                   {"seconds_convolve", t_conv_b}, {"cold", compress_json(cold, t_cold, q_cold)},
                   {"warm", compress_json(warm, t_warm, q_warm)}, {"warm_max_iterations", kWarmIterations},
                   {"seconds_swap_cold", swap_cold}, {"seconds_swap_warm", swap_warm},
                   {"target_seconds", kTargetSwapSeconds}, {"met_warm", swap_warm <= kTargetSwapSeconds},
                   {"met_cold", swap_cold <= kTargetSwapSeconds}};
    out["load_average_end"] = load_average();
    bench::write_json(args, out);
    std::fprintf(stderr, "%s\n",
                 fmt::format("swap {} -> {}: convolution {:.2f} s + compression cold {:.2f} s (rel. RMS {:.4f}) / warm {:.2f} s "
                             "(rel. RMS {:.4f}); BTF projection {:.2f} s once per material; Li projection {:.2f} s once\n",
                             names[0], names[1], t_conv_b, t_cold, q_cold, t_warm, q_warm,
                             per_material[names[1]]["seconds_project_btf"].get<double>(), t_li)
                     .c_str());
    return 0;
}
