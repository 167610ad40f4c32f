// B. Lévy, S. Petitjean, N. Ray, J. Maillot 2002, "Least Squares Conformal Maps for Automatic
// Texture Atlas Generation", SIGGRAPH (conformal energy, pinned farthest pair, sparse least
// squares); D. Eberly 2008, "The Method of Separating Axes", Geometric Tools (triangle overlap).
#include "slf/atlas/parameterize.h"

#include "slf/core/error.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>

namespace slf {

namespace {

double signed_area(const Vec2d& a, const Vec2d& b, const Vec2d& c) {
    return 0.5 * ((b - a).x() * (c - a).y() - (c - a).x() * (b - a).y());
}

double area_3d(std::span<const Vec3d> p, const TriangleIndices& t) { return 0.5 * (p[t[1]] - p[t[0]]).cross(p[t[2]] - p[t[0]]).norm(); }

std::size_t farthest_from(std::span<const Vec3d> p, std::size_t from) {
    std::size_t best = from;
    double dist = -1;
    for (std::size_t i = 0; i < p.size(); ++i)
        if (double d = (p[i] - p[from]).squaredNorm(); d > dist) {
            dist = d;
            best = i;
        }
    return best;
}

// Orthonormal (t, b) with t x b = axis.
void plane_basis(const Vec3d& axis, Vec3d& t, Vec3d& b) {
    Vec3d helper = std::abs(axis.x()) < 0.9 ? Vec3d::UnitX() : Vec3d::UnitY();
    t = helper.cross(axis).normalized();
    b = axis.cross(t);
}

}  // namespace

bool lscm(std::span<const Vec3d> positions, std::span<const TriangleIndices> triangles, std::vector<Vec2d>& uv) {
    const std::size_t n = positions.size();
    if (n < 3 || triangles.empty()) return false;
    // Pins: an approximate farthest pair (two sweeps), at their 3D distance along u.
    const std::size_t pin_a = farthest_from(positions, 0);
    const std::size_t pin_b = farthest_from(positions, pin_a);
    const double span = (positions[pin_b] - positions[pin_a]).norm();
    if (!(span > 0)) return false;
    std::vector<std::int64_t> column(n);  // free variable index of u (v is +1); -1: pinned
    std::int64_t free_count = 0;
    for (std::size_t v = 0; v < n; ++v) column[v] = (v == pin_a || v == pin_b) ? -1 : 2 * free_count++;
    if (free_count == 0) return false;
    uv.assign(n, Vec2d::Zero());
    uv[pin_b] = Vec2d(span, 0);

    // Per triangle, in a local orthonormal frame of its plane with corners q0, q1, q2
    // (counter-clockwise about the face normal) and e_j = q_{j+2} - q_{j+1}, the conformal residual
    // of (u, v) is  u_x - v_y = sum_j (-e_jy u_j - e_jx v_j) / 2A  and  u_y + v_x =
    // sum_j (e_jx u_j - e_jy v_j) / 2A; the energy A |residual|^2 gives rows scaled by 1 / (2 sqrt A).
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(triangles.size() * 12);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(2 * triangles.size()));
    Eigen::Index row = 0;
    for (const auto& t : triangles) {
        const Vec3d e1 = positions[t[1]] - positions[t[0]], e2 = positions[t[2]] - positions[t[0]];
        const Vec3d nrm = e1.cross(e2);
        const double twice_area = nrm.norm(), len1 = e1.norm();
        if (!(twice_area > 0) || !(len1 > 0)) continue;
        const Vec3d x_axis = e1 / len1, y_axis = (nrm / twice_area).cross(x_axis);
        const std::array<Vec2d, 3> q = {Vec2d(0, 0), Vec2d(len1, 0), Vec2d(e2.dot(x_axis), e2.dot(y_axis))};
        const double scale = 1.0 / (2.0 * std::sqrt(0.5 * twice_area));
        for (std::size_t j = 0; j < 3; ++j) {
            const Vec2d e = q[(j + 2) % 3] - q[(j + 1) % 3];
            const double cu1 = -e.y() * scale, cv1 = -e.x() * scale;  // row of u_x - v_y
            const double cu2 = e.x() * scale, cv2 = -e.y() * scale;   // row of u_y + v_x
            const std::uint32_t v = t[j];
            if (column[v] >= 0) {
                const auto c = static_cast<Eigen::Index>(column[v]);
                entries.emplace_back(row, c, cu1);
                entries.emplace_back(row, c + 1, cv1);
                entries.emplace_back(row + 1, c, cu2);
                entries.emplace_back(row + 1, c + 1, cv2);
            } else {
                rhs[row] -= cu1 * uv[v].x() + cv1 * uv[v].y();
                rhs[row + 1] -= cu2 * uv[v].x() + cv2 * uv[v].y();
            }
        }
        row += 2;
    }
    Eigen::SparseMatrix<double> a(row, 2 * free_count);
    a.setFromTriplets(entries.begin(), entries.end());
    const Eigen::SparseMatrix<double> at = a.transpose();
    const Eigen::SparseMatrix<double> normal = at * a;
    const Eigen::VectorXd b = at * rhs.head(row);
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
    if (solver.info() != Eigen::Success) return false;
    const Eigen::VectorXd x = solver.solve(b);
    if (solver.info() != Eigen::Success || !x.allFinite()) return false;
    for (std::size_t v = 0; v < n; ++v)
        if (column[v] >= 0) uv[v] = Vec2d(x[column[v]], x[column[v] + 1]);
    return true;
}

std::vector<Vec2d> planar_projection(std::span<const Vec3d> positions, const Vec3d& axis) {
    Vec3d t, b;
    plane_basis(axis, t, b);
    std::vector<Vec2d> uv(positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i) uv[i] = Vec2d(positions[i].dot(t), positions[i].dot(b));
    return uv;
}

bool triangles_overlap(const std::array<Vec2d, 3>& a, const std::array<Vec2d, 3>& b, double tolerance) {
    auto separated_along = [&](const Vec2d& axis) {
        double len = axis.norm();
        if (!(len > 0)) return false;  // a zero-length edge separates nothing
        double amin = a[0].dot(axis), amax = amin, bmin = b[0].dot(axis), bmax = bmin;
        for (int k = 1; k < 3; ++k) {
            double pa = a[static_cast<std::size_t>(k)].dot(axis), pb = b[static_cast<std::size_t>(k)].dot(axis);
            amin = std::min(amin, pa);
            amax = std::max(amax, pa);
            bmin = std::min(bmin, pb);
            bmax = std::max(bmax, pb);
        }
        return std::min(amax, bmax) - std::max(amin, bmin) <= tolerance * len;
    };
    for (const auto* tri : {&a, &b})
        for (std::size_t k = 0; k < 3; ++k) {
            Vec2d e = (*tri)[(k + 1) % 3] - (*tri)[k];
            if (separated_along(Vec2d(-e.y(), e.x()))) return false;
        }
    return true;
}

bool chart_self_overlaps(std::span<const Vec2d> uv, std::span<const TriangleIndices> triangles, double tolerance) {
    const std::size_t n = triangles.size();
    if (n < 2) return false;
    std::vector<Eigen::AlignedBox2d> box(n);
    Eigen::AlignedBox2d all;
    double mean_side = 0;
    for (std::size_t i = 0; i < n; ++i) {
        for (auto v : triangles[i]) box[i].extend(uv[v]);
        all.extend(box[i]);
        mean_side += box[i].sizes().maxCoeff();
    }
    mean_side /= static_cast<double>(n);
    const Vec2d extent = all.sizes();
    constexpr double kMaxCellsPerSide = 1024;
    const double cell = std::max({mean_side, extent.maxCoeff() / kMaxCellsPerSide, 1e-300});
    const auto nx = static_cast<std::int64_t>(extent.x() / cell) + 1, ny = static_cast<std::int64_t>(extent.y() / cell) + 1;
    auto cell_of = [&](double value, double origin, std::int64_t count) {
        return std::clamp(static_cast<std::int64_t>(std::floor((value - origin) / cell)), std::int64_t{0}, count - 1);
    };
    // Bucket triangles by the cells their boxes touch (counting sort into one array).
    std::vector<std::uint32_t> start(static_cast<std::size_t>(nx * ny) + 1, 0);
    auto for_cells = [&](std::size_t i, auto&& fn) {
        const std::int64_t x0 = cell_of(box[i].min().x(), all.min().x(), nx), x1 = cell_of(box[i].max().x(), all.min().x(), nx);
        const std::int64_t y0 = cell_of(box[i].min().y(), all.min().y(), ny), y1 = cell_of(box[i].max().y(), all.min().y(), ny);
        for (std::int64_t y = y0; y <= y1; ++y)
            for (std::int64_t x = x0; x <= x1; ++x) fn(static_cast<std::size_t>(y * nx + x));
    };
    for (std::size_t i = 0; i < n; ++i) for_cells(i, [&](std::size_t c) { ++start[c + 1]; });
    for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1), items(start.back());
    for (std::size_t i = 0; i < n; ++i) for_cells(i, [&](std::size_t c) { items[fill[c]++] = static_cast<std::uint32_t>(i); });
    auto corners = [&](std::size_t i) {
        const auto& t = triangles[i];
        return std::array<Vec2d, 3>{uv[t[0]], uv[t[1]], uv[t[2]]};
    };
    for (std::int64_t cy = 0; cy < ny; ++cy)
        for (std::int64_t cx = 0; cx < nx; ++cx) {
            const auto c = static_cast<std::size_t>(cy * nx + cx);
            for (std::uint32_t p = start[c]; p < start[c + 1]; ++p)
                for (std::uint32_t q = p + 1; q < start[c + 1]; ++q) {
                    const std::size_t i = items[p], j = items[q];
                    const Eigen::AlignedBox2d both = box[i].intersection(box[j]);
                    if (both.isEmpty() || (both.sizes().array() <= tolerance).any()) continue;
                    // Test each pair once: in the cell holding the lower corner of the boxes' overlap.
                    if (cell_of(both.min().x(), all.min().x(), nx) != cx || cell_of(both.min().y(), all.min().y(), ny) != cy) continue;
                    if (triangles_overlap(corners(i), corners(j), tolerance)) return true;
                }
        }
    return false;
}

ChartCheck normalise_and_check(std::span<const Vec3d> positions, std::span<const TriangleIndices> triangles, std::vector<Vec2d>& uv,
                               const ParameterizeOptions& options) {
    ChartCheck check;
    for (const auto& p : uv)
        if (!p.allFinite()) {
            check.failure = "not finite";
            return check;
        }
    double total_3d = 0, total_uv = 0;
    for (const auto& t : triangles) {
        total_3d += area_3d(positions, t);
        total_uv += signed_area(uv[t[0]], uv[t[1]], uv[t[2]]);
    }
    if (!(total_uv > 0) || !(total_3d > 0)) {
        check.failure = "flipped";
        return check;
    }
    const double scale = std::sqrt(total_3d / total_uv);
    for (auto& p : uv) p *= scale;
    for (const auto& t : triangles) {
        const double a3 = area_3d(positions, t);
        if (!(a3 > options.degenerate_area)) continue;
        const double au = signed_area(uv[t[0]], uv[t[1]], uv[t[2]]);
        if (!(au > 0)) {
            check.failure = "flipped";
            return check;
        }
        const double ratio = au / a3;
        check.max_area_distortion = std::max({check.max_area_distortion, ratio, 1.0 / ratio});
    }
    if (check.max_area_distortion > options.max_area_distortion) {
        check.failure = "distorted";
        return check;
    }
    if (chart_self_overlaps(uv, triangles, options.overlap_tolerance)) {
        check.failure = "overlapping";
        return check;
    }
    check.ok = true;
    return check;
}

ChartParameterization parameterize_chart(std::span<const Vec3d> positions_in, std::span<const TriangleIndices> triangles,
                                         const Vec3d& cone_axis, const ParameterizeOptions& options) {
    SLF_CHECK(!triangles.empty());
    ChartParameterization result;
    // Centre the chart: keeps the solve well conditioned far from the origin.
    Vec3d centre = Vec3d::Zero();
    for (const auto& p : positions_in) centre += p;
    centre /= static_cast<double>(std::max<std::size_t>(positions_in.size(), 1));
    std::vector<Vec3d> positions(positions_in.size());
    for (std::size_t i = 0; i < positions.size(); ++i) positions[i] = positions_in[i] - centre;

    auto accept = [&](std::vector<Vec2d> uv, ChartMethod method) {
        ChartCheck check = normalise_and_check(positions, triangles, uv, options);
        if (!check.ok) return false;
        result.ok = true;
        result.method = method;
        result.uv = std::move(uv);
        result.max_area_distortion = check.max_area_distortion;
        return true;
    };

    Vec3d mean = Vec3d::Zero();
    std::vector<Vec3d> normal(triangles.size());
    for (std::size_t i = 0; i < triangles.size(); ++i) {
        const auto& t = triangles[i];
        Vec3d c = (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]);
        mean += c;  // area-weighted
        double len = c.norm();
        normal[i] = len > 0 ? Vec3d(c / len) : Vec3d::Zero();
    }
    const bool has_mean = mean.norm() > 0;
    if (has_mean) mean.normalize();

    if (triangles.size() == 1 && has_mean) {
        if (accept(planar_projection(positions, mean), ChartMethod::single_triangle)) return result;
    }
    double min_cos = 1;
    for (const auto& nrm : normal) min_cos = std::min(min_cos, nrm.dot(mean));
    const bool nearly_flat = has_mean && min_cos >= std::cos(options.planar_shortcut_deg * kPiD / 180.0);
    if (nearly_flat && accept(planar_projection(positions, mean), ChartMethod::planar_mean_normal)) return result;
    if (std::vector<Vec2d> uv; lscm(positions, triangles, uv) && accept(std::move(uv), ChartMethod::lscm)) return result;
    if (!nearly_flat && has_mean && accept(planar_projection(positions, mean), ChartMethod::planar_mean_normal)) return result;
    if (cone_axis.norm() > 0 && accept(planar_projection(positions, cone_axis.normalized()), ChartMethod::planar_cone_axis))
        return result;
    return result;
}

}  // namespace slf
