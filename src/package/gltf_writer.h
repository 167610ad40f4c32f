// A minimal glTF 2.0 writer (JSON + one binary buffer + PNG images) shared by the mesh output
// (mesh_output.h) and the baked-lighting export (gltf_export.h). Private to the package module.
//
// .glb: one file, the JSON chunk and one BIN chunk holding every buffer view and image.
// .gltf: the JSON, the buffer as STEM.bin and every image as a PNG beside it (STEM_NAME.png).
// Every file is written to a temporary name and renamed only when all are complete, the .gltf
// or .glb last, so a failed export leaves nothing under the final names.
#pragma once

#include "slf/core/math.h"

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace slf::gltf {

inline constexpr int kFloat = 5126, kUnsignedInt = 5125;
inline constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

// True for .gltf / .glb (case-insensitive).
bool is_gltf_path(const std::filesystem::path& path);
bool is_glb_path(const std::filesystem::path& path);

// Scene axes (+z up, docs/conventions.md) to glTF's (+y up): (x, y, z) -> (x, z, -y), the inverse
// of the importer's (x, y, z) -> (x, -z, y). A rotation: handedness and winding are kept.
inline Vec3f to_gltf_axes(const Vec3f& p) { return {p.x(), p.z(), -p.y()}; }

class Writer {
public:
    explicit Writer(const std::filesystem::path& output);  // .gltf or .glb

    nlohmann::json& json() { return m_json; }
    // A buffer view over a copy of `bytes` (4-byte aligned); target 0: none.
    int add_view(const void* bytes, std::size_t size, int target);
    // An accessor over a whole view; min/max written when given.
    int add_accessor(int view, int component_type, std::size_t count, const char* type, const std::vector<double>& min = {},
                     const std::vector<double>& max = {});
    // An image from encoded PNG bytes (bufferView in .glb, a side file STEM_NAME.png in .gltf).
    int add_png(const std::vector<std::uint8_t>& png, const std::string& name);
    // A texture over image `image` with the one shared sampler (bilinear, trilinear mips, clamp).
    int add_texture(int image);
    void use_extension(const std::string& name);  // listed in extensionsUsed (never required)

    // Positions, normals, 4-component tangents, uvs (the same accessor as TEXCOORD_0 and
    // TEXCOORD_1) and triangles, already in glTF axes; returns the mesh index. `texcoord0`, when
    // given, is TEXCOORD_0 instead (material uvs; `uvs` stays TEXCOORD_1, the lightmap).
    int add_triangle_mesh(const std::string& name, const std::vector<Vec3f>& positions, const std::vector<Vec3f>& normals,
                          const std::vector<std::array<float, 4>>& tangents, const std::vector<Vec2f>& uvs,
                          const std::vector<std::array<std::uint32_t, 3>>& triangles, int material,
                          const std::vector<Vec2f>* texcoord0 = nullptr);

    // A perspective camera (glTF 2.0 3.10: looking along its node's -z with +y up) on a node of
    // the scene at `translation` turned by the unit quaternion `rotation` (x, y, z, w), both in
    // glTF axes; yfov in radians, aspect = width / height, no zfar (an infinite projection).
    // Returns the camera index.
    int add_perspective_camera(const std::string& name, const Vec3f& translation, const std::array<float, 4>& rotation, float yfov,
                               float aspect, float znear);

    // Writes every file (see the header comment). Returns the bytes written in all.
    std::uint64_t write();

private:
    std::filesystem::path m_output;
    bool m_binary;
    nlohmann::json m_json;
    std::vector<std::uint8_t> m_bin;
    std::vector<std::pair<std::string, std::vector<std::uint8_t>>> m_side_files;
    int m_sampler = -1;
};

}  // namespace slf::gltf
