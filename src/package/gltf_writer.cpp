#include "gltf_writer.h"

#include "slf/core/atomic_file.h"
#include "slf/core/error.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>

namespace slf::gltf {

namespace fs = std::filesystem;

namespace {

std::string lower_extension(const fs::path& p) {
    std::string e = p.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return e;
}

void write_bytes(const fs::path& path, const fs::path& target, const void* data, std::size_t size) {
    std::ofstream out(path, std::ios::binary);
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    if (!out) throw Error(target.string(), "a writable output file", "a failed write");
}

}  // namespace

bool is_gltf_path(const fs::path& path) {
    const std::string e = lower_extension(path);
    return e == ".gltf" || e == ".glb";
}
bool is_glb_path(const fs::path& path) { return lower_extension(path) == ".glb"; }

Writer::Writer(const fs::path& output) : m_output(output), m_binary(is_glb_path(output)) {
    SLF_CHECK(is_gltf_path(output));
    m_json = {{"asset", {{"version", "2.0"}, {"generator", "slfkit"}}},
              {"scene", 0},
              {"scenes", nlohmann::json::array({{{"nodes", nlohmann::json::array()}}})},
              {"nodes", nlohmann::json::array()},
              {"meshes", nlohmann::json::array()},
              {"materials", nlohmann::json::array()},
              {"accessors", nlohmann::json::array()},
              {"bufferViews", nlohmann::json::array()}};
}

int Writer::add_view(const void* bytes, std::size_t size, int target) {
    while (m_bin.size() % 4) m_bin.push_back(0);
    const std::size_t offset = m_bin.size();
    m_bin.resize(offset + size);
    if (size) std::memcpy(m_bin.data() + offset, bytes, size);
    nlohmann::json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", size}};
    if (target) v["target"] = target;
    m_json["bufferViews"].push_back(v);
    return static_cast<int>(m_json["bufferViews"].size()) - 1;
}

int Writer::add_accessor(int view, int component_type, std::size_t count, const char* type, const std::vector<double>& min,
                         const std::vector<double>& max) {
    nlohmann::json a = {{"bufferView", view}, {"componentType", component_type}, {"count", count}, {"type", type}};
    if (!min.empty()) a["min"] = min;
    if (!max.empty()) a["max"] = max;
    m_json["accessors"].push_back(a);
    return static_cast<int>(m_json["accessors"].size()) - 1;
}

int Writer::add_perspective_camera(const std::string& name, const Vec3f& translation, const std::array<float, 4>& rotation, float yfov,
                                   float aspect, float znear) {
    m_json["cameras"].push_back(
        {{"name", name}, {"type", "perspective"}, {"perspective", {{"yfov", yfov}, {"aspectRatio", aspect}, {"znear", znear}}}});
    const int camera = static_cast<int>(m_json["cameras"].size()) - 1;
    m_json["nodes"].push_back({{"name", name},
                               {"camera", camera},
                               {"translation", {translation.x(), translation.y(), translation.z()}},
                               {"rotation", {rotation[0], rotation[1], rotation[2], rotation[3]}}});
    m_json["scenes"][0]["nodes"].push_back(static_cast<int>(m_json["nodes"].size()) - 1);
    return camera;
}

int Writer::add_png(const std::vector<std::uint8_t>& png, const std::string& name) {
    nlohmann::json image = {{"name", name}};
    if (m_binary) {
        image["bufferView"] = add_view(png.data(), png.size(), 0);
        image["mimeType"] = "image/png";
    } else {
        const std::string file = m_output.stem().string() + "_" + name + ".png";
        image["uri"] = file;
        m_side_files.emplace_back(file, png);
    }
    m_json["images"].push_back(image);
    return static_cast<int>(m_json["images"].size()) - 1;
}

int Writer::add_texture(int image) {
    if (m_sampler < 0) {
        // LINEAR, LINEAR_MIPMAP_LINEAR, CLAMP_TO_EDGE: the atlas' charts must not wrap.
        m_json["samplers"].push_back({{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 33071}, {"wrapT", 33071}});
        m_sampler = static_cast<int>(m_json["samplers"].size()) - 1;
    }
    m_json["textures"].push_back({{"source", image}, {"sampler", m_sampler}});
    return static_cast<int>(m_json["textures"].size()) - 1;
}

void Writer::use_extension(const std::string& name) {
    auto& used = m_json["extensionsUsed"];
    if (used.is_null()) used = nlohmann::json::array();
    if (std::find(used.begin(), used.end(), name) == used.end()) used.push_back(name);
}

int Writer::add_triangle_mesh(const std::string& name, const std::vector<Vec3f>& positions, const std::vector<Vec3f>& normals,
                              const std::vector<std::array<float, 4>>& tangents, const std::vector<Vec2f>& uvs,
                              const std::vector<std::array<std::uint32_t, 3>>& triangles, int material,
                              const std::vector<Vec2f>* texcoord0) {
    const std::size_t n = positions.size();
    SLF_CHECK(!texcoord0 || texcoord0->size() == n);
    SLF_CHECK(n > 0 && normals.size() == n && uvs.size() == n && (tangents.empty() || tangents.size() == n));
    std::vector<double> lo(3, std::numeric_limits<double>::max()), hi(3, -std::numeric_limits<double>::max());
    for (const auto& p : positions)
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], double(p[k])), hi[k] = std::max(hi[k], double(p[k]));
    std::vector<float> buf(n * 3);
    for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) buf[i * 3 + k] = positions[i][k];
    const int pos = add_accessor(add_view(buf.data(), buf.size() * 4, kArrayBuffer), kFloat, n, "VEC3", lo, hi);
    for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) buf[i * 3 + k] = normals[i][k];
    const int nor = add_accessor(add_view(buf.data(), buf.size() * 4, kArrayBuffer), kFloat, n, "VEC3");
    std::vector<float> uv(n * 2);
    for (std::size_t i = 0; i < n; ++i) uv[i * 2] = uvs[i].x(), uv[i * 2 + 1] = uvs[i].y();
    const int tex = add_accessor(add_view(uv.data(), uv.size() * 4, kArrayBuffer), kFloat, n, "VEC2");
    nlohmann::json attributes = {{"POSITION", pos}, {"NORMAL", nor}, {"TEXCOORD_0", tex}, {"TEXCOORD_1", tex}};
    if (texcoord0) {  // material uvs apart from the atlas
        for (std::size_t i = 0; i < n; ++i) uv[i * 2] = (*texcoord0)[i].x(), uv[i * 2 + 1] = (*texcoord0)[i].y();
        attributes["TEXCOORD_0"] = add_accessor(add_view(uv.data(), uv.size() * 4, kArrayBuffer), kFloat, n, "VEC2");
    }
    if (!tangents.empty()) {
        const int tan = add_accessor(add_view(tangents.data(), n * 16, kArrayBuffer), kFloat, n, "VEC4");
        attributes["TANGENT"] = tan;
    }
    const int idx = add_accessor(add_view(triangles.data(), triangles.size() * 12, kElementArrayBuffer), kUnsignedInt,
                                 triangles.size() * 3, "SCALAR");
    nlohmann::json prim = {{"attributes", attributes}, {"indices", idx}, {"mode", 4}};
    if (material >= 0) prim["material"] = material;
    m_json["meshes"].push_back({{"name", name}, {"primitives", nlohmann::json::array({prim})}});
    const int mesh = static_cast<int>(m_json["meshes"].size()) - 1;
    m_json["nodes"].push_back({{"name", name}, {"mesh", mesh}});
    m_json["scenes"][0]["nodes"].push_back(static_cast<int>(m_json["nodes"].size()) - 1);
    return mesh;
}

std::uint64_t Writer::write() {
    while (m_bin.size() % 4) m_bin.push_back(0);
    nlohmann::json j = m_json;
    for (const char* key : {"materials", "meshes", "accessors", "bufferViews"})
        if (j[key].empty()) j.erase(key);
    j["buffers"] = nlohmann::json::array();
    nlohmann::json buffer = {{"byteLength", m_bin.size()}};
    const fs::path folder = m_output.parent_path();
    std::vector<std::unique_ptr<AtomicFile>> files;
    std::uint64_t bytes = 0;
    if (!m_binary) {
        const std::string bin_name = m_output.stem().string() + ".bin";
        buffer["uri"] = bin_name;
        files.push_back(std::make_unique<AtomicFile>(folder / bin_name));
        write_bytes(files.back()->temp_path(), files.back()->target(), m_bin.data(), m_bin.size());
        bytes += m_bin.size();
        for (const auto& [name, data] : m_side_files) {
            files.push_back(std::make_unique<AtomicFile>(folder / name));
            write_bytes(files.back()->temp_path(), files.back()->target(), data.data(), data.size());
            bytes += data.size();
        }
    }
    j["buffers"].push_back(buffer);
    std::string text = j.dump(m_binary ? -1 : 1);
    files.push_back(std::make_unique<AtomicFile>(m_output));
    if (m_binary) {
        while (text.size() % 4) text.push_back(' ');
        const std::uint32_t total = 12 + 8 + static_cast<std::uint32_t>(text.size()) + 8 + static_cast<std::uint32_t>(m_bin.size());
        std::string glb(total, '\0');
        std::size_t at = 0;
        auto u32 = [&glb, &at](std::uint32_t v) {
            for (int k = 0; k < 4; ++k) glb[at++] = static_cast<char>((v >> (8 * k)) & 0xFF);
        };
        u32(0x46546C67u);  // "glTF"
        u32(2);
        u32(total);
        u32(static_cast<std::uint32_t>(text.size()));
        u32(0x4E4F534Au);  // "JSON"
        std::memcpy(glb.data() + at, text.data(), text.size());
        at += text.size();
        u32(static_cast<std::uint32_t>(m_bin.size()));
        u32(0x004E4942u);  // "BIN\0"
        if (!m_bin.empty()) std::memcpy(glb.data() + at, m_bin.data(), m_bin.size());
        write_bytes(files.back()->temp_path(), m_output, glb.data(), glb.size());
        bytes += glb.size();
    } else {
        text += "\n";
        write_bytes(files.back()->temp_path(), m_output, text.data(), text.size());
        bytes += text.size();
    }
    for (auto& f : files) f->commit();
    return bytes;
}

}  // namespace slf::gltf
