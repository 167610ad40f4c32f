// CPU reference renderer: a scan-converting rasteriser with a z-buffer and perspective-correct
// interpolation that computes, per pixel centre, the same quantities as the GLSL shaders (local
// frame, parabolic coordinates, level of detail, spatial filter, local-PCA reconstruction).
// No MSAA and no near-plane clipping: triangles with a vertex behind the near plane are skipped.
// Rows of the returned images are top first, like HdrFramebuffer::read().
#pragma once

#include "slf/compress/compressed_slf.h"
#include "slf/directions/frame.h"
#include "slf/render/camera.h"
#include "slf/render/render_settings.h"
#include "slf/render/texel_geometry.h"
#include "slf/scene/albedo_atlas.h"
#include "slf/scene/mesh.h"
#include "slf/slf/exr_io.h"

#include <array>
#include <functional>

namespace slf {

// Bilinear lookup of an N x N RGB parabolic map layer (GL LINEAR, CLAMP_TO_EDGE).
Vec3f sample_parabolic_bilinear(const float* layer, int n, const Vec2f& map_uv);

// Radiance of texel (x, y) of `level` towards parabolic coordinates `map_uv`.
Vec3f reconstruct_texel(const CompressedSlf& slfc, int level, int x, int y, const Vec2f& map_uv);

// Radiance of texel (x, y) of a level.
using TexelRadiance = std::function<Vec3f(int level, int x, int y)>;

// The shader's spatial filter: radiance at atlas uv for level of detail lambda (already biased
// and clamped to [0, levels - 1]), blending the texel radiances `texel` gives.
Vec3f filter_radiance(const CompressedSlf& slfc, const Vec2f& uv, float lambda, SpatialFilter filter, const TexelRadiance& texel);
// Fragment shading: every texel reconstructed towards the same parabolic coordinates map_uv.
Vec3f filter_radiance(const CompressedSlf& slfc, const Vec2f& uv, float lambda, const Vec2f& map_uv, SpatialFilter filter);

// Texel shading (shaders/slf_texel.frag): the radiance of texel (x, y) of `level` towards `eye`
// from the texel's surface point; zero where the texel geometry is undefined.
Vec3f texel_space_radiance(const CompressedSlf& slfc, const TexelGeometry& geometry, const Vec3f& eye, int level, int x, int y);

// What a shading callback gets per covered pixel.
struct ShadePoint {
    int x = 0, y = 0;      // pixel, rows top first
    Vec3f position;        // interpolated world position
    Frame frame;           // from the interpolated normal and tangent
    Vec2f uv;              // atlas coordinates
    Vec2f duv_dx, duv_dy;  // uv derivatives per pixel
    Vec3f dir_local;       // unit direction towards the eye in `frame`
};

// Rasterises `mesh` (prepared: uvs, normals, tangents) and calls shade() for each covered pixel
// (in parallel; shade must be thread-safe). Uncovered pixels are (0, 0, 0, 0), covered ones
// have alpha 1.
RgbaImage render_reference_with(const Mesh& mesh, const Camera& camera, int width, int height,
                                const std::function<Vec3f(const ShadePoint&)>& shade);

// The SLF image the GPU renderer draws, computed on the CPU (either shading space). Texel
// shading uses `geometry` (compute_texel_geometry(mesh, slfc)); when null it is computed here.
// `albedo` (SlfMaterial::set_albedo_detail's mip chain; null: none): the filtered SLF is multiplied
// per pixel by the albedo detail ratio (albedo_ratio()) with AlbedoDetail::Full; with `diffuse`
// (diffuse_at_levels()) only the diffuse part of it is (apply_albedo_detail()).
RgbaImage render_reference(const Mesh& mesh, const CompressedSlf& slfc, const Camera& camera, int width, int height,
                           const SlfDrawSettings& settings = {}, const TexelGeometry* geometry = nullptr,
                           const std::vector<AlbedoAtlas>* albedo = nullptr, const AlbedoLevels* diffuse = nullptr);

// The albedo at atlas resolution of every level of an SLF whose level sizes are `level_sizes`
// (level 0 the atlas): level 0 the detail atlas box-filtered to its texels (albedo_at_atlas),
// level l texel (x, y) the mean of the level-0 texels [x 2^l, (x + 1) 2^l) x [y 2^l, (y + 1) 2^l)
// inside the atlas; row-major per level, linear RGB.
AlbedoLevels albedo_at_levels(const AlbedoAtlas& detail, const std::vector<std::array<int, 2>>& level_sizes);
// The same means of any level-0 image (W x H, row-major) over the levels.
AlbedoLevels means_at_levels(const std::vector<Vec3f>& base, const std::vector<std::array<int, 2>>& level_sizes);
// The diffuse radiance of every level of `slfc`: at level 0 a texel's diffuse share (`share`,
// W x H, the package's) times its view-mean radiance (the mean of its reconstruction over the
// SLF's directions, at least 0); the other levels the means of that (means_at_levels), as A_lo's.
AlbedoLevels diffuse_at_levels(const CompressedSlf& slfc, const std::vector<Vec3f>& share);
// The albedo detail at a pixel (shaders/slf.frag, SLF_ALBEDO): L the filtered SLF, ratio
// albedo_ratio()'s; without the diffuse radiance D (filtered as L is) L x ratio, with it
// L + min(D, L) (ratio - 1): only the diffuse part scaled, the rest (gloss, mirror) as filtered.
Vec3f apply_albedo_detail(const Vec3f& radiance, const Vec3f& ratio, const Vec3f* filtered_diffuse);
std::vector<std::array<int, 2>> level_sizes_of(const CompressedSlf& slfc);

// The detail ratio at a pixel (shaders/slf.frag, SLF_ALBEDO): the chain filtered over the pixel's
// footprint (sample_albedo_footprint), over max(kAlbedoRatioFloor, A_lo filtered as the SLF is:
// `filtered_lo`).
Vec3f albedo_ratio(const std::vector<AlbedoAtlas>& chain, const Vec3f& filtered_lo, const Vec2f& uv, const Vec2f& duv_dx,
                   const Vec2f& duv_dy);

// The level of detail (render_settings.h) for uv derivatives on an atlas of the given size.
float level_of_detail(const Vec2f& duv_dx, const Vec2f& duv_dy, int atlas_width, int atlas_height, float bias, int levels);

}  // namespace slf
