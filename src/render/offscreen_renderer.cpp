#include "slf/render/offscreen_renderer.h"
#include "slf/core/error.h"

#include <cmath>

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
    m_reflection_passes = 0;
    const ViewUniforms view = ViewUniforms::from_camera(camera, m_hdr.width(), m_hdr.height());
    render_view(draws, view, background, environment, m_hdr, 0, nullptr);
}

void OffscreenRenderer::set_reflection_depth(int depth) {
    SLF_CHECK(depth >= 0 && depth <= kMaxReflectionDepth, "reflection depth {}", depth);
    m_reflection_depth = depth;
}

namespace {

// False when the box [lo, hi] lies wholly outside one side of the view's frustum or behind its
// clip plane (nothing of it can be drawn); true otherwise (conservative).
bool box_in_view(const Vec3f& lo, const Vec3f& hi, const ViewUniforms& view) {
    int outside[7] = {0, 0, 0, 0, 0, 0, 0};
    for (int i = 0; i < 8; ++i) {
        const Vec3f p((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
        const Eigen::Vector4f c = view.view_projection * p.homogeneous();
        for (int a = 0; a < 3; ++a) outside[2 * a] += c[a]<-c.w(), outside[2 * a + 1] += c[a]> c.w();
        outside[6] += view.clipped && view.clip_plane.dot(p.homogeneous()) < 0;
    }
    for (int n : outside)
        if (n == 8) return false;
    return true;
}

// Whether `view` can see the front of the mirror: its eye in front of the plane, and the mirror's
// bounds in the view.
bool sees_mirror(const PlanarMirror& m, const ViewUniforms& view) {
    return m.plane.dot(view.eye.homogeneous()) > 0 && box_in_view(m.lo, m.hi, view);
}

}  // namespace

void OffscreenRenderer::render_view(const std::vector<Draw>& draws, const ViewUniforms& view, const Vec3f& background,
                                    const EnvironmentBackground* environment, HdrFramebuffer& target, int level,
                                    const Material* exclude) {
    // The mirrors this view sees, each with its reflection (0: the mean reflected radiance).
    std::vector<std::pair<const Material*, unsigned>> reflections;
    // The draws this view can show: the others cost no GL work (no texel pass, no draw).
    std::vector<const Draw*> shown;
    for (const Draw& d : draws)
        if (d.material != exclude && box_in_view(d.mesh->bounds_lo(), d.mesh->bounds_hi(), view)) shown.push_back(&d);
    if (level == 0) m_culled_draws = static_cast<int>(draws.size() - shown.size());
    for (const Draw* s : shown) {
        const Draw& d = *s;
        const PlanarMirror* m = d.material->planar_mirror();
        if (!m || !sees_mirror(*m, view)) continue;
        unsigned texture = 0;
        if (level < m_reflection_depth) {
            auto& t = m_reflections[{d.material, level + 1}];
            if (!t) t = std::make_unique<HdrFramebuffer>(m_hdr.width(), m_hdr.height(), m_hdr.samples());
            render_view(draws, view.reflected(m->plane), background, environment, *t, level + 1, d.material);
            ++m_reflection_passes;
            texture = t->color_texture();
        }
        reflections.emplace_back(d.material, texture);
    }
    // Reflection probes: drawn once (kept), none inside another probe.
    for (const Draw* s : shown) {
        const Draw& d = *s;
        if (!d.material->mirror_probe()) continue;
        const bool draw_probe = m_reflection_depth > 0 && !m_in_probe;
        reflections.emplace_back(d.material, draw_probe ? probe_texture(draws, d.material, background, environment) : 0u);
    }
    // Every texel pass before the target: a pass drawn between the clear and the meshes switches
    // framebuffers, which on a tiling rasteriser (llvmpipe) ends the clear's scene.
    for (const Draw* s : shown) s->material->prepare(view);
    target.begin(background);
    if (environment) environment->draw(view.view_projection, view.eye);
    for (const Draw* s : shown) {
        const Draw& d = *s;
        if (d.material->planar_mirror() || d.material->mirror_probe()) {
            unsigned texture = 0;
            for (const auto& [material, t] : reflections)
                if (material == d.material) texture = t;
            if (d.material->planar_mirror()) d.material->set_reflection(texture);
            else d.material->set_probe(texture);
        }
        draw(*d.mesh, *d.material, view);
    }
    target.resolve();
}

unsigned OffscreenRenderer::probe_texture(const std::vector<Draw>& draws, const Material* mirror, const Vec3f& background,
                                          const EnvironmentBackground* environment) {
    Probe& p = m_probes[mirror];
    if (p.cube) return p.cube.id();
    const MirrorProbe& probe = *mirror->mirror_probe();
    const int levels = 1 + static_cast<int>(std::log2(kProbeSide));
    p.cube = gl::create_texture(GL_TEXTURE_CUBE_MAP);
    glTextureStorage2D(p.cube.id(), levels, GL_RGBA16F, kProbeSide, kProbeSide);
    if (!p.face) p.face = std::make_unique<HdrFramebuffer>(kProbeSide, kProbeSide, 1);
    // 1 mm to 10 km about the centre, in metres: with a 24-bit depth buffer, surfaces 10 m away
    // stay resolved to about 6 mm.
    const float near_plane = 1e-3f, far_plane = 1e4f;
    m_in_probe = true;
    for (int face = 0; face < 6; ++face) {
        ViewUniforms v;
        v.view_projection = probe_face_view_projection(probe.centre, face, near_plane, far_plane);
        v.eye = probe.centre;
        v.viewport = Vec2f(static_cast<float>(kProbeSide), static_cast<float>(kProbeSide));
        render_view(draws, v, background, environment, *p.face, 1, mirror);
        glCopyImageSubData(p.face->color_texture(), GL_TEXTURE_2D, 0, 0, 0, 0, p.cube.id(), GL_TEXTURE_CUBE_MAP, 0, 0, 0, face,
                           kProbeSide, kProbeSide, 1);
    }
    m_in_probe = false;
    ++m_reflection_passes;
    glGenerateTextureMipmap(p.cube.id());
    glTextureParameteri(p.cube.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTextureParameteri(p.cube.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glEnable(GL_TEXTURE_CUBE_MAP_SEAMLESS);
    return p.cube.id();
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
