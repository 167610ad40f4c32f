// Automatic lightmap UV atlases: gives any triangle mesh a non-overlapping atlas at a texel
// density, for meshes that arrive without lightmap uvs or with overlapping (tiled) ones.
//
// B. Lévy, S. Petitjean, N. Ray, J. Maillot 2002, "Least Squares Conformal Maps for Automatic
// Texture Atlas Generation", SIGGRAPH (the pipeline: segmentation into disk-like charts, LSCM
// per chart, packing); P. V. Sander, J. Snyder, S. J. Gortler, H. Hoppe 2001, "Texture Mapping
// Progressive Meshes", SIGGRAPH (chart growing); J. Jylänki 2010, "A Thousand Ways to Pack the
// Bin" (skyline packing). One file per stage: segment.h, parameterize.h, pack.h.
//
// The output follows the atlas convention of slf/scene/atlas.h: texel (x, y) has its centre at
// uv ((x + 0.5) / W, (y + 0.5) / H). Guarantees for a generated atlas of W x H texels:
//  * charts never overlap, and the texel centres of two charts are more than `gutter` texels
//    apart (Chebyshev), as are every chart's texel centres from the border;
//  * every chart owns at least one texel: the centre of its largest inscribed triangle circle
//    sits on a texel centre (for circles of 0.01 texels or more, which float uvs cannot miss);
//    and so does every triangle whose uv inscribed circle has a radius above sqrt(2) / 2 texels
//    (the covering radius of the texel-centre lattice);
//  * each chart's uv area (texels) equals its 3D area times texel_density^2 (up to float
//    rounding of uvs), each non-degenerate triangle's ratio lies within
//    [1 / max_area_distortion, max_area_distortion], and no triangle is flipped within a chart
//    (uv winding counter-clockwise seen from the face normal's side, in (u, v) axes);
//  * no face normal of a chart is more than max_cone_deg away from the chart's axis;
//  * the result depends on the input only (not on the thread count).
// Triangles of (near) zero area (below 1e-10 texels^2) get no chart: their corners share one
// point in a cell of their own.
#pragma once

#include "slf/atlas/parameterize.h"
#include "slf/scene/atlas.h"
#include "slf/scene/mesh.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace slf {

struct AtlasOptions {
    float texel_density = 64;                         // texels per metre (scene units are metres)
    float max_cone_deg = 60;                          // chart normal-cone half-angle (segment.h)
    int gutter = kGutterTexels;                       // empty texels between charts and to the border
    int max_size = 8192;                              // largest atlas width or height (texels)
    int min_size = 16;                                // smallest atlas width or height (texels)
    double max_area_distortion = kMaxAreaDistortion;  // per-triangle area ratio bound (parameterize.h)
    // true: when the charts would not fit max_size at texel_density, the density is lowered
    // until they do (GeneratedAtlas::texel_density says to what) instead of throwing; see
    // generate_atlas. Throws only when no density fits (too many charts for one atlas).
    bool fit_density = false;
};

struct GeneratedAtlas {
    // The input's triangles in the input's order, with its positions and normals (vertices
    // duplicated along chart seams; normals computed when the input had none), atlas uvs and
    // tangents from compute_vertex_tangents(); the input's material uvs carried to every copy of
    // a vertex.
    Mesh mesh;
    int width = 0, height = 0;                  // atlas size (texels) the uvs were packed for
    std::size_t charts = 0;                     // including the cell of degenerate triangles, if any
    std::vector<std::uint32_t> triangle_chart;  // per triangle: its chart
    double max_area_distortion = 1;             // max over triangles of max(r, 1 / r), r = uv / 3D area
    double texel_density = 0;                   // texels per metre of the uvs: options.texel_density unless fitted
    double seconds = 0;                         // wall time of generate_atlas()
};

// Builds the atlas (segmentation, parameterisation, packing). Throws slf::Error naming `where`
// for a mesh without triangles, with out-of-range indices or non-finite positions, and when the
// charts need more than options.max_size texels in either direction (the message gives the size
// needed and the limit).
//
// With options.fit_density the density adapts instead (a mesh in millimetres, a hall): it starts
// at min(texel_density, sqrt(kFitFill) max_size / sqrt(area)), the density at which the
// charts' area is kFitFill of the largest atlas; when the packing still needs more than
// max_size, the charts are scaled by 0.97 max_size / needed (at most 0.97) and packed again, up
// to kMaxFitAttempts times; when the density was lowered and the atlas came out smaller than
// 0.8 max_size, one larger packing (towards 0.95 max_size, never above the requested density)
// is tried and kept if it fits. Parameterisation is in texels, linear in the density, so the
// charts are scaled, not recomputed: the guarantees above hold at the density reached.
inline constexpr double kFitFill = 0.5;
inline constexpr int kMaxFitAttempts = 12;
GeneratedAtlas generate_atlas(const Mesh& mesh, const AtlasOptions& options, const std::string& where);

// True when `mesh` can carry an SLF as it is at width x height texels: it has one uv per vertex,
// all finite and in [0, 1]^2 (within kEdgeTolerance), no two triangles overlap at a texel centre
// (the criterion of sample_atlas(), which will then not throw), some texel is covered, and at most
// 1% of the surface area lies on triangles whose uvs are degenerate. Never throws for bad uvs.
bool atlas_is_usable(const Mesh& mesh, int width, int height);

}  // namespace slf
