// Off-screen render targets: the RGBA16F HDR framebuffer (optionally multisampled, resolved
// into a texture) and the RGBA8 target of the tone-mapping pass, with readback.
//
// Readback returns rows top first (image order), flipping GL's bottom-up rows.
#pragma once

#include "slf/core/image.h"
#include "slf/render/gl_util.h"
#include "slf/slf/exr_io.h"

namespace slf {

class HdrFramebuffer {
public:
    // samples = 1: no MSAA. Throws slf::Error when the framebuffer is incomplete or samples
    // exceeds GL_MAX_SAMPLES.
    HdrFramebuffer(int width, int height, int samples = 1);

    int width() const { return m_width; }
    int height() const { return m_height; }
    int samples() const { return m_samples; }

    // Binds the draw framebuffer, sets the viewport, clears to (0, 0, 0, 0) and depth 1.
    void begin(const Vec3f& background = Vec3f::Zero());  // clears to the background radiance (alpha 0)
    // Resolves MSAA samples into the colour texture (no-op without MSAA).
    void resolve();
    GLuint color_texture() const { return m_color.id(); }  // RGBA16F, valid after resolve()

    // The resolved image, linear RGBA (alpha: coverage), rows top first.
    RgbaImage read() const;

private:
    int m_width, m_height, m_samples;
    gl::Texture m_color;
    gl::Framebuffer m_resolve_fbo;
    gl::Framebuffer m_msaa_fbo;
    gl::Renderbuffer m_msaa_color, m_depth;
};

class LdrTarget {
public:
    LdrTarget(int width, int height);
    int width() const { return m_width; }
    int height() const { return m_height; }
    GLuint framebuffer() const { return m_fbo.id(); }
    Image8 read() const;  // rows top first

private:
    int m_width, m_height;
    gl::Texture m_color;
    gl::Framebuffer m_fbo;
};

// Reads the bound read framebuffer's RGBA8 pixels of the given rectangle (rows top first).
Image8 read_rgb8(GLuint framebuffer, int x, int y, int width, int height);

}  // namespace slf
