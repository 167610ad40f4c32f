#include "slf/generate/synthetic_incoming.h"

#include "slf/core/parallel.h"
#include "slf/directions/frame.h"

#include <cmath>

namespace slf {

SurfaceLightField make_synthetic_incoming(int width, int height, const DirectionSet& directions) {
    SurfaceLightField li(width, height, directions);
    const std::size_t d_count = directions.size();
    parallel_for(li.texel_count(), 64, [&](std::size_t b, std::size_t e) {
        for (std::size_t t = b; t < e; ++t) {
            const float u = (static_cast<float>(t % width) + 0.5f) / width, v = (static_cast<float>(t / width) + 0.5f) / height;
            const Vec3f lamp1 = direction_from_angles(0.35f + 0.5f * u, 2 * kPi * (0.1f + 0.3f * v));
            const Vec3f lamp2 = direction_from_angles(1.0f - 0.4f * v, 2 * kPi * (0.6f + 0.25f * u));
            const float window_phi = 2 * kPi * (0.35f + 0.2f * u + 0.1f * v);
            const float wedge_phi = 2 * kPi * (0.8f - 0.3f * v);
            for (std::size_t d = 0; d < d_count; ++d) {
                const Vec3f& w = directions.direction(d);
                const float theta = theta_of(w), phi = phi_of(w);
                Vec3f L = Vec3f(0.08f, 0.09f, 0.12f) * (0.5f + w.z());
                const float g1 = std::exp((w.dot(lamp1) - 1) / (kLobeWidth * kLobeWidth));
                const float g2 = std::exp((w.dot(lamp2) - 1) / (kLobeWidth * kLobeWidth));
                L += Vec3f(9.0f, 8.0f, 6.5f) * g1 + Vec3f(3.0f, 3.5f, 4.5f) * g2;
                float dphi = std::remainder(phi - window_phi, 2 * kPi);
                if (std::abs(dphi) < 0.35f && theta > 0.5f && theta < 1.05f) L += Vec3f(1.6f, 1.6f, 1.5f);
                float dwedge = std::remainder(phi - wedge_phi, 2 * kPi);
                if (std::abs(dwedge) < 0.6f && theta > 1.15f) L = Vec3f::Zero();
                li.set_radiance(t, d, L);
            }
        }
    });
    return li;
}

SurfaceLightField make_uniform_incoming(int width, int height, const DirectionSet& directions, const Vec3f& radiance) {
    SurfaceLightField li(width, height, directions);
    for (std::size_t t = 0; t < li.texel_count(); ++t)
        for (std::size_t d = 0; d < directions.size(); ++d) li.set_radiance(t, d, radiance);
    return li;
}

}  // namespace slf
