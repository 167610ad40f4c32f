#include "slf/generate/hemisphere_haar.h"

#include "test_util.h"

#include <cmath>
#include <random>

using namespace slf;

namespace {
constexpr float kRoundTripTolerance = 1e-4f;
constexpr double kDotTolerance = 1e-4;  // relative, float arithmetic over 768 terms
}  // namespace

TEST(HemisphereHaar, EqualAreaMapRoundTripAndAreaPreservation) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u01(0, 1);
    for (int i = 0; i < 1000; ++i) {
        Vec2f uv(u01(rng), u01(rng));
        Vec3f d = direction_from_equal_area_square(uv);
        EXPECT_NEAR(d.norm(), 1.0f, 1e-5f);
        EXPECT_GE(d.z(), -1e-6f);
        EXPECT_LT((equal_area_square_from_direction(d) - uv).norm(), 1e-4f);
    }
    // Equal-solid-angle points land evenly on the square: 4 x 4 bins of uniform:4096 hold
    // 256 points each, within a few (the points are not random).
    DirectionSet set = DirectionSet::uniform(4096);
    int bins[16] = {};
    for (const auto& d : set.directions()) {
        Vec2f p = equal_area_square_from_direction(d);
        bins[std::min(3, static_cast<int>(p.y() * 4)) * 4 + std::min(3, static_cast<int>(p.x() * 4))]++;
    }
    for (int b : bins) EXPECT_NEAR(b, 256, 12);
}

TEST(HemisphereHaar, OrthogonalTransformReproducesQuadrature) {
    for (const char* spec : {"hemicube", "uniform:300", "parabolic:8", "ubo81"}) {
        DirectionSet set = DirectionSet::parse(spec);
        HemisphereHaar haar(set);
        ASSERT_EQ(haar.size(), set.size());
        std::mt19937 rng(7);
        std::uniform_real_distribution<float> u01(0, 1);
        std::vector<float> f(set.size()), g(set.size()), cf(set.size()), cg(set.size()), back(set.size());
        for (auto& x : f) x = u01(rng);
        for (auto& x : g) x = u01(rng);
        haar.forward(f.data(), 1, cf.data());
        haar.forward(g.data(), 1, cg.data());
        double dot = 0, quad = 0, total = 0;
        for (std::size_t i = 0; i < set.size(); ++i) {
            dot += static_cast<double>(cf[i]) * cg[i];
            quad += static_cast<double>(f[i]) * g[i] * set.solid_angle(i);
            total += set.solid_angle(i);
        }
        EXPECT_NEAR(dot, quad, kDotTolerance * quad) << spec;
        haar.inverse(cf.data(), back.data(), 1);
        for (std::size_t i = 0; i < set.size(); ++i)
            if (set.solid_angle(i) > 0) {
                ASSERT_NEAR(back[i], f[i], kRoundTripTolerance) << spec << " " << i;
            }
        // A constant has only the root scaling coefficient: c sqrt(total solid angle).
        std::vector<float> one(set.size(), 1.0f), c1(set.size());
        haar.forward(one.data(), 1, c1.data());
        EXPECT_NEAR(c1[0], std::sqrt(total), 1e-4);
        for (std::size_t i = 1; i < set.size(); ++i) ASSERT_NEAR(c1[i], 0.0f, 1e-5f) << spec << " " << i;
    }
}
