// E. Lengyel 2001, "Computing Tangent Space Basis Vectors for an Arbitrary Mesh", Terathon
// Software 3D Graphics Library (per-vertex tangents from accumulated per-triangle dp/du).
#include "slf/scene/mesh.h"

#include "slf/core/error.h"
#include "slf/directions/frame.h"
#include "slf/scene/gltf_reader.h"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <tuple>

namespace slf {

namespace fs = std::filesystem;

namespace {

constexpr float kDegenerateUvArea = 1e-14f;  // |duv cross| below this: no tangent contribution

std::string lower_extension(const fs::path& p) {
    std::string e = p.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return e;
}

Mesh load_obj(const fs::path& path) {
    check_obj_numbers(path);
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.vertex_color = false;
    config.mtl_search_path = path.parent_path().string();
    tinyobj::ObjReader reader;
    if (!reader.ParseFromFile(path.string(), config)) {
        std::string msg = reader.Error();
        while (!msg.empty() && (msg.back() == '\n' || msg.back() == '\r')) msg.pop_back();
        throw Error(path.string(), "a readable Wavefront OBJ file", msg.empty() ? "a parse failure" : msg);
    }
    const auto& attrib = reader.GetAttrib();
    Mesh mesh;
    std::map<std::tuple<int, int, int>, std::uint32_t> unified;
    bool any_uv = false, all_uv = true, all_normals = true;
    for (const auto& shape : reader.GetShapes()) {
        const auto& idx = shape.mesh.indices;
        for (size_t f = 0; f + 2 < idx.size(); f += 3) {
            std::array<std::uint32_t, 3> tri{};
            for (int k = 0; k < 3; ++k) {
                const auto& i = idx[f + static_cast<size_t>(k)];
                if (i.vertex_index < 0) throw Error(path.string(), "faces with vertex indices", "a face without one");
                // Indices into the file's v / vt / vn lists, checked before they are read.
                auto check = [&](int index, size_t count, const char* what) {
                    if (index >= static_cast<int>(count))
                        throw Error(path.string(), fmt::format("{} indices in 1..{} (the file defines {})", what, count, count),
                                    fmt::format("{} in face {}{}", index + 1, f / 3 + 1,
                                                shape.name.empty() ? std::string() : " of '" + shape.name + "'"));
                };
                check(i.vertex_index, attrib.vertices.size() / 3, "vertex");
                if (i.texcoord_index >= 0) check(i.texcoord_index, attrib.texcoords.size() / 2, "texture coordinate");
                if (i.normal_index >= 0) check(i.normal_index, attrib.normals.size() / 3, "normal");
                any_uv |= i.texcoord_index >= 0;
                all_uv &= i.texcoord_index >= 0;
                all_normals &= i.normal_index >= 0;
                auto key = std::make_tuple(i.vertex_index, i.texcoord_index, i.normal_index);
                auto [it, inserted] = unified.try_emplace(key, static_cast<std::uint32_t>(mesh.positions.size()));
                if (inserted) {
                    const float* p = &attrib.vertices[3 * static_cast<size_t>(i.vertex_index)];
                    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
                        throw Error(path.string(), "finite vertex positions",
                                    fmt::format("({}, {}, {}) at vertex {}", p[0], p[1], p[2], i.vertex_index + 1));
                    mesh.positions.emplace_back(p[0], p[1], p[2]);
                    if (i.texcoord_index >= 0) {
                        const float* t = &attrib.texcoords[2 * static_cast<size_t>(i.texcoord_index)];
                        if (!std::isfinite(t[0]) || !std::isfinite(t[1]))
                            throw Error(path.string(), "finite texture coordinates",
                                        fmt::format("({}, {}) at vt {}", t[0], t[1], i.texcoord_index + 1));
                        mesh.uvs.emplace_back(t[0], t[1]);
                    } else {
                        mesh.uvs.emplace_back(0, 0);
                    }
                    if (i.normal_index >= 0) {
                        const float* n = &attrib.normals[3 * static_cast<size_t>(i.normal_index)];
                        if (!std::isfinite(n[0]) || !std::isfinite(n[1]) || !std::isfinite(n[2]))
                            throw Error(path.string(), "finite normals",
                                        fmt::format("({}, {}, {}) at vn {}", n[0], n[1], n[2], i.normal_index + 1));
                        mesh.normals.emplace_back(Vec3f(n[0], n[1], n[2]).normalized());
                    } else {
                        mesh.normals.emplace_back(0, 0, 1);
                    }
                }
                tri[static_cast<size_t>(k)] = it->second;
            }
            mesh.triangles.push_back(tri);
        }
    }
    if (mesh.triangles.empty()) throw Error(path.string(), "a mesh with at least one face", "no faces");
    if (!any_uv) mesh.uvs.clear();
    else if (!all_uv) throw Error(path.string(), "texture coordinates (vt) on every face corner or on none", "some corners without");
    if (!all_normals) compute_vertex_normals(mesh);
    if (mesh.has_uvs()) compute_vertex_tangents(mesh);
    return mesh;
}

// Every triangle primitive of the default scene, world space in the project's frame
// (slf/scene/gltf_reader.h), merged. The uvs are the lightmap set the importer prefers:
// TEXCOORD_1 when every primitive has it, else TEXCOORD_0 when every primitive has it. The
// material uvs are TEXCOORD_0 when every primitive has it.
Mesh load_gltf(const fs::path& path) {
    const GltfFile gltf(path);
    std::vector<std::string> warnings;  // skipped primitives: the mesh is what remains
    std::vector<GltfPrimitive> parts;
    gltf.for_each_node([&](int n, const Transform& world) {
        const int mesh = gltf.node_mesh(n, warnings);
        if (mesh < 0) return;
        for (std::size_t p = 0; p < gltf.primitive_count(mesh); ++p)
            if (auto prim = gltf.primitive(n, mesh, static_cast<int>(p), world, warnings)) parts.push_back(std::move(*prim));
    });
    const bool all_uv1 = !parts.empty() && std::all_of(parts.begin(), parts.end(), [](const GltfPrimitive& p) { return !p.uv1.empty(); });
    const bool all_uv0 = !parts.empty() && std::all_of(parts.begin(), parts.end(), [](const GltfPrimitive& p) { return !p.uv0.empty(); });
    const bool any_uv = std::any_of(parts.begin(), parts.end(), [](const GltfPrimitive& p) { return !p.uv0.empty() || !p.uv1.empty(); });
    if (any_uv && !all_uv1 && !all_uv0)
        throw Error(path.string(), "TEXCOORD_1 or TEXCOORD_0 on every primitive or on none", "some primitives without");
    // The file's tangents only when every primitive has them (normal maps read TEXCOORD_0's frame).
    const bool all_tangents = all_uv0 && std::all_of(parts.begin(), parts.end(), [](const GltfPrimitive& p) {
                                  return p.mesh.material_tangents.size() == p.mesh.positions.size();
                              });
    Mesh result;
    for (auto& p : parts) {
        if (all_uv0) p.mesh.material_uvs = p.uv0;
        if (!all_tangents) p.mesh.material_tangents.clear();
        if (all_uv1) p.mesh.uvs = std::move(p.uv1);
        else if (all_uv0) p.mesh.uvs = std::move(p.uv0);
        result.append(p.mesh);
    }
    if (result.triangles.empty()) throw Error(path.string(), "a mesh with at least one triangle", "no triangles");
    // glTF's uv origin is the top-left corner with v down, the atlas convention too.
    if (result.has_uvs()) compute_vertex_tangents(result);
    return result;
}

}  // namespace

// (mesh.h) tinyobjloader reads a number it cannot parse as 0, Assimp some of them as finite.
void check_obj_numbers(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path.string(), "a readable Wavefront OBJ file", "a file that cannot be opened");
    std::string line;
    std::size_t line_number = 0, counts[3] = {0, 0, 0};
    while (std::getline(in, line)) {
        ++line_number;
        std::size_t i = line.find_first_not_of(" \t");
        if (i == std::string::npos || line[i] != 'v') continue;
        int kind = -1, coordinates = 0;  // 0: v (3 checked), 1: vt (2), 2: vn (3)
        auto blank = [&](std::size_t k) { return k >= line.size() || line[k] == ' ' || line[k] == '\t' || line[k] == '\r'; };
        if (blank(i + 1)) kind = 0, coordinates = 3, i += 1;
        else if (line[i + 1] == 't' && blank(i + 2)) kind = 1, coordinates = 2, i += 2;
        else if (line[i + 1] == 'n' && blank(i + 2)) kind = 2, coordinates = 3, i += 2;
        if (kind < 0) continue;
        const std::size_t index = ++counts[kind];
        for (int c = 0; c < coordinates; ++c) {
            i = line.find_first_not_of(" \t\r", i);
            if (i == std::string::npos) break;  // fewer numbers: tinyobjloader's defaults, as before
            const std::size_t end = std::min(line.find_first_of(" \t\r", i), line.size());
            const std::string token = line.substr(i, end - i);
            char* stop = nullptr;
            const double value = std::strtod(token.c_str(), &stop);
            // Decimal notation only (what tinyobjloader reads): no "nan", "inf" or hexadecimal.
            const bool decimal = token.find_first_not_of("0123456789+-.eE") == std::string::npos;
            const bool ok = decimal && stop == token.c_str() + token.size() && std::isfinite(value) &&
                            std::abs(value) <= double(std::numeric_limits<float>::max());
            if (!ok) {
                static constexpr const char* kExpected[3] = {"finite vertex positions", "finite texture coordinates", "finite normals"};
                static constexpr const char* kElement[3] = {"vertex", "vt", "vn"};
                throw Error(path.string(), kExpected[kind],
                            fmt::format("'{}' at {} {} (line {})", token, kElement[kind], index, line_number));
            }
            i = end;
        }
    }
}

Vec3f Mesh::face_normal(std::size_t i) const {
    const auto& t = triangles[i];
    Vec3f n = (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]);
    float len = n.norm();
    return len > 0 ? Vec3f(n / len) : Vec3f(0, 0, 1);
}

double Mesh::area() const {
    double a = 0;
    for (const auto& t : triangles) a += 0.5 * (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]).norm();
    return a;
}

void Mesh::append(const Mesh& other) {
    const auto base = static_cast<std::uint32_t>(positions.size());
    const bool had_vertices = base > 0;
    auto extend = [&](auto& mine, const auto& theirs, auto fill) {
        if (theirs.empty() && mine.empty()) return;
        if (mine.empty() && had_vertices) mine.assign(base, fill);
        if (theirs.empty()) mine.insert(mine.end(), other.positions.size(), fill);
        else mine.insert(mine.end(), theirs.begin(), theirs.end());
    };
    extend(normals, other.normals, Vec3f(0, 0, 1));
    extend(tangents, other.tangents, Vec3f(1, 0, 0));
    extend(uvs, other.uvs, Vec2f(0, 0));
    extend(material_uvs, other.material_uvs, Vec2f(0, 0));
    extend(material_tangents, other.material_tangents, Vec4f(1, 0, 0, 1));
    positions.insert(positions.end(), other.positions.begin(), other.positions.end());
    for (const auto& t : other.triangles) triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

Transform Transform::from_trs(const Vec3f& translate, const Vec3f& rotate_deg, const Vec3f& scale) {
    Transform t;
    Eigen::Matrix3f r = (Eigen::AngleAxisf(radians(rotate_deg.z()), Vec3f::UnitZ()) *
                         Eigen::AngleAxisf(radians(rotate_deg.y()), Vec3f::UnitY()) *
                         Eigen::AngleAxisf(radians(rotate_deg.x()), Vec3f::UnitX()))
                            .toRotationMatrix();
    t.linear = r * scale.asDiagonal();
    t.translation = translate;
    return t;
}

bool Transform::is_identity() const { return linear.isIdentity(0) && translation.isZero(0); }

void transform_mesh(Mesh& mesh, const Transform& xf) {
    if (xf.is_identity()) return;
    for (auto& p : mesh.positions) p = xf.point(p);
    Eigen::Matrix3f normal_matrix = xf.linear.inverse().transpose();
    const bool flips = xf.linear.determinant() < 0;
    for (auto& n : mesh.normals) n = (normal_matrix * n).normalized();
    for (auto& t : mesh.tangents) t = (xf.linear * t).normalized();
    for (auto& t : mesh.material_tangents) {  // a mirroring transform flips the bitangent's side
        const Vec3f x = (xf.linear * t.head<3>()).normalized();
        t = Vec4f(x.x(), x.y(), x.z(), flips ? -t.w() : t.w());
    }
    if (flips)
        for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
}

void compute_vertex_normals(Mesh& mesh) {
    mesh.normals.assign(mesh.positions.size(), Vec3f::Zero());
    for (const auto& t : mesh.triangles) {
        Vec3f n = (mesh.positions[t[1]] - mesh.positions[t[0]]).cross(mesh.positions[t[2]] - mesh.positions[t[0]]);
        for (auto v : t) mesh.normals[v] += n;  // area-weighted (|n| = 2 * area)
    }
    for (auto& n : mesh.normals) {
        float len = n.norm();
        n = len > 0 ? Vec3f(n / len) : Vec3f(0, 0, 1);
    }
}

void compute_vertex_tangents(Mesh& mesh) {
    SLF_CHECK(mesh.has_uvs() && mesh.has_normals());
    std::vector<Vec3f> acc(mesh.positions.size(), Vec3f::Zero());
    for (const auto& t : mesh.triangles) {
        Vec3f e1 = mesh.positions[t[1]] - mesh.positions[t[0]], e2 = mesh.positions[t[2]] - mesh.positions[t[0]];
        Vec2f d1 = mesh.uvs[t[1]] - mesh.uvs[t[0]], d2 = mesh.uvs[t[2]] - mesh.uvs[t[0]];
        float det = d1.x() * d2.y() - d2.x() * d1.y();
        if (std::abs(det) < kDegenerateUvArea) continue;
        // dp/du, weighted by the triangle's uv area (|det| / 2) through the unnormalised solve.
        Vec3f dpdu = (e1 * d2.y() - e2 * d1.y()) * (det > 0 ? 1.0f : -1.0f);
        for (auto v : t) acc[v] += dpdu;
    }
    mesh.tangents.resize(mesh.positions.size());
    for (size_t v = 0; v < acc.size(); ++v) {
        const Vec3f& n = mesh.normals[v];
        Vec3f t = acc[v] - n * n.dot(acc[v]);
        float len = t.norm();
        mesh.tangents[v] = len > 1e-12f ? Vec3f(t / len) : Frame::from_normal(n).t;
    }
}

void compute_material_tangents(Mesh& mesh) {
    SLF_CHECK(mesh.material_uvs.size() == mesh.positions.size() && mesh.has_normals());
    std::vector<Vec3f> su(mesh.positions.size(), Vec3f::Zero()), sv(mesh.positions.size(), Vec3f::Zero());
    for (const auto& t : mesh.triangles) {
        const Vec3f e1 = mesh.positions[t[1]] - mesh.positions[t[0]], e2 = mesh.positions[t[2]] - mesh.positions[t[0]];
        const Vec2f d1 = mesh.material_uvs[t[1]] - mesh.material_uvs[t[0]], d2 = mesh.material_uvs[t[2]] - mesh.material_uvs[t[0]];
        const float det = d1.x() * d2.y() - d2.x() * d1.y();
        if (!(std::abs(det) >= kDegenerateUvArea)) continue;
        // dp/du and dp/dv, each weighted by the triangle's uv area through the unnormalised solve.
        const float s = det > 0 ? 1.0f : -1.0f;
        const Vec3f dpdu = (e1 * d2.y() - e2 * d1.y()) * s, dpdv = (e2 * d1.x() - e1 * d2.x()) * s;
        for (auto v : t) su[v] += dpdu, sv[v] += dpdv;
    }
    mesh.material_tangents.resize(mesh.positions.size());
    for (size_t v = 0; v < su.size(); ++v) {
        const Vec3f& n = mesh.normals[v];
        Vec3f t = su[v] - n * n.dot(su[v]);
        const float len = t.norm();
        t = len > 1e-12f ? Vec3f(t / len) : Frame::from_normal(n).t;
        const float w = n.cross(t).dot(-sv[v]) < 0 ? -1.0f : 1.0f;
        mesh.material_tangents[v] = Vec4f(t.x(), t.y(), t.z(), w);
    }
}

Mesh load_mesh(const fs::path& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw Error(path.string(), "an existing mesh file", "no such file");
    std::string ext = lower_extension(path);
    if (ext == ".obj") return load_obj(path);
    if (ext == ".gltf" || ext == ".glb") return load_gltf(path);
    throw Error(path.string(), "a mesh file ending in .obj, .gltf or .glb", fmt::format("'{}'", ext));
}

Mesh make_quad_mesh(const Vec3f& corner, const Vec3f& edge_u, const Vec3f& edge_v) {
    Mesh m;
    m.positions = {corner, corner + edge_u, corner + edge_u + edge_v, corner + edge_v};
    m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    Vec3f n = edge_u.cross(edge_v).normalized();
    m.normals.assign(4, n);
    m.tangents.assign(4, (edge_u - n * n.dot(edge_u)).normalized());
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    return m;
}

}  // namespace slf

namespace slf {

std::vector<NamedMesh> make_box_faces(const Vec3f& lo, const Vec3f& hi, bool inward) {
    const Vec3f d = hi - lo;
    const Vec3f ex(d.x(), 0, 0), ey(0, d.y(), 0), ez(0, 0, d.z());
    // Outward-facing quads (edge_u x edge_v along the outward normal).
    std::vector<NamedMesh> faces = {
        {"-x", make_quad_mesh(lo, ez, ey)}, {"+x", make_quad_mesh(Vec3f(hi.x(), lo.y(), lo.z()), ey, ez)},
        {"-y", make_quad_mesh(lo, ex, ez)}, {"+y", make_quad_mesh(Vec3f(lo.x(), hi.y(), lo.z()), ez, ex)},
        {"-z", make_quad_mesh(lo, ey, ex)}, {"+z", make_quad_mesh(Vec3f(lo.x(), lo.y(), hi.z()), ex, ey)},
    };
    if (inward)
        for (auto& f : faces) {
            for (auto& t : f.mesh.triangles) std::swap(t[1], t[2]);
            for (auto& n : f.mesh.normals) n = -n;
        }
    return faces;
}

}  // namespace slf
