// sRGB -> CIELAB, the binomial blur and CIE76 Delta E (references in the header).
#include "slf/fidelity/colour_difference.h"

#include "slf/core/colour.h"
#include "slf/core/error.h"

#include <algorithm>
#include <cmath>

namespace slf {

Vec3d srgb_to_lab(const Rgb8& colour) {
    auto lin = [](std::uint8_t v) { return srgb_to_linear(v / 255.0); };
    const double r = lin(colour.r), g = lin(colour.g), b = lin(colour.b);
    const double x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047, y = 0.2126 * r + 0.7152 * g + 0.0722 * b,
                 z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
    auto f = [](double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116; };
    return {116 * f(y) - 16, 500 * (f(x) - f(y)), 200 * (f(y) - f(z))};
}

std::vector<Vec3d> lab_image(const Image8& image) {
    const int w = image.width(), h = image.height();
    std::vector<Vec3d> lab(static_cast<size_t>(w) * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) lab[static_cast<size_t>(y) * w + x] = srgb_to_lab(image.at(x, y));
    return lab;
}

std::vector<Vec3d> binomial_blur_3x3(const std::vector<Vec3d>& values, int width, int height) {
    SLF_CHECK(values.size() == static_cast<size_t>(width) * height, "one value per pixel");
    const int w = width, h = height;
    std::vector<Vec3d> out(values.size());
    const double k[3] = {0.25, 0.5, 0.25};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            Vec3d s = Vec3d::Zero();
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const int xx = std::clamp(x + dx, 0, w - 1), yy = std::clamp(y + dy, 0, h - 1);
                    s += k[dx + 1] * k[dy + 1] * values[static_cast<size_t>(yy) * w + xx];
                }
            out[static_cast<size_t>(y) * w + x] = s;
        }
    return out;
}

std::vector<Vec3d> blurred_lab(const Image8& image) { return binomial_blur_3x3(lab_image(image), image.width(), image.height()); }

}  // namespace slf
