#include "slf/core/error.h"
#include "slf/directions/frame.h"
#include "slf/material/analytic.h"
#include "slf/material/synthetic.h"

#include "test_util.h"

#include <cmath>

using namespace slf;

namespace {
constexpr int kSize = 8;  // spatial texels per side: small, fast

SyntheticBtfOptions small_options() {
    SyntheticBtfOptions o;
    o.size = kSize;
    return o;
}

std::size_t nearest(const DirectionSet& set, float theta_deg, float phi_deg) {
    const Vec3f w = direction_from_angles(radians(theta_deg), radians(phi_deg));
    std::size_t best = 0;
    for (std::size_t i = 0; i < set.size(); ++i)
        if (set.direction(i).dot(w) > set.direction(best).dot(w)) best = i;
    return best;
}

// Pearson correlation of the red channel of two spatial slices.
double slice_correlation(const Btf& b, std::size_t l0, std::size_t v0, std::size_t l1, std::size_t v1) {
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    const double n = static_cast<double>(b.texel_count());
    for (std::size_t s = 0; s < b.texel_count(); ++s) {
        double x = b.value(s, l0, v0).x(), y = b.value(s, l1, v1).x();
        sa += x, sb += y, saa += x * x, sbb += y * y, sab += x * y;
    }
    const double cov = sab / n - sa * sb / (n * n);
    const double va = saa / n - sa * sa / (n * n), vb = sbb / n - sb * sb / (n * n);
    return cov / std::sqrt(std::max(1e-30, va * vb));
}
}  // namespace

TEST(Synthetic, PresetsAreFiniteAndPlausible) {
    for (const std::string& preset : synthetic_presets()) {
        Btf btf = make_synthetic_btf(preset, small_options());
        EXPECT_EQ(btf.width(), kSize);
        EXPECT_EQ(btf.name(), preset);
        EXPECT_NO_THROW(check_btf_values(btf, preset));
        BtfStats st = compute_btf_stats(btf);
        // Passive materials: directional albedo below 1, and not black.
        EXPECT_GT(st.mean_albedo.x(), 0.05f) << preset;
        EXPECT_LT(st.mean_albedo.maxCoeff(), 1.0f) << preset;
    }
}

TEST(Synthetic, LeatherIsLightColouredLikeThePapersCushion) {
    BtfStats st = compute_btf_stats(make_synthetic_btf("leather-light", small_options()));
    EXPECT_GT(st.mean_albedo.x(), 0.4f);
    EXPECT_GT(st.mean_albedo.x(), st.mean_albedo.z());  // warm beige
}

TEST(Synthetic, SelfShadowingDarkensGrazingLight) {
    // Fabric threads cast shadows: under grazing light some texels are fully dark, while the
    // flat analytic material is lit everywhere.
    Btf fabric = make_synthetic_btf("fabric", small_options());
    const std::size_t grazing = nearest(fabric.lights(), 75, 0), top = nearest(fabric.views(), 0, 0);
    std::size_t dark = 0;
    for (std::size_t s = 0; s < fabric.texel_count(); ++s) dark += fabric.value(s, grazing, top).x() < 1e-6f;
    EXPECT_GT(dark, 0u);
    Btf flat = make_synthetic_btf("ggx:0.5", small_options());
    EXPECT_GT(flat.value(0, grazing, top).x(), 0.0f);
}

TEST(Synthetic, ParallaxShiftsTheSlicesWithTheView) {
    // Same light, view from the top vs. from 60 degrees: the visible micro-surface points move,
    // so the spatial pattern decorrelates more than between two nearby top views.
    Btf leather = make_synthetic_btf("leather-light", small_options());
    const std::size_t l = nearest(leather.lights(), 0, 0);
    const std::size_t v0 = nearest(leather.views(), 0, 0), v15 = nearest(leather.views(), 15, 0), v60 = nearest(leather.views(), 60, 0);
    const double near_corr = slice_correlation(leather, l, v0, l, v15);
    const double far_corr = slice_correlation(leather, l, v0, l, v60);
    EXPECT_LT(far_corr, near_corr);
    EXPECT_LT(far_corr, 0.95);
}

TEST(Synthetic, BrushedMetalIsAnisotropic) {
    // Grooves along u tilt the micro-normals about the u axis. With the light in the u plane
    // that spreads the highlight in azimuth, so a view 18 degrees of azimuth off the mirror
    // direction still catches it; with the light in the v plane the spread stays in the plane
    // of incidence and the same azimuthal offset catches much less.
    Btf metal = make_synthetic_btf("brushed-metal", small_options());
    const std::size_t lu = nearest(metal.lights(), 60, 0), vu = nearest(metal.views(), 60, 198);
    const std::size_t lv = nearest(metal.lights(), 60, 90), vv = nearest(metal.views(), 60, 288);
    double su = 0, sv = 0;
    for (std::size_t s = 0; s < metal.texel_count(); ++s) su += metal.value(s, lu, vu).x(), sv += metal.value(s, lv, vv).x();
    EXPECT_GT(su, 1.2 * sv);
    // The flat analytic GGX is isotropic.
    Btf flat = make_synthetic_btf("ggx:0.25", small_options());
    EXPECT_NEAR(flat.value(0, lu, vu).x(), flat.value(0, lv, vv).x(), 1e-3f * flat.value(0, lu, vu).x());
}

TEST(Synthetic, DeterministicAndSeeded) {
    Btf a = make_synthetic_btf("leather-light", small_options());
    Btf b = make_synthetic_btf("leather-light", small_options());
    for (std::size_t i = 0; i < a.value_count(); ++i) ASSERT_EQ(a.data()[i], b.data()[i]);
    SyntheticBtfOptions other = small_options();
    other.seed = 2;
    Btf c = make_synthetic_btf("leather-light", other);
    bool differs = false;
    for (std::size_t i = 0; i < a.value_count() && !differs; ++i) differs = a.data()[i] != c.data()[i];
    EXPECT_TRUE(differs);
}

TEST(Synthetic, AnalyticSpellingsAndBadNames) {
    Btf l = make_synthetic_btf("lambert:0.2,0.4,0.6", small_options());
    EXPECT_NEAR(compute_btf_stats(l).mean_albedo.y(), 0.4f, 1e-5f);
    EXPECT_NO_THROW(make_synthetic_btf("ggx:0.3:0.5", small_options()));
    for (const char* bad : {"velvet", "lambert:", "lambert:1,2", "ggx:0", "ggx:abc", "lambert:-1"}) {
        try {
            make_synthetic_btf(bad, small_options(), "PRESET");
            FAIL() << bad;
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("PRESET"), std::string::npos);
        }
    }
}
