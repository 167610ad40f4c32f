// glTF 2.0 geometry for the mesh loader and the scene importer (slf/scene/gltf_reader.h).
#include "slf/scene/gltf_reader.h"

#include "slf/core/error.h"

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>

namespace slf {

namespace fs = std::filesystem;

Eigen::Matrix3f z_up_from_y_up() {
    Eigen::Matrix3f m;
    m << 1, 0, 0,  //
        0, 0, -1,  //
        0, 1, 0;
    return m;
}

std::string gltf_quoted_name(const std::string& kind, const std::string& name, int index) {
    return name.empty() ? fmt::format("{} {}", kind, index) : fmt::format("{} '{}' ({})", kind, name, index);
}

namespace {

std::string node_label(const tinygltf::Model& model, int n) {
    return gltf_quoted_name("node", model.nodes[static_cast<std::size_t>(n)].name, n);
}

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
                    at += (at.empty() ? " of " : ", ") + gltf_quoted_name("node", string_member(nodes[n], "name"), int(n));
            users += (users.empty() ? "" : "; ") + gltf_quoted_name("mesh", string_member(meshes[m], "name"), int(m)) + at;
        }
        throw Error(fmt::format("{}: /buffers/{}", path.string(), b),
                    fmt::format("an existing buffer file '{}'{}", uri, users.empty() ? "" : " (read by " + users + ")"), "no such file");
    }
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

std::vector<Vec4f> read_vec4(const tinygltf::Model& model, int index, const std::string& where) {
    const std::vector<double> v = read_accessor(model, index, 4, where);
    std::vector<Vec4f> out(v.size() / 4);
    for (std::size_t i = 0; i < out.size(); ++i)
        out[i] = Vec4f(float(v[4 * i]), float(v[4 * i + 1]), float(v[4 * i + 2]), float(v[4 * i + 3]));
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

// A node's local transform: its column-major `matrix` when it has 16 values, else T * R * S from
// `translation`, `rotation` (quaternion x, y, z, w) and `scale` (each may be absent: identity).
Transform node_transform(const tinygltf::Node& node) {
    Transform t;
    const std::vector<double>& matrix = node.matrix;
    if (matrix.size() == 16) {  // column-major
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) t.linear(r, c) = static_cast<float>(matrix[static_cast<size_t>(c * 4 + r)]);
        t.translation = Vec3f(float(matrix[12]), float(matrix[13]), float(matrix[14]));
        return t;
    }
    const std::vector<double>&translation = node.translation, &rotation = node.rotation, &scale = node.scale;
    Eigen::Matrix3f s = Eigen::Matrix3f::Identity();
    if (scale.size() == 3) s.diagonal() = Vec3f(float(scale[0]), float(scale[1]), float(scale[2]));
    Eigen::Quaternionf q = Eigen::Quaternionf::Identity();
    if (rotation.size() == 4) q = Eigen::Quaternionf(float(rotation[3]), float(rotation[0]), float(rotation[1]), float(rotation[2]));
    t.linear = q.normalized().toRotationMatrix() * s;  // T * R * S
    if (translation.size() == 3) t.translation = Vec3f(float(translation[0]), float(translation[1]), float(translation[2]));
    return t;
}

std::string trimmed(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
    return s;
}

}  // namespace

bool is_gltf1_file(const fs::path& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return false;
    char header[8] = {};
    std::ifstream(path, std::ios::binary).read(header, 8);
    if (std::memcmp(header, "glTF", 4) == 0) {
        std::uint32_t version = 0;
        std::memcpy(&version, header + 4, 4);
        return version == 1;  // KHR_binary_glTF; glTF 2.0's GLB is version 2
    }
    // A SAX pass that stops at the answer: files write "asset" first, so a large .gltf with
    // embedded buffers is not parsed twice.
    struct Scan : nlohmann::json_sax<nlohmann::json> {
        int depth = 0;
        std::string last_key;     // the last key at depth 1 or 2
        bool in_asset = false;    // inside the top-level "asset"
        bool collection = false;  // the last depth-1 key names a collection
        int verdict = -1;         // -1: unknown; 0: not 1.0; 1: 1.0
        bool null() override { return true; }
        bool boolean(bool) override { return true; }
        bool number_integer(number_integer_t) override { return true; }
        bool number_unsigned(number_unsigned_t) override { return true; }
        bool number_float(number_float_t, const string_t&) override { return true; }
        bool binary(binary_t&) override { return true; }
        bool string(string_t& v) override {
            if (in_asset && depth == 2 && last_key == "version") {
                verdict = v.rfind("1", 0) == 0 ? 1 : 0;
                return false;
            }
            return true;
        }
        bool start_object(std::size_t) override {
            ++depth;
            if (depth == 2 && collection) {  // 1.0's collections are objects keyed by id
                verdict = 1;
                return false;
            }
            if (depth == 2 && last_key == "asset") in_asset = true;
            return true;
        }
        bool end_object() override {
            if (depth == 2) in_asset = false;
            --depth;
            return true;
        }
        bool start_array(std::size_t) override {
            ++depth;
            return true;
        }
        bool end_array() override {
            --depth;
            return true;
        }
        bool key(string_t& k) override {
            if (depth == 1) {
                static constexpr const char* kCollections[] = {"meshes", "nodes", "accessors", "buffers", "bufferViews", "scenes"};
                collection = std::any_of(std::begin(kCollections), std::end(kCollections), [&](const char* c) { return k == c; });
            }
            if (depth <= 2) last_key = k;
            return true;
        }
        bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override { return false; }
    } scan;
    std::ifstream in(path, std::ios::binary);
    nlohmann::json::sax_parse(in, &scan, nlohmann::json::input_format_t::json, false);
    return scan.verdict == 1;
}

GltfFile::GltfFile(const fs::path& path) : m_model(std::make_unique<tinygltf::Model>()), m_file(path.string()) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw Error(m_file, "an existing glTF file", "no such file");
    if (is_gltf1_file(path))
        throw Error(m_file, "a glTF 2.0 file",
                    "glTF 1.0, which this reader does not read: `slf scene import` reads it through Assimp; or convert it to "
                    "glTF 2.0 (e.g. `npx gltf-pipeline -i FILE -o NEW.gltf`, or Blender)");
    char magic[4] = {};
    std::ifstream(path, std::ios::binary).read(magic, 4);
    const bool binary = std::memcmp(magic, "glTF", 4) == 0;
    tinygltf::TinyGLTF loader;
    // Images are kept encoded, as they came (Filament's ResourceLoader: decoded apart from the
    // structure): the importer decodes the ones materials use and names the material on failure.
    loader.SetImageLoader(
        [](tinygltf::Image* image, const int, std::string*, std::string*, int, int, const unsigned char* bytes, int size, void*) {
            image->image.assign(bytes, bytes + size);
            image->width = image->height = image->component = image->bits = 0;
            return true;
        },
        nullptr);
    std::string err, warn;
    const bool ok = binary ? loader.LoadBinaryFromFile(m_model.get(), &err, &warn, m_file)
                           : loader.LoadASCIIFromFile(m_model.get(), &err, &warn, m_file);
    if (!ok) {
        check_buffer_files(path, binary);  // a better message for the commonest failure
        throw Error(m_file, "a readable glTF 2.0 file", err.empty() ? "a parse failure" : trimmed(err));
    }
    if (!warn.empty()) m_load_warnings.push_back(fmt::format("{}: {}", m_file, trimmed(warn)));
    for (const auto& e : m_model->extensionsRequired)
        if (std::find_if(std::begin(kGltfSupportedExtensions), std::end(kGltfSupportedExtensions),
                         [&](const char* s) { return e == s; }) == std::end(kGltfSupportedExtensions))
            throw Error(m_file + ": /extensionsRequired",
                        "only required extensions this importer supports (KHR_lights_punctual, "
                        "KHR_materials_emissive_strength, KHR_mesh_quantization, KHR_texture_transform)",
                        fmt::format("'{}'", e));
    const std::vector<int> parents = check_hierarchy(*m_model, m_file);
    m_roots = root_nodes(*m_model, parents, m_file);
}

GltfFile::~GltfFile() = default;

std::string GltfFile::node_label(int node) const { return slf::node_label(*m_model, node); }

void GltfFile::for_each_node(const std::function<void(int node, const Transform& world)>& visit) const {
    Transform root;
    root.linear = z_up_from_y_up();  // glTF is +y up, metres (3.4)
    std::vector<std::pair<int, Transform>> stack;
    for (auto it = m_roots.rbegin(); it != m_roots.rend(); ++it) stack.emplace_back(*it, root);
    while (!stack.empty()) {
        auto [n, parent] = stack.back();
        stack.pop_back();
        const tinygltf::Node& node = m_model->nodes[static_cast<std::size_t>(n)];
        const Transform world = parent * node_transform(node);
        visit(n, world);
        for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.emplace_back(*it, world);
    }
}

int GltfFile::node_mesh(int n, std::vector<std::string>& warnings) const {
    const auto& node = m_model->nodes[static_cast<std::size_t>(n)];
    if (node.mesh < 0) return -1;
    if (static_cast<std::size_t>(node.mesh) >= m_model->meshes.size())
        throw Error(fmt::format("{}: {}", m_file, node_label(n)), fmt::format("a mesh index below {}", m_model->meshes.size()),
                    std::to_string(node.mesh));
    if (node.skin >= 0) warnings.push_back(fmt::format("{}: {}: skin ignored (the mesh as bound)", m_file, node_label(n)));
    return node.mesh;
}

std::size_t GltfFile::primitive_count(int mesh) const { return m_model->meshes[static_cast<std::size_t>(mesh)].primitives.size(); }

std::optional<GltfPrimitive> GltfFile::primitive(int node_index, int mesh_index, int prim_index, const Transform& world,
                                                 std::vector<std::string>& warnings) const {
    const tinygltf::Model& model = *m_model;
    const auto& gmesh = model.meshes[static_cast<std::size_t>(mesh_index)];
    const auto& prim = gmesh.primitives[static_cast<std::size_t>(prim_index)];
    GltfPrimitive o;
    o.origin = fmt::format("{}, {}, primitive {}", node_label(node_index), gltf_quoted_name("mesh", gmesh.name, mesh_index), prim_index);
    o.material = prim.material;
    const std::string where = fmt::format("{}: {}", m_file, o.origin);
    auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end()) throw Error(where, "a POSITION attribute", "none");
    const std::vector<Vec3f> positions = read_vec3(model, pos_it->second, where + ", POSITION");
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
    auto vec3 = [&](int i, const std::string& w) { return read_vec3(model, i, w); };
    auto vec2 = [&](int i, const std::string& w) { return read_vec2(model, i, w); };
    std::vector<Vec3f> normals = attribute("NORMAL", vec3);
    auto vec4 = [&](int i, const std::string& w) { return read_vec4(model, i, w); };
    std::vector<Vec4f> tangents = attribute("TANGENT", vec4);
    o.uv0 = attribute("TEXCOORD_0", vec2);
    o.uv1 = attribute("TEXCOORD_1", vec2);
    std::vector<std::uint32_t> idx;
    if (prim.indices >= 0) {
        const std::vector<double> raw = read_accessor(model, prim.indices, 1, where + ", indices");
        // glTF 2.0, 3.7.2.1: index accessors are UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT.
        const int type = model.accessors[static_cast<std::size_t>(prim.indices)].componentType;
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
        warnings.push_back(where + ": no triangles, skipped");
        return std::nullopt;
    }
    o.mesh.positions = positions;
    bool good_normals = !normals.empty();
    for (auto& n : normals) good_normals &= n.allFinite() && n.norm() > 0;
    if (good_normals) {
        for (auto& n : normals) n.normalize();
        o.mesh.normals = std::move(normals);
        // TANGENT (xyz, w = +-1: bitangent = w normal x tangent) beside the file's normals only,
        // when every one is finite and non-zero: else normal maps get generated tangents.
        bool good_tangents = !tangents.empty();
        for (const auto& t : tangents) good_tangents &= t.allFinite() && t.head<3>().norm() > 0;
        if (good_tangents) {
            for (auto& t : tangents) {
                const Vec3f x = t.head<3>().normalized();
                t = Vec4f(x.x(), x.y(), x.z(), t.w() < 0 ? -1.0f : 1.0f);
            }
            o.mesh.material_tangents = std::move(tangents);
        }
    }
    if (!(std::abs(world.linear.determinant()) > 1e-30f)) {
        warnings.push_back(where + ": a singular (zero-scale) world transform, skipped");
        return std::nullopt;
    }
    transform_mesh(o.mesh, world);
    for (std::size_t v = 0; v < o.mesh.positions.size(); ++v)  // finite in the file, overflowing in the world (a huge scale)
        if (!o.mesh.positions[v].allFinite())
            throw Error(where + ", POSITION", "finite world-space vertex positions (the node transforms overflow float)",
                        fmt::format("a non-finite one at vertex {}", v));
    if (!o.mesh.has_normals()) compute_vertex_normals(o.mesh);
    return o;
}

}  // namespace slf
