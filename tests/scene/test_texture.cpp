// Material textures (slf/scene/texture.h) and textured materials in scene files: sRGB decode,
// bilinear filtering, wrap modes, KHR_texture_transform against hand-computed uvs, means, the
// albedo detail atlas, and every kind of bad texture file.
#include "slf/core/colour.h"
#include "slf/core/error.h"
#include "slf/core/image.h"
#include "slf/scene/albedo_atlas.h"
#include "slf/scene/scene.h"
#include "slf/scene/texture.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

namespace slf {
namespace {

namespace fs = std::filesystem;
using test::error_of;

constexpr float kTol = 1e-6f;

TextureImage image_of(int w, int h, const std::vector<Rgb8>& px, ColourSpace space) {
    std::vector<std::uint8_t> rgba;
    for (const auto& p : px) rgba.insert(rgba.end(), {p.r, p.g, p.b, 255});
    return TextureImage(w, h, std::move(rgba), space);
}

TEST(Texture, SrgbDecodeMatchesTheTransferFunction) {
    const TextureImage srgb = image_of(3, 1, {{0, 0, 0}, {128, 128, 128}, {255, 255, 255}}, ColourSpace::Srgb);
    EXPECT_FLOAT_EQ(srgb.texel(0, 0).x(), 0.0f);
    // IEC 61966-2-1: ((128/255 + 0.055) / 1.055)^2.4 = 0.2158605
    EXPECT_NEAR(srgb.texel(1, 0).x(), 0.2158605f, 1e-6f);
    EXPECT_FLOAT_EQ(srgb.texel(2, 0).x(), 1.0f);
    const TextureImage lin = image_of(3, 1, {{0, 0, 0}, {128, 128, 128}, {255, 255, 255}}, ColourSpace::Linear);
    EXPECT_NEAR(lin.texel(1, 0).x(), 128.0f / 255.0f, kTol);
    // Low values are on the linear segment: 10/255 / 12.92.
    const TextureImage low = image_of(1, 1, {{10, 10, 10}}, ColourSpace::Srgb);
    EXPECT_NEAR(low.texel(0, 0).x(), 10.0f / 255.0f / 12.92f, kTol);
}

TEST(Texture, CheckerMeanIsTheMeanOfItsDecodedTexels) {
    std::vector<Rgb8> px;
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) px.push_back((x + y) % 2 ? Rgb8{255, 255, 255} : Rgb8{64, 64, 64});
    const TextureImage t = image_of(8, 8, px, ColourSpace::Srgb);
    EXPECT_NEAR(t.mean().x(), 0.5f * (1.0f + srgb_to_linear(64.0f / 255.0f)), 1e-6f);
}

TEST(Texture, BilinearFilteringBetweenTexelCentres) {
    const TextureImage t = image_of(2, 1, {{0, 0, 0}, {255, 255, 255}}, ColourSpace::Linear);
    // Texel centres at u = 0.25 and 0.75; halfway: 0.5. Clamp: beyond the centres the edge value.
    EXPECT_NEAR(sample_bilinear(t, {0.5f, 0.5f}, WrapMode::ClampToEdge, WrapMode::ClampToEdge).x(), 0.5f, kTol);
    EXPECT_NEAR(sample_bilinear(t, {0.25f, 0.5f}, WrapMode::ClampToEdge, WrapMode::ClampToEdge).x(), 0.0f, kTol);
    EXPECT_NEAR(sample_bilinear(t, {0.375f, 0.5f}, WrapMode::ClampToEdge, WrapMode::ClampToEdge).x(), 0.25f, kTol);
    EXPECT_NEAR(sample_bilinear(t, {0.0f, 0.5f}, WrapMode::ClampToEdge, WrapMode::ClampToEdge).x(), 0.0f, kTol);
    // Repeat: at u = 0 the left neighbour is the last texel: halfway between them.
    EXPECT_NEAR(sample_bilinear(t, {0.0f, 0.5f}, WrapMode::Repeat, WrapMode::Repeat).x(), 0.5f, kTol);
    // Mirrored repeat: at u = 0 the neighbour across the edge is the first texel itself.
    EXPECT_NEAR(sample_bilinear(t, {0.0f, 0.5f}, WrapMode::MirroredRepeat, WrapMode::MirroredRepeat).x(), 0.0f, kTol);
}

TEST(Texture, WrapModesFollowGl) {
    // n = 4: repeat ... 2 3 | 0 1 2 3 | 0 1; mirror ... 1 0 | 0 1 2 3 | 3 2 1 0 | 0 1; clamp 0 .. 3.
    EXPECT_EQ(wrap_index(-1, 4, WrapMode::Repeat), 3);
    EXPECT_EQ(wrap_index(5, 4, WrapMode::Repeat), 1);
    EXPECT_EQ(wrap_index(-9, 4, WrapMode::Repeat), 3);
    EXPECT_EQ(wrap_index(-1, 4, WrapMode::MirroredRepeat), 0);
    EXPECT_EQ(wrap_index(-2, 4, WrapMode::MirroredRepeat), 1);
    EXPECT_EQ(wrap_index(4, 4, WrapMode::MirroredRepeat), 3);
    EXPECT_EQ(wrap_index(7, 4, WrapMode::MirroredRepeat), 0);
    EXPECT_EQ(wrap_index(8, 4, WrapMode::MirroredRepeat), 0);
    EXPECT_EQ(wrap_index(-5, 4, WrapMode::ClampToEdge), 0);
    EXPECT_EQ(wrap_index(9, 4, WrapMode::ClampToEdge), 3);
    // A repeated texture one period on is the same texture.
    const TextureImage t = image_of(2, 2, {{10, 20, 30}, {200, 100, 0}, {0, 255, 0}, {90, 90, 90}}, ColourSpace::Srgb);
    for (float u : {0.1f, 0.37f, 0.8f})
        for (float v : {0.2f, 0.6f}) {
            const Vec3f a = sample_bilinear(t, {u, v}, WrapMode::Repeat, WrapMode::Repeat);
            const Vec3f b = sample_bilinear(t, {u + 3, v - 2}, WrapMode::Repeat, WrapMode::Repeat);
            EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-5f);
        }
}

TEST(Texture, KhrTextureTransformAgainstHandComputedUvs) {
    UvTransform x;
    x.offset = Vec2f(0.5f, -0.25f);
    x.rotation = kPi / 2;
    x.scale = Vec2f(2, 3);
    // uv' = T R S uv, R = [[cos, sin], [-sin, cos]]: (0.1, 0.2) -> S (0.2, 0.6) -> R (0.6, -0.2) -> T (1.1, -0.45).
    const Vec2f out = x.apply(Vec2f(0.1f, 0.2f));
    EXPECT_NEAR(out.x(), 1.1f, 1e-6f);
    EXPECT_NEAR(out.y(), -0.45f, 1e-6f);
    // The KHR_texture_transform spec's example: offset [0, 1], scale [0.5, 0.5], rotation 0 maps
    // (1, 1) to (0.5, 1.5).
    UvTransform y;
    y.offset = Vec2f(0, 1);
    y.scale = Vec2f(0.5f, 0.5f);
    EXPECT_NEAR(y.apply(Vec2f(1, 1)).x(), 0.5f, kTol);
    EXPECT_NEAR(y.apply(Vec2f(1, 1)).y(), 1.5f, kTol);
    // A material texture reads its image at the transformed uv.
    MaterialTexture m;
    m.image = std::make_shared<const TextureImage>(image_of(2, 1, {{0, 0, 0}, {255, 255, 255}}, ColourSpace::Linear));
    m.wrap_s = m.wrap_t = WrapMode::ClampToEdge;
    m.transform.offset = Vec2f(0.5f, 0);
    m.factor = Vec3f(0.5f, 1, 2);
    const Vec3f e = m.evaluate(Vec2f(0.25f, 0.5f));  // reads u = 0.75: white
    EXPECT_NEAR(e.x(), 0.5f, kTol);
    EXPECT_NEAR(e.z(), 2.0f, kTol);
}

fs::path write_checker(const fs::path& path, int n, Rgb8 a, Rgb8 b) {
    Image8 img(n, n);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) img.at(x, y) = (x + y) % 2 ? a : b;
    write_png(path, img);
    return path;
}

std::string quad_scene(const std::string& material) {
    return R"({"objects": [{"name": "floor", "quad": {"corner": [0, 0, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0]},
               "material": )" +
           material + "}]}";
}

TEST(Texture, SceneMaterialsKeepTexturesAndTheirMeans) {
    const fs::path dir = test::scratch_dir();
    write_checker(dir / "checker.png", 4, {255, 255, 255}, {0, 0, 0});
    const Scene s = parse_scene(
        quad_scene(R"({"diffuse": [0.8, 0.5, 1], "diffuse_texture": {"file": "checker.png", "wrap": ["clamp", "mirror"],
                      "transform": {"offset": [0.5, 0], "rotation": 0.1, "scale": 4}}})"),
        "t.json", dir);
    const SurfaceMaterial& m = s.objects[0].surface.material;
    ASSERT_TRUE(m.diffuse_texture);
    EXPECT_EQ(m.diffuse_texture->wrap_s, WrapMode::ClampToEdge);
    EXPECT_EQ(m.diffuse_texture->wrap_t, WrapMode::MirroredRepeat);
    EXPECT_FLOAT_EQ(m.diffuse_texture->transform.scale.y(), 4.0f);
    EXPECT_FLOAT_EQ(m.diffuse_texture->transform.rotation, 0.1f);
    // diffuse = factor x the image mean (0.5: half white, half black).
    EXPECT_NEAR(m.diffuse.x(), 0.4f, 1e-6f);
    EXPECT_NEAR(m.diffuse.y(), 0.25f, 1e-6f);
    // A quad's material uvs are its uvs.
    EXPECT_EQ(s.objects[0].surface.mesh.material_uvs, s.objects[0].surface.mesh.uvs);
    // Textured scenes differ in their digest from the untextured scene of the same mean.
    const Scene plain = parse_scene(quad_scene(R"({"diffuse": [0.4, 0.25, 0.5]})"), "p.json", dir);
    EXPECT_NE(s.digest(), plain.digest());
}

TEST(Texture, BadTextureFilesAreRefusedNamingTheMaterialAndTheFile) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "notes.png") << "these are not pixels";
    std::ofstream(dir / "empty.png");
    write_png(dir / "huge.png", Image8(kMaxTextureSide + 1, 1));
    fs::create_directories(dir / "folder.png");
    struct Case {
        std::string file, expect;
    } cases[] = {{"missing.png", "no such file"},
                 {"notes.png", "an image"},
                 {"empty.png", "an empty file"},
                 {"huge.png", "too large"},
                 {"folder.png", "not a regular file"}};
    for (const auto& c : cases) {
        const std::string e = error_of(
            [&] { parse_scene(quad_scene(R"({"diffuse_texture": {"file": ")" + c.file + R"("}})"), "t.json", dir); });
        EXPECT_NE(e.find("/objects/0/material/diffuse_texture"), std::string::npos) << e;
        EXPECT_NE(e.find(c.file), std::string::npos) << e;
        EXPECT_NE(e.find(c.expect), std::string::npos) << e;
    }
    EXPECT_NE(error_of([&] {
                  parse_scene(quad_scene(R"({"diffuse_texture": {"file": "x.png", "wrap": "tile"}})"), "t.json", dir);
              }).find("'repeat', 'clamp' or 'mirror'"),
              std::string::npos);
}

TEST(Texture, NormalMapsDecodeWith128AsZero) {
    const TextureImage n = image_of(3, 1, {{0, 0, 0}, {128, 128, 128}, {255, 255, 255}}, ColourSpace::Normal);
    EXPECT_EQ(n.texel(0, 0), Vec3f::Constant(-1));  // (0 - 128) / 127 clamped
    EXPECT_EQ(n.texel(1, 0), Vec3f::Zero());        // exactly: a flat map is flat
    EXPECT_EQ(n.texel(2, 0), Vec3f::Ones());
    // The lerp-form filter reproduces a constant region exactly, and interpolates as the other.
    const TextureImage c = image_of(2, 2, {{37, 128, 200}, {37, 128, 200}, {37, 128, 200}, {37, 128, 200}}, ColourSpace::Linear);
    for (const Vec2f& uv : {Vec2f(0.1f, 0.3f), Vec2f(0.77f, 0.52f), Vec2f(-3.3f, 9.1f)})
        EXPECT_EQ(sample_bilinear_exact(c, uv, WrapMode::Repeat, WrapMode::Repeat), c.texel(0, 0));
    const TextureImage g = image_of(2, 1, {{0, 0, 0}, {255, 255, 255}}, ColourSpace::Linear);
    const Vec2f uv(0.6f, 0.5f);
    EXPECT_NEAR(sample_bilinear_exact(g, uv, WrapMode::ClampToEdge, WrapMode::ClampToEdge).x(),
                sample_bilinear(g, uv, WrapMode::ClampToEdge, WrapMode::ClampToEdge).x(), 1e-6f);
}

// Tangents of the material uvs on a known quad (glTF's uv convention, v down the image): an
// unmirrored mapping (image up = +y on the quad) gives tangent +x and w = +1, a mirrored one -1.
TEST(Texture, MaterialTangentsOfAKnownQuad) {
    Mesh m = make_quad_mesh(Vec3f::Zero(), Vec3f::UnitX(), Vec3f::UnitY());  // faces +z
    m.material_uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};                       // v = 1 - y: the image upright on the quad
    compute_material_tangents(m);
    ASSERT_EQ(m.material_tangents.size(), 4u);
    for (const auto& t : m.material_tangents) {
        EXPECT_NEAR((t.head<3>() - Vec3f::UnitX()).norm(), 0.0f, kTol);
        EXPECT_EQ(t.w(), 1.0f);
    }
    m.material_uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};  // v = y: the image upside down (mirrored)
    compute_material_tangents(m);
    for (const auto& t : m.material_tangents) {
        EXPECT_NEAR((t.head<3>() - Vec3f::UnitX()).norm(), 0.0f, kTol);
        EXPECT_EQ(t.w(), -1.0f);
    }
    // Turned by 90 degrees and stretched: u along +y.
    m.material_uvs = {{0, 0}, {0, 3}, {2, 3}, {2, 0}};  // u = 2 y, v = 3 x
    compute_material_tangents(m);
    for (const auto& t : m.material_tangents) {
        EXPECT_NEAR((t.head<3>() - Vec3f::UnitY()).norm(), 0.0f, kTol);
        // n x t = z x y = -x; -dp/dv = -x (v grows with x): unmirrored.
        EXPECT_EQ(t.w(), 1.0f);
    }
    // A mirroring transform flips the bitangent's side with the mesh.
    Transform flip;
    flip.linear = Eigen::Vector3f(-1, 1, 1).asDiagonal();
    transform_mesh(m, flip);
    for (const auto& t : m.material_tangents) EXPECT_EQ(t.w(), -1.0f);
}

TEST(Texture, SceneMaterialMapsAndTheirMeans) {
    const fs::path dir = test::scratch_dir();
    write_checker(dir / "mr.png", 2, {0, 255, 255}, {0, 0, 0});  // metallic and roughness 1 or 0: means 0.5
    write_checker(dir / "n.png", 2, {128, 128, 255}, {128, 128, 255});
    const Scene s = parse_scene(quad_scene(R"({"diffuse": [0.8, 0.5, 1], "metallic_roughness_texture": {"file": "mr.png", "metallic": 0.5,
                      "roughness": 0.8, "wrap": "clamp"}, "normal_texture": {"file": "n.png", "scale": 0.25}})"),
                                "t.json", dir);
    const SurfaceMaterial& m = s.objects[0].surface.material;
    ASSERT_TRUE(m.metallic_roughness_texture && m.normal_texture);
    EXPECT_EQ(m.metallic_roughness_texture->factor, Vec3f(1, 0.8f, 0.5f));
    EXPECT_EQ(m.metallic_roughness_texture->image->colour_space(), ColourSpace::Linear);
    EXPECT_EQ(m.metallic_roughness_texture->wrap_s, WrapMode::ClampToEdge);
    EXPECT_EQ(m.normal_texture->factor, Vec3f(0.25f, 0.25f, 1));
    EXPECT_EQ(m.normal_texture->image->colour_space(), ColourSpace::Normal);
    EXPECT_EQ(m.base_colour, Vec3f(0.8f, 0.5f, 1));
    // The untextured view: the lobes of the means (metallic 0.25, perceptual roughness 0.4).
    const MetallicRoughnessLobes l = metallic_roughness_lobes(Vec3f(0.8f, 0.5f, 1), 0.25f, 0.4f);
    EXPECT_NEAR((m.diffuse - l.diffuse).norm(), 0.0f, kTol);
    EXPECT_NEAR(m.specular, l.specular, kTol);
    EXPECT_NEAR(m.roughness, 0.16f, kTol);
    const Mesh& mesh = s.objects[0].surface.mesh;
    EXPECT_EQ(mesh.material_tangents.size(), mesh.positions.size());
    // The lobes come from the texture: "specular" or "roughness" beside it is refused.
    for (const char* key : {"specular", "roughness"}) {
        const std::string e = error_of([&] {
            parse_scene(quad_scene(fmt::format(R"({{"{}": 0.5, "metallic_roughness_texture": {{"file": "mr.png"}}}})", key)), "t.json",
                        dir);
        });
        EXPECT_NE(e.find("/objects/0/material"), std::string::npos) << e;
        EXPECT_NE(e.find(key), std::string::npos) << e;
    }
    EXPECT_NE(error_of([&] {
                  parse_scene(quad_scene(R"({"normal_texture": {"file": "n.png", "colour_space": "srgb"}})"), "t.json", dir);
              }).find("colour_space"),
              std::string::npos);
    // Digests see the maps.
    const Scene plain = parse_scene(
        quad_scene(R"({"diffuse": [0.8, 0.5, 1], "metallic_roughness_texture": {"file": "mr.png", "metallic": 0.5,
                      "roughness": 0.8, "wrap": "clamp"}})"),
        "p.json", dir);
    EXPECT_NE(s.digest(), plain.digest());
}

TEST(Texture, BadMaterialMapsAreRefusedNamingTheMaterialAndTheFile) {
    const fs::path dir = test::scratch_dir();
    std::ofstream(dir / "notes.png") << "these are not pixels";
    write_png(dir / "huge.png", Image8(1, kMaxTextureSide + 1));
    struct Case {
        std::string file, expect;
    } cases[] = {{"missing.png", "no such file"}, {"notes.png", "an image"}, {"huge.png", "too large"}};
    for (const char* slot : {"metallic_roughness_texture", "normal_texture"})
        for (const auto& c : cases) {
            const std::string e = error_of(
                [&] { parse_scene(quad_scene(fmt::format(R"({{"{}": {{"file": "{}"}}}})", slot, c.file)), "t.json", dir); });
            EXPECT_NE(e.find(std::string("/objects/0/material/") + slot), std::string::npos) << e;
            EXPECT_NE(e.find(c.file), std::string::npos) << e;
            EXPECT_NE(e.find(c.expect), std::string::npos) << e;
        }
}

// A_hi over a grazing footprint (sample_albedo_footprint): stripes 8 texels wide across v seen with
// a footprint 16 texels long along them (u) and 1 across: the probes along u keep the stripe, GL's
// isotropic level of detail (the longer axis, level 4) averages it with its neighbours.
TEST(Texture, AnAlbedoFootprintKeepsStripesAlongItsLongerAxis) {
    constexpr int kSide = 64;
    constexpr float kDark = 0.05f, kBright = 0.8f;
    AlbedoAtlas a;
    a.side = kSide;
    a.srgb_rgb.resize(static_cast<std::size_t>(kSide) * kSide * 3);
    for (int y = 0; y < kSide; ++y)
        for (int x = 0; x < kSide; ++x)
            for (int c = 0; c < 3; ++c)
                a.srgb_rgb[(static_cast<std::size_t>(y) * kSide + static_cast<std::size_t>(x)) * 3 + static_cast<std::size_t>(c)] =
                    encode_srgb8((y / 8) % 2 ? kBright : kDark);
    const std::vector<AlbedoAtlas> chain = albedo_mip_chain(a);
    const Vec2f uv(0.5f, 4.0f / kSide);  // the middle of the first (dark) stripe
    const Vec2f along(16.0f / kSide, 0), across(0, 1.0f / kSide);
    const float probes = sample_albedo_footprint(chain, uv, along, across).y();
    const float isotropic = sample_albedo_trilinear(chain, uv, std::log2(16.0f)).y();
    constexpr float kQuantisation = 0.01f;  // 8-bit sRGB codes of the levels
    EXPECT_NEAR(probes, kDark, kQuantisation) << "level 2 (16 / 4 texels), 4 x 4 blocks inside the 8-texel stripe";
    EXPECT_GT(isotropic, 3 * kDark) << "level 4: 16 x 16 blocks over two stripes";
    // The axes swapped: the same (the longer one is found).
    EXPECT_FLOAT_EQ(sample_albedo_footprint(chain, uv, across, along).y(), probes);
    // No footprint (magnified): the bilinear lookup of level 0.
    const Vec3f magnified = sample_albedo_footprint(chain, uv, Vec2f::Zero(), Vec2f::Zero()), level0 = sample_albedo(chain[0], uv);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(magnified[c], level0[c], 1e-6f);
}

TEST(Texture, AlbedoAtlasOfAConstantTextureIsConstantAndAFineCheckerAveragesOut) {
    const fs::path dir = test::scratch_dir();
    write_checker(dir / "grey.png", 2, {128, 128, 128}, {128, 128, 128});
    write_checker(dir / "checker.png", 256, {255, 255, 255}, {0, 0, 0});
    for (const char* file : {"grey.png", "checker.png"}) {
        const Scene s = parse_scene(quad_scene(fmt::format(R"({{"diffuse": 1, "diffuse_texture": {{"file": "{}"}}}})", file)), "t.json",
                                    dir);
        const Mesh& mesh = s.objects[0].surface.mesh;
        const MaterialTexture& tex = *s.objects[0].surface.material.diffuse_texture;
        const int side = albedo_atlas_side(mesh, tex, 16);
        EXPECT_EQ(side, std::string(file) == "grey.png" ? 16 : 256);  // the texture's density, from 16
        // A cap: the largest atlas side x 2^k within it, never below the atlas side.
        EXPECT_EQ(albedo_atlas_side(mesh, tex, 16, 100), std::string(file) == "grey.png" ? 16 : 64);
        EXPECT_EQ(albedo_atlas_side(mesh, tex, 16, 8), 16);
        const AlbedoAtlas atlas = rasterise_albedo_atlas(mesh, tex, side);
        const std::vector<Vec3f> lo = albedo_at_atlas(atlas, 16, 16);
        for (const Vec3f& a : lo) EXPECT_NEAR(a.x(), tex.mean().x(), 2e-3f) << file;
    }
}

}  // namespace
}  // namespace slf
