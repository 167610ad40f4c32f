// BC4 / BC5 (RGTC) blocks: the decoder against the format's definition, the encoder's error.
#include "slf/compress/rgtc.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace slf {
namespace {

// A block with endpoints r0, r1 and every texel on index `idx(i)`.
template <class F>
std::array<std::uint8_t, 8> make_block(std::uint8_t r0, std::uint8_t r1, F idx) {
    std::array<std::uint8_t, 8> b{r0, r1, 0, 0, 0, 0, 0, 0};
    std::uint64_t bits = 0;
    for (int i = 0; i < 16; ++i) bits |= static_cast<std::uint64_t>(idx(i) & 7) << (3 * i);
    for (int i = 0; i < 6; ++i) b[2 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(bits >> (8 * i));
    return b;
}

TEST(Rgtc, DecodesBothModesAsTheFormatDefinesThem) {
    // Every pair: r0 > r1 six interpolants ((8 - i) r0 + (i - 1) r1) / 7, else four
    // ((6 - i) r0 + (i - 1) r1) / 5 then 0 and 255, each within 2 codes of the exact quotient
    // (the fixed-point rounding of llvmpipe, checked exactly in tests/render/test_rgtc_gl.cpp),
    // monotone from r0 to r1.
    for (int r0 = 0; r0 < 256; ++r0)
        for (int r1 = 0; r1 < 256; ++r1) {
            const auto p = bc4_palette(static_cast<std::uint8_t>(r0), static_cast<std::uint8_t>(r1));
            ASSERT_EQ(p[0], r0);
            ASSERT_EQ(p[1], r1);
            const int n = r0 > r1 ? 7 : 5;
            for (int i = 2; i < (n == 7 ? 8 : 6); ++i) {
                const double exact = ((n + 1 - i) * r0 + (i - 1) * r1) / static_cast<double>(n);
                ASSERT_LT(std::abs(p[static_cast<std::size_t>(i)] - exact), 2.0) << r0 << " " << r1 << " " << i;
                const int prev = i == 2 ? r0 : p[static_cast<std::size_t>(i - 1)];
                ASSERT_TRUE(r0 > r1 ? p[static_cast<std::size_t>(i)] <= prev : p[static_cast<std::size_t>(i)] >= prev);
            }
            if (n == 5) {
                ASSERT_TRUE(p[6] == 0 && p[7] == 255);
            }
        }
    const auto six = bc4_palette(200, 60);
    // Texel (x, y) takes the 3 bits at 3 (4 y + x) of bytes 2..7, little-endian.
    const auto b = make_block(200, 60, [](int i) { return i % 8; });
    std::uint8_t codes[16];
    decode_bc4_block(b.data(), codes);
    for (int i = 0; i < 16; ++i) EXPECT_EQ(codes[i], six[static_cast<std::size_t>(i % 8)]) << i;
}

double block_error(const float* t, const std::uint8_t* block) {
    std::uint8_t codes[16];
    decode_bc4_block(block, codes);
    double e = 0;
    for (int i = 0; i < 16; ++i) e = std::max(e, std::abs(static_cast<double>(codes[i]) - t[i]));
    return e;
}

TEST(Rgtc, EncodesConstantsTwoLevelsAndExtremesExactly) {
    const float ones[16] = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
    std::uint8_t block[8];
    for (float v : {0.0f, 1.0f, 77.0f, 254.0f, 255.0f}) {
        float t[16];
        std::fill(t, t + 16, v);
        encode_bc4_block(t, ones, block);
        EXPECT_EQ(block_error(t, block), 0.0) << v;
    }
    float two[16], ext[16];
    for (int i = 0; i < 16; ++i) two[i] = i % 3 ? 13.0f : 190.0f, ext[i] = i % 4 == 0 ? 0.0f : i % 4 == 1 ? 255.0f : 100.0f;
    encode_bc4_block(two, ones, block);
    EXPECT_EQ(block_error(two, block), 0.0);
    encode_bc4_block(ext, ones, block);  // 0, 255 and one more: the four-interpolant mode
    EXPECT_EQ(block_error(ext, block), 0.0);
}

// A smooth ramp over the block: within half the palette's spacing (plus the integer quotient).
TEST(Rgtc, RampErrorIsWithinHalfAStep) {
    std::uint8_t block[8];
    float t[16], s[16];
    std::fill(s, s + 16, 1.0f);
    for (float span : {7.0f, 35.0f, 140.0f, 255.0f}) {
        for (int i = 0; i < 16; ++i) t[i] = span * static_cast<float>(i) / 15.0f;
        encode_bc4_block(t, s, block);
        EXPECT_LE(block_error(t, block), span / 14.0 + 1.0) << span;
    }
}

// Importance: texels of weight 0 do not count; the encoder fits the others exactly here.
TEST(Rgtc, ImportanceZeroTexelsAreIgnored) {
    float t[16], s[16];
    for (int i = 0; i < 16; ++i) t[i] = i < 8 ? 40.0f : static_cast<float>(i * 16), s[i] = i < 8 ? 1.0f : 0.0f;
    std::uint8_t block[8], codes[16];
    encode_bc4_block(t, s, block);
    decode_bc4_block(block, codes);
    for (int i = 0; i < 8; ++i) EXPECT_EQ(codes[i], 40);
}

// Random data: the encoder's weighted squared error is never above that of the plain min/max
// endpoints with nearest indices (its starting point), and images round-trip their layout.
TEST(Rgtc, EncoderBeatsMinMaxAndImagesKeepTheirLayout) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 255.0f);
    float t[16], s[16];
    std::fill(s, s + 16, 1.0f);
    for (int trial = 0; trial < 200; ++trial) {
        const float a = u(rng), b = u(rng);
        for (int i = 0; i < 16; ++i) t[i] = std::min(a, b) + std::abs(b - a) * u(rng) / 255.0f;
        const float lo = *std::min_element(t, t + 16), hi = *std::max_element(t, t + 16);
        std::uint8_t block[8], codes[16];
        encode_bc4_block(t, s, block);
        decode_bc4_block(block, codes);
        double e = 0, e_minmax = 0;
        const auto p = bc4_palette(static_cast<std::uint8_t>(std::lround(hi)), static_cast<std::uint8_t>(std::lround(lo)));
        for (int i = 0; i < 16; ++i) {
            e += (codes[i] - t[i]) * (codes[i] - t[i]);
            double best = 1e30;
            for (int j = 0; j < 8; ++j) best = std::min(best, std::pow(p[static_cast<std::size_t>(j)] - t[i], 2.0));
            e_minmax += best;
        }
        EXPECT_LE(e, e_minmax + 1e-3) << trial;
    }
    // A 9 x 6 two-channel image: blocks past the edge are padded, texels keep their place.
    const int w = 9, h = 6;
    std::vector<float> img(static_cast<std::size_t>(w) * h * 2), imp(img.size(), 1.0f);
    for (std::size_t i = 0; i < img.size(); ++i) img[i] = static_cast<float>((i * 37) % 256);
    const std::vector<std::uint8_t> blocks = encode_rgtc_image(img, imp, w, h, 2);
    EXPECT_EQ(blocks.size(), rgtc_image_bytes(w, h, 2));
    EXPECT_EQ(blocks.size(), 3u * 2u * 16u);
    const std::vector<std::uint8_t> back = decode_rgtc_image(blocks.data(), w, h, 2);
    ASSERT_EQ(back.size(), img.size());
    double worst = 0;
    for (std::size_t i = 0; i < img.size(); ++i) worst = std::max(worst, std::abs(back[i] - static_cast<double>(img[i])));
    EXPECT_LT(worst, 128.0);  // random data: lossy, but each texel decoded from its own block
    // A constant image decodes exactly.
    std::fill(img.begin(), img.end(), 93.0f);
    const std::vector<std::uint8_t> c = decode_rgtc_image(encode_rgtc_image(img, imp, w, h, 2).data(), w, h, 2);
    EXPECT_TRUE(std::all_of(c.begin(), c.end(), [](std::uint8_t v) { return v == 93; }));
}

}  // namespace
}  // namespace slf
