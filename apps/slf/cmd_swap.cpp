// slf swap Li.exr --btf M.btf.exr -o M.slfc: the designer's material swap -- generation and
// compression in one call, timed per stage. The projected Li is cached (--li-cache, default
// Li.exr's folder/.slf-cache/<name>.<basis>.proj), and so is the projected BTF (--btf-cache,
// default beside the BTF in .slf-cache/<name>.<basis>.<li directions>.proj), so that a swap pays
// only the convolution and the compression. The clustering is seeded and iterated on a
// subsample, then at most --warm-iterations iterations run on all texels; or, with --warm-start
// PREVIOUS.slfc (same atlas; its cluster count and uv scale are adopted unless --clusters /
// --uv-scale are given), it starts from that file's level-0 texel -> cluster assignment instead (fast, but a different material's
// clusters fit the new one poorly: see bench/swap.cpp). --cold: a fit from scratch with the slf compress schedule.
#include "command.h"

#include "slf/compress/compressor.h"
#include "slf/compress/slfc_io.h"
#include "slf/compress/swap_schedule.h"
#include "slf/core/clock.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/generate/generator.h"
#include "slf/generate/projection_cache.h"
#include "slf/material/btf_io.h"
#include "slf/package/precompute.h"
#include "slf/package_format/manifest.h"
#include "slf/slf/exr_io.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <optional>

namespace slf::app {

namespace {

// The command line of `slf swap`.
struct SwapCli {
    std::string input, btf, output, basis = "sh:6", cache, btf_cache, lo_out, warm_start, object;
    float uv_scale = 1;
    int threads = 0, clusters = 128, components = 4, iterations = 30, warm_iterations = kSwapWarmIterations;
    bool json = false, no_cache = false, cold = false;
};

// The options whose presence, not only their value, decides something.
struct GivenOptions {
    CLI::Option *uv_scale, *clusters;
};

GivenOptions add_swap_options(CLI::App& sub, SwapCli& o) {
    sub.add_option("INCOMING", o.input, "Incoming SLF (Li.exr), or a scene package (ROOM.slfscene) with --object")->required();
    sub.add_option("--btf", o.btf, "Material (.btf.exr)")->required();
    sub.add_option("-o,--output", o.output, "Compressed outgoing SLF (.slfc); not with a scene package");
    sub.add_option("--object", o.object, "With a scene package: the object to re-generate and re-compress");
    sub.add_option("--basis", o.basis, "sh:ORDER, wavelet:K, lights (the BTF's own light directions: exact, L coefficients) or naive");
    CLI::Option* uv_scale = sub.add_option("--uv-scale", o.uv_scale,
                                           "BTF tile repetitions across the atlas (default: the --warm-start file's, "
                                           "a package object's own, else 1)")
                                ->check(CLI::PositiveNumber);
    sub.add_option("--li-cache", o.cache, "Projected-Li cache file (default: beside Li in .slf-cache/)");
    sub.add_option("--btf-cache", o.btf_cache, "Projected-BTF cache file (default: beside the BTF in .slf-cache/)");
    sub.add_flag("--no-cache", o.no_cache, "Neither read nor write the projected-Li and projected-BTF caches");
    sub.add_option("--warm-start", o.warm_start, "Previous material's .slfc to start the clustering from");
    sub.add_flag("--cold", o.cold, "Local PCA fit from scratch with slf compress's schedule (no swap preset, no warm start)");
    sub.add_option("--warm-iterations", o.warm_iterations, "Most local PCA iterations after a warm start")->check(CLI::Range(1, 10000));
    sub.add_option("--lo", o.lo_out, "Also write the raw outgoing SLF (.exr)");
    CLI::Option* clusters = sub.add_option("--clusters", o.clusters, "Local PCA clusters (default: the --warm-start file's, else 128)")
                                ->check(CLI::Range(1, 1 << 16));
    sub.add_option("--components", o.components, "Local PCA components per cluster")->check(CLI::Range(0, 64));
    sub.add_option("--iterations", o.iterations, "Most local PCA iterations")->check(CLI::Range(1, 10000));
    sub.add_option("--threads", o.threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
    sub.add_flag("--json", o.json, "Per-stage timings on stdout");
    return {uv_scale, clusters};
}

// A scene package's object re-generated and re-compressed in place (swap_package_object).
int swap_in_package(const SwapCli& o, bool uv_scale_given) {
    if (o.object.empty()) throw Error("--object", "the object of the scene package to swap", "none");
    if (!o.output.empty()) throw Error("-o", "no output with a scene package (the package is updated)", o.output);
    // The object's uv scale as precomputed (its manifest entry) unless --uv-scale is given.
    float uv_scale = o.uv_scale;
    if (!uv_scale_given) {
        const PackageManifest m = read_package(o.input);
        uv_scale = m.objects[m.object_index(o.object)].uv_scale;
    }
    const double seconds = swap_package_object(o.input, o.object, o.btf, uv_scale, {});
    if (o.json) print(nlohmann::json({{"package", o.input}, {"object", o.object}, {"seconds", seconds}}).dump(2) + "\n");
    else if (!global_options().quiet) print(fmt::format("{}: '{}' now wears {} ({:.2f} s)\n", o.input, o.object, o.btf, seconds));
    return 0;
}

// An incoming SLF file swapped to the material: the projections (cached), the convolution, the
// compression with the swap's schedule, the .slfc and the per-stage timings.
int swap_file(const SwapCli& o, bool uv_scale_given, bool clusters_given) {
    namespace fs = std::filesystem;
    if (!o.object.empty()) throw Error("--object", "a scene package as INCOMING", o.input);
    if (o.output.empty()) throw Error("-o", "the output .slfc", "none");
    BasisSpec basis = BasisSpec::parse(o.basis, "--basis");
    // lights: Li is projected on the BTF's own light directions, read from its header.
    if (basis.kind == BasisKind::Lights) basis = basis.bound_to(read_btf_info(o.btf).lights);
    nlohmann::json stages = nlohmann::json::object();
    auto t = std::chrono::steady_clock::now();
    const auto t_total = t;
    const fs::path cache = o.cache.empty() ? default_projection_cache_path(o.input, basis) : fs::path(o.cache);
    std::optional<ProjectedIncoming> li;
    bool cache_hit = false;
    if (!o.no_cache && basis.kind != BasisKind::Wavelet) li = read_projection_cache(cache, o.input, basis);
    SlfFileInfo li_info = read_slf_exr_info(o.input);
    check_incoming_input(li_info.provenance, o.input);
    // The previous material's .slfc (--warm-start): its clustering, and the uv scale and cluster
    // count it was made with unless given.
    std::optional<CompressedSlf> warm;
    if (!o.cold && !o.warm_start.empty()) {
        const auto tw = std::chrono::steady_clock::now();
        warm = read_slfc(o.warm_start);
        stages["read_warm_start"] = seconds_since(tw);
    }
    float uv_scale = o.uv_scale;
    if (!uv_scale_given && warm && warm->provenance.uv_scale > 0) uv_scale = warm->provenance.uv_scale;
    if (li) {
        cache_hit = true;
        stages["read_projected_li"] = seconds_since(t);
    } else {
        SurfaceLightField raw = read_slf_exr(o.input);
        stages["read_li"] = seconds_since(t);
        t = std::chrono::steady_clock::now();
        li = project_incoming(raw, basis);
        stages["project_li"] = seconds_since(t);
        if (!o.no_cache && !li->sparse()) write_projection_cache(cache, *li, o.input);
    }
    const DirectionSet views = DirectionSet::parabolic(8);
    const fs::path btf_cache = o.btf_cache.empty() ? default_btf_projection_cache_path(o.btf, basis, li->directions)
                                                   : fs::path(o.btf_cache);
    t = std::chrono::steady_clock::now();
    std::optional<ProjectedBtf> pb;
    if (!o.no_cache) pb = read_btf_projection_cache(btf_cache, o.btf, basis, li->directions, views);
    const bool btf_cache_hit = pb.has_value();
    if (pb) {
        stages["read_projected_btf"] = seconds_since(t);
    } else {
        Btf btf = read_btf_exr(o.btf);
        stages["read_btf"] = seconds_since(t);
        t = std::chrono::steady_clock::now();
        pb = project_btf(btf, li->directions, views, basis, o.btf);
        stages["project_btf"] = seconds_since(t);
        if (!o.no_cache) write_btf_projection_cache(btf_cache, *pb, o.btf);
    }
    t = std::chrono::steady_clock::now();
    SurfaceLightField lo = convolve(*li, *pb, {uv_scale});
    lo.set_provenance(outgoing_provenance(li_info.provenance, li_info.directions.name(), o.btf, uv_scale, "slf swap"));
    stages["convolve"] = seconds_since(t);
    if (!o.lo_out.empty()) write_slf_exr(o.lo_out, lo);
    CompressOptions co;
    co.fit.clusters = warm && !clusters_given ? warm->clusters : o.clusters;
    co.fit.components = o.components;
    co.fit.max_iterations = o.iterations;
    // Warm start from an explicit --warm-start only; it must match the atlas and cluster count.
    std::string warm_from;
    if (warm) {
        const fs::path prev = fs::path(o.warm_start);
        {
            CompressedSlf& p = *warm;
            const bool match = p.atlas_width == lo.width() && p.atlas_height == lo.height() && p.clusters == co.fit.clusters &&
                               p.method == CompressionMethod::LocalPca && !p.levels.empty();
            if (match) {
                use_swap_warm_start(co, std::move(p.levels[0].cluster), o.warm_iterations);
                warm_from = prev.string();
            } else {
                throw Error(
                    prev.string(),
                    fmt::format("a local PCA .slfc of a {} x {} atlas with {} clusters", lo.width(), lo.height(), co.fit.clusters),
                    fmt::format("{} x {}, {} clusters ({})", p.atlas_width, p.atlas_height, p.clusters, to_string(p.method)));
            }
        }
    }
    if (!o.cold && warm_from.empty()) use_swap_schedule(co, o.warm_iterations);
    t = std::chrono::steady_clock::now();
    CompressResult r = compress(lo, co);
    stages["compress"] = seconds_since(t);
    t = std::chrono::steady_clock::now();
    write_slfc(o.output, r.compressed);
    stages["write_slfc"] = seconds_since(t);
    const double total = seconds_since(t_total);
    // The swap proper: what a material change costs once Li and the BTF are projected.
    const double swap = stages["convolve"].get<double>() + stages["compress"].get<double>();
    int iterations = 0;
    for (const auto& it : r.stats.iterations) iterations += it.accepted;
    nlohmann::json j = {{"incoming", o.input},
                        {"btf", o.btf},
                        {"output", o.output},
                        {"basis", basis.name()},
                        {"atlas", {li_info.width, li_info.height}},
                        {"li_cache", cache_hit ? "hit" : "miss"},
                        {"btf_cache", btf_cache_hit ? "hit" : "miss"},
                        {"warm_start", warm_from},
                        {"uv_scale", uv_scale},
                        {"clusters", co.fit.clusters},
                        {"iterations", iterations},
                        {"fit_relative_rms", r.compressed.fit_relative_rms},
                        {"seconds", stages},
                        {"seconds_generation_and_compression", swap},
                        {"seconds_total", total}};
    if (o.json) {
        print(j.dump(2) + "\n");
    } else {
        std::string lines;
        for (auto& [k, v] : stages.items()) lines += fmt::format("  {:<20} {:8.3f} s\n", k, v.get<double>());
        print(
            fmt::format("{} ({} x {}, {}, Li cache {}, BTF cache {}, {})\n{}  {} iterations, fit relative RMS {:.5f}\n"
                        "  generation (convolution) + compression {:.3f} s, total {:.3f} s\n",
                        o.output, li_info.width, li_info.height, basis.name(), cache_hit ? "hit" : "miss", btf_cache_hit ? "hit" : "miss",
                        warm_from.empty() ? "cold start" : "warm start from " + warm_from, lines, iterations,
                        r.compressed.fit_relative_rms, swap, total));
    }
    return 0;
}

}  // namespace

std::function<int()> setup_swap(CLI::App& sub) {
    auto o = std::make_shared<SwapCli>();
    const GivenOptions given = add_swap_options(sub, *o);
    return [o, given] {
        const bool uv_scale_given = given.uv_scale->count() > 0, clusters_given = given.clusters->count() > 0;
        ThreadLimit limit(o->threads);
        if (is_scene_package(o->input)) return swap_in_package(*o, uv_scale_given);
        return swap_file(*o, uv_scale_given, clusters_given);
    };
}

}  // namespace slf::app
