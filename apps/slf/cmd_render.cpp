// slf render: headless rendering of a .slfc on its mesh to PNG (tone-mapped) and EXR (linear).
#include "command.h"

#ifdef SLF_HAVE_RENDER
#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/render/gl_context.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/reference_renderer.h"
#include "slf/render/tonemap.h"
#include "slf/scene/mesh.h"

#include <filesystem>
#include <optional>
#endif

namespace slf::app {

#ifdef SLF_HAVE_RENDER
namespace {

std::pair<int, int> parse_size(const std::string& s, const std::string& where) {
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 1 || h < 1 || w > 16384 || h > 16384)
        throw Error(where, "WIDTHxHEIGHT, e.g. 1920x1080", "'" + s + "'");
    return {w, h};
}

std::filesystem::path numbered(const std::filesystem::path& p, int i, int n) {
    if (n <= 1) return p;
    return p.parent_path() / fmt::format("{}_{:03d}{}", p.stem().string(), i, p.extension().string());
}

}  // namespace
#endif

std::function<int()> setup_render(CLI::App& sub) {
    struct Options {
        std::string input, mesh, camera = "orbit:30,20,3", look_at, size = "1920x1080", tonemap = "neutral",
                                 filter = "bilinear", shading = "texel", view = "radiance", output, hdr;
        float exposure = 0, white = 4, lod_bias = 0;
        bool auto_exposure = false, cpu = false;
        int msaa = 4, views = 1;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("input", o->input, "Compressed SLF (.slfc)")->required();
    sub.add_option("--mesh", o->mesh, "Mesh with the SLF's atlas uvs (.obj, .gltf, .glb)")->required();
    sub.add_option("--camera", o->camera, "orbit:AZ,EL,DIST[,TX,TY,TZ] (degrees) or look-at:EX,EY,EZ,TX,TY,TZ");
    sub.add_option("--look-at", o->look_at, "EX,EY,EZ,TX,TY,TZ (same as --camera look-at:...)");
    sub.add_option("--size", o->size, "Image size WIDTHxHEIGHT");
    sub.add_option("--tonemap", o->tonemap, "clamp, reinhard, aces, neutral, agx");
    sub.add_option("--exposure", o->exposure, "Exposure in EV (added to --auto-exposure)");
    sub.add_flag("--auto-exposure", o->auto_exposure, "Exposure from the log-average luminance (key 0.18)");
    sub.add_option("--white", o->white, "Reinhard white point");
    sub.add_option("--filter", o->filter, "Spatial filter: nearest, bilinear, trilinear");
    sub.add_option("--shading", o->shading, "Where the SLF is reconstructed: texel (once per atlas texel, then filtered) or fragment");
    sub.add_option("--lod-bias", o->lod_bias, "Added to the level of detail");
    sub.add_option("--view", o->view, "radiance, clusters (false colour), levels (false colour)");
    sub.add_option("--msaa", o->msaa, "Samples per pixel (1: off)")->check(CLI::Range(1, 32));
    sub.add_option("--views", o->views, "Turntable: N views at azimuth steps of 360/N, files numbered _000...")
        ->check(CLI::Range(1, 360));
    sub.add_flag("--cpu", o->cpu, "Use the CPU reference renderer (no MSAA)");
    sub.add_option("-o,--output", o->output, "Tone-mapped image (.png)")->required();
    sub.add_option("--hdr", o->hdr, "Also write the linear HDR image (.exr, RGBA HALF)");
    return [o]() -> int {
#ifdef SLF_HAVE_RENDER
        const auto [width, height] = parse_size(o->size, "--size");
        Camera base = Camera::parse(o->look_at.empty() ? o->camera : "look-at:" + o->look_at,
                                    o->look_at.empty() ? "--camera" : "--look-at");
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
        if (o->cpu && ds.view != DebugView::Radiance) throw Error("--cpu", "--view radiance", o->view);
        const CompressedSlf slfc = read_slfc(o->input);
        const Mesh mesh = prepare_mesh_for_rendering(load_mesh(o->mesh), o->mesh);
        check_atlas_fits(mesh, slfc, o->input);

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
            renderer = std::make_unique<OffscreenRenderer>(width, height, o->msaa);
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
                ldr = renderer->tone_mapped(tm);
                if (!o->hdr.empty()) hdr = renderer->read_hdr();
                context->check_errors("slf render");
            }
            const auto png = numbered(o->output, i, o->views);
            write_png(png, ldr);
            std::string line = fmt::format("{}", png.string());
            if (!o->hdr.empty()) {
                const auto exr = numbered(o->hdr, i, o->views);
                write_hdr_exr(exr, hdr);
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
