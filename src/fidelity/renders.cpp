// The trust report's renders (renders.h).
#include "slf/fidelity/renders.h"

#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/render/gl_context.h"
#include "slf/render/gpu_mesh.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/reference_renderer.h"
#include "slf/render/slf_material.h"
#include "slf/scene/mesh.h"

namespace slf {

std::vector<RgbaImage> render_for_fidelity(const std::vector<FidelityRender>& renders, const SceneCamera& c, int width, int height,
                                           std::string* renderer) {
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
        SLF_CHECK(f.slfc, "a CPU render of an SLF");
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

}  // namespace slf
