// Local shading frames (docs/conventions.md, "Local frame").
//
// A frame is the orthonormal basis (t, b, n): t = tangent along increasing atlas u, b = n x t,
// n = shading normal. Local coordinates are (x, y, z) = (dot(v, t), dot(v, b), dot(v, n)), so
// the upper hemisphere is z >= 0. The bake, the generator and the renderer all use this frame.
#pragma once

#include "slf/core/math.h"

namespace slf {

struct Frame {
    Vec3f t{1, 0, 0};
    Vec3f b{0, 1, 0};
    Vec3f n{0, 0, 1};

    // Frame from a normal and an approximate tangent (Gram-Schmidt). If the tangent is parallel
    // to the normal, an arbitrary orthogonal tangent is chosen (Duff et al. 2017).
    static Frame from_normal_tangent(const Vec3f& normal, const Vec3f& tangent);
    // Frame from a normal only (Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
    static Frame from_normal(const Vec3f& normal);

    Vec3f to_local(const Vec3f& world) const { return {world.dot(t), world.dot(b), world.dot(n)}; }
    Vec3f to_world(const Vec3f& local) const { return local.x() * t + local.y() * b + local.z() * n; }
};

// Spherical angles of a local direction: theta from +z in [0, pi], phi from +x towards +y in
// [0, 2 pi).
float theta_of(const Vec3f& dir_local);
float phi_of(const Vec3f& dir_local);
Vec3f direction_from_angles(float theta, float phi);

}  // namespace slf
