// The trust report's metrics and its budget by successive substitution, on images whose errors
// are known by construction.
#include "slf/compress/metrics.h"
#include "slf/fidelity/budget.h"
#include "slf/fidelity/colour_difference.h"
#include "slf/fidelity/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace slf {
namespace {

// Images are float: each value is rounded to 24 bits (relative 6e-8), so a relative RMSE built
// from them is off its exact value by about 1e-7; 1e-6 leaves room and still fails any
// arithmetic mistake (a wrong sum, a missing square root, a share of the wrong sign).
constexpr double kExactTolerance = 1e-6;

constexpr int kWidth = 16, kHeight = 12;

// The object: the pixels x in [2, 14), y in [2, 10): 12 x 8 = 96 pixels.
std::vector<std::uint8_t> object_rect() {
    std::vector<std::uint8_t> mask(static_cast<size_t>(kWidth) * kHeight, 0);
    for (int y = 2; y < 10; ++y)
        for (int x = 2; x < 14; ++x) mask[static_cast<size_t>(y) * kWidth + x] = 1;
    return mask;
}

RgbaImage blank() {
    RgbaImage im;
    im.width = kWidth, im.height = kHeight, im.has_alpha = true;
    im.rgba.assign(static_cast<size_t>(kWidth) * kHeight * 4, 0.0f);
    return im;
}

// A reference with a different colour at every object pixel; background black, alpha 1.
RgbaImage varied_reference(const std::vector<std::uint8_t>& mask) {
    RgbaImage im = blank();
    for (size_t i = 0; i < mask.size(); ++i) {
        im.rgba[i * 4 + 3] = 1;
        if (!mask[i]) continue;
        const float s = 0.2f + 0.01f * static_cast<float>(i % 37);
        im.rgba[i * 4 + 0] = 1.5f * s, im.rgba[i * 4 + 1] = s, im.rgba[i * 4 + 2] = 0.5f * s + 0.05f;
    }
    return im;
}

// `image` times (1 + e) on the mask's pixels.
RgbaImage scaled(const RgbaImage& image, const std::vector<std::uint8_t>& mask, double e) {
    RgbaImage out = image;
    for (size_t i = 0; i < mask.size(); ++i)
        if (mask[i])
            for (int c = 0; c < 3; ++c) out.rgba[i * 4 + c] = static_cast<float>(image.rgba[i * 4 + c] * (1 + e));
    return out;
}

std::vector<Vec3d> reference_lab(const RgbaImage& ref, float ev) { return blurred_lab(tone_map_for_fidelity(ref, ev)); }

TEST(FidelityMetrics, ObjectMaskErodesTheFirstHitAndNeedsFullCoverage) {
    std::vector<std::uint8_t> first_hit(static_cast<size_t>(kWidth) * kHeight, 0);
    for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 8; ++x) first_hit[static_cast<size_t>(y) * kWidth + x] = 1;  // touches the border
    RgbaImage render = blank();
    for (size_t i = 0; i < first_hit.size(); ++i) render.rgba[i * 4 + 3] = 1;
    render.rgba[(3 * kWidth + 3) * 4 + 3] = 0.99f;  // a partly covered pixel
    const std::vector<std::uint8_t> m = object_pixel_mask(first_hit, render);
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x) {
            // Inside the eroded rectangle: x in [1, 7), y in [1, 5) (the image border never counts).
            const bool expected = x >= 1 && x < 7 && y >= 1 && y < 5 && !(x == 3 && y == 3);
            EXPECT_EQ(m[static_cast<size_t>(y) * kWidth + x], expected ? 1 : 0) << x << "," << y;
        }
}

// Stages whose error against the reference is known: S_k = reference x (1 + e_k) has relative
// RMSE exactly e_k (whatever the reference's colours), so the shares are the differences of the
// e_k: 0, 0.01, 0.02 and, when the last stage undoes part of the error, -0.01.
TEST(FidelityBudget, SharesOfStagesWithKnownErrors) {
    const std::vector<std::uint8_t> mask = object_rect();
    const RgbaImage ref = varied_reference(mask);
    const double e[4] = {0.0, 0.01, 0.03, 0.02};
    const RgbaImage s0 = scaled(ref, mask, e[0]), s1 = scaled(ref, mask, e[1]), s2 = scaled(ref, mask, e[2]),
                    s3 = scaled(ref, mask, e[3]);
    const float ev = exposure_for_fidelity(ref);
    const std::vector<BudgetStage> stages = {{"S0", "", &s0, 0}, {"S1", "", &s1, 0}, {"S2", "", &s2, 0}, {"S3", "", &s3, 0}};
    const std::vector<BudgetEntry> b = error_budget(stages, ref, reference_lab(ref, ev), mask, ev, 0.0);
    ASSERT_EQ(b.size(), 4u);
    const double shares[4] = {0.0, 0.01, 0.02, -0.01};
    for (int k = 0; k < 4; ++k) {
        const FidelityMetrics& m = b[k].metrics;
        EXPECT_EQ(m.pixels, 96u);
        EXPECT_NEAR(m.rel_rmse, e[k], kExactTolerance) << k;
        EXPECT_NEAR(m.rel_rmse_denoised, e[k], kExactTolerance) << k;  // no noise to remove
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(m.rel_rmse_rgb[c], e[k], kExactTolerance) << k << " channel " << c;
            EXPECT_NEAR(m.mean_ratio_rgb[c], 1 + e[k], kExactTolerance) << k << " channel " << c;
        }
        EXPECT_NEAR(b[k].added_relative_rmse, shares[k], kExactTolerance) << k;
    }
    // The reference against itself: no colour difference at all; a brighter picture: some.
    EXPECT_EQ(b[0].metrics.delta_e_mean, 0.0);
    EXPECT_EQ(b[0].metrics.delta_e_p99, 0.0);
    EXPECT_GT(b[2].metrics.delta_e_mean, 0.0);
    EXPECT_GE(b[2].metrics.delta_e_p99, b[2].metrics.delta_e_mean);  // of 96 values the 99th percentile is the largest
}

// A noisy reference: two seeds ref_a = truth + n_a, ref_b = truth + n_b, the reference their
// mean, and an image = truth x 1.05 (5 % error against the converged picture). The noise is
// sigma = truth / 4 with signs (n_a, n_b) cycling through (+,+), (+,-), (-,+), (-,-) over
// consecutive object pixels (shifted per channel), the truth constant within each group of 4:
// then sum n_a n_b = 0 and sum truth (n_a + n_b) = 0 exactly, so
//   sum (image - reference)^2 = sum (0.05 truth)^2 + sum ((n_a + n_b) / 2)^2
//   two_seed_noise = sum ((n_a - n_b) / 2)^2 = sum ((n_a + n_b) / 2)^2 = N sigma^2 / 2,
// and the noise-removed error is the 5 % exactly -- relative to the noisy reference's energy,
// which the noise raises by 1 + sigma^2 / (2 truth^2) = 1 + 1/32: 0.05 / sqrt(1.03125) = 0.0492.
// The raw error is sqrt(0.05^2 + 1/32) / sqrt(1.03125) = 0.181, far from it. Every value but
// truth x 1.05 is exact in float, so the tolerance is kExactTolerance.
TEST(FidelityBudget, ReferenceNoiseIsRemoved) {
    const std::vector<std::uint8_t> mask = object_rect();
    RgbaImage truth = blank(), ref_a = blank(), ref_b = blank();
    const float base[3] = {0.75f, 0.5f, 0.25f};
    const int sign_a[4] = {1, 1, -1, -1}, sign_b[4] = {1, -1, 1, -1};
    std::size_t p = 0;  // object pixel number
    for (size_t i = 0; i < mask.size(); ++i) {
        truth.rgba[i * 4 + 3] = ref_a.rgba[i * 4 + 3] = ref_b.rgba[i * 4 + 3] = 1;
        if (!mask[i]) continue;
        const float level = 1.0f + 0.5f * static_cast<float>((p / 4) % 3);  // constant over 4 pixels
        for (int c = 0; c < 3; ++c) {
            const float t = base[c] * level, sigma = t / 4;
            const size_t q = (p + static_cast<size_t>(c)) % 4;
            truth.rgba[i * 4 + c] = t;
            ref_a.rgba[i * 4 + c] = t + static_cast<float>(sign_a[q]) * sigma;
            ref_b.rgba[i * 4 + c] = t + static_cast<float>(sign_b[q]) * sigma;
        }
        ++p;
    }
    ASSERT_EQ(p % 4, 0u);
    const RgbaImage ref = two_seed_mean(ref_a, ref_b);
    const RgbaImage image = scaled(truth, mask, 0.05);
    const double noise = two_seed_noise(ref_a, ref_b, mask);
    EXPECT_NEAR(relative_rmse_of(noise, squared_sum(truth, mask)), std::sqrt(1.0 / 32), kExactTolerance);  // sigma^2 / 2 per value
    const float ev = exposure_for_fidelity(ref);
    const std::vector<BudgetEntry> b = error_budget({{"S", "", &image, 0}}, ref, reference_lab(ref, ev), mask, ev, noise);
    const double energy = 1 + 1.0 / 32;
    const double expected_denoised = 0.05 / std::sqrt(energy), expected_raw = std::sqrt(0.05 * 0.05 + 1.0 / 32) / std::sqrt(energy);
    EXPECT_NEAR(b[0].metrics.rel_rmse_denoised, expected_denoised, kExactTolerance);
    EXPECT_NEAR(b[0].metrics.rel_rmse, expected_raw, kExactTolerance);
    EXPECT_GT(b[0].metrics.rel_rmse - 0.05, 0.1);  // the raw error is not the image's error
    // A stage whose own noise is removed too (a two-seed mean of its own): the removal adds up.
    const std::vector<BudgetEntry> b2 = error_budget({{"S", "", &image, 0.5 * noise}}, ref, reference_lab(ref, ev), mask, ev, noise);
    // Removing half the reference's noise more (1/64 of the energy) exceeds the 0.05^2 left: clamped at 0.
    EXPECT_EQ(b2[0].metrics.rel_rmse_denoised, 0.0);
}

TEST(FidelityMetrics, HeatMapAndDifference) {
    const std::vector<std::uint8_t> mask = object_rect();
    const RgbaImage ref = varied_reference(mask);
    const RgbaImage a = scaled(ref, mask, 0.05);
    const Image8 heat = heat_map(a, ref, mask, 0.10);
    // 5 % error on the 10 % scale: the colour map's middle, +-1 where float rounding of the 5 %
    // crosses a byte boundary; off the object black.
    constexpr int kByteTolerance = 1;
    const Rgb8 half = heat_colour(0.5f);
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x) {
            const Rgb8 h = heat.at(x, y);
            if (mask[static_cast<size_t>(y) * kWidth + x]) {
                EXPECT_NEAR(h.r, half.r, kByteTolerance) << x << "," << y;
                EXPECT_NEAR(h.g, half.g, kByteTolerance) << x << "," << y;
                EXPECT_NEAR(h.b, half.b, kByteTolerance) << x << "," << y;
            } else {
                EXPECT_EQ(h.r + h.g + h.b, 0) << x << "," << y;
            }
        }
    const RgbaImage d = difference_image(a, ref, mask);
    for (size_t i = 0; i < mask.size(); ++i) {
        EXPECT_EQ(d.rgba[i * 4 + 3], mask[i] ? 1.0f : 0.0f);
        for (int c = 0; c < 3; ++c) EXPECT_EQ(d.rgba[i * 4 + c], mask[i] ? a.rgba[i * 4 + c] - ref.rgba[i * 4 + c] : 0.0f);
    }
}

}  // namespace
}  // namespace slf
