// The generated office interior (interior.h). Geometry is built in glTF's axes (+Y up, metres,
// counter-clockwise front faces, outward normals) and written through the package module's glTF
// writer (gltf_writer.h): one buffer, float positions and normals, uint32 indices, no texture
// coordinates.
//
// Reference: Khronos glTF 2.0 Specification (2021), sections 3.5 (nodes, TRS transforms), 3.7
// (meshes, primitives), 3.9 (metallic-roughness materials), 3.10 (cameras);
// KHR_materials_emissive_strength (Khronos 2021).
#include "slf/package/interior.h"

#include "gltf_writer.h"
#include "slf/core/error.h"
#include "slf/core/hash.h"
#include "slf/core/math.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace slf {

namespace {

using Tri = std::array<std::uint32_t, 3>;

// A mesh being built: positions, unit normals, counter-clockwise triangles.
struct Part {
    std::vector<Vec3f> p, n;
    std::vector<Tri> t;

    void append(const Part& o, const Eigen::Affine3f& xf) {
        const auto base = static_cast<std::uint32_t>(p.size());
        const Eigen::Matrix3f rot = xf.linear();
        for (std::size_t i = 0; i < o.p.size(); ++i) {
            p.push_back(xf * o.p[i]);
            n.push_back((rot * o.n[i]).normalized());
        }
        for (const Tri& tri : o.t) t.push_back({tri[0] + base, tri[1] + base, tri[2] + base});
    }
};

// A rigid placement: translated, then turned about +y by `yaw` and about +x by `pitch` (radians).
Eigen::Affine3f placed(const Vec3f& at, float yaw = 0, float pitch = 0) {
    Eigen::Affine3f x = Eigen::Affine3f::Identity();
    x.translate(at);
    x.rotate(Eigen::AngleAxisf(yaw, Vec3f::UnitY()));
    x.rotate(Eigen::AngleAxisf(pitch, Vec3f::UnitX()));
    return x;
}

// Triangles of a (nu + 1) x (nv + 1) vertex grid starting at `base`, vertex (i, j) at
// base + i (nv + 1) + j, where the i direction crossed with the j direction points outward.
// Triangles without area (a lathe's pole) are left out.
void grid_triangles(Part& m, std::uint32_t base, int nu, int nv) {
    auto add = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        if ((m.p[b] - m.p[a]).cross(m.p[c] - m.p[a]).squaredNorm() > 1e-16f) m.t.push_back({a, b, c});
    };
    const auto row = static_cast<std::uint32_t>(nv + 1);
    for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nv; ++j) {
            const std::uint32_t a = base + static_cast<std::uint32_t>(i) * row + static_cast<std::uint32_t>(j);
            const std::uint32_t b = a + row, c = b + 1, d = a + 1;
            add(a, b, c);
            add(a, c, d);
        }
}

// A flat rectangle from `origin` along `eu` and `ev` (facing eu x ev), nu x nv cells.
Part quad_grid(const Vec3f& origin, const Vec3f& eu, const Vec3f& ev, int nu, int nv) {
    Part m;
    const Vec3f normal = eu.cross(ev).normalized();
    for (int i = 0; i <= nu; ++i)
        for (int j = 0; j <= nv; ++j) {
            m.p.push_back(origin + eu * (float(i) / float(nu)) + ev * (float(j) / float(nv)));
            m.n.push_back(normal);
        }
    grid_triangles(m, 0, nu, nv);
    return m;
}

// Grid coordinates across one axis of a rounded box of half-size h and edge radius r: `bevel`
// steps over each rounded edge (uniform in angle once projected), the flat middle in steps of
// at most `cell`.
std::vector<float> box_coords(float h, float r, int bevel, float cell) {
    std::vector<float> c;
    const float inner = h - r;
    for (int k = 0; k < bevel; ++k) c.push_back(-inner - r * std::tan(0.25f * kPi * (1.0f - float(k) / float(bevel))));
    if (inner > 1e-6f) {
        const int flat = std::max(1, static_cast<int>(std::ceil(2 * inner / cell)));
        for (int k = 0; k < flat; ++k) c.push_back(-inner + 2 * inner * float(k) / float(flat));
    }
    for (int k = 0; k <= bevel; ++k) c.push_back(inner + r * std::tan(0.25f * kPi * float(k) / float(bevel)));
    return c;
}

// A box of `size` centred at the origin with edges and corners rounded to radius r (each face's
// grid projected onto the rounded surface: the point's nearest point on the inner box plus r
// along the direction to it).
Part rounded_box(const Vec3f& size, float r, int bevel, float cell) {
    const Vec3f h = 0.5f * size;
    r = std::min(r, 0.999f * h.minCoeff());
    const Vec3f inner = h - Vec3f::Constant(r);
    // (normal axis, sign, u axis, v axis) with e_u x e_v = sign e_axis.
    static constexpr int kFaces[6][4] = {{0, 1, 1, 2}, {0, -1, 2, 1}, {1, 1, 2, 0}, {1, -1, 0, 2}, {2, 1, 0, 1}, {2, -1, 1, 0}};
    Part m;
    for (const auto& f : kFaces) {
        const int a = f[0], u = f[2], v = f[3];
        const std::vector<float> cu = box_coords(h[u], r, bevel, cell), cv = box_coords(h[v], r, bevel, cell);
        const auto base = static_cast<std::uint32_t>(m.p.size());
        for (float x : cu)
            for (float y : cv) {
                Vec3f q;
                q[a] = float(f[1]) * h[a], q[u] = x, q[v] = y;
                const Vec3f in = q.cwiseMax(-inner).cwiseMin(inner);
                const Vec3f dir = (q - in).normalized();
                m.p.push_back(in + r * dir);
                m.n.push_back(dir);
            }
        grid_triangles(m, base, static_cast<int>(cu.size()) - 1, static_cast<int>(cv.size()) - 1);
    }
    return m;
}

// A surface of revolution about +y: the profile's points (radius, height) turned through
// `segments` steps. Normals from the profile's segments (outward on the side the profile has
// on its right, walking it: up the outside, down the inside), averaged where the profile bends
// by less than kCreaseDeg, split into two rows of vertices where it bends more.
Part lathe(const std::vector<Vec2f>& profile, int segments) {
    constexpr float kCreaseDeg = 35;
    const std::size_t k = profile.size();
    SLF_CHECK(k >= 2 && segments >= 3);
    std::vector<Vec2f> seg_normal(k - 1);
    for (std::size_t i = 0; i + 1 < k; ++i) {
        const Vec2f t = profile[i + 1] - profile[i];
        seg_normal[i] = Vec2f(t.y(), -t.x()).normalized();
    }
    struct Row {
        Vec2f at, normal;
    };
    std::vector<Row> rows;
    std::vector<int> row_in(k), row_out(k);
    const float crease = std::cos(radians(kCreaseDeg));
    for (std::size_t i = 0; i < k; ++i) {
        if (i == 0 || i + 1 == k) {
            rows.push_back({profile[i], seg_normal[i == 0 ? 0 : k - 2]});
            row_in[i] = row_out[i] = static_cast<int>(rows.size()) - 1;
        } else if (seg_normal[i - 1].dot(seg_normal[i]) >= crease) {
            rows.push_back({profile[i], (seg_normal[i - 1] + seg_normal[i]).normalized()});
            row_in[i] = row_out[i] = static_cast<int>(rows.size()) - 1;
        } else {
            rows.push_back({profile[i], seg_normal[i - 1]});
            row_in[i] = static_cast<int>(rows.size()) - 1;
            rows.push_back({profile[i], seg_normal[i]});
            row_out[i] = static_cast<int>(rows.size()) - 1;
        }
    }
    Part m;
    for (const Row& r : rows)
        for (int j = 0; j <= segments; ++j) {
            const float th = 2 * kPi * float(j % segments) / float(segments), c = std::cos(th), s = std::sin(th);
            m.p.emplace_back(r.at.x() * c, r.at.y(), r.at.x() * s);
            m.n.emplace_back(r.normal.x() * c, r.normal.y(), r.normal.x() * s);
        }
    const auto row_size = static_cast<std::uint32_t>(segments + 1);
    for (std::size_t i = 0; i + 1 < k; ++i) {
        // Rows out(i) and in(i + 1) as a two-row grid: gather their vertices' indices.
        const std::uint32_t a0 = static_cast<std::uint32_t>(row_out[i]) * row_size,
                            b0 = static_cast<std::uint32_t>(row_in[i + 1]) * row_size;
        for (int j = 0; j < segments; ++j) {
            const std::uint32_t a = a0 + static_cast<std::uint32_t>(j), b = b0 + static_cast<std::uint32_t>(j);
            auto add = [&](std::uint32_t x, std::uint32_t y, std::uint32_t z) {
                if ((m.p[y] - m.p[x]).cross(m.p[z] - m.p[x]).squaredNorm() > 1e-16f) m.t.push_back({x, y, z});
            };
            add(a, b, b + 1);
            add(a, b + 1, a + 1);
        }
    }
    return m;
}

// The profile with every segment longer than `step` cut into equal pieces.
std::vector<Vec2f> refined(const std::vector<Vec2f>& profile, float step) {
    std::vector<Vec2f> out{profile.front()};
    for (std::size_t i = 0; i + 1 < profile.size(); ++i) {
        const int n = std::max(1, static_cast<int>(std::ceil((profile[i + 1] - profile[i]).norm() / step)));
        for (int s = 1; s <= n; ++s) out.push_back(profile[i] + (profile[i + 1] - profile[i]) * (float(s) / float(n)));
    }
    return out;
}

// A closed cylinder about +y from y0 to y1.
Part cylinder(float r, float y0, float y1, int segments, int rings) {
    std::vector<Vec2f> prof{{0, y0}, {r, y0}};
    for (int i = 1; i <= rings; ++i) prof.emplace_back(r, y0 + (y1 - y0) * float(i) / float(rings));
    prof.emplace_back(0, y1);
    return lathe(prof, segments);
}

Part sphere(float r, int rings, int segments) {
    std::vector<Vec2f> prof;
    for (int i = 0; i <= rings; ++i) {
        const float phi = kPi * float(i) / float(rings);
        prof.emplace_back(r * std::sin(phi), -r * std::cos(phi));
    }
    prof.front().x() = prof.back().x() = 0;
    return lathe(prof, segments);
}

// Tessellation counts at the detail level.
struct Detail {
    float d;
    int seg(int n) const { return std::max(6, static_cast<int>(std::lround(n * d))); }
    int steps(int n) const { return std::max(1, static_cast<int>(std::lround(n * d))); }
    float cell(float c) const { return c / d; }
};

// --- Furniture (local frames: standing on y = 0, front towards +z) ---------------------------

Part chair(const Detail& q, int variant) {
    Part m;
    m.append(rounded_box({0.46f, 0.06f, 0.46f}, 0.022f, q.steps(4), q.cell(0.08f)), placed({0, 0.45f, 0}));
    for (float x : {-0.19f, 0.19f})
        for (float z : {-0.19f, 0.19f}) m.append(cylinder(0.017f, 0, 0.43f, q.seg(28), q.steps(10)), placed({x, 0, z}));
    for (float x : {-0.19f, 0.19f}) m.append(cylinder(0.015f, 0.47f, 0.86f, q.seg(24), q.steps(10)), placed({x, 0, -0.205f}));
    m.append(rounded_box({0.44f, 0.3f, 0.04f}, 0.016f, q.steps(4), q.cell(0.08f)), placed({0, 0.72f, -0.215f}, 0, -0.1f));
    if (variant == 1) {  // armrests on posts
        for (float x : {-0.255f, 0.255f}) {
            m.append(rounded_box({0.05f, 0.03f, 0.4f}, 0.012f, q.steps(3), q.cell(0.08f)), placed({x, 0.67f, -0.01f}));
            m.append(cylinder(0.012f, 0.45f, 0.66f, q.seg(20), q.steps(6)), placed({x, 0, 0.14f}));
        }
    }
    return m;
}

Part table(const Detail& q) {
    Part m;
    m.append(rounded_box({1.6f, 0.05f, 0.9f}, 0.02f, q.steps(5), q.cell(0.1f)), placed({0, 0.725f, 0}));
    for (float x : {-0.72f, 0.72f})
        for (float z : {-0.36f, 0.36f}) m.append(cylinder(0.03f, 0, 0.70f, q.seg(36), q.steps(14)), placed({x, 0, z}));
    for (float z : {-0.36f, 0.36f})
        m.append(rounded_box({1.38f, 0.08f, 0.022f}, 0.008f, q.steps(3), q.cell(0.1f)), placed({0, 0.65f, z}));
    return m;
}

// The desk lamp's body (base, stem, shade: an SLF object) and its bulb (an emitter) apart.
Part lamp(const Detail& q) {
    Part m;
    m.append(
        lathe(refined({{0, 0}, {0.09f, 0}, {0.09f, 0.014f}, {0.07f, 0.026f}, {0.012f, 0.032f}, {0, 0.032f}}, 0.01f / q.d), q.seg(48)),
        placed({0, 0, 0}));
    m.append(cylinder(0.008f, 0.03f, 0.41f, q.seg(16), q.steps(8)), placed({0, 0, 0}));
    // A shade with a wall: up the outside, over the top lip, down the inside, back to the start.
    m.append(lathe(refined({{0.13f, 0.34f}, {0.06f, 0.5f}, {0.052f, 0.5f}, {0.122f, 0.342f}, {0.13f, 0.34f}}, 0.012f / q.d), q.seg(56)),
             placed({0, 0, 0}));
    return m;
}
constexpr float kBulbHeight = 0.43f;

Part shelf(const Detail& q) {
    Part m;
    const int bevel = q.steps(3);
    const float cell = q.cell(0.16f);
    for (float x : {-0.4875f, 0.4875f}) m.append(rounded_box({0.025f, 1.9f, 0.35f}, 0.008f, bevel, cell), placed({x, 0.95f, 0}));
    for (float y : {0.05f, 0.5f, 0.95f, 1.4f, 1.8875f})
        m.append(rounded_box({0.95f, 0.025f, 0.33f}, 0.008f, bevel, cell), placed({0, y, 0.005f}));
    m.append(rounded_box({0.95f, 1.85f, 0.012f}, 0.004f, bevel, cell), placed({0, 0.95f, -0.169f}));
    return m;
}
constexpr float kShelfBoardTops[3] = {0.5125f, 0.9625f, 1.4125f};  // where vases stand

// A vase: outside up a seeded bulging profile, over the lip, down the inside to its floor.
Part vase(const Detail& q, SplitMix64& rng) {
    const float height = 0.18f + 0.2f * float(rng.uniform());
    const float radius = 0.05f + 0.055f * float(rng.uniform());
    const float bulge = 0.5f + 1.5f * float(rng.uniform()), phase = float(rng.uniform());
    const float neck = 0.45f + 0.4f * float(rng.uniform());
    const float wall = 0.006f;
    auto r_at = [&](float t) {  // t in [0, 1] up the outside
        const float body = 0.55f + 0.45f * std::sin(kPi * (bulge * t + 0.3f * phase));
        return radius * (t < 0.8f ? body : body + (neck - body) * (t - 0.8f) / 0.2f);
    };
    const int n = q.steps(28);
    std::vector<Vec2f> prof{{0, 0}};
    for (int i = 0; i <= n; ++i) {
        const float t = float(i) / float(n);
        prof.emplace_back(std::max(0.02f, r_at(t)), height * t);
    }
    for (int i = n; i >= 0; --i) {
        const float t = float(i) / float(n);
        if (height * t < 0.012f) break;
        prof.emplace_back(std::max(0.02f, r_at(t)) - wall, height * t);
    }
    prof.emplace_back(0, 0.012f);
    return lathe(prof, q.seg(56));
}

Part wall_panel(const Detail& q) { return rounded_box({1.0f, 0.5f, 0.04f}, 0.015f, q.steps(4), q.cell(0.06f)); }
Part ceiling_light(const Detail& q) { return rounded_box({1.2f, 0.04f, 0.3f}, 0.01f, q.steps(1), q.cell(0.3f)); }

// --- Materials ------------------------------------------------------------------------------

struct MaterialSpec {
    const char* name;
    std::array<float, 3> base;
    float metallic, roughness;
    std::array<float, 3> emissive{0, 0, 0};
    float strength = 0;
};
// Perceptual roughness >= 0.35 everywhere: no material is a perfect mirror (importer.h:
// mirror = metallic when roughness^4 < 0.01).
const MaterialSpec kMaterials[] = {
    {"concrete", {0.32f, 0.31f, 0.30f}, 0, 0.9f},          {"plaster", {0.72f, 0.70f, 0.66f}, 0, 0.95f},
    {"ceiling", {0.82f, 0.82f, 0.80f}, 0, 0.95f},          {"oak", {0.45f, 0.30f, 0.18f}, 0, 0.6f},
    {"white laminate", {0.78f, 0.77f, 0.74f}, 0, 0.5f},    {"steel", {0.60f, 0.60f, 0.62f}, 1, 0.45f},
    {"fabric red", {0.55f, 0.12f, 0.10f}, 0, 1.0f},        {"fabric blue", {0.10f, 0.20f, 0.50f}, 0, 1.0f},
    {"fabric green", {0.15f, 0.40f, 0.20f}, 0, 1.0f},      {"fabric grey", {0.35f, 0.35f, 0.37f}, 0, 1.0f},
    {"fabric mustard", {0.70f, 0.50f, 0.12f}, 0, 1.0f},    {"ceramic white", {0.85f, 0.83f, 0.78f}, 0, 0.4f},
    {"ceramic teal", {0.20f, 0.35f, 0.45f}, 0, 0.4f},      {"ceramic terracotta", {0.60f, 0.25f, 0.15f}, 0, 0.4f},
    {"ceramic black", {0.10f, 0.10f, 0.12f}, 0, 0.4f},     {"light panel", {0, 0, 0}, 0, 1.0f, {1.0f, 0.97f, 0.92f}, 25},
    {"bulb", {0, 0, 0}, 0, 1.0f, {1.0f, 0.85f, 0.6f}, 15},
};
// Indices into kMaterials.
constexpr int kConcrete = 0, kPlaster = 1, kCeiling = 2, kOak = 3, kWhite = 4, kSteel = 5;
constexpr int kFabric0 = 6, kFabrics = 5, kCeramic0 = 11, kCeramics = 4, kLightPanel = 15, kBulb = 16;
static_assert(std::size(kMaterials) == kBulb + 1);

// --- Writing --------------------------------------------------------------------------------

class Assembler {
public:
    Assembler(const std::filesystem::path& output, InteriorReport& report) : m_writer(output), m_report(report) {
        auto& mats = m_writer.json()["materials"];
        for (const MaterialSpec& s : kMaterials) {
            nlohmann::json j = {{"name", s.name},
                                {"pbrMetallicRoughness",
                                 {{"baseColorFactor", {s.base[0], s.base[1], s.base[2], 1.0f}},
                                  {"metallicFactor", s.metallic},
                                  {"roughnessFactor", s.roughness}}}};
            if (s.strength > 0) {
                j["emissiveFactor"] = {s.emissive[0], s.emissive[1], s.emissive[2]};
                j["extensions"]["KHR_materials_emissive_strength"] = {{"emissiveStrength", s.strength}};
                m_writer.use_extension("KHR_materials_emissive_strength");
            }
            mats.push_back(j);
        }
    }

    // A geometry written once; returns its index for instance().
    int geometry(const Part& m) {
        std::vector<double> lo(3, std::numeric_limits<double>::max()), hi(3, -std::numeric_limits<double>::max());
        std::vector<float> buf(3 * m.p.size());
        for (std::size_t i = 0; i < m.p.size(); ++i)
            for (int k = 0; k < 3; ++k) {
                buf[3 * i + k] = m.p[i][k];
                lo[k] = std::min(lo[k], double(m.p[i][k])), hi[k] = std::max(hi[k], double(m.p[i][k]));
            }
        Geometry g;
        g.position = m_writer.add_accessor(m_writer.add_view(buf.data(), buf.size() * 4, gltf::kArrayBuffer), gltf::kFloat, m.p.size(),
                                           "VEC3", lo, hi);
        for (std::size_t i = 0; i < m.n.size(); ++i)
            for (int k = 0; k < 3; ++k) buf[3 * i + k] = m.n[i][k];
        g.normal = m_writer.add_accessor(m_writer.add_view(buf.data(), buf.size() * 4, gltf::kArrayBuffer), gltf::kFloat, m.n.size(),
                                         "VEC3");
        g.indices = m_writer.add_accessor(m_writer.add_view(m.t.data(), m.t.size() * sizeof(Tri), gltf::kElementArrayBuffer),
                                          gltf::kUnsignedInt, 3 * m.t.size(), "SCALAR");
        g.vertices = m.p.size(), g.triangles = m.t.size();
        m_geometries.push_back(g);
        return static_cast<int>(m_geometries.size()) - 1;
    }

    // A node placing `geometry` with `material`: one object of the imported scene.
    void instance(const std::string& kind, const std::string& name, int geometry, int material, const Vec3f& at, float yaw = 0) {
        Geometry& g = m_geometries[static_cast<std::size_t>(geometry)];
        auto it = std::find_if(g.meshes.begin(), g.meshes.end(), [&](const auto& p) { return p.first == material; });
        if (it == g.meshes.end()) {
            nlohmann::json prim = {{"attributes", {{"POSITION", g.position}, {"NORMAL", g.normal}}},
                                   {"indices", g.indices},
                                   {"mode", 4},
                                   {"material", material}};
            m_writer.json()["meshes"].push_back(
                {{"name", fmt::format("{}.{}", kind, kMaterials[material].name)}, {"primitives", nlohmann::json::array({prim})}});
            g.meshes.emplace_back(material, static_cast<int>(m_writer.json()["meshes"].size()) - 1);
            it = g.meshes.end() - 1;
            ++m_report.meshes;
        }
        const Eigen::Quaternionf r(Eigen::AngleAxisf(yaw, Vec3f::UnitY()));
        nlohmann::json node = {{"name", name}, {"mesh", it->second}, {"translation", {at.x(), at.y(), at.z()}}};
        if (yaw != 0) node["rotation"] = {r.x(), r.y(), r.z(), r.w()};
        m_writer.json()["nodes"].push_back(node);
        m_writer.json()["scenes"][0]["nodes"].push_back(static_cast<int>(m_writer.json()["nodes"].size()) - 1);
        ++m_report.objects;
        ++m_report.kinds[kind];
        if (kMaterials[material].strength > 0) ++m_report.emitters;
        m_report.triangles += g.triangles;
        m_report.vertices += g.vertices;
    }

    // A camera at `eye` looking at `target` (glTF: along the node's -z, +y up).
    void camera(const std::string& name, const Vec3f& eye, const Vec3f& target) {
        const Vec3f d = target - eye;
        const float yaw = std::atan2(-d.x(), -d.z()), pitch = std::atan2(d.y(), std::hypot(d.x(), d.z()));
        const Eigen::Quaternionf q = Eigen::AngleAxisf(yaw, Vec3f::UnitY()) * Eigen::AngleAxisf(pitch, Vec3f::UnitX());
        m_writer.add_perspective_camera(name, eye, {q.x(), q.y(), q.z(), q.w()}, 1.0f, 16.0f / 9.0f, 0.05f);
        ++m_report.cameras;
    }

    gltf::Writer& writer() { return m_writer; }

private:
    struct Geometry {
        int position = -1, normal = -1, indices = -1;
        std::size_t vertices = 0, triangles = 0;
        std::vector<std::pair<int, int>> meshes;  // (material, glTF mesh)
    };
    gltf::Writer m_writer;
    InteriorReport& m_report;
    std::vector<Geometry> m_geometries;
};

// Evenly spread picks: k of n slots, the i-th at floor((i + offset) n / k).
std::vector<int> spread(int k, int n, double offset) {
    std::vector<int> out;
    for (int i = 0; i < k; ++i) out.push_back(std::min(n - 1, static_cast<int>(std::floor((i + offset) * n / k))));
    return out;
}

}  // namespace

InteriorReport generate_interior(const std::filesystem::path& output, const InteriorOptions& options) {
    if (options.objects < kMinInteriorObjects || options.objects > kMaxInteriorObjects)
        throw Error("--objects", fmt::format("a number of objects in [{}, {}]", kMinInteriorObjects, kMaxInteriorObjects),
                    std::to_string(options.objects));
    if (!(options.detail >= kMinInteriorDetail && options.detail <= kMaxInteriorDetail))
        throw Error("--detail", fmt::format("a tessellation detail in [{}, {}]", kMinInteriorDetail, kMaxInteriorDetail),
                    fmt::format("{}", options.detail));
    if (!gltf::is_gltf_path(output)) throw Error(output.string(), "an output file ending in .gltf or .glb", output.extension().string());
    const int n = options.objects;
    SplitMix64 rng{splitmix64(options.seed ^ 0x696e746572696f72ull)};  // "interior"
    auto jitter = [&](float a) { return a * float(2 * rng.uniform() - 1); };
    const Detail q{options.detail};

    // The counts: desk groups of 7 objects take about 62 % of the objects after the shell.
    const int groups = std::max(1, static_cast<int>(std::floor((n - 6) * 0.62 / 7)));
    int lights = std::max(1, static_cast<int>(std::lround(n * 0.06)));
    int shelves = std::max(1, static_cast<int>(std::lround(n * 0.06)));
    int panels = std::max(1, static_cast<int>(std::lround(n * 0.08)));
    // The room: desk groups on a grid of 3.4 x 3.0 m cells, 1.3 m around it for the shelves.
    const int cols = static_cast<int>(std::ceil(std::sqrt(groups * 1.4))), rows = (groups + cols - 1) / cols;
    constexpr float kCellX = 3.4f, kCellZ = 3.0f, kMargin = 1.3f, kHeight = 3.0f;
    const float width = float(cols) * kCellX + 2 * kMargin, depth = float(rows) * kCellZ + 2 * kMargin;
    // Wall slots 1.25 m wide, 0.8 m from the corners: (centre, inward normal's yaw).
    struct Slot {
        Vec3f at;  // on the wall, at floor level
        float yaw;
    };
    std::vector<Slot> slots;
    auto wall_slots = [&](const Vec3f& from, const Vec3f& along, float length, float yaw) {
        const int k = static_cast<int>(std::floor((length - 1.6f) / 1.25f));
        for (int i = 0; i < k; ++i) slots.push_back({from + along * (0.8f + 1.25f * (float(i) + 0.5f)), yaw});
    };
    // Front towards +z turned by yaw: the wall at z = -depth/2 faces +z (yaw 0), and so on.
    wall_slots({-width / 2, 0, -depth / 2}, Vec3f::UnitX(), width, 0);
    wall_slots({width / 2, 0, -depth / 2}, Vec3f::UnitZ(), depth, -kPi / 2);
    wall_slots({width / 2, 0, depth / 2}, -Vec3f::UnitX(), width, kPi);
    wall_slots({-width / 2, 0, depth / 2}, -Vec3f::UnitZ(), depth, kPi / 2);
    shelves = std::min(shelves, static_cast<int>(slots.size()));
    panels = std::min(panels, static_cast<int>(slots.size()));
    lights = std::min(lights, n - 6 - 7 * groups - shelves - panels);
    const int vases = n - 6 - 7 * groups - shelves - panels - lights;
    SLF_CHECK(vases >= 0 && lights >= 1, "{} objects: {} groups, {} shelves, {} panels, {} lights", n, groups, shelves, panels, lights);

    InteriorReport report;
    report.width = width, report.depth = depth, report.height = kHeight;
    Assembler out(output, report);

    // The shell: floor, ceiling and walls facing into the room, 1 m cells.
    auto cells = [](float len) { return std::max(1, static_cast<int>(std::ceil(len))); };
    const float w2 = width / 2, d2 = depth / 2;
    const Vec3f ex = Vec3f::UnitX() * width, ey = Vec3f::UnitY() * kHeight, ez = Vec3f::UnitZ() * depth;
    out.instance("floor", "floor", out.geometry(quad_grid({-w2, 0, -d2}, ez, ex, cells(depth), cells(width))), kConcrete, Vec3f::Zero());
    out.instance("ceiling", "ceiling", out.geometry(quad_grid({-w2, kHeight, -d2}, ex, ez, cells(width), cells(depth))), kCeiling,
                 Vec3f::Zero());
    out.instance("wall", "wall.north", out.geometry(quad_grid({-w2, 0, -d2}, ex, ey, cells(width), 3)), kPlaster, Vec3f::Zero());
    out.instance("wall", "wall.south", out.geometry(quad_grid({-w2, 0, d2}, ey, ex, 3, cells(width))), kPlaster, Vec3f::Zero());
    out.instance("wall", "wall.west", out.geometry(quad_grid({-w2, 0, -d2}, ey, ez, 3, cells(depth))), kPlaster, Vec3f::Zero());
    out.instance("wall", "wall.east", out.geometry(quad_grid({w2, 0, -d2}, ez, ey, cells(depth), 3)), kPlaster, Vec3f::Zero());

    const int g_chair[2] = {out.geometry(chair(q, 0)), out.geometry(chair(q, 1))};
    const int g_table = out.geometry(table(q)), g_lamp = out.geometry(lamp(q));
    const int g_bulb = out.geometry(sphere(0.028f, q.steps(14), q.seg(28)));
    const int g_shelf = out.geometry(shelf(q)), g_panel = out.geometry(wall_panel(q)), g_light = out.geometry(ceiling_light(q));

    // Where vases may stand: on each shelf's three upper boards (two places each), on each table.
    std::vector<std::pair<Vec3f, float>> vase_spots;
    for (int gi = 0; gi < groups; ++gi) {
        const int c = gi % cols, r = gi / cols;
        const Vec3f centre(-w2 + kMargin + kCellX * (float(c) + 0.5f) + jitter(0.15f), 0,
                           -d2 + kMargin + kCellZ * (float(r) + 0.5f) + jitter(0.15f));
        const float yaw = jitter(0.05f);
        const Eigen::Affine3f frame = placed(centre, yaw);
        const std::string g = std::to_string(gi + 1);
        out.instance("table", "table." + g, g_table, kOak, centre, yaw);
        const int variant = static_cast<int>(rng.below(2)), fabric = kFabric0 + static_cast<int>(rng.below(kFabrics));
        int k = 0;
        for (float x : {-0.4f, 0.4f})
            for (float side : {-1.0f, 1.0f}) {
                // Facing the table: a chair on the +z side turned round.
                const Vec3f local(x + jitter(0.05f), 0, side * (0.68f + 0.12f * float(rng.uniform())));
                const float chair_yaw = yaw + (side > 0 ? kPi : 0.0f) + jitter(0.15f);
                out.instance("chair", fmt::format("chair.{}.{}", g, ++k), g_chair[variant], fabric, frame * local, chair_yaw);
            }
        const float lx = rng.below(2) ? 0.55f : -0.55f, lz = rng.below(2) ? 0.22f : -0.22f;
        out.instance("lamp", "lamp." + g, g_lamp, kSteel, frame * Vec3f(lx, 0.75f, lz), yaw);
        out.instance("bulb", "bulb." + g, g_bulb, kBulb, frame * Vec3f(lx, 0.75f + kBulbHeight, lz), 0);
        vase_spots.emplace_back(frame * Vec3f(-lx * 0.6f, 0.75f, -lz), yaw);
    }
    for (int s : spread(shelves, static_cast<int>(slots.size()), 0.25)) {
        const Slot& sl = slots[static_cast<std::size_t>(s)];
        const Eigen::Affine3f frame = placed(sl.at, sl.yaw);
        out.instance("shelf", fmt::format("shelf.{}", report.kinds["shelf"] + 1), g_shelf, rng.below(2) ? kOak : kWhite,
                     frame * Vec3f(0, 0, 0.18f), sl.yaw);
        for (float y : kShelfBoardTops)
            for (float x : {-0.22f, 0.22f}) vase_spots.emplace_back(frame * Vec3f(x + jitter(0.06f), y, 0.19f + jitter(0.04f)), sl.yaw);
    }
    for (int s : spread(panels, static_cast<int>(slots.size()), 0.75)) {
        const Slot& sl = slots[static_cast<std::size_t>(s)];
        out.instance("panel", fmt::format("panel.{}", report.kinds["panel"] + 1), g_panel,
                     kFabric0 + static_cast<int>(rng.below(kFabrics)), placed(sl.at, sl.yaw) * Vec3f(0, 2.35f, 0.025f), sl.yaw);
    }
    {  // Ceiling light panels on a grid of about the room's proportions.
        const int lc = std::max(1, static_cast<int>(std::lround(std::sqrt(lights * width / depth))));
        const int lr = (lights + lc - 1) / lc;
        for (int i = 0; i < lights; ++i) {
            const Vec3f at(-w2 + width * (float(i % lc) + 0.5f) / float(lc), kHeight - 0.03f,
                           -d2 + depth * (float(i / lc) + 0.5f) / float(lr));
            out.instance("light", fmt::format("light.{}", i + 1), g_light, kLightPanel, at, 0);
        }
    }
    // Vases at seeded spots (a Fisher-Yates shuffle), each a geometry of its own.
    SLF_CHECK(vases <= static_cast<int>(vase_spots.size()), "{} vases for {} places", vases, vase_spots.size());
    for (std::size_t i = vase_spots.size(); i > 1; --i) std::swap(vase_spots[i - 1], vase_spots[rng.below(i)]);
    for (int i = 0; i < vases; ++i) {
        const auto& [at, yaw] = vase_spots[static_cast<std::size_t>(i)];
        out.instance("vase", fmt::format("vase.{}", i + 1), out.geometry(vase(q, rng)),
                     kCeramic0 + static_cast<int>(rng.below(kCeramics)), at, yaw + jitter(kPi));
    }
    // Cameras: from a corner across the room, and down the middle aisle.
    out.camera("overview", {-w2 + 0.8f, 1.7f, d2 - 0.8f}, {w2 * 0.3f, 0.6f, -d2 * 0.4f});
    out.camera("aisle", {0.1f, 1.6f, d2 - 0.5f}, {0.1f, 0.9f, -d2});
    out.writer().json()["asset"]["generator"] = "slfkit slf scene generate (interior)";
    report.bytes = out.writer().write();
    return report;
}

}  // namespace slf
