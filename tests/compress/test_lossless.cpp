// lossless_compressed(): the raw SLF in the .slfc's form. Level 0 reconstructs every valid texel
// exactly (each cluster's mean is its texel), the coarser levels are the compressor's averages
// (downsample_level), gutters are dilated from covered neighbours, and non-parabolic input is
// refused.
#include "slf/compress/compressor.h"
#include "slf/compress/lossless.h"
#include "slf/core/error.h"

#include <gtest/gtest.h>

namespace slf {
namespace {

SurfaceLightField test_slf() {
    SurfaceLightField s(6, 5, DirectionSet::parabolic(4));
    for (std::size_t t = 0; t < s.texel_count(); ++t) {
        s.set_valid(t, t % 7 != 3);  // some holes
        for (std::size_t i = 0; i < s.texel_stride(); ++i) s.texel(t)[i] = s.valid(t) ? 0.01f * float(t) + 0.001f * float(i) : 0.0f;
    }
    return s;
}

TEST(Lossless, LevelZeroIsTheRawDataAndCoarserLevelsTheCompressorsAverages) {
    const SurfaceLightField s = test_slf();
    const CompressedSlf c = lossless_compressed(s);
    c.validate("lossless");
    EXPECT_EQ(c.components, 0);
    ASSERT_EQ(static_cast<int>(c.levels.size()), full_mip_chain(6, 5));
    std::vector<float> out(s.texel_stride());
    for (std::size_t t = 0; t < s.texel_count(); ++t) {
        if (!s.valid(t)) continue;
        c.reconstruct(c.levels[0], t, out.data());
        for (std::size_t i = 0; i < out.size(); ++i) ASSERT_EQ(out[i], s.texel(t)[i]) << t << " " << i;
    }
    // Level 1: the averages of the valid level-0 texels under each texel.
    std::vector<std::uint32_t> under(s.texel_count()), coarse_under;
    for (std::size_t t = 0; t < under.size(); ++t) under[t] = s.valid(t) ? 1 : 0;
    const SurfaceLightField l1 = downsample_level(s, under, coarse_under);
    for (std::size_t t = 0; t < l1.texel_count(); ++t) {
        ASSERT_EQ(c.levels[1].valid[t] != 0, coarse_under[t] > 0);
        if (!coarse_under[t]) continue;
        c.reconstruct(c.levels[1], t, out.data());
        for (std::size_t i = 0; i < out.size(); ++i) ASSERT_EQ(out[i], l1.texel(t)[i]);
    }
    // A hole takes a covered neighbour's cluster (gutter dilation), not cluster 0 by default.
    const std::size_t hole = 3;  // texel (3, 0): valid neighbours (2, 0) and (4, 0)
    ASSERT_FALSE(s.valid(hole));
    c.reconstruct(c.levels[0], hole, out.data());
    bool from_neighbour = false;
    for (std::size_t n : {std::size_t(2), std::size_t(4), std::size_t(8), std::size_t(9), std::size_t(10)})
        from_neighbour = from_neighbour || (s.valid(n) && out[0] == s.texel(n)[0]);
    EXPECT_TRUE(from_neighbour);
}

TEST(Lossless, RefusesDirectionsThatAreNotAParabolicMap) {
    EXPECT_THROW(lossless_compressed(SurfaceLightField(4, 4, DirectionSet::parse("hemicube:4", "test"))), Error);
}

}  // namespace
}  // namespace slf
