// The trust report's pictures of SLFs: the real-time renderer (GL 4.5, headless EGL) and the CPU
// reference renderer (render/reference_renderer.h: the shaders' arithmetic on the CPU).
#pragma once

#include "slf/compress/compressed_slf.h"
#include "slf/core/math.h"
#include "slf/scene/scene.h"
#include "slf/slf/exr_io.h"

#include <filesystem>
#include <string>
#include <vector>

namespace slf {

// One real-time render: a .slfc on its mesh.
struct FidelityRender {
    std::filesystem::path slfc, mesh;
};

// Renders each .slfc on its mesh from the camera (vertical fov as given) at width x height with
// the default draw settings (texel shading, bilinear) and MSAA 4: linear HDR, alpha = coverage.
// Returns also the renderer's description. Needs a headless GL 4.5 context (slf::Error if none).
std::vector<RgbaImage> render_for_fidelity(const std::vector<FidelityRender>& renders, const SceneCamera& camera, int width, int height,
                                           std::string* renderer);

// One CPU render (render/reference_renderer.h) of a .slfc in memory, with the real-time image's
// draw settings (texel shading, bilinear): max_level 0 reads level 0 only (no mip selection),
// -1 every level. No MSAA.
struct FidelityCpuRender {
    const CompressedSlf* slfc = nullptr;
    int max_level = -1;
};
std::vector<RgbaImage> render_cpu_for_fidelity(const std::filesystem::path& mesh, const std::vector<FidelityCpuRender>& renders,
                                               const SceneCamera& camera, int width, int height);

// Per-texel radiance values of the level-0 atlas (`layout`'s size; row-major, texel = y * W + x)
// drawn as the texel shader filters a level-0 texel's radiance (bilinear, level 0, no MSAA).
RgbaImage render_texel_values_for_fidelity(const std::filesystem::path& mesh, const CompressedSlf& layout,
                                           const std::vector<Vec3f>& values, const SceneCamera& camera, int width, int height);

}  // namespace slf
