// slf render: headless rendering of a .slfc on its mesh to PNG (tone-mapped) and EXR (linear).
#include "command.h"

#ifdef SLF_HAVE_RENDER
#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/package_format/manifest.h"
#include "slf/render/gl_context.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/package_scene.h"
#include "slf/render/reference_renderer.h"
#include "slf/render/tonemap.h"
#include "slf/scene/mesh.h"
#include "slf/scene/scene.h"
#include "slf/slf/image_output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#endif

namespace slf::app {

#ifdef SLF_HAVE_RENDER
namespace {

std::filesystem::path numbered(const std::filesystem::path& p, int i, int n) {
    if (n <= 1) return p;
    return p.parent_path() / fmt::format("{}_{:03d}{}", p.stem().string(), i, p.extension().string());
}

// Every object of a scene package with its SLF material, emitters with their radiance, the other
// surfaces with their emission (black when none): render/package_scene.h.
int render_package(const std::string& input, const std::string& camera_spec, bool camera_given, int width, int height, int msaa,
                   int supersample, int reflections, const SlfDrawSettings& ds, const ToneMapSettings& tm, const std::string& output,
                   const std::string& hdr_output, double gpu_budget_mb) {
    PackageScene scene = load_package_scene(input);
    const PackageManifest& m = scene.manifest;
    Camera cam = camera_given ? package_camera(m, camera_spec) : default_package_camera(m);
    Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
    for (const Mesh& mesh : scene.meshes)
        for (const Vec3f& p : mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    fit_clip_planes(cam, lo, hi);  // a hall, a model in millimetres: beyond the default 100 m
    std::unique_ptr<GlContext> context = create_headless_context();
    const PackageDraws d = upload_package_scene(scene, ds);
    const std::uint64_t total = d.texture_bytes;
    if (gpu_budget_mb > 0 && double(total) > gpu_budget_mb * 1e6) {
        std::vector<std::pair<std::uint64_t, std::string>> bytes;
        for (size_t i = 0; i < m.objects.size(); ++i) bytes.emplace_back(d.materials[i]->texture_bytes(), m.objects[i].name);
        std::sort(bytes.rbegin(), bytes.rend());
        std::string largest;
        for (size_t i = 0; i < std::min<size_t>(3, bytes.size()); ++i)
            largest += fmt::format("{}{} {:.1f} MB", i ? ", " : "", bytes[i].second, bytes[i].first / 1e6);
        throw Error("--gpu-budget", fmt::format("GPU textures of at most {:.1f} MB", gpu_budget_mb),
                    fmt::format("{:.1f} MB for {} objects (largest: {})", total / 1e6, m.objects.size(), largest));
    }
    OffscreenRenderer renderer(width * supersample, height * supersample, msaa);
    renderer.set_reflection_depth(reflections);
    renderer.render(d.draws, cam, m.environment, d.background.get());
    if (supersample > 1) {  // filtered down, then tone-mapped on the CPU (the same formulas)
        const RgbaImage hdr = box_downsample(renderer.read_hdr(), supersample);
        context->check_errors("slf render");
        write_image(output, tone_map_image(hdr, tm));
        if (!hdr_output.empty()) write_image(hdr_output, hdr);
    } else {
        const Image8 ldr = renderer.tone_mapped(tm);
        context->check_errors("slf render");
        write_image(output, ldr);
        if (!hdr_output.empty()) write_image(hdr_output, renderer.read_hdr());
    }
    if (!global_options().quiet)
        print(fmt::format(
            "{}: {} objects, {:.1f} MB of GPU textures{}{}, {}x{} with {}\n", output, m.objects.size(), total / 1e6,
            d.albedo_bytes > 0 ? fmt::format(" ({:.1f} MB of them albedo detail)", d.albedo_bytes / 1e6) : "",
            renderer.last_reflection_passes() > 0 ? fmt::format(", {} mirror reflection passes", renderer.last_reflection_passes()) : "",
            width, height, context->info().summary()));
    return 0;
}

}  // namespace
#endif

// The default camera of `render X.slfc --mesh M`: orbit 30, 20 (degrees) about the centre of the
// mesh's bounds, at the distance where the bounding sphere (centre: the box's, radius: the
// farthest vertex) fits the narrower field of view with a 5 % margin.
static Camera framing_camera(const Mesh& mesh, int width, int height) {
    Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
    for (const Vec3f& p : mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    const Vec3f centre = 0.5f * (lo + hi);
    float radius = 0;
    for (const Vec3f& p : mesh.positions) radius = std::max(radius, (p - centre).norm());
    Camera cam = Camera::orbit(30, 20, 1, centre);
    const double half_v = 0.5 * cam.fov_y_deg * kPiD / 180.0;
    const double half_h = std::atan(std::tan(half_v) * double(width) / double(height));
    const double half = std::min(half_v, half_h);
    const float distance = static_cast<float>(1.05 * std::max(radius, 1e-6f) / std::sin(half));
    cam = Camera::orbit(30, 20, distance, centre);
    cam.near_plane = std::max(1e-4f, 0.01f * distance);
    cam.far_plane = std::max(cam.near_plane * 10, 2 * (distance + radius));
    return cam;
}

std::function<int()> setup_render(CLI::App& sub) {
    struct Options {
        std::string input, mesh, scene, camera = "orbit:30,20,3", look_at, size = "1920x1080", tonemap = "neutral", filter = "bilinear",
                                        shading = "texel", view = "radiance", albedo = "full", output, hdr;
        float exposure = 0, white = 4, lod_bias = 0;
        double gpu_budget = 0;
        bool auto_exposure = false, cpu = false, force = false;
        int msaa = 4, views = 1, supersample = 1, reflections = kDefaultReflectionDepth;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("input", o->input, "Compressed SLF (.slfc), or a scene package (ROOM.slfscene)")->required();
    sub.add_option("--mesh", o->mesh, "Mesh with the SLF's atlas uvs (.obj, .gltf, .glb); not for a scene package");
    auto* camera_opt = sub.add_option(
        "--camera", o->camera,
        "orbit:AZ,EL,DIST[,TX,TY,TZ] (degrees), look-at:EX,EY,EZ,TX,TY,TZ, or a scene package camera NAME / scene:NAME "
        "(not given, with --mesh: azimuth 30, elevation 20 about the mesh's bounding-sphere centre, at the distance "
        "that frames the sphere)");
    sub.add_option("--scene", o->scene, "With --camera scene:NAME on a .slfc: the scene file (or built-in) holding the camera");
    sub.add_option("--gpu-budget", o->gpu_budget, "Scene package: refuse more GPU texture memory than this (MB; 0: no limit)")
        ->check(CLI::Range(0.0, 1e9));
    sub.add_option("--look-at", o->look_at, "EX,EY,EZ,TX,TY,TZ (same as --camera look-at:...)");
    sub.add_option("--size", o->size, "Image size WIDTHxHEIGHT");
    sub.add_option("--tonemap", o->tonemap, "clamp, reinhard, aces, neutral, agx");
    sub.add_option("--exposure", o->exposure, "Exposure in EV (added to --auto-exposure)");
    sub.add_flag("--auto-exposure", o->auto_exposure, "Exposure from the log-average luminance (key 0.18)");
    sub.add_option("--white", o->white, "Reinhard white point");
    sub.add_option("--filter", o->filter, "Spatial filter: nearest, bilinear, trilinear");
    sub.add_option("--shading", o->shading, "Where the SLF is reconstructed: texel (once per atlas texel, then filtered) or fragment");
    sub.add_option("--lod-bias", o->lod_bias, "Added to the level of detail");
    sub.add_option("--albedo", o->albedo,
                   "Textured objects of a scene package: full (their albedo detail atlas) or none (the SLF as baked: the albedo at "
                   "SLF atlas resolution)");
    sub.add_option("--reflections", o->reflections,
                   "Scene package: nested reflections drawn in planar mirrors (0: each mirror shows its mean reflected radiance)")
        ->capture_default_str()
        ->check(CLI::Range(0, kMaxReflectionDepth));
    sub.add_option("--view", o->view, "radiance, clusters (false colour), levels (false colour)");
    sub.add_option("--msaa", o->msaa, "Samples per pixel (1: off)")->check(CLI::Range(1, 32));
    sub.add_option("--supersample", o->supersample,
                   "Draw at K x the size in each axis and filter down (K^2 x --msaa samples per pixel: edges anti-aliased as a "
                   "path tracer's pixel filter does; GPU renderer)")
        ->check(CLI::Range(1, 16));
    sub.add_option("--views", o->views, "Turntable: N views at azimuth steps of 360/N, files numbered _000...")
        ->check(CLI::Range(1, 360));
    sub.add_flag("--cpu", o->cpu, "Use the CPU reference renderer (no MSAA)");
    sub.add_flag("--force", o->force, "Render a --mesh whose hash is not the one the SLF was made on (a warning instead of an error)");
    sub.add_option("-o,--output", o->output, "Tone-mapped image (.png, .jpg; the format follows the extension)")->required();
    sub.add_option("--hdr", o->hdr, "Also write the linear HDR image (.exr RGBA HALF, or .hdr RGBE)");
    return [o, camera_opt]() -> int {
#ifdef SLF_HAVE_RENDER
        const auto [width, height] = parse_image_size(o->size, "--size");
        const bool package = is_scene_package(o->input);
        Camera base;
        if (!package && o->camera.rfind("scene:", 0) == 0) {
            if (o->scene.empty()) throw Error("--camera", "--scene SCENE with a scene camera", o->camera);
            base = Camera::from_scene(load_scene_or_builtin(o->scene).camera(o->camera.substr(6)));
        } else if (!package) {
            base = Camera::parse(o->look_at.empty() ? o->camera : "look-at:" + o->look_at, o->look_at.empty() ? "--camera" : "--look-at");
        }
        ToneMapSettings tm;
        tm.op = parse_tone_mapper(o->tonemap, "--tonemap");
        tm.exposure_ev = o->exposure;
        tm.auto_exposure = o->auto_exposure;
        tm.white = o->white;
        SlfDrawSettings ds;
        ds.filter = parse_spatial_filter(o->filter, "--filter");
        ds.view = parse_debug_view(o->view, "--view");
        ds.shading = parse_shading_space(o->shading, "--shading");
        ds.lod_bias = o->lod_bias;
        ds.albedo = parse_albedo_detail(o->albedo, "--albedo");
        if (o->cpu && ds.view != DebugView::Radiance) throw Error("--cpu", "--view radiance", o->view);
        // The formats follow the extensions (slf/core/image.h), checked before any work.
        check_ldr_image_output(o->output, "-o");
        if (!o->hdr.empty()) check_hdr_image_output(o->hdr, "--hdr");
        if (o->supersample > 1 && o->cpu) throw Error("--supersample", "the GPU renderer", "--cpu");
        if (std::max(width, height) * o->supersample > kMaxSupersampledSide)
            throw Error("--supersample", fmt::format("a frame of at most {} pixels a side once supersampled", kMaxSupersampledSide),
                        fmt::format("{}x{} x {}", width, height, o->supersample));
        if (o->views <= 1) check_outputs({{"-o", o->output}, {"--hdr", o->hdr}}, {{"input", o->input}, {"--mesh", o->mesh}});
        if (is_scene_package(o->input)) {
            if (!o->mesh.empty()) throw Error("--mesh", "no mesh with a scene package (its meshes are in it)", o->mesh);
            if (o->cpu || o->views > 1)
                throw Error(o->cpu ? "--cpu" : "--views", "the GPU renderer and one view for a scene package", "the option");
            return render_package(o->input, o->look_at.empty() ? o->camera : "look-at:" + o->look_at,
                                  camera_opt->count() > 0 || !o->look_at.empty(), width, height, o->msaa, o->supersample, o->reflections,
                                  ds, tm, o->output, o->hdr, o->gpu_budget);
        }
        if (o->mesh.empty()) throw Error("--mesh", "the mesh with the SLF's atlas uvs", "none");
        const CompressedSlf slfc = read_slfc(o->input);
        Mesh loaded = load_mesh(o->mesh);
        const std::string found = mesh_hash(loaded.positions, loaded.uvs, loaded.triangles);
        const Mesh mesh = prepare_mesh_for_rendering(std::move(loaded), o->mesh);
        check_atlas_fits(mesh, slfc, o->input);
        if (camera_opt->count() == 0 && o->look_at.empty()) base = framing_camera(mesh, width, height);
        // Provenance: the mesh the SLF was baked on (docs/file-formats.md, "Provenance"), checked
        // after the mesh's own problems.
        if (const std::string& want = slfc.provenance.mesh_hash; !want.empty()) {
            if (found != want) {
                const Error e("--mesh",
                              fmt::format("the mesh {} was made on (slf:meshHash {}{}; --force renders it anyway)", o->input, want,
                                          slfc.provenance.scene.empty() ? "" : ", scene " + slfc.provenance.scene),
                              fmt::format("'{}' with hash {}", o->mesh, found));
                if (!o->force) throw e;
                std::fprintf(stderr, "warning: %s\n", e.what());
            }
        }

        std::unique_ptr<GlContext> context;
        std::unique_ptr<SlfMaterial> material;
        std::unique_ptr<GpuMesh> gpu_mesh;
        std::unique_ptr<OffscreenRenderer> renderer;
        std::optional<TexelGeometry> geometry;  // --cpu with texel shading: once for every view
        if (o->cpu && ds.shading == ShadingSpace::Texel) geometry = compute_texel_geometry(mesh, slfc, o->input);
        if (!o->cpu) {
            context = create_headless_context();
            material = std::make_unique<SlfMaterial>(slfc, mesh, o->input);
            material->settings() = ds;
            gpu_mesh = std::make_unique<GpuMesh>(mesh);
            renderer = std::make_unique<OffscreenRenderer>(width * o->supersample, height * o->supersample, o->msaa);
        }
        // Turntable about the target, keeping the base camera's elevation and distance.
        const Camera::OrbitAngles a = base.orbit_angles();
        for (int i = 0; i < o->views; ++i) {
            const float az = a.azimuth_deg + 360.0f * static_cast<float>(i) / static_cast<float>(o->views);
            Camera cam = o->views > 1 ? Camera::orbit(az, a.elevation_deg, a.distance, base.target) : base;
            cam.fov_y_deg = base.fov_y_deg;
            RgbaImage hdr;
            Image8 ldr;
            if (o->cpu) {
                hdr = render_reference(mesh, slfc, cam, width, height, ds, geometry ? &*geometry : nullptr);
                ldr = tone_map_image(hdr, tm);
            } else {
                renderer->render(*gpu_mesh, *material, cam);
                if (o->supersample > 1) {  // filtered down, then tone-mapped on the CPU (the same formulas)
                    hdr = box_downsample(renderer->read_hdr(), o->supersample);
                    ldr = tone_map_image(hdr, tm);
                } else {
                    ldr = renderer->tone_mapped(tm);
                    if (!o->hdr.empty()) hdr = renderer->read_hdr();
                }
                context->check_errors("slf render");
            }
            const auto png = numbered(o->output, i, o->views);
            write_image(png, ldr);
            std::string line = fmt::format("{}", png.string());
            if (!o->hdr.empty()) {
                const auto exr = numbered(o->hdr, i, o->views);
                write_image(exr, hdr);
                line += " " + exr.string();
            }
            if (!global_options().quiet) print(line + "\n");
        }
        if (!global_options().quiet)
            print(fmt::format("rendered {} view(s) {}x{} with {}\n", o->views, width, height,
                              o->cpu ? std::string("the CPU reference renderer") : context->info().summary()));
        return 0;
#else
        throw std::runtime_error("slf was built without the render module");
#endif
    };
}

}  // namespace slf::app
