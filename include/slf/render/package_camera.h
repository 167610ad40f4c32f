// The camera of a scene package (slf/package_format/manifest.h) as `slf render`, `slf view` and
// `osgslf_render` choose it. No GL here: OpenSceneGraph programs include it after OSG's GL headers.
#pragma once

#include "slf/package_format/manifest.h"
#include "slf/render/camera.h"

#include <string>

namespace slf {

// --camera for a package: a camera of the manifest by name ("NAME" or "scene:NAME"), else the
// spellings of Camera::parse (orbit:, look-at:). Throws slf::Error listing the package's cameras.
Camera package_camera(const PackageManifest& manifest, const std::string& spec);
// The camera of a package without --camera: its first camera, orbit 30, 20, 3 when it has none.
Camera default_package_camera(const PackageManifest& manifest);
// Any size: the far plane moved out to hold the scene's bounding sphere (centre: the box's centre,
// radius: half its diagonal) seen from the eye, 2 (distance + radius), never nearer than the
// camera's own; the near plane raised to far / 1e5 when that is farther than its own (depth
// precision). A scene within 100 m keeps the default planes.
void fit_clip_planes(Camera& camera, const Vec3f& bounds_min, const Vec3f& bounds_max);

}  // namespace slf
