// Point sets and tables of the hemisphere shared by the direction sets (direction_set.h) and the
// bake's direction cells (bake/direction_cells.h).
#pragma once

#include "slf/core/math.h"

#include <cstdint>
#include <vector>

namespace slf {

// The Bonn BTF Database's UBO2003 sampling (DirectionSet::ubo81): 81 directions on 6 rings at
// polar angles kUbo81ThetaDeg, kUbo81Count directions each, evenly in azimuth from phi = 0; ring
// r's cell spans polar angles [kUbo81BoundDeg[r], kUbo81BoundDeg[r + 1]].
inline constexpr int kUbo81Rings = 6;
inline constexpr int kUbo81ThetaDeg[kUbo81Rings] = {0, 15, 30, 45, 60, 75};
inline constexpr int kUbo81Count[kUbo81Rings] = {1, 6, 12, 18, 20, 24};
inline constexpr double kUbo81BoundDeg[kUbo81Rings + 1] = {0, 7.5, 22.5, 37.5, 52.5, 67.5, 90};

// n directions of the upper hemisphere on a Fibonacci spiral, each with an equal share of the
// solid angle: uniform:N's set, and the dense sets that measure spherical Voronoi cells.
std::vector<Vec3f> fibonacci_hemisphere(int n);

// For each point, the index of the nearest of `directions` (the largest dot product, the first
// one on ties): the spherical Voronoi cell the point lies in. Parallel, the same for any thread
// count.
std::vector<std::uint32_t> nearest_directions(const std::vector<Vec3f>& points, const std::vector<Vec3f>& directions);

}  // namespace slf
