// Whole scenes: the `objects` key, one-object views, the precompute job into a scene package,
// resuming, the per-object swap, rendering a package, and bad input.
#include "slf/compress/slfc_io.h"
#include "slf/core/colour.h"
#include "slf/core/error.h"
#include "slf/core/files.h"
#include "slf/core/image.h"
#include "slf/package/precompute.h"
#include "slf/scene/albedo_atlas.h"
#include "slf/scene/atlas.h"
#include "slf/scene/builtin.h"
#include "slf/slf/exr_io.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <fstream>
#include <functional>
#include <iterator>
#include <thread>

#include <spawn.h>
#include <sys/wait.h>

extern char** environ;

namespace slf {
namespace {

namespace fs = std::filesystem;
using test::error_of;

constexpr const char* kTwoObjects = R"({"version": 1,
 "objects": [
   {"name": "ball", "builtin": "sphere", "transform": {"translate": [0, 0, 0.5], "scale": 0.3},
    "material": {"diffuse": 0.6}, "atlas_size": 24},
   {"name": "room", "box": {"min": [-1, -1, 0], "max": [1, 1, 2], "inward": true,
    "faces": {"+z": {"diffuse": 0.8}, "-y": null}}, "material": {"diffuse": [0.5, 0.4, 0.3]}},
   {"name": "blocker", "quad": {"corner": [0.5, 0.5, 0.2], "edge_u": [0.2, 0, 0], "edge_v": [0, 0.2, 0]}, "slf": false}],
 "lights": [{"name": "lamp", "corner": [-0.2, -0.2, 1.95], "edge_u": [0, 0.4, 0], "edge_v": [0.4, 0, 0], "radiance": 8}],
 "cameras": [{"name": "inside", "position": [0, -0.9, 1.0], "look_at": [0, 0, 0.5], "fov_deg": 60, "width": 64, "height": 48}]})";

fs::path write_scene(const fs::path& dir, const std::string& text) {
    const fs::path p = dir / "scene.json";
    std::ofstream(p) << text;
    return p;
}

TEST(Objects, ManyObjectsBoxFacesAndSurfacesThatOnlyLight) {
    const Scene s = parse_scene(kTwoObjects, "two.json", ".");
    ASSERT_EQ(s.objects.size(), 6u);  // the ball and five faces of the box (-y left out)
    EXPECT_EQ(s.objects[0].surface.name, "ball");
    EXPECT_EQ(s.objects[0].atlas_size, 24);
    EXPECT_EQ(s.objects[1].surface.name, "room-x");
    EXPECT_EQ(s.object.name, "ball");
    ASSERT_EQ(s.surfaces.size(), 1u);
    EXPECT_EQ(s.surfaces[0].name, "blocker");
    EXPECT_EQ(s.object_index("room+z"), 5u - 0u);
    EXPECT_FLOAT_EQ(s.objects[s.object_index("room+z")].surface.material.diffuse.x(), 0.8f);
    // The one-object view: the object, and every other object among the surfaces.
    const Scene one = s.for_object(2);
    EXPECT_EQ(one.object.name, s.objects[2].surface.name);
    EXPECT_EQ(one.surfaces.size(), 5u + 1u);
    EXPECT_NE(one.digest(), s.for_object(3).digest());
    EXPECT_NE(error_of([&] { (void)s.object_index("sofa"); }).find("room+x"), std::string::npos);
}

TEST(Objects, TheSingleObjectKeyStaysValid) {
    const Scene s = builtin_scene("cushion-box");
    ASSERT_EQ(s.objects.size(), 1u);
    EXPECT_EQ(s.objects[0].surface.name, "cushion");
    EXPECT_EQ(builtin_scene("cushion-room").objects.size(), 12u);
}

TEST(Objects, BadInputNamesTheEntry) {
    EXPECT_NE(error_of([] { parse_scene(R"({"surfaces": []})", "s.json", "."); }).find("'object' or 'objects'"), std::string::npos);
    const std::string dup = R"({"objects": [{"name": "a", "builtin": "sphere"}, {"name": "a", "builtin": "sphere"}]})";
    const std::string e = error_of([&] { parse_scene(dup, "s.json", "."); });
    EXPECT_NE(e.find("/objects/1/name"), std::string::npos) << e;
    EXPECT_NE(e.find("unique object name"), std::string::npos) << e;
    EXPECT_NE(error_of([] { parse_scene(R"({"objects": [{"builtin": "sphere", "slf": 1}]})", "s.json", "."); }).find("/objects/0/slf"),
              std::string::npos);
    EXPECT_NE(
        error_of([] { parse_scene(R"({"objects": [{"builtin": "sphere", "slf": false}]})", "s.json", "."); }).find("at least one object"),
        std::string::npos);
    EXPECT_NE(error_of([] {
                  parse_scene(R"({"objects": [{"builtin": "sphere", "atlas_size": 1}]})", "s.json", ".");
              }).find("/objects/0/atlas_size"),
              std::string::npos);
}

TEST(Objects, AtlasSideFollowsTheTexelDensity) {
    const Mesh quad = make_quad_mesh(Vec3f::Zero(), Vec3f(3, 0, 0), Vec3f(0, 3, 0));
    EXPECT_EQ(atlas_side_for(quad, 16), 64);              // 48 texels: the nearest power of two in log scale
    EXPECT_EQ(atlas_side_for(quad, 10), 32);              // 30 texels
    EXPECT_EQ(atlas_side_for(quad, 1), 16);               // the minimum
    EXPECT_EQ(atlas_side_for(quad, 1e4f, 16, 512), 512);  // the maximum
}

TEST(Precompute, WritesAPackageThatResumesAndSwapsOneObject) {
    const fs::path dir = test::scratch_dir();
    const Scene scene = load_scene(write_scene(dir, kTwoObjects));
    PrecomputeOptions o;
    o.spp = 2;
    const fs::path out = dir / "two.slfscene";
    const PrecomputeReport r = precompute_scene(scene, out, o);
    ASSERT_EQ(r.objects.size(), 6u);
    EXPECT_FALSE(fs::exists(dir / ".two.slfscene.partial"));
    const PackageManifest m = read_package(out);
    ASSERT_EQ(m.objects.size(), 6u);
    EXPECT_EQ(m.surfaces.size(), 1u);
    EXPECT_EQ(m.lights.size(), 1u);
    ASSERT_EQ(m.cameras.size(), 1u);
    EXPECT_EQ(m.cameras[0].name, "inside");
    for (const auto& ob : m.objects) {
        const CompressedSlf c = read_slfc(ob.slfc);
        EXPECT_EQ(c.levels.at(0).width, ob.atlas_size) << ob.name;
        EXPECT_GT(ob.slfc_bytes, 0u);
    }
    EXPECT_EQ(m.objects[0].atlas_size, 24);  // the per-object override
    EXPECT_EQ(m.objects[1].atlas_size, 32);  // 2 m faces at 16 texels per metre: 32

    // The same settings again: every object is found finished in the partial folder of a killed
    // run (simulated by renaming the package back), and the result is identical.
    const std::uint64_t bytes0 = fs::file_size(m.objects[3].slfc);
    fs::rename(out, dir / ".two.slfscene.partial");
    const PrecomputeReport again = precompute_scene(scene, out, o);
    for (const auto& ob : again.objects) EXPECT_TRUE(ob.resumed) << ob.name;
    EXPECT_EQ(fs::file_size(read_package(out).objects[3].slfc), bytes0);

    // An object without a BTF has no cached incoming SLF: the swap says so.
    const std::string e = error_of([&] { swap_package_object(out, "ball", dir / "none.btf.exr", 1, o); });
    EXPECT_NE(e.find("analytic material"), std::string::npos) << e;
}

TEST(Precompute, BtfObjectsGoThroughTheIncomingBakeAndSwap) {
    const fs::path dir = test::scratch_dir();
    auto r = test::run_slf("btf make lambert:0.5 --size 2 --directions ubo81 -o " + (dir / "a.btf.exr").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    r = test::run_slf("btf make lambert:0.9 --size 2 --directions ubo81 -o " + (dir / "b.btf.exr").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const std::string text = R"({"objects": [{"name": "ball", "builtin": "sphere", "btf": "a.btf.exr", "atlas_size": 16},
       {"name": "floor", "quad": {"corner": [-2, -2, -1], "edge_u": [4, 0, 0], "edge_v": [0, 4, 0]}, "atlas_size": 8}],
       "environment": {"radiance": 1}})";
    const Scene scene = load_scene(write_scene(dir, text));
    PrecomputeOptions o;
    o.spp = 2;
    const fs::path out = dir / "b.slfscene";
    const PrecomputeReport rep = precompute_scene(scene, out, o);
    EXPECT_EQ(rep.objects[0].route, "btf");
    EXPECT_EQ(rep.objects[1].route, "reference");
    const PackageManifest m = read_package(out);
    ASSERT_FALSE(m.objects[0].incoming.empty());
    const CompressedSlf before = read_slfc(m.objects[0].slfc);
    // Provenance: the cached Li is incoming, the .slfc outgoing with its BTF, and both name the
    // mesh the package holds (its OBJ read back hashes the same).
    const Provenance li = read_slf_exr_info(m.objects[0].incoming).provenance;
    EXPECT_EQ(li.kind, SlfKind::Incoming);
    const Mesh ball = load_mesh(m.objects[0].mesh);
    EXPECT_EQ(li.mesh_hash, mesh_hash(ball.positions, ball.uvs, ball.triangles));
    EXPECT_EQ(before.provenance.kind, SlfKind::Outgoing);
    EXPECT_EQ(before.provenance.mesh_hash, li.mesh_hash);
    EXPECT_EQ(before.provenance.scene_hash, li.scene_hash);
    EXPECT_EQ(fs::path(before.provenance.btf).filename(), "a.btf.exr");
    EXPECT_EQ(before.provenance.source_directions, read_slf_exr_info(m.objects[0].incoming).directions.name());
    EXPECT_EQ(before.provenance.tool, "slf precompute");
    swap_package_object(out, "ball", dir / "b.btf.exr", 1, o);
    const PackageManifest after = read_package(out);
    EXPECT_EQ(after.objects[0].btf.filename(), "b.btf.exr");
    const CompressedSlf swapped = read_slfc(after.objects[0].slfc);
    EXPECT_EQ(fs::path(swapped.provenance.btf).filename(), "b.btf.exr");
    EXPECT_EQ(swapped.provenance.tool, "slf swap");
    EXPECT_EQ(swapped.provenance.mesh_hash, li.mesh_hash);
    // Albedo 0.9 against 0.5 under the same Li: the mean outgoing radiance grows by 0.9 / 0.5
    // (within the compression error of either file).
    auto mean_of = [](const CompressedSlf& c) {
        const SurfaceLightField lo = c.decompress(0);
        double sum = 0;
        std::size_t n = 0;
        for (std::size_t t = 0; t < lo.texel_count(); ++t)
            if (lo.valid(t))
                for (std::size_t d = 0; d < lo.direction_count(); ++d) sum += lo.radiance(t, d).mean(), ++n;
        return sum / static_cast<double>(n);
    };
    EXPECT_NEAR(mean_of(swapped) / mean_of(before), 0.9 / 0.5, 0.02);
}

// A designer's mesh without lightmap uvs (an OBJ with positions only): the object is marked
// needs_atlas at load, the per-object bake refuses it, precompute generates its atlas.
TEST(Precompute, GeneratesTheAtlasOfAMeshWithoutUvs) {
    const fs::path dir = test::scratch_dir();
    {
        std::ofstream obj(dir / "box.obj");
        const float v[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
        for (const auto& p : v) obj << "v " << p[0] - 0.5f << " " << p[1] - 0.5f << " " << p[2] << "\n";
        const int f[12][3] = {{1, 3, 2}, {1, 4, 3}, {5, 6, 7}, {5, 7, 8}, {1, 2, 6}, {1, 6, 5},
                              {2, 3, 7}, {2, 7, 6}, {3, 4, 8}, {3, 8, 7}, {4, 1, 5}, {4, 5, 8}};
        for (const auto& t : f) obj << "f " << t[0] << " " << t[1] << " " << t[2] << "\n";
    }
    const std::string text = R"({"objects": [{"name": "crate", "mesh": "box.obj"}],
        "surfaces": [{"name": "floor", "quad": {"corner": [-3, -3, 0], "edge_u": [6, 0, 0], "edge_v": [0, 6, 0]}}],
        "environment": {"radiance": 1}})";
    const fs::path scene_file = write_scene(dir, text);
    const Scene scene = load_scene(scene_file);
    ASSERT_EQ(scene.objects.size(), 1u);
    EXPECT_TRUE(scene.objects[0].needs_atlas);
    auto r = test::run_slf("bake incoming " + scene_file.string() + " --quick -o " + (dir / "li.exr").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("slf precompute generates it"), std::string::npos) << r.err;
    PrecomputeOptions o;
    o.spp = 1;
    const PrecomputeReport rep = precompute_scene(scene, dir / "crate.slfscene", o);
    ASSERT_EQ(rep.objects.size(), 1u);
    const PackageManifest m = read_package(dir / "crate.slfscene");
    const Mesh mesh = load_mesh(m.objects[0].mesh);
    ASSERT_TRUE(mesh.has_uvs());
    EXPECT_NO_THROW(validate_atlas(mesh, "generated"));
    const CompressedSlf c = read_slfc(m.objects[0].slfc);
    EXPECT_EQ(c.levels.at(0).width, m.objects[0].atlas_size);
}

// A coarse checker (4 x 4 atlas texels a square, albedo 0.013 and 0.72) in a furnace: each texel
// reflects its own albedo. The denoiser, guided by the texel albedo, does not blur the squares into
// each other (unguided, the dark squares came out several times too bright: the edges between
// squares passed for noise).
TEST(Precompute, DenoisesATexturedObjectWithinItsTexturesSquares) {
    const fs::path dir = test::scratch_dir();
    {
        Image8 img(64, 64);
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x) img.at(x, y) = (x / 16 + y / 16) % 2 ? Rgb8{220, 220, 220} : Rgb8{30, 30, 30};
        write_png(dir / "squares.png", img);
    }
    const std::string text = R"({"objects": [
        {"name": "quad", "quad": {"corner": [0, 0, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0]}, "atlas_size": 16,
         "material": {"diffuse": 1, "diffuse_texture": {"file": "squares.png"}}}],
        "environment": {"radiance": 1}})";
    const Scene scene = load_scene(write_scene(dir, text));
    PrecomputeOptions o;
    o.spp = 8;
    const PrecomputeReport r = precompute_scene(scene, dir / "sq.slfscene", o);
    ASSERT_EQ(r.objects.size(), 1u);
    const PackageObject q = read_package(dir / "sq.slfscene").objects.at(0);
    ASSERT_FALSE(q.albedo_detail.empty());
    const std::vector<Vec3f> albedo = albedo_at_atlas(read_albedo_png(q.albedo_detail), 16, 16);
    const SurfaceLightField lo = read_slfc(q.slfc).decompress();
    double dark = 0, bright = 0;
    int n_dark = 0, n_bright = 0;
    for (std::size_t t = 0; t < lo.texel_count(); ++t) {
        if (!lo.valid(t)) continue;
        double m = 0;
        for (std::size_t d = 0; d < lo.direction_count(); ++d) m += luminance(lo.radiance(t, d));
        const double ratio = m / double(lo.direction_count()) / luminance(albedo[t]);
        (luminance(albedo[t]) < 0.1f ? (dark += ratio, ++n_dark) : (bright += ratio, ++n_bright));
    }
    ASSERT_GT(n_dark, 50);
    ASSERT_GT(n_bright, 50);
    // 8 spp per direction over 64 directions, denoised: the view means within a few per cent.
    EXPECT_NEAR(dark / n_dark, 1.0, 0.1);
    EXPECT_NEAR(bright / n_bright, 1.0, 0.05);
    EXPECT_LT(r.objects[0].relative_noise, 0.2);  // the estimate is of the noise, not the squares
}

// A textured quad alone in a uniform environment of radiance 1 reflects its albedo (a furnace):
// its .slfc is the radiance as before (the texture's mean), and the albedo detail atlas is written
// beside it at the texture's density; `slf render` reads it.
TEST(Precompute, WritesTheAlbedoDetailOfATexturedObject) {
    const fs::path dir = test::scratch_dir();
    {
        Image8 img(64, 64);
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x) img.at(x, y) = (x / 2 + y / 2) % 2 ? Rgb8{230, 200, 60} : Rgb8{40, 60, 120};
        write_png(dir / "checker.png", img);
    }
    const std::string text = R"({"objects": [
        {"name": "quad", "quad": {"corner": [0, 0, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0]}, "atlas_size": 8,
         "material": {"diffuse": 1, "diffuse_texture": {"file": "checker.png"}}},
        {"name": "plain", "quad": {"corner": [2, 0, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0]}, "atlas_size": 8,
         "material": {"diffuse": 0.5}}],
        "cameras": [{"name": "top", "position": [1.5, 0.5, 2.5], "look_at": [1.5, 0.5, 0], "up": [0, 1, 0], "fov_deg": 60,
                     "width": 64, "height": 48}],
        "environment": {"radiance": 1}})";
    const Scene scene = load_scene(write_scene(dir, text));
    PrecomputeOptions o;
    o.spp = 8;
    const fs::path out = dir / "tex.slfscene";
    const PrecomputeReport r = precompute_scene(scene, out, o);
    const PackageManifest m = read_package(out);
    ASSERT_EQ(m.objects.size(), 2u);
    const PackageObject& q = m.objects[0];
    ASSERT_FALSE(q.albedo_detail.empty());
    EXPECT_TRUE(m.objects[1].albedo_detail.empty());  // untextured: the .slfc is the radiance
    EXPECT_EQ(q.albedo_side, 64);                     // 64^2 texels over the 8^2 atlas
    EXPECT_EQ(r.objects[0].albedo_side, 64);
    const AlbedoAtlas a = read_albedo_png(q.albedo_detail);
    EXPECT_EQ(a.side, 64);
    EXPECT_EQ(q.albedo_gpu_bytes, albedo_chain_gpu_bytes(albedo_mip_chain(a)));
    // The checker's two colours both appear at detail resolution (2 x 2 atlas texels per cell).
    EXPECT_GT((a.texel(10, 10) - a.texel(12, 10)).norm(), 0.3f);
    auto mean = [](const SurfaceLightField& s) {
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        std::size_t n = 0;
        for (std::size_t t = 0; t < s.texel_count(); ++t)
            if (s.valid(t))
                for (std::size_t d = 0; d < s.direction_count(); ++d, ++n)
                    for (int c = 0; c < 3; ++c) sum[c] += s.texel(t)[d * 3 + static_cast<std::size_t>(c)];
        return Eigen::Vector3d(sum / double(n));
    };
    Eigen::Vector3d albedo_mean = Eigen::Vector3d::Zero();
    for (int y = 0; y < a.side; ++y)
        for (int x = 0; x < a.side; ++x) albedo_mean += a.texel(x, y).cast<double>() / double(a.side * a.side);
    const Eigen::Vector3d lit = mean(read_slfc(q.slfc).decompress());
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(lit[c] / albedo_mean[c], 1.0, 0.05) << c;  // the radiance
    const Eigen::Vector3d plain = mean(read_slfc(m.objects[1].slfc).decompress());
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(plain[c], 0.5, 0.05) << c;  // the radiance
    // Resumed: the objects found finished, the albedo atlas written again, the same.
    fs::rename(out, dir / ".tex.slfscene.partial");
    const PrecomputeReport again = precompute_scene(scene, out, o);
    for (const auto& ob : again.objects) EXPECT_TRUE(ob.resumed) << ob.name;
    EXPECT_EQ(read_albedo_png(read_package(out).objects[0].albedo_detail).srgb_rgb, a.srgb_rgb);
    {  // --albedo-max-side: the detail atlas capped (32^2 over the 8^2 atlas instead of 64^2), the
       // objects precomputed again (their texel albedo comes from it); out of range: exit 2
        PrecomputeOptions capped = o;
        capped.albedo_max_side = 32;
        const fs::path cap_out = dir / "capped.slfscene";
        const PrecomputeReport rc = precompute_scene(scene, cap_out, capped);
        const PackageObject cq = read_package(cap_out).objects.at(0);
        EXPECT_EQ(cq.albedo_side, 32);
        EXPECT_EQ(read_albedo_png(cq.albedo_detail).side, 32);
        EXPECT_EQ(cq.albedo_gpu_bytes, albedo_chain_gpu_bytes(albedo_mip_chain(read_albedo_png(cq.albedo_detail))));
        EXPECT_LT(cq.albedo_gpu_bytes, q.albedo_gpu_bytes / 3);
        EXPECT_EQ(rc.objects.at(0).albedo_side, 32);
        const auto bad = test::run_slf(
            "precompute " + (dir / "scene.json").string() + " -o " + (dir / "bad.slfscene").string() + " --albedo-max-side 0", dir);
        EXPECT_EQ(bad.status, 2);
        EXPECT_NE(bad.err.find("--albedo-max-side"), std::string::npos) << bad.err;
    }
    // The diffuse share beside it, at the SLF atlas's size: a Lambertian object's light is all
    // its Lambertian term (share 1); the untextured object has none.
    ASSERT_FALSE(q.diffuse_share.empty());
    EXPECT_TRUE(m.objects[1].diffuse_share.empty());
    EXPECT_EQ(read_package(out).objects[0].diffuse_share, q.diffuse_share);  // kept on resume
    {
        const RgbaImage share = read_rgba_exr(q.diffuse_share);
        ASSERT_EQ(share.width, 8);
        ASSERT_EQ(share.height, 8);
        for (std::size_t i = 0; i < share.rgba.size(); ++i)
            if (i % 4 != 3) {
                EXPECT_NEAR(share.rgba[i], 1.0f, 1e-3f) << i;
            }
    }
    // slf render multiplies by the albedo (full) or not (none); a broken albedo file is refused.
    auto rendered = test::run_slf("render " + out.string() + " --camera top -o " + (dir / "full.png").string(), dir);
    EXPECT_EQ(rendered.status, 0) << rendered.err;
    // export-gltf: the albedo atlas is the textured object's baseColorTexture (TEXCOORD_1) and
    // under SLFKIT_albedo_detail; the untextured object has neither.
    const auto exported = test::run_slf("export-gltf " + out.string() + " -o " + (dir / "tex.gltf").string(), dir);
    ASSERT_EQ(exported.status, 0) << exported.err;
    {
        std::ifstream in(dir / "tex.gltf");
        const nlohmann::json g = nlohmann::json::parse(in);
        const nlohmann::json& mq = g["materials"][0];
        ASSERT_TRUE(mq["pbrMetallicRoughness"].contains("baseColorTexture")) << mq.dump();
        EXPECT_EQ(mq["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"], 1);
        EXPECT_EQ(mq["extensions"]["SLFKIT_albedo_detail"]["side"], 64);
        EXPECT_FALSE(g["materials"][1]["pbrMetallicRoughness"].contains("baseColorTexture"));
        EXPECT_TRUE(fs::exists(dir / "tex_quad_albedo.png"));
    }
    {  // a diffuse share of another size than the SLF atlas is refused, naming the file
        RgbaImage small_share;
        small_share.width = small_share.height = 4;
        small_share.rgba.assign(4 * 16, 1.0f);
        write_rgba_exr(q.diffuse_share, small_share, ExrPixelType::Half);
        rendered = test::run_slf("render " + out.string() + " --camera top -o " + (dir / "bad.png").string(), dir);
        EXPECT_EQ(rendered.status, 2);
        EXPECT_NE(rendered.err.find("quad.share.exr"), std::string::npos) << rendered.err;
    }
    { std::ofstream(read_package(out).objects[0].albedo_detail, std::ios::trunc) << "not a png"; }
    rendered = test::run_slf("render " + out.string() + " --camera top -o " + (dir / "bad.png").string(), dir);
    EXPECT_EQ(rendered.status, 2);
    EXPECT_NE(rendered.err.find("quad.albedo.png"), std::string::npos) << rendered.err;
}

// A flat object with a mirror part becomes a planar mirror: its SLF without the mirror part, the
// manifest with its plane and mean reflected radiance; a curved one keeps the baked route. Under a
// uniform environment of radiance 1 (the sphere aside), the quad's Lambert part is
// (1 - m) diffuse = 0.2 and what it reflects is 1.
TEST(Precompute, FlatMirrorsBecomePlanarMirrors) {
    const fs::path dir = test::scratch_dir();
    const std::string text = R"({"objects": [
        {"name": "glass", "quad": {"corner": [0, 0, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0]}, "atlas_size": 8,
         "material": {"diffuse": 0.5, "mirror": 0.6}},
        {"name": "ball", "builtin": "sphere", "transform": {"translate": [4, 4, 3], "scale": 0.3}, "atlas_size": 8,
         "material": {"diffuse": 0.5, "mirror": 0.6}}],
        "cameras": [{"name": "top", "position": [0.5, -1.5, 1.5], "look_at": [0.5, 0.5, 0], "fov_deg": 60, "width": 64, "height": 48}],
        "environment": {"radiance": 1}})";
    const Scene scene = load_scene(write_scene(dir, text));
    PrecomputeOptions o;
    o.spp = 8;
    auto slf_mean = [](const fs::path& slfc) {
        const SurfaceLightField s = read_slfc(slfc).decompress();
        double sum = 0;
        std::size_t n = 0;
        for (std::size_t t = 0; t < s.texel_count(); ++t)
            if (s.valid(t))
                for (std::size_t d = 0; d < s.direction_count(); ++d, ++n) sum += s.texel(t)[d * 3 + 1];
        return sum / double(n);
    };
    const fs::path out = dir / "mirror.slfscene";
    const PrecomputeReport r = precompute_scene(scene, out, o);
    EXPECT_EQ(r.objects[0].mirror, "planar");
    EXPECT_EQ(r.objects[1].mirror, "probe");  // a sphere: a reflection probe
    const PackageManifest m = read_package(out);
    ASSERT_TRUE(m.objects[0].planar_mirror.has_value());
    EXPECT_FALSE(m.objects[1].planar_mirror.has_value());
    ASSERT_TRUE(m.objects[1].mirror_probe.has_value());
    EXPECT_NEAR((m.objects[1].mirror_probe->centre - Vec3f(4, 4, 3)).norm(), 0.0f, 0.02f);
    EXPECT_NEAR((m.objects[0].planar_mirror->plane - Vec4f(0, 0, 1, 0)).norm(), 0.0f, 1e-5f);
    // The reflected radiance: the environment, less the sphere's small solid angle (it shows 0.8).
    for (int c = 0; c < 3; ++c) {
        EXPECT_GT(m.objects[0].planar_mirror->mean_reflected[c], 0.95f) << c;
        EXPECT_LT(m.objects[0].planar_mirror->mean_reflected[c], 1.02f) << c;
    }
    EXPECT_NEAR(slf_mean(m.objects[0].slfc), 0.2, 0.01);  // the Lambert part alone
    // --mirrors baked: the mirror part in the SLF (0.2 + 0.6).
    PrecomputeOptions baked = o;
    baked.mirrors_at_render = false;
    const fs::path out_baked = dir / "baked.slfscene";
    precompute_scene(scene, out_baked, baked);
    const PackageManifest mb = read_package(out_baked);
    EXPECT_FALSE(mb.objects[0].planar_mirror.has_value());
    EXPECT_FALSE(mb.objects[1].mirror_probe.has_value());
    EXPECT_NEAR(slf_mean(mb.objects[0].slfc), 0.8, 0.03);
    // slf render: any depth 0 .. 8, nothing else.
    for (const char* depth : {"0", "2"}) {
        const auto rr = test::run_slf("render " + out.string() + " --camera top --reflections " + std::string(depth) + " -o " +
                                          (dir / fmt::format("d{}.png", depth)).string(),
                                      dir);
        if (rr.status != 0 && rr.err.find("EGL") != std::string::npos) SLF_SKIP_WITHOUT_GL(rr.err);
        EXPECT_EQ(rr.status, 0) << rr.err;
    }
    const auto deep = test::run_slf("render " + out.string() + " --camera top --reflections 9 -o " + (dir / "d9.png").string(), dir);
    EXPECT_EQ(deep.status, 2);
    EXPECT_FALSE(fs::exists(dir / "d9.png"));
    // A broken planar_mirror entry: one error naming the key.
    const std::string manifest_text = read_text_file(out / "scene.json");
    auto broken = [&](const std::function<void(nlohmann::json&)>& edit) {
        nlohmann::json j = nlohmann::json::parse(manifest_text);
        edit(j["objects"][0]);
        std::ofstream(out / "scene.json", std::ios::trunc) << j.dump();
        return error_of([&] { read_package(out); });
    };
    EXPECT_NE(broken([](nlohmann::json& e) {
                  e["planar_mirror"]["plane"] = {0, 0, 2, 0};
              }).find("planar_mirror/plane"),
              std::string::npos);
    EXPECT_NE(broken([](nlohmann::json& e) { e["planar_mirror"]["plane"] = {0, 0, 1}; }).find("planar_mirror/plane"), std::string::npos);
    EXPECT_NE(broken([](nlohmann::json& e) {
                  e["planar_mirror"]["mean_reflected"] = {-1, 0, 0};
              }).find("mean_reflected"),
              std::string::npos);
    EXPECT_NE(broken([](nlohmann::json& e) { e["material"]["mirror"] = 0; }).find("material/mirror"), std::string::npos);
    EXPECT_NE(broken([](nlohmann::json& e) { e["planar_mirror"] = 3; }).find("planar_mirror"), std::string::npos);
}

// A normal map reaches the package's SLF: a quad whose map tilts its normal under a directional
// light from +z (the only light) leaves the Lambert radiance albedo / pi cos(tilt) towards every
// view above the tilted normal's horizon, 0 below it (docs/conventions.md, "Normal maps").
TEST(Precompute, BakesANormalMappedObjectAndRefusesABadMap) {
    const fs::path dir = test::scratch_dir();
    Image8 img(4, 4, Rgb8{171, 128, 247});  // tilted towards the material tangent (+x here)
    write_png(dir / "tilt.png", img);
    const std::string text = R"({"objects": [
        {"name": "quad", "quad": {"corner": [0, 0, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0]}, "atlas_size": 8,
         "material": {"diffuse": 0.6, "normal_texture": {"file": "tilt.png"}}}],
        "lights": [{"type": "directional", "direction": [0, 0, -1], "irradiance": 1}]})";
    const Scene scene = load_scene(write_scene(dir, text));
    PrecomputeOptions o;
    o.spp = 4;
    precompute_scene(scene, dir / "n.slfscene", o);
    const SurfaceLightField lo = read_slfc(read_package(dir / "n.slfscene").objects.at(0).slfc).decompress();
    const Vec3f n = Vec3f((171 - 128) / 127.0f, 0, (247 - 128) / 127.0f).normalized();
    const float lit = 0.6f / kPi * n.z();
    // HALF storage (relative 2^-11) and local PCA of a field that is the same in every texel.
    constexpr float kTolerance = 2e-3f;
    std::size_t seen_lit = 0, seen_dark = 0;
    for (std::size_t t = 0; t < lo.texel_count(); ++t) {
        if (!lo.valid(t)) continue;
        for (std::size_t d = 0; d < lo.direction_count(); ++d) {
            const float c = lo.directions().direction(d).dot(n);
            if (std::abs(c) < 1e-3f) continue;  // on the horizon itself
            const float want = c > 0 ? lit : 0.0f;
            (c > 0 ? seen_lit : seen_dark) += 1;
            EXPECT_NEAR(lo.radiance(t, d).x(), want, kTolerance * lit) << t << " " << d;
        }
    }
    EXPECT_GT(seen_lit, 0u);
    EXPECT_GT(seen_dark, 0u);
    // A normal map that is not an image: exit 2 naming the material's entry and the file, no package.
    std::ofstream(dir / "bad.png") << "not pixels";
    std::string bad = text;
    bad.replace(bad.find("tilt.png"), 8, "bad.png");
    const auto r = test::run_slf("precompute " + write_scene(dir, bad).string() + " -o " + (dir / "bad.slfscene").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find("/objects/0/material/normal_texture"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("bad.png"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "bad.slfscene"));
}

TEST(PrecomputeCli, RendersAPackageAndRefusesBadInput) {
    const fs::path dir = test::scratch_dir();
    const fs::path scene = write_scene(dir, kTwoObjects);
    const std::string pkg = (dir / "room.slfscene").string();
    auto r = test::run_slf("precompute " + scene.string() + " --spp 2 --json -o " + pkg, dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("\"objects\""), std::string::npos);
    r = test::run_slf("render " + pkg + " --camera inside --size 64x48 --msaa 1 -o " + (dir / "room.png").string() + " --hdr " +
                          (dir / "room.exr").string(),
                      dir);
    if (r.status != 0 && r.err.find("EGL") != std::string::npos) SLF_SKIP_WITHOUT_GL(r.err);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(fs::exists(dir / "room.png"));
    r = test::run_slf("render " + pkg + " --camera sofa -o " + (dir / "x.png").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("inside"), std::string::npos) << r.err;
    r = test::run_slf("render " + pkg + " --gpu-budget 0.001 -o " + (dir / "y.png").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("largest"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "y.png"));
    // Bad scenes: exit 2, no package left behind.
    const std::string dup = R"({"objects": [{"name": "a", "builtin": "sphere"}, {"name": "a", "builtin": "sphere"}]})";
    r = test::run_slf("precompute " + write_scene(dir, dup).string() + " -o " + (dir / "dup.slfscene").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("error:"), std::string::npos);
    EXPECT_FALSE(fs::exists(dir / "dup.slfscene"));
    EXPECT_FALSE(fs::exists(dir / ".dup.slfscene.partial"));
    r = test::run_slf("precompute cushion-room --quality draft -o " + (dir / "q.slfscene").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("preview or final"), std::string::npos) << r.err;
}

// The environment map is copied into the package and drawn behind the objects with the path
// tracer's mapping: a map that is blue above the horizon and orange below shows blue at the top of
// a level view and orange at the bottom (HDR values, within HALF rounding and bilinear blur).
TEST(PrecomputeCli, DrawsTheEnvironmentMapBehindTheScene) {
    const fs::path dir = test::scratch_dir();
    RgbaImage sky;
    sky.width = 64, sky.height = 32, sky.has_alpha = true;
    sky.rgba.resize(64 * 32 * 4);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x) {
            float* p = &sky.rgba[(static_cast<size_t>(y) * 64 + x) * 4];
            const bool up = y < 16;
            p[0] = up ? 0.2f : 1.0f, p[1] = up ? 0.4f : 0.5f, p[2] = up ? 1.0f : 0.1f, p[3] = 1;
        }
    write_rgba_exr(dir / "sky.exr", sky, ExrPixelType::Float);
    const std::string text = R"({"objects": [{"name": "ball", "builtin": "sphere", "transform": {"scale": 0.2}, "atlas_size": 16}],
        "environment": {"map": "sky.exr", "scale": 2},
        "cameras": [{"name": "level", "position": [0, -3, 0], "look_at": [0, 0, 0], "fov_deg": 60}]})";
    const std::string pkg = (dir / "sky.slfscene").string();
    auto r = test::run_slf("precompute " + write_scene(dir, text).string() + " --spp 1 -o " + pkg, dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(fs::exists(dir / "sky.slfscene" / "environment.exr"));
    r = test::run_slf(
        "render " + pkg + " --camera level --size 64x48 --msaa 1 -o " + (dir / "s.png").string() + " --hdr " + (dir / "s.exr").string(),
        dir);
    if (r.status != 0 && r.err.find("EGL") != std::string::npos) SLF_SKIP_WITHOUT_GL(r.err);
    ASSERT_EQ(r.status, 0) << r.err;
    const RgbaImage img = read_rgba_exr(dir / "s.exr");
    auto px = [&](int x, int y) {
        return Vec3f(img.rgba[(static_cast<size_t>(y) * img.width + x) * 4], img.rgba[(static_cast<size_t>(y) * img.width + x) * 4 + 1],
                     img.rgba[(static_cast<size_t>(y) * img.width + x) * 4 + 2]);
    };
    EXPECT_NEAR(px(3, 2).z(), 2.0f, 0.02f);  // top left: sky, blue x scale 2
    EXPECT_NEAR(px(3, 2).x(), 0.4f, 0.01f);
    EXPECT_NEAR(px(60, 45).x(), 2.0f, 0.02f);  // bottom right: ground, orange x 2
    EXPECT_NEAR(px(60, 45).z(), 0.2f, 0.01f);
}

// Blender's orientation of an environment map and its turn about +z, the same in the path
// tracer and in the GPU background: a map whose four quarters of width are red, green, blue and
// white, seen along the horizon at azimuth 20 degrees. Blender maps that direction to u = 0.5 -
// 20 / 360 (the green quarter); turned by 90 degrees to u = 0.5 + 70 / 360 (the blue one). The
// mapping before (u = phi / 2 pi) showed red. Tolerances: HALF rounding of the images (the
// colours are 0 or 1; the path tracer's estimate of an escaping camera ray is exact).
TEST(PrecomputeCli, EnvironmentMapHasBlendersOrientationAndTurnsAboutZ) {
    const fs::path dir = test::scratch_dir();
    RgbaImage sky;
    sky.width = 64, sky.height = 32, sky.has_alpha = true;
    sky.rgba.resize(64 * 32 * 4);
    const Vec3f quarter[4] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x) {
            float* p = &sky.rgba[(static_cast<size_t>(y) * 64 + x) * 4];
            const Vec3f& c = quarter[x / 16];
            p[0] = c.x(), p[1] = c.y(), p[2] = c.z(), p[3] = 1;
        }
    write_rgba_exr(dir / "sky.exr", sky, ExrPixelType::Float);
    const float a = 20.0f * kPi / 180.0f;
    for (const float rotate : {0.0f, 90.0f}) {
        const std::string text = fmt::format(
            R"({{"objects": [{{"name": "ball", "builtin": "sphere", "transform": {{"scale": 0.2}}, "atlas_size": 16}}],
            "environment": {{"map": "sky.exr", "rotate_deg": {}}},
            "cameras": [{{"name": "east", "position": [0, -3, 0], "look_at": [{}, {}, 0], "fov_deg": 10, "width": 16, "height": 16}}]}})",
            rotate, std::cos(a), -3.0f + std::sin(a));
        const fs::path scene = write_scene(dir, text);
        const Vec3f expected = rotate == 0 ? quarter[1] : quarter[2];
        // The path tracer.
        const fs::path traced = dir / fmt::format("traced{}.exr", rotate);
        auto r = test::run_slf("bake image " + scene.string() + " --spp 1 --no-checkpoint -o " + traced.string(), dir);
        ASSERT_EQ(r.status, 0) << r.err;
        const RgbaImage t = read_rgba_exr(traced);
        const float* c = &t.rgba[(static_cast<size_t>(t.height / 2) * t.width + t.width / 2) * 4];
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(c[i], expected[i], 1e-3f) << "path tracer, rotate_deg " << rotate << ", channel " << i;
        // The GPU background of the package.
        const std::string pkg = (dir / fmt::format("east{}.slfscene", rotate)).string();
        r = test::run_slf("precompute " + scene.string() + " --spp 1 -o " + pkg, dir);
        ASSERT_EQ(r.status, 0) << r.err;
        const fs::path drawn = dir / fmt::format("drawn{}.exr", rotate);
        r = test::run_slf(
            "render " + pkg + " --camera east --size 16x16 --msaa 1 -o " + (dir / "d.png").string() + " --hdr " + drawn.string(), dir);
        if (r.status != 0 && r.err.find("EGL") != std::string::npos) SLF_SKIP_WITHOUT_GL(r.err);
        ASSERT_EQ(r.status, 0) << r.err;
        const RgbaImage g = read_rgba_exr(drawn);
        const float* d = &g.rgba[(static_cast<size_t>(g.height / 2) * g.width + g.width / 2) * 4];
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(d[i], expected[i], 1e-3f) << "GPU background, rotate_deg " << rotate << ", channel " << i;
    }
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

bool same_file_bytes(const fs::path& a, const fs::path& b) {
    std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(fa), {}) == std::string(std::istreambuf_iterator<char>(fb), {});
}

// slf precompute killed (SIGKILL) after its first objects: no package under the final name, and
// the rerun resumes (finished objects kept, a bake in progress from its checkpoint) to a package
// whose .slfc files are byte-identical to an uninterrupted run's.
TEST(PrecomputeCli, KilledRunResumesToIdenticalFiles) {
    const fs::path dir = test::scratch_dir();
    const fs::path scene = write_scene(dir, kTwoObjects);
    const std::string killed = (dir / "killed.slfscene").string(), fresh = (dir / "fresh.slfscene").string();
    std::vector<std::string> args = {SLF_BINARY, "--quiet", "precompute", scene.string(), "--spp", "8", "--threads", "1", "-o", killed};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    ASSERT_EQ(posix_spawn(&pid, SLF_BINARY, nullptr, nullptr, argv.data(), environ), 0);
    const fs::path partial = dir / ".killed.slfscene.partial" / "objects";
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    std::error_code ec;
    auto done_count = [&] {
        int n = 0;
        for (const auto& e : fs::directory_iterator(partial, ec))
            if (e.path().extension() == ".done") ++n;
        return n;
    };
    while (std::chrono::steady_clock::now() < deadline && done_count() < 2) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status)) << "precompute finished before it could be killed";
    EXPECT_FALSE(fs::exists(killed)) << "a killed precompute left a package under the final name";

    auto r = test::run_slf("precompute " + scene.string() + " --spp 8 --threads 1 --json -o " + killed, dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("\"resumed\": true"), std::string::npos) << r.out;
    r = test::run_slf("precompute " + scene.string() + " --spp 8 --threads 1 -o " + fresh, dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const PackageManifest a = read_package(killed), b = read_package(fresh);
    ASSERT_EQ(a.objects.size(), b.objects.size());
    for (size_t i = 0; i < a.objects.size(); ++i) EXPECT_TRUE(same_file_bytes(a.objects[i].slfc, b.objects[i].slfc)) << a.objects[i].name;
    EXPECT_FALSE(fs::exists(dir / ".killed.slfscene.partial"));
}

// slf precompute killed (SIGKILL) inside an object's compression, twice, at chosen fit iterations
// (SLF_KILL_AT, slf/core/fault_injection.h: a racing poll cannot hit a fit of milliseconds): the
// fit's checkpoint is left, no package under the final name, and the rerun resumes the fit to a
// package whose .slfc files are byte-identical to an uninterrupted run's.
TEST(PrecomputeCli, KilledDuringCompressionResumesToIdenticalFiles) {
    const fs::path dir = test::scratch_dir();
    const fs::path scene = write_scene(dir, kTwoObjects);
    const std::string killed = (dir / "killed.slfscene").string(), fresh = (dir / "fresh.slfscene").string();
    const std::string args = "precompute " + scene.string() + " --spp 8 --threads 1 -o ";
    const fs::path cache = dir / ".killed.slfscene.partial" / "cache";
    for (const char* at : {"compress-iteration:2", "compress-iteration:5"}) {
        ::setenv("SLF_KILL_AT", at, 1);
        auto r = test::run_slf(args + killed, dir);
        ::unsetenv("SLF_KILL_AT");
        ASSERT_EQ(r.status, 128 + SIGKILL) << at << ": " << r.err;
        EXPECT_FALSE(fs::exists(killed)) << "a killed precompute left a package under the final name";
        int checkpoints = 0;
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(cache, ec))
            if (e.path().string().ends_with(".slfc.ckpt")) ++checkpoints;
        EXPECT_EQ(checkpoints, 1) << at << ": the fit in progress keeps its checkpoint";
    }
    auto r = test::run_slf(args + killed + " --json", dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("\"resumed\": true"), std::string::npos) << r.out;
    r = test::run_slf(args + fresh, dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const PackageManifest a = read_package(killed), b = read_package(fresh);
    ASSERT_EQ(a.objects.size(), b.objects.size());
    for (size_t i = 0; i < a.objects.size(); ++i) EXPECT_TRUE(same_file_bytes(a.objects[i].slfc, b.objects[i].slfc)) << a.objects[i].name;
    EXPECT_FALSE(fs::exists(dir / ".killed.slfscene.partial"));
}

}  // namespace
}  // namespace slf
