// Lightmaps of a surface light field for renderers that know no SLF (the glTF export,
// `slf export --dilate`): per texel the view-averaged radiance and the view-dependent part as
// L1 spherical harmonics, and gutter filling (docs/file-formats.md, "glTF export").
//
// View average: E(t) = (1 / pi) * integral over the view hemisphere of L(t, w) cos(theta) dw,
// the radiance a Lambertian surface of the same exitance would show from every side. By
// quadrature over the SLF's view directions d with weights w_d = cos(theta_d) *
// DirectionSet::cosine_quadrature_weight(d) (the cosine integral of d's cell), normalised to
// sum 1 (a constant is exact).
//
// L1 spherical harmonics (docs/conventions.md, "Spherical harmonics"; Y_00, Y_1-1, Y_10, Y_11
// with the Condon-Shortley phase, in the texel's local frame t, b, n): the coefficients c
// minimise the hemisphere's least-squares error sum_d omega_d (L_d - sum_i c_i Y_i(d))^2 over the
// in-domain view directions (solid angles omega_d): c = G^-1 Y^T W L with G = Y^T W Y. A field in
// the span (a + b . w) is recovered exactly; L(w) ~ sum_i c_i Y_i(w) holds for w.z >= 0 only.
//
// S. J. Gortler, R. Grzeszczuk, R. Szeliski, M. F. Cohen 1996, "The Lumigraph" (push-pull).
// P.-P. Sloan 2008, "Stupid Spherical Harmonics (SH) Tricks" (L1 lightmaps).
#pragma once

#include "slf/compress/compressed_slf.h"
#include "slf/directions/direction_set.h"

#include <array>
#include <cstdint>
#include <vector>

namespace slf {

inline constexpr int kLightmapShCoefficients = 4;  // L1: Y_00, Y_1-1, Y_10, Y_11

// Linear maps from a texel's D x 3 values (direction-major, RGB) to its view average and its
// L1 coefficients, for one direction set.
class ViewProjection {
public:
    explicit ViewProjection(const DirectionSet& directions);
    std::size_t direction_count() const { return m_mean.size(); }
    // values: D * 3; mean_rgb: 3; sh_rgb: 4 * 3 (coefficient-major: sh_rgb[i * 3 + ch]).
    void project(const float* values, float* mean_rgb, float* sh_rgb) const;
    const std::vector<double>& mean_weights() const { return m_mean; }

private:
    std::vector<double> m_mean;                                     // D, sums to 1
    std::array<std::vector<double>, kLightmapShCoefficients> m_sh;  // 4 x D
};

struct BakedLightmap {
    int width = 0, height = 0;
    std::vector<std::uint8_t> valid;  // W * H: the level's valid texels
    std::vector<float> mean;          // W * H * 3, linear RGB radiance (W sr^-1 m^-2)
    std::vector<float> sh;            // W * H * 12: sh[(t * 4 + i) * 3 + ch]
    // Over the valid texels: the largest channel of the mean, and the mean of the mean (RGB).
    float mean_max() const;
    Vec3f mean_average() const;
};

// The lightmap of level `level` of a compressed SLF: every valid texel reconstructed (the
// compress module's reconstruction) and projected; invalid texels 0. With `fill_gutters`, every
// invalid texel is then filled from the valid ones (fill_invalid_texels), so that bilinear and
// mip-mapped lookups at chart borders never blend in black. `added`: radiance added to every
// direction of every valid texel first (a planar mirror's fraction x its mean reflected radiance,
// which its SLF leaves to the renderers).
BakedLightmap bake_lightmap(const CompressedSlf& slfc, int level = 0, bool fill_gutters = true, const Vec3f& added = Vec3f::Zero());

// Fills every texel whose valid flag is 0: first kGutterTexels + 2 rings of 8-neighbour averages
// (dilate_gutter, as the compressor's levels), then push-pull over a pyramid of 2 x 2 weighted
// means for the rest (Gortler et al. 1996). data: W * H * channels floats, texel-major. Valid
// texels are unchanged. Without any valid texel the data stays as it is.
void fill_invalid_texels(float* data, std::size_t channels, int width, int height, const std::vector<std::uint8_t>& valid);

}  // namespace slf
