// Albedo detail atlases: a textured object's diffuse colour resampled into its lightmap atlas at a
// resolution finer than the SLF's, so that texture detail the SLF atlas cannot hold is kept at
// render time (docs/conventions.md, "Albedo detail").
//
// The bake gives a texel of a textured object the albedo at atlas resolution, A_lo (this atlas
// box-filtered to the SLF's texels: albedo_at_atlas); `slf precompute` writes this atlas beside
// the object's SLF, and the renderers multiply the filtered SLF by A_hi(uv) / A_lo(uv): A_hi this
// atlas sampled with its mip chain, A_lo filtered exactly as the SLF is (same levels, same
// weights) (docs/conventions.md, "Albedo detail"). Exact for a diffuse surface whose irradiance is
// constant across an SLF texel; otherwise an approximation: the view-dependent (specular) part is
// scaled by the same ratio.
#pragma once

#include "slf/scene/mesh.h"
#include "slf/scene/texture.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace slf {

inline constexpr int kMaxAlbedoAtlasSide = 4096;
// The detail side's default cap (PrecomputeOptions::albedo_max_side, `slf precompute
// --albedo-max-side`): 2048^2 texels are already finer than a full-HD frame's pixels on an object
// filling it; the demo cushion's 256^2 print over a 20^2 atlas wanted 2560^2 (35 MB of GPU
// texture with its mips), capped 1280^2 (8.7 MB).
inline constexpr int kDefaultAlbedoMaxSide = 2048;
// The ratio's denominator is at least this (a black albedo texel: the ratio is 0 or 1).
inline constexpr float kAlbedoRatioFloor = 1e-4f;

// Linear RGB per texel of every level of an SLF atlas (row-major per level; level 0 the atlas):
// the albedo at atlas resolution, or the diffuse radiance (render/reference_renderer.h).
using AlbedoLevels = std::vector<std::vector<Vec3f>>;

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
// rounded up to atlas_side x 2^k, at most max(max_side, atlas_side) (max_side in [1,
// kMaxAlbedoAtlasSide]).
int albedo_atlas_side(const Mesh& mesh, const MaterialTexture& texture, int atlas_side, int max_side = kMaxAlbedoAtlasSide);
// Rasterises `texture` over the mesh's atlas uvs at side^2 texel centres (material uvs
// interpolated, the texture filtered bilinearly), then fills the texels outside the charts from
// their neighbours ring by ring (so bilinear lookups and box filters at chart borders stay on the
// surface's colours). The mesh needs atlas uvs and material uvs.
AlbedoAtlas rasterise_albedo_atlas(const Mesh& mesh, const MaterialTexture& texture, int side);
// The mip chain of an albedo atlas: level 0 the atlas itself, level l + 1 the linear mean of each
// 2 x 2 block of level l, sRGB-encoded again, down to 1 x 1. Both renderers sample these same
// bytes (the GPU uploads every level, it does not generate them).
std::vector<AlbedoAtlas> albedo_mip_chain(const AlbedoAtlas& atlas);
// GL_LINEAR_MIPMAP_LINEAR over the chain at level of detail lambda (GL's, for the chain's level
// 0), clamped to [min_lod, levels - 1]: bilinear (sample_albedo) in levels floor and floor + 1,
// blended; linear RGB.
Vec3f sample_albedo_trilinear(const std::vector<AlbedoAtlas>& chain, const Vec2f& uv, float lambda, float min_lod = 0);
// The chain filtered over a pixel's footprint (the renderers' A_hi; shaders/slf.frag,
// albedo_hi): kAlbedoTaps GL_LINEAR_MIPMAP_LINEAR lookups (sample_albedo_trilinear) spread evenly
// along the footprint's longer axis (duv_dx or duv_dy, whichever is longer in the chain's
// texels), centred on uv, at the level of detail log2(max(shorter axis, longer axis /
// kAlbedoTaps)) -- anisotropic filtering by probes. GL's own level of detail (the longer axis)
// blurs a texture seen at a grazing angle across its short axis: on the demo room's checker floor
// it brightened the dark squares by their edges by up to 40 %.
inline constexpr int kAlbedoTaps = 4;
Vec3f sample_albedo_footprint(const std::vector<AlbedoAtlas>& chain, const Vec2f& uv, const Vec2f& duv_dx, const Vec2f& duv_dy);
// GPU bytes of a chain uploaded as RGBA8 (SRGB8_ALPHA8).
std::size_t albedo_chain_gpu_bytes(const std::vector<AlbedoAtlas>& chain);
// The atlas as an 8-bit sRGB PNG (atomically) and back; read_albedo_png throws slf::Error naming
// the file for anything but a square image.
void write_albedo_png(const std::filesystem::path& path, const AlbedoAtlas& atlas);
AlbedoAtlas read_albedo_png(const std::filesystem::path& path);
// Linear mean of each (side / width) x (side / height) block: the albedo at the SLF's texels,
// row-major width x height. side must be a multiple of both.
std::vector<Vec3f> albedo_at_atlas(const AlbedoAtlas& atlas, int width, int height);
// Bilinear lookup (texel centres at (i + 0.5) / side, clamped to the edge), linear RGB.
Vec3f sample_albedo(const AlbedoAtlas& atlas, const Vec2f& uv);
// The bilinear lookup of a width x height linear image (texel-major RGB), clamped to the edge.
Vec3f sample_linear_rgb(const std::vector<Vec3f>& image, int width, int height, const Vec2f& uv);

}  // namespace slf
