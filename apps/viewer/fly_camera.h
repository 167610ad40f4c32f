// The fly-through camera of slf view on a scene package: a position, a yaw about +z (degrees,
// from +x towards +y, as the orbit azimuth of slf/render/camera.h) and a pitch above the xy
// plane clamped to +-kMaxPitchDeg; no roll (up is +z). Moves in metres per second of frame time.
#pragma once

#include "pick.h"
#include "slf/render/camera.h"

#include <algorithm>
#include <cmath>

namespace slf::viewer {

inline constexpr float kMaxPitchDeg = 89.0f;

struct FlyCamera {
    Vec3f position{0, -3, 1};
    float yaw_deg = 90, pitch_deg = 0;
    float fov_y_deg = 60;
    float near_plane = 0.01f, far_plane = 100.0f;

    Vec3f forward() const {
        const float y = radians(yaw_deg), p = radians(pitch_deg);
        return {std::cos(p) * std::cos(y), std::cos(p) * std::sin(y), std::sin(p)};
    }
    // Horizontal, to the right of the view direction.
    Vec3f right() const {
        const float y = radians(yaw_deg);
        return {std::sin(y), -std::cos(y), 0};
    }

    Camera camera() const {
        Camera c = Camera::look_at(position, position + forward());
        c.fov_y_deg = fov_y_deg;
        c.near_plane = near_plane;
        c.far_plane = far_plane;
        return c;
    }

    // The fly state looking where `c` looks (its roll, if any, is dropped).
    static FlyCamera from_camera(const Camera& c) {
        FlyCamera f;
        f.position = c.eye;
        const Vec3f d = (c.target - c.eye).normalized();
        f.yaw_deg = degrees(std::atan2(d.y(), d.x()));
        f.pitch_deg = std::clamp(degrees(std::asin(std::clamp(d.z(), -1.0f, 1.0f))), -kMaxPitchDeg, kMaxPitchDeg);
        f.fov_y_deg = c.fov_y_deg;
        f.near_plane = c.near_plane;
        f.far_plane = c.far_plane;
        return f;
    }

    // Turns by the given angles (degrees); yaw wraps to (-180, 180], pitch is clamped.
    void look(float dyaw_deg, float dpitch_deg) {
        yaw_deg = std::remainder(yaw_deg + dyaw_deg, 360.0f);
        pitch_deg = std::clamp(pitch_deg + dpitch_deg, -kMaxPitchDeg, kMaxPitchDeg);
    }

    // Moves speed * dt metres along the unit direction of `input` (x: right, y: forward along
    // the view direction, z: world up); nothing when input is zero.
    void move(const Vec3f& input, float speed_m_per_s, float dt_s) {
        const Vec3f d = input.x() * right() + input.y() * forward() + input.z() * Vec3f::UnitZ();
        if (d.squaredNorm() < 1e-12f) return;
        position += d.normalized() * (speed_m_per_s * dt_s);
    }
};

// A camera that sees the whole box from outside: looking at its centre from the orbit angles
// (azimuth, elevation), at the distance where its bounding sphere fits the narrower field of
// view of a view with this aspect (width / height).
inline Camera fit_bounds(const Bounds& b, float fov_y_deg, float aspect, float azimuth_deg = -60, float elevation_deg = 25) {
    const Vec3f centre = b.empty() ? Vec3f::Zero() : b.centre();
    const float radius = b.empty() ? 1.0f : std::max(0.5f * (b.hi - b.lo).norm(), 1e-3f);
    const float half_y = radians(fov_y_deg) * 0.5f;
    const float half_x = std::atan(std::tan(half_y) * aspect);
    const float distance = radius / std::sin(std::min(half_x, half_y));
    Camera c = Camera::orbit(azimuth_deg, elevation_deg, distance, centre);
    c.fov_y_deg = fov_y_deg;
    c.far_plane = std::max(c.far_plane, 2.0f * (distance + radius));
    return c;
}

// fit_bounds() over the bounds of every mesh; when the ray from that eye to the centre first
// meets a back face (an interior seen from outside: a room's walls face inwards), the eye moves
// inside, to kInteriorFraction of the way from the centre to that surface, still looking at the
// centre.
inline constexpr float kInteriorFraction = 0.8f;
inline Camera fit_scene(const std::vector<const Mesh*>& meshes, float fov_y_deg, float aspect) {
    Bounds b;
    for (const Mesh* m : meshes)
        if (m) b.extend(mesh_bounds(*m));
    Camera c = fit_bounds(b, fov_y_deg, aspect);
    if (b.empty()) return c;
    const Vec3f to_centre = c.target - c.eye;
    const float distance = to_centre.norm();
    const auto hit = pick(meshes, Ray{c.eye, to_centre / distance}, distance);
    if (hit && !hit->front_facing) {
        const Vec3f eye = c.target - kInteriorFraction * (distance - hit->t) * (to_centre / distance);
        Camera inside = Camera::look_at(eye, c.target);
        inside.fov_y_deg = fov_y_deg;
        inside.far_plane = c.far_plane;
        return inside;
    }
    return c;
}

}  // namespace slf::viewer
