#include "slf/render/framebuffer.h"

#include "slf/core/error.h"

#include <cstring>

namespace slf {

namespace {

void check_complete(GLuint fbo, const char* what) {
    const GLenum status = glCheckNamedFramebufferStatus(fbo, GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) throw Error(what, "a complete framebuffer", fmt::format("status 0x{:x}", status));
}

}  // namespace

HdrFramebuffer::HdrFramebuffer(int width, int height, int samples) : m_width(width), m_height(height), m_samples(samples) {
    const int max_size = gl::max_texture_size();
    if (width < 1 || height < 1 || width > max_size || height > max_size)
        throw Error("HDR framebuffer", fmt::format("a size in [1, {}]", max_size), fmt::format("{}x{}", width, height));
    if (samples < 1 || samples > gl::max_samples())
        throw Error("HDR framebuffer", fmt::format("1 to {} samples", gl::max_samples()), std::to_string(samples));
    m_color = gl::create_texture(GL_TEXTURE_2D);
    glTextureStorage2D(m_color.id(), 1, GL_RGBA16F, width, height);
    glTextureParameteri(m_color.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(m_color.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTextureParameteri(m_color.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(m_color.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    m_resolve_fbo = gl::create_framebuffer();
    glNamedFramebufferTexture(m_resolve_fbo.id(), GL_COLOR_ATTACHMENT0, m_color.id(), 0);
    m_depth = gl::create_renderbuffer();
    if (samples > 1) {
        m_msaa_fbo = gl::create_framebuffer();
        m_msaa_color = gl::create_renderbuffer();
        glNamedRenderbufferStorageMultisample(m_msaa_color.id(), samples, GL_RGBA16F, width, height);
        glNamedRenderbufferStorageMultisample(m_depth.id(), samples, GL_DEPTH_COMPONENT24, width, height);
        glNamedFramebufferRenderbuffer(m_msaa_fbo.id(), GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, m_msaa_color.id());
        glNamedFramebufferRenderbuffer(m_msaa_fbo.id(), GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, m_depth.id());
        check_complete(m_msaa_fbo.id(), "HDR framebuffer (MSAA)");
    } else {
        glNamedRenderbufferStorage(m_depth.id(), GL_DEPTH_COMPONENT24, width, height);
        glNamedFramebufferRenderbuffer(m_resolve_fbo.id(), GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, m_depth.id());
    }
    check_complete(m_resolve_fbo.id(), "HDR framebuffer");
}

void HdrFramebuffer::begin(const Vec3f& background) {
    const GLuint fbo = m_samples > 1 ? m_msaa_fbo.id() : m_resolve_fbo.id();
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glViewport(0, 0, m_width, m_height);
    const float zero[4] = {background.x(), background.y(), background.z(), 0};
    const float one = 1.0f;
    glClearNamedFramebufferfv(fbo, GL_COLOR, 0, zero);
    glClearNamedFramebufferfv(fbo, GL_DEPTH, 0, &one);
}

void HdrFramebuffer::resolve() {
    if (m_samples <= 1) return;
    glBlitNamedFramebuffer(m_msaa_fbo.id(), m_resolve_fbo.id(), 0, 0, m_width, m_height, 0, 0, m_width, m_height, GL_COLOR_BUFFER_BIT,
                           GL_NEAREST);
}

RgbaImage HdrFramebuffer::read() const {
    RgbaImage img;
    img.width = m_width;
    img.height = m_height;
    img.has_alpha = true;
    std::vector<float> raw(static_cast<std::size_t>(m_width) * m_height * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glGetTextureImage(m_color.id(), 0, GL_RGBA, GL_FLOAT, static_cast<GLsizei>(raw.size() * sizeof(float)), raw.data());
    img.rgba.resize(raw.size());
    const std::size_t row = static_cast<std::size_t>(m_width) * 4;
    for (int y = 0; y < m_height; ++y)
        std::memcpy(&img.rgba[static_cast<std::size_t>(y) * row], &raw[static_cast<std::size_t>(m_height - 1 - y) * row],
                    row * sizeof(float));
    return img;
}

LdrTarget::LdrTarget(int width, int height) : m_width(width), m_height(height) {
    m_color = gl::create_texture(GL_TEXTURE_2D);
    glTextureStorage2D(m_color.id(), 1, GL_RGBA8, width, height);
    m_fbo = gl::create_framebuffer();
    glNamedFramebufferTexture(m_fbo.id(), GL_COLOR_ATTACHMENT0, m_color.id(), 0);
    check_complete(m_fbo.id(), "LDR target");
}

Image8 LdrTarget::read() const { return read_rgb8(m_fbo.id(), 0, 0, m_width, m_height); }

Image8 read_rgb8(GLuint framebuffer, int x, int y, int width, int height) {
    std::vector<std::uint8_t> raw(static_cast<std::size_t>(width) * height * 4);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer);
    if (framebuffer == 0) glReadBuffer(GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(x, y, width, height, GL_RGBA, GL_UNSIGNED_BYTE, raw.data());
    Image8 img(width, height);
    for (int r = 0; r < height; ++r)
        for (int c = 0; c < width; ++c) {
            const std::uint8_t* p = &raw[(static_cast<std::size_t>(height - 1 - r) * width + c) * 4];
            img.at(c, r) = {p[0], p[1], p[2]};
        }
    return img;
}

}  // namespace slf
