// Render benchmark: frame times of the SLF material (texel and fragment shading; nearest,
// bilinear, trilinear; MSAA 1 and 4) against the plain diffuse-texture shader on the same mesh,
// with the same back-face culling (the mesh is closed) and the same mip filter, at 1920 x 1080.
// Frames are pipelined as in `slf view`: a batch of frames is issued with no glFinish between
// them, each frame ended with a glFlush as a buffer swap ends it, and timed over wall time up to
// one glFinish at its end (ms per frame = batch time / frames); GL_TIME_ELAPSED queries are
// reported beside it (on llvmpipe they time the rasteriser threads only). The target ratio is
// the median of kRounds paired batches (diffuse and SLF, in alternating order, in one run; the
// same without the flush per frame reported beside). The targets are read off texel shading (the default).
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
#include <functional>
#include <numeric>

#include <sys/resource.h>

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
    o.fit.clusters = kClusters;
    o.fit.components = kComponents;
    o.fit.max_iterations = 8;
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
    double ms = 0;         // per frame, median over batches of (batch wall time / frames)
    double serial_ms = 0;  // glFinish after every frame (the latency of one frame), median
    double timer_ms = -1;  // GL_TIME_ELAPSED per frame, median (-1: no result)
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

// One pipelined batch: frames issued back to back, each ended with a glFlush as a buffer swap
// ends a frame of `slf view` (a swap flushes; it does not wait), one glFinish at the end. On
// llvmpipe a flush closes the frame's scene, so that it is rasterised while the next is binned;
// without it the frames of a batch pile into the same scenes (flush = false: reported beside).
double batch_ms(OffscreenRenderer& r, const GpuMesh& mesh, const Material& m, const Camera& cam, int frames = kBatch, bool flush = true) {
    glFinish();
    const double t0 = bench::now_seconds();
    for (int i = 0; i < frames; ++i) {
        r.render(mesh, m, cam);
        if (flush) glFlush();
    }
    glFinish();
    return (bench::now_seconds() - t0) * 1e3 / frames;
}

// A paired round's two batches, the baseline first in even rounds and second in odd ones, so
// that neither side always follows the same batch (what runs before a batch moves it by a few
// percent on llvmpipe: caches, the rasteriser's scenes).
void paired_batches(int round, const std::function<void()>& baseline, const std::function<void()>& other) {
    if (round % 2 == 0) baseline(), other();
    else other(), baseline();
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
    return {{"tiles_shaded", s.tiles_shaded},
            {"tiles_total", s.tiles_total},
            {"texels_shaded", s.texels_shaded},
            {"texels_total", s.texels_total},
            {"dispatches", s.dispatches},
            {"texel_fraction", static_cast<double>(s.texels_shaded) / static_cast<double>(s.texels_total)}};
}

}  // namespace

double cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// For the frame decomposition: the diffuse shader over another texture (the SLF's radiance atlas).
class TextureMaterial final : public Material {
public:
    explicit TextureMaterial(unsigned texture) : m_program(gl::make_program("mesh.vert", "diffuse.frag")), m_texture(texture) {}
    void bind(const ViewUniforms& view) const override {
        m_program.use();
        glUniformMatrix4fv(m_program.uniform("u_view_projection"), 1, GL_FALSE, view.view_projection.data());
        glBindTextureUnit(0, m_texture);
    }

private:
    gl::Program m_program;
    unsigned m_texture;
};

// For the frame decomposition: an SLF material whose texel pass runs inside bind(), after the
// target's clear.
class LatePass final : public Material {
public:
    explicit LatePass(const SlfMaterial& m) : m_slf(m) {}
    void bind(const ViewUniforms& view) const override { m_slf.bind(view); }

private:
    const SlfMaterial& m_slf;
};

// Where the SLF frame's time goes beyond the diffuse frame's (close view, bilinear): paired
// rounds of pipelined batches of frames built from the SLF frame's parts. The parts: the texel
// pass alone; the texel pass followed by the diffuse frame (the two passes, independent); the
// texel pass followed by the diffuse shader sampling the radiance atlas the pass just wrote
// (the dependency between them); the diffuse shader on that atlas without a pass that frame;
// the SLF frame; the SLF frame with its texel pass inside bind(), after the target's clear (an
// order the renderer does not use); two SLF materials alternating (a radiance atlas per frame
// parity: whether the next frame's pass waits for the last frame's reads); and the SLF frame,
// the pass alone and the pass then the atlas's diffuse shader with the rasterised texel pass
// (TexelPassKind::Raster) instead of the compute shader (the default), on raster_material;
// and the SLF frame with the compute pass on raster_material, whose atlas has been a render
// target. Frames end with a glFlush (batch_ms). Wall time and the process's CPU time (all
// threads) per frame, medians of kRounds.
nlohmann::json frame_decomposition(const CompressedSlf& slfc, const Mesh& mesh, const GpuMesh& gpu_mesh, SlfMaterial& slf_material,
                                   SlfMaterial& raster_material, DiffuseMaterial& diffuse, const Camera& cam) {
    OffscreenRenderer r(kWidth, kHeight, 1);
    slf_material.settings() = SlfDrawSettings{};
    slf_material.settings().filter = SpatialFilter::Bilinear;
    diffuse.set_filter(SpatialFilter::Bilinear);
    const ViewUniforms vu = ViewUniforms::from_camera(cam, kWidth, kHeight);
    SlfMaterial second(slfc, mesh, "bench");
    second.settings() = slf_material.settings();
    raster_material.settings() = slf_material.settings();
    raster_material.settings().texel_pass = TexelPassKind::Raster;
    const TextureMaterial on_atlas(slf_material.radiance_atlas_texture());
    const TextureMaterial on_raster_atlas(raster_material.radiance_atlas_texture());
    const LatePass late(slf_material);
    auto with_compute_pass = [&](const std::function<void()>& f) {
        raster_material.settings().texel_pass = TexelPassKind::Compute;
        f();
        raster_material.settings().texel_pass = TexelPassKind::Raster;
    };
    struct Part {
        const char* name;
        std::function<void(int)> frame;
    };
    const std::vector<Part> parts = {
        {"diffuse", [&](int) { r.render(gpu_mesh, diffuse, cam); }},
        {"slf", [&](int) { r.render(gpu_mesh, slf_material, cam); }},
        {"texel_pass", [&](int) { slf_material.prepare(vu); }},
        {"texel_pass_then_diffuse", [&](int) { slf_material.prepare(vu), r.render(gpu_mesh, diffuse, cam); }},
        {"texel_pass_then_diffuse_shader_on_atlas", [&](int) { slf_material.prepare(vu), r.render(gpu_mesh, on_atlas, cam); }},
        {"diffuse_shader_on_atlas_no_pass", [&](int) { r.render(gpu_mesh, on_atlas, cam); }},
        {"slf_texel_pass_after_clear", [&](int) { r.render(gpu_mesh, late, cam); }},
        {"slf_two_atlases_alternating", [&](int f) { r.render(gpu_mesh, f % 2 ? second : slf_material, cam); }},
        // The same with the texel pass rasterised (point sprites into the atlas as a render
        // target), the pass before the compute shader.
        {"slf_raster_pass", [&](int) { r.render(gpu_mesh, raster_material, cam); }},
        {"texel_pass_raster", [&](int) { raster_material.prepare(vu); }},
        {"texel_pass_raster_then_diffuse_shader_on_atlas",
         [&](int) { raster_material.prepare(vu), r.render(gpu_mesh, on_raster_atlas, cam); }},
        // The compute pass into an atlas once drawn into as a render target.
        {"slf_on_an_atlas_once_rasterised", [&](int) { with_compute_pass([&] { r.render(gpu_mesh, raster_material, cam); }); }},
    };
    for (const Part& p : parts)
        for (int i = 0; i < kWarmup; ++i) p.frame(i);
    std::vector<std::vector<double>> wall(parts.size()), cpu(parts.size());
    for (int round = 0; round < kRounds; ++round)
        for (std::size_t k = 0; k < parts.size(); ++k) {
            glFinish();
            const double c0 = cpu_seconds(), t0 = bench::now_seconds();
            for (int f = 0; f < kBatch; ++f) parts[k].frame(f), glFlush();
            glFinish();
            wall[k].push_back((bench::now_seconds() - t0) * 1e3 / kBatch);
            cpu[k].push_back((cpu_seconds() - c0) * 1e3 / kBatch);
        }
    nlohmann::json j = {{"how", "paired rounds of pipelined batches (bench/render.cpp, frame_decomposition); ms per frame, medians of " +
                                    std::to_string(kRounds) + " batches of " + std::to_string(kBatch) +
                                    " frames; cpu_ms: all threads of the process"}};
    for (std::size_t k = 0; k < parts.size(); ++k) j[parts[k].name] = {{"ms", median(wall[k])}, {"cpu_ms", median(cpu[k])}};
    slf_material.settings() = SlfDrawSettings{};
    raster_material.settings() = SlfDrawSettings{};
    raster_material.settings().texel_pass = TexelPassKind::Raster;
    return j;
}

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
        // Every measurement of the rasterised texel pass (TexelPassKind::Raster, and the
        // unculled pass, which always rasterises) draws on a material of its own: on llvmpipe
        // (Mesa 22.3), once a radiance atlas has been drawn into as a render target, every later
        // frame that samples it after the compute pass wrote it costs more (close view: 23.0
        // against 20.4 ms, frame_decomposition's slf_on_an_atlas_once_rasterised), and the SLF
        // frame of `slf view` and `slf render` never rasterises its pass.
        SlfMaterial raster_material(slfc, mesh, "bench");
        raster_material.settings().texel_pass = TexelPassKind::Raster;
        DiffuseMaterial diffuse(normal_view_texture(slfc));
        // --profile slf|diffuse|texel [--frames N] [--texel-pass compute|raster]: the close view's bilinear frames (or the
        // texel pass alone) in one pipelined loop and nothing else, for perf; --profile
        // decomposition: the frame decomposition below, printed; --profile cull: the texel
        // pass's CPU tile culling alone.
        for (int i = 1; i + 1 < argc; ++i)
            if (std::string(argv[i]) == "--profile") {
                const std::string what = argv[i + 1];
                int frames = 200;
                for (int k = 1; k + 1 < argc; ++k)
                    if (std::string(argv[k]) == "--frames") frames = std::max(1, std::atoi(argv[k + 1]));
                const Camera cam = Camera::orbit(30, 15, 1.75f);
                if (what == "cull") {  // the CPU tile culling of the texel pass alone
                    const TexelTiles tiles = compute_texel_tiles(mesh, pack_levels(slfc));
                    const ViewUniforms vu = ViewUniforms::from_camera(cam, kWidth, kHeight);
                    std::size_t kept = 0;
                    const double t0 = bench::now_seconds();
                    for (int f = 0; f < frames; ++f) {
                        const TileCuller culler(vu.view_projection, vu.eye, vu.viewport, slf_material.levels(), 0.0f, false,
                                                slf_material.culls_back_faces());
                        for (const TexelTile& t : tiles.tiles) kept += culler.visible(t);
                    }
                    std::printf("cull: %.3f ms per frame over %d frames (%zu of %zu tiles kept)\n",
                                (bench::now_seconds() - t0) * 1e3 / frames, frames, kept / static_cast<std::size_t>(frames),
                                tiles.tiles.size());
                    return 0;
                }
                if (what == "decomposition") {
                    std::printf("%s\n",
                                frame_decomposition(slfc, mesh, gpu_mesh, slf_material, raster_material, diffuse, cam).dump(2).c_str());
                    return 0;
                }
                OffscreenRenderer r(kWidth, kHeight, 1);
                if (what == "paired") {  // the target's paired rounds alone
                    // --raster-first: one frame of the rasterised pass on the material first (the
                    // Mesa behaviour the benchmark keeps apart, see raster_material); --no-flush.
                    bool raster_first = false, flush = true;
                    for (int k = 1; k < argc; ++k) {
                        raster_first |= std::string(argv[k]) == "--raster-first";
                        flush &= std::string(argv[k]) != "--no-flush";
                    }
                    slf_material.settings().filter = SpatialFilter::Bilinear;
                    diffuse.set_filter(SpatialFilter::Bilinear);
                    if (raster_first) {
                        slf_material.settings().texel_pass = TexelPassKind::Raster;
                        r.render(gpu_mesh, slf_material, cam);
                        slf_material.settings().texel_pass = TexelPassKind::Compute;
                    }
                    for (int w = 0; w < kWarmup; ++w) r.render(gpu_mesh, diffuse, cam), r.render(gpu_mesh, slf_material, cam);
                    std::vector<double> ratios, d_ms, s_ms;
                    for (int round = 0; round < 9; ++round) {
                        paired_batches(
                            round, [&] { d_ms.push_back(batch_ms(r, gpu_mesh, diffuse, cam, kBatch, flush)); },
                            [&] { s_ms.push_back(batch_ms(r, gpu_mesh, slf_material, cam, kBatch, flush)); });
                        ratios.push_back(s_ms.back() / d_ms.back());
                    }
                    std::printf("paired%s%s: ratio %.3f (median of 9), SLF %.2f ms, diffuse %.2f ms\n",
                                raster_first ? " --raster-first" : "", flush ? "" : " --no-flush", median(ratios), median(s_ms),
                                median(d_ms));
                    return 0;
                }
                for (int k = 1; k + 1 < argc; ++k)
                    if (std::string(argv[k]) == "--texel-pass")
                        slf_material.settings().texel_pass = parse_texel_pass(argv[k + 1], "--texel-pass");
                slf_material.settings().filter = SpatialFilter::Bilinear;
                diffuse.set_filter(SpatialFilter::Bilinear);
                const ViewUniforms vu = ViewUniforms::from_camera(cam, kWidth, kHeight);
                auto frame = [&] {
                    if (what == "texel") slf_material.prepare(vu);
                    else if (what == "diffuse") r.render(gpu_mesh, diffuse, cam);
                    else r.render(gpu_mesh, slf_material, cam);
                };
                for (int w = 0; w < kWarmup; ++w) frame();
                glFinish();
                const double t0 = bench::now_seconds(), c0 = cpu_seconds();
                for (int f = 0; f < frames; ++f) frame();
                glFinish();
                std::printf("%s: %.3f ms per frame (process CPU %.3f ms) over %d frames\n", what.c_str(),
                            (bench::now_seconds() - t0) * 1e3 / frames, (cpu_seconds() - c0) * 1e3 / frames, frames);
                return 0;
            }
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
            raster_material.settings() = slf_material.settings();
            raster_material.settings().texel_pass = TexelPassKind::Raster;
            diffuse.set_filter(SpatialFilter::Bilinear);
            for (int i = 0; i < kWarmup; ++i)
                r.render(gpu_mesh, diffuse, v.camera), r.render(gpu_mesh, slf_material, v.camera),
                    r.render(gpu_mesh, raster_material, v.camera);
            // Each round also times the SLF frame with the rasterised texel pass (the pass before
            // the compute shader), and the diffuse and SLF frames without a flush per frame.
            std::vector<double> ratios, raster_ratios, d_ms, s_ms, raster_ms, nf_ratios, d_nf_ms, s_nf_ms;
            for (int round = 0; round < kRounds; ++round) {
                paired_batches(
                    round, [&] { d_ms.push_back(batch_ms(r, gpu_mesh, diffuse, v.camera)); },
                    [&] { s_ms.push_back(batch_ms(r, gpu_mesh, slf_material, v.camera)); });
                raster_ms.push_back(batch_ms(r, gpu_mesh, raster_material, v.camera));
                paired_batches(
                    round, [&] { d_nf_ms.push_back(batch_ms(r, gpu_mesh, diffuse, v.camera, kBatch, false)); },
                    [&] { s_nf_ms.push_back(batch_ms(r, gpu_mesh, slf_material, v.camera, kBatch, false)); });
                ratios.push_back(s_ms.back() / d_ms.back());
                raster_ratios.push_back(raster_ms.back() / d_ms.back());
                nf_ratios.push_back(s_nf_ms.back() / d_nf_ms.back());
            }
            std::sort(ratios.begin(), ratios.end());
            const double ratio = median(ratios);
            j["bilinear_paired"] = {{"rounds", kRounds},
                                    {"frames_per_batch", kBatch},
                                    {"ratio_median", ratio},
                                    {"ratio_min", ratios.front()},
                                    {"ratio_max", ratios.back()},
                                    {"slf_ms_median", median(s_ms)},
                                    {"diffuse_ms_median", median(d_ms)},
                                    {"slf_fps", 1000.0 / median(s_ms)},
                                    {"diffuse_fps", 1000.0 / median(d_ms)},
                                    {"raster_pass_ratio_median", median(raster_ratios)},
                                    {"raster_pass_slf_ms_median", median(raster_ms)},
                                    {"no_flush_ratio_median", median(nf_ratios)},
                                    {"no_flush_slf_ms_median", median(s_nf_ms)},
                                    {"no_flush_diffuse_ms_median", median(d_nf_ms)}};
            j["texel_pass_tiles"] = to_json(slf_material.last_texel_pass());
            if (std::string(v.name) == "close")
                j["frame_decomposition"] = frame_decomposition(slfc, mesh, gpu_mesh, slf_material, raster_material, diffuse, v.camera);
            targets[v.name] = {{"bilinear_over_diffuse", ratio},
                               {"slf_fps", 1000.0 / median(s_ms)},
                               {"raster_pass_bilinear_over_diffuse", median(raster_ratios)},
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
            raster_material.settings() = SlfDrawSettings{};
            raster_material.settings().cull_texels = false;
            j["texel_shading_unculled_bilinear"] = to_json(time_frames(r, gpu_mesh, raster_material, v.camera));
            // The texel-space pass alone (prepare()), pipelined: culled (compute and rasterised) and unculled.
            const ViewUniforms vu = ViewUniforms::from_camera(v.camera, kWidth, kHeight);
            auto pass_ms = [&](bool cull, TexelPassKind kind) {
                SlfMaterial& m = cull && kind == TexelPassKind::Compute ? slf_material : raster_material;
                m.settings().cull_texels = cull;
                m.settings().texel_pass = kind;
                std::vector<double> b;
                for (int rep = 0; rep < kBatches; ++rep) {
                    glFinish();
                    const double t0 = bench::now_seconds();
                    for (int i = 0; i < kBatch; ++i) m.prepare(vu), glFlush();
                    glFinish();
                    b.push_back((bench::now_seconds() - t0) * 1e3 / kBatch);
                }
                return median(b);
            };
            j["texel_pass_ms"] = pass_ms(true, TexelPassKind::Compute);
            j["texel_pass_unculled_ms"] = pass_ms(false, TexelPassKind::Compute);
            j["texel_pass_raster_ms"] = pass_ms(true, TexelPassKind::Raster);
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
            targets[v.name]["texel_pass_raster_ms"] = views[v.name]["texel_pass_raster_ms"];
            targets[v.name]["coverage"] = views[v.name]["coverage"];
        }
        const char* lp = std::getenv("LP_NUM_THREADS");
        nlohmann::json out = {
            {"benchmark", "render"},
            {"machine", bench::machine_json()},
            {"gl",
             {{"renderer", context->info().renderer},
              {"version", context->info().version},
              {"platform", context->info().platform},
              {"device", context->info().device},
              {"LP_NUM_THREADS", lp ? lp : ""}}},
            {"image", {{"width", kWidth}, {"height", kHeight}}},
            {"slf",
             {{"atlas", kAtlas},
              {"clusters", slfc.clusters},
              {"components", slfc.components},
              {"levels", slfc.levels.size()},
              {"texture_bytes", slf_material.texture_bytes()},
              {"construction",
               "synthetic cube-sphere SLF (parabolic 8x8) at 256^2, local-PCA 128 clusters x 4 components "
               "(8 iterations); levels 0-1 of the 1024^2 SLF are its level 0 upsampled x4 and x2 (nearest), "
               "levels 2.. its levels (bench/render.cpp)"}}},
            {"mesh_triangles", mesh.triangles.size()},
            {"mesh_closed", gpu_mesh.culls_back_faces()},
            {"timing", "pipelined batches of " + std::to_string(kBatch) +
                           " frames, each ended with glFlush as a swap ends it, wall time per frame; median of " +
                           std::to_string(kBatches) + " batches (fragment shading, MSAA: 1); target ratios: median of " +
                           std::to_string(kRounds) +
                           " paired batches; serial_ms: glFinish after each frame, median of 5; "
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
