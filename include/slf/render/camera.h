// A pinhole camera looking at the scene, and its OpenGL matrices.
//
// Spellings on the command line:
//   orbit:AZ,EL,DIST[,TX,TY,TZ]   azimuth about +z from +x towards +y and elevation above the
//                                 xy plane, in degrees, at DIST from the target (default origin)
//   look-at:EX,EY,EZ,TX,TY,TZ     eye and target; up is +z
// World space is z-up, as in the scene module (docs/conventions.md, "Rendering").
#pragma once

#include "slf/core/math.h"

#include <string>

namespace slf {

struct SceneCamera;

using Mat4f = Eigen::Matrix4f;

struct Camera {
    Vec3f eye{0, 0, 3};
    Vec3f target{0, 0, 0};
    Vec3f up{0, 0, 1};
    float fov_y_deg = 40.0f;
    float near_plane = 0.01f;
    float far_plane = 100.0f;

    static Camera orbit(float azimuth_deg, float elevation_deg, float distance, const Vec3f& target = Vec3f::Zero());
    static Camera look_at(const Vec3f& eye, const Vec3f& target);
    // A scene's (or a package's) named camera: its position, target, up and vertical fov.
    static Camera from_scene(const SceneCamera& camera);

    // The orbit parameters of this camera about its target (the inverse of orbit()).
    struct OrbitAngles {
        float azimuth_deg = 0, elevation_deg = 0, distance = 1;
    };
    OrbitAngles orbit_angles() const;
    // Throws slf::Error(where, ...) on a bad spelling.
    static Camera parse(const std::string& spec, const std::string& where);

    Mat4f view() const;                    // world -> eye
    Mat4f projection(float aspect) const;  // eye -> clip, OpenGL depth [-1, 1]
    Mat4f view_projection(float aspect) const { return projection(aspect) * view(); }
};

}  // namespace slf
