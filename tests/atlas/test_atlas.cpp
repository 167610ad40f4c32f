// Tests of the atlas module: one test per invariant of a generated lightmap atlas, on a UV sphere
// (seam and pole duplicates, degenerate pole triangles), a box (six separate faces), a torus, a
// quad grid with tiled (overlapping) uvs and a 40k-triangle bumpy torus; plus the stages alone.
#include "slf/atlas/atlas_generator.h"
#include "slf/atlas/pack.h"
#include "slf/atlas/parameterize.h"
#include "slf/atlas/segment.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/scene/atlas.h"
#include "slf/scene/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <string>

namespace slf {
namespace {

// Triangles below this 3D area (texels^2) are not held to per-triangle bounds: float uvs carry
// rounding errors of up to ~5e-4 texels at 8192 texels, which matter only for tinier triangles.
constexpr double kMinTestedTriangleArea = 1.0;
// Per-chart area ratio: charts are scaled to equal areas in double; only float rounding remains.
constexpr double kChartAreaTolerance = 1.01;
// Slack on the per-triangle bound kMaxAreaDistortion for the same rounding.
constexpr double kTriangleAreaSlack = 1.01;
// Flipped triangles are counted above this 3D area (texels^2), where rounding cannot flip one.
constexpr double kMinFlipTestedArea = 0.01;
// A disk of this radius (texels) always holds a texel centre: the covering radius of the unit
// lattice is sqrt(2)/2 = 0.7071; the rest keeps the centre clear of the triangle's edges.
constexpr double kCoveringRadius = 0.75;
// Charts whose largest inscribed circle is at least this big (texels) are anchored on a texel
// centre that float rounding cannot move out of them.
constexpr double kMinAnchorRadius = 0.01;
// Valid texels versus surface area * density^2: texel-centre sampling estimates a chart's area
// without bias; the error grows with chart perimeter / area (about 1 texel of boundary per texel
// of perimeter), which for these meshes' charts (tens of texels across or more) stays within 15%.
constexpr double kDensityFactor = 1.15;
// Normals of two triangles in one chart differ by at most twice the cone half-angle (+ rounding).
constexpr double kConeSlackDeg = 0.01;

Mesh make_uv_sphere(float radius, int segments, int rings) {
    Mesh m;
    for (int i = 0; i <= rings; ++i)
        for (int j = 0; j <= segments; ++j) {
            float theta = kPi * static_cast<float>(i) / static_cast<float>(rings);
            float phi = 2 * kPi * static_cast<float>(j) / static_cast<float>(segments);
            if (j == segments) phi = 0;  // the seam: same position, other uv
            Vec3f n(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
            if (i == 0) n = Vec3f(0, 0, 1);
            if (i == rings) n = Vec3f(0, 0, -1);
            m.positions.push_back(radius * n);
            m.normals.push_back(n);
            m.uvs.emplace_back(static_cast<float>(j) / static_cast<float>(segments), static_cast<float>(i) / static_cast<float>(rings));
        }
    auto id = [&](int i, int j) { return static_cast<std::uint32_t>(i * (segments + 1) + j); };
    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            // Outward: theta grows southwards, phi eastwards; the pole rows give degenerate triangles.
            m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
            m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
    compute_vertex_tangents(m);
    return m;
}

Mesh make_torus(float major, float minor, int segments, int sides, float bump = 0) {
    Mesh m;
    for (int i = 0; i <= segments; ++i)
        for (int j = 0; j <= sides; ++j) {
            float u = 2 * kPi * static_cast<float>(i % segments) / static_cast<float>(segments);
            float v = 2 * kPi * static_cast<float>(j % sides) / static_cast<float>(sides);
            float r = minor * (1 + bump * std::sin(7 * u) * std::sin(5 * v));
            Vec3f centre(major * std::cos(u), major * std::sin(u), 0);
            Vec3f dir(std::cos(v) * std::cos(u), std::cos(v) * std::sin(u), std::sin(v));
            m.positions.push_back(centre + r * dir);
            m.uvs.emplace_back(static_cast<float>(i) / static_cast<float>(segments), static_cast<float>(j) / static_cast<float>(sides));
        }
    auto id = [&](int i, int j) { return static_cast<std::uint32_t>(i * (sides + 1) + j); };
    for (int i = 0; i < segments; ++i)
        for (int j = 0; j < sides; ++j) {
            m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
            m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
    compute_vertex_normals(m);
    compute_vertex_tangents(m);
    return m;
}

Mesh make_box() {
    Mesh m;
    for (const auto& face : make_box_faces(Vec3f(-1, -0.5f, -0.25f), Vec3f(1, 0.5f, 0.25f), false)) m.append(face.mesh);
    return m;
}

// A cells x cells grid of `size` metres with slight relief, every cell's uvs spanning [0, 1]^2.
Mesh make_tiled_grid(int cells, float size) {
    Mesh m;
    const float step = size / static_cast<float>(cells);
    auto height = [](float x, float y) { return 0.02f * std::sin(3 * x) * std::cos(2 * y); };
    for (int i = 0; i < cells; ++i)
        for (int j = 0; j < cells; ++j) {
            auto base = static_cast<std::uint32_t>(m.positions.size());
            for (int k = 0; k < 4; ++k) {
                int di = (k == 1 || k == 2) ? 1 : 0, dj = k >= 2 ? 1 : 0;
                float x = static_cast<float>(i + di) * step, y = static_cast<float>(j + dj) * step;
                m.positions.emplace_back(x, y, height(x, y));
                m.uvs.emplace_back(static_cast<float>(di), static_cast<float>(dj));
            }
            m.triangles.push_back({base, base + 1, base + 2});
            m.triangles.push_back({base, base + 2, base + 3});
        }
    compute_vertex_normals(m);
    compute_vertex_tangents(m);
    return m;
}

struct Case {
    std::function<Mesh()> make;
    float density;
};

const std::map<std::string, Case>& cases() {
    static const std::map<std::string, Case> all = {
        {"sphere", {[] { return make_uv_sphere(1.0f, 48, 24); }, 32}},
        {"box", {[] { return make_box(); }, 32}},
        {"torus", {[] { return make_torus(1.0f, 0.35f, 64, 32); }, 48}},
        {"tiled_grid", {[] { return make_tiled_grid(8, 2.0f); }, 32}},
        {"large_bumpy_torus", {[] { return make_torus(1.0f, 0.35f, 200, 100, 0.15f); }, 64}},
    };
    return all;
}

struct Generated {
    Mesh input;
    AtlasOptions options;
    GeneratedAtlas atlas;
    AtlasSampling sampling;
};

const Generated& generated(const std::string& name) {
    static std::map<std::string, std::unique_ptr<Generated>> cache;
    auto& slot = cache[name];
    if (!slot) {
        slot = std::make_unique<Generated>();
        const Case& c = cases().at(name);
        slot->input = c.make();
        slot->options.texel_density = c.density;
        slot->atlas = generate_atlas(slot->input, slot->options, name);
        slot->sampling = sample_atlas(slot->atlas.mesh, slot->atlas.width, slot->atlas.height, name);
    }
    return *slot;
}

double area_3d(const Mesh& m, std::size_t t) {
    const auto& tri = m.triangles[t];
    return 0.5 * (m.positions[tri[1]] - m.positions[tri[0]]).cross(m.positions[tri[2]] - m.positions[tri[0]]).cast<double>().norm();
}

std::array<Vec2d, 3> texel_corners(const GeneratedAtlas& a, std::size_t t) {
    std::array<Vec2d, 3> p;
    for (std::size_t k = 0; k < 3; ++k) {
        const Vec2f& uv = a.mesh.uvs[a.mesh.triangles[t][k]];
        p[k] = Vec2d(static_cast<double>(uv.x()) * a.width, static_cast<double>(uv.y()) * a.height);
    }
    return p;
}

double signed_area(const std::array<Vec2d, 3>& p) {
    return 0.5 * ((p[1] - p[0]).x() * (p[2] - p[0]).y() - (p[2] - p[0]).x() * (p[1] - p[0]).y());
}

double inradius(const std::array<Vec2d, 3>& p) {
    double perimeter = (p[1] - p[0]).norm() + (p[2] - p[1]).norm() + (p[0] - p[2]).norm();
    return perimeter > 0 ? 2 * std::abs(signed_area(p)) / perimeter : 0;
}

class AtlasInvariant : public ::testing::TestWithParam<std::string> {};

TEST_P(AtlasInvariant, KeepsTrianglesPositionsAndNormals) {
    const Generated& g = generated(GetParam());
    const Mesh& in = g.input;
    const Mesh& out = g.atlas.mesh;
    ASSERT_EQ(out.triangles.size(), in.triangles.size());
    ASSERT_EQ(out.uvs.size(), out.positions.size());
    ASSERT_EQ(out.normals.size(), out.positions.size());
    ASSERT_EQ(out.tangents.size(), out.positions.size());
    ASSERT_EQ(g.atlas.triangle_chart.size(), in.triangles.size());
    for (std::size_t t = 0; t < in.triangles.size(); ++t)
        for (std::size_t k = 0; k < 3; ++k) {
            EXPECT_EQ(out.positions[out.triangles[t][k]], in.positions[in.triangles[t][k]]);
            EXPECT_EQ(out.normals[out.triangles[t][k]], in.normals[in.triangles[t][k]]);
        }
    EXPECT_GE(g.atlas.width, g.options.min_size);
    EXPECT_GE(g.atlas.height, g.options.min_size);
}

// (1) Charts never overlap at texel centres: sample_atlas() at the generated size does not throw.
TEST_P(AtlasInvariant, ChartsNeverOverlapAtTexelCentres) {
    const Generated& g = generated(GetParam());
    EXPECT_NO_THROW(sample_atlas(g.atlas.mesh, g.atlas.width, g.atlas.height, GetParam()));
    EXPECT_NO_THROW(validate_atlas(g.atlas.mesh, GetParam()));
    EXPECT_TRUE(atlas_is_usable(g.atlas.mesh, g.atlas.width, g.atlas.height));
}

// (2) Every triangle is covered: it lies inside the atlas with the gutter to the border; every
// chart owns a texel (its anchor); and every triangle that is wide enough to hold a texel centre
// wherever it lies (uv inscribed radius >= kCoveringRadius) owns one.
TEST_P(AtlasInvariant, EveryTriangleIsCovered) {
    const Generated& g = generated(GetParam());
    const GeneratedAtlas& a = g.atlas;
    const int gutter = g.options.gutter;
    std::vector<std::size_t> owned(a.mesh.triangles.size(), 0), chart_texels(a.charts, 0);
    for (std::size_t t = 0; t < g.sampling.texel_count(); ++t)
        if (g.sampling.valid[t]) {
            ++owned[g.sampling.texels[t].triangle];
            ++chart_texels[a.triangle_chart[g.sampling.texels[t].triangle]];
        }
    std::vector<double> chart_radius(a.charts, 0);
    std::size_t wide = 0;
    for (std::size_t t = 0; t < a.mesh.triangles.size(); ++t) {
        const auto p = texel_corners(a, t);
        for (const auto& q : p) {
            EXPECT_GE(q.x(), gutter - 1e-3);
            EXPECT_LE(q.x(), a.width - gutter + 1e-3);
            EXPECT_GE(q.y(), gutter - 1e-3);
            EXPECT_LE(q.y(), a.height - gutter + 1e-3);
        }
        const double r = inradius(p);
        chart_radius[a.triangle_chart[t]] = std::max(chart_radius[a.triangle_chart[t]], r);
        if (r >= kCoveringRadius) {
            ++wide;
            EXPECT_GT(owned[t], 0u) << "triangle " << t << " inradius " << r;
        }
    }
    std::size_t anchored = 0;
    for (std::size_t c = 0; c < a.charts; ++c)
        if (chart_radius[c] >= kMinAnchorRadius) {
            ++anchored;
            EXPECT_GT(chart_texels[c], 0u) << "chart " << c;
        }
    EXPECT_GT(anchored + wide, 0u);
}

// (3a) Area distortion: per chart the uv area (texels) equals the 3D area * density^2, per
// triangle the ratio lies within [1 / kMaxAreaDistortion, kMaxAreaDistortion].
TEST_P(AtlasInvariant, AreaDistortionIsBounded) {
    const Generated& g = generated(GetParam());
    const GeneratedAtlas& a = g.atlas;
    const double d2 = static_cast<double>(g.options.texel_density) * g.options.texel_density;
    std::vector<double> chart_uv(a.charts, 0), chart_3d(a.charts, 0);
    std::size_t tested = 0;
    for (std::size_t t = 0; t < a.mesh.triangles.size(); ++t) {
        const double uv = signed_area(texel_corners(a, t)), area = area_3d(a.mesh, t) * d2;
        chart_uv[a.triangle_chart[t]] += uv;
        chart_3d[a.triangle_chart[t]] += area;
        if (area < kMinTestedTriangleArea) continue;
        ++tested;
        EXPECT_LE(uv / area, kMaxAreaDistortion * kTriangleAreaSlack) << "triangle " << t;
        EXPECT_GE(uv / area, 1 / (kMaxAreaDistortion * kTriangleAreaSlack)) << "triangle " << t;
    }
    EXPECT_GT(tested, 0u);
    for (std::size_t c = 0; c < a.charts; ++c) {
        if (chart_3d[c] < kMinTestedTriangleArea) continue;
        EXPECT_LE(chart_uv[c] / chart_3d[c], kChartAreaTolerance) << "chart " << c;
        EXPECT_GE(chart_uv[c] / chart_3d[c], 1 / kChartAreaTolerance) << "chart " << c;
    }
    EXPECT_LE(a.max_area_distortion, kMaxAreaDistortion);
    EXPECT_GE(a.max_area_distortion, 1.0);
}

// (3b) No flipped triangles within a chart: every triangle winds counter-clockwise in uv.
TEST_P(AtlasInvariant, NoTriangleIsFlipped) {
    const Generated& g = generated(GetParam());
    const double d2 = static_cast<double>(g.options.texel_density) * g.options.texel_density;
    for (std::size_t t = 0; t < g.atlas.mesh.triangles.size(); ++t)
        if (area_3d(g.atlas.mesh, t) * d2 >= kMinFlipTestedArea) {
            EXPECT_GT(signed_area(texel_corners(g.atlas, t)), 0) << "triangle " << t;
        }
}

// (3c) The normal cone: two face normals of one chart differ by at most twice max_cone_deg.
TEST_P(AtlasInvariant, ChartNormalsStayInTheCone) {
    const Generated& g = generated(GetParam());
    const GeneratedAtlas& a = g.atlas;
    const double d2 = static_cast<double>(g.options.texel_density) * g.options.texel_density;
    std::vector<std::int64_t> first(a.charts, -1);
    const double limit = std::cos((2 * g.options.max_cone_deg + kConeSlackDeg) * kPiD / 180);
    for (std::size_t t = 0; t < a.mesh.triangles.size(); ++t) {
        if (area_3d(a.mesh, t) * d2 <= 1e-6) continue;
        auto& f = first[a.triangle_chart[t]];
        if (f < 0) {
            f = static_cast<std::int64_t>(t);
            continue;
        }
        EXPECT_GE(a.mesh.face_normal(t).dot(a.mesh.face_normal(static_cast<std::size_t>(f))), limit);
    }
}

// (4) Gutters: no valid texel within `gutter` texels (Chebyshev) of a valid texel of another
// chart, nor of the border.
TEST_P(AtlasInvariant, GuttersSeparateCharts) {
    const Generated& g = generated(GetParam());
    const AtlasSampling& s = g.sampling;
    const int w = s.width, h = s.height, gutter = g.options.gutter;
    auto chart_at = [&](int x, int y) -> std::int64_t {
        const std::size_t t = static_cast<std::size_t>(y) * w + x;
        return s.valid[t] ? static_cast<std::int64_t>(g.atlas.triangle_chart[s.texels[t].triangle]) : -1;
    };
    std::size_t violations = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::int64_t c = chart_at(x, y);
            if (c < 0) continue;
            if (x < gutter || y < gutter || x >= w - gutter || y >= h - gutter) ++violations;
            for (int dy = -gutter; dy <= gutter; ++dy)
                for (int dx = -gutter; dx <= gutter; ++dx) {
                    int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
                    const std::int64_t o = chart_at(xx, yy);
                    if (o >= 0 && o != c) ++violations;
                }
        }
    EXPECT_EQ(violations, 0u);
}

// (5) Determinism: the same input gives bit-identical uvs, also with one thread.
TEST_P(AtlasInvariant, IsDeterministic) {
    const Generated& g = generated(GetParam());
    GeneratedAtlas again;
    {
        ThreadLimit one(1);
        again = generate_atlas(g.input, g.options, GetParam());
    }
    EXPECT_EQ(again.width, g.atlas.width);
    EXPECT_EQ(again.height, g.atlas.height);
    EXPECT_EQ(again.charts, g.atlas.charts);
    EXPECT_EQ(again.triangle_chart, g.atlas.triangle_chart);
    ASSERT_EQ(again.mesh.uvs.size(), g.atlas.mesh.uvs.size());
    EXPECT_TRUE(again.mesh.triangles == g.atlas.mesh.triangles);
    std::size_t differing = 0;
    for (std::size_t i = 0; i < again.mesh.uvs.size(); ++i) differing += again.mesh.uvs[i] != g.atlas.mesh.uvs[i];
    EXPECT_EQ(differing, 0u);
}

// (6) Texel density: valid texels ~ surface area * density^2.
TEST_P(AtlasInvariant, HonoursTexelDensity) {
    const Generated& g = generated(GetParam());
    const double expected = g.input.area() * g.options.texel_density * g.options.texel_density;
    const double valid = static_cast<double>(g.sampling.valid_count());
    EXPECT_LE(valid, expected * kDensityFactor);
    EXPECT_GE(valid, expected / kDensityFactor);
}

INSTANTIATE_TEST_SUITE_P(Meshes, AtlasInvariant, ::testing::Values("sphere", "box", "torus", "tiled_grid", "large_bumpy_torus"),
                         [](const ::testing::TestParamInfo<std::string>& param) { return param.param; });

// (7) An atlas larger than max_size is an slf::Error naming `where`, the size needed and the limit.
TEST(AtlasGenerator, MaxSizeExceededNamesWhereAndSizes) {
    AtlasOptions o;
    o.texel_density = 64;
    o.max_size = 128;
    o.min_size = 16;
    try {
        generate_atlas(make_uv_sphere(1.0f, 24, 12), o, "models/ball.glb");
        FAIL() << "expected slf::Error";
    } catch (const Error& e) {
        const std::string msg = e.what();
        EXPECT_EQ(e.where(), "models/ball.glb");
        EXPECT_NE(msg.find("models/ball.glb"), std::string::npos) << msg;
        EXPECT_NE(msg.find("128 x 128"), std::string::npos) << msg;
        EXPECT_NE(msg.find("needed"), std::string::npos) << msg;
    }
    // One chart wider than the limit on its own.
    o.max_size = 64;
    EXPECT_THROW(generate_atlas(make_quad_mesh(Vec3f::Zero(), Vec3f(2, 0, 0), Vec3f(0, 2, 0)), o, "q"), Error);
}

// Uv area in texels^2 of a generated atlas over its 3D area: texel_density^2 (equal-area charts).
double texels_per_square_metre(const GeneratedAtlas& a) {
    double uv = 0;
    for (const auto& t : a.mesh.triangles) {
        const Vec2f p = a.mesh.uvs[t[1]] - a.mesh.uvs[t[0]], q = a.mesh.uvs[t[2]] - a.mesh.uvs[t[0]];
        uv += 0.5 * std::abs(double(p.x()) * q.y() - double(p.y()) * q.x()) * a.width * a.height;
    }
    return uv / a.mesh.area();
}

// (8) Any unit, any size: with fit_density the density is lowered until the charts fit, the
// invariants hold at the density reached, and it is not lowered far below what fits.
TEST(AtlasGenerator, FitDensityLowersTheDensityUntilTheChartsFit) {
    AtlasOptions o;
    o.texel_density = 64;
    o.max_size = 128;
    o.fit_density = true;
    const GeneratedAtlas ball = generate_atlas(make_uv_sphere(1.0f, 24, 12), o, "ball");
    EXPECT_LE(std::max(ball.width, ball.height), 128);
    EXPECT_GE(std::max(ball.width, ball.height), 64);  // the larger try: not far below the limit
    EXPECT_LT(ball.texel_density, 64);
    EXPECT_GT(ball.texel_density, 10);
    EXPECT_NEAR(texels_per_square_metre(ball), ball.texel_density * ball.texel_density, 0.01 * ball.texel_density * ball.texel_density);
    EXPECT_NO_THROW(sample_atlas(ball.mesh, ball.width, ball.height, "ball"));
    EXPECT_TRUE(atlas_is_usable(ball.mesh, ball.width, ball.height));
    // A 1 m cube modelled in millimetres (1000 units a side) at 32 texels per unit: 32000 texels
    // a face, refused without fit_density, a valid atlas with it.
    Mesh cube;
    for (const auto& f : make_box_faces(Vec3f::Zero(), Vec3f::Constant(1000), false)) cube.append(f.mesh);
    cube.uvs.clear();
    cube.tangents.clear();
    AtlasOptions mm;
    mm.texel_density = 32;
    EXPECT_THROW(generate_atlas(cube, mm, "cube.obj"), AtlasTooLarge);
    mm.fit_density = true;
    const GeneratedAtlas a = generate_atlas(cube, mm, "cube.obj");
    EXPECT_EQ(a.charts, 6u);
    EXPECT_LE(std::max(a.width, a.height), 8192);
    EXPECT_GE(std::max(a.width, a.height), 4096);
    EXPECT_NEAR(texels_per_square_metre(a), a.texel_density * a.texel_density, 0.01 * a.texel_density * a.texel_density);
    EXPECT_TRUE(atlas_is_usable(a.mesh, a.width, a.height));
    // A density that already fits is left as it is.
    o.max_size = 8192;
    EXPECT_EQ(generate_atlas(make_uv_sphere(1.0f, 24, 12), o, "ball").texel_density, 64.0);
}

TEST(AtlasGenerator, BadMeshesAreErrors) {
    AtlasOptions o;
    EXPECT_THROW(generate_atlas(Mesh{}, o, "empty"), Error);
    Mesh bad = make_quad_mesh(Vec3f::Zero(), Vec3f::UnitX(), Vec3f::UnitY());
    bad.triangles.push_back({0, 1, 9});
    EXPECT_THROW(generate_atlas(bad, o, "bad"), Error);
}

TEST(AtlasGenerator, SphereIsSeveralChartsAndBoxSixFaces) {
    EXPECT_GT(generated("sphere").atlas.charts, 2u);
    EXPECT_EQ(generated("box").atlas.charts, 6u);
    EXPECT_EQ(generated("tiled_grid").atlas.charts, 1u);  // tiled uv seams do not cut charts
}

TEST(AtlasGenerator, MeshWithoutNormalsGetsThem) {
    Mesh m = make_tiled_grid(4, 1.0f);
    m.normals.clear();
    m.tangents.clear();
    m.uvs.clear();
    GeneratedAtlas a = generate_atlas(m, AtlasOptions{}, "no normals");
    ASSERT_EQ(a.mesh.normals.size(), a.mesh.positions.size());
    EXPECT_NO_THROW(sample_atlas(a.mesh, a.width, a.height));
}

TEST(AtlasIsUsable, RejectsTiledMissingAndOutOfRangeUvs) {
    Mesh tiled = make_tiled_grid(8, 2.0f);
    EXPECT_FALSE(atlas_is_usable(tiled, 256, 256));
    Mesh none = tiled;
    none.uvs.clear();
    EXPECT_FALSE(atlas_is_usable(none, 256, 256));
    Mesh quad = make_quad_mesh(Vec3f::Zero(), Vec3f::UnitX(), Vec3f::UnitY());
    EXPECT_TRUE(atlas_is_usable(quad, 64, 64));
    quad.uvs[2] = Vec2f(1.5f, 1.0f);
    EXPECT_FALSE(atlas_is_usable(quad, 64, 64));
    Mesh collapsed = make_quad_mesh(Vec3f::Zero(), Vec3f::UnitX(), Vec3f::UnitY());
    for (auto& uv : collapsed.uvs) uv = Vec2f(0.5f, 0.5f);
    EXPECT_FALSE(atlas_is_usable(collapsed, 64, 64));
    // The sphere's own lat-long uvs do not overlap (they are usable, if distorted).
    EXPECT_TRUE(atlas_is_usable(make_uv_sphere(1.0f, 48, 24), 256, 256));
}

TEST(Segment, AdjacencyConnectsAcrossUvSeams) {
    Mesh box = make_box();
    TriangleAdjacency adj = build_adjacency(box.positions, box.triangles);
    EXPECT_EQ(adj.welded_count, 8u);
    for (const auto& n : adj.neighbour)
        for (std::int32_t t : n) EXPECT_GE(t, 0);  // closed: every edge has a neighbour
    Segmentation seg = segment_charts(box.positions, box.triangles, adj);
    EXPECT_EQ(seg.charts.size(), 6u);
    Mesh sphere = make_uv_sphere(1.0f, 16, 8);
    TriangleAdjacency sadj = build_adjacency(sphere.positions, sphere.triangles);
    EXPECT_EQ(sadj.welded_count, 16u * 7u + 2u);
}

TEST(Segment, EulerCharacteristicAndBisection) {
    Mesh grid = make_tiled_grid(4, 1.0f);
    TriangleAdjacency adj = build_adjacency(grid.positions, grid.triangles);
    std::vector<std::uint32_t> all(grid.triangles.size());
    for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
    EXPECT_EQ(chart_euler_characteristic(all, grid.triangles, adj), 1);  // a disk
    Mesh torus = make_torus(1.0f, 0.3f, 16, 8);
    TriangleAdjacency tadj = build_adjacency(torus.positions, torus.triangles);
    std::vector<std::uint32_t> ring(torus.triangles.size());
    for (std::uint32_t i = 0; i < ring.size(); ++i) ring[i] = i;
    EXPECT_EQ(chart_euler_characteristic(ring, torus.triangles, tadj), 0);  // a torus
    auto parts = bisect_chart(all, grid.positions, grid.triangles, adj);
    EXPECT_FALSE(parts[0].empty());
    EXPECT_FALSE(parts[1].empty());
    EXPECT_EQ(parts[0].size() + parts[1].size(), all.size());
}

TEST(Parameterize, LscmOfAFlatPatchIsAnIsometry) {
    // A curved-outline flat patch in a tilted plane: LSCM must reproduce its shape.
    Mesh grid = make_tiled_grid(6, 3.0f);
    TriangleAdjacency adj = build_adjacency(grid.positions, grid.triangles);
    std::vector<Vec3d> p(adj.welded_count);
    Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.7, Vec3d(1, 2, 3).normalized()).toRotationMatrix();
    for (std::size_t v = 0; v < grid.positions.size(); ++v) {
        Vec3d q = grid.positions[v].cast<double>();
        q.z() = 0;
        p[adj.welded[v]] = tilt * q;
    }
    std::vector<TriangleIndices> tris;
    for (const auto& t : grid.triangles) tris.push_back({adj.welded[t[0]], adj.welded[t[1]], adj.welded[t[2]]});
    std::vector<Vec2d> uv;
    ASSERT_TRUE(lscm(p, tris, uv));
    for (const auto& t : tris)
        for (std::size_t k = 0; k < 3; ++k) {
            double d3 = (p[t[k]] - p[t[(k + 1) % 3]]).norm(), d2 = (uv[t[k]] - uv[t[(k + 1) % 3]]).norm();
            EXPECT_NEAR(d2, d3, 1e-9);
        }
    ChartCheck check = normalise_and_check(p, tris, uv);
    EXPECT_TRUE(check.ok) << check.failure;
    EXPECT_NEAR(check.max_area_distortion, 1.0, 1e-9);
}

TEST(Parameterize, LscmOfACylinderPatchIsNearlyIsometric) {
    // Developable: LSCM should unroll it with little area distortion.
    std::vector<Vec3d> p;
    std::vector<TriangleIndices> tris;
    const int nu = 24, nv = 12;
    for (int i = 0; i <= nu; ++i)
        for (int j = 0; j <= nv; ++j) {
            double a = 1.5 * i / nu;  // 86 degrees of arc
            p.emplace_back(std::cos(a), std::sin(a), 1.0 * j / nv);
        }
    for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nv; ++j) {
            auto id = [&](int a, int b) { return static_cast<std::uint32_t>(a * (nv + 1) + b); };
            tris.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
            tris.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
    ChartParameterization r = parameterize_chart(p, tris, Vec3d(1, 1, 0).normalized());
    ASSERT_TRUE(r.ok);
    EXPECT_EQ(r.method, ChartMethod::lscm);
    EXPECT_LT(r.max_area_distortion, 1.05);
}

TEST(Parameterize, OverlapTest) {
    std::array<Vec2d, 3> a{Vec2d(0, 0), Vec2d(1, 0), Vec2d(0, 1)};
    std::array<Vec2d, 3> shares_edge{Vec2d(1, 0), Vec2d(1, 1), Vec2d(0, 1)};
    std::array<Vec2d, 3> shares_vertex{Vec2d(1, 0), Vec2d(2, 0), Vec2d(2, 1)};
    std::array<Vec2d, 3> inside{Vec2d(0.1, 0.1), Vec2d(0.3, 0.1), Vec2d(0.1, 0.3)};
    std::array<Vec2d, 3> crossing{Vec2d(0.4, 0.4), Vec2d(1, 1), Vec2d(0.2, 1)};
    EXPECT_FALSE(triangles_overlap(a, shares_edge, 1e-9));
    EXPECT_FALSE(triangles_overlap(a, shares_vertex, 1e-9));
    EXPECT_TRUE(triangles_overlap(a, inside, 1e-9));
    EXPECT_TRUE(triangles_overlap(a, crossing, 1e-9));
}

TEST(Pack, MinAreaRotationAlignsARotatedRectangle) {
    std::vector<Vec2d> pts;
    const double angle = 0.4;
    Eigen::Matrix2d r = Eigen::Rotation2Dd(angle).toRotationMatrix();
    for (Vec2d p : {Vec2d(0, 0), Vec2d(4, 0), Vec2d(4, 1), Vec2d(0, 1), Vec2d(2, 0.5)}) pts.push_back(r * p);
    Eigen::Matrix2d back = Eigen::Rotation2Dd(min_area_rotation(pts)).toRotationMatrix();
    Eigen::AlignedBox2d box;
    for (const auto& p : pts) box.extend(Vec2d(back * p));
    EXPECT_NEAR(box.sizes().x(), 4, 1e-9);
    EXPECT_NEAR(box.sizes().y(), 1, 1e-9);
}

TEST(Pack, RectangleCellsKeepTheGutterAndAnchorsSitOnTexelCentres) {
    std::vector<PackChart> charts;
    for (int i = 0; i < 30; ++i) {
        PackChart c;
        double s = 3 + i % 7, t = 2 + i % 5;
        c.points = {Vec2d(0.3, 0.2), Vec2d(0.3 + s, 0.2), Vec2d(0.3 + s, 0.2 + t), Vec2d(0.3, 0.2 + t)};
        c.triangles = {{0, 1, 2}, {0, 2, 3}};  // solid rectangles: their cells cannot nest
        c.anchor = Vec2d(0.3 + s / 2, 0.2 + t / 2);
        charts.push_back(c);
    }
    PackOptions o;
    PackedAtlas a = pack_charts(charts, o, "pack");
    for (std::size_t i = 0; i < charts.size(); ++i) {
        const ChartPlacement& p = a.placements[i];
        Vec2d anchor = p.apply(charts[i].anchor);
        EXPECT_NEAR(anchor.x() - std::floor(anchor.x()), 0.5, 1e-9);
        EXPECT_NEAR(anchor.y() - std::floor(anchor.y()), 0.5, 1e-9);
        EXPECT_GE(p.cell_min.x(), o.gutter);
        EXPECT_GE(p.cell_min.y(), o.gutter);
        EXPECT_LE(p.cell_min.x() + p.cell_size.x() + o.gutter, a.width);
        EXPECT_LE(p.cell_min.y() + p.cell_size.y() + o.gutter, a.height);
        for (const auto& q : charts[i].points) {
            Vec2d x = p.apply(q);
            EXPECT_GE(x.x(), p.cell_min.x() - 1e-6);
            EXPECT_LE(x.x(), p.cell_min.x() + p.cell_size.x() + 1e-6);
            EXPECT_GE(x.y(), p.cell_min.y() - 1e-6);
            EXPECT_LE(x.y(), p.cell_min.y() + p.cell_size.y() + 1e-6);
        }
        for (std::size_t j = 0; j < i; ++j) {
            const ChartPlacement& q = a.placements[j];
            bool apart = p.cell_min.x() >= q.cell_min.x() + q.cell_size.x() + o.gutter ||
                         q.cell_min.x() >= p.cell_min.x() + p.cell_size.x() + o.gutter ||
                         p.cell_min.y() >= q.cell_min.y() + q.cell_size.y() + o.gutter ||
                         q.cell_min.y() >= p.cell_min.y() + p.cell_size.y() + o.gutter;
            EXPECT_TRUE(apart) << i << " " << j;
        }
    }
}

}  // namespace
}  // namespace slf
