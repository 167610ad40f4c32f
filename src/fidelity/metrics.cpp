// The trust report's image metrics (metrics.h).
#include "slf/fidelity/metrics.h"

#include "slf/compress/metrics.h"
#include "slf/core/error.h"
#include "slf/fidelity/colour_difference.h"
#include "slf/render/tonemap.h"

#include <algorithm>
#include <cmath>

namespace slf {

std::vector<std::uint8_t> object_pixel_mask(const std::vector<std::uint8_t>& first_hit, const RgbaImage& render) {
    const int w = render.width, h = render.height;
    SLF_CHECK(first_hit.size() == static_cast<size_t>(w) * h, "one first-hit flag per pixel of the render");
    std::vector<std::uint8_t> m(static_cast<size_t>(w) * h, 0);
    auto ref_alpha = [&](int x, int y) { return first_hit[static_cast<size_t>(y) * w + x] ? 1.0f : 0.0f; };
    for (int y = 1; y + 1 < h; ++y)
        for (int x = 1; x + 1 < w; ++x) {
            const size_t i = static_cast<size_t>(y) * w + x;
            const bool inside = ref_alpha(x, y) > 0.5f && ref_alpha(x - 1, y) > 0.5f && ref_alpha(x + 1, y) > 0.5f &&
                                ref_alpha(x, y - 1) > 0.5f && ref_alpha(x, y + 1) > 0.5f;
            m[i] = inside && render.rgba[i * 4 + 3] > 0.999f ? 1 : 0;
        }
    return m;
}

Image8 tone_map_for_fidelity(const RgbaImage& hdr, float ev) {
    ToneMapSettings tm;
    tm.op = ToneMapper::Neutral;
    tm.exposure_ev = ev;
    tm.auto_exposure = false;
    return tone_map_image(hdr, tm);
}

float exposure_for_fidelity(const RgbaImage& hdr) {
    ToneMapSettings tm;
    tm.auto_exposure = true;
    return effective_exposure_ev(hdr, tm);
}

RgbaImage two_seed_mean(const RgbaImage& a, const RgbaImage& b) {
    SLF_CHECK(a.rgba.size() == b.rgba.size(), "two pictures of one size");
    RgbaImage mean = a;
    for (size_t i = 0; i < mean.rgba.size(); ++i)
        if (i % 4 != 3) mean.rgba[i] = 0.5f * (a.rgba[i] + b.rgba[i]);
    return mean;
}

double two_seed_noise(const RgbaImage& a, const RgbaImage& b, const std::vector<std::uint8_t>& mask) {
    SLF_CHECK(a.rgba.size() == mask.size() * 4 && b.rgba.size() == mask.size() * 4, "pictures of the mask's size");
    double sq = 0;
    for (size_t i = 0; i < mask.size(); ++i)
        if (mask[i])
            for (int c = 0; c < 3; ++c) {
                const double d = a.rgba[i * 4 + static_cast<size_t>(c)] - b.rgba[i * 4 + static_cast<size_t>(c)];
                sq += d * d / 4;
            }
    return sq;
}

double squared_sum(const RgbaImage& image, const std::vector<std::uint8_t>& mask) {
    SLF_CHECK(image.rgba.size() == mask.size() * 4, "a picture of the mask's size");
    double sq = 0;
    for (size_t i = 0; i < mask.size(); ++i)
        if (mask[i])
            for (int c = 0; c < 3; ++c)
                sq += double(image.rgba[i * 4 + static_cast<size_t>(c)]) * image.rgba[i * 4 + static_cast<size_t>(c)];
    return sq;
}

double relative_rmse_of(double sq, double reference_sq) { return std::sqrt(sq / std::max(reference_sq, 1e-30)); }

FidelityMetrics compare(const RgbaImage& a, const RgbaImage& ref, const std::vector<Vec3d>& ref_lab,
                        const std::vector<std::uint8_t>& mask, float ev, double noise_sq_sum) {
    SLF_CHECK(a.rgba.size() == mask.size() * 4 && ref.rgba.size() == mask.size() * 4 && ref_lab.size() == mask.size(),
              "pictures of the mask's size");
    FidelityMetrics m;
    Vec3d diff2 = Vec3d::Zero(), ref2 = Vec3d::Zero(), sum_a = Vec3d::Zero(), sum_r = Vec3d::Zero();
    for (size_t i = 0; i < mask.size(); ++i) {
        if (!mask[i]) continue;
        ++m.pixels;
        for (int c = 0; c < 3; ++c) {
            const double va = a.rgba[i * 4 + static_cast<size_t>(c)], vr = ref.rgba[i * 4 + static_cast<size_t>(c)];
            diff2[c] += (va - vr) * (va - vr);
            ref2[c] += vr * vr;
            sum_a[c] += va;
            sum_r[c] += vr;
        }
    }
    if (m.pixels == 0) return m;
    m.rel_rmse = std::sqrt(diff2.sum() / std::max(ref2.sum(), 1e-30));
    m.rel_rmse_denoised = std::sqrt(std::max(0.0, diff2.sum() - noise_sq_sum) / std::max(ref2.sum(), 1e-30));
    for (int c = 0; c < 3; ++c) {
        m.rel_rmse_rgb[c] = std::sqrt(diff2[c] / std::max(ref2[c], 1e-30));
        m.mean_ratio_rgb[c] = sum_a[c] / std::max(sum_r[c], 1e-30);
    }
    const std::vector<Vec3d> la = blurred_lab(tone_map_for_fidelity(a, ev));
    std::vector<double> de;
    for (size_t i = 0; i < mask.size(); ++i)
        if (mask[i]) de.push_back(delta_e_76(la[i], ref_lab[i]));
    double sum = 0;
    for (double d : de) sum += d;
    m.delta_e_mean = sum / static_cast<double>(de.size());
    std::sort(de.begin(), de.end());
    m.delta_e_p99 = de[std::min(de.size() - 1, static_cast<size_t>(0.99 * static_cast<double>(de.size())))];
    return m;
}

nlohmann::json metrics_json(const FidelityMetrics& m) {
    return {{"relative_rmse", m.rel_rmse},
            {"relative_rmse_noise_removed", m.rel_rmse_denoised},
            {"relative_rmse_rgb", {m.rel_rmse_rgb.x(), m.rel_rmse_rgb.y(), m.rel_rmse_rgb.z()}},
            {"mean_ratio_rgb", {m.mean_ratio_rgb.x(), m.mean_ratio_rgb.y(), m.mean_ratio_rgb.z()}},
            {"delta_e_mean", m.delta_e_mean},
            {"delta_e_p99", m.delta_e_p99},
            {"pixels", m.pixels}};
}

Image8 heat_map(const RgbaImage& a, const RgbaImage& r, const std::vector<std::uint8_t>& mask, double scale) {
    SLF_CHECK(a.rgba.size() == mask.size() * 4 && r.rgba.size() == mask.size() * 4, "pictures of the mask's size");
    Image8 img(r.width, r.height);
    for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x) {
            const size_t i = static_cast<size_t>(y) * r.width + x;
            if (!mask[i]) continue;
            auto lum = [&](const RgbaImage& im) {
                return 0.2126 * im.rgba[i * 4] + 0.7152 * im.rgba[i * 4 + 1] + 0.0722 * im.rgba[i * 4 + 2];
            };
            const double lr = lum(r), e = std::abs(lum(a) - lr) / std::max(lr, 1e-6);
            img.at(x, y) = heat_colour(static_cast<float>(std::min(1.0, e / scale)));
        }
    return img;
}

RgbaImage difference_image(const RgbaImage& a, const RgbaImage& r, const std::vector<std::uint8_t>& mask) {
    SLF_CHECK(a.rgba.size() == mask.size() * 4 && r.rgba.size() == mask.size() * 4, "pictures of the mask's size");
    RgbaImage diff = r;
    for (size_t i = 0; i < mask.size(); ++i)
        for (int c = 0; c < 4; ++c)
            diff.rgba[i * 4 + static_cast<size_t>(c)] = c == 3    ? float(mask[i])
                                                        : mask[i] ? a.rgba[i * 4 + static_cast<size_t>(c)] -
                                                                        r.rgba[i * 4 + static_cast<size_t>(c)]
                                                                  : 0.0f;
    return diff;
}

}  // namespace slf
