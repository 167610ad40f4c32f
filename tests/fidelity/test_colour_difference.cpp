// sRGB -> CIELAB against published values, CIE76 Delta E on known pairs, the binomial blur.
#include "slf/fidelity/colour_difference.h"

#include <gtest/gtest.h>

#include <cmath>

namespace slf {
namespace {

// The published CIELAB values below (Bruce Lindbloom's colour calculator, sRGB / D65, the
// CIE 15:2004 definitions) are given to 2 decimals, i.e. +-0.005. The code keeps the rounded
// constants of the trust report's arithmetic: the sRGB -> XYZ matrix to 4 digits and the CIE
// constants 0.008856 / 7.787 instead of 216/24389 and 841/108. Recomputed in double precision
// (/usr/bin/python3) these shift the results by up to 0.020 from the exact values (red: a* +0.019,
// b* +0.017; the white's a*, b* come out 0.005 / -0.010, not 0): 0.02 + the published rounding 0.005
// is within 0.03.
constexpr double kLabTolerance = 0.03;
// Delta E*76 is a Euclidean distance: only rounding of the double arithmetic.
constexpr double kDeltaETolerance = 1e-12;

struct LabCase {
    Rgb8 srgb;
    Vec3d lab;
};

TEST(FidelityColour, SrgbToLabMatchesPublishedValues) {
    const LabCase cases[] = {
        {{255, 255, 255}, {100.0, 0.0, 0.0}},    // white
        {{255, 0, 0}, {53.24, 80.09, 67.20}},    // red
        {{0, 255, 0}, {87.73, -86.18, 83.18}},   // green
        {{0, 0, 255}, {32.30, 79.19, -107.86}},  // blue
        {{128, 128, 128}, {53.59, 0.0, 0.0}},    // mid grey
        {{0, 0, 0}, {0.0, 0.0, 0.0}},            // black: the linear branch of f(t) at t = 0
    };
    for (const LabCase& c : cases) {
        const Vec3d lab = srgb_to_lab(c.srgb);
        for (int k = 0; k < 3; ++k)
            EXPECT_NEAR(lab[k], c.lab[k], kLabTolerance)
                << int(c.srgb.r) << "," << int(c.srgb.g) << "," << int(c.srgb.b) << " channel " << k;
    }
}

TEST(FidelityColour, DarkGreyUsesTheLinearSegment) {
    // sRGB (1, 1, 1): Y = (1/255)/12.92 = 3.035e-4, below the 0.008856 threshold, so
    // L* = 116 (7.787 Y + 16/116) - 16 = 903.3 Y. In double precision (python3) the code's
    // constants give 0.2741735, the exact kappa 24389/27 gives 0.2741748: 1.3e-6 apart. a*, b* of a
    // grey are the 4-digit matrix's white offsets scaled by the linear segment: 3.7e-5 and -7.4e-5.
    constexpr double kDarkLightnessTolerance = 1e-5, kDarkChromaTolerance = 2e-4;
    const Vec3d lab = srgb_to_lab({1, 1, 1});
    EXPECT_NEAR(lab.x(), 0.2741748, kDarkLightnessTolerance);
    EXPECT_NEAR(lab.y(), 0.0, kDarkChromaTolerance);
    EXPECT_NEAR(lab.z(), 0.0, kDarkChromaTolerance);
    // Lightness grows with the grey level, across the threshold too.
    double previous = -1;
    for (int v = 0; v < 256; ++v) {
        const double l = srgb_to_lab({std::uint8_t(v), std::uint8_t(v), std::uint8_t(v)}).x();
        EXPECT_GT(l, previous) << v;
        previous = l;
    }
}

TEST(FidelityColour, DeltaE76OnKnownPairs) {
    // G. Sharma, W. Wu, E. N. Dalal 2005, "The CIEDE2000 color-difference formula: implementation
    // notes, supplementary test data, and mathematical observations", Table 1: pairs 1, 7, 9
    // and 17; Delta E*76 is their Euclidean distance (pair 1: sqrt(2.6772^2 + 2.9734^2) = 4.00106).
    EXPECT_NEAR(delta_e_76({50, 2.6772, -79.7751}, {50, 0, -82.7485}), std::sqrt(2.6772 * 2.6772 + 2.9734 * 2.9734), kDeltaETolerance);
    EXPECT_NEAR(delta_e_76({50, 2.6772, -79.7751}, {50, 0, -82.7485}), 4.001063283678477, kDeltaETolerance);
    EXPECT_NEAR(delta_e_76({50, 0, 0}, {50, -1, 2}), std::sqrt(5.0), kDeltaETolerance);
    EXPECT_NEAR(delta_e_76({50, 2.4900, -0.0010}, {50, -2.4900, 0.0009}), std::sqrt(4.98 * 4.98 + 0.0019 * 0.0019), kDeltaETolerance);
    EXPECT_NEAR(delta_e_76({50, 2.5, 0}, {73, 25, -18}), std::sqrt(23.0 * 23.0 + 22.5 * 22.5 + 18.0 * 18.0), kDeltaETolerance);
    // A lightness difference counts as much as a chroma one; the distance is symmetric.
    EXPECT_NEAR(delta_e_76({60, 0, 0}, {57, 4, 0}), 5.0, kDeltaETolerance);
    EXPECT_EQ(delta_e_76({1, 2, 3}, {4, 5, 6}), delta_e_76({4, 5, 6}, {1, 2, 3}));
    EXPECT_EQ(delta_e_76({1, 2, 3}, {1, 2, 3}), 0.0);
}

TEST(FidelityColour, BlurOfAConstantImageIsTheConstant) {
    // The kernel's weights sum to 1 and each product weight x c is exact (powers of two), but
    // the 8 additions round: at most half an ulp of |c| <= 128 each (1.4e-14), so 1e-12 bounds it.
    constexpr double kBlurTolerance = 1e-12;
    auto expect_near = [&](const Vec3d& v, const Vec3d& c) {
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(v[k], c[k], kBlurTolerance);
    };
    const int w = 7, h = 5;
    const Vec3d c(53.585, -12.25, 31.0);
    const std::vector<Vec3d> out = binomial_blur_3x3(std::vector<Vec3d>(static_cast<size_t>(w) * h, c), w, h);
    ASSERT_EQ(out.size(), static_cast<size_t>(w) * h);
    for (const Vec3d& v : out) expect_near(v, c);  // borders (clamped) included
    // An 8-bit image of one colour: its blurred Lab is that colour's Lab everywhere.
    const Image8 flat(6, 4, Rgb8{128, 64, 200});
    const Vec3d lab = srgb_to_lab({128, 64, 200});
    const std::vector<Vec3d> flat_lab = blurred_lab(flat);
    ASSERT_EQ(flat_lab.size(), 24u);
    for (const Vec3d& v : flat_lab) expect_near(v, lab);
}

TEST(FidelityColour, BlurIsTheBinomialKernel) {
    // An impulse spreads into (1 2 1)^T (1 2 1) / 16 around it; at a corner the clamped border
    // folds the kernel's outer weights back onto the edge pixels.
    const int w = 5, h = 5;
    std::vector<Vec3d> img(static_cast<size_t>(w) * h, Vec3d::Zero());
    img[2 * w + 2] = Vec3d(16, 32, -16);
    const std::vector<Vec3d> out = binomial_blur_3x3(img, w, h);
    const double k[3] = {1, 2, 1};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double weight = (std::abs(x - 2) <= 1 && std::abs(y - 2) <= 1) ? k[x - 1] * k[y - 1] : 0.0;
            EXPECT_EQ(out[static_cast<size_t>(y) * w + x], weight * Vec3d(1, 2, -1)) << x << "," << y;
        }
    std::vector<Vec3d> corner(static_cast<size_t>(w) * h, Vec3d::Zero());
    corner[0] = Vec3d(16, 16, 16);
    // Pixel (0, 0) reads itself for dx, dy in {-1, 0}: weights (0.25 + 0.5)^2 = 9/16.
    EXPECT_EQ(binomial_blur_3x3(corner, w, h)[0], Vec3d(9, 9, 9));
}

}  // namespace
}  // namespace slf
