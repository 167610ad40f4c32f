// UV atlas rasterisation: for each texel of a W x H atlas the surface point its centre maps to.
//
// Conventions as SurfaceLightField (docs/conventions.md, "Atlas"): texel (x, y) has its centre at
// uv ((x + 0.5) / W, (y + 0.5) / H), v growing with the row index. A texel is valid when its
// centre lies in a triangle of the atlas (within kEdgeTolerance, in barycentric units); its
// position, shading normal and tangent are interpolated barycentrically and its frame is
// Frame::from_normal_tangent(normal, tangent), the frame the renderer builds per fragment.
// Invalid texels within kGutterTexels of a valid one are the gutter: the SLF keeps zeros there,
// and dilate_gutter() fills a copy for filtering (mip levels, bilinear lookups at chart edges).
#pragma once

#include "slf/directions/frame.h"
#include "slf/scene/mesh.h"

#include <cstdint>
#include <string>
#include <vector>

namespace slf {

struct AtlasTexel {
    Vec3f position = Vec3f::Zero();
    Vec3f geometric_normal = Vec3f::UnitZ();
    Frame frame;
    std::uint32_t triangle = 0;
    Vec2f material_uv = Vec2f::Zero();  // the texel centre's material uv (Mesh::material_uvs), when the mesh has them
    // The material uvs' tangent there (Mesh::material_tangents, interpolated, w the bitangent's
    // sign), when the mesh has them: a normal map's frame.
    Vec4f material_tangent = Vec4f(1, 0, 0, 1);
};

struct AtlasSampling {
    int width = 0, height = 0;
    std::vector<AtlasTexel> texels;    // W * H, row-major (texel = y * W + x)
    std::vector<std::uint8_t> valid;   // 1 where the texel centre lies on the surface
    std::vector<std::uint8_t> gutter;  // 1 for invalid texels within kGutterTexels of a valid one

    std::size_t valid_count() const;
    std::size_t texel_count() const { return texels.size(); }
};

inline constexpr float kEdgeTolerance = 1e-5f;    // barycentric slack: shared edges stay covered
inline constexpr float kOverlapInterior = 1e-3f;  // both triangles this far inside: an overlap
inline constexpr int kGutterTexels = 2;
inline constexpr int kOverlapCheckSize = 1024;  // atlas resolution of validate_atlas()

// Rasterises the atlas of `mesh` (which must have uvs). Throws slf::Error(where, ...) when two
// triangles cover the same texel centre (overlapping charts).
AtlasSampling sample_atlas(const Mesh& mesh, int width, int height, const std::string& where = "atlas");

// Checks that a mesh can carry an SLF: it has uvs, every uv lies in [0, 1]^2 (within
// kEdgeTolerance) and no two triangles overlap in the atlas (tested at kOverlapCheckSize^2).
// Throws slf::Error(where, ...) naming the first problem.
void validate_atlas(const Mesh& mesh, const std::string& where);

// World distance between neighbouring texels of a W x H atlas: the median over horizontally
// adjacent valid pairs and the median over vertically adjacent ones, the larger of the two
// (texels may be longer one way than the other; pairs across a chart border are too rare to move
// a median). 0 when no two valid texels are adjacent.
float median_texel_spacing(int width, int height, const std::vector<Vec3f>& positions, const std::vector<std::uint8_t>& valid);
float median_texel_spacing(const AtlasSampling& atlas);

// Fills gutter values from their valid (or already filled) neighbours, ring by ring, up to
// `rings` texels out (stopping early once a ring fills nothing): each filled texel is the mean of
// its filled 8-neighbours. data holds W * H * stride floats, texel-major. `fillable`, when given,
// limits the texels that may be filled (the others are left as they are and never become sources).
void dilate_gutter(float* data, std::size_t stride, int width, int height, const std::vector<std::uint8_t>& valid,
                   int rings = kGutterTexels, const std::vector<std::uint8_t>* fillable = nullptr);

}  // namespace slf
