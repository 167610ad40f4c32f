// glTF 2.0 geometry, read in one place: the mesh loader (load_mesh of a .gltf / .glb) and the
// scene importer (read_gltf, slf/package/importer.h) both go through GltfFile.
//
// Khronos Group 2021, "glTF 2.0 Specification": 3.4 (coordinate system: +y up, metres), 3.5
// (nodes, transforms, the hierarchy a forest), 3.6 (accessors, sparse accessors), 3.7.2
// (primitive modes); Khronos 2020, "KHR_mesh_quantization" (normalised integer attributes).
//
// What it does with a file: tinygltf parses it (buffers and images loaded), a missing buffer file
// is named with the meshes that read it, a required extension other than those in
// kGltfSupportedExtensions is refused; the node hierarchy is checked (indices in range, one
// parent per node, no cycle) before any traversal; accessors are range-checked, decoded
// (float, normalised or plain integers) and sparse substitution applied; triangle strips and fans
// become lists. Geometry comes out in the project's frame (+z up, docs/conventions.md
// "Imported scenes"): the root transform is z_up_from_y_up().
#pragma once
#include "slf/scene/mesh.h"

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace tinygltf {
class Model;
}

namespace slf {

// A +y-up right-handed frame (glTF, Assimp's default) -> the project's +z-up one:
// (x, y, z) -> (x, -z, y), a rotation by +90 degrees about x.
Eigen::Matrix3f z_up_from_y_up();

// The required extensions a GltfFile accepts: lights and emissive strength (read by the
// importer), quantised attributes (decoded here) and texture transforms (the importer uses a
// texture's mean, which a transform leaves as it is).
inline constexpr const char* kGltfSupportedExtensions[] = {"KHR_lights_punctual", "KHR_materials_emissive_strength",
                                                           "KHR_mesh_quantization", "KHR_texture_transform"};

// True for a glTF 1.0 file (Khronos 2015, "glTF 1.0 Specification"), which tinygltf does not read:
// a .gltf whose asset.version is "1.x" (or, without a version, whose top-level collections are
// objects keyed by id, 1.0's layout, instead of arrays), or a binary glTF 1.0 (KHR_binary_glTF:
// header version 1). Never throws: an unreadable file is not glTF 1.0 (GltfFile says why).
bool is_gltf1_file(const std::filesystem::path& path);

// "node 'Lamp' (3)", or "node 3" when unnamed.
std::string gltf_quoted_name(const std::string& kind, const std::string& name, int index);

// One triangle primitive of a node's mesh, in world space (project frame).
struct GltfPrimitive {
    std::string origin;  // for messages: "node 'Lamp' (3), mesh 'Shade' (1), primitive 0"
    // positions, triangles and unit normals (the file's when every one is finite and non-zero,
    // else computed); the file's TANGENT as material_tangents (beside the file's normals, when
    // every one is finite and non-zero); no uvs or atlas tangents: the caller picks a texture
    // coordinate set.
    Mesh mesh;
    std::vector<Vec2f> uv0, uv1;  // TEXCOORD_0 and TEXCOORD_1, one per vertex (empty: none)
    int material = -1;            // the primitive's material index (unchecked), -1: none
};

class GltfFile {
public:
    // Throws slf::Error naming the file (and the buffer, or the extension) when it is missing,
    // unreadable, glTF 1.0 (is_gltf1_file: the message says what reads it) or needs an
    // unsupported extension, or when its node hierarchy is not a forest.
    explicit GltfFile(const std::filesystem::path& path);
    ~GltfFile();
    GltfFile(const GltfFile&) = delete;
    GltfFile& operator=(const GltfFile&) = delete;

    // The model; its images hold their encoded bytes (Image::image, width 0) or nothing when an
    // external image file could not be read (Image::uri names it).
    const tinygltf::Model& model() const { return *m_model; }
    const std::string& file() const { return m_file; }
    // What tinygltf warned about while loading (at most one line, prefixed with the file).
    const std::vector<std::string>& load_warnings() const { return m_load_warnings; }

    // "node 'Lamp' (3)"
    std::string node_label(int node) const;
    // Calls visit(node, world) for every node of the default scene (scene 0 without a default;
    // every parentless node without scenes), depth-first, children in order, an explicit stack.
    // `world` maps the node's local frame to the project's (z_up_from_y_up() at the root).
    void for_each_node(const std::function<void(int node, const Transform& world)>& visit) const;
    // The node's mesh index, -1 when it has none; throws when out of range. A skin is ignored
    // (the mesh as bound), with a warning.
    int node_mesh(int node, std::vector<std::string>& warnings) const;
    std::size_t primitive_count(int mesh) const;
    // Primitive `prim` of mesh `mesh`, instanced by `node` with `world`. Nothing (and a warning)
    // when it has no triangles or its transform is singular. Throws naming node, mesh and
    // attribute on a missing POSITION, non-finite positions, an attribute whose count is not the
    // vertex count, bad indices or a non-triangle mode.
    std::optional<GltfPrimitive> primitive(int node, int mesh, int prim, const Transform& world,
                                           std::vector<std::string>& warnings) const;

private:
    std::unique_ptr<tinygltf::Model> m_model;
    std::string m_file;
    std::vector<std::string> m_load_warnings;
    std::vector<int> m_roots;
};

}  // namespace slf
