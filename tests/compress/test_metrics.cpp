// Error metrics against closed forms: relative RMS weights every in-disk direction the same; the
// solid-angle-weighted variant weights each by the solid angle it stands for.
#include "slf/compress/metrics.h"
#include "slf/core/error.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace slf;

namespace {
constexpr double kSumTolerance = 1e-9;  // double sums of a few hundred float terms
}

TEST(Metrics, RawSlfsAgainstClosedForms) {
    const DirectionSet dirs = DirectionSet::parabolic(4);
    SurfaceLightField ref(3, 2, dirs), actual(3, 2, dirs);
    for (std::size_t t = 0; t < ref.texel_count(); ++t) {
        ref.set_valid(t, t != 4);
        actual.set_valid(t, t != 4);
        for (std::size_t d = 0; d < dirs.size(); ++d) ref.set_radiance(t, d, Vec3f::Ones()), actual.set_radiance(t, d, Vec3f::Ones());
    }
    // An error e in one in-disk direction d0 of every valid texel (and one outside the disk,
    // which no metric may see).
    std::size_t d0 = 0, outside = dirs.size();
    for (std::size_t d = 0; d < dirs.size(); ++d) {
        if (dirs.in_domain(d) && dirs.solid_angle(d) > dirs.solid_angle(d0)) d0 = d;
        if (!dirs.in_domain(d)) outside = d;
    }
    ASSERT_LT(outside, dirs.size());
    const float e = 0.5f;
    for (std::size_t t = 0; t < ref.texel_count(); ++t) {
        actual.set_radiance(t, d0, Vec3f::Constant(1 + e));
        actual.set_radiance(t, outside, Vec3f::Constant(7.0f));
    }
    double omega = 0;
    for (std::size_t d = 0; d < dirs.size(); ++d)
        if (dirs.in_domain(d)) omega += dirs.solid_angle(d);
    const Metrics m = compute_metrics(ref, actual);
    EXPECT_EQ(m.values, 5u * dirs.domain_size() * 3);
    EXPECT_NEAR(m.relative_rms, std::sqrt(double(e) * e / static_cast<double>(dirs.domain_size())), kSumTolerance);
    EXPECT_NEAR(m.relative_rms_solid_angle, std::sqrt(dirs.solid_angle(d0) * double(e) * e / omega), kSumTolerance);
    EXPECT_GT(m.relative_rms_solid_angle, m.relative_rms);  // d0 is the largest cell: it weighs more
    EXPECT_NEAR(m.max_error, e, 1e-6);
    // Another size or direction set is refused.
    EXPECT_THROW(compute_metrics(ref, SurfaceLightField(2, 2, dirs)), Error);
    EXPECT_THROW(compute_metrics(ref, SurfaceLightField(3, 2, DirectionSet::parabolic(6))), Error);
}
