// Triangle meshes with a UV atlas: loading (Wavefront OBJ via tinyobjloader, glTF 2.0 via
// tinygltf), transforms and per-vertex tangents.
//
// Vertices are unified: positions, normals, tangents and uvs share one index per corner. The
// tangent of a vertex points along increasing atlas u (docs/conventions.md, "Local frame"), so
// the frame interpolated from it is the frame the bake, the generator and the renderer use.
//
// E. Lengyel 2001, "Computing Tangent Space Basis Vectors for an Arbitrary Mesh" (per-triangle
// dp/du accumulated at the vertices, then Gram-Schmidt against the normal).
#pragma once

#include "slf/core/math.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace slf {

struct Mesh {
    std::vector<Vec3f> positions;
    std::vector<Vec3f> normals;   // shading normals, unit (empty: flat shading)
    std::vector<Vec3f> tangents;  // unit, along +u, orthogonal to the normal (empty without uvs)
    std::vector<Vec2f> uvs;       // atlas coordinates in [0, 1]^2 (empty: none)
    // Material texture coordinates (glTF TEXCOORD_0, any range; empty: none), one per vertex: where
    // the material's textures are read (slf/scene/texture.h). Apart from the atlas uvs above.
    std::vector<Vec2f> material_uvs;
    // Tangents of the material uvs (empty: none), one per vertex: xyz unit along increasing material
    // u, orthogonal to the normal; w = +1 or -1, the bitangent w (normal x tangent) pointing up the
    // image (decreasing v; docs/conventions.md, "Normal maps"). glTF's TANGENT, or
    // compute_material_tangents(). Normal maps are read in this frame.
    std::vector<Vec4f> material_tangents;
    std::vector<std::array<std::uint32_t, 3>> triangles;

    bool has_uvs() const { return !uvs.empty(); }
    bool has_normals() const { return !normals.empty(); }
    bool has_material_uvs() const { return !material_uvs.empty(); }
    std::size_t vertex_count() const { return positions.size(); }
    // Geometric normal of triangle i (unit, right-handed winding).
    Vec3f face_normal(std::size_t i) const;
    double area() const;
    void append(const Mesh& other);  // attributes the other lacks are filled as needed
};

// Affine transform: world = linear * local + translation.
struct Transform {
    Eigen::Matrix3f linear = Eigen::Matrix3f::Identity();
    Vec3f translation = Vec3f::Zero();

    static Transform from_trs(const Vec3f& translate, const Vec3f& rotate_deg_xyz, const Vec3f& scale);
    Vec3f point(const Vec3f& p) const { return linear * p + translation; }
    // This transform applied after `inner` (world = parent * local).
    Transform operator*(const Transform& inner) const {
        Transform t;
        t.linear = linear * inner.linear;
        t.translation = linear * inner.translation + translation;
        return t;
    }
    bool is_identity() const;
};

// Transforms positions, normals (inverse transpose) and tangents in place.
void transform_mesh(Mesh& mesh, const Transform& transform);

// Area-weighted smooth vertex normals (replaces mesh.normals).
void compute_vertex_normals(Mesh& mesh);
// Per-vertex tangents along +u (Lengyel 2001); requires uvs and normals.
void compute_vertex_tangents(Mesh& mesh);

// Per-vertex tangents of the material uvs (Mesh::material_tangents; requires material uvs and
// normals): Lengyel 2001's accumulation of dp/du per triangle, Gram-Schmidt against the normal,
// w = +1 where normal x tangent agrees with -dp/dv (the image's up: an unmirrored mapping), -1 where
// the mapping is mirrored. Per-vertex like MikkTSpace, though not its exact weights.
void compute_material_tangents(Mesh& mesh);

// Loads .obj (tinyobjloader; positions as they are) or .gltf/.glb (slf/scene/gltf_reader.h: every
// triangle primitive of the default scene with its node transforms, converted from glTF's +y up
// to the project's +z up; uvs TEXCOORD_1 when every primitive has it, else TEXCOORD_0). Missing
// normals are computed; tangents are computed when the mesh has uvs. Throws slf::Error naming the file on a missing or malformed file.
Mesh load_mesh(const std::filesystem::path& path);
// Throws slf::Error naming the file, the element (vertex, vt or vn, 1-based as faces count them)
// and the line for a coordinate of a v, vt or vn line of an OBJ file that is not a finite decimal
// number within float range ("nan", "inf", "1e999", hexadecimal, a typo): tinyobjloader reads
// such a number as 0 and Assimp some of them as finite ones, without a word. load_mesh and the
// importer call it before they parse an OBJ.
void check_obj_numbers(const std::filesystem::path& path);

// A quad corner + s * edge_u + t * edge_v, s, t in [0, 1], uv = (s, t), two triangles facing
// edge_u x edge_v.
Mesh make_quad_mesh(const Vec3f& corner, const Vec3f& edge_u, const Vec3f& edge_v);

// The six faces of the box [lo, hi] as quads named "-x", "+x", "-y", "+y", "-z", "+z", facing
// into the box when `inward` (a room) and out of it otherwise.
struct NamedMesh {
    std::string name;
    Mesh mesh;
};
std::vector<NamedMesh> make_box_faces(const Vec3f& lo, const Vec3f& hi, bool inward);

}  // namespace slf
