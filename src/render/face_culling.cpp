// Closed-mesh detection for back-face culling (see the header).
#include "slf/render/face_culling.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>
#include <vector>

namespace slf {

namespace {

// Union-find over vertex indices.
std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
}

// Welded id per vertex: vertices within `eps` (max norm) of each other share one, found through
// a hash grid of cell `eps` (each vertex checks the 27 cells around its own).
std::vector<std::uint32_t> weld(const std::vector<Vec3f>& positions, float eps) {
    const auto n = static_cast<std::uint32_t>(positions.size());
    std::vector<std::uint32_t> parent(n);
    std::iota(parent.begin(), parent.end(), 0u);
    auto cell_of = [&](const Vec3f& p) {
        return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / eps)), static_cast<int>(std::floor(p.y() / eps)),
                               static_cast<int>(std::floor(p.z() / eps)));
    };
    auto key = [](const Eigen::Vector3i& c) {
        return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.x()) & 0x1fffff) << 42) ^
               (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.y()) & 0x1fffff) << 21) ^
               static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.z()) & 0x1fffff);
    };
    std::unordered_multimap<std::uint64_t, std::uint32_t> grid;
    grid.reserve(n);
    for (std::uint32_t i = 0; i < n; ++i) {
        const Vec3f& p = positions[i];
        const Eigen::Vector3i c = cell_of(p);
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const auto range = grid.equal_range(key(c + Eigen::Vector3i(dx, dy, dz)));
                    for (auto it = range.first; it != range.second; ++it)
                        if ((positions[it->second] - p).cwiseAbs().maxCoeff() <= eps)
                            parent[find_root(parent, i)] = find_root(parent, it->second);
                }
        grid.emplace(key(c), i);
    }
    for (std::uint32_t i = 0; i < n; ++i) parent[i] = find_root(parent, i);
    return parent;
}

}  // namespace

bool is_closed_mesh(const Mesh& mesh) {
    if (mesh.triangles.empty() || mesh.positions.empty()) return false;
    Vec3f lo = mesh.positions[0], hi = lo;
    for (const Vec3f& p : mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    const float diagonal = (hi - lo).norm();
    if (!(diagonal > 0) || !std::isfinite(diagonal)) return false;
    const std::vector<std::uint32_t> id = weld(mesh.positions, kWeldRelative * diagonal);
    // Directed edge (a, b) -> uses; closed iff each is used once and its reverse once.
    std::unordered_map<std::uint64_t, int> edges;
    edges.reserve(mesh.triangles.size() * 3);
    auto edge_key = [](std::uint32_t a, std::uint32_t b) { return (static_cast<std::uint64_t>(a) << 32) | b; };
    std::size_t used = 0;
    for (const auto& t : mesh.triangles) {
        const std::uint32_t a = id[t[0]], b = id[t[1]], c = id[t[2]];
        if (a == b || b == c || c == a) continue;  // degenerate after welding: draws nothing
        for (const auto& [u, v] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}})
            if (++edges[edge_key(u, v)] > 1) return false;  // an edge used twice in one direction
        ++used;
    }
    if (used == 0) return false;
    for (const auto& [k, count] : edges) {
        const auto a = static_cast<std::uint32_t>(k >> 32), b = static_cast<std::uint32_t>(k & 0xffffffffu);
        const auto it = edges.find(edge_key(b, a));
        if (it == edges.end() || it->second != 1) return false;  // a border edge (or a flipped neighbour)
    }
    return true;
}

bool culls_back_faces(const Mesh& mesh, FaceCulling culling) {
    switch (culling) {
    case FaceCulling::Back: return true;
    case FaceCulling::None: return false;
    case FaceCulling::Auto: break;
    }
    return is_closed_mesh(mesh);
}

}  // namespace slf
