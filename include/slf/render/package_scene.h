// A scene package (slf/package_format/manifest.h) as the renderers draw it -- `slf render`, the
// `slf view` window and the benchmarks build the same draw list: every object with its SLF
// material, then the surfaces without an SLF and the quad emitters with their emission (black
// when none), and the environment map behind them.
//
// Loading and uploading are apart: everything that can fail on bad input (the manifest, the
// .slfc files, the meshes, the environment map) happens in load_package_scene(), before a GL
// context is needed; upload_package_scene() then makes the GL objects.
#pragma once

#include "slf/compress/compressed_slf.h"
#include "slf/core/image.h"
#include "slf/package_format/manifest.h"
#include "slf/render/background.h"
#include "slf/render/gpu_mesh.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/package_camera.h"
#include "slf/render/slf_material.h"
#include "slf/scene/albedo_atlas.h"
#include "slf/scene/mesh.h"

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace slf {

// The CPU side of a package. meshes: the objects' (prepared for rendering), then the surfaces',
// then one quad per light -- the order of the draw list.
struct PackageScene {
    PackageManifest manifest;
    std::vector<CompressedSlf> slfcs;  // one per object; released by upload_package_scene()
    // One per object: the albedo detail atlas's mip chain (albedo_mip_chain), empty for an object
    // without one; released by upload_package_scene().
    std::vector<std::vector<AlbedoAtlas>> albedo;
    // One per object: the diffuse radiance of every level (diffuse_at_levels, from the package's
    // diffuse share), empty for an object without one; released by upload_package_scene().
    std::vector<AlbedoLevels> diffuse;
    std::vector<Mesh> meshes;
    std::optional<RgbaImage> environment_map;  // released by upload_package_scene()

    // What mesh i of the draw list is.
    enum class Kind { Object, Surface, Light };
    struct Part {
        Kind kind;
        std::size_t index;  // into the manifest's objects, surfaces or lights
    };
    std::vector<Part> parts;  // one per mesh
};

// Reads the package at `folder` (read_package) and everything it names; throws slf::Error
// naming the file on bad input.
PackageScene load_package_scene(const std::filesystem::path& folder);

// The GL side: the draw list and what it holds.
struct PackageDraws {
    std::vector<std::unique_ptr<SlfMaterial>> materials;  // one per object
    std::vector<std::unique_ptr<EmissiveMaterial>> flat;  // one per surface and light
    std::vector<std::unique_ptr<GpuMesh>> gpu;            // one per mesh
    std::vector<OffscreenRenderer::Draw> draws;           // one per mesh, in PackageScene's order
    std::unique_ptr<EnvironmentBackground> background;    // null: the manifest's constant radiance
    std::uint64_t texture_bytes = 0;                      // the SLF materials' GPU textures (albedo included)
    std::uint64_t albedo_bytes = 0;                       // of which the albedo detail atlases' (mip chains)
};

// Uploads `scene` into the current GL context with `settings` on every SLF material, then
// releases its .slfc data and environment map (the textures hold them).
PackageDraws upload_package_scene(PackageScene& scene, const SlfDrawSettings& settings);

}  // namespace slf
