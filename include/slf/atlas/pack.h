// Chart packing for lightmap atlases: each chart is turned to its minimum-area bounding
// rectangle (and then tried in the four quarter turns of it), rasterised conservatively into its
// per-column profile of occupied texels, and placed lowest-first on a per-column skyline, with a
// gutter between charts and to the atlas border. Profiles let curved charts nest into each other
// where bounding rectangles could not.
//
// H. Freeman, R. Shapira 1975, "Determining the Minimum-Area Encasing Rectangle for an Arbitrary
// Closed Curve", CACM (one side of the rectangle lies on a convex hull edge); A. M. Andrew 1979,
// "Another Efficient Algorithm for Convex Hulls in Two Dimensions" (monotone chain);
// J. Jylänki 2010, "A Thousand Ways to Pack the Bin - A Practical Approach to Two-Dimensional
// Rectangle Bin Packing" (skyline bottom-left; here with per-column chart profiles instead of
// rectangles, as in "Tetris"-style lightmap packers).
//
// Units are texels. A chart occupies the texels whose squares its triangles touch; occupied
// texels of two charts are more than `gutter` texels apart (Chebyshev), and at least `gutter`
// texels from the border, so no texel within `gutter` of one chart's texel centres lies in
// another chart. A chart's cell is the integer rectangle [X, X + w) x [Y, Y + h) around it (cells
// of nested charts may intersect). The chart is shifted inside its cell (by less than a texel)
// so that its anchor point falls on a texel centre: every chart whose anchor is strictly inside
// it owns at least that texel.
#pragma once

#include "slf/core/error.h"
#include "slf/core/math.h"
#include "slf/scene/atlas.h"

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace slf {

struct PackOptions {
    int gutter = kGutterTexels;  // empty texels between cells and to the border
    int max_size = 8192;         // largest width or height (texels)
    int min_size = 16;           // smallest width or height (texels)
    double texel_density = 0;    // texels per metre, only quoted in error messages (0: not quoted)
};

struct PackChart {
    std::vector<Vec2d> points;                            // the chart's uv vertices (texels)
    std::vector<std::array<std::uint32_t, 3>> triangles;  // into points; empty: points alone
    Vec2d anchor = Vec2d::Zero();                         // placed on a texel centre (e.g. an incentre)
};

// atlas texel coordinates = rotation * point + translation (rotation is proper: no mirroring).
struct ChartPlacement {
    Eigen::Matrix2d rotation = Eigen::Matrix2d::Identity();
    Vec2d translation = Vec2d::Zero();
    Vec2i cell_min = Vec2i::Zero(), cell_size = Vec2i::Zero();  // the chart's cell (texels)

    Vec2d apply(const Vec2d& p) const { return rotation * p + translation; }
};

struct PackedAtlas {
    int width = 0, height = 0;
    std::vector<ChartPlacement> placements;  // one per chart, in input order
};

// What pack_charts throws when the charts need more than options.max_size texels in either
// direction: the size they needed (the smallest packing found).
class AtlasTooLarge : public Error {
public:
    AtlasTooLarge(std::string where, std::string_view expected, std::string_view found, Vec2i needed)
        : Error(std::move(where), expected, found), m_needed(std::move(needed)) {}
    const Vec2i& needed() const { return m_needed; }

private:
    Vec2i m_needed;
};

// Angle (radians) of the rotation that turns the points' minimum-area bounding rectangle to the
// axes, wider than tall (ties: the smaller angle, so axis-aligned rectangles stay put).
double min_area_rotation(std::span<const Vec2d> points);

// Packs the charts (in decreasing order of height) into the smallest atlas found over a few
// skyline widths (least area, then the smaller longest side). Throws slf::Error naming `where`, the size needed and the limit when it
// exceeds options.max_size in either direction (an AtlasTooLarge). Deterministic.
PackedAtlas pack_charts(std::span<const PackChart> charts, const PackOptions& options, const std::string& where);

}  // namespace slf
