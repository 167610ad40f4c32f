// The texture-space denoiser against cases with a known answer: constant radiance under known
// noise, a step of light, a crease, a chart seam, energy and determinism.
#include "slf/denoise/denoiser.h"

#include "slf/core/parallel.h"
#include "slf/scene/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace slf {
namespace {

constexpr int kSide = 48;
constexpr float kNoise = 0.2f;  // relative standard deviation of the synthetic bake noise

// Two charts side by side in the atlas: u in [0, 0.5) and [0.5, 1), each a unit quad. `b_corner`
// and its edges place the second one in 3D.
Mesh two_quads(const Vec3f& b_corner, const Vec3f& b_u, const Vec3f& b_v) {
    Mesh a = make_quad_mesh(Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0));
    for (auto& uv : a.uvs) uv = Vec2f(0.02f + 0.46f * uv.x(), 0.02f + 0.96f * uv.y());
    Mesh b = make_quad_mesh(b_corner, b_u, b_v);
    for (auto& uv : b.uvs) uv = Vec2f(0.52f + 0.46f * uv.x(), 0.02f + 0.96f * uv.y());
    a.append(b);
    return a;
}

// An SLF over `atlas` of radiance truth(p) in every direction (grey, 4 directions), times
// (1 + kNoise * N(0, 1)) drawn per texel and direction.
template <class Truth>
SurfaceLightField noisy_slf(const AtlasSampling& atlas, Truth truth, std::uint32_t seed, float noise = kNoise) {
    SurfaceLightField slf(atlas.width, atlas.height, DirectionSet::parabolic(2));
    std::mt19937 rng(seed);
    std::normal_distribution<float> n(0, 1);
    for (std::size_t t = 0; t < atlas.texel_count(); ++t) {
        slf.set_valid(t, atlas.valid[t] != 0);
        if (!atlas.valid[t]) continue;
        const float v = truth(atlas.texels[t].position);
        for (std::size_t d = 0; d < slf.direction_count(); ++d) slf.set_radiance(t, d, Vec3f::Constant(v * (1 + noise * n(rng))));
    }
    return slf;
}

double rms_error(const SurfaceLightField& s, const AtlasSampling& atlas, const std::function<float(const Vec3f&)>& truth,
                 const std::function<bool(const Vec3f&)>& where = nullptr) {
    double se = 0, sum = 0;
    std::size_t n = 0;
    for (std::size_t t = 0; t < s.texel_count(); ++t) {
        if (!s.valid(t) || (where && !where(atlas.texels[t].position))) continue;
        const double r = truth(atlas.texels[t].position);
        for (std::size_t d = 0; d < s.direction_count(); ++d) se += std::pow(s.radiance(t, d).x() - r, 2), sum += r, ++n;
    }
    return std::sqrt(se / double(n)) / (sum / double(n));
}

TEST(Denoiser, RemovesMostOfTheNoiseAndKeepsEveryDirectionsMean) {
    const Mesh mesh = two_quads(Vec3f(2, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0));
    const AtlasSampling atlas = sample_atlas(mesh, kSide, kSide);
    auto truth = [](const Vec3f&) { return 1.0f; };
    const SurfaceLightField in = noisy_slf(atlas, truth, 1);
    DenoiseStats st;
    const SurfaceLightField out = denoise(in, denoise_guides(atlas), {}, &st);
    const double before = rms_error(in, atlas, truth), after = rms_error(out, atlas, truth);
    EXPECT_NEAR(before, kNoise, 0.01);
    // About 20 neighbours within 2.5 spacings: the noise falls by sqrt(20) ~ 4.5x at best.
    EXPECT_LT(after, 0.35 * before) << before << " -> " << after;
    // The estimate of the view-mean's noise: kNoise / sqrt(4 directions).
    EXPECT_NEAR(st.relative_noise, kNoise / 2, 0.2 * kNoise / 2);
    EXPECT_GT(st.mean_neighbours, 12);
    for (std::size_t d = 0; d < in.direction_count(); ++d) {
        double a = 0, b = 0;
        for (std::size_t t = 0; t < in.texel_count(); ++t)
            if (in.valid(t)) a += in.radiance(t, d).y(), b += out.radiance(t, d).y();
        EXPECT_NEAR(b / a, 1.0, 1e-5) << "direction " << d;
    }
}

TEST(Denoiser, KeepsAStepOfLightSharp) {
    const Mesh mesh = two_quads(Vec3f(2, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0));
    const AtlasSampling atlas = sample_atlas(mesh, kSide, kSide);
    // A shadow edge across the first quad at y = 0.5: 1 above, 0.25 below; light noise.
    auto truth = [](const Vec3f& p) { return p.y() > 0.5f ? 1.0f : 0.25f; };
    const SurfaceLightField in = noisy_slf(atlas, truth, 2, 0.05f);
    const SurfaceLightField out = denoise(in, denoise_guides(atlas));
    // Texels 1.5 to 4 spacings (0.03 - 0.08 m) from the edge: a blur of the step would put them
    // tens of per cent off.
    auto near_edge = [](const Vec3f& p) { return std::abs(p.y() - 0.5f) > 0.03f && std::abs(p.y() - 0.5f) < 0.08f && p.x() < 1; };
    EXPECT_LT(rms_error(out, atlas, truth, near_edge), 0.05);
    EXPECT_LT(rms_error(out, atlas, truth, near_edge), rms_error(in, atlas, truth, near_edge));
}

TEST(Denoiser, DoesNotMixAcrossACrease) {
    // A floor (z = 0) and a wall (x = 1) meeting at a right angle, lit differently.
    const Mesh mesh = two_quads(Vec3f(1, 0, 0), Vec3f(0, 0, 1), Vec3f(0, 1, 0));
    const AtlasSampling atlas = sample_atlas(mesh, kSide, kSide);
    auto truth = [](const Vec3f& p) { return p.z() > 1e-3f ? 0.3f : 1.0f; };
    const SurfaceLightField in = noisy_slf(atlas, truth, 3);
    const SurfaceLightField out = denoise(in, denoise_guides(atlas));
    auto by_crease = [](const Vec3f& p) { return p.x() > 0.9f; };
    // Without the normal weight the wall's texels by the crease would take in the floor's light.
    EXPECT_LT(rms_error(out, atlas, truth, by_crease), 0.5 * rms_error(in, atlas, truth, by_crease));
    EXPECT_LT(rms_error(out, atlas, truth, by_crease), 0.12);
}

TEST(Denoiser, AnAlbedoGuideKeepsACheckersSquaresApart) {
    // The demo room's checker floor in small: squares of 0.2 m (about 4.4 texels, as its 64^2
    // atlas holds 0.4 m squares in 5), albedo 0.03 and 0.6 (sRGB 48 and 205), under a light of 1
    // plus a 0.04 view-independent gloss; relative noise 0.1 per direction (0.05 on the view mean).
    const Mesh mesh = two_quads(Vec3f(2, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0));
    const AtlasSampling atlas = sample_atlas(mesh, kSide, kSide);
    constexpr float kDark = 0.03f, kBright = 0.6f, kGloss = 0.04f, kLightNoise = 0.1f;
    auto albedo = [](const Vec3f& p) {
        const int i = static_cast<int>(std::floor(p.x() / 0.2f)) + static_cast<int>(std::floor(p.y() / 0.2f));
        return i % 2 ? kBright : kDark;
    };
    auto truth = [&](const Vec3f& p) { return albedo(p) + kGloss; };
    const SurfaceLightField in = noisy_slf(atlas, truth, 6, kLightNoise);
    DenoiseGuides guides = denoise_guides(atlas);
    DenoiseStats plain_stats, guided_stats;
    const SurfaceLightField plain = denoise(in, guides, {}, &plain_stats);
    for (std::size_t t = 0; t < atlas.texel_count(); ++t)
        guides.albedo.push_back(atlas.valid[t] ? albedo(atlas.texels[t].position) : 1.0f);
    const SurfaceLightField guided = denoise(in, guides, {}, &guided_stats);
    auto dark = [&](const Vec3f& p) { return p.x() < 1 && albedo(p) == kDark; };
    const double before = rms_error(in, atlas, truth, dark);
    const double without = rms_error(plain, atlas, truth, dark), with = rms_error(guided, atlas, truth, dark);
    EXPECT_NEAR(before, kLightNoise, 0.02);
    // Unguided, the squares' edges pass for noise (the estimate several times the true 0.05) and
    // the dark squares take in their bright neighbours' light: far more than their noise off.
    EXPECT_GT(plain_stats.relative_noise, 3 * kLightNoise / 2);
    EXPECT_GT(without, 5 * before) << without;
    // Guided: the noise estimated as it is (within 30 %) and the dark squares denoised, not blurred.
    EXPECT_NEAR(guided_stats.relative_noise, kLightNoise / 2, 0.3 * kLightNoise / 2);
    EXPECT_LT(with, 0.4 * before) << before << " -> " << with;
}

TEST(Denoiser, TexelsOnBothSidesOfAChartSeamAgree) {
    // The second chart continues the first in 3D (x in [1, 2]): a seam at x = 1, far apart in the atlas.
    const Mesh mesh = two_quads(Vec3f(1, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0));
    const AtlasSampling atlas = sample_atlas(mesh, kSide, kSide);
    auto truth = [](const Vec3f& p) { return 0.5f + 0.5f * p.x(); };  // a gradient across the seam
    const SurfaceLightField in = noisy_slf(atlas, truth, 4);
    const SurfaceLightField out = denoise(in, denoise_guides(atlas));
    auto at_seam = [](const Vec3f& p) { return std::abs(p.x() - 1) < 0.04f; };
    // Texels at the seam have neighbours from both charts: filtered as well as the interior.
    const double interior = rms_error(out, atlas, truth, [](const Vec3f& p) { return std::abs(p.x() - 0.5f) < 0.1f; });
    EXPECT_LT(rms_error(out, atlas, truth, at_seam), 1.5 * interior);
    EXPECT_LT(rms_error(out, atlas, truth, at_seam), 0.35 * rms_error(in, atlas, truth, at_seam));
}

TEST(Denoiser, ResultsDoNotDependOnTheThreadCount) {
    const Mesh mesh = two_quads(Vec3f(2, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0));
    const AtlasSampling atlas = sample_atlas(mesh, kSide, kSide);
    const SurfaceLightField in = noisy_slf(
        atlas, [](const Vec3f& p) { return 1 + p.x(); }, 5);
    SurfaceLightField one;
    {
        ThreadLimit limit(1);
        one = denoise(in, denoise_guides(atlas));
    }
    const SurfaceLightField all = denoise(in, denoise_guides(atlas));
    for (std::size_t i = 0; i < in.value_count(); ++i) ASSERT_EQ(one.data()[i], all.data()[i]) << i;
}

}  // namespace
}  // namespace slf
