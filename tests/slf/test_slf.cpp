#include "slf/core/error.h"
#include "slf/slf/contact_sheet.h"
#include "slf/slf/surface_light_field.h"

#include <gtest/gtest.h>

namespace slf {
namespace {

TEST(SurfaceLightField, TexelMajorLayout) {
    SurfaceLightField slf(5, 3, DirectionSet::parabolic(4));
    EXPECT_EQ(slf.texel_count(), 15u);
    EXPECT_EQ(slf.texel_stride(), 48u);
    EXPECT_EQ(slf.valid_count(), 15u);
    EXPECT_EQ(slf.raw_float_bytes(), 15u * 16 * 3 * 4);
    size_t t = slf.texel_index(4, 2);
    EXPECT_EQ(t, 14u);
    slf.set_radiance(t, 7, Vec3f(1, 2, 3));
    EXPECT_EQ(slf.data()[(t * 16 + 7) * 3 + 1], 2.0f);  // value(texel, d, c) = data[(t*D + d)*3 + c]
    EXPECT_EQ(slf.texel(t)[7 * 3 + 2], 3.0f);
    slf.set_valid(3, false);
    EXPECT_EQ(slf.valid_count(), 14u);
    for (size_t i = 0; i < slf.value_count(); ++i)
        if (i / 3 != t * 16 + 7) {
            ASSERT_EQ(slf.data()[i], 0.0f);
        }
}

TEST(SurfaceLightField, StatsOverValidTexels) {
    SurfaceLightField slf(2, 2, DirectionSet::uniform(2));
    for (size_t t = 0; t < 4; ++t)
        for (size_t d = 0; d < 2; ++d) slf.set_radiance(t, d, Vec3f::Constant(float(t + d)));
    slf.set_valid(3, false);
    slf.set_radiance(3, 0, Vec3f(NAN, 100, 0));
    SlfStats s = compute_stats(slf);
    EXPECT_EQ(s.valid_texels, 3u);
    EXPECT_EQ(s.non_finite, 1u);
    EXPECT_EQ(s.min.x(), 0.0f);
    EXPECT_EQ(s.max.x(), 3.0f);  // texel 2, direction 1; texel 3 is invalid
    EXPECT_FLOAT_EQ(s.mean.x(), (0 + 1 + 1 + 2 + 2 + 3) / 6.0f);
}

TEST(SurfaceLightField, ResampleToTheSameSetIsLossless) {
    SurfaceLightField slf(3, 3, DirectionSet::hemicube(4));
    for (size_t i = 0; i < slf.value_count(); ++i) slf.data()[i] = float(i % 17) * 0.25f;
    slf.set_valid(4, false);
    SurfaceLightField same = slf.resampled(DirectionSet::hemicube(4));
    ASSERT_EQ(same.value_count(), slf.value_count());
    for (size_t i = 0; i < slf.value_count(); ++i) ASSERT_EQ(same.data()[i], slf.data()[i]);
    EXPECT_FALSE(same.valid(4));
    SurfaceLightField p = slf.resampled(DirectionSet::parabolic(8));
    EXPECT_EQ(p.direction_count(), 64u);
    EXPECT_EQ(p.mask(), slf.mask());
}

TEST(ContactSheet, PicksInDomainDirectionsAndLabelsThem) {
    SurfaceLightField slf(40, 20, DirectionSet::parabolic(8));
    for (size_t t = 0; t < slf.texel_count(); ++t)
        for (size_t d = 0; d < 64; ++d) slf.set_radiance(t, d, Vec3f(0.1f * d, 0.5f, 0.2f));
    ContactSheetOptions o;
    o.count = 5;
    auto picked = contact_sheet_directions(slf, o);
    ASSERT_EQ(picked.size(), 5u);
    for (auto d : picked) EXPECT_TRUE(slf.directions().in_domain(d));
    Image8 sheet = make_contact_sheet(slf, o);
    EXPECT_GT(sheet.width(), 3 * 40);
    EXPECT_GT(sheet.height(), 2 * 20);
    o.directions = {64};
    EXPECT_THROW(contact_sheet_directions(slf, o), Error);
}

}  // namespace
}  // namespace slf
