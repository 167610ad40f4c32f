// The baked result as glTF 2.0 for stock viewers and game engines (`slf export-gltf`; normative
// layout: docs/file-formats.md, "glTF export").
//
// Per SLF object: its mesh in glTF axes (+y up) with the atlas as TEXCOORD_1 (and TEXCOORD_0, the
// same accessor), NORMAL and TANGENT (the texel frame: t = TANGENT.xyz along atlas +u, b =
// cross(NORMAL, t), TANGENT.w = +1); a material with black base colour, no specular
// (KHR_materials_specular) and the view-averaged lightmap (lightmap.h) as its emissiveTexture,
// scaled by KHR_materials_emissive_strength; and the L1 spherical-harmonic coefficients of the
// view-dependent radiance under the custom extension SLFKIT_directional_lightmap (used, never
// required). A textured object's albedo detail atlas (its package's, in atlas space) is its
// baseColorTexture on TEXCOORD_1 under the black baseColorFactor (carried, the look unchanged)
// and under the custom extension SLFKIT_albedo_detail (how to apply it to the lightmap).
// Surfaces without an SLF and the quad lights are meshes with a constant emission; the
// package's cameras are perspective cameras on nodes of their own.
#pragma once

#include "slf/compress/compressed_slf.h"
#include "slf/package_format/manifest.h"
#include "slf/scene/mesh.h"
#include "slf/scene/scene.h"

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace slf {

struct GltfExportOptions {
    bool directional = true;   // write the SLFKIT_directional_lightmap coefficients
    bool fill_gutters = true;  // fill invalid texels (lightmap.h) so filtering never reads black
    // Written as perspective cameras on nodes of the scene (glTF axes: gltf_camera_pose);
    // export_package_gltf adds the package's own.
    std::vector<SceneCamera> cameras;
};

// A scene camera's node in glTF axes (+y up): the translation and the unit rotation quaternion
// (x, y, z, w) that turns glTF's camera frame (looking along -z, +y up) to look from `position`
// towards `look_at` with `up` orthogonalised against the view direction (docs/file-formats.md,
// "glTF export"). An `up` parallel to the view is replaced by the scene's +z (or +y when the
// camera looks straight up or down).
struct GltfCameraPose {
    Vec3f translation = Vec3f::Zero();
    std::array<float, 4> rotation = {0, 0, 0, 1};
};
GltfCameraPose gltf_camera_pose(const SceneCamera& camera);

struct GltfObjectInput {
    std::string name;
    Mesh mesh;  // world space (+z up) with its atlas uvs
    CompressedSlf slfc;
    std::filesystem::path albedo_detail;  // the albedo detail atlas PNG (empty: none), copied as it is
    int albedo_side = 0;
    // Added to the SLF's radiance in the lightmap (bake_lightmap): a planar mirror's fraction x
    // its mean reflected radiance, the view average of the reflection the renderers draw.
    Vec3f added_radiance = Vec3f::Zero();
};

struct GltfEmitterInput {  // a surface without an SLF or a quad light: constant emission
    std::string name;
    Mesh mesh;
    Vec3f emission = Vec3f::Zero();
};

struct GltfExportObjectReport {
    std::string name;
    int width = 0, height = 0;
    std::size_t triangles = 0;
    float lightmap_max = 0;               // the emissive strength scale M
    Vec3f lightmap_mean = Vec3f::Zero();  // over the valid texels, linear
    int albedo_side = 0;                  // the albedo detail atlas written (0: none)
};

struct GltfExportReport {
    std::vector<GltfExportObjectReport> objects;
    std::size_t emitters = 0;
    std::size_t cameras = 0;
    std::uint64_t bytes = 0;  // all files written
};

// Writes `output` (.glb, or .gltf with STEM.bin and STEM_*.png beside it), atomically. Throws
// slf::Error when an object's mesh has no uvs or the output is not .gltf/.glb.
GltfExportReport export_gltf(const std::vector<GltfObjectInput>& objects, const std::vector<GltfEmitterInput>& emitters,
                             const std::filesystem::path& output, const GltfExportOptions& options = {});

// Every object, surface and quad light of a scene package.
GltfExportReport export_package_gltf(const PackageManifest& package, const std::filesystem::path& output,
                                     const GltfExportOptions& options = {});

// The extension's name and the PNG encodings (docs/file-formats.md).
inline constexpr const char* kDirectionalLightmapExtension = "SLFKIT_directional_lightmap";
inline constexpr const char* kAlbedoDetailExtension = "SLFKIT_albedo_detail";

}  // namespace slf
