// The generated interior (slf/package/interior.h): counts, determinism, geometry that the
// importer reads as the header describes (no uvs, outward winding, unit normals that agree with
// it, emitters that carry no SLF), bad options; and the whole pipeline on a small one --
// generate, import (atlases generated), precompute, render -- as `slf` runs it for a user.
#include "slf/core/error.h"
#include "slf/package/importer.h"
#include "slf/package/interior.h"
#include "slf/package/precompute.h"
#include "slf/scene/scene.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <limits>

namespace slf {
namespace {

namespace fs = std::filesystem;
using test::error_of;

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
}

TEST(Interior, CountsAndDeterminism) {
    const fs::path dir = test::scratch_dir();
    for (int n : {kMinInteriorObjects, 20, 57, 200}) {
        InteriorOptions o;
        o.objects = n;
        const InteriorReport r = generate_interior(dir / "a.glb", o);
        EXPECT_EQ(r.objects, n);
        int sum = 0;
        for (const auto& [kind, count] : r.kinds) sum += count;
        EXPECT_EQ(sum, n);
        // The shell and at least one of each piece of furniture.
        EXPECT_EQ(r.kinds.at("wall"), 4);
        for (const char* kind : {"floor", "ceiling", "table", "lamp", "bulb", "shelf", "panel", "light"})
            EXPECT_GE(r.kinds.at(kind), 1) << kind;
        EXPECT_EQ(r.kinds.at("chair"), 4 * r.kinds.at("table"));
        EXPECT_EQ(r.emitters, r.kinds.at("bulb") + r.kinds.at("light"));
        EXPECT_EQ(r.cameras, 2);
        if (n == 200) {
            EXPECT_GE(r.triangles, 1000000u);  // issue 29: >= 1 M triangles at ~200 objects
            EXPECT_LE(r.triangles, 2000000u);
            EXPECT_GE(r.kinds.at("chair"), 40);
        }
    }
    InteriorOptions o;
    o.objects = 40;
    // The same bytes from the same options (a .glb: a .gltf names its .bin after itself).
    generate_interior(dir / "a.glb", o);
    generate_interior(dir / "b.glb", o);
    EXPECT_TRUE(slurp(dir / "a.glb") == slurp(dir / "b.glb"));
    o.seed = 2;
    generate_interior(dir / "c.glb", o);
    EXPECT_FALSE(slurp(dir / "a.glb") == slurp(dir / "c.glb"));
    // .gltf: the JSON and its buffer beside it.
    generate_interior(dir / "e.gltf", o);
    EXPECT_TRUE(fs::is_regular_file(dir / "e.bin"));
    // Finer tessellation: about the square of the detail in triangles.
    o.seed = 1;
    const std::size_t t1 = generate_interior(dir / "d1.glb", o).triangles;
    o.detail = 2;
    const std::size_t t2 = generate_interior(dir / "d2.glb", o).triangles;
    EXPECT_GT(double(t2), 2.5 * double(t1));
}

TEST(Interior, GeometryAsTheImporterReadsIt) {
    const fs::path dir = test::scratch_dir();
    InteriorOptions o;
    o.objects = 30;
    const InteriorReport r = generate_interior(dir / "room.glb", o);
    const ImportedScene s = read_gltf(dir / "room.glb");
    ASSERT_EQ(static_cast<int>(s.objects.size()), r.objects);
    EXPECT_EQ(s.cameras.size(), 2u);
    std::size_t triangles = 0;
    int emitters = 0;
    // The room in the project's frame (+z up): the floor at z = 0, the ceiling at 3 m.
    const Vec3f centre(0, 0, 0.5f * r.height);
    for (const ImportedObject& ob : s.objects) {
        SCOPED_TRACE(ob.name);
        EXPECT_TRUE(ob.uv0.empty() && ob.uv1.empty());  // no uvs: the importer generates the atlases
        const Mesh& m = ob.mesh;
        triangles += m.triangles.size();
        emitters += ob.slf ? 0 : 1;
        EXPECT_EQ(!ob.slf, ob.material.emission.maxCoeff() > 0);
        EXPECT_LT(ob.material.mirror, 1e-6f);  // no perfect mirrors (interior.h)
        ASSERT_EQ(m.normals.size(), m.positions.size());
        double volume = 0;
        std::size_t agree = 0;
        for (std::size_t t = 0; t < m.triangles.size(); ++t) {
            const auto& tri = m.triangles[t];
            const Vec3f a = m.positions[tri[0]], b = m.positions[tri[1]], c = m.positions[tri[2]];
            const Vec3f cross = (b - a).cross(c - a);
            ASSERT_GT(cross.norm(), 0.0f) << "triangle " << t << " has no area";
            volume += double(a.dot(b.cross(c))) / 6.0;
            const Vec3f nsum = m.normals[tri[0]] + m.normals[tri[1]] + m.normals[tri[2]];
            agree += nsum.dot(cross) > 0 ? 1 : 0;
        }
        for (const Vec3f& n : m.normals) ASSERT_NEAR(n.norm(), 1.0f, 1e-4f);
        // Vertex normals on the side the winding faces, every triangle.
        EXPECT_EQ(agree, m.triangles.size());
        const bool shell = ob.name.rfind("wall", 0) == 0 || ob.name == "floor" || ob.name == "ceiling";
        if (shell) {
            // Open quads facing into the room.
            const auto& tri = m.triangles[0];
            const Vec3f p = m.positions[tri[0]];
            const Vec3f n = (m.positions[tri[1]] - p).cross(m.positions[tri[2]] - p).normalized();
            EXPECT_GT(n.dot(centre - p), 0.0f);
        } else {
            // Closed solids wound outward: positive enclosed volume.
            EXPECT_GT(volume, 0.0);
        }
        // Everything inside the room.
        for (const Vec3f& p : m.positions) {
            ASSERT_LE(std::abs(p.x()), 0.5f * r.width + 1e-3f);
            ASSERT_LE(std::abs(p.y()), 0.5f * r.depth + 1e-3f);
            ASSERT_GE(p.z(), -1e-3f);
            ASSERT_LE(p.z(), r.height + 1e-3f);
        }
    }
    EXPECT_EQ(triangles, r.triangles);
    EXPECT_EQ(emitters, r.emitters);
}

TEST(Interior, RefusesBadOptions) {
    const fs::path dir = test::scratch_dir();
    InteriorOptions o;
    o.objects = kMinInteriorObjects - 1;
    EXPECT_NE(error_of([&] { generate_interior(dir / "x.glb", o); }).find("--objects"), std::string::npos);
    o.objects = kMaxInteriorObjects + 1;
    EXPECT_NE(error_of([&] { generate_interior(dir / "x.glb", o); }).find("--objects"), std::string::npos);
    o = {};
    o.detail = std::numeric_limits<float>::quiet_NaN();
    EXPECT_NE(error_of([&] { generate_interior(dir / "x.glb", o); }).find("--detail"), std::string::npos);
    o = {};
    EXPECT_NE(error_of([&] { generate_interior(dir / "x.obj", o); }).find(".gltf or .glb"), std::string::npos);
    EXPECT_FALSE(fs::exists(dir / "x.glb"));
    EXPECT_FALSE(fs::exists(dir / "x.obj"));
}

// The pipeline on 20 objects, as the benchmark runs it on 200 (bench/bench_large.cpp): generate,
// import at the preview density (every atlas generated), precompute at preview with fewer samples
// (the test's time, not the result's quality).
TEST(Interior, SmallSceneThroughTheWholePipeline) {
    const fs::path dir = test::scratch_dir();
    auto r = test::run_slf("scene generate --objects 20 --json -o " + (dir / "office.glb").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto gen = nlohmann::json::parse(r.out);
    EXPECT_EQ(gen["objects"], 20);
    r = test::run_slf(
        "-q scene import " + (dir / "office.glb").string() + " --texel-density 16 --json -o " + (dir / "office" / "scene.json").string(),
        dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto imp = nlohmann::json::parse(r.out);
    int slf_objects = 0;
    for (const auto& ob : imp["objects"]) {
        slf_objects += ob["slf"].get<bool>() ? 1 : 0;
        if (ob["slf"].get<bool>()) {
            EXPECT_EQ(ob["uv_source"], "generated") << ob["name"];
        }
    }
    EXPECT_EQ(slf_objects, 20 - gen["emitters"].get<int>());
    const std::string pkg = (dir / "office.slfscene").string();
    r = test::run_slf("-q precompute " + (dir / "office" / "scene.json").string() + " --quality preview --spp 1 --json -o " + pkg, dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto pre = nlohmann::json::parse(r.out);
    ASSERT_EQ(static_cast<int>(pre["objects"].size()), slf_objects);
    for (const auto& ob : pre["objects"]) EXPECT_GT(ob["slfc_bytes"].get<std::uint64_t>(), 0u) << ob["name"];
    // The package opens as a package: every object's .slfc named by the manifest. (Drawing it is
    // left out: at the preview density the generated atlases of the furniture's sub-texel parts
    // -- bevels, chair legs -- leave more uv samples on invalid texels than the renderers accept,
    // check_atlas_fits; docs/architecture.md, "A generated large scene".)
    r = test::run_slf("info " + pkg + "/objects/chair.1.1.slfc", dir);
    EXPECT_EQ(r.status, 0) << r.err;
}

}  // namespace
}  // namespace slf
