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

// Where the local-PCA reconstruction runs (docs/conventions.md, "Rendering").
enum class ShadingSpace {
    // Once per atlas texel of every level per frame, towards the eye from the texel's surface
    // point, into a radiance atlas; fragments then filter that atlas (1 or 2 hardware bilinear
    // fetches). Cost independent of the filter; the default.
    Texel,
    // Per fragment, towards the eye from the fragment: 1 (nearest), 4 (bilinear) or 8
    // (trilinear) texel reconstructions per fragment, as in the paper.
    Fragment,
};
ShadingSpace parse_shading_space(const std::string& name, const std::string& where);
std::string to_string(ShadingSpace s);

// How the culled texel-space pass runs (docs/conventions.md, "Rendering"): the same texels
// and the same arithmetic either way.
enum class TexelPassKind {
    Compute,  // a compute shader, one work group per tile, imageStore into the radiance atlas
    Raster,   // point sprites rasterised into the radiance atlas as a render target
};
TexelPassKind parse_texel_pass(const std::string& name, const std::string& where);
std::string to_string(TexelPassKind k);

// Objects whose package holds an albedo detail atlas (slf/scene/albedo_atlas.h): their filtered
// SLF multiplied per fragment by the detail atlas over the albedo at atlas resolution filtered as
// the SLF is (docs/conventions.md, "Albedo detail"). Objects without one ignore this.
enum class AlbedoDetail {
    Full,  // the detail ratio applied
    None,  // the SLF as baked (its texels' albedo at atlas resolution): the frame without the detail
};
AlbedoDetail parse_albedo_detail(const std::string& name, const std::string& where);
std::string to_string(AlbedoDetail a);

struct SlfDrawSettings {
    SpatialFilter filter = SpatialFilter::Bilinear;
    ShadingSpace shading = ShadingSpace::Texel;
    DebugView view = DebugView::Radiance;
    float lod_bias = 0.0f;  // added to the level of detail
    int max_level = -1;     // highest level used (-1: all levels of the file)
    // Texel shading: shade only the atlas tiles the view can read (slf/render/texel_tiles.h);
    // false shades every texel of every level used (the same image, tests/render).
    bool cull_texels = true;
    TexelPassKind texel_pass = TexelPassKind::Compute;  // of the culled pass
    AlbedoDetail albedo = AlbedoDetail::Full;
    bool operator==(const SlfDrawSettings&) const = default;
};

// Level of detail (GL's lambda): 0.5 * log2(max(|d(uv*size)/dx|^2, |d(uv*size)/dy|^2)) + bias,
// clamped to [0, levels - 1].
inline constexpr float kMinLodRho2 = 1e-20f;

// False colour of the level-of-detail view for lambda in [0, levels): blue (0) to red.
inline constexpr int kMaxRenderLevels = 16;

}  // namespace slf
