// The trust report's first stage: per atlas texel, the radiance leaving it towards the camera's
// eye -- the outgoing bake with the one direction the camera sees each texel from, where the SLF
// interpolates an 8 x 8 parabolic map.
#pragma once

#include "slf/core/math.h"
#include "slf/material/btf.h"
#include "slf/scene/scene.h"

#include <cstdint>
#include <vector>

namespace slf {

// Samples per texel of the bake towards the camera, per sample of the SLF bakes: it traces one
// direction per texel where they trace 64, so 16 x the samples cost a quarter of their rays.
inline constexpr int kEyeSppFactor = 16;

struct EyeBake {
    int side = 0;
    std::vector<Vec3f> radiance;      // side x side, row-major (texel = y * side + x)
    std::vector<std::uint8_t> valid;  // the atlas's valid texels (sample_atlas)
    // The values with the compressor's gutter dilation (dilate_level: rings of the
    // 8-neighbourhood), so that bilinear filtering at chart edges reads what it reads in an .slfc.
    std::vector<Vec3f> dilated(int rings) const;
};

// The radiance towards `eye` of every valid texel of the object's side x side atlas, `spp`
// samples each, seed `seed`. Traced as bake_outgoing() traces the BTF (the same carrier material,
// stochastic bilinear BTF texels read at uv_scale * the texel centre); texels seen from below
// their surface get a grazing direction (they are not drawn). Each texel draws from its own
// stream: the result does not depend on the thread count.
EyeBake bake_towards_eye(const Scene& scene, const Btf& btf, float uv_scale, const Vec3f& eye, int side, int spp, std::uint64_t seed);

}  // namespace slf
