// slf fidelity end to end on the white furnace (a Lambert BTF sphere in a uniform environment: the
// converged picture is rho L everywhere): the report's files, its numbers against its pictures,
// the real-time error and mean ratio, bad input.
#include "slf/slf/exr_io.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace slf {
namespace {

namespace fs = std::filesystem;

// At these few samples the real-time image stays within 5 % of the reference (noise removed)
// and its mean within 2 % per channel: the white furnace has no self-interreflection to neglect.
constexpr double kMeanRatioTolerance = 0.02, kRealtimeErrorLimit = 0.05;
// The report's numbers recomputed from its files: difference.exr and reference.exr are FLOAT
// (difference = float(realtime - reference), one rounding: relative 6e-8 per value);
// S7_realtime.exr is HALF (relative 4.9e-4 per value, so a mean within 1e-3).
constexpr double kFloatFileTolerance = 1e-6, kHalfFileTolerance = 1e-3;

std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

TEST(Fidelity, ReportOnTheWhiteFurnace) {
    const fs::path dir = test::scratch_dir();
    auto r = test::run_slf("btf make lambert:0.6 --size 2 -o " + (dir / "l.btf.exr").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const fs::path out = dir / "report";
    r = test::run_slf("fidelity sphere-furnace --btf " + (dir / "l.btf.exr").string() +
                          " --atlas 32 --spp-image 16 --spp 4 --width 64 --height 64 --json -o " + out.string(),
                      dir);
    if (r.status != 0 && r.err.find("EGL") != std::string::npos) SLF_SKIP_WITHOUT_GL(r.err);
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    for (const char* f :
         {"report.md", "report.json", "reference.png", "S1_texels.png", "S7_realtime.png", "heat_realtime.png", "difference.exr"})
        EXPECT_TRUE(fs::exists(out / f)) << f;
    EXPECT_EQ(nlohmann::json::parse(slurp(out / "report.json")), j);
    ASSERT_EQ(j["stages"].size(), 7u);
    const auto& final_m = j["realtime_vs_reference"];
    EXPECT_GT(final_m["pixels"].get<int>(), 500);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(final_m["mean_ratio_rgb"][c].get<double>(), 1.0, kMeanRatioTolerance);
    EXPECT_LT(final_m["relative_rmse_noise_removed"].get<double>(), kRealtimeErrorLimit);

    // The numbers against the pictures they describe: the object's pixels are difference.exr's
    // alpha, the real-time image minus the reference its colour.
    const RgbaImage ref = read_rgba_exr(out / "reference.exr"), diff = read_rgba_exr(out / "difference.exr"),
                    realtime = read_rgba_exr(out / "S7_realtime.exr");
    ASSERT_EQ(ref.rgba.size(), diff.rgba.size());
    ASSERT_EQ(ref.rgba.size(), realtime.rgba.size());
    std::size_t pixels = 0;
    double diff2 = 0, ref2 = 0, sum_rt[3] = {0, 0, 0}, sum_ref[3] = {0, 0, 0};
    for (size_t i = 0; i < ref.rgba.size() / 4; ++i) {
        if (diff.rgba[i * 4 + 3] != 1.0f) continue;
        ++pixels;
        for (int c = 0; c < 3; ++c) {
            const double d = diff.rgba[i * 4 + c], v = ref.rgba[i * 4 + c];
            diff2 += d * d;
            ref2 += v * v;
            sum_rt[c] += realtime.rgba[i * 4 + c];
            sum_ref[c] += v;
        }
    }
    EXPECT_EQ(pixels, final_m["pixels"].get<std::size_t>());
    const double rel = std::sqrt(diff2 / ref2);
    EXPECT_NEAR(rel, final_m["relative_rmse"].get<double>(), kFloatFileTolerance * rel);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(sum_rt[c] / sum_ref[c], final_m["mean_ratio_rgb"][c].get<double>(), kHalfFileTolerance) << c;
    // report.md states the real-time image's error as report.json does.
    const std::string md = slurp(out / "report.md");
    EXPECT_NE(md.find(fmt::format("relative RMSE {:.2f} % with the reference's noise removed",
                                  100 * final_m["relative_rmse_noise_removed"].get<double>())),
              std::string::npos)
        << md;

    r = test::run_slf("fidelity sphere-furnace --btf " + (dir / "none.btf.exr").string() + " -o " + (dir / "r2").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("none.btf.exr"), std::string::npos) << r.err;
    r = test::run_slf("fidelity sphere-furnace --btf " + (dir / "l.btf.exr").string() + " --camera sofa -o " + (dir / "r3").string(),
                      dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("front"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace slf
