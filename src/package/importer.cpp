// Scene import, glTF side and the format-independent stages (lightmaps, JSON, writing).
//
// Khronos Group 2021, "glTF 2.0 Specification" (3.5 nodes and transforms, 3.6 accessors and
// sparse accessors, 3.7.2 primitive modes, 3.9 metallic-roughness materials and sRGB textures,
// 3.10 cameras); Khronos 2018, "KHR_lights_punctual"; Khronos 2021,
// "KHR_materials_emissive_strength"; Khronos 2020, "KHR_mesh_quantization". The structure follows
// Filament's gltfio (structure and materials read apart from resource loading) and pbrt-v4's
// plain intermediate scene description.
#include "slf/package/importer.h"

#include "slf/core/clock.h"
#include "slf/core/colour.h"
#include "slf/core/files.h"
#include "slf/core/image.h"
#include "slf/package/mesh_output.h"

#include "slf/atlas/atlas_generator.h"
#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/slf/synth.h"

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <map>

#include <unistd.h>

namespace slf {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;  // keys in the order written: the scene file is for editing

namespace {

constexpr float kPolishedAlphaSquared = 0.01f;  // GGX alpha^2 below this: a polished metal -> mirror
constexpr float kMinRoughness = 1e-3f;          // the scene parser's lower bound
constexpr float kMaxEmission = 1e6f;            // the scene parser's upper bound
constexpr float kBlackBase = 1e-3f;             // base colour at or below this: black
constexpr int kCameraWidth = 1280, kCameraDefaultHeight = 720;
constexpr float kMinFovDeg = 1, kMaxFovDeg = 170;  // the scene parser's range
constexpr int kMinAtlas = 16;
constexpr std::size_t kMaxFileStem = 80;

std::string lower_extension(const fs::path& p) {
    std::string e = p.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return e;
}

}  // namespace

// --- Building blocks -------------------------------------------------------------------------

Eigen::Matrix3f z_up_from_y_up() {
    Eigen::Matrix3f m;
    m << 1, 0, 0,  //
        0, 0, -1,  //
        0, 1, 0;
    return m;
}

SurfaceMaterial material_from_metallic_roughness(const MetallicRoughness& p) {
    const Vec3f base = p.base_colour.cwiseMax(0.0f).cwiseMin(1.0f);
    const float metal = std::clamp(p.metallic, 0.0f, 1.0f);
    const float perceptual = std::clamp(p.perceptual_roughness, 0.0f, 1.0f);
    SurfaceMaterial m;
    m.diffuse = base * (1 - metal);
    m.specular = std::clamp(0.04f * (1 - metal) + metal * luminance(base), 0.0f, 1.0f);
    m.roughness = std::max(kMinRoughness, perceptual * perceptual);
    m.mirror = m.roughness * m.roughness < kPolishedAlphaSquared ? metal : 0.0f;
    m.emission = p.emission.cwiseMax(0.0f).cwiseMin(kMaxEmission);
    if (!m.emission.allFinite()) m.emission = Vec3f::Zero();
    return m;
}

bool is_pure_emitter(const MetallicRoughness& p) { return p.emission.maxCoeff() > 0 && p.base_colour.maxCoeff() <= kBlackBase; }

std::string unique_name(std::set<std::string>& used, const std::string& base, const std::string& fallback) {
    const std::string stem = base.empty() ? fallback : base;
    std::string name = stem;
    for (int k = 1; used.count(name); ++k) name = fmt::format("{}.{}", stem, k);
    used.insert(name);
    return name;
}

SceneCamera camera_looking(const Vec3f& position, const Vec3f& forward, const Vec3f& up, float yfov_deg, float aspect) {
    SceneCamera c;
    c.position = position;
    c.look_at = position + forward;
    c.up = up;
    c.fov_deg = std::clamp(yfov_deg, kMinFovDeg, kMaxFovDeg);
    c.width = kCameraWidth;
    c.height = aspect > 0 ? std::clamp(static_cast<int>(std::lround(kCameraWidth / aspect)), 1, kMaxImageSide) : kCameraDefaultHeight;
    return c;
}

const char* uv_source_name(UvSource s) {
    switch (s) {
    case UvSource::Texcoord1: return "TEXCOORD_1";
    case UvSource::Texcoord0: return "TEXCOORD_0";
    case UvSource::Generated: return "generated";
    case UvSource::None: break;
    }
    return "none";
}

// --- glTF reader -----------------------------------------------------------------------------

namespace {

// Extensions whose being required we honour: lights and emissive strength are read, quantized
// attributes are decoded, and a texture transform leaves a texture's mean (all we use) as it is.
constexpr const char* kSupportedRequired[] = {"KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_mesh_quantization",
                                              "KHR_texture_transform"};

std::string quoted_name(const std::string& kind, const std::string& name, int index) {
    return name.empty() ? fmt::format("{} {}", kind, index) : fmt::format("{} '{}' ({})", kind, name, index);
}

struct GltfReader {
    const tinygltf::Model& model;
    std::string file;
    ImportedScene& out;
    std::set<std::string> object_names, light_names, camera_names;
    std::map<std::pair<int, bool>, Vec3f> texture_means;  // (texture, sRGB) -> mean linear RGB
    std::map<int, MetallicRoughness> materials;           // read once (and warned about once) each
};

std::string percent_decoded(const std::string& uri) {
    std::string out;
    for (std::size_t i = 0; i < uri.size(); ++i) {
        if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
            out += static_cast<char>(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
            i += 2;
        } else {
            out += uri[i];
        }
    }
    return out;
}

// The JSON part of a .gltf, or the JSON chunk of a .glb (glTF 2.0 4.4); null when unreadable
// (tinygltf then reports why).
nlohmann::json gltf_json(const fs::path& path, bool binary) {
    std::ifstream in(path, std::ios::binary);
    if (!binary) return nlohmann::json::parse(in, nullptr, false);
    char header[20] = {};
    std::uint32_t length = 0;
    if (!in.read(header, 20) || std::memcmp(header + 16, "JSON", 4) != 0) return nullptr;
    std::memcpy(&length, header + 12, 4);
    std::error_code ec;
    const std::uint64_t file_bytes = fs::file_size(path, ec);
    if (ec || std::uint64_t(length) + 20 > file_bytes) return nullptr;  // a chunk longer than the file
    std::string text(length, '\0');
    if (!in.read(text.data(), std::streamsize(length))) return nullptr;
    return nlohmann::json::parse(text, nullptr, false);
}

const nlohmann::json& array_member(const nlohmann::json& j, const char* key) {
    static const nlohmann::json kEmpty = nlohmann::json::array();
    return j.is_object() && j.contains(key) && j[key].is_array() ? j[key] : kEmpty;
}
long int_member(const nlohmann::json& j, const char* key) {
    return j.is_object() && j.contains(key) && j[key].is_number_integer() ? j[key].get<long>() : -1;
}
std::string string_member(const nlohmann::json& j, const char* key) {
    return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
}

// Throws naming the first external buffer whose file is missing, and the meshes and nodes that
// read it (tinygltf says only "File not found"). Called once tinygltf has failed.
void check_buffer_files(const fs::path& path, bool binary) {
    const nlohmann::json j = gltf_json(path, binary);
    const nlohmann::json& buffers = array_member(j, "buffers");
    for (std::size_t b = 0; b < buffers.size(); ++b) {
        if (!buffers[b].is_object() || !buffers[b].contains("uri") || !buffers[b]["uri"].is_string()) continue;
        const std::string uri = buffers[b]["uri"].get<std::string>();
        std::error_code ec;
        if (uri.rfind("data:", 0) == 0 || fs::is_regular_file(path.parent_path() / percent_decoded(uri), ec)) continue;
        // Which meshes read it: their accessors' views' buffer.
        const nlohmann::json &views = array_member(j, "bufferViews"), &accessors = array_member(j, "accessors");
        auto reads_buffer = [&](const nlohmann::json& a) {
            if (!a.is_number_integer() || a.get<long>() < 0 || std::size_t(a.get<long>()) >= accessors.size()) return false;
            const long v = int_member(accessors[std::size_t(a.get<long>())], "bufferView");
            return v >= 0 && std::size_t(v) < views.size() && int_member(views[std::size_t(v)], "buffer") == long(b);
        };
        const nlohmann::json &meshes = array_member(j, "meshes"), &nodes = array_member(j, "nodes");
        std::string users;
        for (std::size_t m = 0; m < meshes.size(); ++m) {
            bool reads = false;
            for (const auto& prim : array_member(meshes[m], "primitives")) {
                if (prim.is_object() && prim.contains("attributes") && prim["attributes"].is_object())
                    for (const auto& a : prim["attributes"]) reads |= reads_buffer(a);
                if (prim.is_object() && prim.contains("indices")) reads |= reads_buffer(prim["indices"]);
            }
            if (!reads) continue;
            std::string at;
            for (std::size_t n = 0; n < nodes.size(); ++n)
                if (int_member(nodes[n], "mesh") == long(m))
                    at += (at.empty() ? " of " : ", ") + quoted_name("node", string_member(nodes[n], "name"), int(n));
            users += (users.empty() ? "" : "; ") + quoted_name("mesh", string_member(meshes[m], "name"), int(m)) + at;
        }
        throw Error(fmt::format("{}: /buffers/{}", path.string(), b),
                    fmt::format("an existing buffer file '{}'{}", uri, users.empty() ? "" : " (read by " + users + ")"), "no such file");
    }
}

tinygltf::Model load_gltf_model(const fs::path& path, std::vector<std::string>& warnings) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw Error(path.string(), "an existing glTF file", "no such file");
    char magic[4] = {};
    std::ifstream(path, std::ios::binary).read(magic, 4);
    const bool binary = std::memcmp(magic, "glTF", 4) == 0;
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    const bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, path.string())
                           : loader.LoadASCIIFromFile(&model, &err, &warn, path.string());
    auto trim = [](std::string s) {
        while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
        return s;
    };
    if (!ok) {
        check_buffer_files(path, binary);  // a better message for the commonest failure
        throw Error(path.string(), "a readable glTF 2.0 file", err.empty() ? "a parse failure" : trim(err));
    }
    if (!warn.empty()) warnings.push_back(fmt::format("{}: {}", path.string(), trim(warn)));
    for (const auto& e : model.extensionsRequired)
        if (std::find_if(std::begin(kSupportedRequired), std::end(kSupportedRequired), [&](const char* s) { return e == s; }) ==
            std::end(kSupportedRequired))
            throw Error(path.string() + ": /extensionsRequired",
                        "only required extensions this importer supports (KHR_lights_punctual, "
                        "KHR_materials_emissive_strength, KHR_mesh_quantization, KHR_texture_transform)",
                        fmt::format("'{}'", e));
    return model;
}

// One accessor's bytes: element e starts at data + e * stride.
struct ByteView {
    const unsigned char* data = nullptr;
    std::size_t stride = 0;
};

ByteView locate(const tinygltf::Model& model, int view_index, std::size_t byte_offset, std::size_t count, std::size_t element_bytes,
                const std::string& where) {
    if (view_index < 0 || static_cast<std::size_t>(view_index) >= model.bufferViews.size())
        throw Error(where, fmt::format("a bufferView index below {}", model.bufferViews.size()), std::to_string(view_index));
    const auto& view = model.bufferViews[static_cast<std::size_t>(view_index)];
    const std::string at = fmt::format("{}, bufferView {}", where, view_index);
    if (view.buffer < 0 || static_cast<std::size_t>(view.buffer) >= model.buffers.size())
        throw Error(at, fmt::format("a buffer index below {}", model.buffers.size()), std::to_string(view.buffer));
    const auto& buffer = model.buffers[static_cast<std::size_t>(view.buffer)];
    if (view.byteOffset > buffer.data.size() || view.byteLength > buffer.data.size() - view.byteOffset)
        throw Error(at, fmt::format("a view inside buffer {} ({} bytes)", view.buffer, buffer.data.size()),
                    fmt::format("bytes {} .. {}", view.byteOffset, view.byteOffset + view.byteLength));
    const std::size_t stride = view.byteStride ? view.byteStride : element_bytes;
    if (count > 0 && (count > view.byteLength || byte_offset > view.byteLength ||
                      (count - 1) * stride + element_bytes > view.byteLength - byte_offset))
        throw Error(at, fmt::format("{} elements of {} bytes inside its {} bytes", count, element_bytes, view.byteLength),
                    fmt::format("an accessor at offset {} running past its end", byte_offset));
    return {buffer.data.data() + view.byteOffset + byte_offset, stride};
}

double component_value(const unsigned char* p, int type, bool normalized) {
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float f;
        std::memcpy(&f, p, 4);
        return f;
    }
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
        auto v = static_cast<std::int8_t>(*p);
        return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? *p / 255.0 : *p;
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
        std::int16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        std::uint16_t v;
        std::memcpy(&v, p, 2);
        return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        std::uint32_t v;
        std::memcpy(&v, p, 4);
        return normalized ? v / 4294967295.0 : v;
    }
    default: return 0;
    }
}

int component_bytes(int type) {
    switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
    }
}

// Accessor `index` as `components` values per element (dense data, then sparse substitution).
std::vector<double> read_accessor(const tinygltf::Model& model, int index, int components, const std::string& where) {
    if (index < 0 || static_cast<std::size_t>(index) >= model.accessors.size())
        throw Error(where, fmt::format("an accessor index below {}", model.accessors.size()), std::to_string(index));
    const auto& acc = model.accessors[static_cast<std::size_t>(index)];
    const std::string at = fmt::format("{}, accessor {}", where, index);
    const int ncomp = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(acc.type));
    if (ncomp != components) throw Error(at, fmt::format("{} components per element", components), std::to_string(ncomp));
    const int csize = component_bytes(acc.componentType);
    if (csize == 0) throw Error(at, "a glTF component type", std::to_string(acc.componentType));
    const std::size_t element_bytes = static_cast<std::size_t>(csize * ncomp);
    std::vector<double> out(acc.count * static_cast<std::size_t>(components), 0.0);
    if (acc.bufferView >= 0) {
        const ByteView v = locate(model, acc.bufferView, acc.byteOffset, acc.count, element_bytes, at);
        for (std::size_t e = 0; e < acc.count; ++e)
            for (int c = 0; c < components; ++c)
                out[e * static_cast<std::size_t>(components) + static_cast<std::size_t>(c)] = component_value(
                    v.data + e * v.stride + static_cast<std::size_t>(c * csize), acc.componentType, acc.normalized);
    }
    if (acc.sparse.isSparse) {
        const auto& sp = acc.sparse;
        const std::size_t n = static_cast<std::size_t>(std::max(0, sp.count));
        const int isize = component_bytes(sp.indices.componentType);
        if (isize == 0) throw Error(at + ", sparse indices", "an unsigned integer type", std::to_string(sp.indices.componentType));
        const ByteView iv = locate(model, sp.indices.bufferView, static_cast<std::size_t>(sp.indices.byteOffset), n,
                                   static_cast<std::size_t>(isize), at + ", sparse indices");
        const ByteView vv = locate(model, sp.values.bufferView, static_cast<std::size_t>(sp.values.byteOffset), n, element_bytes,
                                   at + ", sparse values");
        for (std::size_t k = 0; k < n; ++k) {
            const double target = component_value(iv.data + k * static_cast<std::size_t>(isize), sp.indices.componentType, false);
            if (!(target >= 0 && target < static_cast<double>(acc.count)))
                throw Error(at + ", sparse indices", fmt::format("indices below {}", acc.count), fmt::format("{}", target));
            const std::size_t e = static_cast<std::size_t>(target);
            for (int c = 0; c < components; ++c)
                out[e * static_cast<std::size_t>(components) + static_cast<std::size_t>(c)] = component_value(
                    vv.data + k * element_bytes + static_cast<std::size_t>(c * csize), acc.componentType, acc.normalized);
        }
    }
    return out;
}

std::vector<Vec3f> read_vec3(const tinygltf::Model& model, int index, const std::string& where) {
    const std::vector<double> v = read_accessor(model, index, 3, where);
    std::vector<Vec3f> out(v.size() / 3);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = Vec3f(float(v[3 * i]), float(v[3 * i + 1]), float(v[3 * i + 2]));
    return out;
}

std::vector<Vec2f> read_vec2(const tinygltf::Model& model, int index, const std::string& where) {
    const std::vector<double> v = read_accessor(model, index, 2, where);
    std::vector<Vec2f> out(v.size() / 2);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = Vec2f(float(v[2 * i]), float(v[2 * i + 1]));
    return out;
}

// The triangles of a primitive (glTF 3.7.2.1): lists as they are, strips and fans converted.
std::vector<std::array<std::uint32_t, 3>> triangles_of(int mode, const std::vector<std::uint32_t>& idx, const std::string& where) {
    std::vector<std::array<std::uint32_t, 3>> tris;
    if (mode == TINYGLTF_MODE_TRIANGLES || mode == -1) {
        if (idx.size() % 3 != 0) throw Error(where, "a multiple of 3 indices for a triangle list", std::to_string(idx.size()));
        tris.reserve(idx.size() / 3);
        for (std::size_t i = 0; i + 2 < idx.size(); i += 3) tris.push_back({idx[i], idx[i + 1], idx[i + 2]});
    } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        for (std::size_t i = 0; i + 2 < idx.size(); ++i) {
            const std::size_t odd = i % 2;
            std::array<std::uint32_t, 3> t{idx[i], idx[i + 1 + odd], idx[i + 2 - odd]};
            if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) tris.push_back(t);
        }
    } else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
        for (std::size_t i = 1; i + 1 < idx.size(); ++i) tris.push_back({idx[i], idx[i + 1], idx[0]});
    } else {
        static const char* kModes[] = {"points", "lines", "line loop", "line strip"};
        const std::string what = mode >= 0 && mode < 4 ? fmt::format("mode {} ({})", mode, kModes[mode]) : fmt::format("mode {}", mode);
        throw Error(where, "triangle primitives (mode 4 triangles, 5 strip or 6 fan)", what);
    }
    return tris;
}

std::string node_label(const tinygltf::Model& model, int n) {
    return quoted_name("node", model.nodes[static_cast<std::size_t>(n)].name, n);
}

// The glTF node graph must be a forest (3.5.1): child indices in range, at most one parent per
// node, no cycle. Checked over every node, without recursion, before any traversal. Returns
// each node's parent (-1: none).
std::vector<int> check_hierarchy(const tinygltf::Model& model, const std::string& file) {
    const std::size_t n = model.nodes.size();
    std::vector<int> parent(n, -1);
    for (std::size_t i = 0; i < n; ++i)
        for (int c : model.nodes[i].children) {
            const std::string at = fmt::format("{}: {}", file, node_label(model, static_cast<int>(i)));
            if (c < 0 || static_cast<std::size_t>(c) >= n)
                throw Error(at, fmt::format("child node indices below {}", n), std::to_string(c));
            int& p = parent[static_cast<std::size_t>(c)];
            if (p >= 0)
                throw Error(at, "a node hierarchy of disjoint trees (at most one parent per node)",
                            fmt::format("{} a child of {} too", node_label(model, c), node_label(model, p)));
            p = static_cast<int>(i);
        }
    // With one parent each, a cycle is a chain of parents that comes back to one of its nodes.
    std::vector<std::uint8_t> state(n, 0);  // 0 unseen, 1 on the current chain, 2 reaches a root
    std::vector<std::size_t> chain;
    for (std::size_t start = 0; start < n; ++start) {
        chain.clear();
        for (std::size_t i = start; state[i] != 2;) {
            if (state[i] == 1) {
                std::string path = node_label(model, static_cast<int>(i));
                std::size_t k = i;
                do {
                    k = static_cast<std::size_t>(parent[k]);
                    path = node_label(model, static_cast<int>(k)) + " -> " + path;
                } while (k != i);
                throw Error(fmt::format("{}: {}", file, node_label(model, static_cast<int>(i))), "an acyclic node hierarchy",
                            "a cycle of children " + path);
            }
            state[i] = 1;
            chain.push_back(i);
            if (parent[i] < 0) break;
            i = static_cast<std::size_t>(parent[i]);
        }
        for (std::size_t k : chain) state[k] = 2;
    }
    return parent;
}

// The scene's root nodes: the default scene's (else scene 0's), or every parentless node.
std::vector<int> root_nodes(const tinygltf::Model& model, const std::vector<int>& parent, const std::string& file) {
    if (!model.scenes.empty()) {
        const int s = model.defaultScene >= 0 ? model.defaultScene : 0;
        if (static_cast<std::size_t>(s) >= model.scenes.size())
            throw Error(file + ": /scene", fmt::format("a scene index below {}", model.scenes.size()), std::to_string(s));
        for (int r : model.scenes[static_cast<std::size_t>(s)].nodes) {
            if (r < 0 || static_cast<std::size_t>(r) >= model.nodes.size())
                throw Error(fmt::format("{}: scene {}", file, s), fmt::format("node indices below {}", model.nodes.size()),
                            std::to_string(r));
            if (parent[static_cast<std::size_t>(r)] >= 0)
                throw Error(
                    fmt::format("{}: scene {}", file, s), "root nodes without a parent",
                    fmt::format("{}, a child of {}", node_label(model, r), node_label(model, parent[static_cast<std::size_t>(r)])));
        }
        return model.scenes[static_cast<std::size_t>(s)].nodes;
    }
    std::vector<int> roots;
    for (std::size_t i = 0; i < model.nodes.size(); ++i)
        if (parent[i] < 0) roots.push_back(static_cast<int>(i));
    return roots;
}

// Mean linear RGB of a texture's image; `srgb`: decode the transfer function first (base colour,
// emissive), else the values are linear (metallic-roughness). Nothing (ones) when not loaded.
Vec3f texture_mean(GltfReader& r, int texture, bool srgb, const std::string& where) {
    const auto key = std::make_pair(texture, srgb);
    if (auto it = r.texture_means.find(key); it != r.texture_means.end()) return it->second;
    Vec3f mean = Vec3f::Ones();
    if (texture < 0 || static_cast<std::size_t>(texture) >= r.model.textures.size())
        throw Error(where, fmt::format("a texture index below {}", r.model.textures.size()), std::to_string(texture));
    const int source = r.model.textures[static_cast<std::size_t>(texture)].source;
    if (source >= 0 && static_cast<std::size_t>(source) >= r.model.images.size())
        throw Error(fmt::format("{}, texture {}", where, texture), fmt::format("an image index below {}", r.model.images.size()),
                    std::to_string(source));
    const tinygltf::Image* img = source >= 0 ? &r.model.images[static_cast<std::size_t>(source)] : nullptr;
    const bool usable = img && img->width > 0 && img->height > 0 && img->component >= 1 && img->component <= 4 &&
                        (img->bits == 8 || img->bits == 16) &&
                        img->image.size() >= static_cast<std::size_t>(img->width) * static_cast<std::size_t>(img->height) *
                                                 static_cast<std::size_t>(img->component) * static_cast<std::size_t>(img->bits / 8);
    if (!usable) {
        r.out.warnings.push_back(fmt::format("{}: texture {} has no decoded image: its factor is used alone", where, texture));
    } else {
        std::array<float, 256> lut8{};
        for (int i = 0; i < 256; ++i) lut8[static_cast<std::size_t>(i)] = srgb ? srgb_to_linear(i / 255.0f) : i / 255.0f;
        const std::size_t texels = static_cast<std::size_t>(img->width) * static_cast<std::size_t>(img->height);
        const std::size_t comp = static_cast<std::size_t>(img->component);
        double sum[3] = {0, 0, 0};
        for (std::size_t t = 0; t < texels; ++t)
            for (std::size_t c = 0; c < 3; ++c) {
                const std::size_t ch = comp >= 3 ? c : 0;  // grey (+ alpha) images: one channel
                float v;
                if (img->bits == 8) {
                    v = lut8[img->image[t * comp + ch]];
                } else {
                    std::uint16_t s;
                    std::memcpy(&s, &img->image[(t * comp + ch) * 2], 2);
                    v = srgb ? srgb_to_linear(s / 65535.0f) : s / 65535.0f;
                }
                sum[c] += v;
            }
        mean = Vec3f(float(sum[0] / double(texels)), float(sum[1] / double(texels)), float(sum[2] / double(texels)));
    }
    r.texture_means[key] = mean;
    return mean;
}

Vec3f factor3(const std::vector<double>& f, const Vec3f& fallback) {
    return f.size() >= 3 ? Vec3f(float(f[0]), float(f[1]), float(f[2])) : fallback;
}

MetallicRoughness gltf_material(GltfReader& r, int index, const std::string& where) {
    MetallicRoughness p;  // glTF's default material: base 1, metallic 1, roughness 1, no emission
    if (index < 0) return p;
    if (static_cast<std::size_t>(index) >= r.model.materials.size())
        throw Error(where, fmt::format("a material index below {}", r.model.materials.size()), std::to_string(index));
    if (auto it = r.materials.find(index); it != r.materials.end()) return it->second;
    const auto& m = r.model.materials[static_cast<std::size_t>(index)];
    const std::string at = fmt::format("{}, {}", where, quoted_name("material", m.name, index));
    const auto& pbr = m.pbrMetallicRoughness;
    p.base_colour = factor3(pbr.baseColorFactor, Vec3f::Ones());
    if (pbr.baseColorTexture.index >= 0)
        p.base_colour = p.base_colour.cwiseProduct(texture_mean(r, pbr.baseColorTexture.index, true, at));
    p.metallic = float(pbr.metallicFactor);
    p.perceptual_roughness = float(pbr.roughnessFactor);
    if (pbr.metallicRoughnessTexture.index >= 0) {
        const Vec3f mr = texture_mean(r, pbr.metallicRoughnessTexture.index, false, at);
        p.perceptual_roughness *= mr.y();  // green: roughness
        p.metallic *= mr.z();              // blue: metalness
    }
    p.emission = factor3(m.emissiveFactor, Vec3f::Zero());
    if (m.emissiveTexture.index >= 0) p.emission = p.emission.cwiseProduct(texture_mean(r, m.emissiveTexture.index, true, at));
    if (auto it = m.extensions.find("KHR_materials_emissive_strength"); it != m.extensions.end()) {
        const auto& s = it->second.Get("emissiveStrength");
        if (s.IsNumber()) p.emission *= float(s.GetNumberAsDouble());
    }
    if (m.alphaMode == "BLEND" || m.alphaMode == "MASK")
        r.out.warnings.push_back(fmt::format("{}: alphaMode {} ignored (treated as opaque)", at, m.alphaMode));
    r.materials[index] = p;
    return p;
}

// One (node, primitive) instance as an object, in world space.
void read_primitive(GltfReader& r, int node_index, int mesh_index, int prim_index, const Transform& world) {
    const auto& node = r.model.nodes[static_cast<std::size_t>(node_index)];
    const auto& gmesh = r.model.meshes[static_cast<std::size_t>(mesh_index)];
    const auto& prim = gmesh.primitives[static_cast<std::size_t>(prim_index)];
    ImportedObject o;
    o.origin = fmt::format("{}, {}, primitive {}", node_label(r.model, node_index), quoted_name("mesh", gmesh.name, mesh_index),
                           prim_index);
    const std::string where = fmt::format("{}: {}", r.file, o.origin);
    auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end()) throw Error(where, "a POSITION attribute", "none");
    const std::vector<Vec3f> positions = read_vec3(r.model, pos_it->second, where + ", POSITION");
    for (std::size_t v = 0; v < positions.size(); ++v)
        if (!positions[v].allFinite())
            throw Error(where + ", POSITION", "finite vertex positions",
                        fmt::format("({}, {}, {}) at vertex {}", positions[v].x(), positions[v].y(), positions[v].z(), v));
    auto attribute = [&](const char* name, auto reader) {
        auto it = prim.attributes.find(name);
        if (it == prim.attributes.end()) return decltype(reader(0, std::string())){};
        auto values = reader(it->second, where + ", " + name);
        if (values.size() != positions.size())
            throw Error(where + ", " + name, fmt::format("{} elements (as POSITION)", positions.size()), std::to_string(values.size()));
        return values;
    };
    auto vec3 = [&](int i, const std::string& w) { return read_vec3(r.model, i, w); };
    auto vec2 = [&](int i, const std::string& w) { return read_vec2(r.model, i, w); };
    std::vector<Vec3f> normals = attribute("NORMAL", vec3);
    o.uv0 = attribute("TEXCOORD_0", vec2);
    o.uv1 = attribute("TEXCOORD_1", vec2);
    std::vector<std::uint32_t> idx;
    if (prim.indices >= 0) {
        const std::vector<double> raw = read_accessor(r.model, prim.indices, 1, where + ", indices");
        // glTF 2.0, 3.7.2.1: index accessors are UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT.
        const int type = r.model.accessors[static_cast<std::size_t>(prim.indices)].componentType;
        if (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            throw Error(fmt::format("{}, indices, accessor {}", where, prim.indices),
                        "an unsigned integer component type (5121, 5123 or 5125)", std::to_string(type));
        idx.reserve(raw.size());
        for (std::size_t i = 0; i < raw.size(); ++i) {
            if (!(raw[i] >= 0 && raw[i] < static_cast<double>(positions.size()) && raw[i] == std::floor(raw[i])))
                throw Error(where + ", indices", fmt::format("whole vertex indices below {}", positions.size()),
                            fmt::format("{} at index {}", raw[i], i));
            idx.push_back(static_cast<std::uint32_t>(raw[i]));
        }
    } else {
        for (std::size_t i = 0; i < positions.size(); ++i) idx.push_back(static_cast<std::uint32_t>(i));
    }
    o.mesh.triangles = triangles_of(prim.mode, idx, where);
    if (o.mesh.triangles.empty()) {
        r.out.warnings.push_back(where + ": no triangles, skipped");
        return;
    }
    o.mesh.positions = positions;
    bool good_normals = !normals.empty();
    for (auto& n : normals) good_normals &= n.allFinite() && n.norm() > 0;
    if (good_normals) {
        for (auto& n : normals) n.normalize();
        o.mesh.normals = std::move(normals);
    }
    if (!(std::abs(world.linear.determinant()) > 1e-30f)) {
        r.out.warnings.push_back(where + ": a singular (zero-scale) world transform, skipped");
        return;
    }
    transform_mesh(o.mesh, world);
    if (!o.mesh.has_normals()) compute_vertex_normals(o.mesh);
    const MetallicRoughness mr = gltf_material(r, prim.material, where);
    o.material = material_from_metallic_roughness(mr);
    o.slf = !is_pure_emitter(mr);
    const std::string base = !node.name.empty() ? node.name : gmesh.name;
    const std::string stem = gmesh.primitives.size() > 1
                                 ? fmt::format("{}:{}", base.empty() ? fmt::format("node{}", node_index) : base, prim_index)
                                 : base;
    o.name = unique_name(r.object_names, stem, fmt::format("node{}", node_index));
    r.out.objects.push_back(std::move(o));
}

Vec3f unit_or_zero(const Vec3f& v) {
    const float n = v.norm();
    return n > 0 && std::isfinite(n) ? Vec3f(v / n) : Vec3f::Zero();
}

void read_light(GltfReader& r, int node_index, const Transform& world) {
    const auto& node = r.model.nodes[static_cast<std::size_t>(node_index)];
    auto ext = node.extensions.find("KHR_lights_punctual");
    if (ext == node.extensions.end()) return;
    const std::string where = fmt::format("{}: {}, KHR_lights_punctual", r.file, node_label(r.model, node_index));
    const auto& li = ext->second.Get("light");
    if (!li.IsInt()) throw Error(where, "a light index", "none");
    const int index = li.GetNumberAsInt();
    if (index < 0 || static_cast<std::size_t>(index) >= r.model.lights.size())
        throw Error(where, fmt::format("a light index below {}", r.model.lights.size()), std::to_string(index));
    const auto& gl = r.model.lights[static_cast<std::size_t>(index)];
    ImportedLight l;
    const Vec3f power = factor3(gl.color, Vec3f::Ones()) * float(gl.intensity);
    l.position = world.translation;
    l.direction = unit_or_zero(world.linear * Vec3f(0, 0, -1));  // lights shine along their -z
    if (gl.type == "point") {
        l.type = ImportedLight::Type::Point;
        l.intensity = power;
    } else if (gl.type == "spot") {
        l.type = ImportedLight::Type::Spot;
        l.intensity = power;
        l.inner_cone_deg = degrees(float(gl.spot.innerConeAngle));
        l.outer_cone_deg = degrees(float(gl.spot.outerConeAngle));
    } else if (gl.type == "directional") {
        l.type = ImportedLight::Type::Directional;
        l.irradiance = power;
    } else {
        r.out.warnings.push_back(fmt::format("{}: light type '{}' skipped", where, gl.type));
        return;
    }
    if (l.type != ImportedLight::Type::Point && l.direction.isZero()) {
        r.out.warnings.push_back(where + ": a light with a degenerate direction, skipped");
        return;
    }
    if (gl.range > 0) r.out.warnings.push_back(fmt::format("{}: range {} ignored (inverse-square falloff)", where, gl.range));
    l.name = unique_name(r.light_names, !node.name.empty() ? node.name : gl.name, fmt::format("light{}", index));
    r.out.lights.push_back(l);
}

void read_camera(GltfReader& r, int node_index, const Transform& world) {
    const auto& node = r.model.nodes[static_cast<std::size_t>(node_index)];
    const std::string where = fmt::format("{}: {}", r.file, node_label(r.model, node_index));
    if (static_cast<std::size_t>(node.camera) >= r.model.cameras.size())
        throw Error(where, fmt::format("a camera index below {}", r.model.cameras.size()), std::to_string(node.camera));
    const auto& gc = r.model.cameras[static_cast<std::size_t>(node.camera)];
    if (gc.type != "perspective") {
        r.out.warnings.push_back(fmt::format("{}: {} camera '{}' skipped (only perspective cameras)", where, gc.type, gc.name));
        return;
    }
    const Vec3f forward = unit_or_zero(world.linear * Vec3f(0, 0, -1)), up = unit_or_zero(world.linear * Vec3f(0, 1, 0));
    if (forward.isZero() || !(forward.cross(up).norm() > 1e-3f)) {
        r.out.warnings.push_back(where + ": a camera with a degenerate orientation, skipped");
        return;
    }
    const float fov = degrees(float(gc.perspective.yfov));
    SceneCamera c = camera_looking(world.translation, forward, up, fov, float(gc.perspective.aspectRatio));
    if (c.fov_deg != fov) r.out.warnings.push_back(fmt::format("{}: yfov {} degrees clamped to {}", where, fov, c.fov_deg));
    c.name = unique_name(r.camera_names, !node.name.empty() ? node.name : gc.name, fmt::format("camera{}", node.camera));
    r.out.cameras.push_back(c);
}

void read_node(GltfReader& r, int n, const Transform& world) {
    const auto& node = r.model.nodes[static_cast<std::size_t>(n)];
    if (node.mesh >= 0) {
        if (static_cast<std::size_t>(node.mesh) >= r.model.meshes.size())
            throw Error(fmt::format("{}: {}", r.file, node_label(r.model, n)),
                        fmt::format("a mesh index below {}", r.model.meshes.size()), std::to_string(node.mesh));
        if (node.skin >= 0)
            r.out.warnings.push_back(fmt::format("{}: {}: skin ignored (the mesh as bound)", r.file, node_label(r.model, n)));
        const auto& prims = r.model.meshes[static_cast<std::size_t>(node.mesh)].primitives;
        for (std::size_t p = 0; p < prims.size(); ++p) read_primitive(r, n, node.mesh, static_cast<int>(p), world);
    }
    if (node.camera >= 0) read_camera(r, n, world);
    read_light(r, n, world);
}

}  // namespace

ImportedScene read_gltf(const fs::path& path) {
    ImportedScene out;
    out.source = path;
    out.format = "glTF";
    const tinygltf::Model model = load_gltf_model(path, out.warnings);
    GltfReader r{model, path.string(), out, {}, {}, {}, {}, {}};
    const std::vector<int> parents = check_hierarchy(model, r.file);
    Transform root;
    root.linear = z_up_from_y_up();  // glTF is +y up, metres (3.4)
    // Depth-first, children in order (an explicit stack: hierarchies can be deep).
    std::vector<std::pair<int, Transform>> stack;
    const std::vector<int> roots = root_nodes(model, parents, r.file);
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, root);
    while (!stack.empty()) {
        auto [n, parent] = stack.back();
        stack.pop_back();
        const tinygltf::Node& node = model.nodes[static_cast<std::size_t>(n)];
        const Transform world = parent * Transform::from_gltf_node(node.matrix, node.translation, node.rotation, node.scale);
        read_node(r, n, world);
        const auto& children = node.children;
        for (auto it = children.rbegin(); it != children.rend(); ++it) stack.emplace_back(*it, world);
    }
    return out;
}

ImportedScene read_scene_file(const fs::path& path) {
    const std::string ext = lower_extension(path);
    if (ext == ".gltf" || ext == ".glb") return read_gltf(path);
    return read_assimp(path);
}

// --- Lightmaps -------------------------------------------------------------------------------

namespace {

// The file's uvs carry an SLF when they pass atlas_is_usable() at the object's atlas size and at
// the resolution load_scene() validates them at (kOverlapCheckSize): overlaps finer than the
// object's texels would be refused there.
bool usable_at(const Mesh& mesh, int side) {
    return atlas_is_usable(mesh, side, side) &&
           (side == kOverlapCheckSize || atlas_is_usable(mesh, kOverlapCheckSize, kOverlapCheckSize));
}

void assign_lightmap(ImportedObject& o, const ImportOptions& options, const std::string& file) {
    const std::pair<const std::vector<Vec2f>*, UvSource> candidates[] = {{&o.uv1, UvSource::Texcoord1}, {&o.uv0, UvSource::Texcoord0}};
    if (!o.slf) {  // a pure emitter carries no SLF: the file's uvs as they are, or zeros
        o.mesh.uvs = !o.uv1.empty() ? o.uv1 : !o.uv0.empty() ? o.uv0 : std::vector<Vec2f>(o.mesh.positions.size(), Vec2f::Zero());
        o.uv_source = !o.uv1.empty() ? UvSource::Texcoord1 : !o.uv0.empty() ? UvSource::Texcoord0 : UvSource::None;
        o.atlas_size = kMinAtlas;
        return;
    }
    for (const auto& [uvs, source] : candidates) {
        if (uvs->empty()) continue;
        o.mesh.uvs = *uvs;
        const int side = atlas_side_for(o.mesh, options.texel_density, kMinAtlas, options.max_atlas_size);
        const bool trusted = !options.check_lightmap_uvs && source == UvSource::Texcoord1;
        if (trusted || usable_at(o.mesh, side)) {
            o.uv_source = source;
            o.atlas_size = side;
            return;
        }
    }
    o.mesh.uvs.clear();
    o.mesh.tangents.clear();
    AtlasOptions ao;
    ao.texel_density = options.texel_density;
    ao.max_size = options.max_atlas_size;
    ao.min_size = std::min(kMinAtlas, options.max_atlas_size);
    GeneratedAtlas g = generate_atlas(o.mesh, ao, fmt::format("{}: object '{}' ({})", file, o.name, o.origin));
    // The scene's atlases are square: pad W x H to S x S (uv scaled so texel centres stay put).
    const int side = std::max(g.width, g.height);
    const Vec2f scale(float(g.width) / float(side), float(g.height) / float(side));
    for (auto& uv : g.mesh.uvs) uv = uv.cwiseProduct(scale);
    o.mesh = std::move(g.mesh);
    o.uv_source = UvSource::Generated;
    o.atlas_size = side;
    o.charts = g.charts;
}

// Runs body(i) for every i in [0, n) in parallel; rethrows the first failure in index order.
void for_each_object(std::size_t n, const std::function<void(std::size_t)>& body) {
    std::vector<std::exception_ptr> errors(n);
    parallel_for(n, 1, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
            try {
                body(i);
            } catch (...) {
                errors[i] = std::current_exception();
            }
        }
    });
    for (auto& err : errors)
        if (err) std::rethrow_exception(err);
}

}  // namespace

void assign_lightmaps(ImportedScene& scene, const ImportOptions& options) {
    SLF_CHECK(options.texel_density > 0 && std::isfinite(options.texel_density), "texel density > 0");
    SLF_CHECK(options.max_atlas_size >= 4);
    const std::string file = scene.source.string();
    for_each_object(scene.objects.size(), [&](std::size_t i) { assign_lightmap(scene.objects[i], options, file); });
}

// --- Scene JSON and writing ------------------------------------------------------------------

namespace {

constexpr double kSnapToZero = 1e-6;  // |values| below this are written as 0 (float noise of rotations)

// Floats as the shortest decimal that reads back as the same float (0.8, not 0.800000011920929).
double tidy(float v) {
    if (!(std::abs(v) >= kSnapToZero)) return 0.0;
    return std::stod(fmt::format("{}", v));
}
json vec_json(const Vec3f& v) { return json::array({tidy(v.x()), tidy(v.y()), tidy(v.z())}); }

// JSON on one line with spaces after separators: {"a": [1, 2], "b": 3}.
std::string one_line(const json& j) {
    std::string out;
    if (j.is_object()) {
        for (auto it = j.begin(); it != j.end(); ++it)
            out += (out.empty() ? "{" : ", ") + json(it.key()).dump() + ": " + one_line(it.value());
        return out.empty() ? "{}" : out + "}";
    }
    if (j.is_array()) {
        for (const auto& e : j) out += (out.empty() ? "[" : ", ") + one_line(e);
        return out.empty() ? "[]" : out + "]";
    }
    return j.dump();
}

// Indented JSON whose small leaves stay on one line (vectors, materials): easy to edit by hand.
void write_pretty(std::string& out, const json& j, int depth) {
    constexpr std::size_t kOneLine = 100;
    const std::string flat = one_line(j);
    const bool leaf = std::all_of(j.begin(), j.end(), [](const json& e) { return e.is_primitive() || one_line(e).size() < 40; });
    if (j.is_primitive() || j.empty() || (leaf && flat.size() + 2 * std::size_t(depth) < kOneLine)) {
        out += flat;
        return;
    }
    const std::string pad(2 * std::size_t(depth + 1), ' ');
    bool first = true;
    out += j.is_object() ? "{\n" : "[\n";
    for (auto it = j.begin(); it != j.end(); ++it) {
        out += (first ? "" : ",\n") + pad;
        first = false;
        if (j.is_object()) out += json(it.key()).dump() + ": ";
        write_pretty(out, it.value(), depth + 1);
    }
    out += "\n" + std::string(2 * std::size_t(depth), ' ') + (j.is_object() ? "}" : "]");
}

json material_json(const SurfaceMaterial& m) {
    return {{"diffuse", vec_json(m.diffuse)},
            {"specular", tidy(m.specular)},
            {"roughness", tidy(m.roughness)},
            {"mirror", tidy(m.mirror)},
            {"emission", vec_json(m.emission)}};
}

json light_json(const ImportedLight& l) {
    switch (l.type) {
    case ImportedLight::Type::Point:
        return {{"type", "point"}, {"name", l.name}, {"position", vec_json(l.position)}, {"intensity", vec_json(l.intensity)}};
    case ImportedLight::Type::Spot:
        return {{"type", "spot"},
                {"name", l.name},
                {"position", vec_json(l.position)},
                {"direction", vec_json(l.direction)},
                {"intensity", vec_json(l.intensity)},
                {"inner_cone_deg", tidy(l.inner_cone_deg)},
                {"outer_cone_deg", tidy(l.outer_cone_deg)}};
    case ImportedLight::Type::Directional: break;
    }
    return {{"type", "directional"}, {"name", l.name}, {"direction", vec_json(l.direction)}, {"irradiance", vec_json(l.irradiance)}};
}

json camera_json(const SceneCamera& c) {
    return {{"name", c.name},       {"position", vec_json(c.position)}, {"look_at", vec_json(c.look_at)},
            {"up", vec_json(c.up)}, {"fov_deg", tidy(c.fov_deg)},       {"width", c.width},
            {"height", c.height}};
}

// A portable file name for an object (portable_file_name), not hidden, unique ignoring case.
std::string mesh_file_name(const std::string& name, std::set<std::string>& used_lower) {
    std::string stem = portable_file_name(name);
    if (stem.size() > kMaxFileStem) stem.resize(kMaxFileStem);
    if (stem.empty() || stem[0] == '.') stem = "_" + stem;
    std::string file = stem;
    auto lower = [](std::string s) {
        std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        return s;
    };
    for (int k = 1; used_lower.count(lower(file)); ++k) file = fmt::format("{}-{}", stem, k);
    used_lower.insert(lower(file));
    return file + ".obj";
}

// A folder beside the output, removed unless commit() moved its contents into place.
class StagingFolder {
public:
    explicit StagingFolder(fs::path path) : m_path(std::move(path)) {
        std::error_code ec;
        fs::remove_all(m_path, ec);
        fs::create_directories(m_path, ec);
        if (ec) throw Error(m_path.string(), "a writable folder for the import", ec.message());
    }
    ~StagingFolder() {
        std::error_code ec;
        fs::remove_all(m_path, ec);
    }
    StagingFolder(const StagingFolder&) = delete;
    StagingFolder& operator=(const StagingFolder&) = delete;
    const fs::path& path() const { return m_path; }

private:
    fs::path m_path;
};

void rename_or_throw(const fs::path& from, const fs::path& to) {
    std::error_code ec;
    fs::rename(from, to, ec);
    if (ec) throw Error(to.string(), "a writable location", ec.message());
}

}  // namespace

std::string imported_scene_json(const ImportedScene& scene, const std::vector<std::string>& mesh_files) {
    SLF_CHECK(mesh_files.size() == scene.objects.size());
    json objects = json::array(), lights = json::array(), cameras = json::array();
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
        const ImportedObject& o = scene.objects[i];
        json j = {{"name", o.name}, {"mesh", mesh_files[i]}, {"atlas_size", o.atlas_size}, {"material", material_json(o.material)}};
        if (!o.slf) j["slf"] = false;
        objects.push_back(std::move(j));
    }
    for (const auto& l : scene.lights) lights.push_back(light_json(l));
    for (const auto& c : scene.cameras) cameras.push_back(camera_json(c));
    const json root = {{"version", 1}, {"objects", objects}, {"lights", lights}, {"cameras", cameras}};
    std::string text;
    write_pretty(text, root, 0);
    return text + "\n";
}

ImportReport write_imported_scene(const ImportedScene& scene, const fs::path& json_path) {
    if (std::none_of(scene.objects.begin(), scene.objects.end(), [](const ImportedObject& o) { return o.slf; }))
        throw Error(scene.source.string(), "at least one mesh that is not a pure emitter (to carry an SLF)",
                    scene.objects.empty() ? "no triangle meshes" : "only emitters");
    const fs::path folder = json_path.parent_path().empty() ? fs::path(".") : json_path.parent_path();
    const std::string meshes_name = json_path.stem().string() + ".meshes";
    std::error_code ec;
    fs::create_directories(folder, ec);
    StagingFolder staging(folder / fmt::format(".{}.import.tmp{}", json_path.filename().string(), ::getpid()));
    fs::create_directories(staging.path() / meshes_name, ec);
    if (ec) throw Error((staging.path() / meshes_name).string(), "a writable folder", ec.message());

    ImportReport report;
    report.scene = json_path;
    report.meshes = folder / meshes_name;
    report.format = scene.format;
    report.lights = scene.lights.size();
    report.cameras = scene.cameras.size();
    report.warnings = scene.warnings;
    std::set<std::string> used;
    std::vector<std::string> files, relative;
    for (const auto& o : scene.objects) {
        files.push_back(mesh_file_name(o.name, used));
        relative.push_back(meshes_name + "/" + files.back());
        report.objects.push_back({o.name, relative.back(), o.mesh.vertex_count(), o.mesh.triangles.size(), uv_source_name(o.uv_source),
                                  o.atlas_size, o.slf, o.material.is_emissive()});
    }
    for_each_object(scene.objects.size(),
                    [&](std::size_t i) { write_obj(staging.path() / meshes_name / files[i], triangle_mesh_of(scene.objects[i].mesh)); });
    write_file_atomic(staging.path() / json_path.filename(), imported_scene_json(scene, relative));

    // Into place: the mesh folder (an older one moved into the staging folder, removed with it),
    // then the scene file, which only now refers to them.
    const fs::path final_meshes = folder / meshes_name;
    if (fs::exists(final_meshes, ec)) rename_or_throw(final_meshes, staging.path() / "previous.meshes");
    rename_or_throw(staging.path() / meshes_name, final_meshes);
    rename_or_throw(staging.path() / json_path.filename(), json_path);
    return report;
}

ImportReport import_scene(const fs::path& input, const fs::path& json_path, const ImportOptions& options) {
    auto t0 = std::chrono::steady_clock::now();
    ImportedScene scene = read_scene_file(input);
    const double t_read = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    assign_lightmaps(scene, options);
    const double t_lightmaps = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    ImportReport report = write_imported_scene(scene, json_path);
    report.seconds_read = t_read;
    report.seconds_lightmaps = t_lightmaps;
    report.seconds_write = seconds_since(t0);
    return report;
}

}  // namespace slf
