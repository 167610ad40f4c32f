// Metallic-roughness textures and normal maps in the path tracer, against analytic cases: a
// constant metallic-roughness texture bakes exactly as its factors do, a flat normal map exactly
// as none, and a normal map that tilts a plane's normal by a known angle under a directional light
// gives the Lambert cosine computed by hand (docs/conventions.md, "Normal maps").
#include "slf/bake/bake.h"
#include "slf/bake/path_tracer.h"
#include "slf/core/image.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace slf {
namespace {

namespace fs = std::filesystem;

void write_constant(const fs::path& path, Rgb8 c, int n = 4) {
    Image8 img(n, n);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) img.at(x, y) = c;
    write_png(path, img);
}

// A unit quad at z = 0 facing +z (atlas and material uvs: u along +x, v along +y), lit by a
// directional light arriving from `light_from` (unit, towards the light) with irradiance 1, and
// optionally a uniform environment.
Scene plane(const fs::path& dir, const std::string& material, const Vec3f& light_from, float environment = 0) {
    return parse_scene(
        fmt::format(R"({{"objects": [{{"name": "plane", "quad": {{"corner": [0, 0, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0]}},
                                          "material": {}}}],
                                      "lights": [{{"type": "directional", "direction": [{}, {}, {}], "irradiance": 1}}],
                                      "environment": {{"radiance": {}}}}})",
                    material, -light_from.x(), -light_from.y(), -light_from.z(), environment),
        "plane.json", dir);
}

BakeOptions small() {
    BakeOptions o;
    o.width = o.height = 8;
    o.directions = DirectionSet::parse("parabolic:4");
    o.spp = 8;
    return o;
}

void expect_identical(const SurfaceLightField& a, const SurfaceLightField& b) {
    ASSERT_EQ(a.value_count(), b.value_count());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.value_count() * sizeof(float)), 0);
    std::size_t differing = 0;
    for (std::size_t i = 0; i < a.value_count(); ++i) differing += a.data()[i] != b.data()[i];
    EXPECT_EQ(differing, 0u);
}

void expect_identical(const RgbaImage& a, const RgbaImage& b) {
    ASSERT_EQ(a.rgba.size(), b.rgba.size());
    EXPECT_EQ(std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)), 0);
}

SceneCamera above() {
    SceneCamera c;
    c.position = Vec3f(0.3f, 0.4f, 1.5f), c.look_at = Vec3f(0.5f, 0.5f, 0), c.up = Vec3f(0, 1, 0);
    c.fov_deg = 40, c.width = 12, c.height = 10;
    return c;
}

TEST(MaterialMaps, AConstantMetallicRoughnessTextureBakesExactlyAsItsFactors) {
    const fs::path dir = test::scratch_dir();
    // G = roughness, B = metallic; R is ignored (occlusion in glTF's packing).
    const Rgb8 texel{90, 180, 60};
    write_constant(dir / "mr.png", texel);
    const Vec3f base(0.8f, 0.5f, 0.3f);
    const float metallic_factor = 0.7f, roughness_factor = 0.9f;
    const float metallic = (60 / 255.0f) * metallic_factor, roughness = (180 / 255.0f) * roughness_factor;  // linear data, as decoded
    const MetallicRoughnessLobes lobes = metallic_roughness_lobes(base, metallic, roughness);
    const Vec3f light = Vec3f(0.3f, 0.2f, 1).normalized();
    const Scene textured = plane(
        dir,
        fmt::format(R"({{"diffuse": [{}, {}, {}], "metallic_roughness_texture": {{"file": "mr.png", "metallic": {}, "roughness": {}}}}})",
                    base.x(), base.y(), base.z(), metallic_factor, roughness_factor),
        light, 0.5f);
    const Scene factors = plane(dir,
                                fmt::format(R"({{"diffuse": [{}, {}, {}], "specular": {}, "roughness": {}}})", lobes.diffuse.x(),
                                            lobes.diffuse.y(), lobes.diffuse.z(), lobes.specular, lobes.roughness),
                                light, 0.5f);
    const SurfaceMaterial& m = textured.object.material;
    ASSERT_TRUE(m.metallic_roughness_texture);
    // What readers that sample no textures see: the lobes of the (constant) means.
    EXPECT_EQ(m.diffuse, lobes.diffuse);
    EXPECT_EQ(m.specular, lobes.specular);
    EXPECT_EQ(m.roughness, lobes.roughness);
    EXPECT_GT(lobes.specular, 0.1f);  // a real gloss: the test sees the GGX lobe
    expect_identical(bake_outgoing(textured, m, small()), bake_outgoing(factors, factors.object.material, small()));
    BakeOptions image = small();
    image.spp = 4;
    expect_identical(bake_image(textured, above(), m, image), bake_image(factors, above(), factors.object.material, image));
}

TEST(MaterialMaps, AMetallicRoughnessTextureVariesTheLobesPointByPoint) {
    const fs::path dir = test::scratch_dir();
    Image8 img(2, 1);
    img.at(0, 0) = {0, 255, 0};   // rough dielectric
    img.at(1, 0) = {0, 26, 255};  // smooth metal
    write_png(dir / "mr2.png", img);
    const Scene s = plane(dir, R"({"diffuse": [0.9, 0.6, 0.2], "metallic_roughness_texture": {"file": "mr2.png", "wrap": "clamp"}})",
                          Vec3f::UnitZ());
    const MaterialTexture& t = *s.object.material.metallic_roughness_texture;
    // Texel centres: u = 0.25 reads texel 0 alone, u = 0.75 texel 1 (clamped bilinear filtering).
    EXPECT_EQ(t.evaluate_exact(Vec2f(0.25f, 0.5f)), Vec3f(0, 1, 0));
    EXPECT_EQ(t.evaluate_exact(Vec2f(0.75f, 0.5f)), Vec3f(0, 26 / 255.0f, 1));
    // Half way between: the mean, as the base-colour filter gives.
    EXPECT_NEAR(t.evaluate_exact(Vec2f(0.5f, 0.5f)).z(), 0.5f, 1e-6f);
}

TEST(MaterialMaps, AFlatNormalMapBakesExactlyAsNone) {
    const fs::path dir = test::scratch_dir();
    write_constant(dir / "flat.png", {128, 128, 255});  // (0.5, 0.5, 1): exactly (0, 0, 1) decoded
    const std::string lobe = R"("diffuse": [0.6, 0.5, 0.4], "specular": 0.3, "roughness": 0.2)";
    const Vec3f light = Vec3f(0.4f, -0.3f, 1).normalized();
    const Scene mapped = plane(dir, "{" + lobe + R"(, "normal_texture": {"file": "flat.png", "scale": 2}})", light, 0.3f);
    const Scene none = plane(dir, "{" + lobe + "}", light, 0.3f);
    ASSERT_TRUE(mapped.object.material.normal_texture);
    ASSERT_EQ(mapped.object.mesh.material_tangents.size(), mapped.object.mesh.positions.size());
    expect_identical(bake_outgoing(mapped, mapped.object.material, small()), bake_outgoing(none, none.object.material, small()));
    BakeOptions image = small();
    image.spp = 4;
    expect_identical(bake_image(mapped, above(), mapped.object.material, image), bake_image(none, above(), none.object.material, image));
}

// The tangent-space normal of 8-bit texel (bx, 128, bz): (x, 0, z) with c -> (c - 128) / 127.
Vec3f decoded_normal(int bx, int bz) { return Vec3f((bx - 128) / 127.0f, 0, (bz - 128) / 127.0f).normalized(); }

TEST(MaterialMaps, ATiltedNormalMapGivesTheCosineOfTheTiltedNormal) {
    const fs::path dir = test::scratch_dir();
    // Tilted by 20 degrees towards +x (the quad's material tangent): x = sin 20, z = cos 20, 8 bits.
    const float tilt = radians(20.0f);
    const int bx = static_cast<int>(std::lround(128 + 127 * std::sin(tilt))),
              bz = static_cast<int>(std::lround(128 + 127 * std::cos(tilt)));
    write_constant(dir / "tilt.png", {static_cast<std::uint8_t>(bx), 128, static_cast<std::uint8_t>(bz)});
    const Vec3f n_tilted = decoded_normal(bx, bz);              // tangent +x, bitangent along y, normal +z: world = local here
    EXPECT_NEAR(std::acos(n_tilted.z()), tilt, radians(0.5f));  // the 8-bit encoding's rounding
    const float albedo = 0.7f;
    const std::string material = fmt::format(R"({{"diffuse": {}, "normal_texture": {{"file": "tilt.png"}}}})", albedo);
    // The light 30 degrees from the normal, on the side of the tilt (cos of about 10 degrees) and
    // on the other (about 50 degrees).
    for (const float light_deg : {30.0f, -30.0f}) {
        const Vec3f light(std::sin(radians(light_deg)), 0, std::cos(radians(light_deg)));
        const Scene s = plane(dir, material, light);
        const float cosine = n_tilted.dot(light);
        const float expected = albedo / kPi * cosine;  // irradiance 1 at normal incidence, no other light
        // Direct light from a delta light only: no Monte Carlo noise, float rounding of the sums.
        constexpr float kTolerance = 1e-5f;
        const SurfaceLightField lo = bake_outgoing(s, s.object.material, small());
        const DirectionSet& dirs = lo.directions();
        std::size_t lit = 0, dark = 0;
        for (std::size_t t = 0; t < lo.texel_count(); ++t) {
            if (!lo.valid(t)) continue;
            for (std::size_t d = 0; d < dirs.size(); ++d) {
                const Vec3f view = dirs.direction(d);  // the texel frame is (x, y, z) on this quad
                // Views below the tilted normal's horizon reflect nothing (docs/conventions.md).
                const float want = view.dot(n_tilted) > 0 ? expected : 0.0f;
                (want > 0 ? lit : dark) += 1;
                for (int c = 0; c < 3; ++c)
                    EXPECT_NEAR(lo.texel(t)[d * 3 + static_cast<std::size_t>(c)], want, kTolerance) << light_deg << " " << t << " " << d;
            }
        }
        EXPECT_GT(lit, 0u);
        EXPECT_GT(dark, 0u);  // the rim-fill views on the far side of the tilt
        // Camera rays (the path tracer's hits, vertex_at) see the same.
        PathTracerOptions po;
        po.object_material = s.object.material;
        const PathTracer pt(s, po);
        Pcg32 rng(7);
        RayCount count;
        const Vec3f target(0.5f, 0.5f, 0);
        for (const Vec3f& eye : {Vec3f(0.5f, 0.5f, 2), Vec3f(1.5f, 0.2f, 1), Vec3f(-1.5f, 0.5f, 0.1f)}) {
            const Vec3f dir_in = (target - eye).normalized();
            const Vec3f radiance = pt.camera(eye, dir_in, rng, count);
            const float want = (-dir_in).dot(n_tilted) > 0 ? expected : 0.0f;
            EXPECT_NEAR(radiance.x(), want, kTolerance) << light_deg << " eye " << eye.transpose();
        }
        // Untilted, the same quad gives albedo / pi cos 30.
        const Scene flat = plane(dir, fmt::format(R"({{"diffuse": {}}})", albedo), light);
        const SurfaceLightField lf = bake_outgoing(flat, flat.object.material, small());
        EXPECT_NEAR(lf.texel(lf.width() * 4 + 4)[0], albedo / kPi * std::cos(radians(30.0f)), kTolerance);
    }
}

TEST(MaterialMaps, NormalMapScaleAndBackFaces) {
    const fs::path dir = test::scratch_dir();
    write_constant(dir / "tilt.png", {171, 128, 247});
    const Vec3f light(0, 0, 1);
    // scale 0: x and y multiplied by 0, the normal untilted.
    const Scene zero = plane(dir, R"({"diffuse": 0.5, "normal_texture": {"file": "tilt.png", "scale": 0}})", light);
    const SurfaceLightField lo = bake_outgoing(zero, zero.object.material, small());
    EXPECT_NEAR(lo.texel(lo.width() * 4 + 4)[0], 0.5f / kPi, 1e-5f);
    // Seen and lit from below, the tilt is mirrored with the surface: the same cosine.
    const Vec3f n_tilted = decoded_normal(171, 247);
    const Scene below = plane(dir, R"({"diffuse": 0.5, "normal_texture": {"file": "tilt.png"}})", -light);
    PathTracerOptions po;
    po.object_material = below.object.material;
    const PathTracer pt(below, po);
    Pcg32 rng(3);
    RayCount count;
    const Vec3f radiance = pt.camera(Vec3f(0.5f, 0.5f, -2), Vec3f(0, 0, 1), rng, count);
    EXPECT_NEAR(radiance.x(), 0.5f / kPi * n_tilted.z(), 1e-5f);
}

}  // namespace
}  // namespace slf
