#include "slf/slf/synth.h"

#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/microfacet.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"

#include <cmath>
#include <iterator>
#include <sstream>

namespace slf {

namespace {

// Face f has outward normal n and in-chart axes (u, v) with u x v = n, so that the frame's
// tangent follows +u and its bitangent n x t follows +v.
struct Face {
    Vec3f n, u, v;
};
const std::array<Face, 6> kFaces = {{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
                                     {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
                                     {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}},
                                     {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
                                     {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},
                                     {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}}}};
constexpr int kColumns = 3, kRows = 2;

// Chart f covers this rectangle of the atlas.
void chart_rect(int f, float& u0, float& v0, float& du, float& dv) {
    int cx = f % kColumns, cy = f / kColumns;
    du = (1.0f - 2 * SynthObject::kGutter) / kColumns;
    dv = (1.0f - 2 * SynthObject::kGutter) / kRows;
    u0 = (cx + SynthObject::kGutter) / kColumns;
    v0 = (cy + SynthObject::kGutter) / kRows;
}

// Point on the unit sphere for chart coordinates (a, b) in [0, 1]^2 (equal-angle cube map).
Vec3f sphere_point(int f, double a, double b) {
    const Face& face = kFaces[static_cast<size_t>(f)];
    double x = std::tan(kPiD / 4 * (2 * a - 1)), y = std::tan(kPiD / 4 * (2 * b - 1));
    Vec3d p = face.n.cast<double>() + x * face.u.cast<double>() + y * face.v.cast<double>();
    return p.normalized().cast<float>();
}

Frame sphere_frame(int f, double a, double b) {
    constexpr double h = 1e-4;
    Vec3f n = sphere_point(f, a, b);
    Vec3f dpdu = sphere_point(f, a + h, b) - sphere_point(f, a - h, b);
    return Frame::from_normal_tangent(n, dpdu);
}

}  // namespace

SynthObject::SynthObject()
    : m_lights{{Vec3f(1, 1, 1).normalized(), Vec3f(3.0f, 2.8f, 2.5f)},
               {Vec3f(-1, 0.3f, -0.5f).normalized(), Vec3f(0.8f, 1.0f, 1.5f)},
               {Vec3f(0.2f, -1, 0.1f).normalized(), Vec3f(0.6f, 0.5f, 0.4f)}},
      m_ambient(0.15f, 0.15f, 0.18f) {}

std::optional<SurfacePoint> SynthObject::surface_at(const Vec2f& uv) const {
    int cx = std::clamp(static_cast<int>(uv.x() * kColumns), 0, kColumns - 1);
    int cy = std::clamp(static_cast<int>(uv.y() * kRows), 0, kRows - 1);
    int f = cy * kColumns + cx;
    float u0, v0, du, dv;
    chart_rect(f, u0, v0, du, dv);
    double a = (uv.x() - u0) / du, b = (uv.y() - v0) / dv;
    // Points on the chart border (mesh vertices) are inside, up to float round-off of uv.
    constexpr double kBorder = 1e-5;
    if (a < -kBorder || a > 1 + kBorder || b < -kBorder || b > 1 + kBorder) return std::nullopt;
    a = std::clamp(a, 0.0, 1.0), b = std::clamp(b, 0.0, 1.0);
    SurfacePoint p;
    p.position = sphere_point(f, a, b);
    p.frame = sphere_frame(f, a, b);
    p.chart = f;
    return p;
}

Vec3f SynthObject::albedo(const Vec3f& x) const {
    // An 8 x 4 checker in longitude/latitude, with a smooth tint.
    float theta = std::acos(std::clamp(x.z(), -1.0f, 1.0f));
    float phi = std::atan2(x.y(), x.x()) + kPi;
    int check = (static_cast<int>(phi / (2 * kPi) * 8) + static_cast<int>(theta / kPi * 4)) & 1;
    Vec3f a = check ? Vec3f(0.75f, 0.32f, 0.2f) : Vec3f(0.25f, 0.5f, 0.75f);
    float tint = 0.85f + 0.15f * std::sin(3 * x.x() + 2 * x.y());
    return a * tint;
}

float SynthObject::roughness(const Vec3f& x) const { return 0.15f + 0.35f * (0.5f + 0.5f * x.z()); }

Vec3f SynthObject::radiance(const SurfacePoint& p, const Vec3f& wo) const {
    const Vec3f kd = albedo(p.position);
    const float alpha = roughness(p.position);
    Vec3f lo = kd.cwiseProduct(m_ambient);
    const float n_dot_v = std::max(wo.z(), 0.0f);
    for (const auto& light : m_lights) {
        Vec3f wl = p.frame.to_local(light.direction);
        float n_dot_l = wl.z();
        if (n_dot_l <= 0) continue;
        Vec3f h = (wl + wo).normalized();
        float v_dot_h = std::max(wo.dot(h), 0.0f);
        float fresnel = 0.04f + 0.96f * std::pow(1.0f - v_dot_h, 5.0f);
        float spec = ggx_ndf(std::max(h.z(), 0.0f), alpha) * ggx_visibility(n_dot_v, n_dot_l, alpha) * fresnel;
        Vec3f f = kd / kPi + Vec3f::Constant(spec);
        lo += f.cwiseProduct(light.irradiance) * n_dot_l;
    }
    return lo;
}

SurfaceLightField SynthObject::make_slf(int width, int height, const DirectionSet& directions) const {
    SurfaceLightField slf(width, height, directions);
    Progress progress("synth", slf.texel_count(), "texels");
    parallel_for(static_cast<size_t>(height), 1, [&](size_t row_begin, size_t row_end) {
        for (size_t y = row_begin; y < row_end; ++y) {
            for (int x = 0; x < width; ++x) {
                size_t t = slf.texel_index(x, static_cast<int>(y));
                Vec2f uv((x + 0.5f) / width, (static_cast<float>(y) + 0.5f) / height);
                auto p = surface_at(uv);
                slf.set_valid(t, p.has_value());
                if (!p) continue;
                for (size_t d = 0; d < directions.size(); ++d) slf.set_radiance(t, d, radiance(*p, directions.direction(d)));
            }
            progress.add(static_cast<std::uint64_t>(width));
        }
    });
    progress.finish();
    return slf;
}

TriangleMesh SynthObject::make_mesh(int resolution) const {
    SLF_CHECK(resolution >= 1);
    TriangleMesh mesh;
    for (int f = 0; f < 6; ++f) {
        float u0, v0, du, dv;
        chart_rect(f, u0, v0, du, dv);
        auto base = static_cast<std::uint32_t>(mesh.positions.size());
        for (int j = 0; j <= resolution; ++j)
            for (int i = 0; i <= resolution; ++i) {
                double a = double(i) / resolution, b = double(j) / resolution;
                Vec3f p = sphere_point(f, a, b);
                mesh.positions.push_back(p);
                mesh.normals.push_back(p);
                mesh.uvs.emplace_back(u0 + static_cast<float>(a) * du, v0 + static_cast<float>(b) * dv);
            }
        auto idx = [&](int i, int j) { return base + static_cast<std::uint32_t>(j * (resolution + 1) + i); };
        for (int j = 0; j < resolution; ++j)
            for (int i = 0; i < resolution; ++i) {
                // Counter-clockwise seen from outside (u x v = n).
                mesh.triangles.push_back({idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)});
                mesh.triangles.push_back({idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)});
            }
    }
    return mesh;
}

void write_obj(const std::filesystem::path& path, const TriangleMesh& mesh) {
    // fmt::format_to into one buffer: a million-triangle mesh is ~100 MB of text.
    fmt::memory_buffer out;
    fmt::format_to(std::back_inserter(out), "# slfkit mesh: v, vt (atlas u, v), vn; triangles f v/vt/vn\n");
    for (const auto& p : mesh.positions) fmt::format_to(std::back_inserter(out), "v {} {} {}\n", p.x(), p.y(), p.z());
    for (const auto& t : mesh.uvs) fmt::format_to(std::back_inserter(out), "vt {} {}\n", t.x(), t.y());
    for (const auto& n : mesh.normals) fmt::format_to(std::back_inserter(out), "vn {:.7g} {:.7g} {:.7g}\n", n.x(), n.y(), n.z());
    for (const auto& tri : mesh.triangles)
        fmt::format_to(std::back_inserter(out), "f {0}/{0}/{0} {1}/{1}/{1} {2}/{2}/{2}\n", tri[0] + 1, tri[1] + 1, tri[2] + 1);
    write_file_atomic(path, std::string_view(out.data(), out.size()));
}

}  // namespace slf
