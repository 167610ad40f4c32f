// slf swap Li.exr --btf M.btf.exr -o M.slfc: the designer's material swap -- generation and
// compression in one call, timed per stage. The projected Li is cached (--li-cache, default
// Li.exr's folder/.slf-cache/<name>.<basis>.proj) so that a swap pays only the BTF projection,
// the convolution and the compression.
#include "command.h"

#include "slf/compress/compressor.h"
#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/generate/generator.h"
#include "slf/generate/projection_cache.h"
#include "slf/material/btf_io.h"
#include "slf/slf/exr_io.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>

namespace slf::app {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

std::function<int()> setup_swap(CLI::App& sub) {
    struct Options {
        std::string input, btf, output, basis = "sh:6", cache, lo_out;
        float uv_scale = 1;
        int threads = 0, clusters = 128, components = 4, iterations = 30;
        bool json = false, no_cache = false;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("INCOMING", o->input, "Incoming SLF (Li.exr)")->required();
    sub.add_option("--btf", o->btf, "Material (.btf.exr)")->required();
    sub.add_option("-o,--output", o->output, "Compressed outgoing SLF (.slfc)")->required();
    sub.add_option("--basis", o->basis, "sh:ORDER, wavelet:K or naive");
    sub.add_option("--uv-scale", o->uv_scale, "BTF tile repetitions across the atlas")->check(CLI::PositiveNumber);
    sub.add_option("--li-cache", o->cache, "Projected-Li cache file (default: beside Li in .slf-cache/)");
    sub.add_flag("--no-cache", o->no_cache, "Neither read nor write the projected-Li cache");
    sub.add_option("--lo", o->lo_out, "Also write the raw outgoing SLF (.exr)");
    sub.add_option("--clusters", o->clusters, "Local PCA clusters")->check(CLI::Range(1, 1 << 16));
    sub.add_option("--components", o->components, "Local PCA components per cluster")->check(CLI::Range(0, 64));
    sub.add_option("--iterations", o->iterations, "Most local PCA iterations")->check(CLI::Range(1, 10000));
    sub.add_option("--threads", o->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
    sub.add_flag("--json", o->json, "Per-stage timings on stdout");
    return [o] {
        namespace fs = std::filesystem;
        ThreadLimit limit(o->threads);
        const BasisSpec basis = BasisSpec::parse(o->basis, "--basis");
        nlohmann::json stages = nlohmann::json::object();
        auto t = std::chrono::steady_clock::now();
        const auto t_total = t;
        fs::path cache = o->cache.empty() ? fs::path(o->input).parent_path() / ".slf-cache" /
                                                (fs::path(o->input).filename().string() + "." + basis.name() + ".proj")
                                          : fs::path(o->cache);
        for (auto& ch : const_cast<std::string&>(cache.native()))
            if (ch == ':') ch = '_';
        std::optional<ProjectedIncoming> li;
        bool cache_hit = false;
        if (!o->no_cache && basis.kind != BasisKind::Wavelet) li = read_projection_cache(cache, o->input, basis);
        SlfFileInfo li_info = read_slf_exr_info(o->input);
        if (li) {
            cache_hit = true;
            stages["read_projected_li"] = seconds_since(t);
        } else {
            SurfaceLightField raw = read_slf_exr(o->input);
            stages["read_li"] = seconds_since(t);
            t = std::chrono::steady_clock::now();
            li = project_incoming(raw, basis);
            stages["project_li"] = seconds_since(t);
            if (!o->no_cache && !li->sparse()) write_projection_cache(cache, *li, o->input);
        }
        t = std::chrono::steady_clock::now();
        Btf btf = read_btf_exr(o->btf);
        stages["read_btf"] = seconds_since(t);
        t = std::chrono::steady_clock::now();
        ProjectedBtf pb = project_btf(btf, li->directions, DirectionSet::parabolic(8), basis, o->btf);
        stages["project_btf"] = seconds_since(t);
        t = std::chrono::steady_clock::now();
        SurfaceLightField lo = convolve(*li, pb, {o->uv_scale});
        stages["convolve"] = seconds_since(t);
        if (!o->lo_out.empty()) write_slf_exr(o->lo_out, lo);
        t = std::chrono::steady_clock::now();
        CompressOptions co;
        co.clusters = o->clusters;
        co.components = o->components;
        co.max_iterations = o->iterations;
        CompressResult r = compress(lo, co);
        stages["compress"] = seconds_since(t);
        t = std::chrono::steady_clock::now();
        write_slfc(o->output, r.compressed);
        stages["write_slfc"] = seconds_since(t);
        const double total = seconds_since(t_total);
        const double swap = stages["project_btf"].get<double>() + stages["convolve"].get<double>() + stages["compress"].get<double>();
        nlohmann::json j = {{"incoming", o->input}, {"btf", o->btf}, {"output", o->output}, {"basis", basis.name()},
                            {"atlas", {li_info.width, li_info.height}}, {"li_cache", cache_hit ? "hit" : "miss"},
                            {"seconds", stages}, {"seconds_generation_and_compression", swap}, {"seconds_total", total}};
        if (o->json) {
            print(j.dump(2) + "\n");
        } else {
            std::string lines;
            for (auto& [k, v] : stages.items()) lines += fmt::format("  {:<20} {:8.3f} s\n", k, v.get<double>());
            print(fmt::format("{} ({} x {}, {}, Li cache {})\n{}  generation + compression {:.3f} s, total {:.3f} s\n", o->output,
                              li_info.width, li_info.height, basis.name(), cache_hit ? "hit" : "miss", lines, swap, total));
        }
        return 0;
    };
}

}  // namespace slf::app
