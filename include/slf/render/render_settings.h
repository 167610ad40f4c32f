// Settings shared by the GPU renderer and the CPU reference renderer (docs/conventions.md,
// "Rendering").
#pragma once

#include <string>

namespace slf {

// Spatial filtering of the compressed atlas. Cluster indices cannot be interpolated, so
// bilinear and trilinear reconstruct the radiance of the 4 neighbouring texels and blend it.
enum class SpatialFilter {
    Nearest,    // nearest texel of the nearest level
    Bilinear,   // 4 texels of the nearest level, bilinear blend of radiance
    Trilinear,  // bilinear in the two levels around the level of detail, linear blend
};
SpatialFilter parse_spatial_filter(const std::string& name, const std::string& where);
std::string to_string(SpatialFilter f);

enum class DebugView {
    Radiance,  // the reconstructed radiance
    Clusters,  // false colour of the cluster index (nearest texel of the level used)
    Levels,    // false colour of the level of detail
};
DebugView parse_debug_view(const std::string& name, const std::string& where);
std::string to_string(DebugView v);

struct SlfDrawSettings {
    SpatialFilter filter = SpatialFilter::Bilinear;
    DebugView view = DebugView::Radiance;
    float lod_bias = 0.0f;  // added to the level of detail
    int max_level = -1;     // highest level used (-1: all levels of the file)
};

// Level of detail (GL's lambda): 0.5 * log2(max(|d(uv*size)/dx|^2, |d(uv*size)/dy|^2)) + bias,
// clamped to [0, levels - 1].
inline constexpr float kMinLodRho2 = 1e-20f;

// False colour of the level-of-detail view for lambda in [0, levels): blue (0) to red.
inline constexpr int kMaxRenderLevels = 16;

}  // namespace slf
