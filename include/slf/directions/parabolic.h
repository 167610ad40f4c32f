// Parabolic map of the upper hemisphere.
//
// W. Heidrich and H.-P. Seidel, 1998, "View-independent Environment Maps", Eurographics/SIGGRAPH
// Workshop on Graphics Hardware.
//
// Conventions (docs/conventions.md, "Parabolic map"): a local direction d = (x, y, z), z >= 0,
// maps to disk coordinates (s, t) = (x, y) / (1 + z) in the unit disk, and to map coordinates
// (u, v) = ((s + 1) / 2, (t + 1) / 2) in [0, 1]^2. Texel (i, j) of an n x n map covers
// u in [i/n, (i+1)/n], v in [j/n, (j+1)/n]; its centre is u = (i + 0.5)/n. Texels whose centre
// lies outside the disk hold the value of the rim direction (z = 0) nearest their centre, so
// that bilinear filtering near the horizon reads meaningful values.
#pragma once

#include "slf/core/math.h"

namespace slf::parabolic {

// Map coordinates (u, v) in [0, 1]^2 of a local direction with z >= -eps (z is clamped to 0).
Vec2f map_from_direction(const Vec3f& dir_local);

// Direction for map coordinates; points outside the disk are projected radially onto the rim.
Vec3f direction_from_map(const Vec2f& uv);

// True when map coordinates lie in the closed unit disk.
bool in_disk(const Vec2f& uv);

// Solid angle per unit map area, d omega / (du dv) = 16 / (1 + s^2 + t^2)^2 inside the disk.
float jacobian(const Vec2f& uv);

// Centre of texel (i, j) of an n x n map.
Vec2f texel_centre(int i, int j, int n);

}  // namespace slf::parabolic
