#include "slf/render/tonemap_pass.h"

#include <cmath>

namespace slf {

namespace {
constexpr int kTile = 16;
}

ToneMapPass::ToneMapPass()
    : m_tonemap(gl::make_program("fullscreen.vert", "tonemap.frag")),
      m_log_luminance(gl::make_compute_program("log_luminance.comp")),
      m_reduce(gl::make_compute_program("reduce.comp")),
      m_partials(gl::create_buffer()),
      m_result(gl::create_buffer()),
      m_vao(gl::create_vertex_array()) {
    const float zero[4] = {0, 0, 0, 0};
    glNamedBufferStorage(m_result.id(), sizeof(zero), zero, GL_DYNAMIC_STORAGE_BIT);
}

void ToneMapPass::run(GLuint hdr, int width, int height, const ToneMapSettings& s, GLuint target, int x, int y) {
    m_last = s;
    glBindTextureUnit(0, hdr);
    if (s.auto_exposure) {
        const int gx = (width + kTile - 1) / kTile, gy = (height + kTile - 1) / kTile;
        const std::size_t needed = static_cast<std::size_t>(gx) * gy;
        if (needed > m_partial_capacity) {
            m_partials = gl::create_buffer();
            glNamedBufferStorage(m_partials.id(), static_cast<GLsizeiptr>(needed * 2 * sizeof(float)), nullptr, 0);
            m_partial_capacity = needed;
        }
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, m_partials.id());
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, m_result.id());
        m_log_luminance.use();
        glUniform2i(m_log_luminance.uniform("u_size"), width, height);
        glUniform1f(m_log_luminance.uniform("u_epsilon"), kLogLuminanceEpsilon);
        glDispatchCompute(static_cast<GLuint>(gx), static_cast<GLuint>(gy), 1);
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        m_reduce.use();
        glUniform1ui(m_reduce.uniform("u_count"), static_cast<GLuint>(needed));
        glDispatchCompute(1, 1, 1);
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    }
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, m_result.id());
    glBindFramebuffer(GL_FRAMEBUFFER, target);
    glViewport(x, y, width, height);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    m_tonemap.use();
    glUniform1i(m_tonemap.uniform("u_op"), static_cast<int>(s.op));
    glUniform1f(m_tonemap.uniform("u_exposure_ev"), s.exposure_ev);
    glUniform1i(m_tonemap.uniform("u_auto"), s.auto_exposure ? 1 : 0);
    glUniform1f(m_tonemap.uniform("u_key"), s.key);
    glUniform1f(m_tonemap.uniform("u_white"), s.white);
    glUniform2i(m_tonemap.uniform("u_offset"), x, y);
    glBindVertexArray(m_vao.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

float ToneMapPass::last_exposure_ev() const {
    if (!m_last.auto_exposure) return m_last.exposure_ev;
    float r[4] = {0, 0, 0, 0};
    glGetNamedBufferSubData(m_result.id(), 0, sizeof(r), r);
    return m_last.exposure_ev + (r[1] > 0 ? static_cast<float>(std::log2(m_last.key / std::exp(r[0] / r[1]))) : 0.0f);
}

}  // namespace slf
