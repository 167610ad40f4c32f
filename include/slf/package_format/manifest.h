// Scene package manifests (.slfscene): a whole scene precomputed, every SLF object with its compressed SLF,
// in one folder that `slf render` and `slf view` open (normative layout: docs/file-formats.md,
// "Scene packages"):
//
//   ROOM.slfscene/
//     scene.json            the manifest (PackageManifest): objects, meshes, .slfc files,
//                           surfaces without an SLF, quad emitters, cameras, environment
//     meshes/NAME.obj       world-space meshes with their atlas uvs (one per object or surface)
//     objects/NAME.slfc     the compressed outgoing SLF of each object
//     objects/NAME.albedo.png  a textured object's albedo detail atlas (8-bit sRGB, square, the
//                           SLF atlas's side x a power of two; slf/scene/albedo_atlas.h)
//     objects/NAME.share.exr   its diffuse share (the SLF atlas's W x H, RGBA HALF: per channel
//                           the Lambertian term's share of each texel's view-mean radiance)
//     cache/NAME.li.exr     the incoming SLF of each BTF object (for `slf swap --object`)
//
// precompute_scene() writes the package in a sibling folder `.ROOM.slfscene.partial` and renames
// it into place when every object is done, so a package is never half-written under its name; a
// killed run resumes from the partial folder (finished objects are kept, a bake in progress
// resumes from its checkpoint).
#pragma once

#include "slf/core/math.h"
#include "slf/scene/mirror_plane.h"
#include "slf/scene/scene.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace slf {

struct PackageObject {
    std::string name;
    std::filesystem::path mesh;  // absolute once read
    std::filesystem::path slfc;
    std::filesystem::path incoming;  // empty unless the object wears a BTF
    std::filesystem::path btf;       // empty: analytic material
    float uv_scale = 1;
    SurfaceMaterial material;  // the analytic material (what it shows the other objects)
    int atlas_size = 0;
    std::uint64_t slfc_bytes = 0;
    // A textured object's albedo detail atlas (empty: none): the renderers multiply its filtered
    // SLF by this atlas over the albedo at atlas resolution (docs/file-formats.md).
    std::filesystem::path albedo_detail;
    int albedo_side = 0;
    std::uint64_t albedo_gpu_bytes = 0;  // its mip chain as RGBA8 on the GPU
    // A planar mirror drawn at render time (slf/render/planar_mirror.h): its SLF holds the
    // material's non-mirror part only, and the renderers add material.mirror times the scene
    // reflected in `plane` ((n, d), n towards the reflecting side), or past their reflection
    // depth times `mean_reflected` (docs/file-formats.md).
    struct Mirror {
        Vec4f plane = Vec4f(0, 0, 1, 0);
        Vec3f mean_reflected = Vec3f::Zero();
    };
    std::optional<Mirror> planar_mirror;
    // A curved mirror drawn with a reflection probe: its SLF holds the non-mirror part only, and
    // the renderers add material.mirror times a cube map of the scene seen from `centre`, looked up
    // along the reflected view direction (past their reflection depth times `mean_reflected`).
    struct Probe {
        Vec3f centre = Vec3f::Zero();
        Vec3f mean_reflected = Vec3f::Zero();
    };
    std::optional<Probe> mirror_probe;
    // Its diffuse share (empty: none, the ratio scales the whole SLF as before): the renderers
    // scale only this share of the filtered SLF by the detail ratio (docs/file-formats.md).
    std::filesystem::path diffuse_share;
};

struct PackageSurface {  // carries no SLF: drawn with its emission (black when it has none)
    std::string name;
    std::filesystem::path mesh;
    Vec3f emission = Vec3f::Zero();
};

struct PackageManifest {
    std::filesystem::path folder;  // the package
    std::string source;            // the scene it was precomputed from
    std::string quality;
    std::vector<PackageObject> objects;
    std::vector<PackageSurface> surfaces;
    std::vector<QuadLight> lights;
    std::vector<SceneCamera> cameras;
    Vec3f environment = Vec3f::Zero();      // constant background radiance
    std::filesystem::path environment_map;  // equirectangular EXR copied into the package; empty: none
    float environment_scale = 1;
    float environment_rotate_deg = 0;  // the map turned about +z (Environment::rotate_deg)

    std::size_t object_index(const std::string& name) const;  // throws slf::Error listing the names
};

inline constexpr const char* kManifestName = "scene.json";
inline constexpr int kPackageVersion = 1;

// True when `path` is a folder holding a manifest.
bool is_scene_package(const std::filesystem::path& path);
// Reads and checks a manifest (every referenced file exists); paths become absolute.
PackageManifest read_package(const std::filesystem::path& folder);
// Writes the manifest of `m` into m.folder (atomically); paths are written relative to it.
void write_manifest(const PackageManifest& m);

}  // namespace slf
