#include "slf/render/camera.h"

#include "slf/core/error.h"
#include "slf/scene/scene.h"

#include <cmath>
#include <sstream>
#include <vector>

namespace slf {

Camera Camera::orbit(float azimuth_deg, float elevation_deg, float distance, const Vec3f& target) {
    const float az = radians(azimuth_deg), el = radians(elevation_deg);
    Camera c;
    c.target = target;
    c.eye = target + distance * Vec3f(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    // Straight above or below: up is the horizontal direction the orbit came from.
    if (std::abs(std::cos(el)) < 1e-4f) c.up = (el > 0 ? -1.0f : 1.0f) * Vec3f(std::cos(az), std::sin(az), 0);
    return c;
}

Camera::OrbitAngles Camera::orbit_angles() const {
    const Vec3f off = eye - target;
    OrbitAngles a;
    a.distance = off.norm();
    a.elevation_deg = degrees(std::asin(std::clamp(off.z() / a.distance, -1.0f, 1.0f)));
    a.azimuth_deg = degrees(std::atan2(off.y(), off.x()));
    return a;
}

Camera Camera::look_at(const Vec3f& eye, const Vec3f& target) {
    Camera c;
    c.eye = eye;
    c.target = target;
    const Vec3f f = (target - eye).normalized();
    if (std::abs(f.dot(c.up)) > 0.9999f) c.up = Vec3f(0, 1, 0);
    return c;
}

Camera Camera::from_scene(const SceneCamera& sc) {
    Camera c = look_at(sc.position, sc.look_at);
    c.up = sc.up;
    c.fov_y_deg = sc.fov_deg;
    return c;
}

Camera Camera::parse(const std::string& spec, const std::string& where) {
    const auto colon = spec.find(':');
    const std::string kind = spec.substr(0, colon);
    std::vector<float> v;
    if (colon != std::string::npos) {
        std::stringstream ss(spec.substr(colon + 1));
        for (std::string item; std::getline(ss, item, ',');) {
            try {
                std::size_t used = 0;
                v.push_back(std::stof(item, &used));
                if (used != item.size()) throw std::invalid_argument(item);
            } catch (const std::exception&) {
                throw Error(where, "comma-separated numbers", "'" + item + "' in '" + spec + "'");
            }
        }
    }
    for (float x : v)
        if (!std::isfinite(x)) throw Error(where, "finite numbers", spec);
    if (kind == "orbit" && (v.size() == 3 || v.size() == 6)) {
        if (!(v[2] > 0)) throw Error(where, "a positive orbit distance", spec);
        return orbit(v[0], v[1], v[2], v.size() == 6 ? Vec3f(v[3], v[4], v[5]) : Vec3f::Zero());
    }
    if (kind == "look-at" && v.size() == 6) {
        const Vec3f e(v[0], v[1], v[2]), t(v[3], v[4], v[5]);
        if ((e - t).norm() < 1e-6f) throw Error(where, "an eye distinct from the target", spec);
        return look_at(e, t);
    }
    throw Error(where, "orbit:AZ,EL,DIST[,TX,TY,TZ] or look-at:EX,EY,EZ,TX,TY,TZ", "'" + spec + "'");
}

Mat4f Camera::view() const {
    const Vec3f f = (target - eye).normalized();
    const Vec3f s = f.cross(up).normalized();
    const Vec3f u = s.cross(f);
    Mat4f m = Mat4f::Identity();
    m.block<1, 3>(0, 0) = s.transpose();
    m.block<1, 3>(1, 0) = u.transpose();
    m.block<1, 3>(2, 0) = -f.transpose();
    m(0, 3) = -s.dot(eye);
    m(1, 3) = -u.dot(eye);
    m(2, 3) = f.dot(eye);
    return m;
}

Mat4f Camera::projection(float aspect) const {
    const float t = 1.0f / std::tan(radians(fov_y_deg) * 0.5f);
    Mat4f m = Mat4f::Zero();
    m(0, 0) = t / aspect;
    m(1, 1) = t;
    m(2, 2) = (far_plane + near_plane) / (near_plane - far_plane);
    m(2, 3) = 2.0f * far_plane * near_plane / (near_plane - far_plane);
    m(3, 2) = -1.0f;
    return m;
}

}  // namespace slf
