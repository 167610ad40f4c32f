// Textured materials in the bake: a white-furnace-style check (a quad alone under a uniform
// environment of radiance 1 reflects its albedo), a constant-colour texture against the
// untextured colour, a fine checker's mean, and textures seen at deeper hits.
#include "slf/bake/bake.h"
#include "slf/core/colour.h"
#include "slf/core/image.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>

namespace slf {
namespace {

namespace fs = std::filesystem;

void write_checker(const fs::path& path, int n, Rgb8 a, Rgb8 b) {
    Image8 img(n, n);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) img.at(x, y) = (x + y) % 2 ? a : b;
    write_png(path, img);
}

Scene furnace(const fs::path& dir, const std::string& material) {
    return parse_scene(R"({"objects": [{"name": "quad", "quad": {"corner": [0, 0, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0]},
                          "material": )" +
                           material + R"(}], "environment": {"radiance": 1}})",
                       "furnace.json", dir);
}

BakeOptions small() {
    BakeOptions o;
    o.width = o.height = 8;
    o.directions = DirectionSet::parse("parabolic:4");
    o.spp = 8;
    return o;
}

// Mean over valid texels and directions, channel c.
double slf_mean(const SurfaceLightField& s, int c) {
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t t = 0; t < s.texel_count(); ++t) {
        if (!s.valid(t)) continue;
        for (std::size_t d = 0; d < s.directions().size(); ++d, ++n) sum += s.texel(t)[d * 3 + static_cast<std::size_t>(c)];
    }
    return n ? sum / double(n) : 0;
}

TEST(TexturedBake, AConstantTextureEqualsTheUntexturedColour) {
    const fs::path dir = test::scratch_dir();
    write_checker(dir / "grey.png", 4, {128, 160, 200}, {128, 160, 200});
    const Vec3f lin(srgb_to_linear(128 / 255.0f), srgb_to_linear(160 / 255.0f), srgb_to_linear(200 / 255.0f));
    const Scene textured = furnace(dir, R"({"diffuse": 1, "diffuse_texture": {"file": "grey.png"}})");
    const Scene plain = furnace(dir, fmt::format(R"({{"diffuse": [{}, {}, {}]}})", lin.x(), lin.y(), lin.z()));
    const BakeOptions o = small();
    const SurfaceLightField a = bake_outgoing(textured, textured.object.material, o);
    const SurfaceLightField b = bake_outgoing(plain, plain.object.material, o);
    ASSERT_EQ(a.value_count(), b.value_count());
    float worst = 0;
    for (std::size_t i = 0; i < a.value_count(); ++i) worst = std::max(worst, std::abs(a.data()[i] - b.data()[i]));
    EXPECT_LT(worst, 1e-5f);
    // The furnace: Lo = albedo x 1.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(slf_mean(a, c), lin[c], 1e-3 * lin[c] + 1e-4) << c;
}

TEST(TexturedBake, AFineCheckerAveragesToItsMeanPerTexel) {
    const fs::path dir = test::scratch_dir();
    write_checker(dir / "checker.png", 64, {255, 255, 255}, {64, 64, 64});
    const double mean = 0.5 * (1 + srgb_to_linear(64 / 255.0));
    const Scene s = furnace(dir, R"({"diffuse": [1, 0.5, 1], "diffuse_texture": {"file": "checker.png"}})");
    const SurfaceLightField lo = bake_outgoing(s, s.object.material, small());
    // Within the albedo detail atlas's 8-bit sRGB rounding (docs/conventions.md, "Material textures").
    constexpr double kQuantisation = 6e-3;
    EXPECT_NEAR(slf_mean(lo, 0), mean, kQuantisation * mean);
    EXPECT_NEAR(slf_mean(lo, 1), 0.5 * mean, kQuantisation * mean);
    // Every texel (8 x 8 checker cells each) is the mean, not a point sample of black or white.
    for (std::size_t t = 0; t < lo.texel_count(); ++t)
        if (lo.valid(t)) {
            EXPECT_NEAR(lo.texel(t)[0], mean, 0.02) << t;
        }
}

// BakeStats::diffuse_share: the Lambertian term's share of each texel's view-mean radiance. In
// the furnace the Lambertian term is the albedo itself (irradiance pi), so share x view mean = the
// texel's albedo; a Lambertian texture's share is 1, a glossy one's the less the darker the texel.
TEST(TexturedBake, TheDiffuseShareIsTheLambertianTermsPartOfTheRadiance) {
    const fs::path dir = test::scratch_dir();
    {  // 2 x 2 squares of 32 x 32 pixels, 4 x 4 atlas texels each (bilinear blends only at their edges)
        Image8 img(64, 64);
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x) img.at(x, y) = (x / 32 + y / 32) % 2 ? Rgb8{220, 220, 220} : Rgb8{40, 40, 40};
        write_png(dir / "squares.png", img);
    }
    const double dark = srgb_to_linear(40 / 255.0), bright = srgb_to_linear(220 / 255.0);
    auto view_mean = [](const SurfaceLightField& s, std::size_t t, int c) {
        double m = 0;
        for (std::size_t d = 0; d < s.direction_count(); ++d) m += s.radiance(t, d)[c];
        return m / double(s.direction_count());
    };
    for (const float target_error : {0.0f, 0.2f}) {  // the shared estimator as it is, and adaptive
        BakeOptions o = small();
        o.target_error = target_error;
        const std::string what = target_error > 0 ? "adaptive" : "fixed spp";
        const Scene matte = furnace(dir, R"({"diffuse": 1, "diffuse_texture": {"file": "squares.png"}})");
        BakeStats st;
        const SurfaceLightField lo = bake_outgoing(matte, matte.object.material, o, &st);
        ASSERT_EQ(st.diffuse_share.size(), lo.texel_count()) << what;
        for (std::size_t t = 0; t < lo.texel_count(); ++t)
            if (lo.valid(t)) {
                for (int c = 0; c < 3; ++c) EXPECT_NEAR(st.diffuse_share[t][c], 1.0f, 1e-5f) << what << " texel " << t;
            }
        const Scene glossy = furnace(dir,
                                     R"({"diffuse": 1, "specular": 0.5, "roughness": 0.4, "diffuse_texture": {"file": "squares.png"}})");
        const SurfaceLightField g = bake_outgoing(glossy, glossy.object.material, o, &st);
        ASSERT_EQ(st.diffuse_share.size(), g.texel_count()) << what;
        double dark_share = 0, bright_share = 0;
        int n_dark = 0, n_bright = 0;
        for (std::size_t t = 0; t < g.texel_count(); ++t) {
            if (!g.valid(t)) continue;
            const bool is_dark = (t % 8 < 4) == (t / 8 < 4);  // the checker's (x + y) % 2 == 0 squares
            // share x view mean = the Lambertian term = the albedo, to the estimate's noise (8 spp).
            EXPECT_NEAR(st.diffuse_share[t][1] * view_mean(g, t, 1), is_dark ? dark : bright, 0.15 * (is_dark ? dark : bright))
                << what << " texel " << t;
            (is_dark ? dark_share : bright_share) += st.diffuse_share[t][1];
            ++(is_dark ? n_dark : n_bright);
        }
        ASSERT_GT(n_dark, 0);
        ASSERT_GT(n_bright, 0);
        // The gloss (Schlick F0 0.5) is most of a dark texel's light, a small part of a bright one's.
        EXPECT_LT(dark_share / n_dark, 0.3) << what;
        EXPECT_GT(bright_share / n_bright, 0.5) << what;
    }
    // Untextured: no share (the renderers apply no detail).
    const Scene plain = furnace(dir, R"({"diffuse": 0.5, "specular": 0.5})");
    BakeStats st;
    (void)bake_outgoing(plain, plain.object.material, small(), &st);
    EXPECT_TRUE(st.diffuse_share.empty());
}

TEST(TexturedBake, TexturesAreSeenAtDeeperHits) {
    // A white quad under a red- or blue-textured ceiling lit from the sides: the light it gets
    // back from the ceiling takes the ceiling texture's colour.
    const fs::path dir = test::scratch_dir();
    write_checker(dir / "red.png", 2, {255, 0, 0}, {255, 0, 0});
    const std::string scene = R"({"objects": [{"name": "floor", "quad": {"corner": [0, 0, 0], "edge_u": [1, 0, 0], "edge_v": [0, 1, 0]},
                                  "material": {"diffuse": 1}}],
        "surfaces": [{"name": "ceiling", "quad": {"corner": [-5, -5, 0.5], "edge_u": [0, 10, 0], "edge_v": [10, 0, 0]},
                      "material": {"diffuse": 1, "diffuse_texture": {"file": "red.png"}}}],
        "lights": [{"type": "point", "position": [0.5, 0.5, 0.25], "intensity": 1}]})";
    const Scene s = parse_scene(scene, "bounce.json", dir);
    BakeOptions o = small();
    o.spp = 32;
    const SurfaceLightField lo = bake_outgoing(s, s.object.material, o);
    // Direct light is white, the bounce red: red well above green and blue, green and blue equal.
    EXPECT_GT(slf_mean(lo, 0), 1.5 * slf_mean(lo, 2));
    EXPECT_NEAR(slf_mean(lo, 1), slf_mean(lo, 2), 1e-6 + 1e-4 * slf_mean(lo, 2));
}

}  // namespace
}  // namespace slf
