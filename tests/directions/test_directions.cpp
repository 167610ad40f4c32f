#include "slf/core/error.h"
#include "slf/directions/direction_set.h"
#include "slf/directions/frame.h"
#include "slf/directions/parabolic.h"
#include "slf/directions/resample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace slf {
namespace {

// Float round-off on unit vectors and angles.
constexpr float kEps = 1e-5f;
// Solid angles: named sets are exact up to float sums (1e-4 relative).
constexpr double kSolidAngleTolerance = 1e-4;

TEST(Frame, OrthonormalAndInverse) {
    std::mt19937 rng(1);
    std::normal_distribution<float> g;
    for (int i = 0; i < 200; ++i) {
        Vec3f n(g(rng), g(rng), g(rng)), t(g(rng), g(rng), g(rng));
        Frame f = i % 2 ? Frame::from_normal(n) : Frame::from_normal_tangent(n, t);
        EXPECT_NEAR(f.t.norm(), 1, kEps);
        EXPECT_NEAR(f.b.norm(), 1, kEps);
        EXPECT_NEAR(f.t.dot(f.b), 0, kEps);
        EXPECT_NEAR(f.t.dot(f.n), 0, kEps);
        EXPECT_NEAR((f.n.cross(f.t) - f.b).norm(), 0, kEps);  // b = n x t: right-handed
        Vec3f v(g(rng), g(rng), g(rng));
        EXPECT_NEAR((f.to_world(f.to_local(v)) - v).norm(), 0, 1e-4f * v.norm());
        EXPECT_NEAR((f.to_local(f.n) - Vec3f(0, 0, 1)).norm(), 0, kEps);
    }
    // The tangent keeps its direction (projected on the tangent plane).
    Frame f = Frame::from_normal_tangent(Vec3f(0, 0, 2), Vec3f(3, 0, 1));
    EXPECT_NEAR((f.t - Vec3f(1, 0, 0)).norm(), 0, kEps);
    EXPECT_NEAR((f.b - Vec3f(0, 1, 0)).norm(), 0, kEps);
    // A degenerate tangent falls back to an arbitrary orthonormal frame.
    Frame d = Frame::from_normal_tangent(Vec3f(0, 0, 1), Vec3f(0, 0, 5));
    EXPECT_NEAR(d.t.dot(d.n), 0, kEps);
}

TEST(Angles, RoundTrip) {
    Vec3f d = direction_from_angles(radians(30), radians(300));
    EXPECT_NEAR(degrees(theta_of(d)), 30, 1e-3);
    EXPECT_NEAR(degrees(phi_of(d)), 300, 1e-3);
}

TEST(Parabolic, KnownPoints) {
    EXPECT_NEAR((parabolic::map_from_direction({0, 0, 1}) - Vec2f(0.5f, 0.5f)).norm(), 0, kEps);
    EXPECT_NEAR((parabolic::map_from_direction({1, 0, 0}) - Vec2f(1.0f, 0.5f)).norm(), 0, kEps);
    EXPECT_NEAR((parabolic::map_from_direction({0, -1, 0}) - Vec2f(0.5f, 0.0f)).norm(), 0, kEps);
    // 45 degrees from the pole: s = sin / (1 + cos) = tan(22.5 deg).
    Vec2f m = parabolic::map_from_direction(direction_from_angles(radians(45), 0));
    EXPECT_NEAR(2 * m.x() - 1, std::tan(radians(22.5f)), kEps);
}

TEST(Parabolic, InverseInsideTheDisk) {
    std::mt19937 rng(2);
    std::uniform_real_distribution<float> u(0, 1);
    for (int i = 0; i < 1000; ++i) {
        Vec2f uv(u(rng), u(rng));
        if (!parabolic::in_disk(uv)) {
            Vec3f rim = parabolic::direction_from_map(uv);
            EXPECT_NEAR(rim.z(), 0, kEps);  // outside: the rim direction
            EXPECT_NEAR(rim.norm(), 1, kEps);
            continue;
        }
        Vec3f d = parabolic::direction_from_map(uv);
        EXPECT_NEAR(d.norm(), 1, kEps);
        EXPECT_GE(d.z(), -kEps);
        EXPECT_NEAR((parabolic::map_from_direction(d) - uv).norm(), 0, 1e-5f);
    }
}

TEST(Parabolic, JacobianIntegratesToTheHemisphere) {
    const int n = 2048;
    double sum = 0;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) sum += parabolic::jacobian(parabolic::texel_centre(i, j, n));
    EXPECT_NEAR(sum / (double(n) * n), 2 * kPiD, 2e-3);  // midpoint rule, disk boundary error
}

TEST(DirectionSets, SizesUnitVectorsAndSolidAngles) {
    for (const char* spec : {"parabolic:8", "parabolic:3", "uniform:100", "hemicube", "hemicube:8", "ubo81"}) {
        SCOPED_TRACE(spec);
        DirectionSet s = DirectionSet::parse(spec);
        EXPECT_EQ(s.name(), spec);
        double total = 0;
        for (size_t i = 0; i < s.size(); ++i) {
            EXPECT_NEAR(s.direction(i).norm(), 1, kEps);
            EXPECT_GE(s.direction(i).z(), -kEps);
            // Parabolic corner texels lie wholly outside the disk: zero solid angle.
            EXPECT_GE(s.solid_angle(i), 0);
            if (s.in_domain(i)) {
                EXPECT_GT(s.solid_angle(i), 0);
            }
            total += s.solid_angle(i);
        }
        EXPECT_NEAR(total, 2 * kPiD, kSolidAngleTolerance * 2 * kPiD);
    }
    EXPECT_EQ(DirectionSet::parse("parabolic:8").size(), 64u);
    EXPECT_EQ(DirectionSet::parse("parabolic:8").domain_size(), 52u);  // centres inside the disk
    EXPECT_EQ(DirectionSet::parse("hemicube").size(), 768u);
    EXPECT_EQ(DirectionSet::parse("ubo81").size(), 81u);
    EXPECT_EQ(DirectionSet::parse("uniform:37").size(), 37u);
}

TEST(DirectionSets, ParabolicTexelOrderAndRimFill) {
    DirectionSet s = DirectionSet::parabolic(8);
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
            size_t k = size_t(j) * 8 + i;
            Vec2f c = parabolic::texel_centre(i, j, 8);
            EXPECT_EQ(s.in_domain(k), parabolic::in_disk(c));
            if (s.in_domain(k)) {
                EXPECT_NEAR((parabolic::map_from_direction(s.direction(k)) - c).norm(), 0, 1e-5f);
            } else {
                EXPECT_NEAR(s.direction(k).z(), 0, kEps);
            }
        }
}

TEST(DirectionSets, Ubo81Rings) {
    DirectionSet s = DirectionSet::ubo81();
    const int thetas[6] = {0, 15, 30, 45, 60, 75}, counts[6] = {1, 6, 12, 18, 20, 24};
    size_t k = 0;
    for (int r = 0; r < 6; ++r)
        for (int a = 0; a < counts[r]; ++a, ++k) {
            EXPECT_NEAR(degrees(theta_of(s.direction(k))), thetas[r], 1e-3);
            if (r > 0) {
                EXPECT_NEAR(degrees(phi_of(s.direction(k))), 360.0 * a / counts[r], 1e-2);
            }
        }
}

TEST(DirectionSets, QuadratureOfCosineIsPi) {
    // Integral of cos(theta) over the hemisphere = pi; tolerance per set from its cell size.
    const std::pair<const char*, double> cases[] = {{"parabolic:8", 0.02},
                                                    {"uniform:256", 0.01},
                                                    {"hemicube", 0.005},
                                                    // The dome's outer ring (67.5..90 degrees) is sampled at 75 degrees: 6% high.
                                                    {"ubo81", 0.07}};
    for (auto [spec, tol] : cases) {
        DirectionSet s = DirectionSet::parse(spec);
        double sum = 0;
        for (size_t i = 0; i < s.size(); ++i) sum += s.solid_angle(i) * s.direction(i).z();
        EXPECT_NEAR(sum, kPiD, tol * kPiD) << spec;
    }
}

TEST(DirectionSets, BadSpellingsAreErrors) {
    for (const char* bad : {"", "parabolic:0", "parabolic:x", "uniform", "uniform:-3", "hemicube:7", "ubo80", "cube"}) {
        EXPECT_THROW(DirectionSet::parse(bad, "--directions"), Error) << bad;
    }
    try {
        DirectionSet::parse("spiral:3", "--directions");
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("--directions: expected a direction set"), std::string::npos);
    }
}

TEST(DirectionSets, RecogniseNamedSetsAndExplicitVoronoiWeights) {
    for (const char* spec : {"parabolic:8", "ubo81", "hemicube", "uniform:50"}) {
        DirectionSet named = DirectionSet::parse(spec);
        EXPECT_EQ(DirectionSet::recognise(named.directions()).name(), spec);
    }
    std::vector<Vec3f> dirs = DirectionSet::ubo81().directions();
    std::swap(dirs[3], dirs[10]);
    DirectionSet e = DirectionSet::recognise(dirs);
    EXPECT_EQ(e.kind(), DirectionSetKind::Explicit);
    double total = 0;
    for (float w : e.solid_angles()) total += w;
    EXPECT_NEAR(total, 2 * kPiD, 1e-5);
    // Voronoi weights of the equal-area set stay near 2 pi / N on average (cells at the horizon
    // are cut by it, so single cells may differ by half).
    DirectionSet u = DirectionSet::from_directions(DirectionSet::uniform(64).directions());
    double deviation = 0;
    for (float w : u.solid_angles()) {
        EXPECT_GT(w, 0.4f * 2 * kPi / 64);
        deviation += std::abs(w - 2 * kPi / 64) / (2 * kPi / 64);
    }
    EXPECT_LT(deviation / 64, 0.25);
}

TEST(DirectionSets, ValidateRejectsNonUnitAndLowerHemisphere) {
    EXPECT_NO_THROW(validate_directions({{0, 0, 1}, {1, 0, 0}}, "m.json"));
    EXPECT_THROW(validate_directions({}, "m.json"), Error);
    EXPECT_THROW(validate_directions({{0, 0, 2}}, "m.json"), Error);
    EXPECT_THROW(validate_directions({{0, 0.6f, -0.8f}}, "m.json"), Error);
    EXPECT_THROW(validate_directions({{NAN, 0, 1}}, "m.json"), Error);
}

float smooth(const Vec3f& d) { return 1.0f + 0.5f * d.x() + 0.3f * d.y() * d.z() + 0.8f * d.z() * d.z(); }

TEST(Resample, IdentityAndCoincidentDirectionsAreLossless) {
    DirectionSet p8 = DirectionSet::parabolic(8);
    std::vector<float> src(p8.size() * 3), dst(p8.size() * 3);
    for (size_t i = 0; i < src.size(); ++i) src[i] = std::sin(float(i)) * 3;
    Resampler same(p8, p8);
    EXPECT_TRUE(same.is_identity());
    same.apply(src.data(), dst.data(), 3);
    EXPECT_EQ(src, dst);
    // The same directions as an explicit set (in another order) resample exactly.
    std::vector<Vec3f> dirs = p8.directions();
    std::vector<size_t> perm(dirs.size());
    for (size_t i = 0; i < perm.size(); ++i) perm[i] = (i * 37) % perm.size();
    std::vector<Vec3f> shuffled(dirs.size());
    std::vector<float> shuffled_src(src.size());
    for (size_t i = 0; i < perm.size(); ++i) {
        shuffled[i] = dirs[perm[i]];
        for (int c = 0; c < 3; ++c) shuffled_src[i * 3 + c] = src[perm[i] * 3 + c];
    }
    Resampler r(DirectionSet::from_directions(shuffled), p8);
    EXPECT_FALSE(r.is_identity());
    r.apply(shuffled_src.data(), dst.data(), 3);
    EXPECT_EQ(src, dst);
    // A parabolic source sampled at its own in-disk texel centres (bilinear path) is exact too.
    // (Rim-fill texels hold, by definition, the value at their rim point, not their own.)
    DirectionSet p8_as_explicit_target = DirectionSet::from_directions(dirs);
    Resampler back(p8, p8_as_explicit_target);
    back.apply(src.data(), dst.data(), 3);
    for (size_t i = 0; i < src.size(); ++i)
        if (p8.in_domain(i / 3)) {
            EXPECT_FLOAT_EQ(src[i], dst[i]) << i;
        }
}

TEST(Resample, ConvergesAsTheSourceGetsDenser) {
    DirectionSet target = DirectionSet::parabolic(8);
    std::vector<double> errors;
    for (int n : {64, 256, 1024, 4096}) {
        DirectionSet src = DirectionSet::uniform(n);
        std::vector<float> in(src.size()), out(target.size());
        for (size_t i = 0; i < src.size(); ++i) in[i] = smooth(src.direction(i));
        Resampler(src, target).apply(in.data(), out.data(), 1);
        double e = 0;
        for (size_t i = 0; i < target.size(); ++i) e = std::max(e, double(std::abs(out[i] - smooth(target.direction(i)))));
        errors.push_back(e);
    }
    for (size_t i = 1; i < errors.size(); ++i) EXPECT_LT(errors[i], errors[i - 1]);
    EXPECT_LT(errors.back(), errors.front() / 4);  // first order: error ~ spacing ~ 1/sqrt(n)
    EXPECT_LT(errors.back(), 0.02);
}

TEST(Resample, BilinearParabolicNearTheHorizonIsCorrected) {
    // With the rim fill, bilinear lookups near the horizon stay close to the true value.
    DirectionSet p16 = DirectionSet::parabolic(16);
    std::vector<float> map(p16.size());
    for (size_t i = 0; i < p16.size(); ++i) map[i] = smooth(p16.direction(i));
    DirectionSet near_horizon = DirectionSet::from_directions(
        {direction_from_angles(radians(85), radians(10)), direction_from_angles(radians(88), radians(200))});
    std::vector<float> out(2);
    Resampler(p16, near_horizon).apply(map.data(), out.data(), 1);
    for (size_t i = 0; i < 2; ++i) EXPECT_NEAR(out[i], smooth(near_horizon.direction(i)), 0.05);
}

}  // namespace
}  // namespace slf
