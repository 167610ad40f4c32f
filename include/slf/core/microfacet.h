// GGX microfacet terms in the local frame (z = normal), shared by the synthetic SLF, the path
// tracer's materials and the analytic BTFs. `alpha` is the GGX roughness.
//
// B. Walter, S. Marschner, H. Li, K. Torrance 2007, "Microfacet Models for Refraction through
// Rough Surfaces", EGSR (the GGX distribution); E. Heitz 2014, "Understanding the
// Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT 3(2) (height-correlated Smith).
#pragma once

#include "slf/core/math.h"

#include <cmath>

namespace slf {

// The GGX normal distribution D for a half vector at cos(theta_h) = cos_h.
inline float ggx_ndf(float cos_h, float alpha) {
    const float a2 = alpha * alpha;
    const float d = cos_h * cos_h * (a2 - 1.0f) + 1.0f;
    return a2 / (kPi * d * d);
}

// Height-correlated Smith visibility V = G2 / (4 (n.l)(n.v)), finite at n.v = 0.
inline float ggx_visibility(float n_dot_v, float n_dot_l, float alpha) {
    const float a2 = alpha * alpha;
    const float gv = n_dot_l * std::sqrt(n_dot_v * n_dot_v * (1.0f - a2) + a2);
    const float gl = n_dot_v * std::sqrt(n_dot_l * n_dot_l * (1.0f - a2) + a2);
    return 0.5f / (gv + gl);
}

}  // namespace slf
