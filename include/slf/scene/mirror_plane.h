// The plane of a flat mesh: what makes an object a planar mirror that the renderers reflect the
// scene in (slf/render/planar_mirror.h, docs/conventions.md "Planar mirrors").
#pragma once

#include "slf/core/math.h"

#include <optional>

namespace slf {

struct Mesh;
using Vec4f = Eigen::Vector4f;

// How far a mesh may stray from a plane and still be a planar mirror: vertices within
// kMirrorPlaneTolerance of the mesh's bounding-box diagonal of the plane, and every triangle's
// normal within kMirrorNormalCos of the plane's.
inline constexpr float kMirrorPlaneTolerance = 1e-4f;
inline constexpr float kMirrorNormalCos = 0.9998f;  // about 1.1 degrees

// The plane of a flat mesh, its normal on the side its triangles face (counter-clockwise), or
// none when the mesh is not flat within the tolerances above, faces both ways or has no area.
std::optional<Vec4f> fit_mirror_plane(const Mesh& mesh);

}  // namespace slf
