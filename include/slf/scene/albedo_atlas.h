// Albedo detail atlases: a textured object's diffuse colour resampled into its lightmap atlas at a
// resolution finer than the SLF's, so that texture detail the SLF atlas cannot hold is kept at
// render time (docs/conventions.md, "Albedo detail").
//
// The bake stores the SLF of the albedo at atlas resolution, A_lo (this atlas box-filtered to the
// SLF's texels); the renderers multiply the reconstructed SLF by A_hi(uv) / A_lo(uv), both
// bilinearly filtered -- exact for a diffuse surface whose irradiance is constant across an SLF
// texel, an approximation elsewhere (the view-dependent part is scaled by the same ratio).
#pragma once

#include "slf/scene/mesh.h"
#include "slf/scene/texture.h"

#include <cstdint>
#include <string>
#include <vector>

namespace slf {

inline constexpr int kMaxAlbedoAtlasSide = 4096;
// The ratio's denominator is at least this (a black albedo texel: the ratio is 0 or 1).
inline constexpr float kAlbedoRatioFloor = 1e-4f;

struct AlbedoAtlas {
    int side = 0;                        // texels per side (square, atlas side x a power of two)
    std::vector<std::uint8_t> srgb_rgb;  // side^2 x 3 bytes, sRGB-encoded, row 0 first (v down)

    bool empty() const { return side == 0; }
    std::size_t gpu_bytes() const { return static_cast<std::size_t>(side) * static_cast<std::size_t>(side) * 4; }  // RGBA8
    // Linear RGB of texel (x, y).
    Vec3f texel(int x, int y) const;
};

// The detail side for an SLF atlas of `atlas_side` texels: the texture's texel density over the
// lightmap (texture texels per atlas area, through the material uvs and the texture transform)
// rounded up to atlas_side x 2^k, at most max(kMaxAlbedoAtlasSide, atlas_side).
int albedo_atlas_side(const Mesh& mesh, const MaterialTexture& texture, int atlas_side);
// Rasterises `texture` over the mesh's atlas uvs at side^2 texel centres (material uvs
// interpolated, the texture filtered bilinearly), then fills the texels outside the charts from
// their neighbours ring by ring (so bilinear lookups and box filters at chart borders stay on the
// surface's colours). The mesh needs atlas uvs and material uvs.
AlbedoAtlas rasterise_albedo_atlas(const Mesh& mesh, const MaterialTexture& texture, int side);
// Linear mean of each (side / width) x (side / height) block: the albedo at the SLF's texels,
// row-major width x height. side must be a multiple of both.
std::vector<Vec3f> albedo_at_atlas(const AlbedoAtlas& atlas, int width, int height);
// Bilinear lookup (texel centres at (i + 0.5) / side, clamped to the edge), linear RGB.
Vec3f sample_albedo(const AlbedoAtlas& atlas, const Vec2f& uv);
// The bilinear lookup of a width x height linear image (texel-major RGB), clamped to the edge.
Vec3f sample_linear_rgb(const std::vector<Vec3f>& image, int width, int height, const Vec2f& uv);

}  // namespace slf
