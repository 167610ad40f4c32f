#include "slf/package/mesh_output.h"

#include "gltf_writer.h"

#include "slf/core/error.h"

#include <algorithm>
#include <cctype>

namespace slf {

TriangleMesh triangle_mesh_of(const Mesh& m) {
    TriangleMesh t;
    t.positions = m.positions;
    t.normals = m.normals;
    t.uvs = m.uvs;
    if (t.uvs.size() != t.positions.size()) t.uvs.assign(t.positions.size(), Vec2f::Zero());
    if (t.normals.size() != t.positions.size()) {
        Mesh copy = m;
        compute_vertex_normals(copy);
        t.normals = copy.normals;
    }
    t.triangles = m.triangles;
    return t;
}

void check_mesh_output(const std::filesystem::path& path, const std::string& option) {
    std::string e = path.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (e != ".obj" && e != ".gltf" && e != ".glb")
        throw Error(option, "a mesh file named .obj, .gltf or .glb", "'" + path.string() + "'");
}

void write_mesh(const std::filesystem::path& path, const TriangleMesh& mesh, const std::string& name,
                const std::vector<Vec2f>* material_uvs, const std::vector<Vec4f>* material_tangents) {
    check_mesh_output(path, path.string());
    SLF_CHECK(!material_uvs || gltf::is_gltf_path(path), "material uvs need a glTF mesh file");
    SLF_CHECK(!material_tangents || (material_uvs && material_tangents->size() == mesh.positions.size()));
    if (!gltf::is_gltf_path(path)) return write_obj(path, mesh);
    std::vector<Vec3f> positions(mesh.positions.size()), normals(mesh.positions.size());
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
        positions[i] = gltf::to_gltf_axes(mesh.positions[i]);
        Vec3f n = i < mesh.normals.size() ? mesh.normals[i] : Vec3f::UnitZ();
        n = n.squaredNorm() > 1e-20f && n.allFinite() ? Vec3f(n.normalized()) : Vec3f::UnitZ();
        normals[i] = gltf::to_gltf_axes(n);
    }
    std::vector<Vec2f> uvs = mesh.uvs;
    if (uvs.size() != positions.size()) uvs.assign(positions.size(), Vec2f::Zero());
    gltf::Writer w(path);
    std::vector<std::array<float, 4>> tangents;
    if (material_tangents)
        for (const Vec4f& t : *material_tangents) {
            const Vec3f x = gltf::to_gltf_axes(t.head<3>());  // a rotation: w stays
            tangents.push_back({x.x(), x.y(), x.z(), t.w()});
        }
    w.add_triangle_mesh(name, positions, normals, tangents, uvs, mesh.triangles, -1, material_uvs);
    w.write();
}

}  // namespace slf
