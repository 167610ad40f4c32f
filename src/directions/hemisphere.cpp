#include "slf/directions/hemisphere.h"

#include "slf/core/parallel.h"

#include <algorithm>
#include <cmath>

namespace slf {

std::vector<Vec3f> fibonacci_hemisphere(int n) {
    std::vector<Vec3f> dirs(static_cast<size_t>(n));
    const double golden_angle = kPiD * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
        double z = 1.0 - (i + 0.5) / n;
        double r = std::sqrt(std::max(0.0, 1.0 - z * z));
        double phi = golden_angle * i;
        dirs[static_cast<size_t>(i)] = Vec3f(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)),
                                             static_cast<float>(z));
    }
    return dirs;
}

std::vector<std::uint32_t> nearest_directions(const std::vector<Vec3f>& points, const std::vector<Vec3f>& directions) {
    std::vector<std::uint32_t> nearest(points.size());
    const std::size_t count = directions.size();
    parallel_for(points.size(), 4096, [&](size_t begin, size_t end) {
        for (size_t p = begin; p < end; ++p) {
            float best = -2;
            std::uint32_t best_k = 0;
            for (size_t k = 0; k < count; ++k) {
                float c = points[p].dot(directions[k]);
                if (c > best) best = c, best_k = static_cast<std::uint32_t>(k);
            }
            nearest[p] = best_k;
        }
    });
    return nearest;
}

}  // namespace slf
