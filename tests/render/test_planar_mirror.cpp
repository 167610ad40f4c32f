// Planar mirrors drawn at render time (slf/render/planar_mirror.h): the GPU frame against a CPU
// ray tracer of the same quads (mirrors, an emitter, the background), nested reflections and
// the mean reflected radiance past the depth; reflection probes of curved mirrors; the plane fit
// of slf precompute.
#include "gl_fixture.h"
#include "test_util.h"

#include "slf/compress/compressor.h"
#include "slf/render/gpu_mesh.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/planar_mirror.h"
#include "slf/render/slf_material.h"
#include "slf/scene/builtin.h"
#include "slf/scene/mesh.h"
#include "slf/scene/mirror_plane.h"

#include <cmath>
#include <memory>
#include <optional>
#include <vector>

namespace slf {
namespace {

constexpr int kImage = 128;

// A quad of the CPU ray tracer: corner + s edge_u + t edge_v, facing edge_u x edge_v.
struct Quad {
    Vec3f corner, edge_u, edge_v;
    Vec3f normal() const { return edge_u.cross(edge_v).normalized(); }
    Vec4f plane() const { return Vec4f(normal().x(), normal().y(), normal().z(), -normal().dot(corner)); }
    // Distance along the ray to a hit of the quad's front (or of either side), or none.
    std::optional<float> hit(const Vec3f& o, const Vec3f& d, bool front_only) const {
        const Vec3f n = normal();
        const float dn = d.dot(n);
        if (std::abs(dn) < 1e-8f || (front_only && dn >= 0)) return std::nullopt;
        const float t = (corner - o).dot(n) / dn;
        if (t <= 1e-5f) return std::nullopt;
        const Vec3f p = o + t * d - corner;
        const float s = p.dot(edge_u) / edge_u.squaredNorm(), u = p.dot(edge_v) / edge_v.squaredNorm();
        if (s < 0 || s > 1 || u < 0 || u > 1) return std::nullopt;
        return t;
    }
};

struct MirrorQuad {
    Quad quad;
    Vec3f slf;  // its SLF's constant (non-mirror) radiance
    PlanarMirror mirror;
};

struct Scene {
    std::vector<MirrorQuad> mirrors;
    Quad emitter;
    Vec3f emission, background;
};

// What the renderer draws, traced: an emitter shows its radiance (both sides), a mirror's front its
// SLF plus fraction x the reflected ray while `depth` reflections are left (its mean reflected
// radiance after), a mirror's back its SLF alone.
Vec3f trace(const Scene& s, const Vec3f& o, const Vec3f& d, int depth, int exclude = -1) {
    float best = 1e30f;
    int what = -2;  // -2: nothing, -1: the emitter, i: mirror i
    if (auto t = s.emitter.hit(o, d, false)) best = *t, what = -1;
    for (int i = 0; i < static_cast<int>(s.mirrors.size()); ++i)
        if (auto t = s.mirrors[i].quad.hit(o, d, false); t && *t < best && i != exclude) best = *t, what = i;
    if (what == -2) return s.background;
    if (what == -1) return s.emission;
    const MirrorQuad& m = s.mirrors[static_cast<std::size_t>(what)];
    const Vec3f n = m.quad.normal();
    if (d.dot(n) >= 0) return m.slf;
    const Vec3f p = o + best * d, r = d - 2 * d.dot(n) * n;
    const Vec3f reflected = depth > 0 ? trace(s, p, r, depth - 1, what) : m.mirror.mean_reflected;
    return m.slf + m.mirror.fraction * reflected;
}

// The camera ray through the centre of pixel (x, y), rows top first.
void pixel_ray(const Camera& cam, int x, int y, Vec3f& o, Vec3f& d) {
    const Mat4f inverse = cam.view_projection(1.0f).inverse();
    const float nx = (static_cast<float>(x) + 0.5f) / kImage * 2 - 1, ny = 1 - (static_cast<float>(y) + 0.5f) / kImage * 2;
    auto unproject = [&](float z) {
        const Eigen::Vector4f p = inverse * Eigen::Vector4f(nx, ny, z, 1);
        return Vec3f(p.head<3>() / p.w());
    };
    o = cam.eye;
    d = (unproject(1) - unproject(-1)).normalized();
}

// A compressed SLF of constant radiance on the quad's atlas.
CompressedSlf constant_slfc(const Vec3f& radiance) {
    SurfaceLightField slf(16, 16, DirectionSet::parabolic(8));
    for (std::size_t t = 0; t < 16 * 16; ++t) {
        slf.set_valid(t, true);
        float* v = slf.texel(t);
        for (std::size_t k = 0; k < slf.directions().size(); ++k)
            for (int c = 0; c < 3; ++c) v[3 * k + static_cast<std::size_t>(c)] = radiance[c];
    }
    CompressOptions o;
    o.fit.clusters = 1;
    o.fit.components = 1;
    return compress(slf, o).compressed;
}

class PlanarMirrorTest : public test::GlTest {
protected:
    // The GPU frame of `s` (one sample per pixel) at reflection depth `depth`, and the share of
    // pixels whose 3 x 3 neighbourhood the CPU trace gives one radiance (away from edges) that
    // match it within `tolerance` relative; `checked` counts those pixels.
    double match_fraction(const Scene& s, const Camera& cam, int depth, std::size_t& checked, int* passes = nullptr) {
        std::vector<std::unique_ptr<SlfMaterial>> slf;
        std::vector<std::unique_ptr<GpuMesh>> gpu;
        std::vector<Mesh> meshes;
        std::vector<OffscreenRenderer::Draw> draws;
        std::vector<CompressedSlf> slfcs;
        for (const MirrorQuad& m : s.mirrors) {
            meshes.push_back(prepare_mesh_for_rendering(make_quad_mesh(m.quad.corner, m.quad.edge_u, m.quad.edge_v), "mirror"));
            slfcs.push_back(constant_slfc(m.slf));
        }
        EmissiveMaterial emitter(s.emission);
        const Mesh emitter_mesh = make_quad_mesh(s.emitter.corner, s.emitter.edge_u, s.emitter.edge_v);
        for (std::size_t i = 0; i < s.mirrors.size(); ++i) {
            slf.push_back(std::make_unique<SlfMaterial>(slfcs[i], meshes[i], "mirror"));
            slf.back()->set_planar_mirror(s.mirrors[i].mirror);
            gpu.push_back(std::make_unique<GpuMesh>(meshes[i]));
            draws.push_back({gpu.back().get(), slf.back().get()});
        }
        gpu.push_back(std::make_unique<GpuMesh>(emitter_mesh));
        draws.push_back({gpu.back().get(), &emitter});
        OffscreenRenderer r(kImage, kImage, 1);
        r.set_reflection_depth(depth);
        r.render(draws, cam, s.background);
        if (passes) *passes = r.last_reflection_passes();
        const RgbaImage img = r.read_hdr();
        std::vector<Vec3f> want(static_cast<std::size_t>(kImage) * kImage);
        for (int y = 0; y < kImage; ++y)
            for (int x = 0; x < kImage; ++x) {
                Vec3f o, d;
                pixel_ray(cam, x, y, o, d);
                want[static_cast<std::size_t>(y) * kImage + x] = trace(s, o, d, depth);
            }
        std::size_t good = 0;
        checked = 0;
        for (int y = 1; y + 1 < kImage; ++y)
            for (int x = 1; x + 1 < kImage; ++x) {
                const Vec3f& w = want[static_cast<std::size_t>(y) * kImage + x];
                bool uniform = true;
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx)
                        uniform = uniform &&
                                  (want[static_cast<std::size_t>(y + dy) * kImage + x + dx] - w).norm() <= 1e-6f * (1 + w.norm());
                if (!uniform) continue;
                ++checked;
                const float* got = &img.rgba[(static_cast<std::size_t>(y) * kImage + x) * 4];
                // The HDR targets are HALF (2^-11 relative), one rounding per nesting level.
                bool ok = true;
                for (int c = 0; c < 3; ++c) ok = ok && std::abs(got[c] - w[c]) <= 4e-3f * (1 + w[c]);
                good += ok;
            }
        return checked ? static_cast<double>(good) / static_cast<double>(checked) : 0.0;
    }
};

// Two facing mirrors (a corridor of reflections) and an emitter between them, seen from inside.
Scene corridor(float fraction_a, float fraction_b) {
    Scene s;
    MirrorQuad a, b;
    a.quad = {Vec3f(-2, -1, -1), Vec3f(0, 0, 2), Vec3f(4, 0, 0)};  // y = -1, facing +y
    b.quad = {Vec3f(-2, 1, -1), Vec3f(4, 0, 0), Vec3f(0, 0, 2)};   // y = +1, facing -y
    a.slf = Vec3f(0.05f, 0.02f, 0.01f), b.slf = Vec3f(0.01f, 0.03f, 0.02f);
    a.mirror.fraction = fraction_a, b.mirror.fraction = fraction_b;
    a.mirror.plane = a.quad.plane(), b.mirror.plane = b.quad.plane();
    a.mirror.mean_reflected = Vec3f(0.3f, 0.2f, 0.1f), b.mirror.mean_reflected = Vec3f(0.1f, 0.2f, 0.4f);
    s.mirrors = {a, b};
    s.emitter = {Vec3f(-0.3f, -0.2f, -0.3f), Vec3f(0.6f, 0, 0), Vec3f(0, 0.4f, 0.6f)};
    s.emission = Vec3f(2.0f, 1.0f, 0.5f);
    s.background = Vec3f(0.1f, 0.15f, 0.2f);
    return s;
}

TEST_F(PlanarMirrorTest, FrameMatchesARayTracerOfTheMirrorsAtEveryDepth) {
    const Scene s = corridor(0.8f, 0.5f);
    // Looking down the corridor at mirror a, from near mirror b.
    Camera cam = Camera::look_at(Vec3f(0.4f, 0.7f, 0.3f), Vec3f(-0.2f, -1.0f, -0.1f));
    cam.fov_y_deg = 70;
    int last_passes = -1;
    for (int depth : {0, 1, 2, 3}) {
        std::size_t checked = 0;
        int passes = 0;
        const double fraction = match_fraction(s, cam, depth, checked, &passes);
        // Every pixel away from the edges of what the trace sees; 0.5 % slack for the rasteriser's
        // tie-breaking along the edges the 3 x 3 test does not catch.
        EXPECT_GT(checked, static_cast<std::size_t>(kImage * kImage / 2)) << "depth " << depth;
        EXPECT_GE(fraction, 0.995) << "depth " << depth;
        EXPECT_GT(passes, last_passes) << "depth " << depth;  // each level draws more reflections
        last_passes = passes;
    }
}

TEST_F(PlanarMirrorTest, DepthChangesOnlyWhatTheDeepestReflectionShows) {
    // With a perfect pair of mirrors the corridor never ends: each depth's frame still matches the
    // trace cut at that depth, the mean reflected radiance standing in beyond it.
    const Scene s = corridor(1.0f, 1.0f);
    Camera cam = Camera::look_at(Vec3f(0.2f, 0.8f, 0.1f), Vec3f(0.0f, -1.0f, 0.0f));
    cam.fov_y_deg = 60;
    for (int depth : {1, 4}) {
        std::size_t checked = 0;
        EXPECT_GE(match_fraction(s, cam, depth, checked), 0.995) << "depth " << depth;
        EXPECT_GT(checked, static_cast<std::size_t>(kImage * kImage / 2));
    }
}

// A reflection probe: a mirror sphere (fraction 0.7 over an SLF of constant radiance) at the centre
// of a box whose six faces glow in six colours. Where the sphere is seen, the frame is the SLF plus
// 0.7 x the face that the view ray reflected about the sphere's normal points to from the centre
// (the probe's own approximation: exact here, the sphere at the probe's centre), away from the
// faces' edges in the reflection and from the sphere's rim (where the mip-mapped lookup blurs).
TEST_F(PlanarMirrorTest, ProbeShowsTheFaceAlongTheReflectedDirection) {
    const Vec3f colours[6] = {{2, 0, 0}, {0, 2, 0}, {0, 0, 2}, {2, 2, 0}, {0, 2, 2}, {2, 0, 2}};
    Mesh sphere = make_sphere_mesh(48);
    for (Vec3f& p : sphere.positions) p *= 0.5f;
    sphere = prepare_mesh_for_rendering(std::move(sphere), "sphere");
    const Vec3f slf_radiance(0.05f, 0.04f, 0.03f);
    SurfaceLightField field(64, 64, DirectionSet::parabolic(8));
    for (std::size_t t = 0; t < 64 * 64; ++t) {
        field.set_valid(t, true);
        for (std::size_t k = 0; k < field.directions().size(); ++k)
            for (int c = 0; c < 3; ++c) field.texel(t)[3 * k + static_cast<std::size_t>(c)] = slf_radiance[c];
    }
    CompressOptions co;
    co.fit.clusters = 1;
    co.fit.components = 1;
    const CompressedSlf slfc = compress(field, co).compressed;
    SlfMaterial ball(slfc, sphere, "sphere");
    MirrorProbe probe;
    probe.fraction = 0.7f;
    probe.mean_reflected = Vec3f(0.5f, 0.5f, 0.5f);
    ball.set_mirror_probe(probe);
    std::vector<std::unique_ptr<EmissiveMaterial>> glow;
    std::vector<std::unique_ptr<GpuMesh>> gpu;
    std::vector<OffscreenRenderer::Draw> draws;
    gpu.push_back(std::make_unique<GpuMesh>(sphere));
    draws.push_back({gpu.back().get(), &ball});
    const std::vector<NamedMesh> faces = make_box_faces(Vec3f(-4, -4, -4), Vec3f(4, 4, 4), true);
    auto face_index = [](const std::string& n) { return (n[1] == 'x' ? 0 : n[1] == 'y' ? 2 : 4) + (n[0] == '-' ? 1 : 0); };
    for (const NamedMesh& f : faces) {
        glow.push_back(std::make_unique<EmissiveMaterial>(colours[face_index(f.name)]));
        gpu.push_back(std::make_unique<GpuMesh>(f.mesh));
        draws.push_back({gpu.back().get(), glow.back().get()});
    }
    Camera cam = Camera::look_at(Vec3f(1.2f, -0.9f, 0.6f), Vec3f(0, 0, 0));
    cam.fov_y_deg = 50;
    OffscreenRenderer r(kImage, kImage, 1);
    r.render(draws, cam);
    EXPECT_EQ(r.last_reflection_passes(), 1);  // the probe, drawn once
    const RgbaImage img = r.read_hdr();
    // The face a direction from the centre meets: its largest axis and sign (+x, -x, +y, ...).
    auto face_of = [](const Vec3f& d) {
        int a = 0;
        for (int i = 1; i < 3; ++i)
            if (std::abs(d[i]) > std::abs(d[a])) a = i;
        // Near an edge of the box: ambiguous, none.
        for (int i = 0; i < 3; ++i)
            if (i != a && std::abs(d[i]) > 0.85f * std::abs(d[a])) return -1;
        return 2 * a + (d[a] < 0 ? 1 : 0);
    };
    std::size_t checked = 0, good = 0;
    for (int y = 0; y < kImage; ++y)
        for (int x = 0; x < kImage; ++x) {
            Vec3f o, d;
            pixel_ray(cam, x, y, o, d);
            // The true sphere of radius 0.5 (the cube-sphere's vertices lie on it).
            const float b = o.dot(d), c = o.squaredNorm() - 0.25f, disc = b * b - c;
            if (disc <= 0) continue;
            const Vec3f p = o + (-b - std::sqrt(disc)) * d, n = p.normalized();
            if (-d.dot(n) < 0.4f) continue;  // the rim
            const int f = face_of(d - 2 * d.dot(n) * n);
            if (f < 0) continue;
            ++checked;
            const Vec3f want = slf_radiance + 0.7f * colours[f];
            const float* got = &img.rgba[(static_cast<std::size_t>(y) * kImage + x) * 4];
            bool ok = true;
            for (int ch = 0; ch < 3; ++ch) ok = ok && std::abs(got[ch] - want[ch]) <= 0.02f * (1 + want[ch]);
            good += ok;
        }
    // The faceted sphere's interpolated normals turn the reflection by a fraction of a degree.
    EXPECT_GT(checked, 1500u);
    EXPECT_GE(static_cast<double>(good) / static_cast<double>(checked), 0.97) << good << " of " << checked;
    // Depth 0: the mean reflected radiance instead, everywhere on the sphere.
    r.set_reflection_depth(0);
    r.render(draws, cam);
    EXPECT_EQ(r.last_reflection_passes(), 0);
    const RgbaImage mean = r.read_hdr();
    const std::size_t centre = (static_cast<std::size_t>(kImage / 2) * kImage + kImage / 2) * 4;
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(mean.rgba[centre + static_cast<std::size_t>(ch)], slf_radiance[ch] + 0.35f, 2e-3f);
}

TEST(MirrorPlane, FitsFlatMeshesAndRefusesTheOthers) {
    const Mesh quad = make_quad_mesh(Vec3f(1, 2, 3), Vec3f(0, 0, 2), Vec3f(4, 0, 0));  // facing +y... (0,0,2) x (4,0,0) = +y
    const std::optional<Vec4f> p = fit_mirror_plane(quad);
    ASSERT_TRUE(p.has_value());
    EXPECT_NEAR((*p - Vec4f(0, 1, 0, -2)).norm(), 0.0f, 1e-6f);
    // In millimetres, far from the origin: the same plane scaled.
    Mesh mm = quad;
    for (Vec3f& v : mm.positions) v = 1000.0f * v + Vec3f(5e4f, 0, 0);
    const std::optional<Vec4f> q = fit_mirror_plane(mm);
    ASSERT_TRUE(q.has_value());
    EXPECT_NEAR(q->w(), -2000.0f, 1e-2f);
    // Bent by a degree and a half, or one triangle turned over, or no area: not a mirror plane.
    Mesh bent = quad;
    bent.positions[2].y() += std::tan(1.5f * kPi / 180.0f) * 2.0f;
    EXPECT_FALSE(fit_mirror_plane(bent).has_value());
    Mesh flipped = quad;
    std::swap(flipped.triangles[1][1], flipped.triangles[1][2]);
    EXPECT_FALSE(fit_mirror_plane(flipped).has_value());
    Mesh degenerate = quad;
    for (Vec3f& v : degenerate.positions) v = Vec3f(1, 1, 1);
    EXPECT_FALSE(fit_mirror_plane(degenerate).has_value());
    EXPECT_FALSE(fit_mirror_plane(Mesh{}).has_value());
}

TEST(MirrorPlane, ReflectionMatrixMirrorsPointsThroughThePlane) {
    const Vec4f plane(0, 0.6f, 0.8f, -1.0f);
    const Mat4f r = reflection_matrix(plane);
    const Vec3f p(0.3f, 2.0f, -0.5f);
    const Vec3f q = (r * p.homogeneous()).head<3>();
    // Same distance on the other side, the segment along the normal, and an involution.
    EXPECT_NEAR(plane.dot(q.homogeneous()), -plane.dot(p.homogeneous()), 1e-5f);
    EXPECT_NEAR((q - p).normalized().cross(plane.head<3>()).norm(), 0.0f, 1e-5f);
    EXPECT_NEAR(((r * r) - Mat4f::Identity()).norm(), 0.0f, 1e-5f);
}

}  // namespace
}  // namespace slf
