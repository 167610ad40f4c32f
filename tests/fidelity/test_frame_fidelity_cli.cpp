// slf fidelity ROOM.slfscene --camera NAME end to end on a tiny package (a ball in a box with a
// ceiling lamp, precomputed at 1 sample): report.json's fields exist and are finite, the files
// are written, the per-object shares add up; bad input (no camera, an unknown camera, a scene
// instead of a package, a missing folder) is one `error:` line, exit 2 and no output folder.
#include "test_util.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

namespace slf {
namespace {

namespace fs = std::filesystem;

constexpr const char* kBallInABox = R"({"version": 1,
 "objects": [
   {"name": "ball", "builtin": "sphere", "transform": {"translate": [0, 0, 0.5], "scale": 0.3},
    "material": {"diffuse": 0.6}, "atlas_size": 16},
   {"name": "room", "box": {"min": [-1, -1, 0], "max": [1, 1, 2], "inward": true, "faces": {"-y": null}},
    "material": {"diffuse": [0.5, 0.4, 0.3]}, "atlas_size": 16}],
 "lights": [{"name": "lamp", "corner": [-0.2, -0.2, 1.95], "edge_u": [0, 0.4, 0], "edge_v": [0.4, 0, 0], "radiance": 8}],
 "cameras": [{"name": "inside", "position": [0, -0.9, 1.0], "look_at": [0, 0, 0.5], "fov_deg": 60, "width": 48, "height": 36}]})";

void expect_finite(const nlohmann::json& j, const std::string& where) {
    if (j.is_number()) {
        EXPECT_TRUE(std::isfinite(j.get<double>())) << where;
    } else if (j.is_object()) {
        for (auto it = j.begin(); it != j.end(); ++it) expect_finite(it.value(), where + "/" + it.key());
    } else if (j.is_array()) {
        for (size_t i = 0; i < j.size(); ++i) expect_finite(j[i], where + "/" + std::to_string(i));
    }
}

// One line on stderr, starting "error:".
void expect_one_error_line(const test::RunResult& r, const std::string& mentions) {
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(r.err.rfind("error:", 0), 0u) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
    EXPECT_NE(r.err.find(mentions), std::string::npos) << r.err;
}

TEST(FrameFidelityCli, ReportsTheWholeFrameOfAPackage) {
    const fs::path dir = test::scratch_dir();
    const fs::path scene = dir / "scene.json";
    std::ofstream(scene) << kBallInABox;
    const std::string pkg = (dir / "room.slfscene").string();
    auto r = test::run_slf("precompute " + scene.string() + " --spp 1 --clusters 4 -o " + pkg, dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const fs::path out = dir / "report";
    r = test::run_slf("fidelity " + pkg + " --camera inside --spp-image 4 --json -o " + out.string(), dir);
    if (r.status != 0 && r.err.find("EGL") != std::string::npos) SLF_SKIP_WITHOUT_GL(r.err);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    for (const char* f : {"report.md", "report.json", "reference.png", "reference.exr", "test.png", "test.exr", "heat.png",
                          "side_by_side.png", "objects.png"})
        EXPECT_TRUE(fs::exists(out / f)) << f;
    expect_finite(j, "");
    EXPECT_EQ(j["camera"], "inside");
    const auto& fr = j["frame"];
    EXPECT_EQ(fr["pixels"].get<int>(), 48 * 36);
    ASSERT_EQ(fr["relative_rmse"].size(), 3u);
    for (const auto& s : fr["relative_rmse"]) {
        EXPECT_TRUE(s.contains("blur") && s.contains("relative_rmse") && s.contains("relative_rmse_against_noisy_reference"));
        EXPECT_GE(s["relative_rmse"].get<double>(), 0.0);
    }
    for (const char* k : {"mean_ratio", "fraction_off_10pct_5x5", "firefly_p999", "worst_1pct_share", "reference_floor"})
        EXPECT_TRUE(fr.contains(k)) << k;
    // The light reaches the room: the frame is not black, and the real-time mean is near the
    // reference's (1 sample per texel: loose).
    EXPECT_GT(fr["mean_ratio"].get<double>(), 0.5);
    EXPECT_LT(fr["mean_ratio"].get<double>(), 2.0);
    // Per object: the ball, the five faces of the box, and the rest; shares add up to 1.
    ASSERT_EQ(j["objects"].size(), 7u);
    double share = 0;
    int pixels = 0;
    for (const auto& o : j["objects"]) share += o["error_share"].get<double>(), pixels += o["pixels"].get<int>();
    EXPECT_NEAR(share, 1.0, 1e-9);
    EXPECT_EQ(pixels, 48 * 36);
    EXPECT_GT(j["objects"][0]["pixels"].get<int>(), 20) << "the ball is in view";
    // Five stages named, and the anti-aliasing part of rendering measured: the same package
    // drawn 4 x 4 larger and filtered down, whose mean moves only at the edges.
    ASSERT_EQ(j["stages"].size(), 6u);
    const auto& aa = j["stages"][5];
    EXPECT_EQ(aa["stage"], "rendering: anti-aliasing");
    EXPECT_TRUE(aa["measured"].get<bool>());
    EXPECT_EQ(aa["supersample"].get<int>(), 4);
    ASSERT_EQ(aa["scales"].size(), 3u);
    EXPECT_DOUBLE_EQ(aa["scales"][0]["relative_rmse"].get<double>(), fr["relative_rmse"][0]["relative_rmse"].get<double>());
    EXPECT_GE(aa["scales"][0]["relative_rmse_supersampled"].get<double>(), 0.0);
    EXPECT_NEAR(aa["mean_ratio_supersampled"].get<double>() / fr["mean_ratio"].get<double>(), 1.0, 0.03);
    r = test::run_slf("fidelity " + pkg + " --camera inside --spp-image 4 --supersample 1 --json -o " + (dir / "r0").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["stages"].size(), 5u) << "--supersample 1: not measured";

    // Bad input: one error line, exit 2, no report folder.
    r = test::run_slf("fidelity " + pkg + " -o " + (dir / "r1").string(), dir);
    expect_one_error_line(r, "inside");
    EXPECT_FALSE(fs::exists(dir / "r1"));
    r = test::run_slf("fidelity " + pkg + " --camera sofa -o " + (dir / "r2").string(), dir);
    expect_one_error_line(r, "inside");
    EXPECT_FALSE(fs::exists(dir / "r2"));
    r = test::run_slf("fidelity " + scene.string() + " --camera inside -o " + (dir / "r3").string(), dir);
    expect_one_error_line(r, "slf precompute");
    EXPECT_FALSE(fs::exists(dir / "r3"));
    r = test::run_slf("fidelity " + (dir / "none.slfscene").string() + " --camera inside -o " + (dir / "r4").string(), dir);
    expect_one_error_line(r, "none.slfscene");
    EXPECT_FALSE(fs::exists(dir / "r4"));
}

}  // namespace
}  // namespace slf
