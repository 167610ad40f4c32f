#include "slf/render/background.h"

#include "slf/core/error.h"

namespace slf {

EnvironmentBackground::EnvironmentBackground(const RgbaImage& map, float scale, float rotate_deg, const std::string& where)
    : m_program(gl::make_program("fullscreen.vert", "background.frag")), m_scale(scale), m_rotate_deg(rotate_deg) {
    if (map.width > gl::max_texture_size() || map.height > gl::max_texture_size())
        throw Error(where, fmt::format("an environment map of at most {} texels per side", gl::max_texture_size()),
                    fmt::format("{} x {}", map.width, map.height));
    m_texture = gl::create_texture(GL_TEXTURE_2D);
    glTextureStorage2D(m_texture.id(), 1, GL_RGBA32F, map.width, map.height);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage2D(m_texture.id(), 0, 0, 0, map.width, map.height, GL_RGBA, GL_FLOAT, map.rgba.data());
    glTextureParameteri(m_texture.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(m_texture.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(m_texture.id(), GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTextureParameteri(m_texture.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    m_vao = gl::create_vertex_array();
}

void EnvironmentBackground::draw(const Camera& camera, int width, int height) const {
    draw(camera.view_projection(static_cast<float>(width) / static_cast<float>(height)), camera.eye);
}

void EnvironmentBackground::draw(const Mat4f& view_projection, const Vec3f& eye) const {
    const Mat4f inverse = view_projection.inverse();
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    m_program.use();
    glUniformMatrix4fv(m_program.uniform("u_inverse_view_projection"), 1, GL_FALSE, inverse.data());
    glUniform3f(m_program.uniform("u_eye"), eye.x(), eye.y(), eye.z());
    glUniform1f(m_program.uniform("u_scale"), m_scale);
    glUniform1f(m_program.uniform("u_rotation"), m_rotate_deg * 3.14159265358979f / 180.0f);
    glBindTextureUnit(0, m_texture.id());
    glBindVertexArray(m_vao.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glDepthMask(GL_TRUE);
}

}  // namespace slf
