// Chart segmentation for lightmap atlases: normal-cone region growing over the triangle
// adjacency, plus the topology test and the bisection the generator uses to split charts that
// cannot be flattened.
//
// P. V. Sander, J. Snyder, S. J. Gortler, H. Hoppe 2001, "Texture Mapping Progressive Meshes"
// (charts grown over face adjacency, merged by planarity); B. Lévy, S. Petitjean, N. Ray,
// J. Maillot 2002, "Least Squares Conformal Maps for Automatic Texture Atlas Generation" (charts
// must be topological disks for LSCM); L. Shirman, S. Abi-Ezzi 1993, "The Cone of Normals
// Technique for Fast Processing of Curved Patches" (a normal cone: an axis and a half-angle).
//
// Adjacency is by position, not by vertex index: an edge joins two triangles when its two end
// positions are bitwise equal (+0 and -0 alike) in both, so meshes whose vertices are split along
// uv or normal seams still connect. Only manifold, consistently oriented edges connect (exactly
// two triangles, traversed in opposite directions); others are chart boundaries.
#pragma once

#include "slf/core/math.h"

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace slf {

using TriangleIndices = std::array<std::uint32_t, 3>;

struct TriangleAdjacency {
    std::vector<std::uint32_t> welded;                   // per vertex: its position class
    std::uint32_t welded_count = 0;                      // number of distinct positions
    std::vector<std::array<std::int32_t, 3>> neighbour;  // per triangle, across edge (k, k+1); -1: none
};

// Position classes are numbered in order of first occurrence, so the result depends only on the
// input arrays.
TriangleAdjacency build_adjacency(std::span<const Vec3f> positions, std::span<const TriangleIndices> triangles);

struct SegmentOptions {
    // Half-angle of each chart's normal cone: no face normal of a chart deviates from the chart's
    // axis by more than this (two normals of one chart differ by at most twice this).
    double max_cone_deg = 60;
    // Triangles with an area at or below this (in the positions' units squared) are degenerate:
    // they carry no reliable normal and join no chart.
    double degenerate_area = 0;
    // Passes of boundary smoothing (0: none): see segment_charts().
    int smoothing_passes = 4;
};

struct Segmentation {
    std::vector<std::int32_t> chart;                 // per triangle: its chart, -1 when degenerate
    std::vector<std::vector<std::uint32_t>> charts;  // each chart's triangles, ascending
    std::vector<Vec3d> axis;                         // each chart's cone axis (unit)
};

// Grows charts one after another: the seed is the lowest-numbered triangle not yet in a chart; a
// chart is the edge-connected set of free triangles whose normals lie within the cone around
// the seed's normal; it is then grown once more from its most central triangle around its
// area-weighted mean normal (one Lloyd step, which centres charts on curved surfaces). Then the
// boundaries are smoothed: in triangle order, a triangle with at least two neighbours in one
// other chart whose cone admits its normal moves there (jagged teeth and lone triangles vanish;
// both charts stay edge-connected). The result is deterministic: it depends on the arrays only.
Segmentation segment_charts(std::span<const Vec3f> positions, std::span<const TriangleIndices> triangles,
                            const TriangleAdjacency& adjacency, const SegmentOptions& options = {});

// V - E + F of the triangles `chart` (positions welded); 1 for a topological disk (for a
// connected, orientable surface with boundary).
int chart_euler_characteristic(std::span<const std::uint32_t> chart, std::span<const TriangleIndices> triangles,
                               const TriangleAdjacency& adjacency);

// Splits a chart of at least two triangles (ascending indices) into two edge-connected parts:
// two far-apart seeds (the triangle whose centroid is farthest from the first triangle's, then
// the one farthest from that) grow by breadth-first search at the same pace; every triangle joins
// the part that reaches it first. Both parts are non-empty and ascending.
std::array<std::vector<std::uint32_t>, 2> bisect_chart(std::span<const std::uint32_t> chart, std::span<const Vec3f> positions,
                                                       std::span<const TriangleIndices> triangles, const TriangleAdjacency& adjacency);

}  // namespace slf
