// Where each texel of a compressed SLF's atlas lies on its mesh, for texel-space shading
// (docs/conventions.md, "Rendering"): for every level, in the packed level layout the renderer
// uploads (level 0 at the origin, levels >= 1 stacked to its right), the surface point and the
// local frame of each texel.
//
// Level 0 is the atlas rasterisation of scene/atlas.h at the SLF's resolution: a texel whose
// centre lies on a triangle has that point's position and Frame::from_normal_tangent frame, the
// frame the bake used. A level-l texel covers level-0 texels [x 2^l, (x+1) 2^l) x [y 2^l, ...)
// as the compressed mip levels do: it holds the mean position of the covered texels that have a
// surface point, and the frame of their mean normal and tangent. Texels without one within
// kTexelGeometryRings of one that has are filled from their neighbours (the chart gutter,
// which bilinear lookups at chart borders read); the rest stay undefined.
// No GL here: the CPU reference renderer uses the same geometry.
#pragma once

#include "slf/compress/compressed_slf.h"
#include "slf/directions/frame.h"
#include "slf/scene/mesh.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace slf {

// Placement of each level in the packed atlas of the cluster, weight and shaded textures.
struct LevelPacking {
    int width = 0, height = 0;  // of the packed atlas
    std::vector<std::array<int, 2>> origin, size;
};
LevelPacking pack_levels(const CompressedSlf& slfc);

inline constexpr int kTexelGeometryRings = 4;

struct TexelGeometry {
    LevelPacking packing;
    // Packed-atlas texel p = y * packing.width + x, 4 floats each: position (xyz, w = 1 where
    // the texel is defined, 0 elsewhere), unit normal (xyz, 0), unit tangent (xyz, 0).
    std::vector<float> position, normal, tangent;

    bool defined(int x, int y) const { return position[index(x, y) * 4 + 3] > 0.5f; }
    Vec3f position_at(int x, int y) const { return at(position, x, y); }
    Frame frame_at(int x, int y) const;
    std::size_t index(int x, int y) const {
        return static_cast<std::size_t>(y) * static_cast<std::size_t>(packing.width) + static_cast<std::size_t>(x);
    }

private:
    Vec3f at(const std::vector<float>& v, int x, int y) const {
        const float* p = &v[index(x, y) * 4];
        return {p[0], p[1], p[2]};
    }
};

// The geometry of every level of `slfc` on `mesh` (prepared for rendering: uvs, normals,
// tangents). Throws slf::Error(where, ...) when the mesh's charts overlap in the atlas (a texel
// would lie at two surface points).
TexelGeometry compute_texel_geometry(const Mesh& mesh, const CompressedSlf& slfc, const std::string& where);

}  // namespace slf
