#include "slf/render/offscreen_renderer.h"
#include "slf/core/error.h"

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

RgbaImage box_downsample(const RgbaImage& in, int k) {
    SLF_CHECK(k >= 1);
    RgbaImage out;
    out.width = in.width / k, out.height = in.height / k, out.has_alpha = in.has_alpha;
    out.rgba.assign(static_cast<std::size_t>(out.width) * out.height * 4, 0.0f);
    const double inv = 1.0 / static_cast<double>(k * k);
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x)
            for (int c = 0; c < 4; ++c) {
                double sum = 0;
                for (int j = 0; j < k; ++j)
                    for (int i = 0; i < k; ++i) sum += in.rgba[(static_cast<std::size_t>(y * k + j) * in.width + (x * k + i)) * 4 + c];
                out.rgba[(static_cast<std::size_t>(y) * out.width + x) * 4 + c] = static_cast<float>(sum * inv);
            }
    return out;
}

void write_hdr_exr(const std::filesystem::path& path, const RgbaImage& hdr) { write_rgba_exr(path, hdr, ExrPixelType::Half); }

}  // namespace slf
