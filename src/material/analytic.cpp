// B. Walter, S. Marschner, H. Li and K. Torrance, 2007, "Microfacet Models for Refraction
// through Rough Surfaces", EGSR. E. Heitz, 2014, "Understanding the Masking-Shadowing Function in
// Microfacet-Based BRDFs", JCGT 3(2). C. Schlick, 1994, "An Inexpensive BRDF Model for
// Physically-based Rendering", Computer Graphics Forum 13(3).
#include "slf/material/analytic.h"

#include "slf/core/error.h"
#include "slf/core/microfacet.h"

#include <algorithm>
#include <cmath>

namespace slf {

namespace {
constexpr float kMinAlpha = 1e-3f;
}

float ggx_d(const Vec3f& h, float alpha) {
    if (h.z() <= 0) return 0;
    return ggx_ndf(h.z(), std::max(alpha, kMinAlpha));
}

float smith_lambda(const Vec3f& w, float alpha) {
    const float c = std::max(w.z(), 1e-6f);
    const float t2 = std::max(0.0f, 1 - c * c) / (c * c);
    const float a = std::max(alpha, kMinAlpha);
    return 0.5f * (std::sqrt(1 + a * a * t2) - 1);
}

float smith_g2(const Vec3f& wi, const Vec3f& wo, float alpha) {
    if (wi.z() <= 0 || wo.z() <= 0) return 0;
    return 1.0f / (1 + smith_lambda(wi, alpha) + smith_lambda(wo, alpha));
}

Vec3f schlick_fresnel(const Vec3f& f0, float cos_theta) {
    const float m = std::pow(1 - std::clamp(cos_theta, 0.0f, 1.0f), 5.0f);
    return f0 + (Vec3f::Ones() - f0) * m;
}

Vec3f microfacet_brdf(const Vec3f& wi, const Vec3f& wo, const Vec3f& diffuse, const Vec3f& f0, float alpha) {
    if (wi.z() <= 0 || wo.z() <= 0) return Vec3f::Zero();
    Vec3f f = diffuse / kPi;
    Vec3f h = wi + wo;
    if (h.squaredNorm() > 0) {
        h.normalize();
        const float spec = ggx_d(h, alpha) * smith_g2(wi, wo, alpha) / (4 * wi.z() * wo.z());
        f += spec * schlick_fresnel(f0, wi.dot(h));
    }
    return f;
}

Btf make_lambert_btf(const Vec3f& albedo, const DirectionSet& lights, const DirectionSet& views, int size) {
    Btf btf(size, size, lights, views);
    btf.set_name(fmt::format("lambert:{},{},{}", albedo.x(), albedo.y(), albedo.z()));
    // Exactly rho / pi cos theta_i: no renormalisation by the set's discrete cosine sum. Light
    // interpolation (Resampler::Weighting::Cosine) keeps it exact between the measured rings, and
    // cosine_quadrature_weight() integrates it to rho on every set.
    for (std::size_t s = 0; s < btf.texel_count(); ++s)
        for (std::size_t v = 0; v < views.size(); ++v)
            for (std::size_t l = 0; l < lights.size(); ++l)
                btf.set_value(s, l, v, albedo * (std::max(0.0f, lights.direction(l).z()) / kPi));
    return btf;
}

Btf make_ggx_btf(const Vec3f& diffuse, float alpha, const DirectionSet& lights, const DirectionSet& views, int size) {
    Btf btf(size, size, lights, views);
    btf.set_name(fmt::format("ggx:{}:{},{},{}", alpha, diffuse.x(), diffuse.y(), diffuse.z()));
    const Vec3f f0 = Vec3f::Constant(kDielectricF0);
    for (std::size_t v = 0; v < views.size(); ++v)
        for (std::size_t l = 0; l < lights.size(); ++l) {
            const Vec3f& wi = lights.direction(l);
            const Vec3f& wo = views.direction(v);
            const Vec3f f = microfacet_brdf(wi, wo, diffuse, f0, alpha) * std::max(0.0f, wi.z());
            for (std::size_t s = 0; s < btf.texel_count(); ++s) btf.set_value(s, l, v, f);
        }
    return btf;
}

}  // namespace slf
