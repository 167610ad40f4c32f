// Adaptive sampling of the outgoing bake (BakeOptions::target_error): unbiased, deterministic,
// its samples where the noise is, its error estimate honest, its deadline kept.
#include "slf/bake/bake.h"
#include "slf/core/colour.h"
#include "slf/core/parallel.h"
#include "slf/scene/builtin.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace slf {
namespace {

BakeOptions small_bake(int spp, std::uint64_t seed) {
    BakeOptions o;
    o.width = o.height = 24;
    o.directions = DirectionSet::parabolic(4);
    o.spp = spp;
    o.seed = seed;
    return o;
}

double luminance_at(const SurfaceLightField& slf, std::size_t t, std::size_t d) { return luminance(slf.radiance(t, d)); }

// Mean luminance over the valid texels and directions.
double mean_of(const SurfaceLightField& slf) {
    double s = 0;
    std::size_t n = 0;
    for (std::size_t t = 0; t < slf.texel_count(); ++t) {
        if (!slf.valid(t)) continue;
        for (std::size_t d = 0; d < slf.direction_count(); ++d) s += luminance_at(slf, t, d), ++n;
    }
    return s / static_cast<double>(n);
}

// Per texel: the relative RMS difference over the directions against a reference.
std::vector<double> texel_errors(const SurfaceLightField& a, const SurfaceLightField& ref) {
    std::vector<double> e(ref.texel_count(), 0.0);
    for (std::size_t t = 0; t < ref.texel_count(); ++t) {
        if (!ref.valid(t)) continue;
        double se = 0, sum = 0;
        for (std::size_t d = 0; d < ref.direction_count(); ++d) {
            const double r = luminance_at(ref, t, d), x = luminance_at(a, t, d) - r;
            se += x * x, sum += r;
        }
        const double mean = sum / static_cast<double>(ref.direction_count());
        e[t] = mean > 0 ? std::sqrt(se / static_cast<double>(ref.direction_count())) / mean : 0.0;
    }
    return e;
}

// The cushion-box's object in glossy plastic: its noise varies across the atlas (the lamp's
// highlight, the shadowed underside).
struct Fixture {
    Scene scene = make_cushion_box();
    SurfaceMaterial plastic = parse_material_spec("plastic:0.6:0.2", scene.object.material, "test");
};

TEST(Adaptive, TheMeanAgreesWithAFixedSampleBake) {
    // Stopping on a texel's own running error biased this scene's mean low by about 2 %
    // (texels that have not met their rare bright paths look converged); the choice from the
    // neighbours keeps the mean. A mean over ~400 texels x 16 directions of estimates with a
    // few per cent of noise each scatters by well under 0.5 %; 1 % leaves room for the
    // reference's own noise (1024 spp).
    Fixture f;
    BakeOptions o = small_bake(1024, 5);
    const SurfaceLightField ref = bake_outgoing(f.scene, f.plastic, o);
    o = small_bake(4, 6);
    o.target_error = 0.03f;
    o.max_spp = 64;
    BakeStats stats;
    const SurfaceLightField adaptive = bake_outgoing(f.scene, f.plastic, o, &stats);
    ASSERT_GE(ref.valid_count(), 300u);
    EXPECT_NEAR(mean_of(adaptive) / mean_of(ref), 1.0, 0.01);
    EXPECT_GT(stats.mean_spp, 4.0);
    EXPECT_LE(stats.mean_spp, 64.0);
    EXPECT_FALSE(stats.deadline_reached);
}

TEST(Adaptive, SpendsItsSamplesWhereTheNoiseIsAndEstimatesItsError) {
    Fixture f;
    BakeOptions o = small_bake(1024, 7);
    const SurfaceLightField ref = bake_outgoing(f.scene, f.plastic, o);
    o = small_bake(4, 8);
    o.target_error = 0.1f;
    o.max_spp = 128;
    BakeStats stats;
    const SurfaceLightField adaptive = bake_outgoing(f.scene, f.plastic, o, &stats);
    ASSERT_EQ(stats.relative_error.size(), adaptive.texel_count());
    ASSERT_EQ(stats.variance.size(), adaptive.texel_count());
    ASSERT_EQ(stats.spp.size(), adaptive.texel_count());
    // Not every texel at the minimum nor at the cap: the test can tell.
    ASSERT_GT(stats.mean_spp, 8.0);
    ASSERT_LT(stats.texels_at_max, adaptive.valid_count() / 2);
    // The texels given more samples are those a fixed bake leaves noisier: the mean error (at
    // the same mean samples) of the texels above the median sample count is larger than that of
    // those below it.
    const SurfaceLightField fixed = bake_outgoing(f.scene, f.plastic, small_bake(static_cast<int>(std::lround(stats.mean_spp)), 8));
    const std::vector<double> e_fixed = texel_errors(fixed, ref), e_adaptive = texel_errors(adaptive, ref);
    std::vector<float> spp;
    for (std::size_t t = 0; t < ref.texel_count(); ++t)
        if (ref.valid(t)) spp.push_back(stats.spp[t]);
    std::nth_element(spp.begin(), spp.begin() + static_cast<std::ptrdiff_t>(spp.size() / 2), spp.end());
    const float median = spp[spp.size() / 2];
    double above = 0, below = 0;
    std::size_t n_above = 0, n_below = 0;
    for (std::size_t t = 0; t < ref.texel_count(); ++t) {
        if (!ref.valid(t) || !(e_fixed[t] < 1)) continue;  // values the bake cannot reach (below a facet)
        if (stats.spp[t] > median) above += e_fixed[t], ++n_above;
        if (stats.spp[t] < median) below += e_fixed[t], ++n_below;
    }
    ASSERT_GT(n_above, 20u);
    ASSERT_GT(n_below, 20u);
    EXPECT_GT(above / double(n_above), below / double(n_below));
    // The estimate is of the same quantity as the measured error, over the texels lit well enough
    // for a relative error to mean something (a quarter of the object's mean and more): their
    // root mean squares agree within a factor of 1.5 (the measured one holds the reference's
    // noise; the estimate sees only 4 or more batches).
    const double object_mean = mean_of(ref);
    double measured = 0, estimated = 0;
    std::size_t n = 0;
    for (std::size_t t = 0; t < ref.texel_count(); ++t) {
        if (!ref.valid(t) || !(e_adaptive[t] < 1)) continue;
        double m = 0;
        for (std::size_t d = 0; d < ref.direction_count(); ++d) m += luminance_at(ref, t, d);
        if (m / double(ref.direction_count()) < 0.25 * object_mean) continue;
        measured += e_adaptive[t] * e_adaptive[t], estimated += double(stats.relative_error[t]) * stats.relative_error[t], ++n;
    }
    ASSERT_GT(n, 200u);
    measured = std::sqrt(measured / double(n)), estimated = std::sqrt(estimated / double(n));
    EXPECT_GT(estimated, measured / 1.5) << measured;
    EXPECT_LT(estimated, measured * 1.5) << measured;
    // The variance guide is positive where the bake is noisy.
    std::size_t positive = 0;
    for (std::size_t t = 0; t < adaptive.texel_count(); ++t) positive += adaptive.valid(t) && stats.variance[t] > 0;
    EXPECT_GT(positive, adaptive.valid_count() * 9 / 10);
}

TEST(Adaptive, DoesNotDependOnTheThreadCount) {
    Fixture f;
    BakeOptions o = small_bake(4, 9);
    o.width = o.height = 16;
    o.target_error = 0.03f;
    SurfaceLightField one, two;
    {
        ThreadLimit limit(1);
        one = bake_outgoing(f.scene, f.plastic, o);
    }
    {
        ThreadLimit limit(2);
        two = bake_outgoing(f.scene, f.plastic, o);
    }
    ASSERT_EQ(one.value_count(), two.value_count());
    EXPECT_EQ(std::memcmp(one.data(), two.data(), one.value_count() * sizeof(float)), 0);
}

TEST(Adaptive, APassedDeadlineLeavesEveryTexelAtItsMinimum) {
    Fixture f;
    BakeOptions o = small_bake(4, 10);
    o.width = o.height = 16;
    o.target_error = 0.001f;  // unreachable: every texel would take the cap
    o.deadline = std::chrono::steady_clock::now() - std::chrono::seconds(1);
    BakeStats stats;
    const SurfaceLightField lo = bake_outgoing(f.scene, f.plastic, o, &stats);
    EXPECT_TRUE(stats.deadline_reached);
    EXPECT_DOUBLE_EQ(stats.mean_spp, 4.0);
    // The minimum is a bake of its own: the values are those of the first pass, finite.
    for (std::size_t i = 0; i < lo.value_count(); ++i) ASSERT_TRUE(std::isfinite(lo.data()[i]));
    o.deadline.reset();
    BakeStats capped;
    bake_outgoing(f.scene, f.plastic, o, &capped);
    EXPECT_FALSE(capped.deadline_reached);
    EXPECT_GT(capped.mean_spp, 0.9 * kDefaultMaxSppFactor * 4);
}

TEST(Adaptive, IsRefusedWhereItDoesNotApply) {
    Fixture f;
    BakeOptions o = small_bake(4, 11);
    o.target_error = 0.02f;
    o.shared_directions = false;
    EXPECT_THROW(bake_outgoing(f.scene, f.plastic, o), Error);
}

}  // namespace
}  // namespace slf
