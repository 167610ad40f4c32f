// The glTF export (slf/package/gltf_export.h, lightmap.h): the L1 projection recovers a field
// in its span, the view average is the cosine-weighted mean, gutters are filled, and an exported
// package re-reads in tinygltf and Assimp with its lightmap's mean and passes the Khronos
// glTF-Validator (tests/gltf/validate.mjs, installed by scripts/install-gltf-validator.sh).
#include "slf/compress/slfc_io.h"
#include "slf/core/image.h"
#include "slf/generate/spherical_harmonics.h"
#include "slf/package/gltf_export.h"
#include "slf/package/importer.h"
#include "slf/package/lightmap.h"
#include "slf/package/mesh_output.h"
#include "slf/package/precompute.h"
#include "slf/slf/image_output.h"
#include "slf/slf/provenance.h"

#include "test_util.h"

#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

namespace slf {
namespace {

namespace fs = std::filesystem;

// L(w) = a + b . w per channel: in the span of L1, recovered up to float rounding of the
// quadrature weights (relative 1e-5 of the field's scale).
constexpr double kShTolerance = 1e-5;
// The view average of a + b z is a + 2 b / 3 (integral of z^2 over the hemisphere / pi); the
// parabolic:8 quadrature of the cosine-weighted integral, exact per cell for constants, is
// within 0.5 % of it for the linear term (measured 0.1 %).
constexpr double kMeanTolerance = 5e-3;
// 8-bit sRGB codes of values scaled by the map's maximum: the mean over the valid texels of the
// decoded emissive texture is within 1 % of the lightmap's mean (half a code step near 0.05 of
// the maximum is about 2 % of the value; rounding errors average out over the texels), plus
// 2e-4 of the maximum absolute.
constexpr double kEmissiveRelTolerance = 0.01, kEmissiveAbsTolerance = 2e-4;
// A camera through the export and the importer: two float rotations and a quaternion.
constexpr float kCameraTolerance = 1e-5f;

TEST(Lightmap, L1ProjectionRecoversALinearField) {
    const DirectionSet set = DirectionSet::parabolic(8);
    const ViewProjection p(set);
    const double a[3] = {0.7, 0.2, 1.5}, bz[3] = {0.4, -0.1, 0.9}, bx[3] = {0.2, 0.0, -0.3}, by[3] = {-0.1, 0.05, 0.3};
    std::vector<float> values(set.size() * 3);
    for (std::size_t d = 0; d < set.size(); ++d) {
        const Vec3f w = set.direction(d);
        for (int ch = 0; ch < 3; ++ch) values[d * 3 + ch] = static_cast<float>(a[ch] + bx[ch] * w.x() + by[ch] * w.y() + bz[ch] * w.z());
    }
    float mean[3], c[12];
    p.project(values.data(), mean, c);
    const double k0 = 2 * std::sqrt(kPiD), k1 = std::sqrt(4 * kPiD / 3);  // 1 / Y_00, 1 / |Y_1m| factor
    for (int ch = 0; ch < 3; ++ch) {
        EXPECT_NEAR(c[0 * 3 + ch], a[ch] * k0, kShTolerance * 10) << ch;
        EXPECT_NEAR(c[1 * 3 + ch], -by[ch] * k1, kShTolerance * 10) << ch;  // Y_1-1 = -sqrt(3/4pi) y
        EXPECT_NEAR(c[2 * 3 + ch], bz[ch] * k1, kShTolerance * 10) << ch;
        EXPECT_NEAR(c[3 * 3 + ch], -bx[ch] * k1, kShTolerance * 10) << ch;  // Y_11 = -sqrt(3/4pi) x
        EXPECT_NEAR(mean[ch], a[ch] + 2 * bz[ch] / 3, kMeanTolerance * (std::abs(a[ch]) + std::abs(bz[ch]))) << ch;
        // Reconstruction at every view direction.
        for (std::size_t d = 0; d < set.size(); ++d) {
            double y[4];
            sh::evaluate(2, set.direction(d).cast<double>(), y);
            double l = 0;
            for (int i = 0; i < 4; ++i) l += c[i * 3 + ch] * y[i];
            EXPECT_NEAR(l, values[d * 3 + ch], 1e-4) << d;
        }
    }
    double total = 0;
    for (double w : p.mean_weights()) total += w;
    EXPECT_NEAR(total, 1.0, 1e-12);
}

// A one-cluster VQ .slfc whose mean layer is a + b z: bake_lightmap goes through the compress
// module's reconstruction and gives every valid texel the same projection; gutters are filled.
TEST(Lightmap, BakedFromACompressedSlfWithFilledGutters) {
    CompressedSlf c;
    c.method = CompressionMethod::Vq;
    c.map_side = 8;
    c.clusters = 1;
    c.components = 0;
    c.atlas_width = 8;
    c.atlas_height = 6;
    const DirectionSet set = c.directions();
    c.bases.resize(set.size() * 3);
    for (std::size_t d = 0; d < set.size(); ++d)
        for (int ch = 0; ch < 3; ++ch) c.bases[d * 3 + ch] = 0.5f + 0.25f * ch + 0.3f * set.direction(d).z();
    CompressedLevel lv;
    lv.width = 8, lv.height = 6;
    lv.cluster.assign(48, 0);
    lv.valid.assign(48, 0);
    for (int y = 1; y < 4; ++y)
        for (int x = 1; x < 4; ++x) lv.valid[y * 8 + x] = 1;  // a 3 x 3 chart; the rest gutter
    c.levels.push_back(lv);
    const BakedLightmap raw = bake_lightmap(c, 0, false);
    EXPECT_EQ(raw.mean[0], 0.0f);  // invalid texel, unfilled
    const BakedLightmap lm = bake_lightmap(c, 0, true);
    const double expected = 0.5 + 0.3 * 2 / 3;
    EXPECT_NEAR(lm.mean_average().x(), expected, kMeanTolerance * 0.8);
    EXPECT_NEAR(lm.mean_max(), expected + 0.5, kMeanTolerance * 1.3);
    for (std::size_t t = 0; t < 48; ++t) {  // a constant chart fills every texel with its value
        EXPECT_NEAR(lm.mean[t * 3], lm.mean[(1 * 8 + 1) * 3], 1e-6) << t;
        EXPECT_NEAR(lm.sh[(t * 4 + 2) * 3 + 1], lm.sh[((1 * 8 + 1) * 4 + 2) * 3 + 1], 1e-6) << t;
    }
}

TEST(Lightmap, FillLeavesValidTexelsAndStaysInTheirRange) {
    const int w = 37, h = 23;  // odd sizes: the pyramid's ceil halving
    std::vector<std::uint8_t> valid(w * h, 0);
    std::vector<float> data(w * h, -1.0f);
    for (int y = 3; y < 9; ++y)
        for (int x = 2; x < 12; ++x) valid[y * w + x] = 1, data[y * w + x] = static_cast<float>(x);
    for (int y = 15; y < 20; ++y)
        for (int x = 25; x < 33; ++x) valid[y * w + x] = 1, data[y * w + x] = 20.0f + y;
    const std::vector<float> before = data;
    fill_invalid_texels(data.data(), 1, w, h, valid);
    for (int t = 0; t < w * h; ++t) {
        if (valid[t]) EXPECT_EQ(data[t], before[t]);
        else EXPECT_TRUE(data[t] >= 2.0f && data[t] <= 39.0f) << t << " " << data[t];
    }
    EXPECT_NEAR(data[3 * w + 1], 2.0f, 1e-6);  // one ring out: the neighbours' mean
}

constexpr const char* kScene = R"({"version": 1,
 "objects": [
   {"name": "ball", "builtin": "sphere", "transform": {"translate": [0, 0, 0.5], "scale": 0.3},
    "material": {"diffuse": 0.6}, "atlas_size": 16},
   {"name": "floor", "quad": {"corner": [-1, -1, 0], "edge_u": [2, 0, 0], "edge_v": [0, 2, 0]},
    "material": {"diffuse": [0.5, 0.4, 0.3]}, "atlas_size": 16},
   {"name": "blocker", "quad": {"corner": [0.5, 0.5, 0.2], "edge_u": [0.2, 0, 0], "edge_v": [0, 0.2, 0]}, "slf": false}],
 "lights": [{"name": "lamp", "corner": [-0.2, -0.2, 1.95], "edge_u": [0, 0.4, 0], "edge_v": [0.4, 0, 0], "radiance": 8}],
 "cameras": [{"name": "front", "position": [0.5, -3, 1.2], "look_at": [0, 0, 0.5], "up": [0, 0, 1], "fov_deg": 40,
              "width": 320, "height": 240}]})";

fs::path make_package(const fs::path& dir) {
    std::ofstream(dir / "scene.json") << kScene;
    PrecomputeOptions o;
    o.spp = 1;
    precompute_scene(load_scene(dir / "scene.json"), dir / "room.slfscene", o);
    return dir / "room.slfscene";
}

double srgb_decode(int code) {
    const double s = code / 255.0;
    return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}

int run_validator(const fs::path& file, const fs::path& dir) {
    const std::string cmd = "node " + std::string(SLF_SOURCE_DIR) + "/tests/gltf/validate.mjs " + file.string() + " > " +
                            (dir / "validator.txt").string() + " 2>&1";
    const int raw = std::system(cmd.c_str());
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(GltfExport, PackageReReadsInTinygltfAndAssimpAndValidates) {
    const fs::path dir = test::scratch_dir();
    const fs::path pkg = make_package(dir);
    const PackageManifest m = read_package(pkg);
    const fs::path glb = dir / "room.glb";
    const GltfExportReport r = export_package_gltf(m, glb);
    ASSERT_EQ(r.objects.size(), 2u);
    EXPECT_EQ(r.emitters, 2u);  // the blocker and the lamp
    EXPECT_TRUE(test::temporaries(dir).empty());

    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, glb.string())) << err;
    EXPECT_EQ(model.nodes.size(), 5u);  // 4 meshes and the camera
    EXPECT_EQ(r.cameras, 1u);
    ASSERT_EQ(model.cameras.size(), 1u);
    EXPECT_EQ(model.cameras[0].type, "perspective");
    EXPECT_NEAR(model.cameras[0].perspective.yfov, 40 * kPiD / 180, 1e-6);
    EXPECT_NEAR(model.cameras[0].perspective.aspectRatio, 320.0 / 240.0, 1e-6);
    EXPECT_EQ(model.meshes.size(), 4u);
    std::size_t primitives = 0;
    for (const auto& mesh : model.meshes) primitives += mesh.primitives.size();
    EXPECT_EQ(primitives, 4u);
    EXPECT_NE(std::find(model.extensionsUsed.begin(), model.extensionsUsed.end(), kDirectionalLightmapExtension),
              model.extensionsUsed.end());
    EXPECT_TRUE(model.extensionsRequired.empty());
    for (std::size_t i = 0; i < r.objects.size(); ++i) {
        const auto& prim = model.meshes[i].primitives.at(0);
        ASSERT_TRUE(prim.attributes.count("TEXCOORD_1")) << i;
        ASSERT_TRUE(prim.attributes.count("TANGENT")) << i;
        const auto& mat = model.materials.at(prim.material);
        EXPECT_EQ(mat.pbrMetallicRoughness.baseColorFactor[0], 0.0);
        ASSERT_GE(mat.emissiveTexture.index, 0);
        EXPECT_EQ(mat.emissiveTexture.texCoord, 1);
        double strength = 1;
        if (mat.extensions.count("KHR_materials_emissive_strength"))
            strength = mat.extensions.at("KHR_materials_emissive_strength").Get("emissiveStrength").GetNumberAsDouble();
        const double scale = strength * mat.emissiveFactor[0];
        EXPECT_NEAR(scale, r.objects[i].lightmap_max, 1e-6 * r.objects[i].lightmap_max);
        const auto& ext = mat.extensions.at(kDirectionalLightmapExtension);
        EXPECT_EQ(ext.Get("coefficients").ArrayLen(), 4u);
        // The emissive texture's mean over the valid texels against the lightmap's mean.
        const auto& img = model.images.at(model.textures.at(mat.emissiveTexture.index).source);
        const BakedLightmap lm = bake_lightmap(read_slfc(m.objects[i].slfc));
        ASSERT_EQ(img.width, lm.width);
        ASSERT_EQ(img.height, lm.height);
        ASSERT_GE(img.component, 3);
        double sum[3] = {0, 0, 0};
        std::size_t count = 0;
        for (std::size_t t = 0; t < lm.valid.size(); ++t) {
            if (!lm.valid[t]) continue;
            for (int ch = 0; ch < 3; ++ch) sum[ch] += srgb_decode(img.image[t * img.component + ch]) * scale;
            ++count;
        }
        for (int ch = 0; ch < 3; ++ch) {
            const double expected = r.objects[i].lightmap_mean[ch];
            EXPECT_NEAR(sum[ch] / count, expected, kEmissiveRelTolerance * expected + kEmissiveAbsTolerance * scale)
                << r.objects[i].name << " channel " << ch;
        }
    }

    const aiScene* scene = aiImportFile(glb.c_str(), aiProcess_Triangulate);
    ASSERT_NE(scene, nullptr) << aiGetErrorString();
    EXPECT_EQ(scene->mNumMeshes, 4u);
    EXPECT_EQ(scene->mRootNode->mNumChildren, 5u);
    EXPECT_EQ(scene->mNumCameras, 1u);
    for (unsigned i = 0; i < 2; ++i) {
        EXPECT_TRUE(scene->mMeshes[i]->HasTextureCoords(1)) << i;
        EXPECT_EQ(scene->mMeshes[i]->mNumFaces, r.objects[i].triangles) << i;
    }
    aiReleaseImport(scene);

    if (std::getenv("SLF_SKIP_GLTF_VALIDATOR")) GTEST_SKIP() << "SLF_SKIP_GLTF_VALIDATOR set";
    const int status = run_validator(glb, dir);
    const std::string report = slurp(dir / "validator.txt");
    EXPECT_EQ(status, 0) << report;
    EXPECT_NE(report.find("errors 0 "), std::string::npos) << report;
}

// The package's camera read back by the project's own importer (glTF +y up -> the scene's +z up):
// the same position, view direction and field of view, `up` orthogonalised against the view in
// the plane of the original up, the aspect ratio kept (1280 x 960 for 320 x 240).
TEST(GltfExport, CamerasReadBackByTheImporterAsTheyWere) {
    const fs::path dir = test::scratch_dir();
    const fs::path pkg = make_package(dir);
    const PackageManifest m = read_package(pkg);
    ASSERT_EQ(m.cameras.size(), 1u);
    const SceneCamera& c = m.cameras[0];
    export_package_gltf(m, dir / "room.glb");
    const ImportedScene s = read_gltf(dir / "room.glb");
    ASSERT_EQ(s.cameras.size(), 1u);
    const SceneCamera& back = s.cameras[0];
    EXPECT_EQ(back.name, "front");
    EXPECT_LT((back.position - c.position).norm(), kCameraTolerance);
    const Vec3f forward = (c.look_at - c.position).normalized(), forward_back = (back.look_at - back.position).normalized();
    EXPECT_LT((forward_back - forward).norm(), kCameraTolerance);
    const Vec3f up_expected = (c.up - forward * forward.dot(c.up)).normalized();
    EXPECT_LT((back.up.normalized() - up_expected).norm(), kCameraTolerance);
    EXPECT_NEAR(back.fov_deg, c.fov_deg, 1e-4);
    EXPECT_EQ(back.width, 1280);
    EXPECT_EQ(back.height, 960);
    // Looking straight down with up along the view: a valid rotation all the same.
    SceneCamera down;
    down.position = Vec3f(0, 0, 3);
    down.look_at = Vec3f(0, 0, 0);
    down.up = Vec3f(0, 0, 1);
    const GltfCameraPose pose = gltf_camera_pose(down);
    const Eigen::Quaternionf q(pose.rotation[3], pose.rotation[0], pose.rotation[1], pose.rotation[2]);
    EXPECT_NEAR(q.norm(), 1.0f, 1e-6f);
    EXPECT_LT((q * Vec3f(0, 0, -1) - Vec3f(0, -1, 0)).norm(), kCameraTolerance);  // glTF -y: the scene's -z
}

TEST(GltfExport, GltfWithSideFilesAndTheCommandLine) {
    const fs::path dir = test::scratch_dir();
    const fs::path pkg = make_package(dir);
    auto r = test::run_slf("export-gltf " + pkg.string() + " -o " + (dir / "room.gltf").string() + " --json", dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("\"emitters\": 2"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("\"cameras\": 1"), std::string::npos) << r.out;
    EXPECT_TRUE(fs::exists(dir / "room.bin"));
    EXPECT_TRUE(fs::exists(dir / "room_ball_lightmap.png"));
    EXPECT_TRUE(fs::exists(dir / "room_floor_sh3.png"));
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    ASSERT_TRUE(loader.LoadASCIIFromFile(&model, &err, &warn, (dir / "room.gltf").string())) << err;
    EXPECT_EQ(model.images.size(), 10u);  // per object: lightmap + 4 coefficient images
    // One .slfc on its mesh, without the directional part.
    const PackageManifest m = read_package(pkg);
    r = test::run_slf("export-gltf " + m.objects[0].slfc.string() + " --mesh " + m.objects[0].mesh.string() + " --no-directional -o " +
                          (dir / "ball.glb").string(),
                      dir);
    ASSERT_EQ(r.status, 0) << r.err;
    tinygltf::Model ball;
    ASSERT_TRUE(loader.LoadBinaryFromFile(&ball, &err, &warn, (dir / "ball.glb").string())) << err;
    EXPECT_EQ(ball.nodes.size(), 1u);
    EXPECT_EQ(ball.images.size(), 1u);
    if (std::getenv("SLF_SKIP_GLTF_VALIDATOR")) GTEST_SKIP() << "SLF_SKIP_GLTF_VALIDATOR set";
    EXPECT_EQ(run_validator(dir / "room.gltf", dir), 0) << slurp(dir / "validator.txt");
    EXPECT_EQ(run_validator(dir / "ball.glb", dir), 0) << slurp(dir / "validator.txt");
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// HDR outputs by extension (slf/slf/image_output.h): OpenEXR and Radiance RGBE by signature, and
// meshes (slf/package/mesh_output.h): OBJ, glTF and GLB.
TEST(ImageOutput, HdrByExtension) {
    const std::filesystem::path dir = test::scratch_dir();
    RgbaImage img;
    img.width = 4, img.height = 3;
    img.rgba.assign(4 * 3 * 4, 2.5f);
    write_image(dir / "a.exr", img);
    write_image(dir / "a.hdr", img);
    EXPECT_EQ(read_rgba_exr(dir / "a.exr").rgba.at(5), 2.5f);
    std::ifstream hdr(dir / "a.hdr", std::ios::binary);
    std::string magic(10, '\0');
    hdr.read(magic.data(), 10);
    EXPECT_EQ(magic, "#?RADIANCE");
    EXPECT_NE(test::error_of([&] { write_image(dir / "a.png", img); }).find("HDR"), std::string::npos);
    EXPECT_FALSE(std::filesystem::exists(dir / "a.png"));
}

TEST(MeshOutput, GlbFollowsTheExtension) {
    const std::filesystem::path dir = test::scratch_dir();
    TriangleMesh t = triangle_mesh_of(make_quad_mesh(Vec3f::Zero(), Vec3f(1, 0, 0), Vec3f(0, 1, 0)));
    write_mesh(dir / "q.glb", t, "quad");
    write_mesh(dir / "q.gltf", t, "quad");
    write_mesh(dir / "q.obj", t, "quad");
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, (dir / "q.glb").string())) << err;
    ASSERT_EQ(model.meshes.size(), 1u);
    EXPECT_TRUE(model.meshes[0].primitives[0].attributes.count("TEXCOORD_1"));
    // +z up is written as glTF's +y up: the quad's normal (0, 0, 1) is glTF's (0, 1, 0).
    const auto& normals = model.accessors[static_cast<std::size_t>(model.meshes[0].primitives[0].attributes.at("NORMAL"))];
    EXPECT_EQ(normals.count, 4u);
    // Loading converts back to +z up: the same mesh, exactly (the rotation only permutes and
    // negates coordinates), so its hash survives the round trip.
    const Mesh back = load_mesh(dir / "q.glb");
    EXPECT_NEAR(back.face_normal(0).z(), 1.0f, 1e-6f);
    ASSERT_EQ(back.positions.size(), t.positions.size());
    for (std::size_t v = 0; v < t.positions.size(); ++v) EXPECT_EQ(back.positions[v], t.positions[v]) << v;
    EXPECT_EQ(mesh_hash(back.positions, back.uvs, back.triangles), mesh_hash(t.positions, t.uvs, t.triangles));
    EXPECT_TRUE(std::filesystem::exists(dir / "q.bin"));
    EXPECT_EQ(load_mesh(dir / "q.obj").triangles.size(), 2u);
    EXPECT_NE(test::error_of([&] { write_mesh(dir / "q.stl", t); }).find(".obj, .gltf or .glb"), std::string::npos);
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// slf --version lists the libraries; --help shows every option's default.
TEST(Cli, VersionAndHelpDefaults) {
    const std::filesystem::path dir = test::scratch_dir();
    auto r = test::run_slf("--version", dir);
    ASSERT_EQ(r.status, 0) << r.err;
    for (const char* s : {"slf ", "Embree 3.", "OpenEXR 3.", "Eigen 3.", "oneTBB ", "OpenBLAS ", "CLI11 "})
        EXPECT_NE(r.out.find(s), std::string::npos) << s << " in " << r.out;
    EXPECT_EQ(r.out.find("GL "), std::string::npos);  // only with --gl
    r = test::run_slf("render --help", dir);
    EXPECT_NE(r.out.find("--tonemap TEXT=neutral"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("--size TEXT=1920x1080"), std::string::npos) << r.out;
    r = test::run_slf("scene import --help", dir);
    EXPECT_NE(r.out.find("=32"), std::string::npos) << r.out;  // --texel-density
    r = test::run_slf("export --help", dir);
    EXPECT_NE(r.out.find("--dilate"), std::string::npos) << r.out;
}

// slf export --dilate: texels outside the charts (alpha 0) hold chart values, chart texels are kept.
TEST(Cli, ExportDilateFillsTheGutters) {
    const std::filesystem::path dir = test::scratch_dir();
    auto r = test::run_slf("synth --size 24 --directions parabolic:2 -o " + (dir / "s.exr").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    ASSERT_EQ(test::run_slf("export " + (dir / "s.exr").string() + " -o " + (dir / "plain").string(), dir).status, 0);
    r = test::run_slf("export " + (dir / "s.exr").string() + " --dilate -o " + (dir / "dilated").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const RgbaImage plain = read_rgba_exr(dir / "plain" / "view_000.exr"), dilated = read_rgba_exr(dir / "dilated" / "view_000.exr");
    std::size_t gutter = 0, filled = 0;
    for (std::size_t p = 0; p < plain.rgba.size() / 4; ++p) {
        EXPECT_EQ(plain.rgba[p * 4 + 3], dilated.rgba[p * 4 + 3]);
        if (plain.rgba[p * 4 + 3] > 0) {
            EXPECT_EQ(plain.rgba[p * 4], dilated.rgba[p * 4]);
        } else {
            ++gutter;
            EXPECT_EQ(plain.rgba[p * 4], 0.0f);
            if (dilated.rgba[p * 4] > 0) ++filled;
        }
    }
    EXPECT_GT(gutter, 0u);
    EXPECT_EQ(filled, gutter);  // the synthetic SLF is positive everywhere on its charts
}

}  // namespace
}  // namespace slf
