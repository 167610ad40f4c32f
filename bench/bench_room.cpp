// Whole-scene benchmark: the cushion room precomputed into a scene package
// (12 SLF objects), then drawn at 1920 x 1080 from its overview camera with every object's SLF
// material (texel shading, trilinear) against the same meshes, atlases and target drawn with the
// plain diffuse-texture shader (each object's level-0 radiance towards the normal, trilinear
// mip-mapped: the same filter), the same back-face culling. Pipelined frames (no glFinish between
// them; bench/package_frames.h), both measured in this run. Also: the package's
// bytes on disk and the GPU texture bytes per object.
#include "package_frames.h"

#include "slf/render/gl_context.h"
#include "slf/render/offscreen_renderer.h"

#include <algorithm>
#include <cstdlib>

using namespace slf;

namespace {

constexpr int kWidth = 1920, kHeight = 1080;

}  // namespace

int main(int argc, char** argv) {
    const bench::Args args = bench::parse_args(argc, argv);
    const std::filesystem::path package = args.work / "room.slfscene";
    // Precomputed by the command (the render module's Camera and Material are not the scene
    // module's: one translation unit cannot hold both).
    const std::string cmd = std::string(SLF_BINARY) + " -q precompute cushion-room --texel-density 24 --spp 4 -o '" + package.string() +
                            "'";
    double precompute_s = bench::time_seconds([&] {
        if (std::system(cmd.c_str()) != 0) {
            std::fprintf(stderr, "bench room: '%s' failed\n", cmd.c_str());
            std::exit(1);
        }
    });
    std::uint64_t package_bytes = 0;
    for (const auto& e : std::filesystem::recursive_directory_iterator(package))
        if (e.is_regular_file()) package_bytes += e.file_size();

    auto context = create_headless_context();
    // SLF materials (the half-mirror walls as planar mirrors: their reflection passes timed apart
    // below) and the diffuse baseline over the same draw list (bench/package_frames.h).
    bench::PackageFrames frames(package);
    const PackageManifest& m = frames.scene.manifest;
    nlohmann::json objects = nlohmann::json::array();
    for (size_t i = 0; i < m.objects.size(); ++i)
        objects.push_back({{"name", m.objects[i].name},
                           {"atlas", m.objects[i].atlas_size},
                           {"gpu_texture_bytes", frames.slf.materials[i]->texture_bytes()},
                           {"slfc_bytes", m.objects[i].slfc_bytes}});
    const std::uint64_t slf_bytes = frames.slf.texture_bytes;
    const auto& slf_draws = frames.slf.draws;
    const auto& diffuse_draws = frames.diffuse_draws;

    const auto& c = m.cameras.front();
    Camera cam = Camera::look_at(c.position, c.look_at);
    cam.fov_y_deg = c.fov_deg;
    OffscreenRenderer r(kWidth, kHeight, 1);
    // Alternate the variants kPairs times and take the median of the per-pair ratios: the shared
    // machine's speed drifts by tens of per cent within a minute. Like with like: the SLF frame
    // without reflection passes (depth 0: the mirrors show their mean reflected radiance) against
    // the diffuse baseline, which draws none either; then with them (the default depth).
    constexpr int kPairs = 9;
    int passes = 0;
    const bench::PairedTimes t = bench::paired_times(kPairs, {[&] { return bench::frame_ms(r, diffuse_draws, cam); },
                                                              [&] {
                                                                  r.set_reflection_depth(0);
                                                                  return bench::frame_ms(r, slf_draws, cam);
                                                              },
                                                              [&] {
                                                                  r.set_reflection_depth(kDefaultReflectionDepth);
                                                                  const double ms = bench::frame_ms(r, slf_draws, cam);
                                                                  passes = r.last_reflection_passes();
                                                                  return ms;
                                                              }});
    const double s = t.median_ms(1), d = t.median_ms(0), ratio = t.median_ratio(1);
    bench::write_json(args, {{"machine", bench::machine_json()},
                             {"gl", context->info().summary()},
                             {"scene", "cushion-room (12 SLF objects, texel density 24/m, 4 spp)"},
                             {"precompute_seconds", precompute_s},
                             {"package_bytes", package_bytes},
                             {"gpu_texture_bytes_total", slf_bytes},
                             {"objects", objects},
                             {"frame",
                              {{"size", "1920x1080"},
                               {"camera", c.name},
                               {"msaa", 1},
                               {"frames", bench::kFrameCount},
                               {"slf_texel_trilinear_ms", s},
                               {"diffuse_trilinear_ms", d},
                               {"ratio", ratio},
                               {"pairs", kPairs},
                               {"ratios", t.ratios[1]},
                               {"slf_fps", 1000.0 / s},
                               {"slf_with_reflections_ms", t.median_ms(2)},
                               {"reflection_depth", kDefaultReflectionDepth},
                               {"reflection_passes", passes},
                               {"ratio_with_reflections", t.median_ratio(2)},
                               {"target_ratio", 1.5}}}});
    return 0;
}
