#include "slf/render/package_camera.h"

#include "slf/core/error.h"

#include <algorithm>

namespace slf {

Camera default_package_camera(const PackageManifest& m) {
    return m.cameras.empty() ? Camera::orbit(30, 20, 3) : Camera::from_scene(m.cameras.front());
}

void fit_clip_planes(Camera& camera, const Vec3f& lo, const Vec3f& hi) {
    if (!(lo.array() <= hi.array()).all() || !lo.allFinite() || !hi.allFinite()) return;
    const Vec3f centre = 0.5f * (lo + hi);
    const float radius = 0.5f * (hi - lo).norm(), distance = (camera.eye - centre).norm();
    camera.far_plane = std::max(camera.far_plane, 2 * (distance + radius));
    camera.near_plane = std::max(camera.near_plane, camera.far_plane * 1e-5f);
}

Camera package_camera(const PackageManifest& m, const std::string& spec) {
    const std::string name = spec.rfind("scene:", 0) == 0 ? spec.substr(6) : spec;
    if (name.find(':') != std::string::npos) return Camera::parse(spec, "--camera");
    std::string names;
    for (const SceneCamera& c : m.cameras) {
        if (c.name == name) return Camera::from_scene(c);
        names += (names.empty() ? "" : ", ") + c.name;
    }
    throw Error("--camera",
                fmt::format("a camera of {} (one of: {}) or orbit:/look-at:", m.folder.string(), names.empty() ? "none" : names),
                "'" + spec + "'");
}

}  // namespace slf
