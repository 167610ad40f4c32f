// Picking for slf view: the ray through a pixel of a camera, and the nearest triangle of a set of
// meshes it hits (CPU ray cast; the meshes of a scene package are small). Pure functions over
// the meshes and the camera, so that tests call them without a window or GL context.
//
// T. Möller, B. Trumbore 1997, "Fast, Minimum Storage Ray-Triangle Intersection", Journal of
// Graphics Tools 2(1).
#pragma once

#include "slf/render/camera.h"
#include "slf/scene/mesh.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

namespace slf::viewer {

struct Ray {
    Vec3f origin = Vec3f::Zero();
    Vec3f dir = Vec3f::UnitX();  // unit
};

// The ray from the camera's eye through the centre of pixel (x, y) of a width x height view,
// pixel coordinates with the origin at the top-left corner (GLFW cursor and image order); the
// same pinhole model as Camera::view_projection(width / height).
inline Ray camera_ray(const Camera& camera, float x, float y, float width, float height) {
    const Vec3f f = (camera.target - camera.eye).normalized();
    const Vec3f s = f.cross(camera.up).normalized();
    const Vec3f u = s.cross(f);
    const float tan_half = std::tan(radians(camera.fov_y_deg) * 0.5f);
    const float aspect = width / height;
    const float ndc_x = 2.0f * x / width - 1.0f;
    const float ndc_y = 1.0f - 2.0f * y / height;
    Ray r;
    r.origin = camera.eye;
    r.dir = (f + ndc_x * tan_half * aspect * s + ndc_y * tan_half * u).normalized();
    return r;
}

// Möller–Trumbore: the distance t > t_min along the ray to triangle (a, b, c), both faces.
inline std::optional<float> intersect_triangle(const Ray& ray, const Vec3f& a, const Vec3f& b, const Vec3f& c, float t_min = 1e-6f) {
    constexpr float kParallel = 1e-12f;
    const Vec3f e1 = b - a, e2 = c - a;
    const Vec3f p = ray.dir.cross(e2);
    const float det = e1.dot(p);
    if (std::abs(det) < kParallel) return std::nullopt;
    const float inv = 1.0f / det;
    const Vec3f s = ray.origin - a;
    const float u = s.dot(p) * inv;
    if (u < 0.0f || u > 1.0f) return std::nullopt;
    const Vec3f q = s.cross(e1);
    const float v = ray.dir.dot(q) * inv;
    if (v < 0.0f || u + v > 1.0f) return std::nullopt;
    const float t = e2.dot(q) * inv;
    if (!(t > t_min)) return std::nullopt;
    return t;
}

// Axis-aligned bounds of a mesh (empty: lo > hi).
struct Bounds {
    Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::max());
    Vec3f hi = Vec3f::Constant(std::numeric_limits<float>::lowest());
    bool empty() const { return (lo.array() > hi.array()).any(); }
    void extend(const Vec3f& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); }
    void extend(const Bounds& b) {
        if (!b.empty()) extend(b.lo), extend(b.hi);
    }
    Vec3f centre() const { return 0.5f * (lo + hi); }
};

inline Bounds mesh_bounds(const Mesh& mesh) {
    Bounds b;
    for (const Vec3f& p : mesh.positions) b.extend(p);
    return b;
}

// Slab test: whether the ray meets the box at some t in (0, t_max).
inline bool ray_hits_bounds(const Ray& ray, const Bounds& b, float t_max) {
    if (b.empty()) return false;
    float t0 = 0, t1 = t_max;
    constexpr float kSlack = 1e-5f;  // relative padding: triangles lying in a face of the box
    const Vec3f pad = kSlack * (b.hi - b.lo).cwiseAbs() + Vec3f::Constant(kSlack);
    for (int k = 0; k < 3; ++k) {
        const float lo = b.lo[k] - pad[k], hi = b.hi[k] + pad[k];
        if (std::abs(ray.dir[k]) < 1e-12f) {
            if (ray.origin[k] < lo || ray.origin[k] > hi) return false;
            continue;
        }
        const float inv = 1.0f / ray.dir[k];
        float ta = (lo - ray.origin[k]) * inv, tb = (hi - ray.origin[k]) * inv;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        if (t0 > t1) return false;
    }
    return true;
}

struct PickHit {
    int mesh = -1;             // index into the meshes given to pick()
    std::size_t triangle = 0;  // index into that mesh's triangles
    float t = 0;               // distance along the (unit) ray
    Vec3f position = Vec3f::Zero();
    Vec3f normal = Vec3f::UnitZ();  // geometric normal of the triangle (winding order)
    bool front_facing = true;       // the ray arrives on the side the normal points to
};

// The nearest hit of the ray over every triangle of every mesh (null entries are skipped), or
// nothing when the ray leaves the scene.
inline std::optional<PickHit> pick(const std::vector<const Mesh*>& meshes, const Ray& ray,
                                   float t_max = std::numeric_limits<float>::max()) {
    std::optional<PickHit> best;
    float nearest = t_max;
    for (std::size_t m = 0; m < meshes.size(); ++m) {
        const Mesh* mesh = meshes[m];
        if (!mesh || !ray_hits_bounds(ray, mesh_bounds(*mesh), nearest)) continue;
        for (std::size_t i = 0; i < mesh->triangles.size(); ++i) {
            const auto& tri = mesh->triangles[i];
            const auto t = intersect_triangle(ray, mesh->positions[tri[0]], mesh->positions[tri[1]], mesh->positions[tri[2]]);
            if (!t || *t >= nearest) continue;
            nearest = *t;
            PickHit h;
            h.mesh = static_cast<int>(m);
            h.triangle = i;
            h.t = *t;
            h.position = ray.origin + *t * ray.dir;
            const Vec3f n = (mesh->positions[tri[1]] - mesh->positions[tri[0]]).cross(mesh->positions[tri[2]] - mesh->positions[tri[0]]);
            h.normal = n.normalized();
            h.front_facing = h.normal.dot(ray.dir) < 0;
            best = h;
        }
    }
    return best;
}

}  // namespace slf::viewer
