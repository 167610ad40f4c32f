// Headless rendering of one mesh with one material: HDR framebuffer (MSAA optional) ->
// linear EXR-ready image, and the tone-mapping pass -> 8-bit image. What `slf render`, the
// tests and the benchmark use.
#pragma once

#include "slf/render/background.h"
#include "slf/render/framebuffer.h"
#include "slf/render/slf_material.h"
#include "slf/render/tonemap_pass.h"

#include <optional>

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
    // background radiance (the scene's constant environment).
    struct Draw {
        const GpuMesh* mesh;
        const Material* material;
    };
    // With `environment`, its map is drawn behind the objects instead.
    void render(const std::vector<Draw>& draws, const Camera& camera, const Vec3f& background = Vec3f::Zero(),
                const EnvironmentBackground* environment = nullptr);
    RgbaImage read_hdr() const { return m_hdr.read(); }
    // Tone-maps the last render on the GPU and reads the result back (rows top first).
    Image8 tone_mapped(const ToneMapSettings& settings);
    const HdrFramebuffer& hdr() const { return m_hdr; }
    float last_exposure_ev() const { return m_tonemap ? m_tonemap->last_exposure_ev() : 0.0f; }

private:
    HdrFramebuffer m_hdr;
    std::optional<LdrTarget> m_ldr;
    std::optional<ToneMapPass> m_tonemap;
};

// Writes an 8-bit image as PNG and an HDR image as a HALF RGBA EXR (both atomically).
void write_hdr_exr(const std::filesystem::path& path, const RgbaImage& hdr);

}  // namespace slf
