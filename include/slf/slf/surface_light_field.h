// The surface light field: outgoing (or incoming) radiance per atlas texel and local direction.
//
// Storage is texel-major: the D x 3 values of one texel are contiguous (direction-major inside a
// texel, RGB innermost), so compressors and generators read a texel vector without copies:
//   value(texel, d, c) = data()[(texel * D + d) * 3 + c],  texel = y * width + x.
// Texel (x, y) covers atlas coordinates u in [x/W, (x+1)/W], v in [y/H, (y+1)/H]; v grows with
// the row index (docs/conventions.md, "Atlas"). Invalid texels (outside every chart) hold zeros.
#pragma once

#include "slf/core/large_buffer.h"
#include "slf/directions/direction_set.h"
#include "slf/slf/provenance.h"

#include <cstdint>
#include <memory>
#include <vector>

namespace slf {

class SurfaceLightField {
public:
    static constexpr int kChannels = 3;

    SurfaceLightField() = default;
    // Zero radiance, every texel valid.
    SurfaceLightField(int width, int height, DirectionSet directions);

    int width() const { return m_width; }
    int height() const { return m_height; }
    std::size_t texel_count() const { return static_cast<size_t>(m_width) * m_height; }
    const DirectionSet& directions() const { return m_directions; }
    std::size_t direction_count() const { return m_directions.size(); }
    // Floats per texel: D * 3.
    std::size_t texel_stride() const { return direction_count() * kChannels; }
    std::size_t texel_index(int x, int y) const { return static_cast<size_t>(y) * m_width + x; }

    float* texel(std::size_t t) { return m_data.get() + t * texel_stride(); }
    const float* texel(std::size_t t) const { return m_data.get() + t * texel_stride(); }
    float* data() { return m_data.get(); }
    const float* data() const { return m_data.get(); }
    std::size_t value_count() const { return texel_count() * texel_stride(); }

    bool valid(std::size_t t) const { return m_mask[t] != 0; }
    void set_valid(std::size_t t, bool v) { m_mask[t] = v ? 1 : 0; }
    const std::vector<std::uint8_t>& mask() const { return m_mask; }
    std::size_t valid_count() const;

    Vec3f radiance(std::size_t t, std::size_t d) const {
        const float* p = texel(t) + d * kChannels;
        return {p[0], p[1], p[2]};
    }
    void set_radiance(std::size_t t, std::size_t d, const Vec3f& rgb) {
        float* p = texel(t) + d * kChannels;
        p[0] = rgb.x(), p[1] = rgb.y(), p[2] = rgb.z();
    }

    // Bytes of the radiance as 32-bit floats (W * H * D * 3 * 4).
    std::uint64_t raw_float_bytes() const { return value_count() * sizeof(float); }

    // The same field over another direction set (see Resampler); the provenance is kept.
    SurfaceLightField resampled(const DirectionSet& to) const;

    // What the field is and what it was made from (written to and read from its file).
    const Provenance& provenance() const { return m_provenance; }
    Provenance& provenance() { return m_provenance; }
    void set_provenance(Provenance p) { m_provenance = std::move(p); }

private:
    int m_width = 0, m_height = 0;
    DirectionSet m_directions;
    // Not std::vector<float>: allocation without the value-initialising pass over ~1 GB, in
    // huge pages (large_buffer.h); the constructor zeroes it in parallel.
    LargeBuffer<float> m_data;
    std::vector<std::uint8_t> m_mask;
    Provenance m_provenance;
};

// Value statistics over valid texels (and every direction).
struct SlfStats {
    std::size_t valid_texels = 0;
    std::size_t non_finite = 0;                       // NaN or Inf values, valid texels or not
    Vec3f min{0, 0, 0}, max{0, 0, 0}, mean{0, 0, 0};  // per channel, finite values of valid texels
};
SlfStats compute_stats(const SurfaceLightField& slf);

}  // namespace slf
