// Sets of local directions on the upper hemisphere, with solid-angle weights.
//
// One spelling on every command line (docs/conventions.md, "Direction sets"):
//   parabolic:N  the N x N texel centres of the parabolic map (N*N directions, row-major in
//                (j, i), i.e. index = j * N + i); texels outside the disk are the rim fill
//   uniform:N    N directions of equal solid angle 2 pi / N (spherical Fibonacci points)
//   hemicube     a hemicube of 16 x 16 top cells and 4 x 16 x 8 side cells: 768 directions
//   hemicube:N   the same with N x N top cells (N even): 3 N^2 directions
//   ubo81        the 81-direction dome of the Bonn BTF measurements (theta 0..75 in 15 degree
//                steps with 1/6/12/18/20/24 azimuths)
// Explicit sets (a list read from a file) have no spelling; their solid angles are the areas of
// their spherical Voronoi cells, estimated with a dense point set.
#pragma once

#include "slf/core/math.h"

#include <string>
#include <string_view>
#include <vector>

namespace slf {

enum class DirectionSetKind { Parabolic, Uniform, Hemicube, Ubo81, Explicit };

class DirectionSet {
public:
    DirectionSet() = default;

    static DirectionSet parabolic(int n);
    static DirectionSet uniform(int n);
    static DirectionSet hemicube(int n = 16);
    static DirectionSet ubo81();
    // Unit directions with z >= 0 (checked by the caller, see validate_directions()).
    static DirectionSet from_directions(std::vector<Vec3f> directions);

    // Parses the spelling above; throws slf::Error(where, ...) on a bad spelling.
    static DirectionSet parse(std::string_view spec, const std::string& where = "direction set");
    // If `dirs` coincide (in order, within kMatchChord) with a named set, that set; else an
    // explicit set of these directions.
    static DirectionSet recognise(std::vector<Vec3f> dirs);

    DirectionSetKind kind() const { return m_kind; }
    // The spelling for named sets, "explicit:D" for explicit sets.
    std::string name() const;
    std::size_t size() const { return m_dirs.size(); }
    bool empty() const { return m_dirs.empty(); }
    const Vec3f& direction(std::size_t i) const { return m_dirs[i]; }
    const std::vector<Vec3f>& directions() const { return m_dirs; }
    float solid_angle(std::size_t i) const { return m_solid_angle[i]; }
    const std::vector<float>& solid_angles() const { return m_solid_angle; }
    // Quadrature weight for data that holds the cosine (apparent BRDFs f* = f cos theta, btf.h):
    // the cosine integral of direction i's cell divided by cos theta_i, so that
    // sum_i w_i f_i cos theta_i is exact for f constant over each cell (the weights of a set
    // integrate cos theta to pi). ubo81's wide rings need it most (the last spans 67.5..90
    // degrees): with plain solid angles sum_i cos theta_i omega_i is 1.059 pi there, 1.0013 pi on
    // hemicube:16. Analytic for ubo81, numerical for hemicube and parabolic sets; equal to
    // solid_angle(i) for uniform and explicit sets.
    float cosine_quadrature_weight(std::size_t i) const { return m_cosine_weight.empty() ? m_solid_angle[i] : m_cosine_weight[i]; }
    // False only for parabolic texels whose centre lies outside the disk (the rim fill): they
    // carry no weight in fitting and error metrics.
    bool in_domain(std::size_t i) const { return m_in_domain[i] != 0; }
    std::size_t domain_size() const;
    // N for parabolic:N and hemicube:N, the count for uniform:N, 0 otherwise.
    int parameter() const { return m_param; }

    bool operator==(const DirectionSet& o) const;

    // Largest chord distance at which two directions are treated as the same direction.
    static constexpr float kMatchChord = 1e-4f;

private:
    DirectionSetKind m_kind = DirectionSetKind::Explicit;
    int m_param = 0;
    std::vector<Vec3f> m_dirs;
    std::vector<float> m_solid_angle;
    std::vector<float> m_cosine_weight;  // empty: equal to m_solid_angle
    std::vector<unsigned char> m_in_domain;
};

// Checks a list of directions read from `where`: finite, unit length within kUnitTolerance, and
// in the closed upper hemisphere (z >= -kUnitTolerance). Throws slf::Error naming the first
// offending entry.
void validate_directions(const std::vector<Vec3f>& dirs, const std::string& where);
inline constexpr float kUnitTolerance = 1e-3f;

// Checks that an explicit list of directions (a user's directions.json, an explicit set in a
// file) holds no two within kDistinctChord of each other: a repeated direction has no solid
// angle of its own. Throws slf::Error naming the first pair. O(n) (a hash grid).
void check_distinct_directions(const std::vector<Vec3f>& dirs, const std::string& where);
inline constexpr float kDistinctChord = 1e-4f;

}  // namespace slf
