// Render benchmark: frame times of the SLF material (texel and fragment shading; nearest,
// bilinear, trilinear; MSAA 1 and 4) against the plain diffuse-texture shader on the same mesh,
// at 1920 x 1080, glFinish-bounded. The targets are read off texel shading (the default).
//
// The SLF: 1024 x 1024 texels, 128 clusters x 4 components. To keep set-up time small on the
// benchmark machine it is built from a real local-PCA compression of the synthetic SLF at
// 256 x 256 (128 clusters): levels 0 and 1 are that level 0 upsampled (nearest, x4 and x2),
// levels 2.. are its levels. Cluster regions therefore have the shapes clustering gives; the
// per-fragment work (texel fetches, cluster borders, reconstruction) is that of any 1024^2 SLF.
#include "bench_util.h"

#include "slf/compress/compressor.h"
#include "slf/compress/slfc_io.h"
#include "slf/render/gl_context.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/slf/synth.h"

#include <algorithm>
#include <cstdlib>
#include <numeric>

using namespace slf;

namespace {

constexpr int kWidth = 1920, kHeight = 1080;
constexpr int kAtlas = 1024, kSourceAtlas = 256, kClusters = 128, kComponents = 4;
constexpr int kWarmup = 5;
constexpr int kFrames = 60;

CompressedSlf make_bench_slfc(const std::filesystem::path& cache) {
    if (std::filesystem::exists(cache)) return read_slfc(cache);
    SynthObject obj;
    const SurfaceLightField slf = obj.make_slf(kSourceAtlas, kSourceAtlas, DirectionSet::parabolic(8));
    CompressOptions o;
    o.clusters = kClusters;
    o.components = kComponents;
    o.max_iterations = 8;
    CompressedSlf src = compress(slf, o).compressed;
    CompressedSlf out = src;
    out.atlas_width = out.atlas_height = kAtlas;
    out.levels.clear();
    auto upsample = [&](const CompressedLevel& l, int factor) {
        CompressedLevel u;
        u.width = l.width * factor, u.height = l.height * factor;
        u.cluster.resize(u.texel_count());
        u.valid.resize(u.texel_count());
        u.weights.resize(u.texel_count() * kComponents);
        for (int y = 0; y < u.height; ++y)
            for (int x = 0; x < u.width; ++x) {
                const std::size_t t = static_cast<std::size_t>(y) * u.width + x;
                const std::size_t s = static_cast<std::size_t>(y / factor) * l.width + x / factor;
                u.cluster[t] = l.cluster[s];
                u.valid[t] = l.valid[s];
                std::copy_n(&l.weights[s * kComponents], kComponents, &u.weights[t * kComponents]);
            }
        return u;
    };
    out.levels.push_back(upsample(src.levels[0], 4));
    out.levels.push_back(upsample(src.levels[0], 2));
    for (const auto& l : src.levels) out.levels.push_back(l);
    write_slfc(cache, out);
    return out;
}

struct Timing {
    double median_ms = 0, mean_ms = 0, p90_ms = 0, min_ms = 0;
};

Timing time_frames(OffscreenRenderer& r, const GpuMesh& mesh, const Material& m, const Camera& cam) {
    for (int i = 0; i < kWarmup; ++i) r.render(mesh, m, cam);
    glFinish();
    std::vector<double> ms;
    for (int i = 0; i < kFrames; ++i) {
        const double t0 = bench::now_seconds();
        r.render(mesh, m, cam);
        glFinish();
        ms.push_back((bench::now_seconds() - t0) * 1e3);
    }
    Timing t;
    t.mean_ms = std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size());
    std::sort(ms.begin(), ms.end());
    t.median_ms = ms[ms.size() / 2];
    t.p90_ms = ms[ms.size() * 9 / 10];
    t.min_ms = ms.front();
    return t;
}

nlohmann::json to_json(const Timing& t) {
    return {{"median_ms", t.median_ms}, {"mean_ms", t.mean_ms}, {"p90_ms", t.p90_ms}, {"min_ms", t.min_ms},
            {"fps_median", 1000.0 / t.median_ms}};
}

}  // namespace

int main(int argc, char** argv) {
    const bench::Args args = bench::parse_args(argc, argv);
    try {
        const double t_setup = bench::now_seconds();
        const CompressedSlf slfc = make_bench_slfc(args.work / "render_bench_1024.slfc");
        SynthObject obj;
        const TriangleMesh tm = obj.make_mesh(64);
        Mesh mesh;
        mesh.positions = tm.positions, mesh.normals = tm.normals, mesh.uvs = tm.uvs, mesh.triangles = tm.triangles;
        mesh = prepare_mesh_for_rendering(mesh, "bench mesh");
        const double setup_s = bench::now_seconds() - t_setup;

        auto context = create_headless_context();
        GpuMesh gpu_mesh(mesh);
        Mesh tiny = prepare_mesh_for_rendering(make_quad_mesh(Vec3f(1e3f, 1e3f, 1e3f), Vec3f(1e-3f, 0, 0), Vec3f(0, 1e-3f, 0)), "tiny");
        GpuMesh empty_mesh(tiny);
        SlfMaterial slf_material(slfc, mesh, "bench");
        DiffuseMaterial diffuse(normal_view_texture(slfc));
        nlohmann::json views = nlohmann::json::object();
        struct View {
            const char* name;
            Camera camera;
        };
        const View kViews[] = {{"close", Camera::orbit(30, 15, 1.75f)}, {"far", Camera::orbit(30, 15, 5.0f)}};
        double ratio_close = 0, fps_close = 0, trilinear_close = 0;
        for (const View& v : kViews) {
            nlohmann::json j;
            OffscreenRenderer r(kWidth, kHeight, 1);
            r.render(gpu_mesh, diffuse, v.camera);
            const RgbaImage img = r.read_hdr();
            std::size_t covered = 0;
            for (std::size_t i = 0; i < img.rgba.size() / 4; ++i) covered += img.rgba[i * 4 + 3] > 0.5f;
            j["coverage"] = static_cast<double>(covered) / (static_cast<double>(kWidth) * kHeight);
            const Timing d = time_frames(r, gpu_mesh, diffuse, v.camera);
            j["diffuse"] = to_json(d);
            // The frame floor: clear, one off-screen triangle, glFinish (what no shader can go below).
            j["empty_frame"] = to_json(time_frames(r, empty_mesh, diffuse, v.camera));
            for (ShadingSpace sh : {ShadingSpace::Texel, ShadingSpace::Fragment}) {
                slf_material.settings().shading = sh;
                nlohmann::json js;
                for (SpatialFilter f : {SpatialFilter::Nearest, SpatialFilter::Bilinear, SpatialFilter::Trilinear}) {
                    slf_material.settings().filter = f;
                    const Timing t = time_frames(r, gpu_mesh, slf_material, v.camera);
                    js[to_string(f)] = to_json(t);
                    js[to_string(f)]["ratio_to_diffuse"] = t.median_ms / d.median_ms;
                    if (std::string(v.name) == "close" && sh == ShadingSpace::Texel && f == SpatialFilter::Bilinear)
                        ratio_close = t.median_ms / d.median_ms, fps_close = 1000.0 / t.median_ms;
                    if (std::string(v.name) == "close" && sh == ShadingSpace::Texel && f == SpatialFilter::Trilinear)
                        trilinear_close = t.median_ms;
                }
                j[to_string(sh) + "_shading"] = js;
            }
            slf_material.settings().shading = ShadingSpace::Texel;
            slf_material.settings().filter = SpatialFilter::Bilinear;
            {
                // The texel-space pass alone (bind() runs it), every level shaded.
                const ViewUniforms vu = ViewUniforms::from_camera(v.camera, kWidth, kHeight);
                std::vector<double> ms;
                for (int i = 0; i < kWarmup + kFrames; ++i) {
                    const double t0 = bench::now_seconds();
                    slf_material.bind(vu);
                    glFinish();
                    if (i >= kWarmup) ms.push_back((bench::now_seconds() - t0) * 1e3);
                }
                std::sort(ms.begin(), ms.end());
                j["texel_pass_median_ms"] = ms[ms.size() / 2];
            }
            {
                OffscreenRenderer r4(kWidth, kHeight, 4);
                slf_material.settings().filter = SpatialFilter::Bilinear;
                j["bilinear_msaa4"] = to_json(time_frames(r4, gpu_mesh, slf_material, v.camera));
                j["diffuse_msaa4"] = to_json(time_frames(r4, gpu_mesh, diffuse, v.camera));
            }
            views[v.name] = j;
            context->check_errors("bench");
        }
        const char* lp = std::getenv("LP_NUM_THREADS");
        nlohmann::json out = {
            {"benchmark", "render"},
            {"machine", bench::machine_json()},
            {"gl", {{"renderer", context->info().renderer}, {"version", context->info().version},
                    {"platform", context->info().platform}, {"device", context->info().device},
                    {"LP_NUM_THREADS", lp ? lp : ""}}},
            {"image", {{"width", kWidth}, {"height", kHeight}}},
            {"slf", {{"atlas", kAtlas}, {"clusters", slfc.clusters}, {"components", slfc.components},
                     {"levels", slfc.levels.size()}, {"texture_bytes", slf_material.texture_bytes()},
                     {"construction", "256^2 local-PCA fit, levels 0-1 upsampled to 1024^2 (see bench/render.cpp)"}}},
            {"mesh_triangles", mesh.triangles.size()},
            {"frames", kFrames},
            {"setup_seconds", setup_s},
            {"views", views},
            {"targets", {{"bilinear_fps_close", fps_close}, {"bilinear_fps_target", 60.0}, {"fps_met", fps_close >= 60.0},
                         {"bilinear_over_diffuse_close", ratio_close}, {"ratio_target", 2.5}, {"ratio_met", ratio_close <= 2.5},
                         {"trilinear_over_bilinear_close", trilinear_close * fps_close / 1000.0}}},
        };
        bench::write_json(args, out);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_render: %s\n", e.what());
        return 1;
    }
    return 0;
}
