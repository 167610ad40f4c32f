#include "slf/package/mesh_output.h"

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

}  // namespace slf
