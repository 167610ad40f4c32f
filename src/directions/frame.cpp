#include "slf/directions/frame.h"

#include <cmath>

namespace slf {

Frame Frame::from_normal(const Vec3f& normal) {
    // Duff, Burgess, Christensen, Hery, Kensler, Liani, Villemin 2017,
    // "Building an Orthonormal Basis, Revisited", JCGT 6(1).
    Vec3f n = normal.normalized();
    float sign = std::copysign(1.0f, n.z());
    float a = -1.0f / (sign + n.z());
    float b = n.x() * n.y() * a;
    Frame f;
    f.t = Vec3f(1.0f + sign * n.x() * n.x() * a, sign * b, -sign * n.x());
    f.b = Vec3f(b, sign + n.y() * n.y() * a, -n.y());
    f.n = n;
    return f;
}

Frame Frame::from_normal_tangent(const Vec3f& normal, const Vec3f& tangent) {
    Vec3f n = normal.normalized();
    Vec3f t = tangent - n * n.dot(tangent);
    float len = t.norm();
    if (!(len > 1e-6f)) return from_normal(n);
    Frame f;
    f.n = n;
    f.t = t / len;
    f.b = n.cross(f.t);
    return f;
}

float theta_of(const Vec3f& d) { return std::acos(std::clamp(d.z(), -1.0f, 1.0f)); }

float phi_of(const Vec3f& d) {
    float p = std::atan2(d.y(), d.x());
    return p < 0 ? p + 2 * kPi : p;
}

Vec3f direction_from_angles(float theta, float phi) {
    float s = std::sin(theta);
    return {s * std::cos(phi), s * std::sin(phi), std::cos(theta)};
}

}  // namespace slf
