#include "slf/render/gpu_mesh.h"

#include "slf/core/error.h"

#include <vector>

namespace slf {

namespace {
constexpr int kFloatsPerVertex = 11;  // position 3, normal 3, tangent 3, uv 2
}

Mesh prepare_mesh_for_rendering(Mesh mesh, const std::string& where) {
    if (mesh.triangles.empty()) throw Error(where, "a mesh with triangles", "none");
    if (!mesh.has_uvs())
        throw Error(where, "texture coordinates (vt) on every vertex: the SLF atlas is addressed by uv", "a mesh without uvs");
    if (!mesh.has_normals()) compute_vertex_normals(mesh);
    if (mesh.tangents.size() != mesh.positions.size()) compute_vertex_tangents(mesh);
    return mesh;
}

GpuMesh::GpuMesh(const Mesh& mesh, FaceCulling culling) : m_cull_back(slf::culls_back_faces(mesh, culling)) {
    SLF_CHECK(mesh.has_uvs() && mesh.normals.size() == mesh.positions.size() && mesh.tangents.size() == mesh.positions.size(),
              "mesh not prepared for rendering");
    if (!mesh.positions.empty()) {
        m_lo = m_hi = mesh.positions[0];
        for (const Vec3f& p : mesh.positions) m_lo = m_lo.cwiseMin(p), m_hi = m_hi.cwiseMax(p);
    }
    std::vector<float> v(mesh.positions.size() * kFloatsPerVertex);
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
        float* p = &v[i * kFloatsPerVertex];
        for (int c = 0; c < 3; ++c) p[c] = mesh.positions[i][c], p[3 + c] = mesh.normals[i][c], p[6 + c] = mesh.tangents[i][c];
        p[9] = mesh.uvs[i].x(), p[10] = mesh.uvs[i].y();
    }
    std::vector<std::uint32_t> idx;
    idx.reserve(mesh.triangles.size() * 3);
    for (const auto& t : mesh.triangles) idx.insert(idx.end(), t.begin(), t.end());
    m_triangles = mesh.triangles.size();
    m_vertices = gl::create_buffer();
    m_indices = gl::create_buffer();
    glNamedBufferStorage(m_vertices.id(), static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data(), 0);
    glNamedBufferStorage(m_indices.id(), static_cast<GLsizeiptr>(idx.size() * sizeof(std::uint32_t)), idx.data(), 0);
    m_vao = gl::create_vertex_array();
    const GLuint vao = m_vao.id();
    glVertexArrayVertexBuffer(vao, 0, m_vertices.id(), 0, kFloatsPerVertex * sizeof(float));
    glVertexArrayElementBuffer(vao, m_indices.id());
    const GLint sizes[4] = {3, 3, 3, 2};
    const GLuint offsets[4] = {0, 3, 6, 9};
    for (GLuint a = 0; a < 4; ++a) {
        glEnableVertexArrayAttrib(vao, a);
        glVertexArrayAttribFormat(vao, a, sizes[a], GL_FLOAT, GL_FALSE, offsets[a] * sizeof(float));
        glVertexArrayAttribBinding(vao, a, 0);
    }
}

void GpuMesh::draw() const {
    glBindVertexArray(m_vao.id());
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(m_triangles * 3), GL_UNSIGNED_INT, nullptr);
}

}  // namespace slf
