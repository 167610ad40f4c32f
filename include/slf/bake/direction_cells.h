// Sampling within the solid-angle cell of each direction of a DirectionSet, so that the incoming
// SLF holds cell averages rather than point samples (docs/conventions.md, "Direction sets"):
//   value(d) = (1 / solid_angle(d)) * integral over cell(d) of L(w) dw,
// estimated as the mean of weight * L(dir) over samples (dir, weight) = sample(d, u), u uniform in
// [0, 1)^2 (stratified by the caller). Cells by kind:
//  * parabolic:N  the map texel; samples uniform in map coordinates, weight = jacobian * texel
//                 area / solid angle (0 outside the disk); rim-fill texels sample the rim
//                 directions their texel projects to, lifted kHorizonLift above the horizon;
//  * hemicube     the face cell; samples uniform on the face, weight = (1 / r^3) * cell area /
//                 solid angle;
//  * ubo81        the ring sector (theta between ring bounds, phi within half a step);
//                 uniform in solid angle, weight 1;
//  * uniform:N and explicit sets: the spherical Voronoi cell, clipped to the hemisphere;
//                 samples uniform in a cap that contains the cell, rejected (weight 0) outside
//                 it, weight = cap area / solid angle. The cap radius is found from a dense
//                 point set once per set.
#pragma once

#include "slf/directions/direction_set.h"

#include <cstdint>
#include <vector>

namespace slf {

struct CellSample {
    Vec3f dir_local;
    float weight = 0;  // 0: no ray (outside the cell or the hemisphere)
};

class DirectionCells {
public:
    explicit DirectionCells(const DirectionSet& set);

    CellSample sample(std::size_t d, const Vec2f& u) const;
    const DirectionSet& set() const { return m_set; }

    static constexpr float kHorizonLift = 1e-3f;  // local z of rim-fill and horizon samples

private:
    CellSample sample_voronoi(std::size_t d, const Vec2f& u) const;

    DirectionSet m_set;
    // Voronoi sets: per direction the cap (cosine of its radius) and its candidate neighbours.
    std::vector<float> m_cap_cos;
    std::vector<std::uint32_t> m_neighbour_start, m_neighbours;
};

}  // namespace slf
