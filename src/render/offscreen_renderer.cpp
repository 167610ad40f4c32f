#include "slf/render/offscreen_renderer.h"

namespace slf {

OffscreenRenderer::OffscreenRenderer(int width, int height, int msaa) : m_hdr(width, height, msaa) {}

void OffscreenRenderer::render(const GpuMesh& mesh, const Material& material, const Camera& camera) {
    const ViewUniforms view = ViewUniforms::from_camera(camera, m_hdr.width(), m_hdr.height());
    // The texel pass before the target is cleared: a pass drawn between the clear and the mesh
    // switches framebuffers, which on a tiling rasteriser (llvmpipe) ends the clear's scene, so
    // the mesh's scene must load the cleared colour and depth back from memory.
    material.prepare(view);
    m_hdr.begin();
    draw(mesh, material, view);
    m_hdr.resolve();
}

void OffscreenRenderer::render(const std::vector<Draw>& draws, const Camera& camera, const Vec3f& background,
                               const EnvironmentBackground* environment) {
    const ViewUniforms view = ViewUniforms::from_camera(camera, m_hdr.width(), m_hdr.height());
    for (const Draw& d : draws) d.material->prepare(view);  // every texel pass before the frame's target
    m_hdr.begin(background);
    if (environment) environment->draw(camera, m_hdr.width(), m_hdr.height());
    for (const Draw& d : draws) draw(*d.mesh, *d.material, view);
    m_hdr.resolve();
}

Image8 OffscreenRenderer::tone_mapped(const ToneMapSettings& settings) {
    if (!m_ldr) m_ldr.emplace(m_hdr.width(), m_hdr.height());
    if (!m_tonemap) m_tonemap.emplace();
    m_tonemap->run(m_hdr.color_texture(), m_hdr.width(), m_hdr.height(), settings, m_ldr->framebuffer());
    return m_ldr->read();
}

void write_hdr_exr(const std::filesystem::path& path, const RgbaImage& hdr) { write_rgba_exr(path, hdr, ExrPixelType::Half); }

}  // namespace slf
