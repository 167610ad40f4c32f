// Per-chart parameterisation for lightmap atlases: least squares conformal maps with a planar
// projection fallback, and the checks that make a chart acceptable (no flipped triangles, no
// self-overlap, bounded area distortion).
//
// B. Lévy, S. Petitjean, N. Ray, J. Maillot 2002, "Least Squares Conformal Maps for Automatic
// Texture Atlas Generation", SIGGRAPH (the conformal energy per triangle, two pinned vertices
// chosen as a farthest pair, a sparse least-squares solve); D. Eberly 2008, "The Method of
// Separating Axes" (the 2D triangle overlap test).
//
// Units: positions and the resulting uvs share one length unit; the generator passes texels
// (metres times the texel density), so every tolerance here is in texels. Each accepted chart is
// scaled uniformly so its uv area equals its 3D area, and its triangles are counter-clockwise in
// uv when seen from the side their (right-handed) face normal points to.
#pragma once

#include "slf/atlas/segment.h"

#include <span>
#include <vector>

namespace slf {

// Largest accepted ratio between a triangle's uv area and its 3D area (and its inverse), after
// the chart is scaled to equal total areas. 2 is what the planar fallback can promise for the
// default 60 degree cone (a face tilted by at most 60 degrees from the projection axis keeps
// cos 60 = 1/2 of its area, and normalising the chart's total divides by a mean cosine in
// [1/2, 1]); LSCM charts of such cones stay inside it on smooth surfaces (1.35 on a UV sphere,
// 1.2 on a torus, up to 1.9 on a bumpy torus). Charts that exceed it are split.
inline constexpr double kMaxAreaDistortion = 2.0;

struct ParameterizeOptions {
    double max_area_distortion = kMaxAreaDistortion;
    // Triangles at or below this 3D area (units squared) are degenerate: neither flip nor
    // distortion is checked (the generator gives them no chart at all).
    double degenerate_area = 1e-10;
    // Two triangles overlap when they interpenetrate by more than this distance.
    double overlap_tolerance = 1e-6;
    // Charts whose face normals all lie within this angle of their mean are projected (LSCM
    // would give the same map up to rounding, at the cost of a solve).
    double planar_shortcut_deg = 1.0;
};

enum class ChartMethod : std::uint8_t { lscm, planar_mean_normal, planar_cone_axis, single_triangle };

struct ChartParameterization {
    bool ok = false;  // false: no method met the checks; split the chart
    ChartMethod method = ChartMethod::lscm;
    std::vector<Vec2d> uv;           // per chart vertex (empty when !ok)
    double max_area_distortion = 1;  // max over non-degenerate triangles of max(r, 1 / r)
};

struct ChartCheck {
    bool ok = false;
    double max_area_distortion = 1;
    const char* failure = "";  // "flipped", "distorted", "overlapping", "not finite"
};

// LSCM of a chart (positions and triangles indexed 0..n-1, one connected patch). Returns false
// when the solve fails or gives non-finite values; `uv` is then unspecified. The result is
// unscaled (pinned at the farthest pair's 3D distance).
bool lscm(std::span<const Vec3d> positions, std::span<const TriangleIndices> triangles, std::vector<Vec2d>& uv);

// Orthographic projection onto the plane orthogonal to `axis` (unit), right-handed about it.
std::vector<Vec2d> planar_projection(std::span<const Vec3d> positions, const Vec3d& axis);

// Scales `uv` uniformly so the chart's uv area equals its 3D area, then checks it: no triangle
// with a 3D area above degenerate_area has a non-positive uv area, no such triangle's area
// ratio leaves [1 / max, max] and no two triangles overlap by more than overlap_tolerance.
ChartCheck normalise_and_check(std::span<const Vec3d> positions, std::span<const TriangleIndices> triangles, std::vector<Vec2d>& uv,
                               const ParameterizeOptions& options = {});

// True when two triangles' interiors intersect by more than `tolerance` (separating axes).
bool triangles_overlap(const std::array<Vec2d, 3>& a, const std::array<Vec2d, 3>& b, double tolerance);

// True when some two triangles of the chart overlap (uniform grid over the uv bounding box).
bool chart_self_overlaps(std::span<const Vec2d> uv, std::span<const TriangleIndices> triangles, double tolerance);

// Tries, in order, a planar projection (when the chart is nearly flat), LSCM, a projection onto
// the mean normal and a projection onto `cone_axis`; returns the first that passes
// normalise_and_check(), or ok = false.
ChartParameterization parameterize_chart(std::span<const Vec3d> positions, std::span<const TriangleIndices> triangles,
                                         const Vec3d& cone_axis, const ParameterizeOptions& options = {});

}  // namespace slf
