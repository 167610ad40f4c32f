// The perceptual half of the trust report: 8-bit sRGB to CIELAB (D65), a 3 x 3 binomial blur and
// the CIE76 colour difference -- a FLIP-like difference of tone-mapped pictures, the blur a crude
// stand-in for the eye's contrast sensitivity, as S-CIELAB and FLIP filter before comparing
// colours (X. Zhang and B. Wandell 1996, "A spatial extension of CIELAB for digital color image
// reproduction"; P. Andersson et al. 2020, "FLIP: A Difference Evaluator for Alternating Images").
#pragma once

#include "slf/core/image.h"
#include "slf/core/math.h"

#include <vector>

namespace slf {

// CIELAB (L*, a*, b*) of an 8-bit sRGB colour under D65: the sRGB decode (IEC 61966-2-1), the
// sRGB -> XYZ matrix to 4 digits, white (0.95047, 1, 1.08883), and the CIE 1976 f(t) with the
// rounded constants 0.008856 and 7.787 (CIE 15:2004 before its exact 216/24389, 841/108).
Vec3d srgb_to_lab(const Rgb8& colour);

// Every pixel of an image in CIELAB, row-major (pixel = y * width + x).
std::vector<Vec3d> lab_image(const Image8& image);

// The 3 x 3 binomial blur (1 2 1)^T (1 2 1) / 16 of a row-major width x height image, per channel,
// edges clamped (the border pixels repeat).
std::vector<Vec3d> binomial_blur_3x3(const std::vector<Vec3d>& values, int width, int height);

// CIELAB of an 8-bit image after the 3 x 3 binomial blur (per channel of Lab).
std::vector<Vec3d> blurred_lab(const Image8& image);

// CIE76 colour difference Delta E*ab: the Euclidean distance of two CIELAB colours.
inline double delta_e_76(const Vec3d& lab_a, const Vec3d& lab_b) { return (lab_a - lab_b).norm(); }

}  // namespace slf
