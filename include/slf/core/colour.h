// Colour helpers shared by the modules: Rec. 709 luminance of linear RGB and the sRGB transfer
// function (IEC 61966-2-1). The shaders have their own copies (shaders/tonemap_common.glsl).
#pragma once

#include "slf/core/math.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace slf {

// ITU-R BT.709 luminance of a linear colour.
inline float luminance(const Vec3f& linear) { return 0.2126f * linear.x() + 0.7152f * linear.y() + 0.0722f * linear.z(); }

// The sRGB transfer function inverted: an encoded value, clamped to [0, 1], to linear.
inline float srgb_to_linear(float encoded) {
    const float v = std::clamp(encoded, 0.0f, 1.0f);
    return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}
// The same in double precision (colour-difference metrics).
inline double srgb_to_linear(double encoded) {
    const double v = std::clamp(encoded, 0.0, 1.0);
    return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

// Linear values of the 256 8-bit sRGB codes (srgb_to_linear(code / 255)), computed once.
inline const std::array<float, 256>& srgb8_to_linear_table() {
    static const std::array<float, 256> table = [] {
        std::array<float, 256> t{};
        for (int i = 0; i < 256; ++i) t[static_cast<std::size_t>(i)] = srgb_to_linear(static_cast<float>(i) / 255.0f);
        return t;
    }();
    return table;
}

}  // namespace slf
