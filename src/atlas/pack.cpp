// H. Freeman, R. Shapira 1975, "Determining the Minimum-Area Encasing Rectangle for an Arbitrary
// Closed Curve", CACM 18(7); A. M. Andrew 1979, "Another Efficient Algorithm for Convex Hulls in
// Two Dimensions", Information Processing Letters 9(5); J. Jylänki 2010, "A Thousand Ways to
// Pack the Bin - A Practical Approach to Two-Dimensional Rectangle Bin Packing" (skyline
// bottom-left).
#include "slf/atlas/pack.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <numeric>

namespace slf {

namespace {

constexpr int kMaxHullCandidates = 512;    // hull edges tried for the rectangle (subsampled above)
constexpr double kCellSlack = 1e-6;        // texels a chart may overhang its cell (rounding)
constexpr double kAreaTie = 1e-9;          // relative area difference treated as a tie
constexpr std::size_t kManyCharts = 4096;  // above: fewer strip widths are tried

double cross(const Vec2d& o, const Vec2d& a, const Vec2d& b) { return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x(); }

std::vector<Vec2d> convex_hull(std::span<const Vec2d> points) {
    std::vector<Vec2d> p(points.begin(), points.end());
    std::sort(p.begin(), p.end(), [](const Vec2d& a, const Vec2d& b) { return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y(); });
    p.erase(std::unique(p.begin(), p.end()), p.end());
    if (p.size() < 3) return p;
    std::vector<Vec2d> hull(2 * p.size());
    std::size_t k = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        while (k >= 2 && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
        hull[k++] = p[i];
    }
    for (std::size_t i = p.size() - 1, lower = k + 1; i-- > 0;) {
        while (k >= lower && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
        hull[k++] = p[i];
    }
    hull.resize(k - 1);
    return hull;
}

Eigen::Matrix2d rotation_matrix(double angle) {
    Eigen::Matrix2d r;
    r << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
    return r;
}

Eigen::AlignedBox2d rotated_box(std::span<const Vec2d> points, const Eigen::Matrix2d& r) {
    Eigen::AlignedBox2d box;
    for (const auto& p : points) box.extend(Vec2d(r * p));
    return box;
}

// One orientation of a chart: its placement relative to its cell and, per column of the cell,
// the range of rows its triangles touch (conservatively).
struct Variant {
    Eigen::Matrix2d rotation = Eigen::Matrix2d::Identity();
    Vec2d shift = Vec2d::Zero();  // cell coordinates = rotation * point + shift
    int w = 1, h = 1;
    std::vector<int> bottom, top;  // per column, inclusive; bottom > top: empty column
};

Variant make_variant(const PackChart& chart, const Eigen::Matrix2d& rotation) {
    Variant v;
    v.rotation = rotation;
    Eigen::AlignedBox2d box = rotated_box(chart.points, rotation);
    const Vec2d anchor = rotation * chart.anchor;
    if (box.isEmpty()) box = Eigen::AlignedBox2d(anchor, anchor);
    // Shift by delta in [0, 1) so the anchor lands on a texel centre (k + 0.5).
    Vec2d delta = Vec2d::Constant(0.5) - (anchor - box.min());
    delta = delta - delta.array().floor().matrix();
    const Vec2d extent = box.sizes() + delta;
    v.w = std::max(1, static_cast<int>(std::ceil(extent.x() - kCellSlack)));
    v.h = std::max(1, static_cast<int>(std::ceil(extent.y() - kCellSlack)));
    v.shift = delta - box.min();
    v.bottom.assign(static_cast<std::size_t>(v.w), INT_MAX);
    v.top.assign(static_cast<std::size_t>(v.w), INT_MIN);
    std::vector<Vec2d> q(chart.points.size());
    for (std::size_t i = 0; i < q.size(); ++i) q[i] = rotation * chart.points[i] + v.shift;
    auto mark = [&](int column, double y0, double y1) {
        column = std::clamp(column, 0, v.w - 1);
        const int r0 = std::clamp(static_cast<int>(std::floor(y0 - kCellSlack)), 0, v.h - 1);
        const int r1 = std::clamp(static_cast<int>(std::ceil(y1 + kCellSlack)) - 1, r0, v.h - 1);
        auto c = static_cast<std::size_t>(column);
        v.bottom[c] = std::min(v.bottom[c], r0);
        v.top[c] = std::max(v.top[c], r1);
    };
    // The rows a triangle touches within the strip of column c: the y range of the triangle
    // clipped to x in [c, c + 1], from its corners inside the strip and its edges' crossings.
    auto rasterise = [&](const std::array<Vec2d, 3>& t) {
        const double xmin = std::min({t[0].x(), t[1].x(), t[2].x()}), xmax = std::max({t[0].x(), t[1].x(), t[2].x()});
        const int c0 = static_cast<int>(std::floor(xmin - kCellSlack)),
                  c1 = std::max(c0, static_cast<int>(std::ceil(xmax + kCellSlack)) - 1);
        for (int c = c0; c <= c1; ++c) {
            const double x0 = c - kCellSlack, x1 = c + 1 + kCellSlack;
            double ylo = std::numeric_limits<double>::infinity(), yhi = -ylo;
            for (std::size_t k = 0; k < 3; ++k) {
                const Vec2d& a = t[k];
                const Vec2d& b = t[(k + 1) % 3];
                if (a.x() >= x0 && a.x() <= x1) {
                    ylo = std::min(ylo, a.y());
                    yhi = std::max(yhi, a.y());
                }
                if (a.x() == b.x()) continue;
                for (double x : {x0, x1}) {
                    const double s = (x - a.x()) / (b.x() - a.x());
                    if (s < 0 || s > 1) continue;
                    const double y = a.y() + s * (b.y() - a.y());
                    ylo = std::min(ylo, y);
                    yhi = std::max(yhi, y);
                }
            }
            if (ylo <= yhi) mark(c, ylo, yhi);
        }
    };
    if (chart.triangles.empty()) {
        for (const auto& p : q) rasterise({p, p, p});
    } else {
        for (const auto& t : chart.triangles) rasterise({q[t[0]], q[t[1]], q[t[2]]});
    }
    if (q.empty()) mark(0, 0, 0);
    return v;
}

struct Placement {
    std::size_t variant = 0;
    Vec2i position = Vec2i::Zero();  // cell minimum
};

struct SkylineResult {
    bool fits = true;                     // every chart found room within the strip's width
    int used_width = 0, used_height = 0;  // including the trailing gutter
    std::vector<Placement> placement;     // per chart, in the order given
};

// Lowest-top-first packing of chart profiles onto a per-column skyline (sky[c]: the lowest row a
// chart may occupy in column c). Placing a chart raises the skyline `gutter` columns beyond its
// own to its top + 1 + gutter, which keeps occupied texels of two charts more than `gutter`
// apart. Positions tried: the starts of runs of equal skyline height and the positions ending
// flush with them; at worst O(width * chart width) per chart variant, cut short once a position
// cannot win or no better one can exist.
SkylineResult pack_profiles(std::span<const std::array<Variant, 4>> charts, std::span<const std::size_t> order, int bin_width,
                            int gutter) {
    SkylineResult out;
    out.placement.resize(charts.size());
    std::vector<int> sky(static_cast<std::size_t>(bin_width), gutter);
    for (std::size_t ci : order) {
        int best_top = INT_MAX, best_y = 0, best_x = 0;
        std::size_t best_v = 0;
        // Every chart touches row 0 of its cell, so no top lies below min(sky) + h: reaching it
        // ends the search (this keeps many small charts cheap).
        const int lowest = *std::min_element(sky.begin(), sky.end());
        int min_h = INT_MAX;
        for (const Variant& v : charts[ci]) min_h = std::min(min_h, v.h);
        for (std::size_t vi = 0; vi < 4 && best_top > lowest + min_h; ++vi) {
            const Variant& v = charts[ci][vi];
            // Candidate cell minima: where a run of equal skyline heights starts, and where the
            // cell would end flush with a run's end (the bottom-left positions of a skyline).
            auto evaluate = [&](int x) {
                if (x < gutter || x + v.w + gutter > bin_width) return;
                int y = gutter;
                for (int c = 0; c < v.w; ++c) {
                    const auto cc = static_cast<std::size_t>(c);
                    if (v.bottom[cc] > v.top[cc]) continue;
                    y = std::max(y, sky[static_cast<std::size_t>(x + c)] - v.bottom[cc]);
                    if (y + v.h > best_top) return;
                }
                if (y + v.h < best_top || (y + v.h == best_top && y < best_y)) {
                    best_top = y + v.h;
                    best_y = y;
                    best_x = x;
                    best_v = vi;
                }
            };
            for (int x = 0; x < bin_width && best_top > lowest + min_h;) {
                int end = x + 1;
                while (end < bin_width && sky[static_cast<std::size_t>(end)] == sky[static_cast<std::size_t>(x)]) ++end;
                evaluate(std::max(x, gutter));
                evaluate(std::min(end, bin_width - gutter) - v.w);
                x = end;
            }
        }
        if (best_top == INT_MAX) {
            out.fits = false;
            return out;
        }
        const Variant& v = charts[ci][best_v];
        out.placement[ci] = Placement{best_v, Vec2i(best_x, best_y)};
        for (int c = 0; c < v.w; ++c) {
            const auto cc = static_cast<std::size_t>(c);
            if (v.bottom[cc] > v.top[cc]) continue;
            const int raised = best_y + v.top[cc] + 1 + gutter;
            out.used_height = std::max(out.used_height, raised);
            out.used_width = std::max(out.used_width, best_x + c + 1 + gutter);
            for (int k = std::max(0, best_x + c - gutter); k <= std::min(bin_width - 1, best_x + c + gutter); ++k)
                sky[static_cast<std::size_t>(k)] = std::max(sky[static_cast<std::size_t>(k)], raised);
        }
    }
    return out;
}

}  // namespace

double min_area_rotation(std::span<const Vec2d> points) {
    const std::vector<Vec2d> hull = convex_hull(points);
    if (hull.size() < 2) return 0;
    // Candidate angles: those turning a hull edge onto the u axis, reduced to [-pi/4, pi/4).
    std::vector<double> candidates{0.0};
    const std::size_t stride = std::max<std::size_t>(1, hull.size() / kMaxHullCandidates);
    for (std::size_t i = 0; i < hull.size(); i += stride) {
        const Vec2d e = hull[(i + 1) % hull.size()] - hull[i];
        double a = -std::atan2(e.y(), e.x());
        a -= (kPiD / 2) * std::floor((a + kPiD / 4) / (kPiD / 2));
        candidates.push_back(a);
    }
    double best_angle = 0, best_area = std::numeric_limits<double>::infinity();
    for (double a : candidates) {
        const double area = rotated_box(hull, rotation_matrix(a)).volume();
        if (area < best_area * (1 - kAreaTie) || (area <= best_area * (1 + kAreaTie) && std::abs(a) < std::abs(best_angle))) {
            best_area = std::min(best_area, area);
            best_angle = a;
        }
    }
    const Vec2d size = rotated_box(hull, rotation_matrix(best_angle)).sizes();
    if (size.y() > size.x() * (1 + kAreaTie)) best_angle += kPiD / 2;
    return best_angle;
}

PackedAtlas pack_charts(std::span<const PackChart> charts, const PackOptions& options, const std::string& where) {
    SLF_CHECK(options.gutter >= 0 && options.min_size >= 1 && options.max_size >= options.min_size);
    const int g = options.gutter;
    const std::size_t n = charts.size();
    std::vector<std::array<Variant, 4>> variants(n);
    parallel_for(n, 16, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
            const double base = min_area_rotation(charts[i].points);
            for (std::size_t k = 0; k < 4; ++k)
                variants[i][k] = make_variant(charts[i], rotation_matrix(base + static_cast<double>(k) * kPiD / 2));
        }
    });
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        const Variant &va = variants[a][0], &vb = variants[b][0];
        if (va.h != vb.h) return va.h > vb.h;
        if (va.w != vb.w) return va.w > vb.w;
        return a < b;
    });
    double total = 0;
    int narrowest_needed = 1;  // the strip must hold every chart in some orientation
    for (const auto& v : variants) {
        total += static_cast<double>(v[0].w + g) * (v[0].h + g);
        narrowest_needed = std::max(narrowest_needed, std::min({v[0].w, v[1].w, v[2].w, v[3].w}) + 2 * g);
    }
    auto final_size = [&](const SkylineResult& s) {
        return Vec2i(std::max(options.min_size, s.used_width), std::max(options.min_size, s.used_height));
    };
    auto too_large = [&](const Vec2i& size) {
        std::string density = options.texel_density > 0 ? fmt::format(" at {} texels per metre", options.texel_density) : std::string();
        return AtlasTooLarge(where, fmt::format("a lightmap atlas of at most {0} x {0} texels", options.max_size),
                             fmt::format("{} x {} texels needed for {} charts{}", size.x(), size.y(), n, density), size);
    };
    if (narrowest_needed > options.max_size) {
        int longest = 0;
        for (const auto& v : variants) longest = std::max(longest, std::max(v[0].w, v[0].h) + 2 * g);
        throw too_large(Vec2i(narrowest_needed, longest));
    }

    std::vector<int> widths;
    // Many charts pack alike at any width near the square: try fewer widths for them.
    const std::vector<double> factors = n > kManyCharts ? std::vector<double>{0.9, 1.0, 1.15}
                                                        : std::vector<double>{0.8, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0};
    for (double f : factors)
        widths.push_back(std::clamp(static_cast<int>(std::ceil(std::sqrt(total) * f)), narrowest_needed, options.max_size));
    std::sort(widths.begin(), widths.end());
    widths.erase(std::unique(widths.begin(), widths.end()), widths.end());
    std::vector<SkylineResult> tries(widths.size());
    parallel_for(widths.size(), 1, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) tries[i] = pack_profiles(variants, order, widths[i], g);
    });
    auto fits = [&](const SkylineResult& r) { return r.fits && final_size(r).maxCoeff() <= options.max_size; };
    if (std::none_of(tries.begin(), tries.end(), fits) && widths.back() < options.max_size) {
        widths.push_back(options.max_size);  // last resort: the widest strip allowed
        tries.push_back(pack_profiles(variants, order, options.max_size, g));
    }
    auto better = [&](const Vec2i& a, const Vec2i& b) {
        const auto area_a = static_cast<std::int64_t>(a.x()) * a.y(), area_b = static_cast<std::int64_t>(b.x()) * b.y();
        if (area_a != area_b) return area_a < area_b;
        return a.maxCoeff() < b.maxCoeff();
    };
    std::size_t best = tries.size(), smallest = tries.size();
    for (std::size_t i = 0; i < tries.size(); ++i) {
        if (!tries[i].fits) continue;
        const Vec2i size = final_size(tries[i]);
        if (smallest == tries.size() || better(size, final_size(tries[smallest]))) smallest = i;
        if (size.maxCoeff() > options.max_size) continue;
        if (best == tries.size() || better(size, final_size(tries[best]))) best = i;
    }
    SLF_CHECK(smallest < tries.size(), "the widest strip holds every chart");
    if (best == tries.size()) throw too_large(final_size(tries[smallest]));

    PackedAtlas atlas;
    const Vec2i size = final_size(tries[best]);
    atlas.width = size.x();
    atlas.height = size.y();
    atlas.placements.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Placement& pl = tries[best].placement[i];
        const Variant& v = variants[i][pl.variant];
        ChartPlacement& out = atlas.placements[i];
        out.rotation = v.rotation;
        out.cell_min = pl.position;
        out.cell_size = Vec2i(v.w, v.h);
        out.translation = pl.position.cast<double>() + v.shift;
    }
    return atlas;
}

}  // namespace slf
