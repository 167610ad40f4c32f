// Real spherical harmonics (docs/conventions.md, "Spherical harmonics and wavelets").
//
// P.-P. Sloan, J. Kautz and J. Snyder, 2002, "Precomputed Radiance Transfer for Real-Time
// Rendering in Dynamic, Low-Frequency Lighting Environments", SIGGRAPH.
// R. Ramamoorthi and P. Hanrahan, 2001, "An Efficient Representation for Irradiance Environment
// Maps", SIGGRAPH.
//
// Conventions: order n means bands l = 0 .. n - 1, n^2 coefficients; coefficient index
// l * l + l + m (m = -l .. l). Orthonormal on the whole sphere (integral of Y_i Y_j = delta_ij);
// the associated Legendre functions carry the Condon-Shortley phase (-1)^m, so
//   Y_00 = 1 / (2 sqrt(pi)),  Y_1-1 = -sqrt(3 / (4 pi)) y,  Y_10 = sqrt(3 / (4 pi)) z,
//   Y_11 = -sqrt(3 / (4 pi)) x;
//   Y_lm = sqrt(2) K_lm P_l^m(cos theta) cos(m phi)          (m > 0)
//   Y_lm = sqrt(2) K_l|m| P_l^|m|(cos theta) sin(|m| phi)     (m < 0)
//   Y_l0 = K_l0 P_l^0(cos theta),  K_lm = sqrt((2l + 1) / (4 pi) (l - m)! / (l + m)!),
// with theta, phi of the local direction (frame.h). Functions on the hemisphere are projected
// as functions on the sphere that vanish below the horizon.
#pragma once

#include "slf/core/math.h"

#include <vector>

namespace slf::sh {

inline constexpr int kMaxOrder = 20;

constexpr int coefficient_count(int order) { return order * order; }
constexpr int index(int l, int m) { return l * l + l + m; }

// Writes the order^2 values Y_i(dir) (dir need not be normalised; it must not be zero).
void evaluate(int order, const Vec3d& dir, double* out);
std::vector<double> evaluate(int order, const Vec3d& dir);

}  // namespace slf::sh
