// Haar wavelets on a hemisphere parameterisation (docs/conventions.md, "Spherical harmonics and
// wavelets").
//
// R. Ng, R. Ramamoorthi and P. Hanrahan, 2003, "All-Frequency Shadows Using Non-linear Wavelet
// Lighting Approximation", SIGGRAPH. A. Haar, 1910. M. Girardi and W. Sweldens, 1997, "A New
// Class of Unbalanced Haar Wavelets that Form an Unconditional Basis for Lp on General Measure
// Spaces", J. Fourier Analysis and Applications. P. Shirley and K. Chiu, 1997, "A Low Distortion
// Map Between Disk and Square".
//
// Parameterisation: the hemisphere maps to the unit square by an equal-area map -- Lambert's
// azimuthal projection to the unit disk (r = sqrt(1 - z)) followed by the Shirley-Chiu
// concentric map to [0, 1]^2 -- so equal areas of the square are equal solid angles (2 pi per
// unit area).
//
// Basis: the directions of a DirectionSet are the leaves of a binary tree that halves the square
// recursively, alternating u and v, at the median of its directions (a kd-tree; on a regular
// grid this is the standard non-standard 2D Haar decomposition). Each leaf d is the piecewise-
// constant function of its cell with mass solid_angle(d); merging two cells A and B of masses
// mA, mB is the orthogonal 2 x 2 rotation
//   scaling = c sA + s sB,  wavelet = s sA - c sB,  c = sqrt(mA / (mA + mB)), s = sqrt(mB / (mA + mB))
// (the unbalanced Haar wavelet of Girardi and Sweldens). The transform of x_d = f_d
// sqrt(solid_angle(d)) is orthogonal, so the dot product of two transformed functions is
// exactly their quadrature integral sum_d f_d g_d solid_angle(d): keeping every coefficient
// reproduces naive quadrature, keeping the largest k approximates it. Coefficient 0 is the root
// scaling coefficient; wavelets follow coarse to fine (breadth-first).
#pragma once

#include "slf/directions/direction_set.h"

#include <cstdint>
#include <vector>

namespace slf {

// Equal-area map between the upper hemisphere and [0, 1]^2 (see above).
Vec2f equal_area_square_from_direction(const Vec3f& dir_local);
Vec3f direction_from_equal_area_square(const Vec2f& uv);

class HemisphereHaar {
public:
    explicit HemisphereHaar(const DirectionSet& set);

    std::size_t size() const { return m_size; }

    // in[d * stride] = f_d (the function's value per direction of the set); out[j] for j < size().
    void forward(const float* in, std::size_t stride, float* out) const;
    // The inverse: values f_d from coefficients (out[d * stride] = f_d).
    void inverse(const float* coefficients, float* out, std::size_t stride) const;

private:
    struct Merge {
        std::uint32_t a, b;     // slots: a receives the scaling coefficient
        std::uint32_t wavelet;  // output index of the wavelet coefficient
        float c, s;             // rotation
    };
    std::size_t m_size = 0;
    std::vector<float> m_sqrt_mass;          // per direction
    std::vector<std::uint32_t> m_leaf_slot;  // direction -> slot
    std::vector<Merge> m_merges;             // bottom-up order
    std::uint32_t m_root_slot = 0;
};

}  // namespace slf
