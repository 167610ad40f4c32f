// B. Lévy, S. Petitjean, N. Ray, J. Maillot 2002, "Least Squares Conformal Maps for Automatic
// Texture Atlas Generation", SIGGRAPH (segmentation, LSCM, packing); P. V. Sander, J. Snyder,
// S. J. Gortler, H. Hoppe 2001, "Texture Mapping Progressive Meshes", SIGGRAPH (charts grown over
// face adjacency); J. Jylänki 2010, "A Thousand Ways to Pack the Bin" (skyline packing).
#include "slf/atlas/atlas_generator.h"

#include "slf/atlas/pack.h"
#include "slf/atlas/segment.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>

namespace slf {

namespace {

constexpr double kDegenerateTexelArea = 1e-10;         // triangles at or below this (texels^2) get no chart
constexpr float kDegenerateUvArea = 1e-14f;            // as slf/scene/atlas.cpp: uv triangles it skips
constexpr double kMaxDegenerateUvAreaFraction = 0.01;  // atlas_is_usable(): surface on zero-area uvs
constexpr std::size_t kMaxChartTriangles = 8192;       // larger charts are bisected before LSCM (its cost)

struct Chart {
    std::vector<std::uint32_t> triangles;  // ascending
    Vec3d axis = Vec3d::UnitZ();
};

struct AcceptedChart {
    std::vector<std::uint32_t> triangles;  // ascending
    std::vector<std::uint32_t> vertices;   // welded position ids, ascending
    std::vector<Vec2d> uv;                 // per vertex, texels
    Vec2d anchor = Vec2d::Zero();          // incentre of the triangle with the largest incircle
    double max_area_distortion = 1;
};

struct ChartOutcome {
    bool accepted = false;
    AcceptedChart chart;
    std::array<std::vector<std::uint32_t>, 2> parts;  // when split
    bool collapse = false;                            // a lone triangle no method could map
};

Vec2d incentre(const Vec2d& a, const Vec2d& b, const Vec2d& c, double& radius) {
    const double la = (b - c).norm(), lb = (c - a).norm(), lc = (a - b).norm(), perimeter = la + lb + lc;
    const double area = 0.5 * std::abs((b - a).x() * (c - a).y() - (c - a).x() * (b - a).y());
    radius = perimeter > 0 ? 2 * area / perimeter : 0;
    return perimeter > 0 ? Vec2d((la * a + lb * b + lc * c) / perimeter) : a;
}

}  // namespace

namespace {

// What the charts' parameterisation reads: the input mesh, its welded adjacency, the welded
// positions in texels, the options and the largest chart side that still packs.
struct ChartContext {
    std::span<const Vec3f> positions;
    std::span<const TriangleIndices> triangles;
    const TriangleAdjacency& adjacency;
    const std::vector<Vec3d>& welded_position;
    ParameterizeOptions param_options;
    double max_chart_side;
};

// One chart parameterised (LSCM), or why not: split it (too large, not a disc, flipped or too
// distorted, too long a side) or collapse it (a single triangle that fails).
ChartOutcome process_chart(const Chart& chart, const ChartContext& x) {
    const std::span<const TriangleIndices> triangles = x.triangles;
    const TriangleAdjacency& adjacency = x.adjacency;
    ChartOutcome out;
    const std::size_t nt = chart.triangles.size();
    auto split = [&] {
        if (nt == 1) {
            out.collapse = true;
        } else {
            out.parts = bisect_chart(chart.triangles, x.positions, triangles, adjacency);
        }
        return out;
    };
    // LSCM's sparse solve grows faster than linearly with the chart: very large charts (a
    // million-triangle terrain is one normal cone) are bisected first.
    if (nt > kMaxChartTriangles) return split();
    if (nt > 1 && chart_euler_characteristic(chart.triangles, triangles, adjacency) != 1) return split();
    AcceptedChart& acc = out.chart;
    acc.triangles = chart.triangles;
    for (std::uint32_t t : chart.triangles)
        for (std::uint32_t v : triangles[t]) acc.vertices.push_back(adjacency.welded[v]);
    std::sort(acc.vertices.begin(), acc.vertices.end());
    acc.vertices.erase(std::unique(acc.vertices.begin(), acc.vertices.end()), acc.vertices.end());
    auto local = [&](std::uint32_t v) {
        return static_cast<std::uint32_t>(std::lower_bound(acc.vertices.begin(), acc.vertices.end(), adjacency.welded[v]) -
                                          acc.vertices.begin());
    };
    std::vector<Vec3d> local_positions(acc.vertices.size());
    for (std::size_t i = 0; i < acc.vertices.size(); ++i) local_positions[i] = x.welded_position[acc.vertices[i]];
    std::vector<TriangleIndices> local_triangles(nt);
    for (std::size_t i = 0; i < nt; ++i)
        for (std::size_t k = 0; k < 3; ++k) local_triangles[i][k] = local(triangles[chart.triangles[i]][k]);
    ChartParameterization param = parameterize_chart(local_positions, local_triangles, chart.axis, x.param_options);
    if (!param.ok) return split();
    if (nt > 1) {
        const Eigen::Matrix2d r = Eigen::Rotation2Dd(min_area_rotation(param.uv)).toRotationMatrix();
        Eigen::AlignedBox2d box;
        for (const auto& p : param.uv) box.extend(Vec2d(r * p));
        if (box.sizes().maxCoeff() > x.max_chart_side) return split();
    }
    acc.uv = std::move(param.uv);
    acc.max_area_distortion = param.max_area_distortion;
    double best_radius = -1;
    for (const auto& t : local_triangles) {
        double radius = 0;
        Vec2d c = incentre(acc.uv[t[0]], acc.uv[t[1]], acc.uv[t[2]], radius);
        if (radius > best_radius) {
            best_radius = radius;
            acc.anchor = c;
        }
    }
    out.accepted = true;
    return out;
}

// Every chart parameterised, splitting charts that fail until every part passes; rounds keep
// the chart order independent of the thread count. `collapsed` receives the triangles left
// without a chart.
std::vector<AcceptedChart> parameterize_charts(Segmentation& segmentation, const ChartContext& x, std::vector<std::uint32_t>& collapsed) {
    const std::span<const TriangleIndices> triangles = x.triangles;
    std::vector<Chart> pending(segmentation.charts.size());
    for (std::size_t c = 0; c < pending.size(); ++c) {
        pending[c].triangles = std::move(segmentation.charts[c]);
        pending[c].axis = segmentation.axis[c];
    }
    std::vector<AcceptedChart> accepted;
    for (std::size_t t = 0; t < triangles.size(); ++t)
        if (segmentation.chart[t] < 0) collapsed.push_back(static_cast<std::uint32_t>(t));
    while (!pending.empty()) {
        std::vector<ChartOutcome> outcomes(pending.size());
        parallel_for(pending.size(), 1, [&](std::size_t b, std::size_t e) {
            for (std::size_t i = b; i < e; ++i) outcomes[i] = process_chart(pending[i], x);
        });
        std::vector<Chart> next;
        for (std::size_t i = 0; i < pending.size(); ++i) {
            ChartOutcome& o = outcomes[i];
            if (o.accepted) {
                accepted.push_back(std::move(o.chart));
            } else if (o.collapse) {
                collapsed.insert(collapsed.end(), pending[i].triangles.begin(), pending[i].triangles.end());
            } else {
                for (auto& part : o.parts) next.push_back(Chart{std::move(part), pending[i].axis});
            }
        }
        pending = std::move(next);
    }
    std::sort(collapsed.begin(), collapsed.end());
    return accepted;
}

// The output mesh: one vertex per (chart, input vertex), in order of first use, at its chart's
// packed place.
void build_atlas_mesh(const Mesh& input, const std::vector<Vec3f>& normals, const TriangleAdjacency& adjacency,
                      const std::vector<AcceptedChart>& accepted, const PackedAtlas& packed, GeneratedAtlas& result) {
    const std::span<const Vec3f> positions(input.positions);
    const std::span<const TriangleIndices> triangles(input.triangles);
    Mesh& out = result.mesh;
    out.triangles.resize(triangles.size());
    out.positions.reserve(positions.size() * 5 / 4);
    out.normals.reserve(positions.size() * 5 / 4);
    out.uvs.reserve(positions.size() * 5 / 4);
    std::unordered_map<std::uint64_t, std::uint32_t> vertex_of;
    vertex_of.reserve(positions.size() * 5 / 4);
    const Vec2d inv_size(1.0 / packed.width, 1.0 / packed.height);
    for (std::size_t t = 0; t < triangles.size(); ++t) {
        const std::uint32_t c = result.triangle_chart[t];
        for (std::size_t k = 0; k < 3; ++k) {
            const std::uint32_t v = triangles[t][k];
            const std::uint64_t key = (static_cast<std::uint64_t>(c) << 32) | v;
            auto [it, inserted] = vertex_of.try_emplace(key, static_cast<std::uint32_t>(out.positions.size()));
            if (inserted) {
                Vec2d texel;
                if (c < accepted.size()) {
                    const AcceptedChart& ch = accepted[c];
                    const auto i = static_cast<std::size_t>(
                        std::lower_bound(ch.vertices.begin(), ch.vertices.end(), adjacency.welded[v]) - ch.vertices.begin());
                    texel = packed.placements[c].apply(ch.uv[i]);
                } else {
                    texel = packed.placements[c].apply(Vec2d::Zero());
                }
                out.positions.push_back(positions[v]);
                out.normals.push_back(normals[v]);
                out.uvs.push_back(texel.cwiseProduct(inv_size).cast<float>());
                if (input.material_uvs.size() == positions.size()) out.material_uvs.push_back(input.material_uvs[v]);
                if (input.material_tangents.size() == positions.size()) out.material_tangents.push_back(input.material_tangents[v]);
            }
            out.triangles[t][k] = it->second;
        }
    }
}

}  // namespace

GeneratedAtlas generate_atlas(const Mesh& input, const AtlasOptions& options, const std::string& where) {
    const auto start = std::chrono::steady_clock::now();
    SLF_CHECK(std::isfinite(options.texel_density) && options.texel_density > 0, "texel density > 0");
    SLF_CHECK(options.max_cone_deg > 0 && options.max_cone_deg < 90, "cone half-angle in (0, 90) degrees");
    SLF_CHECK(options.gutter >= 0 && options.min_size >= 1 && options.max_size >= options.min_size);
    SLF_CHECK(options.max_area_distortion >= 1);
    if (input.triangles.empty()) throw Error(where, "a mesh with at least one triangle", "none");
    for (std::size_t t = 0; t < input.triangles.size(); ++t)
        for (std::uint32_t v : input.triangles[t])
            if (v >= input.positions.size())
                throw Error(where, fmt::format("vertex indices below {}", input.positions.size()),
                            fmt::format("{} in triangle {}", v, t));
    for (std::size_t v = 0; v < input.positions.size(); ++v)
        if (!input.positions[v].allFinite())
            throw Error(where, "finite vertex positions", fmt::format("a non-finite one at vertex {}", v));

    double density = options.texel_density;
    if (options.fit_density) {  // the charts' area at most kFitFill of the largest atlas (see the header)
        const double area = input.area();
        if (area > 0 && std::isfinite(area)) density = std::min(density, std::sqrt(kFitFill) * options.max_size / std::sqrt(area));
    }
    std::vector<Vec3f> normals = input.normals;
    if (normals.size() != input.positions.size()) {
        Mesh copy;
        copy.positions = input.positions;
        copy.triangles = input.triangles;
        compute_vertex_normals(copy);
        normals = std::move(copy.normals);
    }
    const std::span<const Vec3f> positions(input.positions);
    const std::span<const TriangleIndices> triangles(input.triangles);

    // 1. Segmentation.
    const TriangleAdjacency adjacency = build_adjacency(positions, triangles);
    SegmentOptions seg_options;
    seg_options.max_cone_deg = options.max_cone_deg;
    seg_options.degenerate_area = kDegenerateTexelArea / (density * density);
    Segmentation segmentation = segment_charts(positions, triangles, adjacency, seg_options);

    std::vector<Vec3d> welded_position(adjacency.welded_count);  // texels
    for (std::size_t v = 0; v < positions.size(); ++v) welded_position[adjacency.welded[v]] = positions[v].cast<double>() * density;

    // 2. Parameterisation.
    ParameterizeOptions param_options;
    param_options.max_area_distortion = options.max_area_distortion;
    param_options.degenerate_area = kDegenerateTexelArea;
    const ChartContext context{positions,       triangles,     adjacency,
                               welded_position, param_options, options.max_size - 2.0 * options.gutter - 2.0};
    std::vector<std::uint32_t> collapsed;  // triangles without a chart
    std::vector<AcceptedChart> accepted = parameterize_charts(segmentation, context, collapsed);

    // 3. Packing (the collapsed triangles share one point, in the last cell), the charts scaled by
    // `scale` (texels of the density reached over texels as parameterised).
    std::vector<PackChart> pack_input(accepted.size() + (collapsed.empty() ? 0 : 1));
    parallel_for(accepted.size(), 16, [&](std::size_t b, std::size_t e) {
        for (std::size_t c = b; c < e; ++c) {
            const AcceptedChart& ch = accepted[c];
            pack_input[c].triangles.resize(ch.triangles.size());
            for (std::size_t i = 0; i < ch.triangles.size(); ++i)
                for (std::size_t k = 0; k < 3; ++k)
                    pack_input[c].triangles[i][k] = static_cast<std::uint32_t>(
                        std::lower_bound(ch.vertices.begin(), ch.vertices.end(), adjacency.welded[triangles[ch.triangles[i]][k]]) -
                        ch.vertices.begin());
        }
    });
    if (!collapsed.empty()) pack_input.back().points = {Vec2d::Zero()};
    PackOptions pack_options;
    pack_options.gutter = options.gutter;
    pack_options.max_size = options.max_size;
    pack_options.min_size = options.min_size;
    auto pack_at = [&](double s) {
        parallel_for(accepted.size(), 16, [&](std::size_t b, std::size_t e) {
            for (std::size_t c = b; c < e; ++c) {
                pack_input[c].points.resize(accepted[c].uv.size());
                for (std::size_t i = 0; i < accepted[c].uv.size(); ++i) pack_input[c].points[i] = accepted[c].uv[i] * s;
                pack_input[c].anchor = accepted[c].anchor * s;
            }
        });
        pack_options.texel_density = density * s;
        return pack_charts(pack_input, pack_options, where);
    };
    double scale = 1;
    PackedAtlas packed;
    for (int attempt = 1;; ++attempt) {
        try {
            packed = pack_at(scale);
            break;
        } catch (const AtlasTooLarge& e) {
            if (!options.fit_density) throw;
            if (attempt >= kMaxFitAttempts)
                throw Error(where,
                            fmt::format("charts that fit a lightmap atlas of at most {0} x {0} texels at some density", options.max_size),
                            fmt::format("{} x {} texels needed for {} charts even at {:.4g} texels per metre (their gutters alone fill "
                                        "the atlas: too many charts for one atlas page)",
                                        e.needed().x(), e.needed().y(), pack_input.size(), density * scale));
            scale *= std::min(0.97, 0.97 * options.max_size / double(e.needed().maxCoeff()));
        }
    }
    if (options.fit_density && density * scale < options.texel_density &&
        std::max(packed.width, packed.height) < 0.8 * options.max_size) {  // lowered too far: one larger try
        const double up = std::min(options.texel_density / (density * scale),
                                   0.95 * options.max_size / std::max(packed.width, packed.height));
        if (up > 1) {
            try {
                packed = pack_at(scale * up);
                scale *= up;
            } catch (const AtlasTooLarge&) {
            }
        }
    }
    if (scale != 1)  // the output's uvs: the very products that were packed
        for (auto& ch : accepted)
            for (auto& uv : ch.uv) uv = uv * scale;

    // 4. The output mesh: one vertex per (chart, input vertex), in order of first use.
    GeneratedAtlas result;
    result.width = packed.width;
    result.height = packed.height;
    result.charts = pack_input.size();
    result.texel_density = density * scale;
    result.triangle_chart.assign(triangles.size(), 0);
    for (std::size_t c = 0; c < accepted.size(); ++c) {
        for (std::uint32_t t : accepted[c].triangles) result.triangle_chart[t] = static_cast<std::uint32_t>(c);
        result.max_area_distortion = std::max(result.max_area_distortion, accepted[c].max_area_distortion);
    }
    for (std::uint32_t t : collapsed) result.triangle_chart[t] = static_cast<std::uint32_t>(accepted.size());

    build_atlas_mesh(input, normals, adjacency, accepted, packed, result);
    compute_vertex_tangents(result.mesh);
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

bool atlas_is_usable(const Mesh& mesh, int width, int height) {
    SLF_CHECK(width > 0 && height > 0);
    if (mesh.triangles.empty() || mesh.uvs.size() != mesh.positions.size()) return false;
    for (const auto& t : mesh.triangles)
        for (std::uint32_t v : t)
            if (v >= mesh.positions.size()) return false;
    for (const Vec2f& uv : mesh.uvs)
        if (!uv.allFinite() || uv.x() < -kEdgeTolerance || uv.x() > 1 + kEdgeTolerance || uv.y() < -kEdgeTolerance ||
            uv.y() > 1 + kEdgeTolerance)
            return false;
    // The rasterisation of slf/scene/atlas.cpp, reduced to two bits per texel: covered at all
    // (min barycentric >= -kEdgeTolerance) and covered deep inside (> kOverlapInterior), which
    // sample_atlas() reports as an overlap when two triangles share it.
    constexpr std::uint8_t kCovered = 1, kDeep = 2;
    std::vector<std::uint8_t> texel(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0);
    double total_area = 0, degenerate_area = 0;
    for (std::size_t ti = 0; ti < mesh.triangles.size(); ++ti) {
        const auto& tri = mesh.triangles[ti];
        const double area_3d = 0.5 * (mesh.positions[tri[1]] - mesh.positions[tri[0]])
                                         .cross(mesh.positions[tri[2]] - mesh.positions[tri[0]])
                                         .cast<double>()
                                         .norm();
        total_area += area_3d;
        const Vec2f a = mesh.uvs[tri[0]], b = mesh.uvs[tri[1]], c = mesh.uvs[tri[2]];
        const float area = (b - a).x() * (c - a).y() - (c - a).x() * (b - a).y();
        if (std::abs(area) < kDegenerateUvArea) {
            degenerate_area += area_3d;
            continue;
        }
        const float umin = std::min({a.x(), b.x(), c.x()}), umax = std::max({a.x(), b.x(), c.x()});
        const float vmin = std::min({a.y(), b.y(), c.y()}), vmax = std::max({a.y(), b.y(), c.y()});
        const int x0 = std::max(0, static_cast<int>(std::floor(umin * width - 0.5f)));
        const int x1 = std::min(width - 1, static_cast<int>(std::ceil(umax * width - 0.5f)));
        const int y0 = std::max(0, static_cast<int>(std::floor(vmin * height - 0.5f)));
        const int y1 = std::min(height - 1, static_cast<int>(std::ceil(vmax * height - 0.5f)));
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const Vec2f p((x + 0.5f) / width, (y + 0.5f) / height);
                const float w0 = ((b - p).x() * (c - p).y() - (c - p).x() * (b - p).y()) / area;
                const float w1 = ((c - p).x() * (a - p).y() - (a - p).x() * (c - p).y()) / area;
                const float w2 = 1.0f - w0 - w1;
                const float m = std::min({w0, w1, w2});
                if (m < -kEdgeTolerance) continue;
                std::uint8_t& s = texel[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)];
                if (m > kOverlapInterior) {
                    if (s & kDeep) return false;
                    s |= kDeep;
                }
                s |= kCovered;
            }
    }
    if (std::none_of(texel.begin(), texel.end(), [](std::uint8_t s) { return s != 0; })) return false;
    return degenerate_area <= kMaxDegenerateUvAreaFraction * total_area;
}

}  // namespace slf
