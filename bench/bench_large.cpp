// Large-scene benchmark (issue 29): the generated office interior (`slf scene generate`,
// slf/package/interior.h: 200 objects, about 1.1 M triangles, no uvs) imported at the preview
// density (every lightmap atlas generated), precomputed at `--quality preview`, then drawn at
// 1920 x 1080 from its overview camera with every object's SLF material against the plain
// diffuse-texture baseline of the same package (bench/package_frames.h, as bench_room). Reports
// the import and precompute times (the precompute's by stage, summed over the objects), the
// package's bytes on disk and on the GPU, the draw calls of a frame and the frame-time ratio.
//
// SLF_BENCH_LARGE_OBJECTS=N runs it on N objects instead (a quicker look). The commands run as
// `slf` does for a user (their --json summaries are read); the load average is recorded before
// and after: the machine is shared.
#include "package_frames.h"

#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/render/gl_context.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/package_camera.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>

using namespace slf;
using nlohmann::json;

namespace {

constexpr int kWidth = 1920, kHeight = 1080;
constexpr int kPairs = 7;
constexpr int kObjects = 200;
constexpr float kTexelDensity = 16;         // the preview preset's (bake/quality.h)
constexpr double kTargetPrecomputeS = 600;  // issue 29: preview precompute <= 10 minutes on 2 cores
constexpr double kTargetFrameRatio = 1.3;   // issue 29: frame <= 1.3 x the diffuse baseline at 1080p

std::string load_average() {
    std::ifstream in("/proc/loadavg");
    std::string line;
    std::getline(in, line);
    return line;
}

// Runs `cmd` (its --json summary on stdout), timed; exits on failure.
json run_json(const std::string& cmd, double& seconds) {
    const double t0 = bench::now_seconds();
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) {
        std::fprintf(stderr, "bench large: cannot run '%s'\n", cmd.c_str());
        std::exit(1);
    }
    std::string out;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    const int status = pclose(p);
    seconds = bench::now_seconds() - t0;
    if (status != 0) {
        std::fprintf(stderr, "bench large: '%s' failed (status %d)\n", cmd.c_str(), status);
        std::exit(1);
    }
    return json::parse(out);
}

std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

}  // namespace

int main(int argc, char** argv) {
    const bench::Args args = bench::parse_args(argc, argv);
    int objects = kObjects;
    if (const char* e = std::getenv("SLF_BENCH_LARGE_OBJECTS")) objects = std::atoi(e);
    const std::string slf = SLF_BINARY;
    const std::filesystem::path dir = args.work / "large";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    const std::string load_before = load_average();

    double gen_s = 0, import_s = 0, precompute_s = 0;
    const json gen = run_json(fmt::format("{} -q scene generate --objects {} --json -o {}", slf, objects, quoted(dir / "interior.glb")),
                              gen_s);
    const json imp = run_json(fmt::format("{} -q scene import {} --texel-density {} --json -o {}", slf, quoted(dir / "interior.glb"),
                                          kTexelDensity, quoted(dir / "scene" / "scene.json")),
                              import_s);
    std::ofstream(dir / "import.json") << imp.dump(1);
    const std::filesystem::path package = dir / "interior.slfscene";
    const json pre = run_json(
        fmt::format("{} -q precompute {} --quality preview --json -o {}", slf, quoted(dir / "scene" / "scene.json"), quoted(package)),
        precompute_s);
    std::ofstream(dir / "precompute.json") << pre.dump(1);
    // Where the precompute's time went: its stages summed over the objects, the rest apart.
    json stages = {{"bake", 0.0}, {"generate", 0.0}, {"denoise", 0.0}, {"compress", 0.0}};
    std::vector<std::pair<double, std::string>> slowest;
    for (const json& o : pre["objects"]) {
        double total = 0;
        for (const char* k : {"bake", "generate", "denoise", "compress"}) {
            const double s = o.value(std::string("seconds_") + k, 0.0);
            stages[k] = stages[k].get<double>() + s;
            total += s;
        }
        slowest.emplace_back(total, o["name"].get<std::string>());
    }
    double staged = 0;
    for (const auto& [k, v] : stages.items()) staged += v.get<double>();
    stages["outside_stages"] = pre["seconds"].get<double>() - staged;
    std::sort(slowest.rbegin(), slowest.rend());
    json slowest_json = json::array();
    for (std::size_t i = 0; i < std::min<std::size_t>(5, slowest.size()); ++i)
        slowest_json.push_back({{"name", slowest[i].second}, {"seconds", slowest[i].first}});

    std::uint64_t package_bytes = 0, slfc_bytes = 0;
    for (const auto& e : std::filesystem::recursive_directory_iterator(package))
        if (e.is_regular_file()) {
            package_bytes += e.file_size();
            if (e.path().extension() == ".slfc") slfc_bytes += e.file_size();
        }

    // The renderers' atlas check (check_atlas_fits: at most 2 % of the mesh's uv samples away from
    // valid texels), object by object: how many of the package's objects it refuses, the worst.
    json refused = json::array();
    std::size_t checked = 0;
    {
        const PackageManifest m = read_package(package);
        std::vector<std::pair<double, std::string>> bad;
        for (const PackageObject& o : m.objects) {
            ++checked;
            try {
                check_atlas_fits(prepare_mesh_for_rendering(load_mesh(o.mesh), o.mesh.string()), read_slfc(o.slfc), o.slfc.string());
            } catch (const Error& e) {
                const std::string what = e.what();
                const std::size_t at = what.find("found ");
                bad.emplace_back(at == std::string::npos ? 0.0 : std::atof(what.c_str() + at + 6), o.name);
            }
        }
        std::sort(bad.rbegin(), bad.rend());
        for (const auto& [percent, name] : bad) refused.push_back({{"name", name}, {"uncovered_percent", percent}});
    }
    // The frame: both variants of the package (bench/package_frames.h). A package the renderers
    // refuse (load_package_scene's checks) is reported as such, with the figures above.
    json frame, package_gpu;
    try {
        auto context = create_headless_context();
        bench::PackageFrames frames(package);
        const PackageManifest& m = frames.scene.manifest;
        Camera cam = package_camera(m, "overview");
        Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
        for (const Mesh& mesh : frames.scene.meshes)
            for (const Vec3f& p : mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        fit_clip_planes(cam, lo, hi);
        OffscreenRenderer r(kWidth, kHeight, 1);
        // Draw calls of one SLF frame: the mesh draws the frustum leaves, and the texel pass's
        // compute dispatches of the objects drawn.
        r.render(frames.slf.draws, cam);
        glFinish();
        const int draws = static_cast<int>(frames.slf.draws.size()) - r.last_culled_draws();
        std::size_t dispatches = 0, tiles_shaded = 0, tiles_total = 0;
        for (const auto& mat : frames.slf.materials) {
            dispatches += mat->last_texel_pass().dispatches;
            tiles_shaded += mat->last_texel_pass().tiles_shaded;
            tiles_total += mat->last_texel_pass().tiles_total;
        }
        const bench::PairedTimes t = bench::paired_times(kPairs, {[&] { return bench::frame_ms(r, frames.diffuse_draws, cam); },
                                                                  [&] { return bench::frame_ms(r, frames.slf.draws, cam); }});
        const double ratio = t.median_ratio(1);
        package_gpu = {{"gpu_texture_bytes", frames.slf.texture_bytes}, {"diffuse_baseline_gpu_bytes", frames.diffuse_bytes}};
        frame = {{"gl", context->info().summary()},
                 {"size", "1920x1080"},
                 {"camera", "overview"},
                 {"msaa", 1},
                 {"frames", bench::kFrameCount},
                 {"mesh_draw_calls", draws},
                 {"culled_draws", r.last_culled_draws()},
                 {"texel_pass_dispatches", dispatches},
                 {"texel_tiles_shaded", tiles_shaded},
                 {"texel_tiles_total", tiles_total},
                 {"slf_texel_trilinear_ms", t.median_ms(1)},
                 {"diffuse_trilinear_ms", t.median_ms(0)},
                 {"ratio", ratio},
                 {"pairs", kPairs},
                 {"ratios", t.ratios[1]},
                 {"target_ratio", kTargetFrameRatio},
                 {"met", ratio <= kTargetFrameRatio}};
    } catch (const std::exception& e) {
        frame = {{"error", e.what()}, {"target_ratio", kTargetFrameRatio}, {"met", false}};
        std::fprintf(stderr, "bench large: the package was not drawn: %s\n", e.what());
    }
    std::size_t slf_objects = 0;
    for (const auto& o : imp["objects"]) slf_objects += o["slf"].get<bool>() ? 1 : 0;
    json package_json = {{"bytes_on_disk", package_bytes},
                         {"slfc_bytes", slfc_bytes},
                         {"objects_checked", checked},
                         {"objects_refused_by_atlas_check", refused.size()},
                         {"refused", refused}};
    if (package_gpu.is_object()) package_json.update(package_gpu);

    bench::write_json(args, {{"machine", bench::machine_json()},
                             {"load_average_before", load_before},
                             {"load_average_after", load_average()},
                             {"scene",
                              {{"generator", fmt::format("slf scene generate --objects {} (seed 1, detail 1)", objects)},
                               {"objects", gen["objects"]},
                               {"emitters", gen["emitters"]},
                               {"triangles", gen["triangles"]},
                               {"kinds", gen["kinds"]},
                               {"room_m", gen["room"]},
                               {"glb_bytes", gen["bytes"]},
                               {"seconds_generate", gen_s}}},
                             {"import",
                              {{"texel_density", kTexelDensity},
                               {"seconds", import_s},
                               {"seconds_read", imp["seconds_read"]},
                               {"seconds_lightmaps", imp["seconds_lightmaps"]},
                               {"seconds_write", imp["seconds_write"]},
                               {"slf_objects", slf_objects},
                               {"texels", imp["texels"]}}},
                             {"precompute",
                              {{"quality", "preview"},
                               {"seconds", precompute_s},
                               {"seconds_by_stage", stages},
                               {"slowest_objects", slowest_json},
                               {"texels", pre["texels"]},
                               {"warnings", pre["warnings"].size()},
                               {"target_seconds", kTargetPrecomputeS},
                               {"met", precompute_s <= kTargetPrecomputeS}}},
                             {"package", package_json},
                             {"frame", frame}});
    return 0;
}
