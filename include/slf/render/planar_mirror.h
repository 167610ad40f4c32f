// Planar mirrors drawn at render time (docs/conventions.md, "Planar mirrors"): a flat object whose
// material has a perfect-mirror fraction m keeps only its non-mirror reflection in its SLF, and
// the renderer adds m times the scene seen in the mirror, drawn from the reflected viewpoint into
// a texture of the frame's size, up to a recursion depth; past the depth the mirror shows m times
// a constant, its mean reflected radiance (measured by slf precompute).
#pragma once

#include "slf/core/math.h"
#include "slf/scene/mirror_plane.h"

namespace slf {

using Mat4f = Eigen::Matrix4f;

struct PlanarMirror {
    // (n, d) with n the unit normal on the mirror's reflecting side: n . x + d = 0 on the mirror,
    // > 0 in front of it.
    Vec4f plane = Vec4f(0, 0, 1, 0);
    float fraction = 0;                            // the material's perfect-mirror fraction, in (0, 1]
    Vec3f mean_reflected = Vec3f::Zero();          // what stands in for the reflection past the depth
    Vec3f lo = Vec3f::Zero(), hi = Vec3f::Zero();  // the mirror mesh's bounds
};

// A curved mirror drawn at render time (docs/conventions.md, "Reflection probes"): its SLF holds
// the non-mirror part, and the renderer adds fraction x a cube map of the scene seen from
// `centre` (without the object), looked up along the view direction reflected about the normal.
struct MirrorProbe {
    Vec3f centre = Vec3f::Zero();
    float fraction = 0;
    Vec3f mean_reflected = Vec3f::Zero();  // past the reflection depth (depth 0)
};

// The cube map's side in texels, and the view of its face `face` (GL's order +x, -x, +y, -y, +z,
// -z) from `centre`: a 90-degree square frustum whose NDC (x, y) is the face's (s, t) * 2 - 1, so
// that the face drawn into a framebuffer (row 0 at t = 0) is the face's image as
// texture(samplerCube, direction) reads it (the GL 4.5 spec's table 8.19).
inline constexpr int kProbeSide = 256;
Mat4f probe_face_view_projection(const Vec3f& centre, int face, float near_plane, float far_plane);

// Reflection through the plane (n, d): x -> x - 2 (n . x + d) n, as a 4 x 4 matrix.
Mat4f reflection_matrix(const Vec4f& plane);

// The maximum reflection depth: nested reflections drawn (the mirror in the mirror in ...).
inline constexpr int kMaxReflectionDepth = 8;
inline constexpr int kDefaultReflectionDepth = 2;

}  // namespace slf
