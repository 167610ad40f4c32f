#include "slf/directions/parabolic.h"

#include <algorithm>
#include <cmath>

namespace slf::parabolic {

Vec2f map_from_direction(const Vec3f& d) {
    float z = std::max(d.z(), 0.0f);
    float s = d.x() / (1.0f + z);
    float t = d.y() / (1.0f + z);
    return {0.5f * (s + 1.0f), 0.5f * (t + 1.0f)};
}

Vec3f direction_from_map(const Vec2f& uv) {
    float s = 2.0f * uv.x() - 1.0f;
    float t = 2.0f * uv.y() - 1.0f;
    float r2 = s * s + t * t;
    if (r2 > 1.0f) {
        float r = std::sqrt(r2);
        return {s / r, t / r, 0.0f};
    }
    float k = 1.0f / (1.0f + r2);
    return Vec3f(2.0f * s * k, 2.0f * t * k, (1.0f - r2) * k).normalized();
}

bool in_disk(const Vec2f& uv) {
    float s = 2.0f * uv.x() - 1.0f;
    float t = 2.0f * uv.y() - 1.0f;
    return s * s + t * t <= 1.0f;
}

float jacobian(const Vec2f& uv) {
    float s = 2.0f * uv.x() - 1.0f;
    float t = 2.0f * uv.y() - 1.0f;
    float r2 = s * s + t * t;
    if (r2 > 1.0f) return 0.0f;
    // d omega / (ds dt) = 4 / (1 + r^2)^2 and ds dt = 4 du dv.
    return 16.0f / ((1.0f + r2) * (1.0f + r2));
}

Vec2f texel_centre(int i, int j, int n) {
    return {(static_cast<float>(i) + 0.5f) / static_cast<float>(n), (static_cast<float>(j) + 0.5f) / static_cast<float>(n)};
}

}  // namespace slf::parabolic
