// A mesh on the GPU: interleaved position, shading normal, tangent (+u) and atlas uv.
#pragma once

#include "slf/render/gl_util.h"
#include "slf/scene/mesh.h"

#include <string>

namespace slf {

// Checks what rendering an SLF on the mesh needs: uvs and normals on every vertex. Throws
// slf::Error(where, ...) otherwise. Computes tangents when missing (a copy is returned).
Mesh prepare_mesh_for_rendering(Mesh mesh, const std::string& where);

class GpuMesh {
public:
    // The mesh must have passed prepare_mesh_for_rendering().
    explicit GpuMesh(const Mesh& mesh);
    void draw() const;
    std::size_t triangle_count() const { return m_triangles; }

private:
    gl::VertexArray m_vao;
    gl::Buffer m_vertices, m_indices;
    std::size_t m_triangles = 0;
};

}  // namespace slf
