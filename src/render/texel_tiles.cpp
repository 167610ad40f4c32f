// Tiles of the texel-space pass and their per-frame culling (see the header).
#include "slf/render/texel_tiles.h"

#include "slf/core/error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

namespace slf {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// A point of a triangle clipped in uv: its level texel coordinates and barycentrics.
struct ClipVertex {
    Vec2f st;
    Vec3f bary;
};

// Sutherland-Hodgman against the axis-aligned box [lo, hi] (level texel coordinates).
std::vector<ClipVertex> clip_to_box(std::vector<ClipVertex> poly, const Vec2f& lo, const Vec2f& hi) {
    for (int axis = 0; axis < 2 && !poly.empty(); ++axis)
        for (int side = 0; side < 2 && !poly.empty(); ++side) {
            const float bound = side == 0 ? lo[axis] : hi[axis];
            auto inside = [&](const ClipVertex& v) { return side == 0 ? v.st[axis] >= bound : v.st[axis] <= bound; };
            std::vector<ClipVertex> out;
            for (std::size_t i = 0; i < poly.size(); ++i) {
                const ClipVertex& a = poly[i];
                const ClipVertex& b = poly[(i + 1) % poly.size()];
                const bool ia = inside(a), ib = inside(b);
                if (ia) out.push_back(a);
                if (ia != ib) {
                    const float t = (bound - a.st[axis]) / (b.st[axis] - a.st[axis]);
                    out.push_back({a.st + t * (b.st - a.st), a.bary + t * (b.bary - a.bary)});
                }
            }
            poly = std::move(out);
        }
    return poly;
}

// Largest and smallest world length of one level-0 texel on the triangle: the singular values
// of d(position) / d(texel); infinite and zero for degenerate uvs.
std::pair<float, float> texel_extents(const Vec3f (&p)[3], const Vec2f (&st0)[3]) {
    const Vec2f d1 = st0[1] - st0[0], d2 = st0[2] - st0[0];
    const float det = d1.x() * d2.y() - d1.y() * d2.x();
    const float scale = std::max(d1.squaredNorm(), d2.squaredNorm());
    if (!(std::abs(det) > 1e-6f * scale) || !(scale > 0)) return {kInf, 0.0f};
    Eigen::Matrix<float, 3, 2> e;
    e.col(0) = p[1] - p[0];
    e.col(1) = p[2] - p[0];
    Eigen::Matrix2f d;
    d << d1.x(), d2.x(), d1.y(), d2.y();
    const Eigen::Matrix<float, 3, 2> j = e * d.inverse();
    const Eigen::Matrix2f jtj = j.transpose() * j;
    const float tr = jtj.trace(), dt = jtj.determinant();
    const float disc = std::sqrt(std::max(0.0f, 0.25f * tr * tr - dt));
    return {std::sqrt(std::max(0.0f, 0.5f * tr + disc)) * 1.0001f, std::sqrt(std::max(0.0f, 0.5f * tr - disc)) * 0.9999f};
}

}  // namespace

TexelTiles compute_texel_tiles(const Mesh& mesh, const LevelPacking& packing, int tile_size) {
    SLF_CHECK(tile_size > 0 && !packing.size.empty(), "texel tiles of an empty packing");
    TexelTiles out;
    out.tile_size = tile_size;
    const float w0 = static_cast<float>(packing.size[0][0]), h0 = static_cast<float>(packing.size[0][1]);
    const std::size_t tris = mesh.triangles.size();
    std::vector<Vec3f> face_normal(tris);
    std::vector<float> extent(tris), min_extent(tris);
    for (std::size_t i = 0; i < tris; ++i) {
        const auto& t = mesh.triangles[i];
        const Vec3f p[3] = {mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]};
        const Vec2f st0[3] = {mesh.uvs[t[0]].cwiseProduct(Vec2f(w0, h0)), mesh.uvs[t[1]].cwiseProduct(Vec2f(w0, h0)),
                              mesh.uvs[t[2]].cwiseProduct(Vec2f(w0, h0))};
        const Vec3f n = (p[1] - p[0]).cross(p[2] - p[0]);
        face_normal[i] = n.norm() > 0 ? Vec3f(n.normalized()) : Vec3f::Zero();
        std::tie(extent[i], min_extent[i]) = texel_extents(p, st0);
    }
    for (std::size_t l = 0; l < packing.size.size(); ++l) {
        const int wl = packing.size[l][0], hl = packing.size[l][1];
        const int ntx = (wl + tile_size - 1) / tile_size, nty = (hl + tile_size - 1) / tile_size;
        out.grid_tiles += static_cast<std::size_t>(ntx) * static_cast<std::size_t>(nty);
        const float scale = std::ldexp(1.0f, -static_cast<int>(l));
        struct Accum {
            Vec3f lo = Vec3f::Constant(kInf), hi = Vec3f::Constant(-kInf);
            Vec3f normal_sum = Vec3f::Zero();
            float extent = 0, min_extent = kInf;
            bool degenerate_normal = false;
            std::vector<std::uint32_t> triangles;
        };
        std::vector<Accum> acc(static_cast<std::size_t>(ntx) * static_cast<std::size_t>(nty));
        for (std::size_t i = 0; i < tris; ++i) {
            const auto& t = mesh.triangles[i];
            std::vector<ClipVertex> tri(3);
            Vec2f lo = Vec2f::Constant(kInf), hi = Vec2f::Constant(-kInf);
            for (int c = 0; c < 3; ++c) {
                tri[static_cast<std::size_t>(c)] = {mesh.uvs[t[static_cast<std::size_t>(c)]].cwiseProduct(Vec2f(w0, h0)) * scale,
                                                    Vec3f::Unit(c)};
                lo = lo.cwiseMin(tri[static_cast<std::size_t>(c)].st), hi = hi.cwiseMax(tri[static_cast<std::size_t>(c)].st);
            }
            const float m = static_cast<float>(kTexelTileMargin);
            const int tx0 = std::max(0, static_cast<int>(std::floor((lo.x() - m) / static_cast<float>(tile_size))));
            const int ty0 = std::max(0, static_cast<int>(std::floor((lo.y() - m) / static_cast<float>(tile_size))));
            const int tx1 = std::min(ntx - 1, static_cast<int>(std::floor((hi.x() + m) / static_cast<float>(tile_size))));
            const int ty1 = std::min(nty - 1, static_cast<int>(std::floor((hi.y() + m) / static_cast<float>(tile_size))));
            const Vec3f p[3] = {mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]};
            const bool degenerate_uv = !std::isfinite(extent[i]);
            for (int ty = ty0; ty <= ty1; ++ty)
                for (int tx = tx0; tx <= tx1; ++tx) {
                    // The tile's texels [x0, x1) x [y0, y1), grown by the margin, clamped to the level
                    // as the samplers clamp their coordinates.
                    Vec2f blo(static_cast<float>(tx * tile_size) - m, static_cast<float>(ty * tile_size) - m);
                    Vec2f bhi(static_cast<float>(std::min(wl, (tx + 1) * tile_size)) + m,
                              static_cast<float>(std::min(hl, (ty + 1) * tile_size)) + m);
                    if (tx == 0) blo.x() = -kInf;
                    if (ty == 0) blo.y() = -kInf;
                    if (tx == ntx - 1) bhi.x() = kInf;
                    if (ty == nty - 1) bhi.y() = kInf;
                    Accum& a = acc[static_cast<std::size_t>(ty) * static_cast<std::size_t>(ntx) + static_cast<std::size_t>(tx)];
                    if (degenerate_uv) {
                        // No affine uv -> surface map: the whole triangle.
                        for (const Vec3f& q : p) a.lo = a.lo.cwiseMin(q), a.hi = a.hi.cwiseMax(q);
                    } else {
                        const std::vector<ClipVertex> poly = clip_to_box(tri, blo, bhi);
                        if (poly.empty()) continue;
                        for (const ClipVertex& v : poly) {
                            const Vec3f q = v.bary.x() * p[0] + v.bary.y() * p[1] + v.bary.z() * p[2];
                            a.lo = a.lo.cwiseMin(q), a.hi = a.hi.cwiseMax(q);
                        }
                    }
                    a.normal_sum += face_normal[i];
                    a.degenerate_normal = a.degenerate_normal || face_normal[i].isZero();
                    a.extent = std::max(a.extent, extent[i]);
                    a.min_extent = std::min(a.min_extent, min_extent[i]);
                    a.triangles.push_back(static_cast<std::uint32_t>(i));
                }
        }
        for (int ty = 0; ty < nty; ++ty)
            for (int tx = 0; tx < ntx; ++tx) {
                const Accum& a = acc[static_cast<std::size_t>(ty) * static_cast<std::size_t>(ntx) + static_cast<std::size_t>(tx)];
                if (a.triangles.empty()) continue;
                TexelTile tile;
                tile.level = static_cast<int>(l);
                tile.rect = {packing.origin[l][0] + tx * tile_size, packing.origin[l][1] + ty * tile_size,
                             std::min(tile_size, wl - tx * tile_size), std::min(tile_size, hl - ty * tile_size)};
                tile.center = 0.5f * (a.lo + a.hi);
                // Half the box diagonal, grown for the float rounding of the clipped points.
                tile.radius = 0.5f * (a.hi - a.lo).norm() * 1.0001f + 1e-7f * tile.center.norm();
                tile.max_texel_extent = a.extent;
                tile.min_texel_extent = a.min_extent;
                const float len = a.normal_sum.norm();
                if (!a.degenerate_normal && len > 1e-3f) {
                    tile.cone_axis = a.normal_sum / len;
                    float c = 1.0f;
                    for (std::uint32_t i : a.triangles) c = std::min(c, tile.cone_axis.dot(face_normal[i]));
                    // Slack for the float error of the normals (1e-4 ~ 0.8 degrees near a zero angle).
                    tile.cone_cos = c - 1e-4f;
                    tile.cone_sin = std::sqrt(std::max(0.0f, 1.0f - tile.cone_cos * tile.cone_cos));
                }
                out.tiles.push_back(tile);
            }
    }
    return out;
}

TileCuller::TileCuller(const Mat4f& vp, const Vec3f& eye, const Vec2f& viewport, int levels, float lod_bias, bool trilinear,
                       bool back_faces_culled)
    : m_eye(eye), m_levels(levels), m_lod_bias(lod_bias), m_trilinear(trilinear), m_back_faces_culled(back_faces_culled) {
    // Gribb and Hartmann 2001, "Fast Extraction of Viewing Frustum Planes from the World-View-
    // Projection Matrix": left, right, bottom, top, near, far.
    const Eigen::Vector4f r0 = vp.row(0), r1 = vp.row(1), r2 = vp.row(2), r3 = vp.row(3);
    const Eigen::Vector4f planes[6] = {r3 + r0, r3 - r0, r3 + r1, r3 - r1, r3 + r2, r3 - r2};
    for (int i = 0; i < 6; ++i) {
        const float n = planes[i].head<3>().norm();
        m_planes[static_cast<std::size_t>(i)] = n > 0 ? Eigen::Vector4f(planes[i] / n) : Eigen::Vector4f(0, 0, 0, 1);
    }
    // A perspective camera (Camera::projection): row 3 is minus the view's forward axis, rows 0
    // and 1 its right and up axes scaled by the focal terms. The pixel pitch on the image plane
    // at distance 1 is 2 / (size * focal); rays through neighbouring pixels at the image corner
    // (tan^2 = rho^2) are cos^2 of that apart.
    const float w_axis = r3.head<3>().norm(), fx = r0.head<3>().norm(), fy = r1.head<3>().norm();
    const bool perspective = std::abs(w_axis - 1.0f) < 1e-3f && fx > 0 && fy > 0 && viewport.x() > 0 && viewport.y() > 0;
    if (perspective) {
        const float pitch = std::min(2.0f / (viewport.x() * fx), 2.0f / (viewport.y() * fy));
        const float corner2 = 1.0f / (fx * fx) + 1.0f / (fy * fy);
        m_min_angle_per_pixel = 0.999f * pitch / (1.0f + corner2);
        // On the axis, where neighbouring rays are furthest apart.
        m_max_angle_per_pixel = 1.001f * std::max(2.0f / (viewport.x() * fx), 2.0f / (viewport.y() * fy));
    }
}

float TileCuller::max_lambda(const TexelTile& tile) const {
    if (!(m_max_angle_per_pixel > 0) || !(tile.min_texel_extent > 0) || tile.cone_cos <= 0) return kInf;
    const Vec3f d = m_eye - tile.center;
    const float dist = d.norm();
    if (!(dist > tile.radius)) return kInf;
    // Angles between a normal n of the cone and a view direction towards the eye from a point
    // of the sphere lie within phi +- delta, phi the axis's angle to the centre's view direction.
    const float phi = std::acos(std::clamp(tile.cone_axis.dot(d) / dist, -1.0f, 1.0f));
    const float delta = std::asin(std::min(1.0f, tile.radius / dist)) + std::acos(std::clamp(tile.cone_cos, -1.0f, 1.0f));
    const float lo = phi - delta, hi = phi + delta;
    constexpr float kHalfPi = 1.57079632679f;
    if (lo <= kHalfPi && hi >= kHalfPi) return kInf;  // grazing somewhere: no bound
    // |cos| of the incidence (open meshes: from either side), at least this.
    const float min_cos = std::min(std::abs(std::cos(std::max(lo, 0.0f))), std::abs(std::cos(std::min(hi, 3.14159265f))));
    if (!(min_cos > kMinBoundedCos)) return kInf;
    // A pixel's footprint on the surface is at most (farthest distance x widest angle) / cos.
    const float footprint = (dist + tile.radius) * m_max_angle_per_pixel / min_cos;
    return std::log2(footprint / tile.min_texel_extent) + m_lod_bias;
}

bool TileCuller::in_frustum(const TexelTile& tile) const {
    const Eigen::Vector4f c(tile.center.x(), tile.center.y(), tile.center.z(), 1.0f);
    const float slack = tile.radius * 1.001f + 1e-6f * (1.0f + tile.center.norm());
    for (const auto& p : m_planes)
        if (p.dot(c) < -slack) return false;
    return true;
}

bool TileCuller::back_facing(const TexelTile& tile) const {
    if (tile.cone_cos <= 0) return false;
    // Every normal n of the cone and point x of the sphere: dot(n, x - eye) > 0, i.e. the eye
    // behind every triangle's plane. With d = centre - eye and phi the angle of d to the axis,
    // min over the cone of dot(n, d) = |d| cos(phi + theta), and the sphere adds at most r.
    const Vec3f d = tile.center - m_eye;
    const float along = tile.cone_axis.dot(d), across = tile.cone_axis.cross(d).norm();
    return along * tile.cone_cos - across * tile.cone_sin > tile.radius + 1e-3f * d.norm();
}

float TileCuller::min_lambda(const TexelTile& tile) const {
    const float dist = (tile.center - m_eye).norm() - tile.radius;
    if (!(dist > 0) || !(m_min_angle_per_pixel > 0) || !std::isfinite(tile.max_texel_extent) || !(tile.max_texel_extent > 0))
        return -kInf;
    return std::log2(dist * m_min_angle_per_pixel / tile.max_texel_extent) + m_lod_bias;
}

bool TileCuller::visible(const TexelTile& tile) const {
    if (tile.level >= m_levels) return false;  // levels above the highest drawn are not shaded
    if (!in_frustum(tile)) return false;
    if (m_back_faces_culled && back_facing(tile)) return false;
    // Nearest and bilinear read level round(lambda): a level below the top only where
    // lambda < level + 0.5; trilinear floor(lambda) and the next: where lambda < level + 1.
    const float reach = m_trilinear ? 1.0f : 0.5f;
    if (tile.level < m_levels - 1 && min_lambda(tile) - kLodSlack >= static_cast<float>(tile.level) + reach) return false;
    // And a level above the bottom only where lambda >= level - 0.5 (nearest, bilinear) or
    // level - 1 (trilinear): llvmpipe's rho never exceeds the Euclidean one, so its lambda is at
    // most this bound, less the slack of its log2.
    if (tile.level > 0 && max_lambda(tile) + kLodUpperSlack < static_cast<float>(tile.level) - reach) return false;
    return true;
}

}  // namespace slf
