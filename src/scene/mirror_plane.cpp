#include "slf/scene/mirror_plane.h"

#include "slf/scene/mesh.h"

#include <cmath>

namespace slf {

std::optional<Vec4f> fit_mirror_plane(const Mesh& mesh) {
    if (mesh.triangles.empty() || mesh.positions.empty()) return std::nullopt;
    // The area-weighted normal (double: a large flat mesh of many triangles) and centroid.
    Eigen::Vector3d n = Eigen::Vector3d::Zero(), c = Eigen::Vector3d::Zero();
    double area = 0;
    for (const auto& t : mesh.triangles) {
        const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>(), b = mesh.positions[t[1]].cast<double>(),
                              e = mesh.positions[t[2]].cast<double>();
        const Eigen::Vector3d cross = (b - a).cross(e - a);
        const double twice = cross.norm();
        n += cross;
        c += twice * (a + b + e) / 3.0;
        area += twice;
    }
    if (!(area > 0) || !(n.norm() > 0)) return std::nullopt;
    n.normalize();
    c /= area;
    Eigen::Vector3d lo = mesh.positions[0].cast<double>(), hi = lo;
    for (const Vec3f& p : mesh.positions) lo = lo.cwiseMin(p.cast<double>()), hi = hi.cwiseMax(p.cast<double>());
    const double tolerance = kMirrorPlaneTolerance * (hi - lo).norm();
    const double d = -n.dot(c);
    for (const auto& t : mesh.triangles)
        for (std::uint32_t i : t)
            if (std::abs(n.dot(mesh.positions[i].cast<double>()) + d) > tolerance) return std::nullopt;
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
        const auto& t = mesh.triangles[i];
        const Eigen::Vector3d cross = (mesh.positions[t[1]] - mesh.positions[t[0]])
                                          .cast<double>()
                                          .cross((mesh.positions[t[2]] - mesh.positions[t[0]]).cast<double>());
        if (cross.norm() == 0) continue;  // degenerate: no facing
        if (cross.normalized().dot(n) < kMirrorNormalCos) return std::nullopt;
    }
    return Vec4f(static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z()), static_cast<float>(d));
}

}  // namespace slf
