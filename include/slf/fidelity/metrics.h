// The trust report's image metrics, over the object's pixels of two linear HDR pictures of the
// same camera: relative RMSE (raw and with the reference's noise variance removed), per channel,
// mean ratio, and Delta E of the tone-mapped pictures (colour_difference.h); the noise of a
// two-seed mean, the tone mapping the report's pictures use, the relative-error heat map.
#pragma once

#include "slf/core/image.h"
#include "slf/core/math.h"
#include "slf/slf/exr_io.h"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace slf {

struct FidelityMetrics {
    double rel_rmse = 0;
    // With the reference's noise variance removed: sqrt(max(0, rmse^2 - sigma^2)) / rms(reference),
    // sigma^2 the per-pixel variance of the two-seed mean (|a - b|^2 / 4): an unbiased estimate of
    // the squared error against the converged picture.
    double rel_rmse_denoised = 0;
    Vec3d rel_rmse_rgb = Vec3d::Zero(), mean_ratio_rgb = Vec3d::Zero();
    double delta_e_mean = 0, delta_e_p99 = 0;
    std::size_t pixels = 0;
};

// The object's pixels: first hit of the reference's pixel centre is the object (`first_hit`, one
// byte per pixel, bake_image's object mask), in its 4-neighbourhood too (edges mix object and
// background differently in the two renderers), and fully covered (alpha > 0.999) in `render`.
// The image's border pixels are never in it.
std::vector<std::uint8_t> object_pixel_mask(const std::vector<std::uint8_t>& first_hit, const RgbaImage& render);

// Tone-maps (neutral, exposure `ev`) an HDR image to 8 bits: the report's pictures and the input
// of Delta E.
Image8 tone_map_for_fidelity(const RgbaImage& hdr, float ev);
// The automatic exposure (EV) of an image (log-average luminance to key 0.18).
float exposure_for_fidelity(const RgbaImage& hdr);

// The mean of two pictures of different seeds: RGB averaged, alpha the first's.
RgbaImage two_seed_mean(const RgbaImage& a, const RgbaImage& b);

// A two-seed mean's noise: sum over the mask's pixels and RGB of |a - b|^2 / 4, the variance of
// the mean (a squared error, in the units of squared_sum()).
double two_seed_noise(const RgbaImage& a, const RgbaImage& b, const std::vector<std::uint8_t>& mask);
// Sum over the mask's pixels and RGB of value^2: the reference's energy.
double squared_sum(const RgbaImage& image, const std::vector<std::uint8_t>& mask);
// A squared-error sum relative to the reference's energy as an RMSE: sqrt(sq / reference_sq).
double relative_rmse_of(double sq, double reference_sq);

// `a` against the reference `ref` over the mask's pixels. `ref_lab`: blurred_lab() of the
// reference tone-mapped at `ev` (the same for every comparison); `noise_sq_sum`: the squared
// error to remove (two_seed_noise() of the reference, plus that of `a` when it is a mean too).
FidelityMetrics compare(const RgbaImage& a, const RgbaImage& ref, const std::vector<Vec3d>& ref_lab,
                        const std::vector<std::uint8_t>& mask, float ev, double noise_sq_sum);

nlohmann::json metrics_json(const FidelityMetrics& m);

// |a - r| / r on luminance as a heat map (0 .. `scale` relative error), black off the mask.
Image8 heat_map(const RgbaImage& a, const RgbaImage& r, const std::vector<std::uint8_t>& mask, double scale);

// The signed difference a - r on the mask's pixels (0 elsewhere), alpha = the mask.
RgbaImage difference_image(const RgbaImage& a, const RgbaImage& r, const std::vector<std::uint8_t>& mask);

}  // namespace slf
