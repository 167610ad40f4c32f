// P. V. Sander, J. Snyder, S. J. Gortler, H. Hoppe 2001, "Texture Mapping Progressive Meshes",
// SIGGRAPH (charts grown over face adjacency); B. Lévy, S. Petitjean, N. Ray, J. Maillot 2002,
// "Least Squares Conformal Maps for Automatic Texture Atlas Generation", SIGGRAPH (disk-like
// charts); L. Shirman, S. Abi-Ezzi 1993, "The Cone of Normals Technique for Fast Processing of
// Curved Patches", Eurographics (normal cones).
#include "slf/atlas/segment.h"

#include "slf/core/error.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <deque>
#include <unordered_map>

namespace slf {

namespace {

struct PositionKey {
    std::uint32_t x, y, z;
    bool operator==(const PositionKey&) const = default;
};

struct PositionKeyHash {
    std::size_t operator()(const PositionKey& k) const {
        std::uint64_t h = k.x * 0x9E3779B97F4A7C15ull;
        h ^= (k.y + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2));
        h ^= (k.z + 0x94D049BB133111EBull + (h << 6) + (h >> 2));
        return static_cast<std::size_t>(h);
    }
};

std::uint32_t float_key(float f) {
    if (f == 0.0f) f = 0.0f;  // +0 and -0 weld
    return std::bit_cast<std::uint32_t>(f);
}

Vec3d to_d(const Vec3f& v) { return v.cast<double>(); }

Vec3d face_cross(std::span<const Vec3f> positions, const TriangleIndices& t) {
    Vec3d a = to_d(positions[t[0]]);
    return (to_d(positions[t[1]]) - a).cross(to_d(positions[t[2]]) - a);
}

Vec3d centroid(std::span<const Vec3f> positions, const TriangleIndices& t) {
    return (to_d(positions[t[0]]) + to_d(positions[t[1]]) + to_d(positions[t[2]])) / 3.0;
}

}  // namespace

TriangleAdjacency build_adjacency(std::span<const Vec3f> positions, std::span<const TriangleIndices> triangles) {
    TriangleAdjacency adj;
    adj.welded.resize(positions.size());
    std::unordered_map<PositionKey, std::uint32_t, PositionKeyHash> ids;
    ids.reserve(positions.size());
    for (std::size_t v = 0; v < positions.size(); ++v) {
        const Vec3f& p = positions[v];
        PositionKey key{float_key(p.x()), float_key(p.y()), float_key(p.z())};
        auto [it, inserted] = ids.try_emplace(key, adj.welded_count);
        if (inserted) ++adj.welded_count;
        adj.welded[v] = it->second;
    }

    struct EdgeUse {
        std::uint64_t key;  // (low position, high position)
        std::uint32_t triangle;
        std::uint8_t corner;  // the edge runs from corner to corner + 1
        bool forward;         // runs from low to high
    };
    std::vector<EdgeUse> edges;
    edges.reserve(triangles.size() * 3);
    for (std::size_t t = 0; t < triangles.size(); ++t)
        for (int k = 0; k < 3; ++k) {
            std::uint32_t a = adj.welded[triangles[t][static_cast<std::size_t>(k)]];
            std::uint32_t b = adj.welded[triangles[t][static_cast<std::size_t>((k + 1) % 3)]];
            if (a == b) continue;
            std::uint64_t lo = std::min(a, b), hi = std::max(a, b);
            edges.push_back({(lo << 32) | hi, static_cast<std::uint32_t>(t), static_cast<std::uint8_t>(k), a < b});
        }
    std::sort(edges.begin(), edges.end(), [](const EdgeUse& a, const EdgeUse& b) {
        return a.key != b.key ? a.key < b.key : a.triangle != b.triangle ? a.triangle < b.triangle : a.corner < b.corner;
    });
    adj.neighbour.assign(triangles.size(), {-1, -1, -1});
    for (std::size_t i = 0; i < edges.size();) {
        std::size_t j = i;
        while (j < edges.size() && edges[j].key == edges[i].key) ++j;
        if (j - i == 2) {
            const EdgeUse& a = edges[i];
            const EdgeUse& b = edges[i + 1];
            if (a.forward != b.forward && a.triangle != b.triangle) {
                adj.neighbour[a.triangle][a.corner] = static_cast<std::int32_t>(b.triangle);
                adj.neighbour[b.triangle][b.corner] = static_cast<std::int32_t>(a.triangle);
            }
        }
        i = j;
    }
    return adj;
}

Segmentation segment_charts(std::span<const Vec3f> positions, std::span<const TriangleIndices> triangles,
                            const TriangleAdjacency& adjacency, const SegmentOptions& options) {
    SLF_CHECK(adjacency.neighbour.size() == triangles.size());
    SLF_CHECK(options.max_cone_deg > 0 && options.max_cone_deg < 90, "cone half-angle in (0, 90) degrees");
    const std::size_t n = triangles.size();
    const double cos_cone = std::cos(options.max_cone_deg * kPiD / 180.0);

    std::vector<Vec3d> normal(n);
    std::vector<double> area(n);
    Segmentation seg;
    seg.chart.assign(n, -1);
    std::vector<std::uint8_t> usable(n, 0);
    for (std::size_t t = 0; t < n; ++t) {
        Vec3d c = face_cross(positions, triangles[t]);
        double len = c.norm();
        area[t] = 0.5 * len;
        if (std::isfinite(len) && area[t] > options.degenerate_area && len > 0) {
            normal[t] = c / len;
            usable[t] = 1;
        } else {
            normal[t] = Vec3d::UnitZ();
        }
    }

    // Marks visited triangles with a per-growth stamp so growing twice needs no clearing.
    std::vector<std::uint32_t> stamp(n, 0);
    std::uint32_t current = 0;
    std::vector<std::uint32_t> queue;
    auto grow = [&](std::uint32_t seed, const Vec3d& axis) {
        ++current;
        queue.clear();
        queue.push_back(seed);
        stamp[seed] = current;
        for (std::size_t head = 0; head < queue.size(); ++head) {
            std::uint32_t t = queue[head];
            for (std::int32_t nb : adjacency.neighbour[t]) {
                if (nb < 0) continue;
                auto u = static_cast<std::uint32_t>(nb);
                if (stamp[u] == current || !usable[u] || seg.chart[u] >= 0) continue;
                if (normal[u].dot(axis) < cos_cone) continue;
                stamp[u] = current;
                queue.push_back(u);
            }
        }
        std::vector<std::uint32_t> region = queue;
        std::sort(region.begin(), region.end());
        return region;
    };

    for (std::uint32_t seed = 0; seed < n; ++seed) {
        if (!usable[seed] || seg.chart[seed] >= 0) continue;
        Vec3d axis = normal[seed];
        std::vector<std::uint32_t> region = grow(seed, axis);
        // One Lloyd step: recentre on the area-weighted mean normal and grow again from the
        // triangle closest to it.
        Vec3d mean = Vec3d::Zero();
        for (std::uint32_t t : region) mean += area[t] * normal[t];
        if (region.size() > 1 && mean.norm() > 0) {
            mean.normalize();
            std::uint32_t centre = region.front();
            double best = -2;
            for (std::uint32_t t : region)
                if (double d = normal[t].dot(mean); d > best) {
                    best = d;
                    centre = t;
                }
            std::vector<std::uint32_t> recentred = grow(centre, mean);
            if (normal[centre].dot(mean) >= cos_cone || recentred.size() == 1) {
                axis = recentred.size() == 1 ? normal[centre] : mean;
                region = std::move(recentred);
            }
        }
        auto id = static_cast<std::int32_t>(seg.charts.size());
        for (std::uint32_t t : region) seg.chart[t] = id;
        seg.charts.push_back(std::move(region));
        seg.axis.push_back(axis);
    }

    // Boundary smoothing: a triangle with two or three neighbours in another chart (a tooth
    // sticking into it, or a lone triangle) moves there when its normal fits that chart's cone.
    // It has at most one neighbour in its own chart, so both charts stay edge-connected.
    for (int pass = 0; pass < options.smoothing_passes; ++pass) {
        bool moved = false;
        for (std::uint32_t t = 0; t < n; ++t) {
            const std::int32_t own = seg.chart[t];
            if (own < 0) continue;
            const auto& nb = adjacency.neighbour[t];
            for (std::size_t k = 0; k < 3; ++k) {
                if (nb[k] < 0) continue;
                const std::int32_t other = seg.chart[static_cast<std::size_t>(nb[k])];
                if (other < 0 || other == own) continue;
                int count = 0;
                for (std::int32_t u : nb) count += u >= 0 && seg.chart[static_cast<std::size_t>(u)] == other;
                if (count >= 2 && normal[t].dot(seg.axis[static_cast<std::size_t>(other)]) >= cos_cone) {
                    seg.chart[t] = other;
                    moved = true;
                }
                break;  // only the first foreign neighbour's chart is considered
            }
        }
        if (!moved) break;
    }
    // Rebuild the triangle lists, dropping emptied charts (order of the remaining ones kept).
    std::vector<std::int32_t> renumber(seg.charts.size(), -1);
    std::vector<std::size_t> size(seg.charts.size(), 0);
    for (std::size_t t = 0; t < n; ++t)
        if (seg.chart[t] >= 0) ++size[static_cast<std::size_t>(seg.chart[t])];
    std::vector<Vec3d> axes;
    for (std::size_t c = 0; c < seg.charts.size(); ++c)
        if (size[c] > 0) {
            renumber[c] = static_cast<std::int32_t>(axes.size());
            axes.push_back(seg.axis[c]);
        }
    seg.axis = std::move(axes);
    seg.charts.assign(seg.axis.size(), {});
    for (std::uint32_t t = 0; t < n; ++t)
        if (seg.chart[t] >= 0) {
            seg.chart[t] = renumber[static_cast<std::size_t>(seg.chart[t])];
            seg.charts[static_cast<std::size_t>(seg.chart[t])].push_back(t);
        }
    return seg;
}

int chart_euler_characteristic(std::span<const std::uint32_t> chart, std::span<const TriangleIndices> triangles,
                               const TriangleAdjacency& adjacency) {
    std::vector<std::uint32_t> vertices;
    std::vector<std::uint64_t> edges;
    vertices.reserve(chart.size() * 3);
    edges.reserve(chart.size() * 3);
    for (std::uint32_t t : chart)
        for (int k = 0; k < 3; ++k) {
            std::uint64_t a = adjacency.welded[triangles[t][static_cast<std::size_t>(k)]];
            std::uint64_t b = adjacency.welded[triangles[t][static_cast<std::size_t>((k + 1) % 3)]];
            vertices.push_back(static_cast<std::uint32_t>(a));
            if (a != b) edges.push_back((std::min(a, b) << 32) | std::max(a, b));
        }
    std::sort(vertices.begin(), vertices.end());
    std::sort(edges.begin(), edges.end());
    auto v = std::unique(vertices.begin(), vertices.end()) - vertices.begin();
    auto e = std::unique(edges.begin(), edges.end()) - edges.begin();
    return static_cast<int>(v - e + static_cast<std::ptrdiff_t>(chart.size()));
}

std::array<std::vector<std::uint32_t>, 2> bisect_chart(std::span<const std::uint32_t> chart, std::span<const Vec3f> positions,
                                                       std::span<const TriangleIndices> triangles, const TriangleAdjacency& adjacency) {
    SLF_CHECK(chart.size() >= 2, "a chart of one triangle cannot be split");
    SLF_CHECK(std::is_sorted(chart.begin(), chart.end()));
    const std::size_t n = chart.size();
    auto local_of = [&](std::int32_t t) -> std::ptrdiff_t {
        if (t < 0) return -1;
        auto it = std::lower_bound(chart.begin(), chart.end(), static_cast<std::uint32_t>(t));
        return it != chart.end() && *it == static_cast<std::uint32_t>(t) ? it - chart.begin() : -1;
    };
    std::vector<Vec3d> centre(n);
    for (std::size_t i = 0; i < n; ++i) centre[i] = centroid(positions, triangles[chart[i]]);
    auto farthest = [&](std::size_t from) {
        std::size_t best = from == 0 ? 1 : 0;
        double dist = -1;
        for (std::size_t i = 0; i < n; ++i) {
            if (i == from) continue;
            double d = (centre[i] - centre[from]).squaredNorm();
            if (d > dist) {
                dist = d;
                best = i;
            }
        }
        return best;
    };
    std::size_t a = farthest(0);
    std::size_t b = farthest(a);
    std::vector<std::int8_t> part(n, -1);
    std::deque<std::size_t> queue{a, b};
    part[a] = 0;
    part[b] = 1;
    while (!queue.empty()) {
        std::size_t i = queue.front();
        queue.pop_front();
        for (std::int32_t nb : adjacency.neighbour[chart[i]]) {
            std::ptrdiff_t j = local_of(nb);
            if (j < 0 || part[static_cast<std::size_t>(j)] >= 0) continue;
            part[static_cast<std::size_t>(j)] = part[i];
            queue.push_back(static_cast<std::size_t>(j));
        }
    }
    std::array<std::vector<std::uint32_t>, 2> parts;
    for (std::size_t i = 0; i < n; ++i) {
        // Triangles the search did not reach (a chart that is not edge-connected): nearest seed.
        int p = part[i] >= 0 ? part[i] : ((centre[i] - centre[a]).squaredNorm() <= (centre[i] - centre[b]).squaredNorm() ? 0 : 1);
        parts[static_cast<std::size_t>(p)].push_back(chart[i]);
    }
    return parts;
}

}  // namespace slf
