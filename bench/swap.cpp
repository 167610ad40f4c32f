// Material swap benchmark (target: generation + compression + write of a 1024 x 1024
// texel, 128 x 4 material swap in at most 10 s on 2 cores, error within 5% of a cold full fit).
// The incoming SLF is bake-derived (cushion_li.h): cushion-box's cushion, Li path-traced once at
// a low sample count over the 768 hemicube directions, projected on SH order 6, cached in
// <folder of --out>/cache and reused. Stages, all with 2 threads, in one run:
//   Li projected once (per scene; read from the cache), each BTF projected once (per material;
//   also the old interpolate-to-every-incoming-direction projection on a small tile as a
//   baseline, and the projected-BTF cache write/read), then material A -> B: convolution +
//   compression + write with the swap preset (`slf swap`: seeding and iterations on a subsample,
//   then a few on all texels), warm (from A's texel -> cluster assignment), with the default
//   `slf compress` schedule, and the cold full fit it is judged against (the reference
//   schedule: up to 30 iterations on all texels).
// Quality: relative RMS of the decompressed level 0 against the uncompressed generated Lo
// (in-disk directions, valid texels). The load average (/proc/loadavg) is recorded before and
// after: the machine is shared.
#include "bench_util.h"
#include "cushion_li.h"

#include <fmt/format.h>

#include "slf/compress/compressor.h"
#include "slf/compress/slfc_io.h"
#include "slf/compress/swap_schedule.h"
#include "slf/core/parallel.h"
#include "slf/directions/resample.h"
#include "slf/generate/generator.h"
#include "slf/generate/projection_cache.h"
#include "slf/generate/spherical_harmonics.h"
#include "slf/material/synthetic.h"

#include <Eigen/Core>

#include <fstream>
#include <sstream>

using namespace slf;
namespace fs = std::filesystem;

namespace {

constexpr int kAtlas = 1024;  // --atlas N overrides (e.g. 256 for profiling)
constexpr int kBtfSize = 64;
constexpr int kBaselineBtfSize = 8;  // tile of the interpolate-first baseline projection
constexpr int kThreads = 2;
constexpr float kUvScale = 4.0f;
constexpr double kTargetSwapSeconds = 10;
constexpr double kTargetErrorOverCold = 1.05;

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
                    for (std::size_t d = 0; d < D; ++d)
                        fc(Eigen::Index(v), Eigen::Index(d)) = f[(v * D + d) * 3 + static_cast<std::size_t>(c)];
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
        its.push_back({{"iteration", it.iteration},
                       {"relative_rms", it.relative_rms},
                       {"moved", it.moved},
                       {"seconds", it.seconds},
                       {"accepted", it.accepted}});
    return {{"seconds", seconds},
            {"seconds_fit", r.stats.seconds_fit},
            {"seconds_levels", r.stats.seconds_levels},
            {"seconds_quantise", r.stats.seconds_quantise},
            {"warm_start_subsample_iterations", r.stats.warm_start_iterations.size()},
            {"iterations", its},
            {"relative_rms_vs_lo", quality},
            {"fit_relative_rms", r.compressed.fit_relative_rms}};
}

}  // namespace

int main(int argc, char** argv) {
    const bench::Args args = bench::parse_args(argc, argv);
    int atlas = kAtlas;
    // --preset-rows N,M,... [--preset-final N]: for tuning the swap preset, only material B's
    // convolution and the preset with each subsample size (time and relative RMS printed; the
    // cold fit is not run).
    std::vector<std::size_t> preset_rows;
    int preset_final = kSwapFinalIterations;  // --preset-final N: iterations on all texels after it
    int convolve_repeats = 1;                 // --convolve-repeats N: times material B's convolution runs (profiling)
    for (int i = 1; i + 1 < argc; i += 2) {
        if (std::string(argv[i]) == "--preset-final") preset_final = std::max(1, std::atoi(argv[i + 1]));
        if (std::string(argv[i]) == "--convolve-repeats") convolve_repeats = std::max(1, std::atoi(argv[i + 1]));
        if (std::string(argv[i]) == "--atlas") atlas = std::max(16, std::atoi(argv[i + 1]));
        if (std::string(argv[i]) == "--preset-rows") {
            std::stringstream list(argv[i + 1]);
            for (std::string item; std::getline(list, item, ',');) preset_rows.push_back(std::stoul(item));
        }
    }
    ThreadLimit limit(kThreads);
    nlohmann::json out;
    out["machine"] = bench::machine_json();
    out["threads"] = kThreads;
    out["load_average_start"] = load_average();
    const DirectionSet incoming = DirectionSet::hemicube(), views = DirectionSet::parabolic(8);
    const fs::path cache_dir = (args.out.has_parent_path() ? args.out.parent_path() : fs::path(".")) / "cache";

    // Per scene: Li, projected once (bake-derived, cached).
    nlohmann::json li_info;
    ProjectedIncoming li;
    const double t_li = bench::time_seconds([&] { li = bench::cushion_projected_li(cache_dir, atlas, li_info); });
    const BasisSpec basis = li.basis;
    out["incoming"] = li_info;
    out["basis"] = basis.name();
    out["directions"] = incoming.name();
    out["once_per_scene"] = {{"seconds_projected_li", t_li}, {"cache_hit", li_info["cache_hit"]}};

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
        nlohmann::json j = {{"btf_size", kBtfSize},           {"lights", btf.light_count()},
                            {"seconds_make_btf", t_make},     {"seconds_project_btf", t_proj},
                            {"seconds_cache_write", t_write}, {"seconds_cache_read", t_read},
                            {"cache_bytes", pb[m].bytes()},   {"cache_round_trip_exact", back && back->transfer == pb[m].transfer}};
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

    if (!preset_rows.empty()) {
        SurfaceLightField lo;
        for (int r = 0; r < convolve_repeats; ++r) {
            const double t_conv = bench::time_seconds([&] { lo = convolve(li, pb[1], {kUvScale}); });
            std::fprintf(stderr, "convolution %.3f s\n", t_conv);
        }
        for (std::size_t rows : preset_rows) {
            CompressOptions so;
            so.fit.warm_start_rows = rows;
            so.fit.warm_start_max_iterations = 30;
            so.fit.final_max_iterations = preset_final;
            so.fit.reduced_max_iterations = 0;
            CompressResult r;
            const double t = bench::time_seconds([&] { r = compress(lo, so); });
            std::fprintf(stderr, "preset %zu rows: %.2f s (fit %.2f s, %zu subsample iterations), relative RMS %.6f\n", rows, t,
                         r.stats.seconds_fit, r.stats.warm_start_iterations.size(), relative_rms_error(r.compressed.decompress(0), lo));
            std::fprintf(stderr, "  prepare %.2f s, seeding %.2f s, levels %.2f s, rim %.2f s\n", r.stats.seconds_prepare,
                         r.stats.seconds_seeding, r.stats.seconds_levels, r.stats.seconds_rim);
            for (const StageReport& st : r.stats.stages)
                std::fprintf(stderr, "  stage: %zu rows, %d iterations, %.2f s\n", st.rows, st.iterations, st.seconds);
            for (const IterationReport& it : r.stats.iterations)
                std::fprintf(stderr, "  all rows: iteration %d %.2f s (assign %.2f, fit %.2f), moved %zu, rel. RMS %.6f\n", it.iteration,
                             it.seconds, it.seconds_assign, it.seconds_fit, it.moved, it.relative_rms);
        }
        return 0;
    }

    // Material A, compressed from scratch: the previous state of the design session.
    SurfaceLightField lo_a;
    const double t_conv_a = bench::time_seconds([&] { lo_a = convolve(li, pb[0], {kUvScale}); });
    CompressOptions co;  // the slf compress schedule
    CompressResult ra;
    const double t_comp_a = bench::time_seconds([&] { ra = compress(lo_a, co); });
    const double q_a = relative_rms_error(ra.compressed.decompress(0), lo_a);
    out["material_a"] = {{"name", names[0]}, {"seconds_convolve", t_conv_a}, {"compress", compress_json(ra, t_comp_a, q_a)}};
    lo_a = SurfaceLightField();

    // Swap to material B. Each variant: compression + write of the .slfc (the swap's output).
    SurfaceLightField lo_b;
    const double t_conv_b = bench::time_seconds([&] { lo_b = convolve(li, pb[1], {kUvScale}); });
    auto run = [&](const CompressOptions& o, const std::string& name, double& seconds, double& quality) {
        CompressResult r;
        seconds = bench::time_seconds([&] {
            r = compress(lo_b, o);
            write_slfc(args.work / (name + ".slfc"), r.compressed);
        });
        quality = relative_rms_error(r.compressed.decompress(0), lo_b);
        return r;
    };
    // The cold full fit: the reference schedule (warm start capped at 30 iterations, then up to
    // 30 on all texels).
    CompressOptions full = co;
    full.fit.warm_start_max_iterations = 0, full.fit.final_max_iterations = 0, full.fit.reduced_max_iterations = 0;
    full.fit.max_iterations = 30;
    double t_cold = 0, q_cold = 0, t_default = 0, q_default = 0, t_warm = 0, q_warm = 0, t_sub = 0, q_sub = 0;
    const CompressResult cold = run(full, "cold", t_cold, q_cold);
    const CompressResult dflt = run(co, "default", t_default, q_default);
    CompressOptions wo = co;
    use_swap_warm_start(wo, ra.compressed.levels[0].cluster);
    const CompressResult warm = run(wo, "warm", t_warm, q_warm);
    // Swap preset (slf swap without --warm-start): seeding and most iterations on a subsample
    // of B itself, then a few iterations on all texels.
    CompressOptions so = co;
    use_swap_schedule(so);
    const CompressResult sub = run(so, "swap", t_sub, q_sub);
    const double swap_sub = t_conv_b + t_sub;
    out["swap_subsample"] = {{"subsample_rows", kSwapSubsampleRows},
                             {"final_max_iterations", kSwapFinalIterations},
                             {"compress_and_write", compress_json(sub, t_sub, q_sub)},
                             {"seconds_swap", swap_sub},
                             {"error_over_cold", q_sub / q_cold},
                             {"target_seconds", kTargetSwapSeconds},
                             {"target_error_over_cold_at_most", kTargetErrorOverCold},
                             {"met", swap_sub <= kTargetSwapSeconds && q_sub / q_cold <= kTargetErrorOverCold}};
    const double swap_warm = t_conv_b + t_warm;
    out["swap"] = {{"from", names[0]},
                   {"to", names[1]},
                   {"atlas", atlas},
                   {"clusters", co.fit.clusters},
                   {"components", co.fit.components},
                   {"seconds_convolve", t_conv_b},
                   {"cold_full_fit", compress_json(cold, t_cold, q_cold)},
                   {"default_schedule", compress_json(dflt, t_default, q_default)},
                   {"warm", compress_json(warm, t_warm, q_warm)},
                   {"warm_max_iterations", kSwapWarmIterations},
                   {"seconds_swap_cold", t_conv_b + t_cold},
                   {"seconds_swap_default", t_conv_b + t_default},
                   {"seconds_swap_warm", swap_warm},
                   {"warm_error_over_cold", q_warm / q_cold},
                   {"default_error_over_cold", q_default / q_cold},
                   {"target_seconds", kTargetSwapSeconds},
                   {"met_warm", swap_warm <= kTargetSwapSeconds && q_warm / q_cold <= kTargetErrorOverCold}};
    out["load_average_end"] = load_average();
    bench::write_json(args, out);
    std::fprintf(stderr, "%s\n",
                 fmt::format("swap {} -> {} at {}^2: convolution {:.2f} s + compression and write: swap preset {:.2f} s "
                             "(rel. RMS {:.4f}, {:.3f} x cold), cold full fit {:.2f} s (rel. RMS {:.4f}), warm {:.2f} s "
                             "(rel. RMS {:.4f}); BTF projection {:.2f} s once per material",
                             names[0], names[1], atlas, t_conv_b, t_sub, q_sub, q_sub / q_cold, t_cold, q_cold, t_warm, q_warm,
                             per_material[names[1]]["seconds_project_btf"].get<double>())
                     .c_str());
    return 0;
}
