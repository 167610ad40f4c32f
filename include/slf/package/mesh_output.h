// A scene mesh as the OBJ the renderer reads (slf/slf/synth.h's TriangleMesh): positions, atlas
// uvs and shading normals sharing one index per corner; normals computed (area-weighted) when
// the mesh has none, uvs zero when it has none (meshes that carry no SLF).
#pragma once

#include "slf/scene/mesh.h"
#include "slf/slf/synth.h"

namespace slf {

TriangleMesh triangle_mesh_of(const Mesh& mesh);

// Writes a mesh by the extension, atomically: .obj (write_obj), .gltf (+ STEM.bin beside it) or
// .glb (glTF 2.0 in +y-up axes, docs/conventions.md "Imported scenes": (x, y, z) -> (x, z, -y);
// the atlas uvs as TEXCOORD_0 and TEXCOORD_1, unit normals, no material). Any other extension
// is an slf::Error naming `option`; check_mesh_output() raises it before any work.
void check_mesh_output(const std::filesystem::path& path, const std::string& option);
// `material_uvs` (glTF files only), when given: TEXCOORD_0, the atlas uvs TEXCOORD_1 (a textured
// object's mesh, read back by load_mesh with both sets); `material_tangents`, when given (with
// material uvs): their tangents as TANGENT (a normal-mapped object's, read back as
// Mesh::material_tangents).
void write_mesh(const std::filesystem::path& path, const TriangleMesh& mesh, const std::string& name = "mesh",
                const std::vector<Vec2f>* material_uvs = nullptr, const std::vector<Vec4f>* material_tangents = nullptr);

}  // namespace slf
