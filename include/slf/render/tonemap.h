// Tone mapping: exposure (EV, or automatic from the log-average luminance), an operator, sRGB.
// The CPU functions here and the GLSL in shaders/tonemap_common.glsl are the same formulas
// (tests compare both against reference values).
//
// E. Reinhard, M. Stark, P. Shirley, J. Ferwerda 2002, "Photographic Tone Reproduction for
//   Digital Images", SIGGRAPH (key value, log-average luminance, extended operator eq. 4).
// K. Narkowicz 2015, "ACES Filmic Tone Mapping Curve" (fitted RRT + ODT).
// Khronos Group 2024, "PBR Neutral Tone Mapping" specification (E. Lalish).
// T. Sobotka, AgX (2022-2023), in the minimal fitted form used by Blender / three.js.
#pragma once

#include "slf/core/colour.h"
#include "slf/core/image.h"
#include "slf/core/math.h"
#include "slf/slf/exr_io.h"

#include <string>

namespace slf {

enum class ToneMapper { Clamp = 0, Reinhard = 1, Aces = 2, Neutral = 3, Agx = 4 };
ToneMapper parse_tone_mapper(const std::string& name, const std::string& where);
std::string to_string(ToneMapper op);
inline constexpr ToneMapper kAllToneMappers[] = {ToneMapper::Clamp, ToneMapper::Reinhard, ToneMapper::Aces, ToneMapper::Neutral,
                                                 ToneMapper::Agx};

struct ToneMapSettings {
    ToneMapper op = ToneMapper::Neutral;
    float exposure_ev = 0.0f;    // added to the automatic exposure when that is on
    bool auto_exposure = false;  // EV = log2(key / log-average luminance)
    float key = 0.18f;           // Reinhard's middle grey
    float white = 4.0f;          // Reinhard extended: smallest exposed luminance mapped to white
};

// Offset inside the log of the log-average, so that black pixels stay finite.
inline constexpr float kLogLuminanceEpsilon = 1e-4f;

// The operator on exposed linear RGB; returns display-linear RGB (encode with encode_srgb8).
Vec3f tone_map(ToneMapper op, const Vec3f& exposed, float white);

// exp(mean(log(eps + L))) over pixels with alpha > 0.5 and finite values; 0 when there are none.
double log_average_luminance(const RgbaImage& hdr);
// EV that maps the log-average luminance to `key` (0 for an empty image).
float auto_exposure_ev(double log_average, float key);
// The exposure the pass applies: settings.exposure_ev (+ the automatic one).
float effective_exposure_ev(const RgbaImage& hdr, const ToneMapSettings& settings);

// The whole pass on the CPU (rows as in `hdr`).
Image8 tone_map_image(const RgbaImage& hdr, const ToneMapSettings& settings);

}  // namespace slf
