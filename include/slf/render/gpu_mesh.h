// A mesh on the GPU: interleaved position, shading normal, tangent (+u) and atlas uv.
#pragma once

#include "slf/render/face_culling.h"
#include "slf/render/gl_util.h"
#include "slf/scene/mesh.h"

#include <string>

namespace slf {

// Checks what rendering an SLF on the mesh needs: uvs and normals on every vertex. Throws
// slf::Error(where, ...) otherwise. Computes tangents when missing (a copy is returned).
Mesh prepare_mesh_for_rendering(Mesh mesh, const std::string& where);

class GpuMesh {
public:
    // The mesh must have passed prepare_mesh_for_rendering(). `culling` decides whether draw()
    // (slf_material.h) culls back faces (face_culling.h; Auto: when the mesh is closed).
    explicit GpuMesh(const Mesh& mesh, FaceCulling culling = FaceCulling::Auto);
    void draw() const;
    std::size_t triangle_count() const { return m_triangles; }
    bool culls_back_faces() const { return m_cull_back; }
    // The vertices' bounds (world space): what a frame skips when they lie outside its view.
    const Vec3f& bounds_lo() const { return m_lo; }
    const Vec3f& bounds_hi() const { return m_hi; }

private:
    Vec3f m_lo = Vec3f::Zero(), m_hi = Vec3f::Zero();
    gl::VertexArray m_vao;
    gl::Buffer m_vertices, m_indices;
    std::size_t m_triangles = 0;
    bool m_cull_back = false;
};

}  // namespace slf
