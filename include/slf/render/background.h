// The environment behind a whole scene: an equirectangular HDR map drawn where no surface is
// (a full-screen pass before the objects, depth writes off), the same mapping the path tracer
// uses, so that the background of `slf render ROOM.slfscene` is what the bake saw.
#pragma once

#include "slf/render/camera.h"
#include "slf/render/gl_util.h"
#include "slf/slf/exr_io.h"

namespace slf {

class EnvironmentBackground {
public:
    // Throws slf::Error(where, ...) when the map exceeds the GL texture size limit.
    // `rotate_deg`: the map turned about +z (slf::Environment::rotate_deg).
    EnvironmentBackground(const RgbaImage& map, float scale, float rotate_deg, const std::string& where);
    // Draws into the bound framebuffer (viewport set by the caller).
    void draw(const Camera& camera, int width, int height) const;
    // The same for a view's matrix and eye (a view reflected in a mirror among them).
    void draw(const Mat4f& view_projection, const Vec3f& eye) const;

private:
    gl::Program m_program;
    gl::Texture m_texture;
    gl::VertexArray m_vao;
    float m_scale = 1, m_rotate_deg = 0;
};

}  // namespace slf
