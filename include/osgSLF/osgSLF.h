// osgSLF: slfkit's surface light field material as an OpenSceneGraph node kit -- the paper's
// scene-graph integration (an OpenSG ChunkMaterial there: textures, GLSL programs, uniforms),
// here an osg::StateSet on ordinary osg::Geometry. The textures are the ones slf render uploads
// (slf/render/slf_material.h: slf_texture_arrays, the texel geometry), the programs the
// project's shaders (shaders/: mesh.vert + slf.frag, fullscreen.vert + slf_texel.frag), the
// reconstruction the same.
//
// Per frame, everything view-dependent comes from OSG: the eye point in the object's own
// coordinates from the cull visitor (osgUtil::CullVisitor::getEyeLocal, the uniform u_eye in a
// StateSet pushed for that cull), the model-view-projection matrix from osg::State at draw
// time (u_view_projection). Texel shading (the default) runs the texel-space pass as pre-render
// osg::Cameras (render to texture, FBO) into the object's radiance atlas, one per mip level;
// it shades every texel of every level (slf render's cull_texels = false: the same image).
//
// GL context: OpenGL 4.5 / GLSL 4.50 in the compatibility profile (Debian's OSG 3.6 is built
// for GL2, i.e. fixed-function matrices and arrays, so it needs a compatibility context; the
// shaders are "#version 450 core", which a compatibility context compiles). An older context
// draws nothing and reports one line, "error: osgSLF needs ...", once per process.
//
// Errors (a corrupt .slfc, a missing mesh, a manifest that does not parse) are thrown as
// std::runtime_error whose message names the file, what was expected and what was found.
#pragma once

#include <osg/Group>
#include <osg/Vec3>
#include <osg/ref_ptr>

#include <string>

namespace osgSLF {

enum class Shading { Texel, Fragment };              // slf render --shading texel | fragment
enum class Filter { Nearest, Bilinear, Trilinear };  // slf render --filter

struct Options {
    Shading shading = Shading::Texel;
    Filter filter = Filter::Bilinear;
    float lod_bias = 0;  // slf render --lod-bias
    std::string mesh;    // a single .slfc: the mesh with its atlas uvs
};

// The osgDB::Options string of the plugin: space-separated KEY=VALUE, keys mesh, shading
// (texel | fragment), filter (nearest | bilinear | trilinear), lod_bias. Throws
// std::runtime_error naming the entry on anything else.
Options parse_options(const std::string& text);

// One SLF object: a group (named after the file) holding the texel-pass cameras and a geode
// with one osg::Geometry (attributes 0-3: position, normal, tangent, atlas uv) carrying the SLF
// StateSet. Its coordinates are the mesh's; put it under an osg::MatrixTransform to move it.
osg::ref_ptr<osg::Group> create_object(const std::string& slfc_path, const std::string& mesh_path, const Options& options = {});

// A scene package (ROOM.slfscene, slf precompute): one osg::MatrixTransform per object (named
// after it; identity: the package's meshes are in world coordinates) over its create_object
// node, the surfaces without an SLF and the quad emitters as constant-radiance geometry.
// The package's constant environment radiance, the clear colour slf render uses, is stored
// as the group's user value "slf_environment" (osg::Vec3); an environment map is not drawn.
osg::ref_ptr<osg::Group> read_package(const std::string& folder, const Options& options = {});

// Constant radiance (linear RGB) on every fragment: what slf render draws emitters with.
osg::ref_ptr<osg::Geode> create_emissive(const std::string& mesh_path, const osg::Vec3& radiance);

// Empty when the context of `state` can draw osgSLF (OpenGL >= 4.5 and GLSL >= 4.50), else
// the one-line reason ("error: osgSLF needs ..."). Needs the context's extensions (realized).
std::string check_context(unsigned int context_id);

inline constexpr float kRequiredGlVersion = 4.5f;

}  // namespace osgSLF
