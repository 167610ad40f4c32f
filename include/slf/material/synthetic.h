// Synthetic BTFs rendered from micro-geometry, with the effects measured BTFs show: a periodic
// height field with spatially varying albedo and roughness, each micro-surface point reflecting
// with a Lambert + GGX microfacet BRDF (analytic.h), rendered per (light, view) pair by ray
// marching the height field: the view ray finds the visible micro-surface point (masking and
// parallax -- the slices shift with the view), a second march towards the light decides whether
// it is lit (self-shadowing). The apparent BRDF is the radiance seen at the texel divided by the
// irradiance the light gives a plane facing it:
//   f*(x, wi, wo) = f_r(p; wi, wo) * max(0, n(p) . wi) * visible(p, wi),  p = hit(x, wo),
// averaged over kSuperSamples sub-texel view rays (the camera pixel footprint).
//
// J. Dana et al. 1999 and G. Mueller et al. 2005 (btf.h) for what a BTF holds; height-field ray
// marching after F. Policarpo, M. Oliveira and J. Comba 2005, "Real-Time Relief Mapping on
// Arbitrary Polygonal Surfaces".
//
// Presets (name -> look):
//   leather-light  light-coloured synthetic leather (the paper's seat cushion): cellular grain,
//                  pores darker, moderately rough dielectric
//   fabric         plain-woven cloth: over/under warp and weft threads of two colours, rough
//   brushed-metal  aluminium brushed along the tile's u axis: fine anisotropic grooves,
//                  conductor (Fresnel colour, no diffuse), fairly smooth
//   lambert:A | lambert:R,G,B   degenerate: analytic Lambert
//   ggx:ALPHA[:A|R,G,B]         degenerate: analytic Lambert + GGX (diffuse default 0.5)
#pragma once

#include "slf/material/btf.h"

#include <cstdint>
#include <string>
#include <vector>

namespace slf {

struct MicroGeometry {
    int size = 0;                // size x size samples over one tile (periodic)
    float depth = 0;             // height field amplitude, in tile widths
    std::vector<float> height;   // in [0, 1], scaled by depth
    std::vector<Vec3f> diffuse;  // Lambert albedo per sample
    std::vector<Vec3f> f0;       // Fresnel reflectance at normal incidence per sample
    std::vector<float> alpha;    // GGX roughness per sample

    float height_at(float u, float v) const;       // bilinear, periodic, in tile widths
    Vec3f normal_at(float u, float v) const;       // from central differences
    std::size_t index_at(float u, float v) const;  // nearest sample
};

struct SyntheticBtfOptions {
    int size = 64;  // spatial texels per tile side
    DirectionSet lights = DirectionSet::ubo81();
    DirectionSet views = DirectionSet::ubo81();
    std::uint64_t seed = 1;
    static constexpr int kSuperSamples = 2;   // per texel side
    static constexpr int kMicroPerTexel = 2;  // micro-geometry samples per texel side
};

// The names `make_synthetic_btf` accepts (without the lambert/ggx parameter forms).
std::vector<std::string> synthetic_presets();

// The micro-geometry of a preset at `size` samples per tile side.
MicroGeometry make_micro_geometry(const std::string& preset, int size, std::uint64_t seed);

// Renders `geometry` into a BTF (see above).
Btf render_btf(const MicroGeometry& geometry, const SyntheticBtfOptions& options);

// A preset by name (see above); throws slf::Error(where, ...) for an unknown name.
Btf make_synthetic_btf(const std::string& preset, const SyntheticBtfOptions& options, const std::string& where = "preset");

}  // namespace slf
