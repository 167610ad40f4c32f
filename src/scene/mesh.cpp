// E. Lengyel 2001, "Computing Tangent Space Basis Vectors for an Arbitrary Mesh", Terathon
// Software 3D Graphics Library (per-vertex tangents from accumulated per-triangle dp/du).
#include "slf/scene/mesh.h"

#include "slf/core/error.h"
#include "slf/directions/frame.h"

#include <tiny_gltf.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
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

// The bytes of accessor `index`: its element count, stride and first byte, every index
// (accessor, buffer view, buffer) range-checked and the last element inside its buffer.
struct AccessorBytes {
    const tinygltf::Accessor* accessor = nullptr;
    const unsigned char* data = nullptr;
    size_t stride = 0;
};

AccessorBytes accessor_bytes(const tinygltf::Model& model, int index, int element_bytes, const std::string& where) {
    if (index < 0 || static_cast<size_t>(index) >= model.accessors.size())
        throw Error(where, fmt::format("an accessor index below {}", model.accessors.size()), std::to_string(index));
    const auto& acc = model.accessors[static_cast<size_t>(index)];
    if (acc.sparse.isSparse) throw Error(where, fmt::format("accessor {} without sparse storage", index), "a sparse accessor");
    if (acc.bufferView < 0 || static_cast<size_t>(acc.bufferView) >= model.bufferViews.size())
        throw Error(where, fmt::format("accessor {} with a buffer view index below {}", index, model.bufferViews.size()),
                    std::to_string(acc.bufferView));
    const auto& view = model.bufferViews[static_cast<size_t>(acc.bufferView)];
    if (view.buffer < 0 || static_cast<size_t>(view.buffer) >= model.buffers.size())
        throw Error(where, fmt::format("buffer view {} with a buffer index below {}", acc.bufferView, model.buffers.size()),
                    std::to_string(view.buffer));
    const auto& buffer = model.buffers[static_cast<size_t>(view.buffer)];
    const size_t stride = view.byteStride ? view.byteStride : static_cast<size_t>(element_bytes);
    // In 64-bit arithmetic with every term bounded by the buffer size: no overflow.
    const std::uint64_t size = buffer.data.size();
    const std::uint64_t base = std::uint64_t(view.byteOffset) + acc.byteOffset;
    const bool inside = view.byteOffset <= size && acc.byteOffset <= size && stride <= size && acc.count <= size &&
                        (acc.count == 0 || base + std::uint64_t(stride) * (acc.count - 1) + element_bytes <= size);
    if (!inside)
        throw Error(where, fmt::format("accessor {} inside its buffer ({} bytes)", index, size),
                    fmt::format("{} elements of {} bytes, stride {}, from byte {}", acc.count, element_bytes, stride, base));
    return {&acc, acc.count ? buffer.data.data() + base : nullptr, stride};
}

// Reads accessor `index` as `components` floats per element (normalised integer types too).
std::vector<float> read_accessor(const tinygltf::Model& model, int index, int components, const std::string& where) {
    if (index < 0 || static_cast<size_t>(index) >= model.accessors.size())
        throw Error(where, fmt::format("an accessor index below {}", model.accessors.size()), std::to_string(index));
    const auto& a = model.accessors[static_cast<size_t>(index)];
    int ncomp = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
    if (ncomp != components) throw Error(where, fmt::format("{} components per element", components), std::to_string(ncomp));
    int csize = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.componentType));
    if (csize <= 0) throw Error(where, "float, normalised ubyte or ushort components", std::to_string(a.componentType));
    const AccessorBytes bytes = accessor_bytes(model, index, csize * ncomp, where);
    const auto& acc = *bytes.accessor;
    std::vector<float> out(acc.count * static_cast<size_t>(components));
    for (size_t e = 0; e < acc.count; ++e)
        for (int c = 0; c < components; ++c) {
            const unsigned char* p = bytes.data + e * bytes.stride + static_cast<size_t>(c * csize);
            float v = 0;
            switch (acc.componentType) {
            case TINYGLTF_COMPONENT_TYPE_FLOAT: std::memcpy(&v, p, 4); break;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: v = *p / 255.0f; break;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                std::uint16_t s;
                std::memcpy(&s, p, 2);
                v = s / 65535.0f;
                break;
            }
            default: throw Error(where, "float, normalised ubyte or ushort components", std::to_string(acc.componentType));
            }
            if (!std::isfinite(v))
                throw Error(where, fmt::format("finite values in accessor {}", index), fmt::format("{} in element {}", v, e));
            out[e * static_cast<size_t>(components) + static_cast<size_t>(c)] = v;
        }
    return out;
}

std::vector<std::uint32_t> read_indices(const tinygltf::Model& model, int index, const std::string& where) {
    if (index < 0 || static_cast<size_t>(index) >= model.accessors.size())
        throw Error(where, fmt::format("an index accessor below {}", model.accessors.size()), std::to_string(index));
    const auto& a = model.accessors[static_cast<size_t>(index)];
    int csize = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.componentType));
    if (csize <= 0 || a.type != TINYGLTF_TYPE_SCALAR)
        throw Error(where, fmt::format("scalar unsigned integer indices in accessor {}", index), std::to_string(a.componentType));
    const AccessorBytes bytes = accessor_bytes(model, index, csize, where);
    const auto& acc = *bytes.accessor;
    std::vector<std::uint32_t> out(acc.count);
    for (size_t e = 0; e < acc.count; ++e) {
        const unsigned char* p = bytes.data + e * bytes.stride;
        switch (acc.componentType) {
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out[e] = *p; break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            std::uint16_t s;
            std::memcpy(&s, p, 2);
            out[e] = s;
            break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: std::memcpy(&out[e], p, 4); break;
        default: throw Error(where, "unsigned integer indices", std::to_string(acc.componentType));
        }
    }
    return out;
}

Mesh load_gltf(const fs::path& path) {
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    bool ok = lower_extension(path) == ".glb" ? loader.LoadBinaryFromFile(&model, &err, &warn, path.string())
                                              : loader.LoadASCIIFromFile(&model, &err, &warn, path.string());
    if (!ok) throw Error(path.string(), "a readable glTF 2.0 file", err.empty() ? "a parse failure" : err);
    const std::string where = path.string();
    Mesh result;
    bool any_uv = false, all_uv = true, all_normals = true;
    std::vector<Mesh> parts;
    // glTF 2.0, section 3.5.1: the node hierarchy is a set of disjoint strict trees. A node met
    // a second time is a cycle (or a node with two parents, whose copies could multiply without
    // bound): refused instead of recursing for ever.
    std::vector<std::uint8_t> seen(model.nodes.size(), 0);
    std::function<void(int, const Transform&)> visit = [&](int node_index, const Transform& parent) {
        if (node_index < 0 || static_cast<size_t>(node_index) >= model.nodes.size())
            throw Error(where, fmt::format("node indices below {}", model.nodes.size()), std::to_string(node_index));
        if (seen[static_cast<size_t>(node_index)])
            throw Error(where, "a node hierarchy of disjoint trees (no cycles, one parent per node)",
                        fmt::format("node {} reached twice", node_index));
        seen[static_cast<size_t>(node_index)] = 1;
        const auto& node = model.nodes[static_cast<size_t>(node_index)];
        if (node.mesh >= 0 && static_cast<size_t>(node.mesh) >= model.meshes.size())
            throw Error(where, fmt::format("node {} with a mesh index below {}", node_index, model.meshes.size()),
                        std::to_string(node.mesh));
        Transform world = parent * Transform::from_gltf_node(node.matrix, node.translation, node.rotation, node.scale);
        if (node.mesh >= 0) {
            for (const auto& prim : model.meshes[static_cast<size_t>(node.mesh)].primitives) {
                if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;
                auto pos_it = prim.attributes.find("POSITION");
                if (pos_it == prim.attributes.end()) throw Error(where, "primitives with POSITION", "one without");
                Mesh m;
                auto pos = read_accessor(model, pos_it->second, 3, where);
                for (size_t i = 0; i + 2 < pos.size(); i += 3) m.positions.emplace_back(pos[i], pos[i + 1], pos[i + 2]);
                if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) {
                    auto n = read_accessor(model, it->second, 3, where);
                    for (size_t i = 0; i + 2 < n.size(); i += 3) m.normals.emplace_back(Vec3f(n[i], n[i + 1], n[i + 2]).normalized());
                } else {
                    all_normals = false;
                }
                if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) {
                    auto t = read_accessor(model, it->second, 2, where);
                    for (size_t i = 0; i + 1 < t.size(); i += 2) m.uvs.emplace_back(t[i], t[i + 1]);
                    any_uv = true;
                } else {
                    all_uv = false;
                }
                if ((!m.normals.empty() && m.normals.size() != m.positions.size()) ||
                    (!m.uvs.empty() && m.uvs.size() != m.positions.size()))
                    throw Error(where, fmt::format("NORMAL and TEXCOORD_0 with one element per POSITION ({})", m.positions.size()),
                                fmt::format("{} normals, {} uvs", m.normals.size(), m.uvs.size()));
                std::vector<std::uint32_t> idx;
                if (prim.indices >= 0) idx = read_indices(model, prim.indices, where);
                else
                    for (std::uint32_t i = 0; i < m.positions.size(); ++i) idx.push_back(i);
                for (size_t i = 0; i + 2 < idx.size(); i += 3) {
                    for (int k = 0; k < 3; ++k)
                        if (idx[i + static_cast<size_t>(k)] >= m.positions.size())
                            throw Error(where, "indices below the vertex count", std::to_string(idx[i + static_cast<size_t>(k)]));
                    m.triangles.push_back({idx[i], idx[i + 1], idx[i + 2]});
                }
                if (!m.has_normals()) compute_vertex_normals(m);
                transform_mesh(m, world);
                parts.push_back(std::move(m));
            }
        }
        for (int child : node.children) visit(child, world);
    };
    int scene_index = model.defaultScene >= 0 ? model.defaultScene : 0;
    if (model.scenes.empty()) {
        // No scene: every root node (one that is nobody's child).
        std::vector<std::uint8_t> is_child(model.nodes.size(), 0);
        for (const auto& node : model.nodes)
            for (int child : node.children)
                if (child >= 0 && static_cast<size_t>(child) < model.nodes.size()) is_child[static_cast<size_t>(child)] = 1;
        for (size_t n = 0; n < model.nodes.size(); ++n)
            if (!is_child[n]) visit(static_cast<int>(n), Transform{});
    } else {
        if (scene_index >= static_cast<int>(model.scenes.size()))
            throw Error(where, fmt::format("a default scene index below {}", model.scenes.size()), std::to_string(scene_index));
        for (int n : model.scenes[static_cast<size_t>(scene_index)].nodes) visit(n, Transform{});
    }
    if (any_uv && !all_uv) throw Error(where, "TEXCOORD_0 on every primitive or on none", "some primitives without");
    for (auto& p : parts) {
        if (!any_uv) p.uvs.clear();
        result.append(p);
    }
    if (result.triangles.empty()) throw Error(where, "a mesh with at least one triangle", "no triangles");
    (void)all_normals;
    // glTF's uv origin is the top-left corner with v down, the atlas convention too.
    if (result.has_uvs()) compute_vertex_tangents(result);
    return result;
}

}  // namespace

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
    positions.insert(positions.end(), other.positions.begin(), other.positions.end());
    for (const auto& t : other.triangles) triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

Transform Transform::from_gltf_node(const std::vector<double>& matrix, const std::vector<double>& translation,
                                    const std::vector<double>& rotation, const std::vector<double>& scale) {
    Transform t;
    if (matrix.size() == 16) {  // column-major
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) t.linear(r, c) = static_cast<float>(matrix[static_cast<size_t>(c * 4 + r)]);
        t.translation = Vec3f(float(matrix[12]), float(matrix[13]), float(matrix[14]));
        return t;
    }
    Eigen::Matrix3f s = Eigen::Matrix3f::Identity();
    if (scale.size() == 3) s.diagonal() = Vec3f(float(scale[0]), float(scale[1]), float(scale[2]));
    Eigen::Quaternionf q = Eigen::Quaternionf::Identity();
    if (rotation.size() == 4) q = Eigen::Quaternionf(float(rotation[3]), float(rotation[0]), float(rotation[1]), float(rotation[2]));
    t.linear = q.normalized().toRotationMatrix() * s;  // T * R * S
    if (translation.size() == 3) t.translation = Vec3f(float(translation[0]), float(translation[1]), float(translation[2]));
    return t;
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
