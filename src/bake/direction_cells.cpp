#include "slf/bake/direction_cells.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/directions/frame.h"
#include "slf/directions/hemisphere.h"
#include "slf/directions/parabolic.h"

#include <algorithm>
#include <cmath>

namespace slf {

namespace {

constexpr int kVoronoiDensePoints = 1 << 16;  // dense set that finds each cell's extent
constexpr float kCapMargin = 0.02f;           // radians added to the measured cell radius

Vec3f lift(Vec3f d) {
    d.z() = DirectionCells::kHorizonLift;
    float xy = std::sqrt(std::max(0.0f, 1 - d.z() * d.z()));
    float len = std::hypot(d.x(), d.y());
    if (len > 0) d.x() *= xy / len, d.y() *= xy / len;
    else d = Vec3f(xy, 0, d.z());
    return d;
}

}  // namespace

DirectionCells::DirectionCells(const DirectionSet& set) : m_set(set) {
    const auto kind = set.kind();
    if (kind != DirectionSetKind::Uniform && kind != DirectionSetKind::Explicit) return;
    const size_t n = set.size();
    const std::vector<Vec3f> dense = fibonacci_hemisphere(kVoronoiDensePoints);
    const std::vector<std::uint32_t> nearest = nearest_directions(dense, set.directions());
    std::vector<float> radius(n, 0.0f);
    for (size_t p = 0; p < dense.size(); ++p) {
        size_t d = nearest[p];
        float a = std::acos(std::clamp(dense[p].dot(set.direction(d)), -1.0f, 1.0f));
        radius[d] = std::max(radius[d], a);
    }
    m_cap_cos.resize(n);
    m_neighbour_start.assign(1, 0);
    for (size_t d = 0; d < n; ++d) {
        float r = std::min(radius[d] + kCapMargin, kPi);
        m_cap_cos[d] = std::cos(r);
        // Any point of the cap is within r of d, so its nearest direction is within 2 r of d.
        float c2 = std::cos(std::min(2 * r, kPi));
        for (size_t e = 0; e < n; ++e)
            if (e != d && set.direction(d).dot(set.direction(e)) >= c2) m_neighbours.push_back(static_cast<std::uint32_t>(e));
        m_neighbour_start.push_back(static_cast<std::uint32_t>(m_neighbours.size()));
    }
}

CellSample DirectionCells::sample(std::size_t d, const Vec2f& u) const {
    const float omega = m_set.solid_angle(d);
    switch (m_set.kind()) {
    case DirectionSetKind::Parabolic: {
        const int n = m_set.parameter();
        const int i = static_cast<int>(d % static_cast<size_t>(n)), j = static_cast<int>(d / static_cast<size_t>(n));
        Vec2f uv((i + u.x()) / n, (j + u.y()) / n);
        if (!m_set.in_domain(d)) return {lift(parabolic::direction_from_map(uv)), 1.0f};
        if (!parabolic::in_disk(uv)) return {Vec3f::UnitZ(), 0.0f};
        Vec3f dir = parabolic::direction_from_map(uv);
        if (dir.z() < kHorizonLift) dir = lift(dir);
        return {dir, parabolic::jacobian(uv) / (float(n) * float(n)) / omega};
    }
    case DirectionSetKind::Hemicube: {
        const int n = m_set.parameter();
        const float cell = 2.0f / n;
        const size_t top = static_cast<size_t>(n) * n;
        Vec3f p;
        if (d < top) {
            int i = static_cast<int>(d % static_cast<size_t>(n)), j = static_cast<int>(d / static_cast<size_t>(n));
            p = Vec3f(-1 + (i + u.x()) * cell, -1 + (j + u.y()) * cell, 1);
        } else {
            static const Vec3f kAxes[4][2] = {
                {{1, 0, 0}, {0, 1, 0}}, {{0, 1, 0}, {-1, 0, 0}}, {{-1, 0, 0}, {0, -1, 0}}, {{0, -1, 0}, {1, 0, 0}}};
            size_t r = d - top, per_face = static_cast<size_t>(n) * static_cast<size_t>(n / 2);
            size_t f = r / per_face, rem = r % per_face;
            int k = static_cast<int>(rem / static_cast<size_t>(n)), i = static_cast<int>(rem % static_cast<size_t>(n));
            float a = -1 + (i + u.x()) * cell, z = (k + u.y()) * cell;
            p = kAxes[f][0] + a * kAxes[f][1] + Vec3f(0, 0, std::max(z, kHorizonLift));
        }
        float r2 = p.squaredNorm(), r = std::sqrt(r2);
        return {p / r, cell * cell / (r2 * r) / omega};
    }
    case DirectionSetKind::Ubo81: {
        size_t ring = 0, first = 0;
        while (d >= first + static_cast<size_t>(kUbo81Count[ring])) first += static_cast<size_t>(kUbo81Count[ring++]);
        const int count = kUbo81Count[ring];
        double c0 = std::cos(kUbo81BoundDeg[ring] * kPiD / 180), c1 = std::cos(kUbo81BoundDeg[ring + 1] * kPiD / 180);
        double z = c0 + (c1 - c0) * u.x();
        double phi = 2 * kPiD * (static_cast<double>(d - first) + u.y() - 0.5) / count;
        if (count == 1) phi = 2 * kPiD * u.y();
        z = std::max(z, static_cast<double>(kHorizonLift));
        double s = std::sqrt(std::max(0.0, 1 - z * z));
        return {Vec3f(float(s * std::cos(phi)), float(s * std::sin(phi)), float(z)), 1.0f};
    }
    case DirectionSetKind::Uniform:
    case DirectionSetKind::Explicit: return sample_voronoi(d, u);
    }
    return {};
}

CellSample DirectionCells::sample_voronoi(std::size_t d, const Vec2f& u) const {
    const Vec3f& c = m_set.direction(d);
    const float cap_cos = m_cap_cos[d];
    float z = 1 - u.x() * (1 - cap_cos);
    float s = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * kPi * u.y();
    Frame f = Frame::from_normal(c);
    Vec3f dir = f.to_world(Vec3f(s * std::cos(phi), s * std::sin(phi), z));
    if (dir.z() < 0) return {Vec3f::UnitZ(), 0.0f};
    float own = dir.dot(c);
    for (std::uint32_t k = m_neighbour_start[d]; k < m_neighbour_start[d + 1]; ++k)
        if (dir.dot(m_set.direction(m_neighbours[k])) > own) return {Vec3f::UnitZ(), 0.0f};
    if (dir.z() < kHorizonLift) dir = lift(dir);
    const float cap_area = 2 * kPi * (1 - cap_cos);
    return {dir, cap_area / m_set.solid_angle(d)};
}

}  // namespace slf
