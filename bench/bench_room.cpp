// Whole-scene benchmark: the cushion room precomputed into a scene package
// (12 SLF objects), then drawn at 1920 x 1080 from its overview camera with every object's SLF
// material (texel shading, trilinear) against the same meshes, atlases and target drawn with the
// plain diffuse-texture shader (each object's level-0 radiance towards the normal, trilinear
// mip-mapped: the same filter), the same back-face culling. Pipelined frames (no glFinish between
// them: kFrames over wall time after kWarmup), both measured in this run. Also: the package's
// bytes on disk and the GPU texture bytes per object.
#include "bench_util.h"

#include "slf/compress/slfc_io.h"
#include "slf/package_format/manifest.h"
#include "slf/render/gl_context.h"
#include "slf/render/offscreen_renderer.h"

#include <algorithm>
#include <cstdlib>

using namespace slf;

namespace {

constexpr int kWidth = 1920, kHeight = 1080;
constexpr int kWarmup = 3, kFrames = 20;

// Pipelined, as `slf view` draws: kFrames frames issued back to back, one glFinish at the end;
// wall time per frame.
double frame_ms(OffscreenRenderer& r, const std::vector<OffscreenRenderer::Draw>& draws, const Camera& cam) {
    for (int i = 0; i < kWarmup; ++i) r.render(draws, cam);
    glFinish();
    const double t0 = bench::now_seconds();
    for (int i = 0; i < kFrames; ++i) r.render(draws, cam);
    glFinish();
    return (bench::now_seconds() - t0) * 1e3 / kFrames;
}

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

    const PackageManifest m = read_package(package);
    auto context = create_headless_context();
    std::vector<CompressedSlf> slfcs;
    std::vector<Mesh> meshes;
    for (const auto& o : m.objects) {
        slfcs.push_back(read_slfc(o.slfc));
        meshes.push_back(prepare_mesh_for_rendering(load_mesh(o.mesh), o.mesh.string()));
    }
    std::vector<std::unique_ptr<SlfMaterial>> slf;
    std::vector<std::unique_ptr<DiffuseMaterial>> diffuse;
    std::vector<std::unique_ptr<GpuMesh>> gpu;
    std::vector<OffscreenRenderer::Draw> slf_draws, diffuse_draws;
    nlohmann::json objects = nlohmann::json::array();
    std::uint64_t slf_bytes = 0;
    for (size_t i = 0; i < m.objects.size(); ++i) {
        gpu.push_back(std::make_unique<GpuMesh>(meshes[i]));
        slf.push_back(std::make_unique<SlfMaterial>(slfcs[i], meshes[i], m.objects[i].slfc.string()));
        slf.back()->settings().filter = SpatialFilter::Trilinear;  // the baseline's filter: like with like
        // The half-mirror walls: planar mirrors (their reflection passes timed apart below).
        if (const auto& pm = m.objects[i].planar_mirror)
            slf.back()->set_planar_mirror({pm->plane, m.objects[i].material.mirror, pm->mean_reflected, {}, {}});
        diffuse.push_back(std::make_unique<DiffuseMaterial>(normal_view_texture(slfcs[i])));
        slf_draws.push_back({gpu.back().get(), slf.back().get()});
        diffuse_draws.push_back({gpu.back().get(), diffuse.back().get()});
        slf_bytes += slf.back()->texture_bytes();
        objects.push_back({{"name", m.objects[i].name},
                           {"atlas", m.objects[i].atlas_size},
                           {"gpu_texture_bytes", slf.back()->texture_bytes()},
                           {"slfc_bytes", m.objects[i].slfc_bytes}});
    }
    // The emitter, drawn in both variants.
    EmissiveMaterial light(m.lights.front().radiance);
    const auto& l = m.lights.front();
    gpu.push_back(std::make_unique<GpuMesh>(make_quad_mesh(l.corner, l.edge_u, l.edge_v)));
    slf_draws.push_back({gpu.back().get(), &light});
    diffuse_draws.push_back({gpu.back().get(), &light});

    const auto& c = m.cameras.front();
    Camera cam = Camera::look_at(c.position, c.look_at);
    cam.fov_y_deg = c.fov_deg;
    OffscreenRenderer r(kWidth, kHeight, 1);
    // Alternate the variants kPairs times and take the median of the per-pair ratios: the shared
    // machine's speed drifts by tens of per cent within a minute. Like with like: the SLF frame
    // without reflection passes (depth 0: the mirrors show their mean reflected radiance) against
    // the diffuse baseline, which draws none either; then with them (the default depth).
    constexpr int kPairs = 9;
    std::vector<double> slf_ms, diffuse_ms, reflect_ms, ratios, reflect_ratios;
    int passes = 0;
    for (int rep = 0; rep < kPairs; ++rep) {
        diffuse_ms.push_back(frame_ms(r, diffuse_draws, cam));
        r.set_reflection_depth(0);
        slf_ms.push_back(frame_ms(r, slf_draws, cam));
        r.set_reflection_depth(kDefaultReflectionDepth);
        reflect_ms.push_back(frame_ms(r, slf_draws, cam));
        passes = r.last_reflection_passes();
        ratios.push_back(slf_ms.back() / diffuse_ms.back());
        reflect_ratios.push_back(reflect_ms.back() / diffuse_ms.back());
    }
    auto median = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        return v[v.size() / 2];
    };
    const double s = median(slf_ms), d = median(diffuse_ms), ratio = median(ratios);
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
                               {"frames", kFrames},
                               {"slf_texel_trilinear_ms", s},
                               {"diffuse_trilinear_ms", d},
                               {"ratio", ratio},
                               {"pairs", kPairs},
                               {"ratios", ratios},
                               {"slf_fps", 1000.0 / s},
                               {"slf_with_reflections_ms", median(reflect_ms)},
                               {"reflection_depth", kDefaultReflectionDepth},
                               {"reflection_passes", passes},
                               {"ratio_with_reflections", median(reflect_ratios)},
                               {"target_ratio", 1.5}}}});
    return 0;
}
