// The GL half of slf fidelity (fidelity.h).
#include "fidelity.h"

#ifdef SLF_HAVE_RENDER
#include "slf/compress/slfc_io.h"
#include "slf/render/gl_context.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/reference_renderer.h"
#include "slf/render/tonemap.h"
#include "slf/scene/mesh.h"
#endif
#include "slf/core/error.h"

namespace slf::app {

#ifdef SLF_HAVE_RENDER
std::vector<RgbaImage> render_for_fidelity(const std::vector<FidelityRender>& renders, const SceneCamera& c, int width,
                                           int height, std::string* renderer) {
    auto context = create_headless_context();
    const Camera cam = Camera::from_scene(c);
    OffscreenRenderer r(width, height, 4);
    std::vector<RgbaImage> out;
    for (const auto& f : renders) {
        const CompressedSlf slfc = read_slfc(f.slfc);
        const Mesh mesh = prepare_mesh_for_rendering(load_mesh(f.mesh), f.mesh.string());
        check_atlas_fits(mesh, slfc, f.slfc.string());
        SlfMaterial material(slfc, mesh, f.slfc.string());
        GpuMesh gpu(mesh);
        r.render(gpu, material, cam);
        out.push_back(r.read_hdr());
        context->check_errors("slf fidelity");
    }
    if (renderer) *renderer = context->info().summary();
    return out;
}

std::vector<RgbaImage> render_cpu_for_fidelity(const std::filesystem::path& mesh_path, const std::vector<FidelityCpuRender>& renders,
                                               const SceneCamera& c, int width, int height) {
    const Mesh mesh = prepare_mesh_for_rendering(load_mesh(mesh_path), mesh_path.string());
    const Camera cam = Camera::from_scene(c);
    std::vector<RgbaImage> out;
    for (const auto& f : renders) {
        check_atlas_fits(mesh, *f.slfc, "slf fidelity");
        SlfDrawSettings s;
        s.max_level = f.max_level;
        out.push_back(render_reference(mesh, *f.slfc, cam, width, height, s));
    }
    return out;
}

RgbaImage render_texel_values_for_fidelity(const std::filesystem::path& mesh_path, const CompressedSlf& layout,
                                           const std::vector<Vec3f>& values, const SceneCamera& c, int width, int height) {
    SLF_CHECK(values.size() == static_cast<std::size_t>(layout.atlas_width) * layout.atlas_height, "texel values of the atlas");
    const Mesh mesh = prepare_mesh_for_rendering(load_mesh(mesh_path), mesh_path.string());
    check_atlas_fits(mesh, layout, "slf fidelity");
    return render_reference_with(mesh, Camera::from_scene(c), width, height, [&](const ShadePoint& sp) {
        return filter_radiance(layout, sp.uv, 0.0f, SpatialFilter::Bilinear, [&](int, int x, int y) {
            return values[static_cast<std::size_t>(y) * static_cast<std::size_t>(layout.atlas_width) + static_cast<std::size_t>(x)];
        });
    });
}

Image8 tone_map_for_fidelity(const RgbaImage& hdr, float ev) {
    ToneMapSettings tm;
    tm.op = ToneMapper::Neutral;
    tm.exposure_ev = ev;
    tm.auto_exposure = false;
    return tone_map_image(hdr, tm);
}

float exposure_for_fidelity(const RgbaImage& hdr) {
    ToneMapSettings tm;
    tm.auto_exposure = true;
    return effective_exposure_ev(hdr, tm);
}
#else
std::vector<RgbaImage> render_for_fidelity(const std::vector<FidelityRender>&, const SceneCamera&, int, int, std::string*) {
    throw Error("slf fidelity", "a build with the render module", "none");
}
std::vector<RgbaImage> render_cpu_for_fidelity(const std::filesystem::path&, const std::vector<FidelityCpuRender>&, const SceneCamera&,
                                               int, int) {
    throw Error("slf fidelity", "a build with the render module", "none");
}
RgbaImage render_texel_values_for_fidelity(const std::filesystem::path&, const CompressedSlf&, const std::vector<Vec3f>&,
                                           const SceneCamera&, int, int) {
    throw Error("slf fidelity", "a build with the render module", "none");
}
Image8 tone_map_for_fidelity(const RgbaImage&, float) { throw Error("slf fidelity", "a build with the render module", "none"); }
float exposure_for_fidelity(const RgbaImage&) { return 0; }
#endif

}  // namespace slf::app
