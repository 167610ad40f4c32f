// Tone mapping on the CPU; the formulas mirror shaders/tonemap_common.glsl.
//
// E. Reinhard, M. Stark, P. Shirley, J. Ferwerda 2002, "Photographic Tone Reproduction for
//   Digital Images", SIGGRAPH.
// K. Narkowicz 2015, "ACES Filmic Tone Mapping Curve".
// Khronos Group 2024, "PBR Neutral Tone Mapping" specification.
// T. Sobotka, AgX, minimal fitted form.
#include "slf/render/tonemap.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"

#include <algorithm>
#include <cmath>

namespace slf {

namespace {

using Mat3 = Eigen::Matrix3f;

// GLSL's mat3(...) constructor is column-major: these are the columns of the shader's matrices.
Mat3 column_major(const float (&v)[9]) {
    Mat3 m;
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) m(r, c) = v[c * 3 + r];
    return m;
}

const Mat3& agx_inset() {
    static const Mat3 m = column_major({0.842479062253094f, 0.0423282422610123f, 0.0423756549057051f, 0.0784335999999992f,
                                        0.878468636469772f, 0.0784336f, 0.0792237451477643f, 0.0791661274605434f, 0.879142973793104f});
    return m;
}
const Mat3& agx_outset() {
    static const Mat3 m = column_major({1.19687900512017f, -0.0528968517574562f, -0.0529716355144438f, -0.0980208811401368f,
                                        1.15190312990417f, -0.0980434501171241f, -0.0990297440797205f, -0.0989611768448433f,
                                        1.15107367264116f});
    return m;
}

float agx_contrast(float x) {
    const float x2 = x * x, x4 = x2 * x2;
    return 15.5f * x4 * x2 - 40.14f * x4 * x + 31.96f * x4 - 6.868f * x2 * x + 0.4298f * x2 + 0.1191f * x - 0.00232f;
}

Vec3f reinhard(const Vec3f& c, float white) {
    const float l = luminance(c);
    if (!(l > 0.0f)) return Vec3f::Zero();
    const float ld = l * (1.0f + l / (white * white)) / (1.0f + l);
    return c * (ld / l);
}

float aces(float x) {
    constexpr float a = 2.51f, b = 0.03f, c = 2.43f, d = 0.59f, e = 0.14f;
    return std::clamp((x * (a * x + b)) / (x * (c * x + d) + e), 0.0f, 1.0f);
}

Vec3f neutral(Vec3f color) {
    constexpr float kStart = 0.8f - 0.04f, kDesaturation = 0.15f;
    const float x = color.minCoeff();
    const float offset = x < 0.08f ? x - 6.25f * x * x : 0.04f;
    color.array() -= offset;
    const float peak = color.maxCoeff();
    if (peak < kStart) return color;
    constexpr float d = 1.0f - kStart;
    const float new_peak = 1.0f - d * d / (peak + d - kStart);
    color *= new_peak / peak;
    const float g = 1.0f - 1.0f / (kDesaturation * (peak - new_peak) + 1.0f);
    return color * (1.0f - g) + Vec3f::Constant(new_peak) * g;
}

Vec3f agx(const Vec3f& c) {
    constexpr float kMinEv = -12.47393f, kMaxEv = 4.026069f;
    Vec3f v = agx_inset() * c;
    for (int i = 0; i < 3; ++i) {
        float e = std::clamp(std::log2(std::max(v[i], 1e-10f)), kMinEv, kMaxEv);
        v[i] = agx_contrast((e - kMinEv) / (kMaxEv - kMinEv));
    }
    v = agx_outset() * v;
    for (int i = 0; i < 3; ++i) v[i] = std::pow(std::max(v[i], 0.0f), 2.2f);
    return v;
}

}  // namespace

ToneMapper parse_tone_mapper(const std::string& name, const std::string& where) {
    for (ToneMapper op : kAllToneMappers)
        if (to_string(op) == name) return op;
    throw Error(where, "clamp, reinhard, aces, neutral or agx", "'" + name + "'");
}

std::string to_string(ToneMapper op) {
    switch (op) {
    case ToneMapper::Clamp: return "clamp";
    case ToneMapper::Reinhard: return "reinhard";
    case ToneMapper::Aces: return "aces";
    case ToneMapper::Neutral: return "neutral";
    case ToneMapper::Agx: return "agx";
    }
    return "?";
}

Vec3f tone_map(ToneMapper op, const Vec3f& exposed, float white) {
    const Vec3f c = exposed.cwiseMax(0.0f);
    switch (op) {
    case ToneMapper::Clamp: return c.cwiseMin(1.0f);
    case ToneMapper::Reinhard: return reinhard(c, white);
    case ToneMapper::Aces: return {aces(c.x()), aces(c.y()), aces(c.z())};
    case ToneMapper::Neutral: return neutral(c);
    case ToneMapper::Agx: return agx(c);
    }
    return c;
}

double log_average_luminance(const RgbaImage& hdr) {
    double sum = 0;
    std::size_t count = 0;
    const std::size_t n = static_cast<std::size_t>(hdr.width) * hdr.height;
    for (std::size_t i = 0; i < n; ++i) {
        const float* p = &hdr.rgba[i * 4];
        if (!(p[3] > 0.5f) || !std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
        const float l = std::max(luminance({p[0], p[1], p[2]}), 0.0f);
        sum += std::log(static_cast<double>(kLogLuminanceEpsilon) + l);
        ++count;
    }
    return count ? std::exp(sum / static_cast<double>(count)) : 0.0;
}

float auto_exposure_ev(double log_average, float key) {
    return log_average > 0 ? static_cast<float>(std::log2(key / log_average)) : 0.0f;
}

float effective_exposure_ev(const RgbaImage& hdr, const ToneMapSettings& s) {
    return s.exposure_ev + (s.auto_exposure ? auto_exposure_ev(log_average_luminance(hdr), s.key) : 0.0f);
}

Image8 tone_map_image(const RgbaImage& hdr, const ToneMapSettings& s) {
    const float scale = std::exp2(effective_exposure_ev(hdr, s));
    Image8 out(hdr.width, hdr.height);
    parallel_for(static_cast<std::size_t>(hdr.height), 16, [&](std::size_t y0, std::size_t y1) {
        for (std::size_t y = y0; y < y1; ++y)
            for (int x = 0; x < hdr.width; ++x) {
                const float* p = &hdr.rgba[(y * static_cast<std::size_t>(hdr.width) + static_cast<std::size_t>(x)) * 4];
                Vec3f c(p[0], p[1], p[2]);
                for (int i = 0; i < 3; ++i)
                    if (!std::isfinite(c[i])) c[i] = 0.0f;
                const Vec3f d = tone_map(s.op, c * scale, s.white);
                out.at(x, static_cast<int>(y)) = {encode_srgb8(d.x()), encode_srgb8(d.y()), encode_srgb8(d.z())};
            }
    });
    return out;
}

}  // namespace slf
