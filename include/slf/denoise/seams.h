// Chart seams stitched: where one mesh edge lies on two charts of the atlas (the same two 3D
// endpoints, other uvs), bilinear lookups on its two sides should give the same radiance; each
// texel estimated on its own, they do not, and the edge shows as a line. stitch_seams() moves the
// valid texels along every seam as little as possible so that they do: a least-squares problem
// over those texels (H. Liu, M. Fisher, Y. Gingold 2017, "Seamless: Seam Erasure and Seam-Aware
// Decoupling of Shape from Mesh Resolution", SIGGRAPH Asia; M. Iwanicki 2013, "Lighting
// Technology of The Last of Us", SIGGRAPH talk: the same least squares on lightmap seams),
//   min over x   sum over seam samples k of |A_k x - B_k x|^2 + lambda sum over texels |x - x0|^2,
// A_k x, B_k x the bilinear lookups (over the valid taps, their weights renormalised: the gutter
// the renderer filters with continues the valid texels) at the sample's uv on either side, for
// every channel of every direction at once (one matrix, many right-hand sides), solved by
// conjugate gradients on the normal equations (C^T C + lambda I) x = lambda x0, C = A - B.
// The lookups read the texels nearest the edge, which on a tightly curved surface lie where the
// light differs: agreement there is bought with error at their centres (on the cushion-room's
// cushion rim: seam mismatch 50 % -> 5 %, the cushion's per-pixel error 6 -> 7 %), so
// `slf precompute` applies it only with --stitch-seams.
#pragma once

#include "slf/scene/mesh.h"
#include "slf/slf/surface_light_field.h"

#include <cstddef>

namespace slf {

// An edge whose two sides' shading normals differ by more than this is a crease, not a seam: the
// light may change across it (a box's edges), and it is left alone.
inline constexpr float kSeamCreaseDegrees = 20;

struct SeamOptions {
    float lambda = 1.0f;          // weight of each texel's own value against agreement
    float samples_per_texel = 2;  // seam samples per texel of edge length (on the longer side)
    int max_iterations = 100;     // conjugate gradient iterations (at most)
    float tolerance = 1e-4f;      // relative residual at which the iterations stop
};

struct SeamStats {
    std::size_t seam_edges = 0, samples = 0, texels = 0;  // texels: those the seams move
    int iterations = 0;
    // Relative RMS difference between the two sides' lookups over the seam samples (every
    // channel and direction, relative to the RMS of the lookups), before and after.
    double mismatch_before = 0, mismatch_after = 0;
};

// Stitches the SLF's seams in place, found on `mesh` (whose uvs must be the SLF's atlas).
// Deterministic; an SLF without seams is left as it is.
SeamStats stitch_seams(SurfaceLightField& slf, const Mesh& mesh, const SeamOptions& options = {});

}  // namespace slf
