// Headless rendering of one mesh with one material: HDR framebuffer (MSAA optional) ->
// linear EXR-ready image, and the tone-mapping pass -> 8-bit image. What `slf render`, the
// tests and the benchmark use.
#pragma once

#include "slf/render/background.h"
#include "slf/render/framebuffer.h"
#include "slf/render/slf_material.h"
#include "slf/render/tonemap_pass.h"

#include <map>
#include <memory>
#include <optional>
#include <utility>

namespace slf {

// The mean of every k x k block of pixels (a frame drawn k times larger in each axis, filtered
// down: supersampling); the size is divided by k, rounding down.
RgbaImage box_downsample(const RgbaImage& image, int k);

// The largest frame side a supersampled frame may have (`slf render --supersample`).
inline constexpr int kMaxSupersampledSide = 8192;

class OffscreenRenderer {
public:
    OffscreenRenderer(int width, int height, int msaa = 1);

    int width() const { return m_hdr.width(); }
    int height() const { return m_hdr.height(); }

    // Clears, draws and resolves.
    void render(const GpuMesh& mesh, const Material& material, const Camera& camera);
    // A whole scene: every (mesh, material) pair into one frame, depth-tested, over a constant
    // background radiance (the scene's constant environment); pairs whose mesh bounds lie
    // outside the view's frustum are skipped before any GL work.
    struct Draw {
        const GpuMesh* mesh;
        const Material* material;
    };
    // With `environment`, its map is drawn behind the objects instead.
    // Planar mirrors among the draws (Material::planar_mirror()) that the view sees get their
    // reflection first: the scene drawn from the reflected viewpoint, without the mirror, into a
    // target of the frame's size and samples, nested up to reflection_depth() (the mirrors that
    // reflection sees, and so on; past the depth a mirror shows its mean reflected radiance).
    void render(const std::vector<Draw>& draws, const Camera& camera, const Vec3f& background = Vec3f::Zero(),
                const EnvironmentBackground* environment = nullptr);
    // 0 .. kMaxReflectionDepth (planar_mirror.h; default kDefaultReflectionDepth); 0: every
    // mirror shows its mean reflected radiance.
    void set_reflection_depth(int depth);
    int reflection_depth() const { return m_reflection_depth; }
    // The reflection passes the last whole-scene render drew (planar mirrors; a reflection
    // probe's six faces count as one).
    int last_reflection_passes() const { return m_reflection_passes; }
    // The draws the last whole-scene render skipped: their meshes' bounds outside the view's
    // frustum (no texel pass, no draw call).
    int last_culled_draws() const { return m_culled_draws; }
    // Reflection probes (Material::mirror_probe()) are drawn once, at the first frame that shows
    // their mirror, and kept: the scene is static. Call this after changing what the draws show
    // (their settings), so that the next frame draws them again.
    void invalidate_probes() { m_probes.clear(); }
    RgbaImage read_hdr() const { return m_hdr.read(); }
    // Tone-maps the last render on the GPU and reads the result back (rows top first).
    Image8 tone_mapped(const ToneMapSettings& settings);
    const HdrFramebuffer& hdr() const { return m_hdr; }
    float last_exposure_ev() const { return m_tonemap ? m_tonemap->last_exposure_ev() : 0.0f; }

private:
    // Draws `draws` (but `exclude`, the mirror a reflected view is seen in) for `view` into
    // `target`, the reflections of the mirrors it sees first, at `level` + 1.
    void render_view(const std::vector<Draw>& draws, const ViewUniforms& view, const Vec3f& background,
                     const EnvironmentBackground* environment, HdrFramebuffer& target, int level, const Material* exclude);
    // The probe of `mirror`'s cube map: six views from its centre (the draws without it, their
    // own planar mirrors reflected up to the depth, other probes at their mean).
    unsigned probe_texture(const std::vector<Draw>& draws, const Material* mirror, const Vec3f& background,
                           const EnvironmentBackground* environment);
    struct Probe {
        gl::Texture cube;
        std::unique_ptr<HdrFramebuffer> face;
    };
    std::map<const Material*, Probe> m_probes;
    bool m_in_probe = false;  // drawing a probe's faces
    HdrFramebuffer m_hdr;
    int m_reflection_depth = kDefaultReflectionDepth;
    int m_reflection_passes = 0;
    int m_culled_draws = 0;
    // One per mirror and level (1 .. depth), made when first needed.
    std::map<std::pair<const Material*, int>, std::unique_ptr<HdrFramebuffer>> m_reflections;
    std::optional<LdrTarget> m_ldr;
    std::optional<ToneMapPass> m_tonemap;
};

// Writes an 8-bit image as PNG and an HDR image as a HALF RGBA EXR (both atomically).
void write_hdr_exr(const std::filesystem::path& path, const RgbaImage& hdr);

}  // namespace slf
