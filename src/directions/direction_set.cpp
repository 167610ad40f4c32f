#include "slf/directions/direction_set.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/directions/frame.h"
#include "slf/directions/hemisphere.h"
#include "slf/directions/parabolic.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace slf {

namespace {

constexpr int kParabolicMax = 256;
constexpr int kUniformMax = 1 << 20;
constexpr int kHemicubeMax = 256;
constexpr int kSolidAngleSubsamples = 32;  // per texel side, for the parabolic texel integral

// Spherical Fibonacci points on the upper hemisphere, each of solid angle 2 pi / n.
// Solid angle subtended by the rectangle [a0, a1] x [b0, b1] on a plane at unit distance.
double rectangle_solid_angle(double a0, double a1, double b0, double b1) {
    auto f = [](double a, double b) { return std::atan(a * b / std::sqrt(1.0 + a * a + b * b)); };
    return f(a1, b1) - f(a0, b1) - f(a1, b0) + f(a0, b0);
}

// Integral over the rectangle [a0, a1] x [b0, b1] of a plane at unit distance of
// g(a, b) / r^3 (r^2 = 1 + a^2 + b^2): with g the numerator of cos theta, the cell's cosine
// integral (dw = da db / r^3, cos theta = g / r). Midpoint rule on kCosineSubsamples^2 points:
// relative error ~1e-5 for the hemicube's cells.
constexpr int kCosineSubsamples = 32;
constexpr double kMinCellCosine = 0.01;  // centre cosines below this are clamped (rim texels)
template <class G>
double rectangle_integral(double a0, double a1, double b0, double b1, G g) {
    double sum = 0;
    const double da = (a1 - a0) / kCosineSubsamples, db = (b1 - b0) / kCosineSubsamples;
    for (int j = 0; j < kCosineSubsamples; ++j)
        for (int i = 0; i < kCosineSubsamples; ++i) {
            const double a = a0 + (i + 0.5) * da, b = b0 + (j + 0.5) * db;
            const double r2 = 1 + a * a + b * b;
            sum += g(a, b) / (r2 * r2);
        }
    return sum * da * db;
}

int parse_int(std::string_view text, const std::string& where, std::string_view spec) {
    int value = 0;
    auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || ptr != text.data() + text.size())
        throw Error(where, "a direction set like parabolic:8, uniform:256, hemicube or ubo81", fmt::format("'{}'", spec));
    return value;
}

}  // namespace

DirectionSet DirectionSet::parabolic(int n) {
    SLF_CHECK(n >= 1 && n <= kParabolicMax, "parabolic size {}", n);
    DirectionSet set;
    set.m_kind = DirectionSetKind::Parabolic;
    set.m_param = n;
    const auto count = static_cast<size_t>(n) * n;
    set.m_dirs.resize(count);
    set.m_solid_angle.resize(count);
    set.m_in_domain.resize(count);
    double total = 0, total_cos = 0;
    std::vector<double> omega(count), cos_omega(count);
    for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
            size_t k = static_cast<size_t>(j) * n + i;
            Vec2f c = parabolic::texel_centre(i, j, n);
            set.m_dirs[k] = parabolic::direction_from_map(c);
            set.m_in_domain[k] = parabolic::in_disk(c) ? 1 : 0;
            double sum = 0, sum_cos = 0;
            for (int sy = 0; sy < kSolidAngleSubsamples; ++sy)
                for (int sx = 0; sx < kSolidAngleSubsamples; ++sx) {
                    Vec2f uv((i + (sx + 0.5f) / kSolidAngleSubsamples) / n, (j + (sy + 0.5f) / kSolidAngleSubsamples) / n);
                    const double jac = parabolic::jacobian(uv);
                    sum += jac;
                    if (jac > 0) sum_cos += jac * std::max(0.0f, parabolic::direction_from_map(uv).z());
                }
            const double scale = 1.0 / (double(kSolidAngleSubsamples) * kSolidAngleSubsamples * n * n);
            omega[k] = sum * scale;
            cos_omega[k] = sum_cos * scale;
            total += omega[k];
            total_cos += cos_omega[k];
        }
    }
    // Normalise away the quadrature error of the disk boundary: the cells tile the hemisphere.
    for (size_t k = 0; k < count; ++k) set.m_solid_angle[k] = static_cast<float>(omega[k] * 2 * kPiD / total);
    // The same for the cosine integrals (they sum to pi), divided by the centre's cosine.
    set.m_cosine_weight.resize(count);
    for (size_t k = 0; k < count; ++k)
        set.m_cosine_weight[k] = static_cast<float>(cos_omega[k] * kPiD / total_cos /
                                                    std::max(double(set.m_dirs[k].z()), kMinCellCosine));
    return set;
}

DirectionSet DirectionSet::uniform(int n) {
    SLF_CHECK(n >= 1 && n <= kUniformMax, "uniform size {}", n);
    DirectionSet set;
    set.m_kind = DirectionSetKind::Uniform;
    set.m_param = n;
    set.m_dirs = fibonacci_hemisphere(n);
    set.m_solid_angle.assign(static_cast<size_t>(n), static_cast<float>(2 * kPiD / n));
    set.m_in_domain.assign(static_cast<size_t>(n), 1);
    return set;
}

DirectionSet DirectionSet::hemicube(int n) {
    SLF_CHECK(n >= 2 && n % 2 == 0 && n <= kHemicubeMax, "hemicube size {}", n);
    DirectionSet set;
    set.m_kind = DirectionSetKind::Hemicube;
    set.m_param = n;
    const double cell = 2.0 / n;
    std::vector<double> cos_integral;  // of each cell, for cosine_quadrature_weight()
    // Top face z = 1, row-major in (y, x).
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            double x0 = -1 + i * cell, y0 = -1 + j * cell;
            set.m_dirs.push_back(Vec3f(float(x0 + cell / 2), float(y0 + cell / 2), 1.0f).normalized());
            set.m_solid_angle.push_back(float(rectangle_solid_angle(x0, x0 + cell, y0, y0 + cell)));
            // cos theta = 1 / r on the top face.
            cos_integral.push_back(rectangle_integral(x0, x0 + cell, y0, y0 + cell, [](double, double b) {
                (void)b;
                return 1.0;
            }));
        }
    // Side faces +x, +y, -x, -y: rows in z from the horizon up, columns along the face.
    const Vec3d axes[4][2] = {{{1, 0, 0}, {0, 1, 0}}, {{0, 1, 0}, {-1, 0, 0}}, {{-1, 0, 0}, {0, -1, 0}}, {{0, -1, 0}, {1, 0, 0}}};
    for (const auto& axis : axes) {
        for (int k = 0; k < n / 2; ++k)
            for (int i = 0; i < n; ++i) {
                double a0 = -1 + i * cell, z0 = k * cell;
                Vec3d c = axis[0] + (a0 + cell / 2) * axis[1] + Vec3d(0, 0, z0 + cell / 2);
                set.m_dirs.push_back(c.normalized().cast<float>());
                set.m_solid_angle.push_back(float(rectangle_solid_angle(a0, a0 + cell, z0, z0 + cell)));
                // cos theta = z / r on a side face (z the second face coordinate).
                cos_integral.push_back(rectangle_integral(a0, a0 + cell, z0, z0 + cell, [](double, double z) { return z; }));
            }
    }
    set.m_in_domain.assign(set.m_dirs.size(), 1);
    double total_cos = 0;
    for (double c : cos_integral) total_cos += c;
    set.m_cosine_weight.resize(set.m_dirs.size());
    for (size_t k = 0; k < set.m_dirs.size(); ++k)
        set.m_cosine_weight[k] = static_cast<float>(cos_integral[k] * kPiD / total_cos /
                                                    std::max(double(set.m_dirs[k].z()), kMinCellCosine));
    return set;
}

DirectionSet DirectionSet::ubo81() {
    // Bonn BTF Database, UBO2003 sampling: 81 directions on 6 rings (hemisphere.h).
    DirectionSet set;
    set.m_kind = DirectionSetKind::Ubo81;
    for (int r = 0; r < kUbo81Rings; ++r) {
        const double b0 = kUbo81BoundDeg[r] * kPiD / 180, b1 = kUbo81BoundDeg[r + 1] * kPiD / 180;
        const double ring = 2 * kPiD * (std::cos(b0) - std::cos(b1));
        // Integral of cos theta over the ring: pi (sin^2 b1 - sin^2 b0).
        const double ring_cos = kPiD * (std::sin(b1) * std::sin(b1) - std::sin(b0) * std::sin(b0));
        const double cos_centre = std::cos(kUbo81ThetaDeg[r] * kPiD / 180);
        for (int k = 0; k < kUbo81Count[r]; ++k) {
            float phi = static_cast<float>(2 * kPiD * k / kUbo81Count[r]);
            set.m_dirs.push_back(direction_from_angles(radians(float(kUbo81ThetaDeg[r])), phi));
            set.m_solid_angle.push_back(static_cast<float>(ring / kUbo81Count[r]));
            set.m_cosine_weight.push_back(static_cast<float>(ring_cos / kUbo81Count[r] / cos_centre));
        }
    }
    set.m_in_domain.assign(set.m_dirs.size(), 1);
    return set;
}

DirectionSet DirectionSet::from_directions(std::vector<Vec3f> directions) {
    DirectionSet set;
    set.m_kind = DirectionSetKind::Explicit;
    for (auto& d : directions) d.normalize();
    set.m_dirs = std::move(directions);
    const size_t count = set.m_dirs.size();
    set.m_in_domain.assign(count, 1);
    set.m_solid_angle.assign(count, 0.0f);
    if (count == 0) return set;
    // Voronoi cell areas, estimated with a dense equal-area point set (deterministic).
    const int samples = static_cast<int>(std::clamp<size_t>(count * 256, 65536, 1 << 21));
    const std::vector<std::uint32_t> nearest = nearest_directions(fibonacci_hemisphere(samples), set.m_dirs);
    std::vector<int> hits(count, 0);
    for (auto k : nearest) ++hits[k];
    for (size_t k = 0; k < count; ++k) set.m_solid_angle[k] = static_cast<float>(2 * kPiD * hits[k] / samples);
    return set;
}

DirectionSet DirectionSet::parse(std::string_view spec, const std::string& where) {
    auto colon = spec.find(':');
    std::string_view head = spec.substr(0, colon);
    std::string_view arg = colon == std::string_view::npos ? std::string_view{} : spec.substr(colon + 1);
    auto bad_range = [&](std::string_view what) { return Error(where, what, fmt::format("'{}'", spec)); };
    if (head == "parabolic") {
        int n = arg.empty() ? 8 : parse_int(arg, where, spec);
        if (n < 1 || n > kParabolicMax) throw bad_range("parabolic:N with 1 <= N <= 256");
        return parabolic(n);
    }
    if (head == "uniform") {
        if (arg.empty()) throw bad_range("uniform:N with a direction count N");
        int n = parse_int(arg, where, spec);
        if (n < 1 || n > kUniformMax) throw bad_range("uniform:N with 1 <= N <= 1048576");
        return uniform(n);
    }
    if (head == "hemicube") {
        int n = arg.empty() ? 16 : parse_int(arg, where, spec);
        if (n < 2 || n % 2 != 0 || n > kHemicubeMax) throw bad_range("hemicube:N with even 2 <= N <= 256");
        return hemicube(n);
    }
    if (head == "ubo81" && arg.empty()) return ubo81();
    throw Error(where, "a direction set like parabolic:8, uniform:256, hemicube or ubo81", fmt::format("'{}'", spec));
}

DirectionSet DirectionSet::recognise(std::vector<Vec3f> dirs) {
    const size_t d = dirs.size();
    auto matches = [&](const DirectionSet& named) {
        if (named.size() != d) return false;
        for (size_t k = 0; k < d; ++k)
            if ((named.direction(k) - dirs[k]).norm() > kMatchChord) return false;
        return true;
    };
    std::vector<DirectionSet> candidates;
    int root = static_cast<int>(std::lround(std::sqrt(static_cast<double>(d))));
    if (root >= 1 && static_cast<size_t>(root) * root == d && root <= kParabolicMax) candidates.push_back(parabolic(root));
    if (d == 81) candidates.push_back(ubo81());
    int hroot = static_cast<int>(std::lround(std::sqrt(d / 3.0)));
    if (hroot >= 2 && hroot % 2 == 0 && static_cast<size_t>(3 * hroot * hroot) == d && hroot <= kHemicubeMax)
        candidates.push_back(hemicube(hroot));
    if (d >= 1 && d <= static_cast<size_t>(kUniformMax)) candidates.push_back(uniform(static_cast<int>(d)));
    for (auto& c : candidates)
        if (matches(c)) return c;
    return from_directions(std::move(dirs));
}

std::string DirectionSet::name() const {
    switch (m_kind) {
    case DirectionSetKind::Parabolic: return fmt::format("parabolic:{}", m_param);
    case DirectionSetKind::Uniform: return fmt::format("uniform:{}", m_param);
    case DirectionSetKind::Hemicube: return m_param == 16 ? "hemicube" : fmt::format("hemicube:{}", m_param);
    case DirectionSetKind::Ubo81: return "ubo81";
    case DirectionSetKind::Explicit: return fmt::format("explicit:{}", m_dirs.size());
    }
    return "?";
}

std::size_t DirectionSet::domain_size() const { return static_cast<size_t>(std::count(m_in_domain.begin(), m_in_domain.end(), 1)); }

bool DirectionSet::operator==(const DirectionSet& o) const {
    if (m_kind != o.m_kind || m_param != o.m_param || m_dirs.size() != o.m_dirs.size()) return false;
    if (m_kind != DirectionSetKind::Explicit) return true;
    for (size_t k = 0; k < m_dirs.size(); ++k)
        if ((m_dirs[k] - o.m_dirs[k]).norm() > kMatchChord) return false;
    return true;
}

void validate_directions(const std::vector<Vec3f>& dirs, const std::string& where) {
    if (dirs.empty()) throw Error(where, "at least one direction", "none");
    for (size_t k = 0; k < dirs.size(); ++k) {
        const Vec3f& d = dirs[k];
        std::string text = fmt::format("[{}, {}, {}]", d.x(), d.y(), d.z());
        if (!d.allFinite()) throw Error(where, fmt::format("finite direction {}", k), text);
        if (std::abs(d.norm() - 1.0f) > kUnitTolerance)
            throw Error(where, fmt::format("unit direction {} (|d| = 1 +- {})", k, kUnitTolerance),
                        fmt::format("{} of length {}", text, d.norm()));
        if (d.z() < -kUnitTolerance) throw Error(where, fmt::format("direction {} in the upper hemisphere (z >= 0)", k), text);
    }
}

void check_distinct_directions(const std::vector<Vec3f>& dirs, const std::string& where) {
    // Cells of side kDistinctChord: two directions closer than that lie in neighbouring cells.
    auto cell_of = [](const Vec3f& d) {
        return std::array<long long, 3>{static_cast<long long>(std::floor(d.x() / kDistinctChord)),
                                        static_cast<long long>(std::floor(d.y() / kDistinctChord)),
                                        static_cast<long long>(std::floor(d.z() / kDistinctChord))};
    };
    auto key_of = [](const std::array<long long, 3>& c) {
        return (static_cast<unsigned long long>(c[0]) * 73856093ull) ^ (static_cast<unsigned long long>(c[1]) * 19349663ull) ^
               (static_cast<unsigned long long>(c[2]) * 83492791ull);
    };
    std::unordered_multimap<unsigned long long, std::size_t> grid;
    grid.reserve(dirs.size());
    for (std::size_t k = 0; k < dirs.size(); ++k) {
        if (!dirs[k].allFinite()) continue;  // validate_directions reports those
        const auto c = cell_of(dirs[k]);
        for (long long dx = -1; dx <= 1; ++dx)
            for (long long dy = -1; dy <= 1; ++dy)
                for (long long dz = -1; dz <= 1; ++dz) {
                    const auto range = grid.equal_range(key_of({c[0] + dx, c[1] + dy, c[2] + dz}));
                    for (auto it = range.first; it != range.second; ++it)
                        if ((dirs[it->second] - dirs[k]).norm() < kDistinctChord)
                            throw Error(where, fmt::format("distinct directions (no two within {})", kDistinctChord),
                                        fmt::format("directions {} and {} both [{}, {}, {}]", it->second, k, dirs[k].x(), dirs[k].y(),
                                                    dirs[k].z()));
                }
        grid.emplace(key_of(c), k);
    }
}

}  // namespace slf
