// Texture-space denoising of a surface light field: a joint bilateral filter whose neighbourhoods
// are found in 3D over the texels' surface points (a hash grid), not in the atlas, so that texels
// on both sides of a chart seam see each other and seams do not show.
//
// C. Tomasi and R. Manduchi 1998, "Bilateral Filtering for Gray and Color Images", ICCV;
// G. Petschnigg et al. 2004, "Digital Photography with Flash and No-Flash Image Pairs" (joint /
// cross bilateral: weights from guide images); C. Schied et al. 2017, "Spatiotemporal
// Variance-Guided Filtering", HPG (edge-stopping on normals, depth and the luminance difference
// over the noise's standard deviation); Open Image Denoise's API (a filter given colour plus
// albedo and normal guides; its directional lightmap mode filters all directions alike).
//
// For a texel t with surface point p_t, shading normal n_t and view-mean luminance m_t (the mean
// over the SLF's directions), every valid texel q within `radius` texel spacings in 3D weighs
//   w(t, q) = exp(-|p_t - p_q|^2 / (2 sigma_p^2))                        (space, sigma_p = radius / 2)
//           * max(0, n_t . n_q)^normal_power                              (creases stay sharp)
//           * exp(-(m_t - m_q)^2 / (2 (range_sigmas s)^2 (v_t + v_q)))    (edges of light stay sharp)
// with v the noise variance of m: given per texel (DenoiseGuides::variance), or else
// s_rel^2 m^2 with s_rel the object's relative noise, estimated robustly from how far each texel
// lies from the mean of its nearest neighbours. All directions of q are averaged with the same
// weight, so the view-dependent structure of each texel is kept as a whole. An albedo guide a (a
// textured object's texel albedo), when given, demodulates before and modulates after, and stops
// the filter at the texture's edges: w(t, q) is multiplied by
//   exp(-ln(a_t / a_q)^2 / (2 albedo_sigma^2)),
// and the noise estimate's neighbours are those within kNoiseAlbedoSigmas albedo_sigma of ln a_t,
// so that a checker's dark and bright squares are neither mixed nor taken for noise (the ratio
// of their view-mean luminances would pass the range term: on the demo room's checker floor the
// relative noise came out 0.33 instead of about 0.1). Finally every
// channel of every direction is scaled so that its mean over the valid texels is the input's:
// the filter moves light between neighbouring texels but neither adds nor removes any.
#pragma once
#include "slf/scene/atlas.h"
#include "slf/slf/surface_light_field.h"

#include <vector>

namespace slf {

struct DenoiseOptions {
    float radius = 2.5f;        // neighbourhood radius in texel spacings
    float normal_power = 32;    // exponent of n_t . n_q (32: half weight at 12 degrees)
    float range_sigmas = 2.5f;  // luminance differences up to this many noise sigmas pass
    float albedo_sigma = 0.1f;  // with an albedo guide: the spread of ln(albedo) that passes (10 %)
};

// Per-texel guides, W * H each (row-major as the SLF); positions and normals from the atlas.
struct DenoiseGuides {
    std::vector<Vec3f> positions, normals;
    std::vector<float> albedo;    // luminance of the diffuse albedo (texel_albedo), or empty (constant)
    std::vector<float> variance;  // of the view-mean luminance, or empty (estimated)
    float texel_spacing = 0;      // world distance between neighbouring texels; 0: estimated
};

// Positions and shading normals of a sampled atlas.
DenoiseGuides denoise_guides(const AtlasSampling& atlas);

struct DenoiseStats {
    float texel_spacing = 0;         // world units, as used
    float relative_noise = 0;        // the estimated s_rel of the view-mean (0 when variance was given)
    float relative_noise_after = 0;  // the same estimate on the output
    double mean_neighbours = 0;      // texels per neighbourhood, mean
    double seconds = 0;
};

// The denoised SLF (valid texels filtered, the rest copied). `guides` must match the SLF's
// W x H. Deterministic whatever the thread count.
SurfaceLightField denoise(const SurfaceLightField& slf, const DenoiseGuides& guides, const DenoiseOptions& options = {},
                          DenoiseStats* stats = nullptr);

}  // namespace slf
