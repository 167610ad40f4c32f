// Resampling per-direction data from one direction set to another.
//
// Each target direction is a fixed linear combination of source values, precomputed once as a
// sparse matrix and applied to every texel:
//  * source parabolic:N: bilinear interpolation in the parabolic map with clamp-to-edge, exactly
//    what texture hardware does in the renderer (the rim fill makes the horizon correct);
//  * any other source: Shepard (inverse squared distance) interpolation over the kNeighbours
//    nearest source directions (D. Shepard 1968, "A two-dimensional interpolation function for
//    irregularly-spaced data").
// A target that coincides with a source direction (chord < DirectionSet::kMatchChord, or a texel
// centre for parabolic sources) copies that value exactly, so resampling onto the same
// directions is lossless.
//
// Light directions of apparent BRDFs (BTFs, f* = f cos theta_i, btf.h) are resampled with
// Weighting::Cosine: the smooth factor f = f* / cos theta is interpolated and the target's own
// cosine multiplied back in, w'_k = w_k cos theta_target / max(cos theta_k, kMinCosine). So f*
// falls to zero at the horizon, as the foreshortening does, instead of holding the value of the
// last measured ring (cos 75 degrees on ubo81), and a Lambert BTF stays exactly rho/pi cos theta
// at every interpolated direction. The weights of one target then sum to cos_t times the mean
// 1/cos of its sources, not to 1.
#pragma once

#include "slf/directions/direction_set.h"

#include <cstdint>
#include <vector>

namespace slf {

class Resampler {
public:
    enum class Weighting {
        Plain,   // radiance-like data: weights sum to 1
        Cosine,  // data that holds cos theta of the direction (BTF light directions)
    };

    Resampler(const DirectionSet& from, const DirectionSet& to, Weighting weighting = Weighting::Plain);

    std::size_t source_size() const { return m_source_size; }
    std::size_t target_size() const { return m_row_start.size() - 1; }
    bool is_identity() const { return m_identity; }

    // dst[t * channels + c] = sum_k w_k src[s_k * channels + c] for every target t.
    void apply(const float* src, float* dst, int channels) const;

    struct Tap {
        std::uint32_t source;
        float weight;
    };
    // The taps of target t (weights sum to 1).
    std::vector<Tap> taps(std::size_t t) const;

    // The taps that interpolate `from` at one direction, appended to `out`: the same rule as a
    // Resampler's rows, without building a target set (for lookups at arbitrary directions).
    static void taps_at(const DirectionSet& from, const Vec3f& dir_local, std::vector<Tap>& out, Weighting weighting = Weighting::Plain);

    static constexpr int kNeighbours = 4;
    // Source cosines below this are clamped in Weighting::Cosine (cos 89.4 degrees: the rim texels
    // of parabolic sets lie on the horizon, where f* is zero anyway).
    static constexpr float kMinCosine = 0.01f;

private:
    std::size_t m_source_size = 0;
    bool m_identity = false;
    std::vector<std::uint32_t> m_row_start;
    std::vector<Tap> m_taps;
};

}  // namespace slf
