// Burley's diffuse in the path tracer's pictures (BakeOptions::burley_diffuse, the trust report's
// comparison with Blender's Principled BSDF): against the factor computed by hand.
#include "slf/bake/bake.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>

namespace slf {
namespace {

// A unit quad at z = 0 facing +z of albedo 0.6 and GGX alpha `alpha` (no GGX lobe: specular 0),
// lit only by a directional light from 80 degrees off its normal, seen straight from above
// through a 1-degree field of view (every pixel's view within 0.5 degrees of the normal).
// Burley's factor is (1 + (F_D90 - 1)(1 - cos_i)^5)(1 + (F_D90 - 1)(1 - cos_o)^5) with
// F_D90 = 0.5 + 2 sqrt(alpha) cos^2 theta_d: with cos_o ~ 1 (its term under 1e-13), theta_d half
// the 80 degrees between light and view, every pixel's ratio to Lambert's picture is the first
// term alone: the views' spread moves theta_d by up to 0.25 degrees, cos^2 theta_d by up to
// sin 80 * 0.0044, the factor by up to (1 - cos 80)^5 * 2 sqrt(alpha) * 0.0043 = 0.0033 sqrt(alpha):
// a tolerance of 0.004 sqrt(alpha). Lambert's picture is the cosine law exactly (a delta light).
TEST(Burley, PicturesScaleTheDiffuseByBurleysFactor) {
    const float theta = 80 * 3.14159265f / 180;
    for (float alpha : {0.04f, 1.0f}) {
        const Scene scene = parse_scene(
            fmt::format(R"({{"objects": [{{"name": "plane", "quad": {{"corner": [-1, -1, 0], "edge_u": [2, 0, 0], "edge_v": [0, 2, 0]}},
                              "material": {{"diffuse": 0.6, "roughness": {}}}}}],
                              "lights": [{{"type": "directional", "direction": [{}, 0, {}], "irradiance": 1}}]}})",
                        alpha, -std::sin(theta), -std::cos(theta)),
            "burley.json", test::scratch_dir());
        SceneCamera cam;
        cam.position = Vec3f(0, 0, 2), cam.look_at = Vec3f::Zero(), cam.up = Vec3f(0, 1, 0);
        cam.fov_deg = 1, cam.width = cam.height = 6;
        BakeOptions o;
        o.width = o.height = 6;
        o.spp = 2;
        const RgbaImage lambert = bake_image(scene, cam, scene.object.material, o);
        o.burley_diffuse = true;
        const RgbaImage burley = bake_image(scene, cam, scene.object.material, o);
        const double cos_d = std::cos(theta / 2), fd90 = 0.5 + 2 * std::sqrt(alpha) * cos_d * cos_d;
        const double expected = 1 + (fd90 - 1) * std::pow(1 - std::cos(theta), 5);
        for (std::size_t p = 0; p < 36; ++p) {
            EXPECT_NEAR(lambert.rgba[4 * p], 0.6 / 3.14159265 * std::cos(theta), 1e-4) << "pixel " << p;
            EXPECT_NEAR(burley.rgba[4 * p] / lambert.rgba[4 * p], expected, 0.004 * std::sqrt(alpha))
                << "alpha " << alpha << " pixel " << p;
        }
    }
}

}  // namespace
}  // namespace slf
