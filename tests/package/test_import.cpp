// Scene import (slf/package/importer.h): glTF files built here (JSON with base64 data URIs, or
// .glb bytes), plus OBJ and ASCII FBX through Assimp. One test per item of the import: hierarchy
// flattening and names, axes, lightmap uv choice, materials, emitters, lights, cameras, the
// written scene (load_scene, slf precompute), and every kind of bad input.
#include "slf/atlas/atlas_generator.h"
#include "slf/core/colour.h"
#include "slf/core/error.h"
#include "slf/core/image.h"
#include "slf/package/importer.h"
#include "slf/scene/gltf_reader.h"
#include "slf/scene/scene.h"

#include "test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>

namespace slf {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::error_of;

constexpr float kTol = 1e-5f;

std::string base64(const std::string& bytes) {
    static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    std::size_t i = 0;
    for (; i + 2 < bytes.size(); i += 3) {
        const unsigned v = (unsigned char)bytes[i] << 16 | (unsigned char)bytes[i + 1] << 8 | (unsigned char)bytes[i + 2];
        for (int k = 3; k >= 0; --k) out += kAlphabet[(v >> (6 * k)) & 63];
    }
    if (i < bytes.size()) {
        unsigned v = (unsigned char)bytes[i] << 16;
        if (i + 1 < bytes.size()) v |= (unsigned char)bytes[i + 1] << 8;
        out += kAlphabet[(v >> 18) & 63];
        out += kAlphabet[(v >> 12) & 63];
        out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
        out += '=';
    }
    return out;
}

// Builds a glTF 2.0 asset: one binary buffer, accessors, meshes, nodes; written as .gltf (data
// URI or an external .bin) or .glb.
struct Gltf {
    json root = {{"asset", {{"version", "2.0"}}},
                 {"scene", 0},
                 {"scenes", json::array({{{"nodes", json::array()}}})},
                 {"nodes", json::array()},
                 {"meshes", json::array()},
                 {"accessors", json::array()},
                 {"bufferViews", json::array()}};
    std::string bin;

    int view(const void* data, std::size_t bytes) {
        while (bin.size() % 4) bin += '\0';
        root["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}});
        bin.append(static_cast<const char*>(data), bytes);
        return int(root["bufferViews"].size()) - 1;
    }
    int accessor(const std::vector<float>& v, int comps) {
        static const char* kTypes[] = {"", "SCALAR", "VEC2", "VEC3", "VEC4"};
        json a = {{"bufferView", view(v.data(), v.size() * 4)},
                  {"componentType", 5126},
                  {"count", v.size() / std::size_t(comps)},
                  {"type", kTypes[comps]}};
        if (comps == 3) {  // POSITION needs min and max
            json lo = json::array(), hi = json::array();
            for (int c = 0; c < 3; ++c) {
                float l = std::numeric_limits<float>::max(), h = -l;
                for (std::size_t i = std::size_t(c); i < v.size(); i += 3) l = std::min(l, v[i]), h = std::max(h, v[i]);
                lo.push_back(l), hi.push_back(h);
            }
            a["min"] = lo, a["max"] = hi;
        }
        root["accessors"].push_back(a);
        return int(root["accessors"].size()) - 1;
    }
    int indices(const std::vector<std::uint32_t>& idx) {
        root["accessors"].push_back(
            {{"bufferView", view(idx.data(), idx.size() * 4)}, {"componentType", 5125}, {"count", idx.size()}, {"type", "SCALAR"}});
        return int(root["accessors"].size()) - 1;
    }
    // A primitive: positions, triangle indices, optional uv sets and material.
    json primitive(const std::vector<float>& pos, const std::vector<std::uint32_t>& idx, const std::vector<float>& uv0 = {},
                   const std::vector<float>& uv1 = {}, int material = -1) {
        json p = {{"attributes", {{"POSITION", accessor(pos, 3)}}}, {"indices", indices(idx)}};
        if (!uv0.empty()) p["attributes"]["TEXCOORD_0"] = accessor(uv0, 2);
        if (!uv1.empty()) p["attributes"]["TEXCOORD_1"] = accessor(uv1, 2);
        if (material >= 0) p["material"] = material;
        return p;
    }
    int mesh(const std::string& name, const std::vector<json>& prims) {
        root["meshes"].push_back({{"name", name}, {"primitives", prims}});
        return int(root["meshes"].size()) - 1;
    }
    int node(json n, bool is_root = true) {
        root["nodes"].push_back(n);
        const int i = int(root["nodes"].size()) - 1;
        if (is_root) root["scenes"][0]["nodes"].push_back(i);
        return i;
    }
    int material(json m) {
        root["materials"].push_back(m);
        return int(root["materials"].size()) - 1;
    }
    json with_buffer(const std::string& uri) const {
        json r = root;
        r["buffers"] = json::array({{{"byteLength", bin.size()}, {"uri", uri}}});
        return r;
    }
    fs::path write(const fs::path& path) const {
        std::ofstream(path) << with_buffer("data:application/octet-stream;base64," + base64(bin)).dump(1);
        return path;
    }
    fs::path write_glb(const fs::path& path) const {
        json r = root;
        r["buffers"] = json::array({{{"byteLength", bin.size()}}});
        std::string text = r.dump();
        while (text.size() % 4) text += ' ';
        std::string data = bin;
        while (data.size() % 4) data += '\0';
        auto u32 = [](std::uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
        const std::uint32_t total = 12 + 8 + std::uint32_t(text.size()) + 8 + std::uint32_t(data.size());
        std::ofstream(path, std::ios::binary) << "glTF" << u32(2) << u32(total) << u32(std::uint32_t(text.size())) << "JSON" << text
                                              << u32(std::uint32_t(data.size())) << "BIN" << '\0' << data;
        return path;
    }
};

// A unit quad in the glTF x-y plane (facing +z), uvs covering [0, 1]^2.
const std::vector<float> kQuad = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
const std::vector<std::uint32_t> kQuadIdx = {0, 1, 2, 0, 2, 3};
const std::vector<float> kQuadUv = {0, 1, 1, 1, 1, 0, 0, 0};
const std::vector<float> kTiledUv = {0, 4, 4, 4, 4, 0, 0, 0};  // repeats: overlaps itself

// An axis-aligned box [0, s]^3 with 24 vertices; every face mapped onto the whole uv square
// (overlapping charts: a tiled texture's uvs).
void box(float s, std::vector<float>& pos, std::vector<std::uint32_t>& idx, std::vector<float>& tiled_uv) {
    const int faces[6][4][3] = {{{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}}, {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}},
                                {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}}, {{0, 1, 0}, {0, 1, 1}, {1, 1, 1}, {1, 1, 0}},
                                {{0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0}}, {{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}}};
    for (int f = 0; f < 6; ++f) {
        const auto base = std::uint32_t(pos.size() / 3);
        for (int c = 0; c < 4; ++c) {
            for (int k = 0; k < 3; ++k) pos.push_back(s * float(faces[f][c][k]));
            tiled_uv.push_back(c == 1 || c == 2 ? 1.0f : 0.0f);
            tiled_uv.push_back(c >= 2 ? 1.0f : 0.0f);
        }
        for (std::uint32_t k : {0u, 1u, 2u, 0u, 2u, 3u}) idx.push_back(base + k);
    }
}

std::string read_text(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

const ImportedObject& object_named(const ImportedScene& s, const std::string& name) {
    for (const auto& o : s.objects)
        if (o.name == name) return o;
    ADD_FAILURE() << "no object " << name;
    static ImportedObject none;
    return none;
}

void expect_vec(const Vec3f& actual, const Vec3f& expected, float tol = kTol) {
    EXPECT_LT((actual - expected).norm(), tol) << "actual (" << actual.transpose() << "), expected (" << expected.transpose() << ")";
}

Vec3f json_vec(const json& j) { return Vec3f(j[0].get<float>(), j[1].get<float>(), j[2].get<float>()); }

// --- 1. hierarchy and names ---------------------------------------------------------------------

TEST(Import, HierarchyIsFlattenedWithTrsAndMatrixTransforms) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    const int quad = g.mesh("panel", {g.primitive(kQuad, kQuadIdx, kQuadUv)});
    // parent: translate (10, 0, 0), rotate 90 degrees about +y (x -> -z); child: a matrix scaling by 2.
    const float h = std::sqrt(0.5f);
    const json matrix = {2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 1, 1};  // column-major, translation (0, 0, 1)
    const int child = g.node({{"name", "child"}, {"mesh", quad}, {"matrix", matrix}}, false);
    g.node({{"name", "parent"}, {"translation", {10, 0, 0}}, {"rotation", {0, h, 0, h}}, {"children", {child}}});
    const ImportedScene s = read_gltf(g.write(dir / "h.gltf"));
    ASSERT_EQ(s.objects.size(), 1u);
    const Mesh& m = s.objects[0].mesh;
    // glTF world of local (1, 0, 0): child -> (2, 0, 1); R_y(90): (x, y, z) -> (z, y, -x) = (1, 0, -2); + (10, 0, 0).
    // Project frame (x, -z, y): (11, 2, 0).
    expect_vec(m.positions[1], Vec3f(11, 2, 0));
    expect_vec(m.positions[0], Vec3f(11, 0, 0));  // local origin -> (0, 0, 1) -> (1, 0, 0) -> (11, 0, 0)
    EXPECT_EQ(s.objects[0].name, "child");
    EXPECT_NE(s.objects[0].origin.find("mesh 'panel'"), std::string::npos);
}

TEST(Import, EveryNodePrimitiveInstanceIsOneUniquelyNamedObject) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    const int chair = g.mesh("chair_mesh", {g.primitive(kQuad, kQuadIdx, kQuadUv)});
    const int lamp = g.mesh("lamp_mesh", {g.primitive(kQuad, kQuadIdx, kQuadUv), g.primitive(kQuad, kQuadIdx, kQuadUv)});
    g.node({{"name", "chair"}, {"mesh", chair}});
    g.node({{"name", "chair"}, {"mesh", chair}, {"translation", {2, 0, 0}}});
    g.node({{"name", "chair"}, {"mesh", chair}, {"translation", {4, 0, 0}}});
    g.node({{"mesh", chair}, {"translation", {6, 0, 0}}});  // unnamed node: the mesh's name
    g.node({{"name", "lamp"}, {"mesh", lamp}});
    const ImportedScene s = read_gltf(g.write(dir / "n.gltf"));
    std::vector<std::string> names;
    for (const auto& o : s.objects) names.push_back(o.name);
    EXPECT_EQ(names, (std::vector<std::string>{"chair", "chair.1", "chair.2", "chair_mesh", "lamp:0", "lamp:1"}));
    expect_vec(object_named(s, "chair.2").mesh.positions[0], Vec3f(4, 0, 0));
    // The written files: one OBJ per object, unique names.
    const ImportReport r = write_imported_scene(s, dir / "scene.json");
    std::set<std::string> files;
    for (const auto& o : r.objects) files.insert(o.mesh);
    EXPECT_EQ(files.size(), 6u);
    EXPECT_TRUE(fs::exists(dir / "scene.meshes" / "lamp_0.obj"));
}

// --- 2. axes ------------------------------------------------------------------------------------

TEST(Import, GltfYUpBecomesZUpWithWindingAndNormalsKept) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    json p = g.primitive({1, 2, 3, 2, 2, 3, 1, 3, 3}, {0, 1, 2});
    p["attributes"]["NORMAL"] = g.accessor({0, 0, 1, 0, 0, 1, 0, 0, 1}, 3);
    g.node({{"name", "tri"}, {"mesh", g.mesh("tri", {p})}});
    const ImportedScene s = read_gltf(g.write(dir / "a.gltf"));
    const Mesh& m = s.objects[0].mesh;
    expect_vec(m.positions[0], Vec3f(1, -3, 2));  // (x, y, z) -> (x, -z, y)
    expect_vec(m.positions[1], Vec3f(2, -3, 2));
    expect_vec(m.normals[0], Vec3f(0, -1, 0));      // glTF +z (towards the viewer) -> project -y
    expect_vec(m.face_normal(0), Vec3f(0, -1, 0));  // counter-clockwise winding kept
}

// --- 3. lightmap uvs ----------------------------------------------------------------------------

TEST(Import, LightmapUvsComeFromTexcoord1ThenTexcoord0ElseAreGenerated) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    std::vector<float> bpos, buv;
    std::vector<std::uint32_t> bidx;
    box(1, bpos, bidx, buv);
    g.node({{"name", "uv1"}, {"mesh", g.mesh("a", {g.primitive(kQuad, kQuadIdx, kTiledUv, kQuadUv)})}});
    g.node({{"name", "uv0"}, {"mesh", g.mesh("b", {g.primitive(kQuad, kQuadIdx, kQuadUv)})}});
    g.node({{"name", "tiled"}, {"mesh", g.mesh("c", {g.primitive(bpos, bidx, buv)})}});
    g.node({{"name", "bare"}, {"mesh", g.mesh("d", {g.primitive(bpos, bidx)})}});
    ImportedScene s = read_gltf(g.write(dir / "uv.gltf"));
    ImportOptions options;
    options.texel_density = 40;
    assign_lightmaps(s, options);
    EXPECT_EQ(object_named(s, "uv1").uv_source, UvSource::Texcoord1);
    EXPECT_EQ(object_named(s, "uv0").uv_source, UvSource::Texcoord0);
    EXPECT_EQ(object_named(s, "tiled").uv_source, UvSource::Generated);
    EXPECT_EQ(object_named(s, "bare").uv_source, UvSource::Generated);
    // File uvs: atlas_size from the texel density (1 m^2 at 40 texels/m: 40, the nearest power of two 32).
    EXPECT_EQ(object_named(s, "uv0").atlas_size, atlas_side_for(object_named(s, "uv0").mesh, 40, 16, 8192));
    EXPECT_EQ(object_named(s, "uv0").atlas_size, 32);
    for (const auto& o : s.objects) {
        SCOPED_TRACE(o.name);
        EXPECT_TRUE(atlas_is_usable(o.mesh, o.atlas_size, o.atlas_size));
        EXPECT_NO_THROW(validate_atlas(o.mesh, o.name));
        EXPECT_EQ(o.mesh.uvs.size(), o.mesh.positions.size());
    }
    // Generated: six charts on a 1 m box at 40 texels/m, a square atlas.
    EXPECT_GE(object_named(s, "bare").charts, 6u);
    EXPECT_GE(object_named(s, "bare").atlas_size, 40);
    // --no-lightmap-check: TEXCOORD_1 taken as it is, even when it overlaps.
    Gltf g2;
    g2.node({{"name", "trusted"}, {"mesh", g2.mesh("a", {g2.primitive(kQuad, kQuadIdx, kQuadUv, kTiledUv)})}});
    ImportedScene s2 = read_gltf(g2.write(dir / "trusted.gltf"));
    options.check_lightmap_uvs = false;
    assign_lightmaps(s2, options);
    EXPECT_EQ(s2.objects[0].uv_source, UvSource::Texcoord1);
    ImportedScene s3 = read_gltf(dir / "trusted.gltf");
    options.check_lightmap_uvs = true;
    assign_lightmaps(s3, options);
    EXPECT_EQ(s3.objects[0].uv_source, UvSource::Texcoord0);
}

TEST(Import, StripsAndFansAreTriangulated) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    json strip = g.primitive(kQuad, {0, 1, 3, 2}, kQuadUv);
    strip["mode"] = 5;
    json fan = g.primitive(kQuad, {0, 1, 2, 3}, kQuadUv);
    fan["mode"] = 6;
    g.node({{"name", "strip"}, {"mesh", g.mesh("s", {strip})}});
    g.node({{"name", "fan"}, {"mesh", g.mesh("f", {fan})}});
    const ImportedScene s = read_gltf(g.write(dir / "sf.gltf"));
    for (const auto& o : s.objects) {
        SCOPED_TRACE(o.name);
        ASSERT_EQ(o.mesh.triangles.size(), 2u);
        EXPECT_NEAR(o.mesh.area(), 1.0, 1e-6);
        for (std::size_t t = 0; t < 2; ++t) expect_vec(o.mesh.face_normal(t), Vec3f(0, -1, 0));  // consistent winding
    }
}

// One glTF reader: a scene file's .gltf mesh (load_mesh) is the importer's geometry, merged --
// same frame, transforms, strips -- with TEXCOORD_1 as its uvs when every primitive has it.
TEST(Import, LoadMeshReadsTheImportersGeometry) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    json strip = g.primitive(kQuad, {0, 1, 3, 2}, kQuadUv, {0.1f, 0.1f, 0.4f, 0.1f, 0.4f, 0.4f, 0.1f, 0.4f});
    strip["mode"] = 5;
    const int child = g.node({{"name", "child"}, {"mesh", g.mesh("s", {strip})}, {"scale", {2, 2, 2}}}, false);
    g.node({{"name", "parent"}, {"translation", {0, 3, 0}}, {"children", {child}}});
    g.node({{"name", "plain"},
            {"mesh", g.mesh("p", {g.primitive(kQuad, kQuadIdx, kQuadUv, {0.5f, 0.5f, 0.9f, 0.5f, 0.9f, 0.9f, 0.5f, 0.9f})})}});
    const fs::path file = g.write(dir / "both.gltf");
    const ImportedScene s = read_gltf(file);
    const Mesh m = load_mesh(file);
    ASSERT_EQ(s.objects.size(), 2u);
    std::size_t v = 0, t = 0;
    for (const auto& o : s.objects) {
        SCOPED_TRACE(o.name);
        const auto base = static_cast<std::uint32_t>(v);
        for (std::size_t i = 0; i < o.mesh.positions.size(); ++i, ++v) {
            EXPECT_EQ(m.positions[v], o.mesh.positions[i]);
            EXPECT_EQ(m.normals[v], o.mesh.normals[i]);
            EXPECT_EQ(m.uvs[v], o.uv1[i]);
        }
        for (std::size_t i = 0; i < o.mesh.triangles.size(); ++i, ++t)
            for (int c = 0; c < 3; ++c) EXPECT_EQ(m.triangles[t][c], o.mesh.triangles[i][c] + base);
    }
    EXPECT_EQ(v, m.positions.size());
    EXPECT_EQ(t, m.triangles.size());
    expect_vec(m.positions[0], Vec3f(0, 0, 3));  // glTF (0, 3, 0) is the project's (0, 0, 3)
    EXPECT_TRUE(m.has_normals() && m.tangents.size() == m.positions.size());

    // TEXCOORD_1 on only one primitive: TEXCOORD_0, which both have.
    Gltf h;
    h.node({{"mesh", h.mesh("a", {h.primitive(kQuad, kQuadIdx, kQuadUv, kQuadUv)})}});
    h.node({{"mesh", h.mesh("b", {h.primitive(kQuad, kQuadIdx, kQuadUv)})}});
    EXPECT_EQ(load_mesh(h.write(dir / "uv0.gltf")).uvs[0], Vec2f(0, 1));
    // uvs on one primitive only: refused.
    Gltf k;
    k.node({{"mesh", k.mesh("a", {k.primitive(kQuad, kQuadIdx, kQuadUv)})}});
    k.node({{"mesh", k.mesh("b", {k.primitive(kQuad, kQuadIdx)})}});
    EXPECT_NE(test::error_of([&] { load_mesh(k.write(dir / "some.gltf")); }).find("on every primitive or on none"), std::string::npos);
}

TEST(Import, SparseAndQuantizedAccessorsAreDecoded) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    g.root["extensionsUsed"] = {"KHR_mesh_quantization"};
    g.root["extensionsRequired"] = {"KHR_mesh_quantization"};
    // Quantized: int16 positions (not normalised) of a 2 x 2 quad.
    const std::vector<std::int16_t> q = {0, 0, 0, 2, 0, 0, 2, 2, 0, 0, 2, 0};
    g.root["accessors"].push_back({{"bufferView", g.view(q.data(), q.size() * 2)},
                                   {"componentType", 5122},
                                   {"count", 4},
                                   {"type", "VEC3"},
                                   {"min", {0, 0, 0}},
                                   {"max", {2, 2, 0}}});
    json quantized = {{"attributes", {{"POSITION", 0}}}, {"indices", g.indices(kQuadIdx)}};
    // Sparse: the unit quad with vertex 2 moved to (3, 3, 0).
    const int dense = g.accessor(kQuad, 3);
    const std::vector<std::uint32_t> which = {2};
    const std::vector<float> moved = {3, 3, 0};
    g.root["accessors"][std::size_t(dense)]["sparse"] = {{"count", 1},
                                                         {"indices", {{"bufferView", g.view(which.data(), 4)}, {"componentType", 5125}}},
                                                         {"values", {{"bufferView", g.view(moved.data(), 12)}}}};
    g.root["accessors"][std::size_t(dense)]["max"] = {3, 3, 0};
    json sparse = {{"attributes", {{"POSITION", dense}}}, {"indices", g.indices(kQuadIdx)}};
    g.node({{"name", "quantized"}, {"mesh", g.mesh("q", {quantized})}});
    g.node({{"name", "sparse"}, {"mesh", g.mesh("s", {sparse})}});
    const ImportedScene s = read_gltf(g.write(dir / "acc.gltf"));
    expect_vec(object_named(s, "quantized").mesh.positions[2], Vec3f(2, 0, 2));
    expect_vec(object_named(s, "sparse").mesh.positions[2], Vec3f(3, 0, 3));
    expect_vec(object_named(s, "sparse").mesh.positions[1], Vec3f(1, 0, 0));
}

// --- 4. materials -------------------------------------------------------------------------------

TEST(Import, MetallicRoughnessMapsToTheSceneMaterial) {
    MetallicRoughness dielectric;
    dielectric.base_colour = Vec3f(0.8f, 0.4f, 0.2f);
    dielectric.metallic = 0;
    dielectric.perceptual_roughness = 0.5f;
    SurfaceMaterial m = material_from_metallic_roughness(dielectric);
    expect_vec(m.diffuse, Vec3f(0.8f, 0.4f, 0.2f));
    EXPECT_FLOAT_EQ(m.specular, 0.04f);
    EXPECT_FLOAT_EQ(m.roughness, 0.25f);
    EXPECT_EQ(m.mirror, 0.0f);

    MetallicRoughness gold = dielectric;
    gold.base_colour = Vec3f(1.0f, 0.8f, 0.3f);
    gold.metallic = 1;
    gold.perceptual_roughness = 0.2f;  // alpha 0.04, alpha^2 < 0.01: polished
    m = material_from_metallic_roughness(gold);
    expect_vec(m.diffuse, Vec3f::Zero());
    EXPECT_NEAR(m.specular, luminance(gold.base_colour), 1e-6);
    EXPECT_NEAR(m.roughness, 0.04f, 1e-6);
    EXPECT_FLOAT_EQ(m.mirror, 1.0f);

    MetallicRoughness half = gold;
    half.metallic = 0.5f;
    half.perceptual_roughness = 0.6f;  // alpha 0.36: the GGX lobe carries it
    m = material_from_metallic_roughness(half);
    expect_vec(m.diffuse, gold.base_colour * 0.5f);
    EXPECT_NEAR(m.specular, 0.02f + 0.5f * luminance(gold.base_colour), 1e-6);
    EXPECT_EQ(m.mirror, 0.0f);
    MetallicRoughness smooth = half;
    smooth.perceptual_roughness = 0;
    EXPECT_FLOAT_EQ(material_from_metallic_roughness(smooth).roughness, 1e-3f);
    EXPECT_NEAR(srgb_to_linear(0.5f), 0.214041f, 1e-5);
}

// A 2 x 1 binary PPM (stb_image, which tinygltf decodes with, reads it like a PNG).
std::string ppm(std::initializer_list<unsigned char> rgb) { return std::string("P6\n2 1\n255\n") + std::string(rgb.begin(), rgb.end()); }

TEST(Import, GltfMaterialsUseFactorsTimesTextureMeansInLinearSpace) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    g.root["images"] = json::array({{{"uri", "data:image/png;base64," + base64(ppm({255, 0, 0, 0, 0, 255}))}},
                                    {{"uri", "data:image/png;base64," + base64(ppm({0, 128, 255, 0, 64, 0}))}}});
    g.root["textures"] = json::array({{{"source", 0}}, {{"source", 1}}});
    const int textured = g.material({{"pbrMetallicRoughness",
                                      {{"baseColorFactor", {0.5, 1, 1, 1}},
                                       {"baseColorTexture", {{"index", 0}}},
                                       {"metallicFactor", 1.0},
                                       {"roughnessFactor", 1.0},
                                       {"metallicRoughnessTexture", {{"index", 1}}}}}});
    const int plain = g.material(
        {{"pbrMetallicRoughness", {{"baseColorFactor", {0.2, 0.3, 0.4, 1}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.7}}}});
    g.node({{"name", "textured"}, {"mesh", g.mesh("a", {g.primitive(kQuad, kQuadIdx, kQuadUv, {}, textured)})}});
    g.node({{"name", "plain"}, {"mesh", g.mesh("b", {g.primitive(kQuad, kQuadIdx, kQuadUv, {}, plain)})}});
    g.node({{"name", "default"}, {"mesh", g.mesh("c", {g.primitive(kQuad, kQuadIdx, kQuadUv)})}});
    const ImportedScene s = read_gltf(g.write(dir / "m.gltf"));
    // Base: 0.5 x mean(red, blue) = (0.25, 0, 0.5); metallic = mean blue of texture 1 = 0.5 (linear);
    // roughness = mean green = (128 + 64) / 2 / 255.
    const SurfaceMaterial& t = object_named(s, "textured").material;
    const float metal = 0.5f, rough = (128 + 64) / 2.0f / 255.0f;
    const Vec3f base(0.25f, 0, 0.5f);
    expect_vec(t.diffuse, base * (1 - metal), 1e-4f);
    EXPECT_NEAR(t.specular, 0.04f * (1 - metal) + metal * luminance(base), 1e-4);
    EXPECT_NEAR(t.roughness, rough * rough, 1e-4);
    const SurfaceMaterial& p = object_named(s, "plain").material;
    expect_vec(p.diffuse, Vec3f(0.2f, 0.3f, 0.4f));
    EXPECT_NEAR(p.roughness, 0.49f, 1e-6);
    EXPECT_FLOAT_EQ(p.specular, 0.04f);
    // No material: glTF's default (base 1, metallic 1, roughness 1).
    const SurfaceMaterial& d = object_named(s, "default").material;
    expect_vec(d.diffuse, Vec3f::Zero());
    EXPECT_NEAR(d.specular, 1.0f, 1e-6);
    EXPECT_FLOAT_EQ(d.roughness, 1.0f);
}

// --- 5. emitters --------------------------------------------------------------------------------

TEST(Import, EmissiveMaterialsKeepTheirEmissionAndPureEmittersCarryNoSlf) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    const int bulb = g.material({{"pbrMetallicRoughness", {{"baseColorFactor", {0, 0, 0, 1}}}},
                                 {"emissiveFactor", {1, 0.8, 0.5}},
                                 {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 10}}}}}});
    const int shade = g.material({{"pbrMetallicRoughness", {{"baseColorFactor", {0.9, 0.9, 0.8, 1}}, {"metallicFactor", 0}}},
                                  {"emissiveFactor", {0.5, 0.4, 0.3}}});
    g.root["extensionsUsed"] = {"KHR_materials_emissive_strength"};
    g.root["extensionsRequired"] = {"KHR_materials_emissive_strength"};
    g.node({{"name", "bulb"}, {"mesh", g.mesh("a", {g.primitive(kQuad, kQuadIdx, {}, {}, bulb)})}});
    g.node({{"name", "shade"}, {"mesh", g.mesh("b", {g.primitive(kQuad, kQuadIdx, kQuadUv, {}, shade)})}});
    const fs::path out = dir / "scene.json";
    import_scene(g.write(dir / "e.gltf"), out);
    const json j = json::parse(read_text(out));
    ASSERT_EQ(j["objects"].size(), 2u);
    const json& b = j["objects"][0];
    EXPECT_EQ(b["name"], "bulb");
    EXPECT_EQ(b["slf"], false);
    expect_vec(json_vec(b["material"]["emission"]), Vec3f(10, 8, 5));
    const json& sh = j["objects"][1];
    EXPECT_FALSE(sh.contains("slf"));
    expect_vec(json_vec(sh["material"]["emission"]), Vec3f(0.5f, 0.4f, 0.3f));
    expect_vec(json_vec(sh["material"]["diffuse"]), Vec3f(0.9f, 0.9f, 0.8f));
    const Scene scene = load_scene(out);
    ASSERT_EQ(scene.objects.size(), 1u);
    EXPECT_EQ(scene.objects[0].surface.name, "shade");
    ASSERT_EQ(scene.surfaces.size(), 1u);
    expect_vec(scene.surfaces[0].material.emission, Vec3f(10, 8, 5));
}

// --- 6. lights ----------------------------------------------------------------------------------

TEST(Import, PunctualLightsBecomeSceneLightsInWorldSpace) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    g.root["extensionsUsed"] = {"KHR_lights_punctual"};
    g.root["extensions"] = {
        {"KHR_lights_punctual",
         {{"lights",
           {{{"type", "point"}, {"name", "bulb"}, {"color", {1, 0.5, 0.25}}, {"intensity", 20}, {"range", 5}},
            {{"type", "spot"}, {"color", {1, 1, 1}}, {"intensity", 100}, {"spot", {{"innerConeAngle", 0.2}, {"outerConeAngle", 0.5}}}},
            {{"type", "directional"}, {"intensity", 3}}}}}}};
    auto light = [](int i) { return json{{"KHR_lights_punctual", {{"light", i}}}}; };
    g.node({{"name", "quad"}, {"mesh", g.mesh("q", {g.primitive(kQuad, kQuadIdx, kQuadUv)})}});
    g.node({{"name", "lamp"}, {"translation", {1, 2, 3}}, {"extensions", light(0)}});
    g.node({{"name", "lamp"},
            {"translation", {0, 3, 0}},
            {"rotation", {-std::sqrt(0.5), 0, 0, std::sqrt(0.5)}},
            {"extensions", light(1)}});  // -90 degrees about x: -z -> -y (pointing down in glTF)
    g.node({{"name", "sun"}, {"extensions", light(2)}});
    const fs::path out = dir / "scene.json";
    const ImportReport r = import_scene(g.write(dir / "l.gltf"), out);
    EXPECT_EQ(r.lights, 3u);
    const json lights = json::parse(read_text(out))["lights"];
    ASSERT_EQ(lights.size(), 3u);
    EXPECT_EQ(lights[0], json::parse(R"({"type": "point", "name": "lamp", "position": [1, -3, 2], "intensity": [20, 10, 5]})"));
    const json& spot = lights[1];
    EXPECT_EQ(spot["type"], "spot");
    EXPECT_EQ(spot["name"], "lamp.1");
    expect_vec(json_vec(spot["position"]), Vec3f(0, 0, 3));
    expect_vec(json_vec(spot["direction"]), Vec3f(0, 0, -1));  // glTF -y is the project's -z
    expect_vec(json_vec(spot["intensity"]), Vec3f(100, 100, 100));
    EXPECT_NEAR(spot["inner_cone_deg"].get<double>(), 0.2 * 180 / kPiD, 1e-4);
    EXPECT_NEAR(spot["outer_cone_deg"].get<double>(), 0.5 * 180 / kPiD, 1e-4);
    std::set<std::string> keys;
    for (auto it = spot.begin(); it != spot.end(); ++it) keys.insert(it.key());
    EXPECT_EQ(keys, (std::set<std::string>{"type", "name", "position", "direction", "intensity", "inner_cone_deg", "outer_cone_deg"}));
    // Directional, no rotation: along the node's -z, glTF (0, 0, -1) -> project (0, 1, 0).
    EXPECT_EQ(lights[2], json::parse(R"({"type": "directional", "name": "sun", "direction": [0, 1, 0], "irradiance": [3, 3, 3]})"));
    bool range_noted = false;
    for (const auto& w : r.warnings) range_noted |= w.find("range 5 ignored") != std::string::npos;
    EXPECT_TRUE(range_noted);
}

// --- 7. cameras ---------------------------------------------------------------------------------

TEST(Import, PerspectiveCamerasAreConvertedAndOrthographicOnesSkipped) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    g.root["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 0.1}, {"aspectRatio", 1.6}}}},
                         {{"type", "perspective"}, {"perspective", {{"yfov", 1.0}, {"znear", 0.1}}}},
                         {{"type", "orthographic"}, {"orthographic", {{"xmag", 1}, {"ymag", 1}, {"znear", 0.1}, {"zfar", 10}}}}};
    g.node({{"name", "quad"}, {"mesh", g.mesh("q", {g.primitive(kQuad, kQuadIdx, kQuadUv)})}});
    g.node({{"name", "view"}, {"camera", 0}, {"translation", {0, 1.5, 4}}});  // looking along glTF -z
    g.node({{"name", "view"}, {"camera", 1}, {"translation", {1, 1, 1}}});
    g.node({{"name", "plan"}, {"camera", 2}});
    const fs::path out = dir / "scene.json";
    const ImportReport r = import_scene(g.write(dir / "c.gltf"), out);
    const json cams = json::parse(read_text(out))["cameras"];
    ASSERT_EQ(cams.size(), 2u);
    EXPECT_EQ(cams[0]["name"], "view");
    expect_vec(json_vec(cams[0]["position"]), Vec3f(0, -4, 1.5f));
    expect_vec(json_vec(cams[0]["look_at"]), Vec3f(0, -3, 1.5f));  // glTF -z -> project +y
    expect_vec(json_vec(cams[0]["up"]), Vec3f(0, 0, 1));
    EXPECT_NEAR(cams[0]["fov_deg"].get<double>(), 0.8 * 180 / kPiD, 1e-4);
    EXPECT_EQ(cams[0]["width"], 1280);
    EXPECT_EQ(cams[0]["height"], 800);
    EXPECT_EQ(cams[1]["name"], "view.1");
    EXPECT_EQ(cams[1]["height"], 720);
    bool skipped = false;
    for (const auto& w : r.warnings) skipped |= w.find("orthographic camera") != std::string::npos;
    EXPECT_TRUE(skipped);
    const Scene scene = load_scene(out);
    ASSERT_EQ(scene.cameras.size(), 2u);
    EXPECT_EQ(scene.camera("view.1").height, 720);
}

// --- 8. the written scene -----------------------------------------------------------------------

TEST(Import, TheWrittenSceneLoadsWithRelativeMeshPathsAndAtlasSizes) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    std::vector<float> bpos, buv;
    std::vector<std::uint32_t> bidx;
    box(0.5f, bpos, bidx, buv);
    g.node({{"name", "floor"}, {"mesh", g.mesh("f", {g.primitive({-2, 0, 2, 2, 0, 2, 2, 0, -2, -2, 0, -2}, kQuadIdx, kQuadUv)})}});
    g.node({{"name", "cube/1"}, {"translation", {0, 0.5, 0}}, {"mesh", g.mesh("c", {g.primitive(bpos, bidx, buv)})}});
    fs::create_directories(dir / "out");
    const fs::path out = dir / "out" / "room.json";
    const ImportReport r = import_scene(g.write_glb(dir / "room.glb"), out, ImportOptions{16, 8192, true});
    EXPECT_EQ(r.format, "glTF");
    const json j = json::parse(read_text(out));
    EXPECT_EQ(j["version"], 1);
    EXPECT_EQ(j["objects"][0]["mesh"], "room.meshes/floor.obj");
    EXPECT_EQ(j["objects"][1]["mesh"], "room.meshes/cube_1.obj");
    EXPECT_EQ(j["objects"][0]["atlas_size"], 64);  // 4 m at 16 texels/m
    std::set<std::string> keys;
    for (auto it = j["objects"][1].begin(); it != j["objects"][1].end(); ++it) keys.insert(it.key());
    EXPECT_EQ(keys, (std::set<std::string>{"name", "mesh", "atlas_size", "material"}));
    const Scene s = load_scene(out);
    ASSERT_EQ(s.objects.size(), 2u);
    EXPECT_EQ(s.objects[1].surface.name, "cube/1");
    EXPECT_EQ(s.objects[1].atlas_size, r.objects[1].atlas_size);
    EXPECT_NEAR(s.objects[0].surface.mesh.area(), 16.0, 1e-4);
    EXPECT_NEAR(s.objects[1].surface.mesh.area(), 1.5, 1e-4);
    Vec3f lo, hi;
    s.bounds(lo, hi);
    expect_vec(lo, Vec3f(-2, -2, 0), 1e-4f);
    expect_vec(hi, Vec3f(2, 2, 1), 1e-4f);  // the cube stands on the floor: +z up
    EXPECT_TRUE(test::temporaries(dir).empty());
    // Importing again replaces the scene and its mesh folder.
    EXPECT_NO_THROW(import_scene(dir / "room.glb", out));
    EXPECT_TRUE(test::temporaries(dir).empty());
    EXPECT_EQ(std::distance(fs::directory_iterator(dir / "out"), fs::directory_iterator()), 2);
}

TEST(Import, CommandLineImportThenPrecomputeRuns) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    std::vector<float> bpos, buv;
    std::vector<std::uint32_t> bidx;
    box(0.4f, bpos, bidx, buv);
    const int lampshade = g.material({{"pbrMetallicRoughness", {{"baseColorFactor", {0, 0, 0, 1}}}}, {"emissiveFactor", {4, 4, 4}}});
    g.node({{"name", "floor"}, {"mesh", g.mesh("f", {g.primitive({-1, 0, 1, 1, 0, 1, 1, 0, -1, -1, 0, -1}, kQuadIdx, kQuadUv)})}});
    g.node({{"name", "cube"}, {"mesh", g.mesh("c", {g.primitive(bpos, bidx, buv)})}});
    g.node({{"name", "lamp"}, {"translation", {0, 1.5, 0}}, {"mesh", g.mesh("l", {g.primitive(kQuad, kQuadIdx, {}, {}, lampshade)})}});
    g.root["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.9}, {"znear", 0.1}, {"aspectRatio", 1.0}}}}};
    g.node({{"name", "eye"}, {"camera", 0}, {"translation", {0, 1, 3}}});
    g.root["extensionsUsed"] = {"KHR_lights_punctual"};
    json spot = {{"type", "spot"}, {"intensity", 5}, {"spot", {{"outerConeAngle", 0.7}}}};
    json sun = {{"type", "directional"}, {"intensity", 2}};
    g.root["extensions"]["KHR_lights_punctual"]["lights"] = json::array({spot, sun});
    json spot_node = {{"name", "spot"}, {"translation", {0, 2, 0}}};
    spot_node["extensions"]["KHR_lights_punctual"]["light"] = 0;
    g.node(spot_node);
    json sun_node = {{"name", "sun"}, {"rotation", {-0.3826834, 0, 0, 0.9238795}}};  // 45 degrees down about x
    sun_node["extensions"]["KHR_lights_punctual"]["light"] = 1;
    g.node(sun_node);
    g.write(dir / "room.gltf");
    const auto r = test::run_slf(
        fmt::format("scene import {} -o {} --texel-density 8 --json", (dir / "room.gltf").string(), (dir / "room.json").string()), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const json summary = json::parse(r.out);
    ASSERT_EQ(summary["objects"].size(), 3u);
    EXPECT_EQ(summary["objects"][0]["uv_source"], "TEXCOORD_0");
    EXPECT_EQ(summary["objects"][1]["uv_source"], "generated");
    EXPECT_EQ(summary["objects"][2]["slf"], false);
    EXPECT_EQ(summary["cameras"], 1);
    EXPECT_EQ(summary["lights"], 2);
    // scene info counts what the import summary counts: every SLF object, lights of every kind.
    const auto info = test::run_slf(fmt::format("scene info {} --json", (dir / "room.json").string()), dir);
    ASSERT_EQ(info.status, 0) << info.err;
    const json in = json::parse(info.out);
    EXPECT_EQ(in["objects"], 2);
    EXPECT_EQ(in["surfaces"], 1);
    EXPECT_EQ(in["lights"], summary["lights"]);
    EXPECT_EQ(in["light_kinds"]["spot"], 1);
    EXPECT_EQ(in["light_kinds"]["directional"], 1);
    const auto p = test::run_slf(
        fmt::format("precompute {} --spp 1 --threads 2 -o {}", (dir / "room.json").string(), (dir / "room.slfscene").string()), dir);
    ASSERT_EQ(p.status, 0) << p.err;
    EXPECT_TRUE(fs::exists(dir / "room.slfscene" / "scene.json"));
    // The text summary names each object's lightmap source.
    const auto t = test::run_slf(fmt::format("scene import {} -o {}", (dir / "room.gltf").string(), (dir / "again.json").string()), dir);
    ASSERT_EQ(t.status, 0) << t.err;
}

// --- 9. bad input -------------------------------------------------------------------------------

// Runs `slf scene import` on `input`: status 2, "error:" naming every piece of `mentions`, and no
// output (no scene file, no mesh folder, no temporaries) left behind.
void expect_refused(const fs::path& input, const std::vector<std::string>& mentions) {
    const fs::path dir = input.parent_path(), out = dir / "out.json";
    const auto r = test::run_slf(fmt::format("scene import {} -o {}", input.string(), out.string()), dir);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    for (const auto& m : mentions) EXPECT_NE(r.err.find(m), std::string::npos) << "'" << m << "' not in: " << r.err;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(dir / "out.meshes"));
    EXPECT_TRUE(test::temporaries(dir).empty());
    for (auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename().string().find(".import"), std::string::npos) << e.path();
}

Gltf one_quad(const std::string& node = "chair", const std::string& mesh = "seat") {
    Gltf g;
    g.node({{"name", node}, {"mesh", g.mesh(mesh, {g.primitive(kQuad, kQuadIdx, kQuadUv)})}});
    return g;
}

TEST(ImportErrors, MissingBuffer) {
    const fs::path dir = test::scratch_dir();
    const Gltf g = one_quad();
    std::ofstream(dir / "bad.gltf") << g.with_buffer("missing.bin").dump();
    expect_refused(dir / "bad.gltf", {"bad.gltf", "/buffers/0", "missing.bin", "mesh 'seat' (0) of node 'chair' (0)", "no such file"});
}

TEST(ImportErrors, UnsupportedRequiredExtension) {
    const fs::path dir = test::scratch_dir();
    Gltf g = one_quad();
    g.root["extensionsUsed"] = {"KHR_draco_mesh_compression"};
    g.root["extensionsRequired"] = {"KHR_draco_mesh_compression"};
    expect_refused(g.write(dir / "draco.gltf"), {"draco.gltf", "extensionsRequired", "KHR_draco_mesh_compression"});
}

TEST(ImportErrors, LinesAndPoints) {
    const fs::path dir = test::scratch_dir();
    for (int mode : {0, 1}) {
        Gltf g;
        json p = g.primitive(kQuad, kQuadIdx, kQuadUv);
        p["mode"] = mode;
        g.node({{"name", "wire"}, {"mesh", g.mesh("edges", {p})}});
        expect_refused(g.write(dir / fmt::format("mode{}.gltf", mode)),
                       {fmt::format("mode{}.gltf", mode), "node 'wire'", "mesh 'edges'", mode == 0 ? "(points)" : "(lines)"});
    }
}

TEST(ImportErrors, NanPositions) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    std::vector<float> pos = kQuad;
    pos[4] = std::numeric_limits<float>::quiet_NaN();
    g.node({{"name", "broken"}, {"mesh", g.mesh("shard", {g.primitive(pos, kQuadIdx, kQuadUv)})}});
    g.root["accessors"][0].erase("min");  // min/max of NaN would not survive the JSON
    g.root["accessors"][0].erase("max");
    expect_refused(g.write(dir / "nan.gltf"), {"nan.gltf", "node 'broken'", "mesh 'shard'", "POSITION", "finite", "vertex 1"});
}

// Assimp reads some OBJ "nan"s as finite numbers and an ASCII PLY's too: both files' vertex
// lines are checked before Assimp reads them.
TEST(ImportErrors, NanAndInfVerticesInObjAndPly) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "nan.obj") << "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n";
    expect_refused(dir / "nan.obj", {"nan.obj", "finite vertex positions", "'nan' at vertex 2 (line 2)"});
    const std::string header =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    std::ofstream(dir / "nan.ply") << header << "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n";
    expect_refused(dir / "nan.ply", {"nan.ply", "finite vertex properties", "'nan' at vertex 1 (line 11)"});
    std::ofstream(dir / "inf.ply") << header << "0 0 0\n1 0 0\n0 -inf 0\n3 0 1 2\n";
    expect_refused(dir / "inf.ply", {"inf.ply", "'-inf' at vertex 2 (line 12)"});
    std::ofstream(dir / "good.ply") << header << "0 0 0\n1 0 0\n0 1e0 0\n3 0 1 2\n";
    EXPECT_NO_THROW(read_scene_file(dir / "good.ply"));
}

TEST(ImportErrors, NodeCycle) {
    const fs::path dir = test::scratch_dir();
    Gltf g = one_quad();
    const int b = g.node({{"name", "b"}, {"children", {0}}}, false);
    g.root["nodes"][0]["children"] = {b};
    expect_refused(g.write(dir / "cycle.gltf"), {"cycle.gltf", "acyclic", "node 'chair' (0)", "node 'b' (1)"});
    Gltf self = one_quad();
    self.root["nodes"][0]["children"] = {0};
    expect_refused(self.write(dir / "self.gltf"), {"self.gltf", "acyclic", "node 'chair'"});
}

TEST(ImportErrors, OutOfRangeIndices) {
    const fs::path dir = test::scratch_dir();
    Gltf accessor = one_quad();
    accessor.root["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 17;
    expect_refused(accessor.write(dir / "accessor.gltf"),
                   {"accessor.gltf", "node 'chair'", "mesh 'seat'", "POSITION", "accessor index", "17"});
    Gltf view = one_quad();
    view.root["accessors"][0]["bufferView"] = 9;
    expect_refused(view.write(dir / "view.gltf"), {"view.gltf", "mesh 'seat'", "bufferView index", "9"});
    Gltf buffer = one_quad();
    buffer.root["bufferViews"][0]["buffer"] = 3;
    expect_refused(buffer.write(dir / "buffer.gltf"), {"buffer.gltf", "mesh 'seat'", "buffer index", "3"});
    Gltf overrun = one_quad();
    overrun.root["accessors"][0]["count"] = 4000;
    expect_refused(overrun.write(dir / "overrun.gltf"), {"overrun.gltf", "mesh 'seat'", "past its end"});
    Gltf mesh = one_quad();
    mesh.root["nodes"][0]["mesh"] = 5;
    expect_refused(mesh.write(dir / "mesh.gltf"), {"mesh.gltf", "node 'chair'", "mesh index", "5"});
    Gltf material = one_quad();
    material.root["meshes"][0]["primitives"][0]["material"] = 2;
    expect_refused(material.write(dir / "material.gltf"), {"material.gltf", "mesh 'seat'", "material index", "2"});
    Gltf child = one_quad();
    child.root["nodes"][0]["children"] = {8};
    expect_refused(child.write(dir / "child.gltf"), {"child.gltf", "node 'chair'", "child node indices", "8"});
    Gltf vertex = one_quad();
    vertex.root["accessors"][1]["count"] = 6;
    vertex.bin.replace(std::size_t(vertex.root["bufferViews"][1]["byteOffset"].get<int>()), 4, std::string("\x09\0\0\0", 4));
    expect_refused(vertex.write(dir / "vertex.gltf"), {"vertex.gltf", "mesh 'seat'", "vertex indices below 4", "9"});
    // Signed or float indices (a SHORT -32768 would be an out-of-range unsigned conversion) are
    // refused by their component type, as glTF 2.0 requires unsigned ones.
    Gltf signed_indices = one_quad();
    signed_indices.root["accessors"][1]["componentType"] = 5122;  // SHORT
    expect_refused(signed_indices.write(dir / "signed.gltf"),
                   {"signed.gltf", "mesh 'seat'", "indices, accessor 1", "an unsigned integer component type", "5122"});
}

TEST(ImportErrors, FilesAssimpCannotRead) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "garbage.fbx") << "this is not an FBX file at all\n";
    expect_refused(dir / "garbage.fbx", {"garbage.fbx", "Assimp"});
    expect_refused(dir / "absent.dae", {"absent.dae", "no such file"});
}

// Any unit, any size: a hall and a cube in millimetres import, each density lowered to fit the
// atlas limit with a warning naming the object and the density it got; the scene precomputes
// within a texel budget.
TEST(Import, AnyUnitAndSizeImportsWithTheDensityAdapted) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    // A 300 m triangle at 32 texels/m needs ~9600 texels: more than 8192.
    g.node({{"name", "hall"}, {"mesh", g.mesh("floor", {g.primitive({0, 0, 0, 300, 0, 0, 0, 0, -300}, {0, 1, 2})})}});
    std::vector<float> bpos, buv;
    std::vector<std::uint32_t> bidx;
    box(1000, bpos, bidx, buv);  // a 1 m cube in millimetres, tiled uvs: generated
    g.node({{"name", "cube_mm"}, {"translation", {400, 0, 0}}, {"mesh", g.mesh("c", {g.primitive(bpos, bidx, buv)})}});
    const fs::path out = dir / "big.json";
    const ImportReport r = import_scene(g.write(dir / "big.gltf"), out);
    ASSERT_EQ(r.objects.size(), 2u);
    for (const auto& ob : r.objects) {
        EXPECT_EQ(ob.uv_source, "generated") << ob.name;
        EXPECT_LE(ob.atlas_size, 8192) << ob.name;
        EXPECT_GE(ob.atlas_size, 4096) << ob.name;  // lowered no further than it needs
        EXPECT_LT(ob.texel_density, 32) << ob.name;
        bool warned = false;
        for (const auto& w : r.warnings)
            warned |= w.find("'" + ob.name + "'") != std::string::npos &&
                      w.find(fmt::format("{:.4g} texels per metre instead of 32", ob.texel_density)) != std::string::npos;
        EXPECT_TRUE(warned) << ob.name << ": " << ::testing::PrintToString(r.warnings);
    }
    EXPECT_NEAR(r.objects[0].texel_density, 26.5, 1.0);  // ~8000 texels along the 300 m legs
    const Scene s = load_scene(out);
    EXPECT_EQ(s.objects[1].atlas_size, r.objects[1].atlas_size);
    // The scene precomputes (preview) within a texel budget of 2 x 64^2 texels.
    const auto p = test::run_slf(
        fmt::format("precompute {} --spp 1 --threads 2 --texel-budget 8192 --json -o {}", out.string(), (dir / "big.slfscene").string()),
        dir);
    ASSERT_EQ(p.status, 0) << p.err;
    const json summary = json::parse(p.out);
    EXPECT_LE(summary["texels"].get<std::int64_t>(), 8192);
    EXPECT_GE(summary["texels"].get<std::int64_t>(), 2048);
    EXPECT_EQ(summary["objects"].size(), 2u);
    ASSERT_EQ(summary["warnings"].size(), 1u);
    EXPECT_NE(summary["warnings"][0].get<std::string>().find("texel budget 8192"), std::string::npos) << summary["warnings"];
    EXPECT_TRUE(fs::exists(dir / "big.slfscene" / "objects" / "cube_mm.slfc"));
}

// Atlas pages: a 300 m x 300 m floor (8 x 8 quads) needs ~9600^2 texels at 32 texels/m. With
// --max-pages it is cut into pages that each hold the density; without, its density is lowered.
TEST(Import, AMeshTooLargeForOnePageGetsSeveralPages) {
    const fs::path dir = test::scratch_dir();
    std::vector<float> pos;
    std::vector<std::uint32_t> idx;
    constexpr int kQuads = 8;
    for (int j = 0; j <= kQuads; ++j)
        for (int i = 0; i <= kQuads; ++i)
            for (float c : {300.0f * float(i) / kQuads, 0.0f, -300.0f * float(j) / kQuads}) pos.push_back(c);
    for (int j = 0; j < kQuads; ++j)
        for (int i = 0; i < kQuads; ++i) {
            const std::uint32_t a = std::uint32_t(j * (kQuads + 1) + i), b = a + 1, c = a + kQuads + 1, d = c + 1;
            for (std::uint32_t v : {a, b, d, a, d, c}) idx.push_back(v);
        }
    Gltf g;
    g.node({{"name", "hall"}, {"mesh", g.mesh("floor", {g.primitive(pos, idx)})}});
    g.write(dir / "hall.gltf");
    ImportOptions o;
    o.max_pages = 8;
    const ImportReport r = import_scene(dir / "hall.gltf", dir / "hall.json", o);
    ASSERT_GT(r.objects.size(), 1u);
    ASSERT_LE(r.objects.size(), 8u);
    std::size_t triangles = 0;
    for (std::size_t i = 0; i < r.objects.size(); ++i) {
        EXPECT_EQ(r.objects[i].name, fmt::format("hall.page{}", i + 1));
        EXPECT_NEAR(r.objects[i].texel_density, 32.0, 1e-3) << r.objects[i].name;  // every page at the density asked
        EXPECT_LE(r.objects[i].atlas_size, 8192);
        triangles += r.objects[i].triangles;
    }
    EXPECT_EQ(triangles, 128u);
    bool warned = false;
    for (const auto& w : r.warnings)
        warned |= w.find(fmt::format("object 'hall': {} atlas pages", r.objects.size())) != std::string::npos;
    EXPECT_TRUE(warned) << ::testing::PrintToString(r.warnings);
    const Scene s = load_scene(dir / "hall.json");
    double area = 0;
    for (const auto& ob : s.objects) area += ob.surface.mesh.area();
    EXPECT_NEAR(area, 90000.0, 1.0);
    // One page: the density lowered instead.
    const ImportReport one = import_scene(dir / "hall.gltf", dir / "one.json");
    ASSERT_EQ(one.objects.size(), 1u);
    EXPECT_LT(one.objects[0].texel_density, 32);
}

// --texel-budget at import: one factor for every object's density, the sum of texels within it.
TEST(Import, TheTexelBudgetScalesEveryDensity) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    std::vector<float> bpos, buv;
    std::vector<std::uint32_t> bidx;
    box(2, bpos, bidx, buv);
    g.node({{"name", "floor"}, {"mesh", g.mesh("f", {g.primitive({-8, 0, 8, 8, 0, 8, 8, 0, -8, -8, 0, -8}, kQuadIdx, kQuadUv)})}});
    g.node({{"name", "crate"}, {"mesh", g.mesh("c", {g.primitive(bpos, bidx, buv)})}});
    g.write(dir / "room.gltf");
    ImportOptions o;
    o.texel_density = 64;
    const ImportReport full = import_scene(dir / "room.gltf", dir / "full.json", o);
    EXPECT_EQ(full.objects[0].atlas_size, 1024);  // 16 m of floor at 64 texels/m
    EXPECT_GT(full.texels, 1024 * 1024);
    o.texel_budget = 256 * 256;
    const ImportReport r = import_scene(dir / "room.gltf", dir / "budget.json", o);
    EXPECT_LE(r.texels, o.texel_budget);
    EXPECT_GE(r.texels, o.texel_budget / 4);
    // One factor: both objects' densities fell alike (within the power-of-two rounding).
    const double f0 = r.objects[0].texel_density / full.objects[0].texel_density;
    const double f1 = r.objects[1].texel_density / full.objects[1].texel_density;
    EXPECT_LT(f0, 0.5);
    EXPECT_NEAR(f0 / f1, 1.0, 0.5);
    bool warned = false;
    for (const auto& w : r.warnings) warned |= w.find("texel budget 65536") != std::string::npos;
    EXPECT_TRUE(warned) << ::testing::PrintToString(r.warnings);
    EXPECT_NO_THROW(load_scene(dir / "budget.json"));
}

TEST(ImportErrors, OnlyEmittersOrNothing) {
    const fs::path dir = test::scratch_dir();
    Gltf g;
    const int e = g.material({{"pbrMetallicRoughness", {{"baseColorFactor", {0, 0, 0, 1}}}}, {"emissiveFactor", {1, 1, 1}}});
    g.node({{"name", "bulb"}, {"mesh", g.mesh("b", {g.primitive(kQuad, kQuadIdx, kQuadUv, {}, e)})}});
    expect_refused(g.write(dir / "emitters.gltf"), {"emitters.gltf", "pure emitter"});
}

// --- Assimp formats -----------------------------------------------------------------------------

TEST(ImportAssimp, ObjIsTakenAsYUp) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "tri.obj") << "o wedge\nv 0 0 0\nv 1 0 0\nv 0 2 0\nv 0 0 3\nf 1 2 3\nf 1 3 4\nf 1 4 2\n";
    const ImportedScene s = read_scene_file(dir / "tri.obj");
    ASSERT_EQ(s.objects.size(), 1u);
    EXPECT_EQ(s.objects[0].name, "wedge");
    const Mesh& m = s.objects[0].mesh;
    Vec3f lo = Vec3f::Constant(1e9f), hi = -lo;
    for (const auto& p : m.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    expect_vec(lo, Vec3f(0, -3, 0));  // obj z (0..3) -> project -y; obj y (0..2) -> project z
    expect_vec(hi, Vec3f(1, 0, 2));
    const fs::path out = dir / "scene.json";
    const ImportReport r = import_scene(dir / "tri.obj", out);
    EXPECT_EQ(r.objects[0].uv_source, "generated");
    EXPECT_NO_THROW(load_scene(out));
}

// A glTF 1.0 file (objects keyed by id, KHR_materials_common-free): a 1 m quad on the glTF
// x-z floor facing +y, its buffer a data URI (4 float positions, 6 unsigned short indices).
std::string gltf1_quad(bool with_version = true) {
    json j = {
        {"buffers",
         {{"buf",
           {{"byteLength", 60},
            {"type", "arraybuffer"},
            {"uri",
             "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAACAPwAAAAAAAIC/AAAAAAAAAAAAAIC/AAABAAIAAAACAAMA"}}}}},
        {"bufferViews",
         {{"positions", {{"buffer", "buf"}, {"byteOffset", 0}, {"byteLength", 48}, {"target", 34962}}},
          {"indices", {{"buffer", "buf"}, {"byteOffset", 48}, {"byteLength", 12}, {"target", 34963}}}}},
        {"accessors",
         {{"pos",
           {{"bufferView", "positions"},
            {"byteOffset", 0},
            {"byteStride", 12},
            {"componentType", 5126},
            {"count", 4},
            {"type", "VEC3"},
            {"min", {0, 0, -1}},
            {"max", {1, 0, 0}}}},
          {"idx", {{"bufferView", "indices"}, {"byteOffset", 0}, {"componentType", 5123}, {"count", 6}, {"type", "SCALAR"}}}}},
        {"materials", {{"grey", {{"values", {{"diffuse", {0.5, 0.5, 0.5, 1}}}}}}}},
        {"meshes",
         {{"floor", {{"primitives", {{{"attributes", {{"POSITION", "pos"}}}, {"indices", "idx"}, {"mode", 4}, {"material", "grey"}}}}}}}},
        {"nodes", {{"floor_node", {{"name", "floor"}, {"meshes", {"floor"}}}}}},
        {"scene", "main"},
        {"scenes", {{"main", {{"nodes", {"floor_node"}}}}}}};
    if (with_version) j["asset"] = {{"version", "1.0"}};
    return j.dump(1);
}

TEST(ImportAssimp, Gltf1IsReadThroughAssimpAndRefusedByTheGltf2Reader) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "old.gltf") << gltf1_quad();
    std::ofstream(dir / "unversioned.gltf") << gltf1_quad(false);
    EXPECT_TRUE(is_gltf1_file(dir / "old.gltf"));
    EXPECT_TRUE(is_gltf1_file(dir / "unversioned.gltf"));  // 1.0's layout: collections keyed by id
    Gltf two = one_quad();
    EXPECT_FALSE(is_gltf1_file(two.write(dir / "new.gltf")));
    EXPECT_FALSE(is_gltf1_file(two.write_glb(dir / "new.glb")));
    {  // a binary glTF 1.0 (KHR_binary_glTF): header version 1
        std::string bytes = "glTF";
        const std::uint32_t version = 1, length = 20, content = 0, format = 0;
        for (std::uint32_t v : {version, length, content, format}) bytes.append(reinterpret_cast<const char*>(&v), 4);
        std::ofstream(dir / "old.glb", std::ios::binary) << bytes;
        EXPECT_TRUE(is_gltf1_file(dir / "old.glb"));
    }
    // The importer reads it through Assimp, in the project frame (+z up).
    const ImportedScene s = read_scene_file(dir / "old.gltf");
    EXPECT_EQ(s.format, "glTF 1.0 (Assimp)");
    ASSERT_EQ(s.objects.size(), 1u);
    const Mesh& m = s.objects[0].mesh;
    EXPECT_EQ(m.triangles.size(), 2u);
    EXPECT_NEAR(m.area(), 1.0, 1e-5);
    Vec3f lo = Vec3f::Constant(1e9f), hi = -lo;
    for (const auto& p : m.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    expect_vec(lo, Vec3f(0, 0, 0));
    expect_vec(hi, Vec3f(1, 1, 0));  // glTF (x, y, z) -> (x, -z, y): the floor at z = 0
    for (std::size_t t = 0; t < m.triangles.size(); ++t) EXPECT_GT(m.face_normal(t).z(), 0.99f);
    const auto r = test::run_slf(fmt::format("scene import {} -o {}", (dir / "old.gltf").string(), (dir / "old.json").string()), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NO_THROW(load_scene(dir / "old.json"));
    // A scene's mesh (load_mesh: the glTF 2.0 reader) is refused with what to do instead.
    const std::string e = error_of([&] { load_mesh(dir / "old.gltf"); });
    for (const char* want : {"old.gltf", "expected a glTF 2.0 file", "glTF 1.0", "slf scene import", "convert it to glTF 2.0"})
        EXPECT_NE(e.find(want), std::string::npos) << want << " not in: " << e;
    // A binary glTF 1.0 Assimp cannot read: one error naming glTF 1.0 and the conversion.
    expect_refused(dir / "old.glb", {"old.glb", "glTF 1.0", "convert it to glTF 2.0"});
}

// An ASCII FBX 7.4 file: one triangle in a Z-up file whose unit is the metre (UnitScaleFactor 100).
std::string fbx_triangle(int up_axis, double unit_scale) {
    return fmt::format(R"(; FBX 7.4.0 project file
FBXHeaderExtension:  {{
	FBXHeaderVersion: 1003
	FBXVersion: 7400
}}
GlobalSettings:  {{
	Version: 1000
	Properties70:  {{
		P: "UpAxis", "int", "Integer", "",{0}
		P: "UpAxisSign", "int", "Integer", "",1
		P: "FrontAxis", "int", "Integer", "",{1}
		P: "FrontAxisSign", "int", "Integer", "",{2}
		P: "CoordAxis", "int", "Integer", "",0
		P: "CoordAxisSign", "int", "Integer", "",1
		P: "UnitScaleFactor", "double", "Number", "",{3}
	}}
}}
Objects:  {{
	Geometry: 1000, "Geometry::tri", "Mesh" {{
		Vertices: *9 {{
			a: 0,0,0,1,0,0,0,2,0
		}}
		PolygonVertexIndex: *3 {{
			a: 0,1,-3
		}}
		GeometryVersion: 124
	}}
	Model: 2000, "Model::wedge", "Mesh" {{
		Version: 232
	}}
}}
Connections:  {{
	C: "OO",2000,0
	C: "OO",1000,2000
}}
)",
                       up_axis, up_axis == 2 ? 1 : 2, up_axis == 2 ? -1 : 1, unit_scale);
}

TEST(ImportAssimp, FbxAxesAndUnitsComeFromItsGlobalSettings) {
    const fs::path dir = test::scratch_dir();
    // Z-up, front -y (Blender's), metres: the file's coordinates are the project's.
    std::ofstream(dir / "zup.fbx") << fbx_triangle(2, 100);
    const ImportedScene z = read_scene_file(dir / "zup.fbx");
    ASSERT_EQ(z.objects.size(), 1u) << (z.warnings.empty() ? "" : z.warnings[0]);
    expect_vec(z.objects[0].mesh.positions[2], Vec3f(0, 2, 0));
    // Y-up (Maya's default), centimetres: (x, y, z) -> (x, -z, y) / 100.
    std::ofstream(dir / "yup.fbx") << fbx_triangle(1, 1);
    const ImportedScene y = read_scene_file(dir / "yup.fbx");
    ASSERT_EQ(y.objects.size(), 1u);
    expect_vec(y.objects[0].mesh.positions[2], Vec3f(0, 0, 0.02f));
    expect_vec(y.objects[0].mesh.positions[1], Vec3f(0.01f, 0, 0));
}

// COLLADA 1.4.1, Z-up (Assimp turns it +y up, the importer back to +z up): a triangle, a point
// light and a camera placed by <lookat>.
constexpr const char* kColladaRoom = R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_cameras><camera id="cam" name="cam"><optics><technique_common><perspective>
    <xfov>60</xfov><aspect_ratio>1.5</aspect_ratio><znear>0.1</znear><zfar>100</zfar>
  </perspective></technique_common></optics></camera></library_cameras>
  <library_lights><light id="lamp" name="lamp"><technique_common><point><color>10 8 6</color></point></technique_common></light></library_lights>
  <library_geometries><geometry id="tri" name="tri"><mesh>
    <source id="tri-pos"><float_array id="tri-pos-array" count="9">0 0 0 1 0 0 0 1 0</float_array>
      <technique_common><accessor source="#tri-pos-array" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#tri-vtx" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="scene">
    <node id="floor" name="floor"><instance_geometry url="#tri"/></node>
    <node id="bulb" name="bulb"><translate>1 2 3</translate><instance_light url="#lamp"/></node>
    <node id="eye" name="eye"><lookat>0 -5 1 0 0 1 0 0 1</lookat><instance_camera url="#cam"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
)";

TEST(ImportAssimp, ColladaLightsAndCamerasInTheProjectFrame) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "room.dae") << kColladaRoom;
    const ImportedScene s = read_scene_file(dir / "room.dae");
    ASSERT_EQ(s.objects.size(), 1u);
    expect_vec(s.objects[0].mesh.positions[2], Vec3f(0, 1, 0));  // Z-up file: coordinates kept
    expect_vec(s.objects[0].mesh.face_normal(0), Vec3f(0, 0, 1));
    ASSERT_EQ(s.lights.size(), 1u);
    EXPECT_EQ(s.lights[0].type, ImportedLight::Type::Point);
    expect_vec(s.lights[0].position, Vec3f(1, 2, 3));
    expect_vec(s.lights[0].intensity, Vec3f(10, 8, 6));
    ASSERT_EQ(s.cameras.size(), 1u);
    const SceneCamera& c = s.cameras[0];
    expect_vec(c.position, Vec3f(0, -5, 1), 1e-4f);
    expect_vec(c.look_at - c.position, Vec3f(0, 1, 0), 1e-4f);
    expect_vec(c.up, Vec3f(0, 0, 1), 1e-4f);
    EXPECT_NEAR(c.fov_deg, 2 * std::atan(std::tan(30 * kPiD / 180) / 1.5) * 180 / kPiD, 0.01);  // xfov 60, aspect 1.5
    EXPECT_EQ(c.height, 853);
}

// --- 10. textures kept ---------------------------------------------------------------------------

// An sRGB PNG of w x h pixels, pixel (x, y) = f(x, y).
std::string png_bytes(int w, int h, const std::function<Rgb8(int, int)>& f) {
    Image8 img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) img.at(x, y) = f(x, y);
    const std::vector<std::uint8_t> b = encode_png(img);
    return std::string(b.begin(), b.end());
}

// A quad with a baseColor texture (image 0, `image` json) and a sampler + transform.
Gltf textured_quad(const json& image) {
    Gltf g;
    g.root["images"] = json::array({image});
    g.root["samplers"] = json::array({{{"wrapS", 33071}, {"wrapT", 33648}}});
    g.root["textures"] = json::array({{{"source", 0}, {"sampler", 0}}});
    json info = {{"index", 0}};
    info["extensions"]["KHR_texture_transform"] = {{"offset", {0.25, 0.5}}, {"rotation", 0.5}, {"scale", {2, 3}}};
    g.root["extensionsUsed"] = {"KHR_texture_transform"};
    const int m = g.material(
        {{"name", "print"},
         {"pbrMetallicRoughness", {{"baseColorFactor", {0.5, 1, 1, 1}}, {"baseColorTexture", info}, {"metallicFactor", 0.0}}}});
    g.node({{"name", "cushion"}, {"mesh", g.mesh("top", {g.primitive(kQuad, kQuadIdx, kQuadUv, {}, m)})}});
    return g;
}

TEST(ImportTextures, GltfBaseColourTexturesAreKeptWithSamplerAndTransform) {
    const fs::path dir = test::scratch_dir();
    const std::string png = png_bytes(4, 2, [](int x, int) { return x < 2 ? Rgb8{255, 0, 0} : Rgb8{0, 0, 255}; });
    std::ofstream(dir / "print.png", std::ios::binary) << png;
    const Gltf g = textured_quad({{"uri", "print.png"}});
    const ImportReport report = import_scene(g.write(dir / "m.gltf"), dir / "out" / "scene.json");
    EXPECT_EQ(report.texture_files, 1u);
    ASSERT_TRUE(fs::exists(dir / "out" / "scene.textures" / "print.png"));
    EXPECT_EQ(fs::file_size(dir / "out" / "scene.textures" / "print.png"), png.size());  // copied as it came
    EXPECT_EQ(report.objects[0].mesh, "scene.meshes/cushion.glb");
    const Scene s = load_scene(dir / "out" / "scene.json");
    const SurfaceMaterial& m = s.objects[0].surface.material;
    ASSERT_TRUE(m.diffuse_texture);
    EXPECT_EQ(m.diffuse_texture->wrap_s, WrapMode::ClampToEdge);
    EXPECT_EQ(m.diffuse_texture->wrap_t, WrapMode::MirroredRepeat);
    EXPECT_NEAR(m.diffuse_texture->transform.offset.x(), 0.25f, 1e-6f);
    EXPECT_NEAR(m.diffuse_texture->transform.rotation, 0.5f, 1e-6f);
    EXPECT_NEAR(m.diffuse_texture->transform.scale.y(), 3.0f, 1e-6f);
    // The factor is the base colour factor alone; the mean colour (0.5 x (0.5, 0, 0.5)) as before.
    expect_vec(m.diffuse_texture->factor, Vec3f(0.5f, 1, 1), 1e-6f);
    expect_vec(m.diffuse, Vec3f(0.25f, 0, 0.5f), 1e-6f);
    // The material uvs are TEXCOORD_0 as the file has them (v down); the atlas uvs the same set here.
    const Mesh& mesh = s.objects[0].surface.mesh;
    ASSERT_EQ(mesh.material_uvs.size(), mesh.positions.size());
    for (std::size_t i = 0; i < mesh.uvs.size(); ++i) EXPECT_LT((mesh.uvs[i] - mesh.material_uvs[i]).norm(), 1e-6f);
}

TEST(ImportTextures, GlbEmbeddedImagesAndGeneratedAtlasesKeepTheirMaterialUvs) {
    const fs::path dir = test::scratch_dir();
    const std::string png = png_bytes(8, 8, [](int x, int y) { return (x + y) % 2 ? Rgb8{255, 255, 255} : Rgb8{0, 0, 0}; });
    Gltf g;
    const int view = g.view(png.data(), png.size());
    g.root["images"] = json::array({{{"bufferView", view}, {"mimeType", "image/png"}, {"name", "checker"}}});
    g.root["textures"] = json::array({{{"source", 0}}});
    const int m = g.material({{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0.0}}}});
    // Tiled uvs (0 .. 4): no usable lightmap, an atlas is generated; the material uvs stay the file's.
    std::vector<float> uv4 = kQuadUv;
    for (auto& v : uv4) v *= 4;
    g.node({{"name", "floor"}, {"mesh", g.mesh("f", {g.primitive(kQuad, kQuadIdx, uv4, {}, m)})}});
    const ImportReport report = import_scene(g.write_glb(dir / "m.glb"), dir / "scene.json", {.texel_density = 16});
    EXPECT_EQ(report.objects[0].uv_source, "generated");
    ASSERT_TRUE(fs::exists(dir / "scene.textures" / "checker.png"));
    const Scene s = load_scene(dir / "scene.json");
    const Mesh& mesh = s.objects[0].surface.mesh;
    ASSERT_EQ(mesh.material_uvs.size(), mesh.positions.size());
    float hi = 0;
    for (const auto& uv : mesh.material_uvs) hi = std::max(hi, uv.maxCoeff());
    EXPECT_NEAR(hi, 4.0f, 1e-6f);
    EXPECT_NEAR(s.objects[0].surface.material.diffuse.x(), 0.5f, 1e-6f);
}

TEST(ImportTextures, ObjTextureFilesThroughAssimp) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "wood.png", std::ios::binary) << png_bytes(2, 2, [](int, int y) {
        return y == 0 ? Rgb8{255, 255, 255} : Rgb8{0, 0, 0};
    });
    std::ofstream(dir / "m.mtl") << "newmtl wood\nKd 1 1 1\nmap_Kd wood.png\n";
    std::ofstream(dir / "m.obj") << "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 0 -1\nv 0 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                    "vn 0 1 0\nusemtl wood\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n";
    import_scene(dir / "m.obj", dir / "scene.json");
    const Scene s = load_scene(dir / "scene.json");
    const SurfaceMaterial& m = s.objects[0].surface.material;
    ASSERT_TRUE(m.diffuse_texture);
    EXPECT_NEAR(m.diffuse.x(), 0.5f, 1e-6f);
    // OBJ's vt has v up: the material uv of the vertex at vt (0, 0) is (0, 1), the image's bottom row (black).
    const Mesh& mesh = s.objects[0].surface.mesh;
    for (std::size_t i = 0; i < mesh.positions.size(); ++i)
        if (mesh.positions[i].isZero(1e-6f)) {
            EXPECT_NEAR(mesh.material_uvs[i].y(), 1.0f, 1e-6f);
        }
    // The bottom row (v = 0.75, its texel centres) is black, the top row white.
    EXPECT_NEAR(m.diffuse_texture->evaluate(Vec2f(0.25f, 0.75f)).x(), 0.0f, 1e-6f);
    EXPECT_NEAR(m.diffuse_texture->evaluate(Vec2f(0.25f, 0.25f)).x(), 1.0f, 1e-6f);
}

TEST(ImportTextures, BadTexturesAreRefusedNamingTheMaterialAndTheFile) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "notes.png") << "not an image at all";
    std::ofstream(dir / "huge.png", std::ios::binary) << png_bytes(kMaxTextureSide + 1, 1, [](int, int) { return Rgb8{1, 2, 3}; });
    struct Case {
        const char* name;
        std::string uri, expect;
    } cases[] = {{"missing", "gone.png", "no such file"}, {"notimage", "notes.png", "an image"}, {"huge", "huge.png", "too large"}};
    for (const auto& c : cases) {
        const fs::path in = textured_quad({{"uri", c.uri}}).write(dir / (std::string(c.name) + ".gltf"));
        expect_refused(in, {std::string(c.name) + ".gltf", "material 'print'", c.uri, c.expect});
        EXPECT_FALSE(fs::exists(dir / "out.textures"));
    }
    // Through Assimp: an OBJ whose map_Kd is missing.
    std::ofstream(dir / "m.mtl") << "newmtl wood\nmap_Kd nowhere.png\n";
    std::ofstream(dir / "m.obj") << "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nusemtl wood\nf 1/1 2/2 3/3\n";
    expect_refused(dir / "m.obj", {"m.obj", "material 'wood'", "nowhere.png", "no such file"});
}
// A quad whose material has a base colour factor, a metallic-roughness texture (image 0) and a
// normal map (image 1, scale 0.5).
Gltf mapped_quad(const json& mr_image, const json& normal_image, double metallic = 0.5, const std::vector<float>& tangents = {}) {
    Gltf g;
    g.root["images"] = json::array({mr_image, normal_image});
    g.root["textures"] = json::array({{{"source", 0}}, {{"source", 1}}});
    const int m = g.material({{"name", "print"},
                              {"pbrMetallicRoughness",
                               {{"baseColorFactor", {0.8, 0.6, 0.4, 1}},
                                {"metallicFactor", metallic},
                                {"roughnessFactor", 0.9},
                                {"metallicRoughnessTexture", {{"index", 0}}}}},
                              {"normalTexture", {{"index", 1}, {"scale", 0.5}}}});
    json prim = g.primitive(kQuad, kQuadIdx, kQuadUv, {}, m);
    if (!tangents.empty()) {  // TANGENT beside the NORMAL it needs
        prim["attributes"]["NORMAL"] = g.accessor({0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1}, 3);
        prim["attributes"]["TANGENT"] = g.accessor(tangents, 4);
    }
    g.node({{"name", "cushion"}, {"mesh", g.mesh("top", {prim})}});
    return g;
}

TEST(ImportTextures, GltfMetallicRoughnessAndNormalTexturesAreKept) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "mr.png", std::ios::binary) << png_bytes(2, 2, [](int x, int) { return x ? Rgb8{0, 255, 255} : Rgb8{0, 51, 0}; });
    std::ofstream(dir / "n.png", std::ios::binary) << png_bytes(2, 2, [](int, int) { return Rgb8{171, 128, 247}; });
    const ImportReport report = import_scene(mapped_quad({{"uri", "mr.png"}}, {{"uri", "n.png"}}).write(dir / "m.gltf"),
                                             dir / "out" / "scene.json");
    EXPECT_EQ(report.texture_files, 2u);
    EXPECT_TRUE(fs::exists(dir / "out" / "scene.textures" / "mr.png"));
    EXPECT_TRUE(fs::exists(dir / "out" / "scene.textures" / "n.png"));
    for (const auto& w : report.warnings) EXPECT_EQ(w.find("normal texture ignored"), std::string::npos) << w;
    std::ifstream in(dir / "out" / "scene.json");
    const json j = json::parse(in);
    const json& mj = j["objects"][0]["material"];
    EXPECT_FALSE(mj.contains("specular"));  // the metallic-roughness form
    EXPECT_EQ(mj["metallic_roughness_texture"]["metallic"].get<double>(), 0.5);
    EXPECT_NEAR(mj["metallic_roughness_texture"]["roughness"].get<double>(), 0.9, 1e-6);
    EXPECT_NEAR(mj["normal_texture"]["scale"].get<double>(), 0.5, 1e-6);
    const Scene s = load_scene(dir / "out" / "scene.json");
    const SurfaceMaterial& m = s.objects[0].surface.material;
    ASSERT_TRUE(m.metallic_roughness_texture && m.normal_texture);
    expect_vec(m.base_colour, Vec3f(0.8f, 0.6f, 0.4f), 1e-6f);
    expect_vec(m.metallic_roughness_texture->factor, Vec3f(1, 0.9f, 0.5f), 1e-6f);
    expect_vec(m.normal_texture->factor, Vec3f(0.5f, 0.5f, 1), 1e-6f);
    // Texel x = 1 (u = 0.75): roughness 1 x 0.9, metallic 1 x 0.5; x = 0: roughness 0.2 x 0.9, metallic 0.
    expect_vec(m.metallic_roughness_texture->evaluate_exact(Vec2f(0.75f, 0.25f)), Vec3f(0, 0.9f, 0.5f), 1e-6f);
    expect_vec(m.metallic_roughness_texture->evaluate_exact(Vec2f(0.25f, 0.25f)), Vec3f(0, 0.18f, 0), 1e-6f);
    // The untextured view: the lobes of the means (metallic 0.25, roughness 0.54), as before.
    const SurfaceMaterial mean = material_from_metallic_roughness({Vec3f(0.8f, 0.6f, 0.4f), 0.25f, 0.54f, Vec3f::Zero()});
    EXPECT_NEAR(m.specular, mean.specular, 1e-6f);
    EXPECT_NEAR(m.roughness, mean.roughness, 1e-6f);
    expect_vec(m.diffuse, mean.diffuse, 1e-6f);
    const Mesh& mesh = s.objects[0].surface.mesh;
    EXPECT_EQ(mesh.material_tangents.size(), mesh.positions.size());
}

TEST(ImportTextures, APolishedMetalAveragesItsMetallicRoughnessTexture) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "mr.png", std::ios::binary) << png_bytes(1, 1, [](int, int) { return Rgb8{0, 10, 255}; });
    std::ofstream(dir / "n.png", std::ios::binary) << png_bytes(1, 1, [](int, int) { return Rgb8{128, 128, 255}; });
    const ImportReport report = import_scene(mapped_quad({{"uri", "mr.png"}}, {{"uri", "n.png"}}, 1.0).write(dir / "m.gltf"),
                                             dir / "scene.json");
    bool warned = false;
    for (const auto& w : report.warnings) warned |= w.find("polished metal") != std::string::npos;
    EXPECT_TRUE(warned);
    const Scene s = load_scene(dir / "scene.json");
    EXPECT_FALSE(s.objects[0].surface.material.metallic_roughness_texture);
    EXPECT_GT(s.objects[0].surface.material.mirror, 0.9f);
    EXPECT_TRUE(s.objects[0].surface.material.normal_texture);
}

TEST(ImportTextures, BadMaterialMapsAreRefusedNamingTheMaterialAndTheFile) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "ok.png", std::ios::binary) << png_bytes(1, 1, [](int, int) { return Rgb8{128, 128, 255}; });
    std::ofstream(dir / "notes.png") << "not an image at all";
    std::ofstream(dir / "huge.png", std::ios::binary) << png_bytes(1, kMaxTextureSide + 1, [](int, int) { return Rgb8{1, 2, 3}; });
    struct Case {
        const char* name;
        std::string uri, expect;
    } cases[] = {{"missing", "gone.png", "no such file"}, {"notimage", "notes.png", "an image"}, {"huge", "huge.png", "too large"}};
    for (const bool normal : {false, true})
        for (const auto& c : cases) {
            const std::string stem = std::string(normal ? "n-" : "mr-") + c.name;
            const json bad = {{"uri", c.uri}}, good = {{"uri", "ok.png"}};
            const fs::path in = (normal ? mapped_quad(good, bad) : mapped_quad(bad, good)).write(dir / (stem + ".gltf"));
            expect_refused(in, {stem + ".gltf", "material 'print'", c.uri, c.expect});
            EXPECT_FALSE(fs::exists(dir / "out.textures"));
        }
}
TEST(ImportTextures, ObjNormalMapsThroughAssimp) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "n.png", std::ios::binary) << png_bytes(2, 2, [](int, int) { return Rgb8{171, 128, 247}; });
    std::ofstream(dir / "m.mtl") << "newmtl wood\nKd 0.5 0.5 0.5\nnorm n.png\n";
    std::ofstream(dir / "m.obj") << "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 0 -1\nv 0 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                    "vn 0 1 0\nusemtl wood\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n";
    import_scene(dir / "m.obj", dir / "scene.json");
    const Scene s = load_scene(dir / "scene.json");
    const SurfaceMaterial& m = s.objects[0].surface.material;
    ASSERT_TRUE(m.normal_texture);
    EXPECT_FALSE(m.metallic_roughness_texture);
    const Mesh& mesh = s.objects[0].surface.mesh;
    EXPECT_EQ(mesh.material_tangents.size(), mesh.positions.size());
    // A missing normal map is refused, naming the material and the file.
    std::ofstream(dir / "bad.mtl") << "newmtl wood\nnorm nowhere.png\n";
    std::ofstream(dir / "bad.obj") << "mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nusemtl wood\nf 1/1 2/2 3/3\n";
    expect_refused(dir / "bad.obj", {"bad.obj", "material 'wood'", "nowhere.png", "no such file"});
}
TEST(ImportTextures, TheFilesTangentsAreKeptForNormalMaps) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "mr.png", std::ios::binary) << png_bytes(1, 1, [](int, int) { return Rgb8{0, 200, 0}; });
    std::ofstream(dir / "n.png", std::ios::binary) << png_bytes(1, 1, [](int, int) { return Rgb8{171, 128, 247}; });
    // glTF +y with w = -1 (generated ones would be +x, w = +1): (0, 1, 0) is the project's +z.
    const std::vector<float> tangents = {0, 1, 0, -1, 0, 1, 0, -1, 0, 1, 0, -1, 0, 1, 0, -1};
    import_scene(mapped_quad({{"uri", "mr.png"}}, {{"uri", "n.png"}}, 0.0, tangents).write(dir / "m.gltf"), dir / "scene.json");
    const Scene s = load_scene(dir / "scene.json");
    const Mesh& mesh = s.objects[0].surface.mesh;
    ASSERT_EQ(mesh.material_tangents.size(), mesh.positions.size());
    for (const auto& t : mesh.material_tangents) {
        expect_vec(t.head<3>(), Vec3f(0, 0, 1), 1e-6f);
        EXPECT_EQ(t.w(), -1.0f);
    }
    // Without TANGENT: generated, along TEXCOORD_0's u (the project's +x), unmirrored.
    import_scene(mapped_quad({{"uri", "mr.png"}}, {{"uri", "n.png"}}, 0.0).write(dir / "g.gltf"), dir / "gen.json");
    const Scene g = load_scene(dir / "gen.json");
    for (const auto& t : g.objects[0].surface.mesh.material_tangents) {
        expect_vec(t.head<3>(), Vec3f(1, 0, 0), 1e-6f);
        EXPECT_EQ(t.w(), 1.0f);
    }
}
}  // namespace
}  // namespace slf
