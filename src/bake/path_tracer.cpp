// E. Veach and L. Guibas 1995, "Optimally Combining Sampling Techniques for Monte Carlo
// Rendering", SIGGRAPH (multiple importance sampling, power heuristic).
// J. Arvo 1995, "Stratified Sampling of Spherical Triangles", SIGGRAPH (area sampling of planar
// luminaires and the solid-angle density d^2 / (A cos)).
// M. Pharr, W. Jakob, G. Humphreys 2016, "Physically Based Rendering", 3rd ed. (piecewise-constant
// 2D distributions for environment maps, 13.6.7 and 14.2.4; Russian roulette, 13.7).
// B. Walter, S. Marschner, H. Li, K. Torrance 2007, "Microfacet Models for Refraction through
// Rough Surfaces", EGSR (GGX distribution and its sampling).
// E. Heitz 2014, "Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT.
// I. Wald et al. 2014, "Embree: A Kernel Framework for Efficient CPU Ray Tracing", SIGGRAPH.
#include "slf/bake/path_tracer.h"

#include "slf/bake/direction_cells.h"

#include "slf/core/colour.h"
#include "slf/core/error.h"
#include "slf/core/microfacet.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"
#include "slf/slf/exr_io.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>

namespace slf {

namespace {

constexpr float kShadowEpsilon = 1e-4f;  // shadow rays stop this fraction short of the light
// The shared first vertex's GGX share (ViewLobes): one half, as every view's lobe needs its samples.
constexpr float kSpecularSampleFraction = 0.5f;
// The GGX lobe's share of a path vertex's non-mirror samples: in proportion to the lobes'
// reflectances -- luminance of the diffuse albedo, and for the GGX lobe its Schlick Fresnel
// averaged over the cosine-weighted hemisphere, F0 + (1 - F0) / 21 -- kept within [0.1, 0.9] so
// that neither lobe goes unsampled. (A 4 % lobe beside a bright diffuse one takes 10 %, not half.)
constexpr float kMinLobeFraction = 0.1f;
float specular_sample_fraction(const SurfaceMaterial& m) {
    if (!(m.specular > 0)) return 0.0f;
    const float wd = std::max(0.0f, luminance(m.diffuse)), ws = m.specular + (1 - m.specular) / 21;
    return std::clamp(ws / (wd + ws), kMinLobeFraction, 1 - kMinLobeFraction);
}
constexpr float kInf = std::numeric_limits<float>::infinity();

float power_heuristic(float a, float b) {
    float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0 ? a2 / (a2 + b2) : 0.0f;
}

// The non-mirror part of a SurfaceMaterial, local directions (z up), both above the surface.
// Burley's diffuse factor (B. Burley 2012, "Physically-Based Shading at Disney", SIGGRAPH course;
// Blender's Principled BSDF v1): (1 + (F_D90 - 1) (1 - cos_i)^5) (1 + (F_D90 - 1) (1 - cos_o)^5),
// F_D90 = 0.5 + 2 r cos^2 theta_d, r the perceptual roughness (sqrt of the GGX alpha the
// importer stores, docs/conventions.md "Imported scenes"), theta_d between wi and the half vector.
float burley_factor(const SurfaceMaterial& m, const Vec3f& wi, const Vec3f& wo) {
    const Vec3f h = (wi + wo).normalized();
    const float cos_d = std::clamp(wi.dot(h), 0.0f, 1.0f);
    const float fd90 = 0.5f + 2 * std::sqrt(std::max(0.0f, m.roughness)) * cos_d * cos_d;
    auto schlick = [](float c) {
        const float x = 1 - std::clamp(c, 0.0f, 1.0f), x2 = x * x;
        return x2 * x2 * x;
    };
    return (1 + (fd90 - 1) * schlick(wi.z())) * (1 + (fd90 - 1) * schlick(wo.z()));
}

Vec3f eval_bsdf(const SurfaceMaterial& m, const Vec3f& wi, const Vec3f& wo, bool burley = false) {
    if (wi.z() <= 0 || wo.z() <= 0) return Vec3f::Zero();
    Vec3f f = m.diffuse / kPi;
    if (burley) f *= burley_factor(m, wi, wo);
    if (m.specular > 0) {
        Vec3f h = (wi + wo).normalized();
        float fresnel = m.specular + (1 - m.specular) * std::pow(1 - std::clamp(wo.dot(h), 0.0f, 1.0f), 5.0f);
        f += Vec3f::Constant(ggx_ndf(h.z(), m.roughness) * ggx_visibility(wo.z(), wi.z(), m.roughness) * fresnel);
    }
    return (1 - m.mirror) * f;
}

float pdf_bsdf(const SurfaceMaterial& m, const Vec3f& wi, const Vec3f& wo) {
    if (wi.z() <= 0 || wo.z() <= 0) return 0;
    const float ps = specular_sample_fraction(m);
    float p = (1 - ps) * wi.z() / kPi;
    if (ps > 0) {
        Vec3f h = (wi + wo).normalized();
        float wo_h = wo.dot(h);
        if (wo_h > 0) p += ps * ggx_ndf(h.z(), m.roughness) * h.z() / (4 * wo_h);
    }
    return (1 - m.mirror) * p;
}

struct BsdfSample {
    Vec3f wi;      // local
    Vec3f weight;  // f cos / pdf
    float pdf = 0;
    bool specular = false;
};

bool sample_bsdf(const SurfaceMaterial& m, const Vec3f& wo, Pcg32& rng, BsdfSample& s, bool burley = false) {
    float u0 = rng.next();
    Vec2f u = rng.next2();
    if (u0 < m.mirror) {
        s.wi = Vec3f(-wo.x(), -wo.y(), wo.z());
        s.weight = Vec3f::Ones();
        s.pdf = 0;
        s.specular = true;
        return wo.z() > 0;
    }
    const float ps = specular_sample_fraction(m);
    float v = (u0 - m.mirror) / (1 - m.mirror);  // reuse the lobe choice's remainder
    if (v < ps) {
        float a2 = m.roughness * m.roughness;
        float cos_h = std::sqrt((1 - u.x()) / (1 + (a2 - 1) * u.x()));
        float sin_h = std::sqrt(std::max(0.0f, 1 - cos_h * cos_h)), phi = 2 * kPi * u.y();
        Vec3f h(sin_h * std::cos(phi), sin_h * std::sin(phi), cos_h);
        s.wi = 2 * wo.dot(h) * h - wo;
    } else {
        float r = std::sqrt(u.x()), phi = 2 * kPi * u.y();
        s.wi = Vec3f(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1 - u.x())));
    }
    s.specular = false;
    s.pdf = pdf_bsdf(m, s.wi, wo);
    if (!(s.pdf > 0)) return false;
    s.weight = eval_bsdf(m, s.wi, wo, burley) * s.wi.z() / s.pdf;
    return true;
}

// Piecewise-constant 2D distribution over [0, 1]^2 (pbrt's Distribution2D).
struct Distribution2D {
    int w = 0, h = 0;
    std::vector<float> func, cond_cdf, marg_cdf;  // cond_cdf: h rows of w + 1, marg_cdf: h + 1
    std::vector<float> row_integral;
    float integral = 0;

    void build(const std::vector<float>& f, int width, int height) {
        w = width, h = height, func = f;
        cond_cdf.assign(static_cast<size_t>(h) * (w + 1), 0);
        row_integral.assign(static_cast<size_t>(h), 0);
        marg_cdf.assign(static_cast<size_t>(h) + 1, 0);
        for (int y = 0; y < h; ++y) {
            float* c = &cond_cdf[static_cast<size_t>(y) * (w + 1)];
            for (int x = 0; x < w; ++x) c[x + 1] = c[x] + func[static_cast<size_t>(y) * w + x] / w;
            row_integral[static_cast<size_t>(y)] = c[w];
            for (int x = 1; x <= w; ++x) c[x] = c[w] > 0 ? c[x] / c[w] : float(x) / w;
            marg_cdf[static_cast<size_t>(y) + 1] = marg_cdf[static_cast<size_t>(y)] + row_integral[static_cast<size_t>(y)] / h;
        }
        integral = marg_cdf[static_cast<size_t>(h)];
        for (int y = 1; y <= h; ++y)
            marg_cdf[static_cast<size_t>(y)] = integral > 0 ? marg_cdf[static_cast<size_t>(y)] / integral : float(y) / h;
    }
    static int find(const float* cdf, int n, float u) {  // largest i with cdf[i] <= u, i < n
        int i = static_cast<int>(std::upper_bound(cdf, cdf + n + 1, u) - cdf) - 1;
        return std::clamp(i, 0, n - 1);
    }
    Vec2f sample(const Vec2f& u, float& pdf) const {
        int y = find(marg_cdf.data(), h, u.y());
        float dy = (u.y() - marg_cdf[static_cast<size_t>(y)]) /
                   std::max(marg_cdf[static_cast<size_t>(y) + 1] - marg_cdf[static_cast<size_t>(y)], 1e-30f);
        const float* c = &cond_cdf[static_cast<size_t>(y) * (w + 1)];
        int x = find(c, w, u.x());
        float dx = (u.x() - c[x]) / std::max(c[x + 1] - c[x], 1e-30f);
        pdf = integral > 0 ? func[static_cast<size_t>(y) * w + x] / integral : 0;
        return {(x + std::clamp(dx, 0.0f, 1.0f)) / w, (y + std::clamp(dy, 0.0f, 1.0f)) / h};
    }
    float pdf(const Vec2f& uv) const {
        int x = std::clamp(static_cast<int>(uv.x() * w), 0, w - 1), y = std::clamp(static_cast<int>(uv.y() * h), 0, h - 1);
        return integral > 0 ? func[static_cast<size_t>(y) * w + x] / integral : 0;
    }
};

struct EnvMap {
    int w = 0, h = 0;
    std::vector<Vec3f> rgb;
    Distribution2D dist;

    float rotate_deg = 0;

    // Blender's mapping (scene.h): the importance sampling's density over uv is the same up to
    // the mirror and the turn, which keep |du dv| per solid angle.
    Vec2f uv_of(const Vec3f& d) const { return equirect_uv(d, rotate_deg); }
    Vec3f dir_of(const Vec2f& uv) const { return equirect_direction(uv, rotate_deg); }
    Vec3f lookup(const Vec3f& d) const {
        Vec2f uv = uv_of(d);
        int x = std::clamp(static_cast<int>(uv.x() * w), 0, w - 1), y = std::clamp(static_cast<int>(uv.y() * h), 0, h - 1);
        return rgb[static_cast<size_t>(y) * w + x];
    }
};

enum class GeomKind { Object, Surface, Light };
struct GeomRecord {
    GeomKind kind;
    const Mesh* mesh = nullptr;  // Object, Surface
    const SurfaceMaterial* material = nullptr;
    int light = -1;
    int first_emitter = -1;  // an emissive Surface: the emitter of its triangle 0 (one per triangle)
};

// What next-event estimation can pick, in this order: the quad lights (emitter i = light i), the
// triangles of emissive surfaces, point and spot lights, directional lights, the environment.
enum class EmitterKind { Quad, Triangle, Point, Directional, Environment };
struct Emitter {
    EmitterKind kind;
    int index = 0;                // into scene.lights / point_lights / directional_lights
    unsigned geom = 0, prim = 0;  // Triangle
};

struct Vertex {
    Vec3f p, ng;  // ng on the side the path arrived from
    Frame frame;
    const SurfaceMaterial* material;
    const Btf* btf = nullptr;  // set: reflects by this BTF's spatial texel btf_texel
    std::size_t btf_texel = 0;
    // A textured material evaluated at the vertex (`textured`): *material with its diffuse colour
    // and emission read from its textures at the vertex's material uv (texture pointers null).
    bool textured = false;
    SurfaceMaterial local;
    const SurfaceMaterial& mat() const { return textured ? local : *material; }
    bool burley = false;  // Burley's diffuse instead of Lambert's (PathTracerOptions::burley_diffuse)
    // Binds `m`, or its evaluation at `uv` when textured; `diffuse`, when given, replaces the
    // diffuse colour (an object texel's albedo averaged over its footprint).
    void bind(const SurfaceMaterial* m, const Vec2f& uv, const Vec3f* diffuse = nullptr) {
        material = m;
        textured = m->is_textured() || diffuse;
        if (!textured) return;
        local.mirror = m->mirror, local.specular = m->specular, local.roughness = m->roughness;
        local.emission = m->emission_texture ? m->emission_texture->evaluate(uv) : m->emission;
        if (m->metallic_roughness_texture) {  // the metallic-roughness form: the colour is the base colour
            const Vec3f base = diffuse ? *diffuse : m->diffuse_texture ? m->diffuse_texture->evaluate(uv) : m->base_colour;
            const Vec3f mr = m->metallic_roughness_texture->evaluate_exact(uv);  // G roughness, B metallic
            const MetallicRoughnessLobes lobes = metallic_roughness_lobes(base, mr.z(), mr.y());
            local.diffuse = lobes.diffuse, local.specular = lobes.specular, local.roughness = lobes.roughness;
            return;
        }
        local.diffuse = diffuse ? *diffuse : m->diffuse_texture ? m->diffuse_texture->evaluate(uv) : m->diffuse;
    }
};

// The material uv of a point with barycentrics (w0, u, v) on triangle `prim` (zero without).
Vec2f material_uv_at(const Mesh& m, unsigned prim, float w0, float u, float v) {
    if (m.material_uvs.size() != m.positions.size()) return Vec2f::Zero();
    const auto& tri = m.triangles[prim];
    return w0 * m.material_uvs[tri[0]] + u * m.material_uvs[tri[1]] + v * m.material_uvs[tri[2]];
}

// The shading normal perturbed by a tangent-space normal map at material uv `uv`
// (docs/conventions.md, "Normal maps"): n' = normalize(x t + y b + z n), (x, y, z) the filtered
// map times (scale, scale, 1), t the material tangent orthogonalised against the unit normal n,
// b = w (n x t). False (n stays) where the map is exactly flat, (0, 0, 1), or the result degenerate.
bool normal_mapped(const MaterialTexture& map, const Vec2f& uv, const Vec3f& n, const Vec4f& tangent, Vec3f& out) {
    const Vec3f m = map.evaluate_exact(uv);
    if (m == Vec3f::UnitZ()) return false;
    Vec3f t = tangent.head<3>() - n * n.dot(tangent.head<3>());
    if (!(t.norm() > 1e-6f)) t = Frame::from_normal(n).t;
    t.normalize();
    const Vec3f b = (tangent.w() < 0 ? -1.0f : 1.0f) * n.cross(t);
    const Vec3f p = m.x() * t + m.y() * b + m.z() * n;
    const float len = p.norm();
    if (!(len > 1e-6f) || !p.allFinite()) return false;
    out = p / len;
    return true;
}

// An SLF texel's BSDF frame under its material's normal map (false: the texel's frame as it is).
bool texel_shading_frame(const SurfaceMaterial& m, const AtlasTexel& texel, Frame& frame) {
    Vec3f n;
    if (!m.normal_texture || !normal_mapped(*m.normal_texture, texel.material_uv, texel.frame.n, texel.material_tangent, n)) return false;
    frame = Frame::from_normal_tangent(n, texel.frame.t);
    return true;
}

constexpr float kUniformHemispherePdf = 1.0f / (2 * kPi);

float triangle_area(const Mesh& m, unsigned prim) {
    const auto& t = m.triangles[prim];
    return 0.5f * (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]).norm();
}

// f cos theta_i of a vertex, local directions: the material's BSDF times the cosine, or the BTF's
// apparent BRDF as it is (the cosine is in it).
Vec3f eval_cos(const Vertex& v, const Vec3f& wi, const Vec3f& wo) {
    if (wi.z() <= 0 || wo.z() <= 0) return Vec3f::Zero();
    if (v.btf) return v.btf->interpolate(v.btf_texel, wi, wo).cwiseMax(0.0f);
    return eval_bsdf(v.mat(), wi, wo, v.burley) * wi.z();
}

float pdf_vertex(const Vertex& v, const Vec3f& wi, const Vec3f& wo) {
    if (v.btf) return wi.z() > 0 && wo.z() > 0 ? kUniformHemispherePdf : 0.0f;
    return pdf_bsdf(v.mat(), wi, wo);
}

bool sample_vertex(const Vertex& v, const Vec3f& wo, Pcg32& rng, BsdfSample& s) {
    if (!v.btf) return sample_bsdf(v.mat(), wo, rng, s, v.burley);
    (void)rng.next();  // the lobe choice, drawn as for materials: streams stay aligned
    Vec2f u = rng.next2();
    float z = u.x(), r = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * kPi * u.y();
    s.wi = Vec3f(r * std::cos(phi), r * std::sin(phi), z);
    s.specular = false;
    s.pdf = kUniformHemispherePdf;
    if (!(wo.z() > 0) || !(s.wi.z() > 0)) return false;
    s.weight = eval_cos(v, s.wi, wo) / s.pdf;
    return true;
}

// The non-mirror part of a material seen from a set of view directions at once (local frame):
// f_d(wi) = (1 - mirror) (diffuse / pi + s_d(wi)) with s_d the GGX lobe (Fresnel included) of
// view d, and the mixture density that draws wi: the cosine lobe with probability
// diffuse_fraction, else the GGX lobe of a view chosen uniformly (one-sample MIS over the mixture;
// Veach 1997, 9.2.4).
struct ViewLobes {
    const SurfaceMaterial* material = nullptr;
    const std::vector<Vec3f>* views = nullptr;  // local, above the surface (not owned)
    float diffuse_fraction = 1;
    // Views may lie below the horizon (a normal-mapped frame): their lobes are zero there.
    bool views_below = false;

    // Fills spec[d] = s_d(wi) for every view and returns the mixture density of wi (local, z > 0).
    float evaluate(const Vec3f& wi, float* spec) const {
        const SurfaceMaterial& m = *material;
        const std::vector<Vec3f>& wo = *views;
        const float cos_part = diffuse_fraction * wi.z() / kPi;
        if (!(m.specular > 0)) return cos_part;
        float lobe_pdf = 0;
        for (std::size_t d = 0; d < wo.size(); ++d) {
            const Vec3f& o = wo[d];
            if (views_below && !(o.z() > 0)) spec[d] = 0;
            const Vec3f h = (wi + o).normalized();
            const float o_h = std::clamp(o.dot(h), 0.0f, 1.0f);
            const float ndf = ggx_ndf(h.z(), m.roughness);
            const float c = 1 - o_h, c2 = c * c;
            const float fresnel = m.specular + (1 - m.specular) * (c2 * c2 * c);
            if (!views_below || o.z() > 0) spec[d] = ndf * ggx_visibility(o.z(), wi.z(), m.roughness) * fresnel;
            if (o_h > 0) lobe_pdf += ndf * h.z() / (4 * o_h);
        }
        return cos_part + (1 - diffuse_fraction) * lobe_pdf / static_cast<float>(wo.size());
    }
    // A direction from the mixture (local; may lie below the surface: a sample of value zero).
    Vec3f sample(float u0, const Vec2f& u) const {
        const std::vector<Vec3f>& wo = *views;
        if (u0 < diffuse_fraction || wo.empty()) {
            const float r = std::sqrt(u.x()), phi = 2 * kPi * u.y();
            return Vec3f(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1 - u.x())));
        }
        const float t = (u0 - diffuse_fraction) / (1 - diffuse_fraction);
        const std::size_t d = std::min(wo.size() - 1, static_cast<std::size_t>(t * static_cast<float>(wo.size())));
        const float a2 = material->roughness * material->roughness;
        const float cos_h = std::sqrt((1 - u.x()) / (1 + (a2 - 1) * u.x()));
        const float sin_h = std::sqrt(std::max(0.0f, 1 - cos_h * cos_h)), phi = 2 * kPi * u.y();
        const Vec3f h(sin_h * std::cos(phi), sin_h * std::sin(phi), cos_h);
        return 2 * wo[d].dot(h) * h - wo[d];
    }
};

// The mixture's cosine-lobe probability: one half when the material has a GGX lobe, as the
// per-direction estimator draws it, so that every view's lobe gets at least the samples it got
// there; the diffuse integral gets the other half of all the views' samples.
float shared_diffuse_fraction(const SurfaceMaterial& m) { return m.specular > 0 ? 1 - kSpecularSampleFraction : 1.0f; }

// The probability with which a shared sample traces the light scattered at its hit when the
// diffuse term's indirect light comes from light tracing: only the GGX term still needs it, so in
// proportion to the GGX lobe's share of the reflectance (its hemispherical albedo bounded by
// F0 + (1 - F0) / 21 against the diffuse luminance), times 4, at least 1/8, at most 1. Unbiased
// for any value in (0, 1] (the traced light is divided by it); 0 for a material without GGX lobe.
float specular_continuation(const SurfaceMaterial& m) {
    if (!(m.specular > 0)) return 0.0f;
    const float s = m.specular + (1 - m.specular) / 21, dl = std::max(0.0f, luminance(m.diffuse));
    return std::clamp(4 * s / (s + dl), 0.125f, 1.0f);
}

}  // namespace

struct PathTracer::Impl {
    Scene scene;
    PathTracerOptions options;
    RTCDevice device = nullptr;
    RTCScene rtc = nullptr;
    std::vector<GeomRecord> geoms;
    EnvMap env_map;
    bool has_env_map = false, env_active = false;
    float offset = 1e-4f;
    Vec3f bounds_centre = Vec3f::Zero();  // of scene.bounds(), and half its diagonal
    float bounds_radius = 0;
    std::vector<Emitter> emitters;
    // Emitter selection: pmf and cdf over `emitters` (the environment last, if active).
    std::vector<float> light_pmf, light_cdf;
    mutable std::mutex error_mutex;
    mutable std::string error;  // first Embree error, set by the callback

    static void on_error(void* user, RTCError code, const char* str) noexcept {
        auto* self = static_cast<Impl*>(user);
        try {
            std::lock_guard lock(self->error_mutex);
            if (self->error.empty()) self->error = fmt::format("Embree error {}: {}", static_cast<int>(code), str ? str : "");
        } catch (...) {
        }
    }
    void raise_if_error(const char* what) const {
        std::lock_guard lock(error_mutex);
        if (!error.empty()) throw Error(scene.name, fmt::format("{} to succeed", what), error);
    }

    ~Impl() {
        if (rtc) rtcReleaseScene(rtc);
        if (device) rtcReleaseDevice(device);
    }

    void add_mesh(const Mesh& mesh, GeomRecord rec) {
        RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
        raise_if_error("creating a geometry");
        auto* v = static_cast<float*>(
            rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.positions.size()));
        auto* ix = static_cast<unsigned*>(
            rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.triangles.size()));
        raise_if_error("allocating geometry buffers");
        for (size_t i = 0; i < mesh.positions.size(); ++i)
            for (int c = 0; c < 3; ++c) v[3 * i + static_cast<size_t>(c)] = mesh.positions[i][c];
        for (size_t i = 0; i < mesh.triangles.size(); ++i)
            for (int c = 0; c < 3; ++c) ix[3 * i + static_cast<size_t>(c)] = mesh.triangles[i][static_cast<size_t>(c)];
        rtcCommitGeometry(g);
        unsigned id = rtcAttachGeometry(rtc, g);
        rtcReleaseGeometry(g);
        raise_if_error("attaching a geometry");
        SLF_CHECK(id == geoms.size());
        geoms.push_back(rec);
    }

    void build() {
        device = rtcNewDevice(nullptr);
        if (!device) throw Error(scene.name, "an Embree device", fmt::format("error {}", static_cast<int>(rtcGetDeviceError(nullptr))));
        rtcSetDeviceErrorFunction(device, &Impl::on_error, this);
        rtc = rtcNewScene(device);
        rtcSetSceneBuildQuality(rtc, options.fast_build ? RTC_BUILD_QUALITY_MEDIUM : RTC_BUILD_QUALITY_HIGH);
        add_mesh(scene.object.mesh, {GeomKind::Object, &scene.object.mesh, &options.object_material, -1});
        for (const auto& s : scene.surfaces) add_mesh(s.mesh, {GeomKind::Surface, &s.mesh, &s.material, -1});
        for (size_t l = 0; l < scene.lights.size(); ++l) {
            const auto& L = scene.lights[l];
            add_mesh(make_quad_mesh(L.corner, L.edge_u, L.edge_v), {GeomKind::Light, nullptr, nullptr, static_cast<int>(l)});
        }
        rtcCommitScene(rtc);
        raise_if_error("building the ray tracing scene");
        Vec3f lo, hi;
        scene.bounds(lo, hi);
        offset = PathTracer::kRayOffset * std::max(1.0f, (hi - lo).maxCoeff() + lo.cwiseAbs().maxCoeff());
        bounds_centre = 0.5f * (lo + hi);
        bounds_radius = 0.5f * (hi - lo).norm();
        if (!scene.environment.map.empty()) {
            RgbaImage img = read_rgba_exr(scene.environment.map);
            env_map.w = img.width, env_map.h = img.height;
            env_map.rotate_deg = scene.environment.rotate_deg;
            env_map.rgb.resize(static_cast<size_t>(img.width) * img.height);
            std::vector<float> f(env_map.rgb.size());
            // Values negative only by half-float or lossy (DWA) rounding -- |v| at most
            // PathTracer::kEnvNegativeRounding of the map's largest value -- are clamped to 0 with a warning
            // (Poly Haven-style DWAB HDRIs hold such texels); larger negatives are refused.
            float peak = 0;
            for (std::size_t i = 0; i < env_map.rgb.size(); ++i)
                for (int k = 0; k < 3; ++k)
                    if (std::isfinite(img.rgba[4 * i + k])) peak = std::max(peak, img.rgba[4 * i + k]);
            const float allowed = PathTracer::kEnvNegativeRounding * peak;
            std::size_t clamped = 0;
            float most_negative = 0;
            for (int y = 0; y < img.height; ++y) {
                float sin_theta = std::sin(kPi * (y + 0.5f) / img.height);
                for (int x = 0; x < img.width; ++x) {
                    size_t i = static_cast<size_t>(y) * img.width + x;
                    Vec3f c(img.rgba[4 * i], img.rgba[4 * i + 1], img.rgba[4 * i + 2]);
                    if (c.allFinite() && c.minCoeff() < 0 && c.minCoeff() >= -allowed) {
                        ++clamped, most_negative = std::min(most_negative, c.minCoeff());
                        c = c.cwiseMax(0.0f);
                    }
                    if (!c.allFinite() || c.minCoeff() < 0)
                        throw Error(scene.environment.map.string(),
                                    fmt::format("finite radiance, non-negative or negative only by rounding (>= -{:.3g}, {} of the "
                                                "map's maximum {:.6g})",
                                                allowed, PathTracer::kEnvNegativeRounding, peak),
                                    fmt::format("({}, {}, {}) at pixel ({}, {})", c.x(), c.y(), c.z(), x, y));
                    env_map.rgb[i] = c * scene.environment.scale;
                    f[i] = luminance(env_map.rgb[i]) * sin_theta;
                }
            }
            if (clamped > 0)
                progress_message(
                    fmt::format("warning: {}: {} texels with values negative by rounding (down to {:.3g}, within {} of "
                                "the maximum {:.6g}) clamped to 0",
                                scene.environment.map.string(), clamped, most_negative, PathTracer::kEnvNegativeRounding, peak));
            env_map.dist.build(f, img.width, img.height);
            has_env_map = true;
            env_active = env_map.dist.integral > 0;
        } else {
            env_active = scene.environment.radiance.maxCoeff() > 0;
        }
        for (size_t l = 0; l < scene.lights.size(); ++l) emitters.push_back({EmitterKind::Quad, static_cast<int>(l)});
        for (unsigned g = 0; g < geoms.size(); ++g) {
            const bool may_emit = geoms[g].kind == GeomKind::Surface || (geoms[g].kind == GeomKind::Object && options.object_emits);
            if (!may_emit || !geoms[g].material->is_emissive()) continue;
            geoms[g].first_emitter = static_cast<int>(emitters.size());
            for (unsigned t = 0; t < geoms[g].mesh->triangles.size(); ++t) emitters.push_back({EmitterKind::Triangle, 0, g, t});
        }
        for (size_t l = 0; l < scene.point_lights.size(); ++l) emitters.push_back({EmitterKind::Point, static_cast<int>(l)});
        for (size_t l = 0; l < scene.directional_lights.size(); ++l) emitters.push_back({EmitterKind::Directional, static_cast<int>(l)});
        if (env_active) emitters.push_back({EmitterKind::Environment});
        build_light_selection(lo, hi);
    }

    // Power of each emitter (luminance-weighted; pbrt-v4's PowerLightSampler) and the selection
    // distribution. Uniform when asked for, or when no emitter has power.
    void build_light_selection(const Vec3f& lo, const Vec3f& hi) {
        std::vector<double> power;
        const double r = 0.5 * double((hi - lo).norm());  // the scene's bounding radius
        for (const Emitter& e : emitters) {
            switch (e.kind) {
            case EmitterKind::Quad: {
                const QuadLight& L = scene.lights[static_cast<size_t>(e.index)];
                power.push_back(kPi * double(L.area()) * std::max(0.0f, luminance(L.radiance)));
                break;
            }
            case EmitterKind::Triangle: {  // two-sided: 2 pi A L
                const GeomRecord& g = geoms[e.geom];
                power.push_back(2 * kPi * triangle_area(*g.mesh, e.prim) * std::max(0.0f, luminance(g.material->emission)));
                break;
            }
            case EmitterKind::Point: {  // 4 pi I; a spot: 2 pi (1 - (cos_inner + cos_outer) / 2) I (pbrt-v4)
                const PointLight& L = scene.point_lights[static_cast<size_t>(e.index)];
                const double solid = L.is_spot() ? 2 * kPi * (1 - 0.5 * (L.cos_inner + L.cos_outer)) : 4 * kPi;
                power.push_back(solid * std::max(0.0f, luminance(L.intensity)));
                break;
            }
            case EmitterKind::Directional:  // pi r^2 E
                power.push_back(kPi * r * r *
                                std::max(0.0f, luminance(scene.directional_lights[static_cast<size_t>(e.index)].irradiance)));
                break;
            case EmitterKind::Environment: break;
            }
        }
        if (env_active) {
            double mean = 0;  // mean luminance over the sphere
            if (has_env_map) {
                double sum = 0;
                for (int y = 0; y < env_map.h; ++y) {
                    const double sin_theta = std::sin(kPi * (y + 0.5) / env_map.h);
                    for (int x = 0; x < env_map.w; ++x) sum += luminance(env_map.rgb[static_cast<size_t>(y) * env_map.w + x]) * sin_theta;
                }
                // sum * (2 pi / W) (pi / H) is the integral over the sphere.
                mean = sum * (2 * kPi / env_map.w) * (kPi / env_map.h) / (4 * kPi);
            } else {
                mean = std::max(0.0f, luminance(scene.environment.radiance));
            }
            power.push_back(kPi * r * r * 4 * kPi * mean);
        }
        double total = 0;
        for (double p : power) total += p;
        const bool uniform = options.light_selection == LightSelection::Uniform || !(total > 0) || !std::isfinite(total);
        light_pmf.assign(power.size(), 0.0f);
        light_cdf.assign(power.size(), 0.0f);
        double acc = 0;
        for (size_t i = 0; i < power.size(); ++i) {
            const double pi = uniform ? 1.0 / double(power.size()) : power[i] / total;
            light_pmf[i] = static_cast<float>(pi);
            acc += pi;
            light_cdf[i] = static_cast<float>(acc);
        }
        if (!light_cdf.empty()) light_cdf.back() = 1.0f;
    }
    // The emitter for a uniform number u in [0, 1): the first whose cdf exceeds u, so never one
    // of probability zero (its cdf equals its predecessor's).
    int pick_light(float u) const {
        const auto k = std::upper_bound(light_cdf.begin(), light_cdf.end(), u) - light_cdf.begin();
        return std::min(static_cast<int>(k), static_cast<int>(emitters.size()) - 1);
    }
    float environment_pmf() const { return env_active ? light_pmf.back() : 0.0f; }

    // --- rays -------------------------------------------------------------------------------
    struct Hit {
        bool found = false;
        float t = 0;
        unsigned geom = 0, prim = 0;
        float u = 0, v = 0;
    };
    Hit intersect(const Vec3f& o, const Vec3f& d, RayCount& count) const {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
        RTCRayHit rh;
        rh.ray.org_x = o.x(), rh.ray.org_y = o.y(), rh.ray.org_z = o.z();
        rh.ray.dir_x = d.x(), rh.ray.dir_y = d.y(), rh.ray.dir_z = d.z();
        rh.ray.tnear = 0, rh.ray.tfar = kInf, rh.ray.time = 0, rh.ray.mask = ~0u, rh.ray.id = 0, rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(rtc, &ctx, &rh);
        ++count.rays;
        Hit h;
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
        h.found = true;
        h.t = rh.ray.tfar, h.geom = rh.hit.geomID, h.prim = rh.hit.primID, h.u = rh.hit.u, h.v = rh.hit.v;
        return h;
    }
    bool occluded(const Vec3f& o, const Vec3f& d, float tfar, RayCount& count) const {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
        RTCRay r;
        r.org_x = o.x(), r.org_y = o.y(), r.org_z = o.z();
        r.dir_x = d.x(), r.dir_y = d.y(), r.dir_z = d.z();
        r.tnear = 0, r.tfar = tfar, r.time = 0, r.mask = ~0u, r.id = 0, r.flags = 0;
        rtcOccluded1(rtc, &ctx, &r);
        ++count.rays;
        ++count.shadow_rays;
        return r.tfar < 0;
    }
    Vec3f origin(const Vec3f& p, const Vec3f& ng, const Vec3f& dir) const { return p + ng * (dir.dot(ng) >= 0 ? offset : -offset); }

    // --- emitters ---------------------------------------------------------------------------
    Vec3f environment(const Vec3f& d) const {
        if (has_env_map) return env_map.lookup(d);
        return scene.environment.radiance;
    }
    // Solid-angle density of environment light sampling at a vertex with normal n, before light
    // selection: the map's distribution, or for a constant environment the cosine lobe around n
    // (which makes a Lambertian vertex in a uniform environment a zero-variance estimate).
    float environment_pdf(const Vec3f& d, const Vec3f& n) const {
        if (!env_active) return 0;
        if (!has_env_map) return std::max(0.0f, d.dot(n)) / kPi;
        Vec2f uv = env_map.uv_of(d);
        float sin_theta = std::sin(kPi * uv.y());
        return sin_theta > 0 ? env_map.dist.pdf(uv) / (2 * kPi * kPi * sin_theta) : 0;
    }
    // Solid-angle density of uniform area sampling of triangle `prim` of an emissive surface, seen
    // along unit `wi` at distance `dist` (two-sided: |cos|).
    static float triangle_pdf(const GeomRecord& g, unsigned prim, const Vec3f& wi, float dist) {
        const float cos_l = std::abs(g.mesh->face_normal(prim).dot(wi));
        const float area = triangle_area(*g.mesh, prim);
        return cos_l > 0 && area > 0 ? dist * dist / (area * cos_l) : 0.0f;
    }
    float quad_pdf(const QuadLight& L, const Vec3f& p, const Vec3f& q) const {
        Vec3f d = q - p;
        float dist2 = d.squaredNorm();
        float cos_l = L.normal().dot(-d.normalized());
        return cos_l > 0 ? dist2 / (L.area() * cos_l) : 0;
    }

    // One emitter sample for a vertex: the direction towards it, its radiance (or a delta light's
    // radiance times the inverse-square falloff), the solid-angle pdf including the emitter's
    // selection probability, and the shadow ray towards it (not traced).
    struct LightSample {
        Vec3f wi = Vec3f::UnitZ(), le = Vec3f::Zero();
        Vec3f shadow_dir = Vec3f::UnitZ();  // the shadow ray's unit direction from the offset origin
        float pdf = 0, tfar = 0;
        bool delta = false;  // point and directional lights: no MIS (BSDF sampling never hits them)
    };
    // Draws three random numbers; false when the sample carries no light or lies below the
    // vertex's geometric surface.
    bool sample_light(const Vertex& v, Pcg32& rng, LightSample& ls) const {
        float pick = rng.next();
        Vec2f u = rng.next2();
        const int k = pick_light(pick);
        if (!(light_pmf[static_cast<size_t>(k)] > 0)) return false;
        // The shadow ray aims at q from the offset origin (pbrt-v4's SpawnRayTo): along wi from
        // there it would cross the light's plane offset * sin^2 / cos short of q, which exceeds
        // kShadowEpsilon at oblique angles, and the light itself would occlude q.
        auto aim_at = [&](const Vec3f& q) {
            const Vec3f to_q = q - origin(v.p, v.ng, ls.wi);
            const float dist_o = to_q.norm();
            ls.shadow_dir = dist_o > 0 ? Vec3f(to_q / dist_o) : ls.wi;
            ls.tfar = dist_o * (1 - kShadowEpsilon);
            return dist_o > 0;
        };
        const Emitter& e = emitters[static_cast<size_t>(k)];
        switch (e.kind) {
        case EmitterKind::Quad: {
            const QuadLight& L = scene.lights[static_cast<size_t>(e.index)];
            Vec3f q = L.corner + u.x() * L.edge_u + u.y() * L.edge_v;
            Vec3f d = q - v.p;
            float dist = d.norm();
            if (!(dist > 0)) return false;
            ls.wi = d / dist;
            ls.pdf = quad_pdf(L, v.p, q);
            if (!(ls.pdf > 0)) return false;
            ls.le = L.radiance;
            if (!aim_at(q)) return false;
            break;
        }
        case EmitterKind::Triangle: {  // uniform area sampling, two-sided emission
            const GeomRecord& g = geoms[e.geom];
            const auto& t = g.mesh->triangles[e.prim];
            const float su = std::sqrt(u.x());
            const Vec3f q = (1 - su) * g.mesh->positions[t[0]] + su * (1 - u.y()) * g.mesh->positions[t[1]] +
                            su * u.y() * g.mesh->positions[t[2]];
            const Vec3f d = q - v.p;
            const float dist = d.norm();
            if (!(dist > 0)) return false;
            ls.wi = d / dist;
            ls.pdf = triangle_pdf(g, e.prim, ls.wi, dist);
            if (!(ls.pdf > 0)) return false;
            ls.le = g.material->emission_texture
                        ? g.material->emission_texture->evaluate(material_uv_at(*g.mesh, e.prim, 1 - su, su * (1 - u.y()), su * u.y()))
                        : g.material->emission;
            if (!aim_at(q)) return false;
            break;
        }
        case EmitterKind::Point: {
            const PointLight& L = scene.point_lights[static_cast<size_t>(e.index)];
            const Vec3f d = L.position - v.p;
            const float dist = d.norm();
            if (!(dist > 0)) return false;
            ls.wi = d / dist;
            ls.le = L.intensity_towards(-ls.wi) / (dist * dist);
            ls.pdf = 1;
            ls.delta = true;
            if (!aim_at(L.position)) return false;
            break;
        }
        case EmitterKind::Directional: {
            const DirectionalLight& L = scene.directional_lights[static_cast<size_t>(e.index)];
            ls.wi = -L.direction;
            ls.le = L.irradiance;
            ls.pdf = 1;
            ls.delta = true;
            ls.shadow_dir = ls.wi;
            ls.tfar = kInf;
            break;
        }
        case EmitterKind::Environment: {
            if (has_env_map) {
                float pdf_uv;
                Vec2f uv = env_map.dist.sample(u, pdf_uv);
                float sin_theta = std::sin(kPi * uv.y());
                if (!(pdf_uv > 0) || !(sin_theta > 0)) return false;
                ls.wi = env_map.dir_of(uv);
                ls.pdf = pdf_uv / (2 * kPi * kPi * sin_theta);
            } else {
                float r = std::sqrt(u.x()), phi = 2 * kPi * u.y();
                ls.wi = v.frame.to_world(Vec3f(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1 - u.x()))));
                ls.pdf = environment_pdf(ls.wi, v.frame.n);
                if (!(ls.pdf > 0)) return false;
            }
            ls.le = environment(ls.wi);
            ls.shadow_dir = ls.wi;
            ls.tfar = kInf;
            break;
        }
        }
        ls.pdf *= light_pmf[static_cast<size_t>(k)];
        return ls.wi.dot(v.ng) > 0;
    }

    // Direct light at a vertex by light sampling, MIS-weighted against BSDF sampling.
    Vec3f next_event(const Vertex& v, const Vec3f& wo_l, Pcg32& rng, RayCount& count) const {
        if (emitters.empty() || v.mat().mirror >= 1) return Vec3f::Zero();
        LightSample ls;
        if (!sample_light(v, rng, ls)) return Vec3f::Zero();
        Vec3f wi_l = v.frame.to_local(ls.wi);
        Vec3f f_cos = eval_cos(v, wi_l, wo_l);
        if (f_cos.maxCoeff() <= 0 || ls.le.maxCoeff() <= 0) return Vec3f::Zero();
        if (occluded(origin(v.p, v.ng, ls.wi), ls.shadow_dir, ls.tfar, count)) return Vec3f::Zero();
        float w = ls.delta ? 1.0f : power_heuristic(ls.pdf, pdf_vertex(v, wi_l, wo_l));
        return f_cos.cwiseProduct(ls.le) * (w / ls.pdf);
    }

    // Surface vertex of a hit, with normals facing the side `dir` came from.
    Vertex vertex_at(const Hit& h, const Vec3f& o, const Vec3f& dir, Pcg32& rng) const {
        const GeomRecord& g = geoms[h.geom];
        const Mesh& m = *g.mesh;
        const auto& tri = m.triangles[h.prim];
        float w0 = 1 - h.u - h.v;
        Vertex v;
        v.p = w0 * m.positions[tri[0]] + h.u * m.positions[tri[1]] + h.v * m.positions[tri[2]];
        (void)o;
        v.ng = m.face_normal(h.prim);
        Vec3f ns = m.has_normals() ? Vec3f(w0 * m.normals[tri[0]] + h.u * m.normals[tri[1]] + h.v * m.normals[tri[2]]) : v.ng;
        if (!(ns.norm() > 0)) ns = v.ng;
        const bool back = v.ng.dot(dir) > 0;
        if (back) v.ng = -v.ng, ns = -ns;
        if (ns.dot(v.ng) < 0) ns = v.ng;  // shading normal flipped against the geometry: use the geometric one
        if (m.tangents.size() == m.positions.size()) {
            Vec3f t = w0 * m.tangents[tri[0]] + h.u * m.tangents[tri[1]] + h.v * m.tangents[tri[2]];
            v.frame = Frame::from_normal_tangent(ns, t);
        } else {
            v.frame = Frame::from_normal(ns);
        }
        const bool btf = g.kind == GeomKind::Object && options.object_btf && m.has_uvs();
        if (g.material->is_textured()) {
            const Vec2f uv = material_uv_at(m, h.prim, w0, h.u, h.v);
            v.bind(g.material, uv);
            // A normal map tilts the BSDF's frame (not a BTF's: it has its own mesostructure), on the
            // back of a surface mirrored with it; the geometric normal stays for offsets and leaks.
            if (g.material->normal_texture && !btf && m.material_tangents.size() == m.positions.size()) {
                const Vec3f mt = w0 * m.material_tangents[tri[0]].head<3>() + h.u * m.material_tangents[tri[1]].head<3>() +
                                 h.v * m.material_tangents[tri[2]].head<3>();
                const float side = back ? -1.0f : 1.0f;
                Vec3f np;
                if (normal_mapped(*g.material->normal_texture, uv, side * v.frame.n,
                                  Vec4f(mt.x(), mt.y(), mt.z(), m.material_tangents[tri[0]].w()), np))
                    v.frame = Frame::from_normal_tangent(side * np, v.frame.t);
            }
        } else {
            v.material = g.material;
        }
        if (btf) {
            Vec2f uv = w0 * m.uvs[tri[0]] + h.u * m.uvs[tri[1]] + h.v * m.uvs[tri[2]];
            v.btf = options.object_btf;
            // Bilinear spatial reconstruction, by stochastic filtering (Btf::texel_at_stochastic).
            const float xi_u = rng.next(), xi_v = rng.next();
            v.btf_texel = v.btf->texel_at_stochastic(options.btf_uv_scale * uv.x(), options.btf_uv_scale * uv.y(), xi_u, xi_v);
        }
        v.burley = options.burley_diffuse && !v.btf;
        return v;
    }

    // The solid-angle density with which next-event estimation at v (emitter selection included)
    // samples what the ray from o along wi met: the environment when it hit nothing, a quad
    // light, or a triangle of an emissive surface; 0 for anything else.
    float light_pdf_of_hit(const Vertex& v, const Vec3f& o, const Vec3f& wi, const Hit& h) const {
        if (!h.found) return environment_pdf(wi, v.frame.n) * environment_pmf();
        const GeomRecord& g = geoms[h.geom];
        if (g.kind == GeomKind::Light) {
            const QuadLight& L = scene.lights[static_cast<size_t>(g.light)];
            return quad_pdf(L, v.p, o + h.t * wi) * light_pmf[static_cast<size_t>(g.light)];
        }
        if (g.first_emitter >= 0) return triangle_pdf(g, h.prim, wi, h.t) * light_pmf[static_cast<size_t>(g.first_emitter) + h.prim];
        return 0;
    }

    // Radiance leaving vertex v towards wo (world), emission of v excluded.
    // The caller counts the path (RayCount::paths).
    Vec3f path_from(Vertex v, Vec3f wo, Pcg32& rng, RayCount& count) const {
        Vec3f radiance = Vec3f::Zero(), throughput = Vec3f::Ones();
        for (int depth = 0;; ++depth) {
            Vec3f wo_l = v.frame.to_local(wo);
            if (wo_l.z() <= 0) break;
            radiance += throughput.cwiseProduct(next_event(v, wo_l, rng, count));
            BsdfSample bs;
            if (!sample_vertex(v, wo_l, rng, bs)) break;
            Vec3f wi = v.frame.to_world(bs.wi);
            if (wi.dot(v.ng) <= 0) break;  // below the geometric surface: light leak, no contribution
            throughput = throughput.cwiseProduct(bs.weight);
            if (throughput.maxCoeff() <= 0) break;
            Vec3f o = origin(v.p, v.ng, wi);
            Hit h = intersect(o, wi, count);
            if (!h.found) {
                float w = bs.specular ? 1.0f : power_heuristic(bs.pdf, light_pdf_of_hit(v, o, wi, h));
                radiance += throughput.cwiseProduct(environment(wi)) * w;
                break;
            }
            const GeomRecord& g = geoms[h.geom];
            if (g.kind == GeomKind::Light) {
                const QuadLight& L = scene.lights[static_cast<size_t>(g.light)];
                if (L.normal().dot(wi) < 0) {
                    float w = bs.specular ? 1.0f : power_heuristic(bs.pdf, light_pdf_of_hit(v, o, wi, h));
                    radiance += throughput.cwiseProduct(L.radiance) * w;
                }
                break;  // emitters absorb
            }
            Vertex next = vertex_at(h, o, wi, rng);
            if (next.mat().is_emissive()) {
                // Emissive surfaces are also sampled by next-event estimation: MIS-weight the hit.
                float w = 1;
                if (!bs.specular && g.first_emitter >= 0) w = power_heuristic(bs.pdf, light_pdf_of_hit(v, o, wi, h));
                radiance += throughput.cwiseProduct(next.mat().emission) * w;
            }
            if (depth + 1 >= options.max_depth) break;
            if (depth + 1 >= PathTracer::kRouletteDepth) {
                float q = std::min(throughput.maxCoeff(), PathTracer::kRouletteMaxSurvival);
                if (rng.next() >= q) break;
                throughput /= q;
            }
            v = next;
            wo = -wi;
        }
        return radiance;
    }

    // Radiance along a ray from o; `object_black`: the object returns zero.
    Vec3f along_ray(const Vec3f& o, const Vec3f& dir, bool object_black, Pcg32& rng, RayCount& count) const {
        Hit h = intersect(o, dir, count);
        if (!h.found) return environment(dir);
        const GeomRecord& g = geoms[h.geom];
        if (g.kind == GeomKind::Light) {
            const QuadLight& L = scene.lights[static_cast<size_t>(g.light)];
            return L.normal().dot(dir) < 0 ? L.radiance : Vec3f::Zero();
        }
        if (g.kind == GeomKind::Object && object_black) return Vec3f::Zero();
        Vertex v = vertex_at(h, o, dir, rng);
        ++count.paths;
        return v.mat().emission + path_from(v, -dir, rng, count);
    }

    // Radiance arriving at v from world direction wi, drawn with solid-angle density `pdf` by a
    // strategy that next-event estimation at v competes with: emitters the ray hits are weighted
    // by the power heuristic against their light-sampling density, as in path_from.
    // `continuation` < 1: the light scattered at the hit (path_from) is traced with that
    // probability only (weighted by its inverse) and returned in *scattered apart from the
    // emitted part; 0: not traced.
    Vec3f arriving(const Vertex& v, const Vec3f& wi, float pdf, Pcg32& rng, RayCount& count, float continuation = 1,
                   Vec3f* scattered = nullptr) const {
        if (scattered) *scattered = Vec3f::Zero();
        const Vec3f o = origin(v.p, v.ng, wi);
        const Hit h = intersect(o, wi, count);
        if (!h.found) return environment(wi) * power_heuristic(pdf, light_pdf_of_hit(v, o, wi, h));
        const GeomRecord& g = geoms[h.geom];
        if (g.kind == GeomKind::Light) {
            const QuadLight& L = scene.lights[static_cast<size_t>(g.light)];
            if (!(L.normal().dot(wi) < 0)) return Vec3f::Zero();
            return L.radiance * power_heuristic(pdf, light_pdf_of_hit(v, o, wi, h));
        }
        const Vertex next = vertex_at(h, o, wi, rng);
        Vec3f radiance = Vec3f::Zero();
        if (next.mat().is_emissive()) {
            const float w = g.first_emitter >= 0 ? power_heuristic(pdf, light_pdf_of_hit(v, o, wi, h)) : 1.0f;
            radiance += next.mat().emission * w;
        }
        if (!scattered) return radiance + path_from(next, -wi, rng, count);
        if (continuation > 0 && rng.next() < continuation) *scattered = path_from(next, -wi, rng, count) / continuation;
        return radiance;
    }

    // `view_frame`: the frame the views (and mirror cells) are given in when v.frame is another
    // (a normal map's): views below v.frame's horizon then reflect nothing.
    void outgoing_shared(const Vertex& v, const ViewLobes& lobes, const DirectionCells* mirror_cells, int shared_samples,
                         int mirror_samples, Pcg32& rng, RayCount& count, float* out, Vec3f* lambert_out,
                         const Vec3f* indirect_irradiance, const Frame* view_frame = nullptr) const;

    // --- light tracing ----------------------------------------------------------------------
    // A photon leaving an emitter: its origin, unit direction and flux weight (emitted radiance
    // times cos over the densities of the emitter, the point and the direction). False when the
    // emitter gives no light this way.
    bool emit_photon(Pcg32& rng, Vec3f& o, Vec3f& d, Vec3f& beta) const {
        if (emitters.empty()) return false;
        const float pick = rng.next();
        const Vec2f u = rng.next2(), w = rng.next2();
        const int k = pick_light(pick);
        const float pmf = light_pmf[static_cast<size_t>(k)];
        if (!(pmf > 0)) return false;
        auto cosine_dir = [&](const Vec3f& n) {
            const float r = std::sqrt(w.x()), phi = 2 * kPi * w.y();
            return Frame::from_normal(n).to_world(Vec3f(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1 - w.x()))));
        };
        const Emitter& e = emitters[static_cast<size_t>(k)];
        switch (e.kind) {
        case EmitterKind::Quad: {  // one-sided: pi A L
            const QuadLight& L = scene.lights[static_cast<size_t>(e.index)];
            const Vec3f q = L.corner + u.x() * L.edge_u + u.y() * L.edge_v, n = L.normal();
            d = cosine_dir(n);
            o = origin(q, n, d);
            beta = L.radiance * (kPi * L.area() / pmf);
            break;
        }
        case EmitterKind::Triangle: {  // two-sided: 2 pi A L, a side drawn by the point's last bit
            const GeomRecord& g = geoms[e.geom];
            const auto& t = g.mesh->triangles[e.prim];
            const float su = std::sqrt(u.x());
            const Vec3f q = (1 - su) * g.mesh->positions[t[0]] + su * (1 - u.y()) * g.mesh->positions[t[1]] +
                            su * u.y() * g.mesh->positions[t[2]];
            const Vec3f le = g.material->emission_texture ? g.material->emission_texture->evaluate(
                                                                material_uv_at(*g.mesh, e.prim, 1 - su, su * (1 - u.y()), su * u.y()))
                                                          : g.material->emission;
            const Vec3f n = g.mesh->face_normal(e.prim) * (rng.next() < 0.5f ? 1.0f : -1.0f);
            d = cosine_dir(n);
            o = origin(q, n, d);
            beta = le * (2 * kPi * triangle_area(*g.mesh, e.prim) / pmf);
            break;
        }
        case EmitterKind::Point: {  // uniform in the cone (a spot) or the sphere
            const PointLight& L = scene.point_lights[static_cast<size_t>(e.index)];
            const float cos_max = L.is_spot() ? L.cos_outer : -1.0f;
            const float z = 1 - w.x() * (1 - cos_max), r = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * kPi * w.y();
            const Vec3f axis = L.is_spot() ? L.direction : Vec3f::UnitZ();
            d = Frame::from_normal(axis).to_world(Vec3f(r * std::cos(phi), r * std::sin(phi), z));
            o = L.position;
            beta = L.intensity_towards(d) * (2 * kPi * (1 - cos_max) / pmf);
            break;
        }
        case EmitterKind::Directional:
        case EmitterKind::Environment: {  // through a disc of the scene's bounding radius across d
            const Vec3f& c = bounds_centre;
            const float radius = bounds_radius * 1.01f + offset;
            Vec3f le;
            float pdf_dir = 1;
            if (e.kind == EmitterKind::Directional) {
                const DirectionalLight& L = scene.directional_lights[static_cast<size_t>(e.index)];
                d = L.direction;
                le = L.irradiance;
            } else if (has_env_map) {
                float pdf_uv;
                const Vec2f uv = env_map.dist.sample(u, pdf_uv);
                const float sin_theta = std::sin(kPi * uv.y());
                if (!(pdf_uv > 0) || !(sin_theta > 0)) return false;
                d = -env_map.dir_of(uv);
                pdf_dir = pdf_uv / (2 * kPi * kPi * sin_theta);
                le = environment(-d);
            } else {
                const float z = 1 - 2 * u.x(), r = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * kPi * u.y();
                d = Vec3f(r * std::cos(phi), r * std::sin(phi), z);
                pdf_dir = 1 / (4 * kPi);
                le = scene.environment.radiance;
            }
            const float rr = std::sqrt(w.x()), phi = 2 * kPi * w.y();
            const Frame f = Frame::from_normal(d);
            o = c + f.to_world(Vec3f(radius * rr * std::cos(phi), radius * rr * std::sin(phi), -radius));
            beta = le * (kPi * radius * radius / (pdf_dir * pmf));
            break;
        }
        }
        return beta.maxCoeff() > 0 && beta.allFinite();
    }

    // One photon path: after its first bounce, every hit on the object or a surface calls
    // deposit(geom, prim, u, v, flux) with the flux arriving there from the front of the face
    // (the side its winding's normal faces). Russian roulette on the flux relative to the
    // emitted flux; the shading-normal correction of the adjoint BSDF (E. Veach 1996, "Non-
    // symmetric Scattering in Light Transport Algorithms", EGWR).
    template <class Deposit>
    void photon_path(Pcg32& rng, RayCount& count, Deposit&& deposit) const {
        Vec3f o, d, beta;
        ++count.paths;
        if (!emit_photon(rng, o, d, beta)) return;
        const float beta0 = beta.maxCoeff();
        for (int depth = 0;; ++depth) {
            const Hit h = intersect(o, d, count);
            if (!h.found) return;
            const GeomRecord& g = geoms[h.geom];
            if (g.kind == GeomKind::Light) return;  // emitters absorb
            const Vertex v = vertex_at(h, o, d, rng);
            if (depth > 0 && g.mesh->face_normal(h.prim).dot(d) < 0) deposit(h.geom, h.prim, h.u, h.v, beta);
            if (depth + 1 > options.max_depth) return;
            const Vec3f wo_l = v.frame.to_local(-d);
            if (wo_l.z() <= 0) return;
            BsdfSample bs;
            if (!sample_vertex(v, wo_l, rng, bs)) return;
            const Vec3f wi = v.frame.to_world(bs.wi);
            const float wi_ng = wi.dot(v.ng), wo_ng = -d.dot(v.ng);
            if (wi_ng <= 0 || wo_ng <= 0) return;
            // f(wo, wi) |wi . ns| / pdf from the sample; the adjoint's |wo . ns| |wi . ng| / (|wo . ng| |wi . ns|).
            const float correction = bs.wi.z() > 0 ? wo_l.z() * wi_ng / (wo_ng * bs.wi.z()) : 0.0f;
            beta = beta.cwiseProduct(bs.weight) * correction;
            if (!(beta.maxCoeff() > 0) || !beta.allFinite()) return;
            if (depth + 1 >= PathTracer::kRouletteDepth) {
                const float q = std::min(beta.maxCoeff() / beta0, PathTracer::kRouletteMaxSurvival);
                if (rng.next() >= q) return;
                beta /= q;
            }
            o = origin(v.p, v.ng, wi);
            d = wi;
        }
    }
};

// Outgoing radiance towards many view directions from shared samples: see ViewLobes.

// Lo_d = (1 - mirror) (diffuse / pi . A + B_d) / N + mirror Lm_d, with, over N samples each of one
// light sample and one mixture sample (both MIS-weighted by the power heuristic against the
// other), A the estimate of the integral of Li cos and B_d that of s_d Li cos; Lm_d the mean of
// `mirror_samples` paths along view d's reflection.
void PathTracer::Impl::outgoing_shared(const Vertex& v, const ViewLobes& lobes, const DirectionCells* mirror_cells, int shared_samples,
                                       int mirror_samples, Pcg32& rng, RayCount& count, float* out, Vec3f* lambert_out,
                                       const Vec3f* indirect_irradiance, const Frame* view_frame) const {
    const SurfaceMaterial& m = *lobes.material;
    const std::size_t views = lobes.views->size();
    std::vector<float> spec(views, 0.0f);
    std::vector<Vec3f> b(views, Vec3f::Zero());
    Vec3f a = Vec3f::Zero();
    // With the indirect irradiance given (light tracing), the diffuse term takes only the direct
    // light from these samples; the scattered light reaches the GGX term alone, traced with
    // probability `continuation`.
    const float continuation = indirect_irradiance ? specular_continuation(m) : 1.0f;
    auto add = [&](const Vec3f& li_cos_over_pdf, const Vec3f& scattered_cos_over_pdf) {  // spec: s_d of the direction
        a += li_cos_over_pdf;
        if (m.specular > 0)
            for (std::size_t d = 0; d < views; ++d) b[d] += spec[d] * (li_cos_over_pdf + scattered_cos_over_pdf);
    };
    for (int k = 0; k < shared_samples; ++k) {
        ++count.paths;
        LightSample ls;
        if (!emitters.empty() && sample_light(v, rng, ls) && ls.le.maxCoeff() > 0) {
            const Vec3f wi_l = v.frame.to_local(ls.wi);
            if (wi_l.z() > 0 && !occluded(origin(v.p, v.ng, ls.wi), ls.shadow_dir, ls.tfar, count)) {
                const float mixture = lobes.evaluate(wi_l, spec.data());
                const float w = ls.delta ? 1.0f : power_heuristic(ls.pdf, mixture);
                add(ls.le * (wi_l.z() * w / ls.pdf), Vec3f::Zero());
            }
        }
        const float u0 = rng.next();
        const Vec2f u = rng.next2();
        const Vec3f wi_l = lobes.sample(u0, u);
        if (!(wi_l.z() > 0)) continue;
        const Vec3f wi = v.frame.to_world(wi_l);
        if (wi.dot(v.ng) <= 0) continue;  // below the geometric surface: no contribution
        const float mixture = lobes.evaluate(wi_l, spec.data());
        if (!(mixture > 0)) continue;
        Vec3f scattered = Vec3f::Zero();
        const Vec3f li = arriving(v, wi, mixture, rng, count, continuation, indirect_irradiance ? &scattered : nullptr);
        add(li * (wi_l.z() / mixture), scattered * (wi_l.z() / mixture));
    }
    float inv_n = shared_samples > 0 ? 1.0f / static_cast<float>(shared_samples) : 0.0f;
    if (indirect_irradiance) {  // the diffuse term's irradiance: direct from the samples plus the indirect
        a = a * inv_n + *indirect_irradiance;
        for (auto& bd : b) bd *= inv_n;
        inv_n = 1;
    }
    if (lambert_out) *lambert_out = (1 - m.mirror) * m.diffuse.cwiseProduct(a) / kPi * inv_n;
    for (std::size_t d = 0; d < views; ++d) {
        if (view_frame && !((*lobes.views)[d].z() > 0)) {  // below the normal-mapped horizon (Mitsuba 3's normalmap)
            out[3 * d] = out[3 * d + 1] = out[3 * d + 2] = 0;
            continue;
        }
        Vec3f lo = (1 - m.mirror) * (m.diffuse.cwiseProduct(a) / kPi + b[d]) * inv_n;
        if (m.mirror > 0 && mirror_samples > 0) {
            // The mirror image is far sharper than the direction set: averaged over view d's cell
            // (stratified), as the incoming bake averages, rather than point-sampled at its centre.
            const Vec2f shift = rng.next2();
            Vec3f lm = Vec3f::Zero();
            for (int k = 0; k < mirror_samples; ++k) {
                Vec3f wo = (*lobes.views)[d];
                float weight = 1;
                if (mirror_cells) {
                    const CellSample cs = mirror_cells->sample(d, r2_point(static_cast<std::uint32_t>(k), shift));
                    wo = cs.dir_local, weight = cs.weight;
                    if (view_frame) wo = v.frame.to_local(view_frame->to_world(wo));
                }
                if (view_frame && !(wo.z() > 0)) continue;
                const Vec3f wi = v.frame.to_world(Vec3f(-wo.x(), -wo.y(), wo.z()));
                if (weight > 0 && wi.dot(v.ng) > 0) lm += weight * along_ray(origin(v.p, v.ng, wi), wi, false, rng, count);
            }
            lo += m.mirror * lm / static_cast<float>(mirror_samples);
        }
        out[3 * d] = lo.x(), out[3 * d + 1] = lo.y(), out[3 * d + 2] = lo.z();
    }
}

PathTracer::PathTracer(const Scene& scene, const PathTracerOptions& options) : m_impl(std::make_unique<Impl>()) {
    m_impl->scene = scene;
    m_impl->options = options;
    m_impl->build();
}

PathTracer::~PathTracer() = default;

Vec3f PathTracer::incident(const AtlasTexel& texel, const Vec3f& dir, Pcg32& rng, RayCount& count) const {
    if (dir.dot(texel.geometric_normal) <= 0) return Vec3f::Zero();  // into the object
    Vec3f o = m_impl->origin(texel.position, texel.geometric_normal, dir);
    return m_impl->along_ray(o, dir, true, rng, count);
}

Vec3f PathTracer::outgoing(const AtlasTexel& texel, const Vec3f& wo, Pcg32& rng, RayCount& count, const Vec3f* texel_diffuse) const {
    Vertex v;
    v.p = texel.position;
    v.ng = texel.geometric_normal;
    v.frame = texel.frame;
    v.bind(&m_impl->options.object_material, texel.material_uv, texel_diffuse);
    texel_shading_frame(m_impl->options.object_material, texel, v.frame);
    ++count.paths;
    return m_impl->path_from(v, wo, rng, count);
}

Vec3f PathTracer::outgoing(const AtlasTexel& texel, std::size_t btf_texel, const Vec3f& wo, Pcg32& rng, RayCount& count) const {
    SLF_CHECK(m_impl->options.object_btf != nullptr, "outgoing with a BTF texel needs options.object_btf");
    SLF_CHECK(btf_texel < m_impl->options.object_btf->texel_count(), "BTF texel {}", btf_texel);
    Vertex v;
    v.p = texel.position;
    v.ng = texel.geometric_normal;
    v.frame = texel.frame;
    v.material = &m_impl->options.object_material;
    v.btf = m_impl->options.object_btf;
    v.btf_texel = btf_texel;
    ++count.paths;
    return m_impl->path_from(v, wo, rng, count);
}

void PathTracer::outgoing_shared(const AtlasTexel& texel, const std::vector<Vec3f>& wo_local, const DirectionCells* mirror_cells,
                                 int shared_samples, int mirror_samples, Pcg32& rng, RayCount& count, float* out,
                                 const Vec3f* texel_diffuse, Vec3f* lambert_out, const Vec3f* indirect_irradiance) const {
    SLF_CHECK(!mirror_cells || mirror_cells->set().size() == wo_local.size());
    SLF_CHECK(m_impl->options.object_btf == nullptr, "outgoing_shared is for analytic materials");
    SLF_CHECK(shared_samples >= 0 && mirror_samples >= 0);
    Vertex v;
    v.p = texel.position;
    v.ng = texel.geometric_normal;
    v.frame = texel.frame;
    v.bind(&m_impl->options.object_material, texel.material_uv, texel_diffuse);
    ViewLobes lobes;
    lobes.material = &v.mat();
    lobes.views = &wo_local;
    lobes.diffuse_fraction = shared_diffuse_fraction(v.mat());
    // A normal map: the BSDF's frame is tilted, the views (the SLF's, in the texel's frame) turned into it.
    std::vector<Vec3f> shading_views;
    const Frame* view_frame = nullptr;
    if (texel_shading_frame(m_impl->options.object_material, texel, v.frame)) {
        shading_views.reserve(wo_local.size());
        for (const Vec3f& w : wo_local) shading_views.push_back(v.frame.to_local(texel.frame.to_world(w)));
        lobes.views = &shading_views;
        lobes.views_below = true;
        view_frame = &texel.frame;
    }
    m_impl->outgoing_shared(v, lobes, mirror_cells, shared_samples, mirror_samples, rng, count, out, lambert_out, indirect_irradiance,
                            view_frame);
}

void PathTracer::trace_photons(std::uint64_t photons, Pcg32& rng, RayCount& count, const PhotonDeposit& deposit) const {
    for (std::uint64_t k = 0; k < photons; ++k)
        m_impl->photon_path(rng, count,
                            [&](unsigned geom, unsigned prim, float u, float v, const Vec3f& flux) { deposit(geom, prim, u, v, flux); });
}

Vec3f PathTracer::camera(const Vec3f& origin, const Vec3f& dir, Pcg32& rng, RayCount& count) const {
    return m_impl->along_ray(origin, dir, false, rng, count);
}

bool PathTracer::first_hit_is_object(const Vec3f& origin, const Vec3f& dir) const {
    RayCount rc;
    const auto h = m_impl->intersect(origin, dir, rc);
    return h.found && m_impl->geoms[h.geom].kind == GeomKind::Object;
}

float PathTracer::covered_fraction(const AtlasTexel& texel, int rays, float near, Pcg32& rng) const {
    SLF_CHECK(rays > 0);
    RayCount rc;
    int blocked = 0;
    const Vec2f shift = rng.next2();
    for (int k = 0; k < rays; ++k) {
        const Vec2f u = r2_point(static_cast<std::uint32_t>(k), shift);
        const float r = std::sqrt(u.x()), phi = 2 * kPi * u.y();
        const Vec3f dir = texel.frame.to_world(Vec3f(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1 - u.x()))));
        if (dir.dot(texel.geometric_normal) <= 0) continue;
        const auto h = m_impl->intersect(m_impl->origin(texel.position, texel.geometric_normal, dir), dir, rc);
        if (!h.found) continue;
        const GeomRecord& g = m_impl->geoms[h.geom];
        if (g.kind == GeomKind::Light) continue;
        const bool back_face = g.mesh->face_normal(h.prim).dot(dir) > 0;  // inside a closed object
        if (back_face || h.t < near) ++blocked;
    }
    return static_cast<float>(blocked) / static_cast<float>(rays);
}

Vec3f PathTracer::irradiance(const Vec3f& point, const Vec3f& normal, Pcg32& rng, RayCount& count) const {
    static const SurfaceMaterial kWhite = [] {
        SurfaceMaterial m;
        m.diffuse = Vec3f::Ones(), m.mirror = 0, m.specular = 0, m.roughness = 0.3f, m.emission = Vec3f::Zero();
        return m;
    }();
    Vertex v;
    v.p = point;
    v.ng = normal.normalized();
    v.frame = Frame::from_normal(v.ng);
    v.material = &kWhite;
    ++count.paths;
    return kPi * m_impl->path_from(v, v.ng, rng, count);
}

double PathTracer::cast_random_rays(std::uint64_t count, std::uint64_t seed, RayKind kind) const {
    Vec3f lo, hi;
    m_impl->scene.bounds(lo, hi);
    constexpr std::uint64_t kBlock = 4096;
    const std::uint64_t blocks = (count + kBlock - 1) / kBlock;
    std::atomic<std::uint64_t> hits{0};
    auto t0 = std::chrono::steady_clock::now();
    parallel_for(static_cast<size_t>(blocks), 1, [&](size_t b0, size_t b1) {
        RayCount rc;
        std::uint64_t found = 0;
        for (size_t b = b0; b < b1; ++b) {
            Pcg32 rng(stream_key(seed, b));
            std::uint64_t n = std::min<std::uint64_t>(kBlock, count - b * kBlock);
            for (std::uint64_t i = 0; i < n; ++i) {
                Vec3f o = lo + Vec3f(rng.next(), rng.next(), rng.next()).cwiseProduct(hi - lo);
                if (kind == RayKind::Occluded) {
                    const Vec3f q = lo + Vec3f(rng.next(), rng.next(), rng.next()).cwiseProduct(hi - lo);
                    const float len = (q - o).norm();
                    if (!(len > 0)) continue;
                    found += m_impl->occluded(o, (q - o) / len, len, rc) ? 1 : 0;
                    continue;
                }
                float z = 1 - 2 * rng.next(), r = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * kPi * rng.next();
                found += m_impl->intersect(o, Vec3f(r * std::cos(phi), r * std::sin(phi), z), rc).found ? 1 : 0;
            }
        }
        hits += found;
    });
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    m_impl->raise_if_error("tracing rays");
    return s;
}

}  // namespace slf
