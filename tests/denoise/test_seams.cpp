// Seam stitching (denoise/seams.h): two charts meeting at one 3D edge agree after it; a chart
// without seams, or seams that already agree, are left alone.
#include "slf/denoise/seams.h"
#include "slf/scene/atlas.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace slf {
namespace {

// Two unit quads side by side in 3D (x in [0, 1] and [1, 2]), on two charts of the atlas with a
// gap between them: the edge x = 1 is a seam (the same 3D endpoints, other uvs).
Mesh two_charts() {
    Mesh m;
    auto quad = [&](float x0, float u0, float u1) {
        const auto base = static_cast<std::uint32_t>(m.positions.size());
        m.positions.insert(m.positions.end(), {Vec3f(x0, 0, 0), Vec3f(x0 + 1, 0, 0), Vec3f(x0 + 1, 1, 0), Vec3f(x0, 1, 0)});
        m.uvs.insert(m.uvs.end(), {Vec2f(u0, 0.05f), Vec2f(u1, 0.05f), Vec2f(u1, 0.95f), Vec2f(u0, 0.95f)});
        m.triangles.push_back({base, base + 1, base + 2});
        m.triangles.push_back({base, base + 2, base + 3});
    };
    quad(0, 0.05f, 0.45f);
    quad(1, 0.55f, 0.95f);
    m.normals.assign(m.positions.size(), Vec3f::UnitZ());
    m.tangents.assign(m.positions.size(), Vec3f::UnitX());
    return m;
}

// An SLF on the mesh's atlas whose value at texel (x, y) is f(x, y) in every direction.
template <class F>
SurfaceLightField slf_on(const Mesh& mesh, F f) {
    const AtlasSampling atlas = sample_atlas(mesh, 32, 32);
    SurfaceLightField slf(32, 32, DirectionSet::parabolic(2));
    for (std::size_t t = 0; t < slf.texel_count(); ++t) {
        slf.set_valid(t, atlas.valid[t] != 0);
        if (!atlas.valid[t]) continue;
        const float v = f(static_cast<int>(t % 32), static_cast<int>(t / 32));
        for (std::size_t d = 0; d < slf.direction_count(); ++d) slf.set_radiance(t, d, Vec3f(v, 0.5f * v, 0.25f * v));
    }
    return slf;
}

TEST(Seams, TwoChartsAgreeAlongTheirSharedEdgeAfterStitching) {
    const Mesh mesh = two_charts();
    // Left chart 1, right chart 2: a step of 2x across the 3D edge.
    SurfaceLightField out = slf_on(mesh, [](int x, int) { return x < 16 ? 1.0f : 2.0f; });
    SeamOptions strong;
    strong.lambda = 0.1f;
    const SeamStats s = stitch_seams(out, mesh, strong);
    EXPECT_EQ(s.seam_edges, 1u);
    EXPECT_GT(s.samples, 20u);
    EXPECT_GT(s.mismatch_before, 0.3);
    // lambda 0.1 against agreement: the residual mismatch is a small fraction of the step.
    EXPECT_LT(s.mismatch_after, 0.1 * s.mismatch_before) << s.mismatch_after;
    // The texels at the seam meet in between; texels away from it keep their values.
    const std::size_t left_edge = 16 * 32 + 13, right_edge = 16 * 32 + 18;  // the columns nearest x = 1
    ASSERT_TRUE(out.valid(left_edge) && out.valid(right_edge));
    EXPECT_GT(out.radiance(left_edge, 0).x(), 1.2f);
    EXPECT_LT(out.radiance(right_edge, 0).x(), 1.8f);
    EXPECT_FLOAT_EQ(out.radiance(16 * 32 + 5, 0).x(), 1.0f);
    EXPECT_FLOAT_EQ(out.radiance(16 * 32 + 27, 0).x(), 2.0f);
    // Every channel and direction moves alike (the same system for each).
    EXPECT_NEAR(out.radiance(left_edge, 3).y(), 0.5f * out.radiance(left_edge, 0).x(), 1e-4f);
    // The default weighs each texel's own value ten times more: a gentler, still large, cut.
    SurfaceLightField gentle = slf_on(mesh, [](int x, int) { return x < 16 ? 1.0f : 2.0f; });
    const SeamStats g = stitch_seams(gentle, mesh);
    EXPECT_LT(g.mismatch_after, 0.3 * g.mismatch_before) << g.mismatch_after;
    EXPECT_GT(g.mismatch_after, s.mismatch_after);
}

TEST(Seams, AgreeingSeamsAndChartsWithoutSeamsStayAsTheyAre) {
    const Mesh mesh = two_charts();
    const SurfaceLightField flat = slf_on(mesh, [](int, int y) { return 1.0f + 0.01f * static_cast<float>(y); });
    SurfaceLightField out = slf_on(mesh, [](int, int y) { return 1.0f + 0.01f * static_cast<float>(y); });
    const SeamStats s = stitch_seams(out, mesh);
    EXPECT_LT(s.mismatch_before, 1e-6);
    for (std::size_t t = 0; t < out.texel_count(); ++t)
        if (out.valid(t)) {
            ASSERT_NEAR(out.radiance(t, 0).x(), flat.radiance(t, 0).x(), 1e-4f) << t;
        }
    // One chart: no seam, the SLF returned as it is.
    Mesh one = two_charts();
    one.positions.resize(4), one.uvs.resize(4), one.normals.resize(4), one.tangents.resize(4), one.triangles.resize(2);
    const SurfaceLightField single = slf_on(one, [](int x, int) { return static_cast<float>(x); });
    SurfaceLightField same = slf_on(one, [](int x, int) { return static_cast<float>(x); });
    const SeamStats s1 = stitch_seams(same, one);
    EXPECT_EQ(s1.seam_edges, 0u);
    EXPECT_EQ(std::memcmp(same.data(), single.data(), single.value_count() * sizeof(float)), 0);
}

}  // namespace
}  // namespace slf
