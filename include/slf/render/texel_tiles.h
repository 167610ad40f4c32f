// Tiles of the texel-space pass (docs/conventions.md, "Rendering"): the packed radiance atlas of
// every level cut into kTexelTileSize^2 tiles, each with bounds of the surface its texels are
// read for, so that a frame shades only the tiles a visible fragment can read.
//
// A fragment of triangle T at atlas uv reads level-l texels within one texel of uv * size / 2^l
// (bilinear; trilinear reads two levels); kTexelTileMargin texels more cover MSAA fragments
// whose centre lies just outside T. So a tile's texels are read only by fragments of the
// triangles whose uv footprint, grown by the margin, overlaps the tile, and only from the part
// of each such triangle that overlaps it (the triangle clipped in uv to the grown tile). From
// those parts each tile holds
//   - a bounding sphere (frustum test),
//   - the cone of their geometric normals (back-facing test: only where back faces are culled,
//     a closed mesh; GL culls by winding, which is the geometric normal's side of the eye),
//   - the largest and smallest world length of one level-0 texel over them (level-of-detail
//     tests: no fragment of a tile that is far and fine, or near and coarse, selects its level).
// Tiles no triangle reaches are not listed: no fragment ever reads them.
//
// Every test is conservative: a tile that any drawn fragment reads is kept (tested against the
// unculled pass, tests/render).
#pragma once

#include "slf/core/math.h"
#include "slf/render/camera.h"
#include "slf/render/texel_geometry.h"
#include "slf/scene/mesh.h"

#include <array>
#include <vector>

namespace slf {

inline constexpr int kTexelTileSize = 8;    // texels per side, every level
inline constexpr int kTexelTileMargin = 2;  // level texels around a triangle's uv footprint

struct TexelTile {
    std::array<int, 4> rect{};  // packed-atlas x, y, width, height
    int level = 0;
    Vec3f center = Vec3f::Zero();  // bounding sphere
    float radius = 0;
    Vec3f cone_axis = Vec3f::Zero();    // unit; normals n of the tile satisfy dot(n, axis) >= cone_cos
    float cone_cos = -1, cone_sin = 0;  // cone_cos <= 0: no cone (the facing test never culls)
    float max_texel_extent = 0;         // world length per level-0 texel, max over the tile's triangles (inf: degenerate uvs)
    float min_texel_extent = 0;         // the same, min (0: degenerate uvs)
};

struct TexelTiles {
    int tile_size = kTexelTileSize;
    std::vector<TexelTile> tiles;  // level by level, rows of tiles within a level
    std::size_t grid_tiles = 0;    // tiles of every level's grid, listed or not
};

// `packing` and the level sizes are those of the SLF drawn on `mesh` (pack_levels); atlas uv
// (u, v) is level-l texel (u * width0, v * height0) / 2^l.
TexelTiles compute_texel_tiles(const Mesh& mesh, const LevelPacking& packing, int tile_size = kTexelTileSize);

// Slack of the level-of-detail test, in levels: GL's lambda approximations (llvmpipe's rho is
// the largest derivative component, up to half a level below the Euclidean one; its fast
// log2), and derivatives of 2 x 2 pixel quads taken between helper pixels off the triangle
// (nearer to the eye than the tile's sphere only at grazing angles, where lambda is large).
inline constexpr float kLodSlack = 1.25f;
// Slack of the upper bound (coarse levels no fragment reaches): llvmpipe's lambda is at most the
// Euclidean one up to its fast log2; and the incidence below which no upper bound is taken.
inline constexpr float kLodUpperSlack = 0.5f;
inline constexpr float kMinBoundedCos = 0.05f;

// Per frame: which tiles the view can read.
class TileCuller {
public:
    // `levels`: the levels the frame's fragments use (lambda clamps to levels - 1); `lod_bias`
    // as SlfDrawSettings; `trilinear`: fragments blend two levels; `back_faces_culled`: the
    // mesh is drawn with back faces culled.
    TileCuller(const Mat4f& view_projection, const Vec3f& eye, const Vec2f& viewport, int levels, float lod_bias, bool trilinear,
               bool back_faces_culled);
    bool visible(const TexelTile& tile) const;
    bool in_frustum(const TexelTile& tile) const;
    bool back_facing(const TexelTile& tile) const;
    // Lower bound of any fragment's level of detail for the tile's texels (GL's lambda before clamping, bias included).
    float min_lambda(const TexelTile& tile) const;
    // Upper bound, from the widest pixel angle, the farthest point and the most grazing
    // incidence the tile's normal cone allows (infinite where it allows grazing).
    float max_lambda(const TexelTile& tile) const;

private:
    std::array<Eigen::Vector4f, 6> m_planes;  // normalised, inside >= 0
    Vec3f m_eye;
    float m_min_angle_per_pixel = 0;  // radians, the smallest angle between neighbouring pixel rays
    float m_max_angle_per_pixel = 0;  // and the largest
    int m_levels = 1;
    float m_lod_bias = 0;
    bool m_trilinear = false;
    bool m_back_faces_culled = false;
};

}  // namespace slf
