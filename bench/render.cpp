// Render benchmark: frame times of the SLF material (texel and fragment shading; nearest,
// bilinear, trilinear; MSAA 1 and 4) against the plain diffuse-texture shader on the same mesh,
// with the same back-face culling (the mesh is closed) and the same mip filter, at 1920 x 1080.
// Frames are pipelined as in `slf view`: a batch of frames is issued with no glFinish between
// them and timed over wall time up to one glFinish at its end (ms per frame = batch time /
// frames); GL_TIME_ELAPSED queries are reported beside it (on llvmpipe they time the rasteriser
// threads only). The target ratio is the median of kRounds paired batches (diffuse, then SLF,
// in one run). The targets are read off texel shading (the default).
//
// The SLF: 1024 x 1024 texels, 128 clusters x 4 components, 11 levels. To keep set-up time
// small on the benchmark machine it is built from a real local-PCA compression (8 iterations)
// of the synthetic cube-sphere SLF (slf/slf/synth.h, parabolic 8 x 8 directions) at 256 x 256
// (128 clusters x 4): levels 0 and 1 are that level 0 upsampled (nearest, x4 and x2), levels
// 2.. are its levels 0.. (256^2 down to 1^2). Cluster regions therefore have the shapes
// clustering gives; the per-texel work (texel fetches, reconstruction) is that of any 1024^2
// SLF. The mesh: the cube sphere at 64 x 64 quads per face (49152 triangles, closed).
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
constexpr int kWarmup = 3;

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

constexpr int kBatch = 20;   // frames per pipelined batch
constexpr int kRounds = 7;   // paired batches of the target ratios
constexpr int kBatches = 3;  // batches per plain timing (median)

struct Timing {
    double ms = 0;          // per frame, median over batches of (batch wall time / frames)
    double serial_ms = 0;   // glFinish after every frame (the latency of one frame), median
    double timer_ms = -1;   // GL_TIME_ELAPSED per frame, median (-1: no result)
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

// One pipelined batch: frames issued back to back, one glFinish at the end.
double batch_ms(OffscreenRenderer& r, const GpuMesh& mesh, const Material& m, const Camera& cam, int frames = kBatch) {
    glFinish();
    const double t0 = bench::now_seconds();
    for (int i = 0; i < frames; ++i) r.render(mesh, m, cam);
    glFinish();
    return (bench::now_seconds() - t0) * 1e3 / frames;
}

Timing time_frames(OffscreenRenderer& r, const GpuMesh& mesh, const Material& m, const Camera& cam, int batches = kBatches) {
    for (int i = 0; i < kWarmup; ++i) r.render(mesh, m, cam);
    Timing t;
    std::vector<double> b;
    for (int i = 0; i < batches; ++i) b.push_back(batch_ms(r, mesh, m, cam));
    t.ms = median(b);
    // Serial frames with a timer query around each (the query result read after glFinish).
    std::vector<double> serial, timer;
    GLuint q = 0;
    glCreateQueries(GL_TIME_ELAPSED, 1, &q);
    for (int i = 0; i < 5; ++i) {
        const double t0 = bench::now_seconds();
        glBeginQuery(GL_TIME_ELAPSED, q);
        r.render(mesh, m, cam);
        glEndQuery(GL_TIME_ELAPSED);
        glFinish();
        serial.push_back((bench::now_seconds() - t0) * 1e3);
        GLuint64 ns = 0;
        glGetQueryObjectui64v(q, GL_QUERY_RESULT, &ns);
        timer.push_back(static_cast<double>(ns) * 1e-6);
    }
    glDeleteQueries(1, &q);
    t.serial_ms = median(serial);
    t.timer_ms = median(timer);
    return t;
}

nlohmann::json to_json(const Timing& t) {
    return {{"ms", t.ms}, {"fps", 1000.0 / t.ms}, {"serial_ms", t.serial_ms}, {"timer_query_ms", t.timer_ms}};
}

nlohmann::json to_json(const SlfMaterial::TexelPassStats& s) {
    return {{"tiles_shaded", s.tiles_shaded}, {"tiles_total", s.tiles_total}, {"texels_shaded", s.texels_shaded},
            {"texels_total", s.texels_total}, {"texel_fraction", static_cast<double>(s.texels_shaded) / static_cast<double>(s.texels_total)}};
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
        nlohmann::json targets = nlohmann::json::object();
        for (const View& v : kViews) {
            nlohmann::json j;
            OffscreenRenderer r(kWidth, kHeight, 1);
            r.render(gpu_mesh, diffuse, v.camera);
            const RgbaImage img = r.read_hdr();
            std::size_t covered = 0;
            for (std::size_t i = 0; i < img.rgba.size() / 4; ++i) covered += img.rgba[i * 4 + 3] > 0.5f;
            j["coverage"] = static_cast<double>(covered) / (static_cast<double>(kWidth) * kHeight);
            // The frame floor: clear, one off-screen triangle (what no shader can go below).
            j["empty_frame"] = to_json(time_frames(r, empty_mesh, diffuse, v.camera));

            // The target: texel shading, bilinear, against the diffuse texture with the same
            // filter (GL_LINEAR_MIPMAP_NEAREST both), kRounds paired pipelined batches.
            slf_material.settings() = SlfDrawSettings{};
            slf_material.settings().filter = SpatialFilter::Bilinear;
            diffuse.set_filter(SpatialFilter::Bilinear);
            for (int i = 0; i < kWarmup; ++i) r.render(gpu_mesh, diffuse, v.camera), r.render(gpu_mesh, slf_material, v.camera);
            std::vector<double> ratios, d_ms, s_ms;
            for (int round = 0; round < kRounds; ++round) {
                d_ms.push_back(batch_ms(r, gpu_mesh, diffuse, v.camera));
                s_ms.push_back(batch_ms(r, gpu_mesh, slf_material, v.camera));
                ratios.push_back(s_ms.back() / d_ms.back());
            }
            std::sort(ratios.begin(), ratios.end());
            const double ratio = median(ratios);
            j["bilinear_paired"] = {{"rounds", kRounds}, {"frames_per_batch", kBatch}, {"ratio_median", ratio},
                                    {"ratio_min", ratios.front()}, {"ratio_max", ratios.back()},
                                    {"slf_ms_median", median(s_ms)}, {"diffuse_ms_median", median(d_ms)},
                                    {"slf_fps", 1000.0 / median(s_ms)}, {"diffuse_fps", 1000.0 / median(d_ms)}};
            j["texel_pass_tiles"] = to_json(slf_material.last_texel_pass());
            targets[v.name] = {{"bilinear_over_diffuse", ratio}, {"slf_fps", 1000.0 / median(s_ms)},
                               {"tiles_shaded", slf_material.last_texel_pass().tiles_shaded},
                               {"tiles_total", slf_material.last_texel_pass().tiles_total},
                               {"texel_fraction", static_cast<double>(slf_material.last_texel_pass().texels_shaded) /
                                                      static_cast<double>(slf_material.last_texel_pass().texels_total)}};

            // Every filter, both shading spaces, each against the diffuse texture with its filter.
            for (SpatialFilter f : {SpatialFilter::Nearest, SpatialFilter::Bilinear, SpatialFilter::Trilinear}) {
                diffuse.set_filter(f);
                j["diffuse"][to_string(f)] = to_json(time_frames(r, gpu_mesh, diffuse, v.camera));
            }
            for (ShadingSpace sh : {ShadingSpace::Texel, ShadingSpace::Fragment}) {
                nlohmann::json js;
                for (SpatialFilter f : {SpatialFilter::Nearest, SpatialFilter::Bilinear, SpatialFilter::Trilinear}) {
                    slf_material.settings().shading = sh;
                    slf_material.settings().filter = f;
                    const Timing t = time_frames(r, gpu_mesh, slf_material, v.camera, sh == ShadingSpace::Fragment ? 1 : kBatches);
                    js[to_string(f)] = to_json(t);
                    js[to_string(f)]["ratio_to_diffuse"] = t.ms / j["diffuse"][to_string(f)]["ms"].get<double>();
                }
                j[to_string(sh) + "_shading"] = js;
            }
            // Texel shading, bilinear, without tile culling (every texel of every level): what culling saves.
            slf_material.settings() = SlfDrawSettings{};
            slf_material.settings().cull_texels = false;
            j["texel_shading_unculled_bilinear"] = to_json(time_frames(r, gpu_mesh, slf_material, v.camera));
            // The texel-space pass alone (prepare()), culled and unculled, pipelined.
            const ViewUniforms vu = ViewUniforms::from_camera(v.camera, kWidth, kHeight);
            for (bool cull : {true, false}) {
                slf_material.settings().cull_texels = cull;
                std::vector<double> b;
                for (int rep = 0; rep < kBatches; ++rep) {
                    glFinish();
                    const double t0 = bench::now_seconds();
                    for (int i = 0; i < kBatch; ++i) slf_material.prepare(vu);
                    glFinish();
                    b.push_back((bench::now_seconds() - t0) * 1e3 / kBatch);
                }
                j[cull ? "texel_pass_ms" : "texel_pass_unculled_ms"] = median(b);
            }
            slf_material.settings() = SlfDrawSettings{};
            {
                OffscreenRenderer r4(kWidth, kHeight, 4);
                diffuse.set_filter(SpatialFilter::Bilinear);
                j["bilinear_msaa4"] = to_json(time_frames(r4, gpu_mesh, slf_material, v.camera, 1));
                j["diffuse_bilinear_msaa4"] = to_json(time_frames(r4, gpu_mesh, diffuse, v.camera, 1));
            }
            views[v.name] = j;
            context->check_errors("bench");
        }
        const double close_ratio = targets["close"]["bilinear_over_diffuse"].get<double>();
        targets["ratio_target"] = 1.3;
        targets["ratio_met"] = close_ratio <= 1.3;
        for (const View& v : kViews) {
            targets[v.name]["texel_pass_ms"] = views[v.name]["texel_pass_ms"];
            targets[v.name]["texel_pass_unculled_ms"] = views[v.name]["texel_pass_unculled_ms"];
            targets[v.name]["coverage"] = views[v.name]["coverage"];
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
                     {"construction", "synthetic cube-sphere SLF (parabolic 8x8) at 256^2, local-PCA 128 clusters x 4 components "
                                      "(8 iterations); levels 0-1 of the 1024^2 SLF are its level 0 upsampled x4 and x2 (nearest), "
                                      "levels 2.. its levels (bench/render.cpp)"}}},
            {"mesh_triangles", mesh.triangles.size()},
            {"mesh_closed", gpu_mesh.culls_back_faces()},
            {"timing", "pipelined batches of " + std::to_string(kBatch) + " frames, wall time per frame; median of " +
                           std::to_string(kBatches) + " batches (fragment shading, MSAA: 1); target ratios: median of " +
                           std::to_string(kRounds) + " paired batches; serial_ms: glFinish after each frame, median of 5; "
                           "timer_query_ms: GL_TIME_ELAPSED of those frames"},
            {"setup_seconds", setup_s},
            {"views", views},
            {"targets", targets},
        };
        bench::write_json(args, out);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_render: %s\n", e.what());
        return 1;
    }
    return 0;
}
