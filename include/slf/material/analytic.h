// Analytic BRDFs and the degenerate (spatially uniform) BTFs made from them, for tests and as
// reference materials.
//
//   Lambert: f* = albedo / pi * cos theta_i exactly, on every light set. Light interpolation
//            (Resampler::Weighting::Cosine) keeps it exact at any direction, and the cosine
//            quadrature weights (DirectionSet::cosine_quadrature_weight) integrate it to the albedo.
//   GGX:     f* = [albedo / pi + D_GGX(h) G2_Smith(wi, wo) F_Schlick(wi . h) / (4 cos_i cos_o)]
//            * cos theta_i, F0 = kDielectricF0 (B. Walter, S. Marschner, H. Li, K. Torrance 2007,
//            "Microfacet Models for Refraction through Rough Surfaces"; E. Heitz 2014,
//            "Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs").
#pragma once

#include "slf/material/btf.h"

namespace slf {

inline constexpr float kDielectricF0 = 0.04f;

// Microfacet pieces, all in the local frame (z = normal). `alpha` is the GGX roughness.
float ggx_d(const Vec3f& h, float alpha);
float smith_lambda(const Vec3f& w, float alpha);
// Height-correlated masking-shadowing G2 (Heitz 2014, eq. 99).
float smith_g2(const Vec3f& wi, const Vec3f& wo, float alpha);
Vec3f schlick_fresnel(const Vec3f& f0, float cos_theta);

// The BRDF f_r (no cosine) of a Lambert + GGX layer: diffuse albedo plus a specular lobe with
// Fresnel reflectance f0 (metals: f0 = colour, diffuse 0). Zero below either horizon.
Vec3f microfacet_brdf(const Vec3f& wi, const Vec3f& wo, const Vec3f& diffuse, const Vec3f& f0, float alpha);

// Degenerate BTFs: `size` x `size` identical texels.
Btf make_lambert_btf(const Vec3f& albedo, const DirectionSet& lights, const DirectionSet& views, int size = 1);
Btf make_ggx_btf(const Vec3f& diffuse, float alpha, const DirectionSet& lights, const DirectionSet& views, int size = 1);

}  // namespace slf
