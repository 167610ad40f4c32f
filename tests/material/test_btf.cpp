#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/directions/frame.h"
#include "slf/material/analytic.h"
#include "slf/material/btf.h"
#include "slf/material/btf_io.h"
#include "slf/slf/exr_io.h"

#include "test_util.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

using namespace slf;

namespace {
constexpr float kHalfRelTolerance = 1e-3f;  // HALF keeps 11 significant bits
constexpr float kExactTolerance = 1e-6f;
constexpr double kEnergyTolerance = 1e-5;

Btf small_varied_btf() {
    Btf btf(3, 2, DirectionSet::ubo81(), DirectionSet::parabolic(2));
    for (std::size_t s = 0; s < btf.texel_count(); ++s)
        for (std::size_t v = 0; v < btf.view_count(); ++v)
            for (std::size_t l = 0; l < btf.light_count(); ++l)
                btf.set_value(s, l, v, Vec3f(0.01f * s + 0.001f * l, 0.02f * v + 0.5f, 0.3f + 0.0001f * l * v));
    btf.set_name("varied");
    return btf;
}
}  // namespace

TEST(Btf, LayoutAndTexelLookup) {
    Btf btf(4, 2, DirectionSet::ubo81(), DirectionSet::hemicube(2));
    EXPECT_EQ(btf.value_count(), 4u * 2 * 81 * 12 * 3);
    btf.set_value(5, 7, 3, Vec3f(1, 2, 3));
    EXPECT_EQ(btf.data()[((5 * 12 + 3) * 81 + 7) * 3 + 1], 2.0f);
    EXPECT_EQ(btf.texel_at(0.0f, 0.0f), 0u);
    EXPECT_EQ(btf.texel_at(0.99f, 0.99f), 7u);
    EXPECT_EQ(btf.texel_at(1.3f, -0.2f), 1u * 4 + 1);  // wraps: u 0.3 -> x 1, v 0.8 -> y 1
}

// Bilinear spatial reconstruction: texel centres at (i + 0.5) / W, wrapped like GL_REPEAT.
TEST(Btf, BilinearTexelsWeighTheFourNeighboursAndWrap) {
    Btf btf(4, 2, DirectionSet::ubo81(), DirectionSet::hemicube(2));
    // On a texel centre: that texel alone.
    auto at_centre = btf.bilinear_texels(2.5f / 4, 0.5f / 2);
    EXPECT_EQ(at_centre[0].texel, 2u);
    EXPECT_FLOAT_EQ(at_centre[0].weight, 1.0f);
    for (int k = 1; k < 4; ++k) EXPECT_EQ(at_centre[static_cast<std::size_t>(k)].weight, 0.0f);
    // u = 0.05 lies 0.3 texels left of texel 0's centre: 0.3 of texel 3 (wrapped), 0.7 of texel 0;
    // v = 0.5 is halfway between the two rows' centres.
    auto taps = btf.bilinear_texels(0.05f, 0.5f);
    float sum = 0;
    for (const auto& t : taps) sum += t.weight;
    EXPECT_NEAR(sum, 1.0f, 1e-6f);
    EXPECT_EQ(taps[0].texel, 3u);  // (x 3, y 0)
    EXPECT_NEAR(taps[0].weight, 0.3f * 0.5f, 1e-5f);
    EXPECT_EQ(taps[1].texel, 0u);  // (x 0, y 0)
    EXPECT_NEAR(taps[1].weight, 0.7f * 0.5f, 1e-5f);
    EXPECT_EQ(taps[2].texel, 7u);  // (x 3, y 1)
    EXPECT_EQ(taps[3].texel, 4u);  // (x 0, y 1)
    // The stochastic lookup draws each texel with its weight: over a grid of (xi_u, xi_v) the
    // frequencies equal the weights up to the grid's resolution.
    constexpr int kGrid = 200;
    std::vector<int> hits(btf.texel_count(), 0);
    for (int i = 0; i < kGrid; ++i)
        for (int j = 0; j < kGrid; ++j) ++hits[btf.texel_at_stochastic(0.05f, 0.5f, (i + 0.5f) / kGrid, (j + 0.5f) / kGrid)];
    for (const auto& t : taps) EXPECT_NEAR(hits[t.texel] / double(kGrid * kGrid), t.weight, 1.0 / kGrid) << t.texel;
}

// make_lambert_btf stores exactly rho / pi cos theta_i (no renormalisation); the cosine
// quadrature weights integrate it to rho. parabolic:8 loses 0.1 %: its rim-fill texels sit on the
// horizon, where f* is zero, though part of their cell lies inside the disk.
TEST(Btf, LambertIntegratesToAlbedoOnItsLightSet) {
    constexpr double kParabolicRimTolerance = 2e-3;  // relative
    for (const char* spec : {"ubo81", "hemicube", "uniform:200", "parabolic:8"}) {
        DirectionSet lights = DirectionSet::parse(spec);
        Btf btf = make_lambert_btf(Vec3f(0.2f, 0.5f, 0.8f), lights, DirectionSet::ubo81());
        for (std::size_t l = 0; l < lights.size(); ++l)
            ASSERT_NEAR(btf.value(0, l, 3).y(), 0.5 / kPiD * std::max(0.0f, lights.direction(l).z()), 1e-7) << spec;
        BtfStats st = compute_btf_stats(btf);
        const double tol = std::string(spec) == "parabolic:8" ? kParabolicRimTolerance : kEnergyTolerance / 0.2;
        EXPECT_NEAR(st.mean_albedo.x(), 0.2, tol * 0.2) << spec;
        EXPECT_NEAR(st.mean_albedo.z(), 0.8, tol * 0.8) << spec;
    }
}

// Light interpolation of apparent BRDFs keeps the cosine (Resampler::Weighting::Cosine): a
// Lambert BTF on ubo81 is exactly rho / pi cos theta at every direction, including between the
// last ring (75 degrees) and the horizon, where f* must fall to zero, and across the rings.
TEST(Btf, LambertOnUbo81InterpolatesExactlyToTheHorizon) {
    const float rho = 0.6f;
    Btf btf = make_lambert_btf(Vec3f::Constant(rho), DirectionSet::ubo81(), DirectionSet::ubo81());
    for (float theta_deg : {0.0f, 7.0f, 22.0f, 50.0f, 70.0f, 75.0f, 80.0f, 85.0f, 89.0f, 90.0f})
        for (float phi_deg : {0.0f, 11.0f, 100.0f, 251.0f}) {
            const Vec3f wi = direction_from_angles(radians(theta_deg), radians(phi_deg));
            const float want = rho / kPi * std::max(0.0f, wi.z());
            EXPECT_NEAR(btf.interpolate(0, wi, Vec3f::UnitZ()).x(), want, 1e-5f) << theta_deg << " deg";
        }
    // The same through resampling onto a dense set.
    Btf dense = btf.resampled(DirectionSet::hemicube(), DirectionSet::ubo81());
    for (std::size_t l = 0; l < dense.light_count(); ++l)
        ASSERT_NEAR(dense.value(0, l, 0).x(), rho / kPi * dense.lights().direction(l).z(), 1e-5f);
}

TEST(Btf, GgxIsReciprocal) {
    DirectionSet set = DirectionSet::ubo81();
    Btf btf = make_ggx_btf(Vec3f::Constant(0.3f), 0.3f, set, set);
    for (std::size_t l = 0; l < set.size(); l += 7)
        for (std::size_t v = 0; v < set.size(); v += 5) {
            const float fr_lv = btf.value(0, l, v).x() / std::max(1e-6f, set.direction(l).z());
            const float fr_vl = btf.value(0, v, l).x() / std::max(1e-6f, set.direction(v).z());
            EXPECT_NEAR(fr_lv, fr_vl, 1e-4f * std::max(1.0f, fr_lv));
        }
    // Energy: a rough GGX layer with white diffuse reflects at most everything.
    EXPECT_LT(compute_btf_stats(btf).mean_albedo.x(), 1.0f);
}

TEST(Btf, InterpolationAndResamplingAreExactOnMeasuredDirections) {
    Btf btf = small_varied_btf();
    const Vec3f got = btf.interpolate(4, btf.lights().direction(17), btf.views().direction(2));
    EXPECT_NEAR((got - btf.value(4, 17, 2)).norm(), 0.0f, kExactTolerance);
    Btf same = btf.resampled(btf.lights(), btf.views());
    for (std::size_t i = 0; i < btf.value_count(); ++i) ASSERT_NEAR(same.data()[i], btf.data()[i], kExactTolerance);
    // Between measured directions the value lies within the neighbours' range.
    Btf half = btf.resampled(DirectionSet::hemicube(4), DirectionSet::parabolic(2));
    BtfStats a = compute_btf_stats(btf), b = compute_btf_stats(half);
    EXPECT_GE(b.min.x(), a.min.x() - kExactTolerance);
    EXPECT_LE(b.max.x(), a.max.x() + kExactTolerance);
}

TEST(BtfIo, RoundTripFloatAndHalf) {
    auto dir = test::scratch_dir();
    Btf btf = small_varied_btf();
    write_btf_exr(dir / "f.btf.exr", btf, {ExrPixelType::Float, ExrCompression::Zip});
    Btf back = read_btf_exr(dir / "f.btf.exr");
    ASSERT_EQ(back.width(), 3);
    ASSERT_EQ(back.height(), 2);
    EXPECT_EQ(back.lights(), btf.lights());
    EXPECT_EQ(back.views(), btf.views());
    EXPECT_EQ(back.name(), "varied");
    for (std::size_t i = 0; i < btf.value_count(); ++i) ASSERT_EQ(back.data()[i], btf.data()[i]);
    write_btf_exr(dir / "h.btf.exr", btf);
    Btf half = read_btf_exr(dir / "h.btf.exr");
    for (std::size_t i = 0; i < btf.value_count(); ++i)
        ASSERT_NEAR(half.data()[i], btf.data()[i], kHalfRelTolerance * std::abs(btf.data()[i]) + 1e-7f);
    BtfFileInfo info = read_btf_info(dir / "h.btf.exr");
    EXPECT_EQ(info.pixel_type, ExrPixelType::Half);
    EXPECT_EQ(info.lights.name(), "ubo81");
    EXPECT_EQ(info.views.name(), "parabolic:2");
    EXPECT_TRUE(test::temporaries(dir).empty());
}

TEST(BtfIo, ExplicitDirectionSetsRoundTrip) {
    auto dir = test::scratch_dir();
    std::vector<Vec3f> dirs = {Vec3f(0, 0, 1), Vec3f(0.5f, 0, 0.866f).normalized(), Vec3f(0, 0.6f, 0.8f)};
    Btf btf(2, 2, DirectionSet::from_directions(dirs), DirectionSet::from_directions(dirs));
    btf.set_value(3, 2, 1, Vec3f(0.25f, 0.5f, 1));
    write_btf_exr(dir / "e.btf.exr", btf);
    Btf back = read_btf_exr(dir / "e.btf.exr");
    EXPECT_EQ(back.lights().kind(), DirectionSetKind::Explicit);
    EXPECT_EQ(back.value(3, 2, 1), Vec3f(0.25f, 0.5f, 1));
}

TEST(BtfIo, BadFilesGiveClearErrors) {
    auto dir = test::scratch_dir();
    try {
        read_btf_exr(dir / "missing.btf.exr");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos);
    }
    // An SLF is not a BTF.
    SurfaceLightField slf(4, 4, DirectionSet::parabolic(2));
    write_slf_exr(dir / "slf.exr", slf);
    try {
        read_btf_exr(dir / "slf.exr");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("btf:format"), std::string::npos) << e.what();
    }
    // Not an EXR at all.
    write_file_atomic(dir / "junk.btf.exr", "not an exr");
    EXPECT_THROW(read_btf_exr(dir / "junk.btf.exr"), Error);
    // Too large for HALF.
    Btf big(1, 1, DirectionSet::ubo81(), DirectionSet::ubo81());
    big.set_value(0, 0, 0, Vec3f(1e6f, 0, 0));
    EXPECT_THROW(write_btf_exr(dir / "big.btf.exr", big), Error);
    // Negative values are refused on read (apparent BRDFs are >= 0).
    big.set_value(0, 0, 0, Vec3f(-1, 0, 0));
    write_btf_exr(dir / "neg.btf.exr", big, {ExrPixelType::Float, ExrCompression::Zip});
    try {
        read_btf_exr(dir / "neg.btf.exr");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("non-negative"), std::string::npos) << e.what();
    }
}

// OpenEXR 3.1 reads a floatvector attribute as size / 4 floats, so a declared size that is not a
// multiple of 4 leaves its last bytes to be read as the next attribute's name, type and size --
// which a header scan skipping the whole declared size never sees (a 499-byte file can cost 10 s
// and 1.9 GB). The scan refuses it first.
TEST(BtfIo, AFloatVectorOfAPartialFloatIsRefusedBeforeOpenExrReadsIt) {
    auto dir = test::scratch_dir();
    std::vector<Vec3f> dirs = {Vec3f(0, 0, 1), Vec3f(0, 0.6f, 0.8f)};
    write_btf_exr(dir / "e.btf.exr", Btf(2, 2, DirectionSet::from_directions(dirs), DirectionSet::ubo81()));
    std::ifstream in(dir / "e.btf.exr", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const std::string key = std::string("btf:lightDirections") + '\0' + "floatvector" + '\0';
    const std::size_t at = bytes.find(key);
    ASSERT_NE(at, std::string::npos);
    std::int32_t size;
    std::memcpy(&size, bytes.data() + at + key.size(), 4);
    ASSERT_EQ(size, 24);  // two directions, three floats each
    size -= 1;
    std::memcpy(bytes.data() + at + key.size(), &size, 4);
    write_file_atomic(dir / "partial.btf.exr", bytes);
    try {
        read_btf_exr(dir / "partial.btf.exr");
        FAIL();
    } catch (const Error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("attribute 'btf:lightDirections' (floatvector) is as long as it declares (23 bytes)"), std::string::npos)
            << what;
        EXPECT_NE(what.find("5 floats and 3 bytes more"), std::string::npos) << what;
    }
}
