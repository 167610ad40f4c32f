// The tone-mapping pass on the GPU: automatic exposure by a two-pass compute reduction of
// log(eps + L), then a full-screen pass applying exposure, the operator and sRGB encoding
// (shaders/tonemap.frag; the same formulas as tonemap.h on the CPU).
#pragma once

#include "slf/render/gl_util.h"
#include "slf/render/tonemap.h"

namespace slf {

class ToneMapPass {
public:
    ToneMapPass();

    // Tone-maps the width x height RGBA16F/32F texture `hdr` into framebuffer `target` at
    // viewport (x, y, width, height). Leaves the target bound.
    void run(GLuint hdr, int width, int height, const ToneMapSettings& settings, GLuint target, int x = 0, int y = 0);

    // The exposure used by the last run (reads the reduction back: a sync point).
    float last_exposure_ev() const;

private:
    gl::Program m_tonemap, m_log_luminance, m_reduce;
    gl::Buffer m_partials, m_result;
    gl::VertexArray m_vao;
    std::size_t m_partial_capacity = 0;
    ToneMapSettings m_last;
};

}  // namespace slf
