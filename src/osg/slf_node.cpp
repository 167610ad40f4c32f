// osgSLF: the SLF material as an osg::StateSet on osg::Geometry (include/osgSLF/osgSLF.h).
// Texture units and formats as slf/render/slf_material.h documents them; the programs are the
// project's shaders, assembled by the render module (object_data.cpp).
#include "osgSLF/osgSLF.h"

#include "object_data.h"

#include <osg/BufferObject>
#include <osg/Camera>
#include <osg/CullFace>
#include <osg/Depth>
#include <osg/GLExtensions>
#include <osg/Geode>
#include <osg/Geometry>
#include <osg/Image>
#include <osg/Program>
#include <osg/Sampler>
#include <osg/Texture2D>
#include <osg/Texture2DArray>
#include <osg/Viewport>
#include <osgUtil/CullVisitor>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace osgSLF {

namespace {

using detail::MeshArrays;
using detail::SlfArrays;

// Geometry whose draw sets u_view_projection (mesh.vert) to the model-view-projection matrix
// osg::State holds for this draw: the camera's final view and projection (after OSG's near/far
// computation) times the transforms above the geometry.
class SlfGeometry final : public osg::Geometry {
public:
    SlfGeometry() {
        setUseDisplayList(false);
        setUseVertexBufferObjects(true);
    }
    void drawImplementation(osg::RenderInfo& info) const override {
        osg::State& state = *info.getState();
        if (const osg::Program::PerContextProgram* program = state.getLastAppliedProgramObject()) {
            osg::ref_ptr<osg::Uniform>& u = m_view_projection[state.getContextID()];
            if (!u) u = new osg::Uniform(osg::Uniform::FLOAT_MAT4, "u_view_projection");
            u->set(osg::Matrixf(state.getModelViewMatrix() * state.getProjectionMatrix()));
            program->apply(*u);
        }
        osg::Geometry::drawImplementation(info);
    }

private:
    mutable osg::buffered_object<osg::ref_ptr<osg::Uniform>> m_view_projection;
};

// One triangle covering the viewport (fullscreen.vert: no vertex arrays, gl_VertexID only).
class FullscreenTriangle final : public osg::Drawable {
public:
    FullscreenTriangle() {
        setUseDisplayList(false);
        setUseVertexBufferObjects(false);
        setCullingActive(false);
        setInitialBound(osg::BoundingBox(-1, -1, -1, 1, 1, 1));
    }
    void drawImplementation(osg::RenderInfo& info) const override {
        osg::State& state = *info.getState();
        state.disableAllVertexArrays();
        state.unbindVertexBufferObject();
        glDrawArrays(GL_TRIANGLES, 0, 3);
    }
};

std::atomic<bool> g_reported{false};

// The cull callback of an object: draws it only in a GL 4.5 context (one error line otherwise),
// and pushes the eye point in the object's coordinates (the cull visitor's) as u_eye for the
// texel pass and the fragment shader.
class EyeCallback final : public osg::NodeCallback {
public:
    void operator()(osg::Node* node, osg::NodeVisitor* nv) override {
        auto* cv = dynamic_cast<osgUtil::CullVisitor*>(nv);
        if (!cv) {
            traverse(node, nv);
            return;
        }
        if (cv->getState()) {
            const std::string error = check_context(cv->getState()->getContextID());
            if (!error.empty()) {
                if (!g_reported.exchange(true)) std::fprintf(stderr, "%s\n", error.c_str());
                return;
            }
        }
        osg::ref_ptr<osg::StateSet> ss = new osg::StateSet;
        ss->addUniform(new osg::Uniform("u_eye", osg::Vec3f(cv->getEyeLocal())));
        cv->pushStateSet(ss.get());
        traverse(node, nv);
        cv->popStateSet();
    }
};

osg::ref_ptr<osg::Image> image_of(int w, int h, int d, GLint internal, GLenum format, GLenum type, const void* data, std::size_t bytes) {
    osg::ref_ptr<osg::Image> img = new osg::Image;
    img->allocateImage(w, h, d, format, type);
    img->setInternalTextureFormat(internal);
    if (data) std::memcpy(img->data(), data, bytes);
    else std::memset(img->data(), 0, img->getTotalSizeInBytes());
    return img;
}

template <class T>
void plain_texture(T* t, bool linear) {
    t->setFilter(osg::Texture::MIN_FILTER, linear ? osg::Texture::LINEAR : osg::Texture::NEAREST);
    t->setFilter(osg::Texture::MAG_FILTER, linear ? osg::Texture::LINEAR : osg::Texture::NEAREST);
    t->setWrap(osg::Texture::WRAP_S, osg::Texture::CLAMP_TO_EDGE);
    t->setWrap(osg::Texture::WRAP_T, osg::Texture::CLAMP_TO_EDGE);
    t->setResizeNonPowerOfTwoHint(false);
    t->setUseHardwareMipMapGeneration(false);
    t->setUnRefImageDataAfterApply(false);
}

// A 2D array texture from `layers` RGBA float layers of w x h.
osg::ref_ptr<osg::Texture2DArray> array_texture(int w, int h, int layers, GLint internal, const std::vector<float>& rgba, bool linear) {
    osg::ref_ptr<osg::Texture2DArray> t = new osg::Texture2DArray;
    t->setTextureSize(w, h, layers);
    t->setInternalFormat(internal);
    t->setSourceFormat(GL_RGBA);
    t->setSourceType(GL_FLOAT);
    const std::size_t layer_floats = static_cast<std::size_t>(w) * h * 4;
    for (int l = 0; l < layers; ++l)
        t->setImage(static_cast<unsigned>(l),
                    image_of(w, h, 1, internal, GL_RGBA, GL_FLOAT, rgba.data() + l * layer_floats, layer_floats * sizeof(float)));
    plain_texture(t.get(), linear);
    return t;
}

osg::ref_ptr<osg::Texture2D> rgba_texture(int w, int h, GLint internal, const std::vector<float>& rgba) {
    osg::ref_ptr<osg::Texture2D> t = new osg::Texture2D;
    t->setImage(image_of(w, h, 1, internal, GL_RGBA, GL_FLOAT, rgba.data(), rgba.size() * sizeof(float)));
    t->setInternalFormat(internal);
    plain_texture(t.get(), false);
    return t;
}

osg::ref_ptr<osg::Program> program_of(const detail::Sources& s, const std::string& name) {
    osg::ref_ptr<osg::Program> p = new osg::Program;
    p->setName(name);
    p->addShader(new osg::Shader(osg::Shader::VERTEX, s.vertex));
    p->addShader(new osg::Shader(osg::Shader::FRAGMENT, s.fragment));
    return p;
}

osg::ref_ptr<SlfGeometry> geometry_of(const MeshArrays& m, bool with_frames) {
    osg::ref_ptr<SlfGeometry> g = new SlfGeometry;
    const std::size_t n = m.positions.size() / 3;
    osg::ref_ptr<osg::Vec3Array> p = new osg::Vec3Array(n), nn = new osg::Vec3Array(n), t = new osg::Vec3Array(n);
    osg::ref_ptr<osg::Vec2Array> uv = new osg::Vec2Array(n);
    for (std::size_t i = 0; i < n; ++i) {
        (*p)[i].set(m.positions[i * 3], m.positions[i * 3 + 1], m.positions[i * 3 + 2]);
        if (m.normals.size() == n * 3) (*nn)[i].set(m.normals[i * 3], m.normals[i * 3 + 1], m.normals[i * 3 + 2]);
        if (m.tangents.size() == n * 3) (*t)[i].set(m.tangents[i * 3], m.tangents[i * 3 + 1], m.tangents[i * 3 + 2]);
        if (m.uvs.size() == n * 2) (*uv)[i].set(m.uvs[i * 2], m.uvs[i * 2 + 1]);
    }
    // Generic attributes at mesh.vert's locations; the vertex array too (it aliases attribute 0
    // in a compatibility context), for OSG's bounds and intersection visitors.
    g->setVertexArray(p.get());
    g->setVertexAttribArray(0, p.get(), osg::Array::BIND_PER_VERTEX);
    if (with_frames) {
        g->setVertexAttribArray(1, nn.get(), osg::Array::BIND_PER_VERTEX);
        g->setVertexAttribArray(2, t.get(), osg::Array::BIND_PER_VERTEX);
        g->setVertexAttribArray(3, uv.get(), osg::Array::BIND_PER_VERTEX);
    }
    osg::ref_ptr<osg::DrawElementsUInt> tris = new osg::DrawElementsUInt(GL_TRIANGLES, m.indices.begin(), m.indices.end());
    g->addPrimitiveSet(tris.get());
    return g;
}

// Depth-tested, back faces culled where the mesh culls them (slf's draw()).
void raster_state(osg::StateSet* ss, bool cull_back) {
    ss->setMode(GL_DEPTH_TEST, osg::StateAttribute::ON);
    ss->setAttributeAndModes(new osg::Depth(osg::Depth::LESS), osg::StateAttribute::ON);
    ss->setMode(GL_BLEND, osg::StateAttribute::OFF);
    ss->setMode(GL_LIGHTING, osg::StateAttribute::OFF);
    if (cull_back) ss->setAttributeAndModes(new osg::CullFace(osg::CullFace::BACK), osg::StateAttribute::ON);
    else ss->setMode(GL_CULL_FACE, osg::StateAttribute::OFF);
}

osg::ref_ptr<osg::Uniform> ivec2_array(const char* name, const std::vector<std::array<int, 2>>& v) {
    osg::ref_ptr<osg::Uniform> u = new osg::Uniform(osg::Uniform::INT_VEC2, name, static_cast<int>(v.size()));
    for (std::size_t i = 0; i < v.size(); ++i) u->setElement(static_cast<unsigned>(i), v[i][0], v[i][1]);
    return u;
}

// The texel-space pass (slf_texel.frag over fullscreen.vert) into `shaded`: for a mip chain
// one pre-render camera per level into that level, else one camera into the packed atlas with
// one viewport per level.
osg::ref_ptr<osg::Group> texel_pass(const SlfArrays& s, osg::Texture2D* shaded, const std::string& name) {
    osg::ref_ptr<osg::Group> pass = new osg::Group;
    pass->setName(name + " texel pass");
    osg::StateSet* ss = pass->getOrCreateStateSet();
    ss->setAttribute(program_of(detail::texel_program(s.components), "slf_texel"),
                     osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
    ss->setMode(GL_DEPTH_TEST, osg::StateAttribute::OFF | osg::StateAttribute::OVERRIDE);
    ss->setMode(GL_CULL_FACE, osg::StateAttribute::OFF | osg::StateAttribute::OVERRIDE);
    ss->setMode(GL_BLEND, osg::StateAttribute::OFF | osg::StateAttribute::OVERRIDE);
    auto camera = [&](int level, int w, int h) {
        osg::ref_ptr<osg::Camera> c = new osg::Camera;
        c->setRenderOrder(osg::Camera::PRE_RENDER);
        c->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
        c->setReferenceFrame(osg::Transform::ABSOLUTE_RF);
        c->setViewMatrix(osg::Matrix::identity());
        c->setProjectionMatrix(osg::Matrix::identity());
        c->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
        c->setClearMask(0);  // every texel of the target is written (0 where undefined)
        c->setViewport(0, 0, w, h);
        c->setCullingActive(false);
        c->attach(osg::Camera::COLOR_BUFFER0, shaded, static_cast<unsigned>(level));
        pass->addChild(c.get());
        return c;
    };
    if (s.mipmapped) {
        for (int l = 0; l < s.levels; ++l) {
            const auto& sz = s.size[static_cast<std::size_t>(l)];
            osg::ref_ptr<osg::Camera> c = camera(l, sz[0], sz[1]);
            osg::ref_ptr<osg::Geode> geode = new osg::Geode;
            geode->addDrawable(new FullscreenTriangle);
            const auto& o = s.origin[static_cast<std::size_t>(l)];
            geode->getOrCreateStateSet()->addUniform(new osg::Uniform("u_offset", o[0], o[1]));
            c->addChild(geode.get());
        }
    } else {
        osg::ref_ptr<osg::Camera> c = camera(0, s.packed_width, s.packed_height);
        for (int l = 0; l < s.levels; ++l) {
            const auto& o = s.origin[static_cast<std::size_t>(l)];
            const auto& sz = s.size[static_cast<std::size_t>(l)];
            osg::ref_ptr<osg::Geode> geode = new osg::Geode;
            geode->addDrawable(new FullscreenTriangle);
            osg::StateSet* gs = geode->getOrCreateStateSet();
            gs->setAttribute(new osg::Viewport(o[0], o[1], sz[0], sz[1]));
            gs->addUniform(new osg::Uniform("u_offset", 0, 0));
            c->addChild(geode.get());
        }
    }
    return pass;
}

}  // namespace

std::string check_context(unsigned int context_id) {
    const osg::GLExtensions* ext = osg::GLExtensions::Get(context_id, false);
    if (!ext) return {};  // not known yet: the draw's shader compilation reports it
    if (ext->glVersion + 1e-3f >= kRequiredGlVersion && ext->glslLanguageVersion + 1e-3f >= kRequiredGlVersion) return {};
    std::ostringstream s;
    s << "error: osgSLF needs an OpenGL 4.5 context with GLSL 4.50 (compatibility profile for Debian's OSG 3.6, built for GL2); "
         "this context has OpenGL "
      << ext->glVersion << " / GLSL " << ext->glslLanguageVersion << ": the SLF objects are not drawn";
    return s.str();
}

Options parse_options(const std::string& text) {
    Options o;
    std::istringstream in(text);
    for (std::string item; in >> item;) {
        const auto eq = item.find('=');
        const std::string key = item.substr(0, eq), value = eq == std::string::npos ? std::string() : item.substr(eq + 1);
        auto bad = [&](const char* expected) { return std::runtime_error("osgDB option '" + item + "': expected " + expected); };
        if (eq == std::string::npos) throw bad("KEY=VALUE (mesh, shading, filter, lod_bias)");
        if (key == "mesh") {
            o.mesh = value;
        } else if (key == "shading") {
            if (value == "texel") o.shading = Shading::Texel;
            else if (value == "fragment") o.shading = Shading::Fragment;
            else throw bad("shading=texel or shading=fragment");
        } else if (key == "filter") {
            if (value == "nearest") o.filter = Filter::Nearest;
            else if (value == "bilinear") o.filter = Filter::Bilinear;
            else if (value == "trilinear") o.filter = Filter::Trilinear;
            else throw bad("filter=nearest, bilinear or trilinear");
        } else if (key == "lod_bias") {
            try {
                std::size_t used = 0;
                o.lod_bias = std::stof(value, &used);
                if (used != value.size() || !std::isfinite(o.lod_bias)) throw std::invalid_argument(value);
            } catch (const std::exception&) {
                throw bad("lod_bias=NUMBER");
            }
        } else {
            throw bad("one of the keys mesh, shading, filter, lod_bias");
        }
    }
    return o;
}

osg::ref_ptr<osg::Group> create_object(const std::string& slfc_path, const std::string& mesh_path, const Options& options) {
    const detail::ObjectArrays obj = detail::load_object(slfc_path, mesh_path);
    const SlfArrays& s = obj.slf;
    const bool texel = options.shading == Shading::Texel;
    if (texel && !s.texel_error.empty()) throw std::runtime_error(s.texel_error);

    osg::ref_ptr<osg::Group> root = new osg::Group;
    root->setName(slfc_path);
    root->setCullCallback(new EyeCallback);

    // Units 0-2: bases, clusters, weights (slf_common.glsl's bindings).
    osg::ref_ptr<osg::Texture2DArray> bases = array_texture(s.map_side, s.map_side, s.layers, GL_RGBA32F_ARB, s.bases, true);
    osg::ref_ptr<osg::Texture2D> clusters = new osg::Texture2D;
    clusters->setImage(image_of(s.packed_width, s.packed_height, 1, GL_R16UI, GL_RED_INTEGER_EXT, GL_UNSIGNED_SHORT, s.clusters.data(),
                                s.clusters.size() * sizeof(std::uint16_t)));
    clusters->setInternalFormat(GL_R16UI);
    plain_texture(clusters.get(), false);
    osg::ref_ptr<osg::Texture2DArray> weights = array_texture(s.packed_width, s.packed_height, s.weight_layers,
                                                              s.half_weights ? GL_RGBA16F_ARB : GL_RGBA32F_ARB, s.weights, false);
    auto bind_slf = [&](osg::StateSet* ss) {
        ss->setTextureAttribute(0, bases.get());
        ss->setTextureAttribute(1, clusters.get());
        ss->setTextureAttribute(2, weights.get());
    };

    // Unit 3 (texel shading): the radiance atlas, a GL mip chain or the packed layout.
    osg::ref_ptr<osg::Texture2D> shaded;
    osg::ref_ptr<osg::Sampler> sampler;
    if (texel) {
        shaded = new osg::Texture2D;
        const int w = s.mipmapped ? s.atlas_width : s.packed_width, h = s.mipmapped ? s.atlas_height : s.packed_height;
        shaded->setTextureSize(w, h);
        shaded->setInternalFormat(GL_RGBA16F_ARB);
        shaded->setSourceFormat(GL_RGBA);
        shaded->setSourceType(GL_FLOAT);
        if (s.mipmapped) {
            // s.levels levels, as slf render allocates them (OSG 3.6 uses glTexStorage2D in a GL
            // 4.2+ context: an immutable, complete chain); the texel pass writes every texel of each.
            shaded->setNumMipmapLevels(static_cast<unsigned>(s.levels));
            shaded->allocateMipmapLevels();
        }
        plain_texture(shaded.get(), true);
        if (s.mipmapped) {
            // The filter modes as GL's (slf_material.cpp's bind()): level floor(lambda + 0.5) for
            // nearest and bilinear, a blend of the two around lambda for trilinear. On a sampler
            // object (unit 3 of the mesh's StateSet), not the texture: OSG regenerates the mip
            // chain of a texture with a mipmap filter whenever a camera's FBO attaches it, which
            // would overwrite the levels the texel pass shades.
            sampler = new osg::Sampler;
            sampler->setFilter(osg::Texture::MIN_FILTER, options.filter == Filter::Nearest    ? osg::Texture::NEAREST_MIPMAP_NEAREST
                                                         : options.filter == Filter::Bilinear ? osg::Texture::LINEAR_MIPMAP_NEAREST
                                                                                              : osg::Texture::LINEAR_MIPMAP_LINEAR);
            sampler->setFilter(osg::Texture::MAG_FILTER,
                               options.filter == Filter::Nearest ? osg::Texture::NEAREST : osg::Texture::LINEAR);
            sampler->setWrap(osg::Texture::WRAP_S, osg::Texture::CLAMP_TO_EDGE);
            sampler->setWrap(osg::Texture::WRAP_T, osg::Texture::CLAMP_TO_EDGE);
            sampler->setMinLOD(0.0f);
            sampler->setMaxLOD(static_cast<float>(s.levels - 1));
            sampler->setLODBias(options.lod_bias);
        }
        osg::ref_ptr<osg::Group> pass = texel_pass(s, shaded.get(), slfc_path);
        osg::StateSet* ps = pass->getOrCreateStateSet();
        bind_slf(ps);
        ps->setTextureAttribute(4, rgba_texture(s.packed_width, s.packed_height, GL_RGBA32F_ARB, s.position).get());
        ps->setTextureAttribute(5, rgba_texture(s.packed_width, s.packed_height, GL_RGBA16F_ARB, s.normal).get());
        ps->setTextureAttribute(6, rgba_texture(s.packed_width, s.packed_height, GL_RGBA16F_ARB, s.tangent).get());
        root->addChild(pass.get());
    }

    // The mesh with the SLF material.
    osg::ref_ptr<osg::Geode> geode = new osg::Geode;
    geode->setName(slfc_path + " mesh");
    geode->addDrawable(geometry_of(obj.mesh, true).get());
    osg::StateSet* ss = geode->getOrCreateStateSet();
    ss->setAttribute(program_of(detail::slf_program(s.components, static_cast<int>(options.filter), texel ? 0 : 1, s.mipmapped), "slf"));
    bind_slf(ss);
    if (texel) ss->setTextureAttribute(3, shaded.get());
    if (sampler) ss->setTextureAttribute(3, sampler.get());
    raster_state(ss, obj.mesh.cull_back);
    ss->addUniform(new osg::Uniform("u_atlas_size", osg::Vec2f(static_cast<float>(s.atlas_width), static_cast<float>(s.atlas_height))));
    ss->addUniform(
        new osg::Uniform("u_packed_size", osg::Vec2f(static_cast<float>(s.packed_width), static_cast<float>(s.packed_height))));
    ss->addUniform(new osg::Uniform("u_levels", s.levels));
    ss->addUniform(new osg::Uniform("u_lod_bias", options.lod_bias));
    ss->addUniform(ivec2_array("u_level_origin", s.origin).get());
    ss->addUniform(ivec2_array("u_level_size", s.size).get());
    root->addChild(geode.get());
    return root;
}

namespace detail {

osg::ref_ptr<osg::Geode> emissive_geode(const MeshArrays& m, const osg::Vec3& radiance, const std::string& name) {
    osg::ref_ptr<osg::Geode> geode = new osg::Geode;
    geode->setName(name);
    geode->addDrawable(geometry_of(m, false).get());
    osg::StateSet* ss = geode->getOrCreateStateSet();
    ss->setAttribute(program_of(emissive_program(), "emissive"));
    ss->addUniform(new osg::Uniform("u_radiance", osg::Vec3f(radiance)));
    raster_state(ss, m.cull_back);
    return geode;
}

}  // namespace detail

osg::ref_ptr<osg::Geode> create_emissive(const std::string& mesh_path, const osg::Vec3& radiance) {
    return detail::emissive_geode(detail::load_plain_mesh(mesh_path), radiance, mesh_path);
}

}  // namespace osgSLF
