// Bidirectional texture functions (BTFs): the material's own tile of spatial texels x light
// directions x view directions x RGB, stored as the apparent BRDF f*(x, wi, wo) that measured
// BTFs hold -- foreshortening (cos theta_i) and meso-scale shadowing, masking and parallax
// included -- so that outgoing radiance is Lo(x, wo) = integral f*(x, wi, wo) Li(x, wi) dwi.
//
// G. Mueller, J. Meseth, M. Sattler, R. Sarlette and R. Klein, 2005, "Acquisition, Synthesis and
// Rendering of Bidirectional Texture Functions", Computer Graphics Forum 24(1).
// K. J. Dana, B. van Ginneken, S. K. Nayar and J. J. Koenderink, 1999, "Reflectance and Texture
// of Real-World Surfaces", ACM Transactions on Graphics 18(1).
//
// Directions are local to the material tile (docs/conventions.md, "Local frame": x along +u of
// the tile, z the macro normal). Storage is spatial-texel-major, then view, then light, RGB
// innermost, so the light vector of one (texel, view) pair -- what generation integrates -- is
// contiguous:
//   value(s, l, v, c) = data()[((s * V + v) * L + l) * 3 + c],  s = y * width + x.
// Tile texel (x, y) covers tile coordinates [x/W, (x+1)/W] x [y/H, (y+1)/H]; the tile repeats.
#pragma once

#include "slf/directions/direction_set.h"

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace slf {

class Btf {
public:
    static constexpr int kChannels = 3;

    Btf() = default;
    // Zero-valued BTF.
    Btf(int width, int height, DirectionSet lights, DirectionSet views);

    int width() const { return m_width; }
    int height() const { return m_height; }
    std::size_t texel_count() const { return static_cast<std::size_t>(m_width) * m_height; }
    const DirectionSet& lights() const { return m_lights; }
    const DirectionSet& views() const { return m_views; }
    std::size_t light_count() const { return m_lights.size(); }
    std::size_t view_count() const { return m_views.size(); }
    std::size_t value_count() const { return texel_count() * view_count() * light_count() * kChannels; }

    // Free-form name (the preset, or the imported folder) and description; stored in the file.
    const std::string& name() const { return m_name; }
    void set_name(std::string name) { m_name = std::move(name); }

    float* data() { return m_data.get(); }
    const float* data() const { return m_data.get(); }
    // The L * 3 floats of (texel s, view v): light-major, RGB innermost.
    float* slice(std::size_t s, std::size_t v) { return m_data.get() + (s * view_count() + v) * light_count() * kChannels; }
    const float* slice(std::size_t s, std::size_t v) const { return m_data.get() + (s * view_count() + v) * light_count() * kChannels; }
    Vec3f value(std::size_t s, std::size_t l, std::size_t v) const {
        const float* p = slice(s, v) + l * kChannels;
        return {p[0], p[1], p[2]};
    }
    void set_value(std::size_t s, std::size_t l, std::size_t v, const Vec3f& rgb) {
        float* p = slice(s, v) + l * kChannels;
        p[0] = rgb.x(), p[1] = rgb.y(), p[2] = rgb.z();
    }

    // The spatial texel a tile coordinate (wrapped into [0, 1)) falls into (nearest, no filter).
    std::size_t texel_at(float u, float v) const;

    // Spatial reconstruction of the tile (docs/conventions.md, "BTF spatial filtering"): bilinear
    // between texel centres, wrapped (the tile repeats), like a GL_LINEAR / GL_REPEAT texture.
    // The four texels around tile coordinate (u, v) and their weights (summing to 1; a weight is
    // 0 when (u, v) lies on a texel centre's row or column).
    struct SpatialTap {
        std::size_t texel;
        float weight;
    };
    std::array<SpatialTap, 4> bilinear_texels(float u, float v) const { return bilinear_texels(u, v, m_width, m_height); }
    // The same on any width x height tile (projected BTFs share the layout).
    static std::array<SpatialTap, 4> bilinear_texels(float u, float v, int width, int height);
    // One of those four texels, drawn with probability equal to its weight from two uniform
    // numbers in [0, 1): stochastic texture filtering. Anything linear in f (reflected radiance)
    // then has the bilinearly filtered BTF's expectation at one texel lookup per sample (M. Pharr
    // et al., 2024, "Filtering After Shading With Stochastic Texture Filtering").
    std::size_t texel_at_stochastic(float u, float v, float xi_u, float xi_v) const;

    // Interpolated value at arbitrary local light and view directions (z >= 0), texel s: the
    // Resampler's interpolation (Shepard over the nearest measured directions, bilinear for
    // parabolic sets) applied in both directions. Cost: O(lights + views) per call (a nearest-
    // direction search); use resampled() in bulk.
    Vec3f interpolate(std::size_t s, const Vec3f& light_local, const Vec3f& view_local) const;

    // The same BTF on other light and view direction sets (interpolated in both directions with
    // the Resampler; sets equal to the current ones are copied exactly).
    Btf resampled(const DirectionSet& lights, const DirectionSet& views) const;

    // Bytes of the values as 32-bit floats.
    std::uint64_t raw_float_bytes() const { return value_count() * sizeof(float); }

private:
    int m_width = 0, m_height = 0;
    DirectionSet m_lights, m_views;
    std::string m_name;
    std::unique_ptr<float[]> m_data;
};

// Throws slf::Error(where, ...) if any value is NaN, Inf or negative (apparent BRDFs are >= 0).
void check_btf_values(const Btf& btf, const std::string& where);

// Largest apparent-BRDF value and the mean over texels, lights and views, per channel.
struct BtfStats {
    Vec3f min{0, 0, 0}, max{0, 0, 0}, mean{0, 0, 0};
    // Mean directional-hemispherical reflectance (sum over lights of f* x solid angle), averaged
    // over texels and views: the material's albedo under uniform light.
    Vec3f mean_albedo{0, 0, 0};
};
BtfStats compute_btf_stats(const Btf& btf);

}  // namespace slf
