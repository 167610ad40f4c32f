// The material commands of the `slf` command line: `slf btf`, `slf generate`, `slf swap` (and the
// mesh export `slf scene export-mesh` the demo renders with) -- one success path each with a check
// of its output, and bad inputs exiting 2 with "error: <file>: expected ..., found ...".
#include "slf/scene/mesh.h"
#include "slf/slf/exr_io.h"
#include "test_util.h"

#include <nlohmann/json.hpp>

#include <fstream>

namespace slf {
namespace {

namespace fs = std::filesystem;
using test::run_slf;

constexpr double kLambertAlbedoTolerance = 0.02;  // btf info's albedo of make lambert:A (renormalised)
constexpr float kUniformLoTolerance = 0.02f;      // generate: lambert A under uniform Li = A * Li (HALF)

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

// A uniform "incoming" SLF (synth writes any direction set; generation only needs the layout).
struct Fixture {
    fs::path dir = test::scratch_dir();
    fs::path li = dir / "li.exr", btf = dir / "lambert.btf.exr";
    Fixture() {
        auto r = run_slf("synth --size 12 --directions hemicube:4 -o " + q(li), dir);
        EXPECT_EQ(r.status, 0) << r.err;
        r = run_slf("btf make lambert:0.5 --size 2 --directions ubo81 -o " + q(btf), dir);
        EXPECT_EQ(r.status, 0) << r.err;
    }
};

void expect_error(const std::string& args, const fs::path& dir, const std::string& file, const std::string& expected) {
    auto r = run_slf(args, dir);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    const std::string head = "error: " + file + ": expected " + expected;
    EXPECT_NE(r.err.find(head), std::string::npos) << args << "\nwanted: " << head << "\ngot: " << r.err;
    EXPECT_NE(r.err.find(", found "), std::string::npos) << r.err;
}

TEST(CliMaterial, BtfMakeInfoSlices) {
    Fixture f;
    auto r = run_slf("btf info --json " + q(f.btf), f.dir);
    ASSERT_EQ(r.status, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["tile"][0], 1);  // analytic BTFs are spatially uniform: a 1 x 1 tile whatever --size
    EXPECT_EQ(j["lights"], "ubo81");
    EXPECT_EQ(j["light_count"], 81);
    EXPECT_EQ(j["view_count"], 81);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(j["mean_albedo"][c].get<double>(), 0.5, kLambertAlbedoTolerance);
    r = run_slf("btf slices " + q(f.btf) + " --count 4 -o " + q(f.dir / "btf.png"), f.dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_GT(fs::file_size(f.dir / "btf.png"), 500u);
    EXPECT_TRUE(test::temporaries(f.dir).empty());
}

TEST(CliMaterial, GenerateLambertScalesTheIncomingRadiance) {
    Fixture f;
    // A uniform Li on hemicube:16 (its cell-centre quadrature integrates the cosine to 1.0013 pi;
    // the fixture's coarse hemicube:4 to 1.02 pi), then overwritten with radiance 2.
    auto made = run_slf("synth --size 12 --directions hemicube -o " + q(f.dir / "li16.exr"), f.dir);
    ASSERT_EQ(made.status, 0) << made.err;
    SurfaceLightField li = read_slf_exr(f.dir / "li16.exr");
    for (size_t i = 0; i < li.value_count(); ++i) li.data()[i] = 2.0f;
    write_slf_exr(f.dir / "uniform.exr", li);
    auto r = run_slf("generate " + q(f.dir / "uniform.exr") + " --btf " + q(f.btf) +
                         " --basis naive --view-directions parabolic:4 --json -o " + q(f.dir / "lo.exr"),
                     f.dir);
    ASSERT_EQ(r.status, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["basis"], "naive");
    SurfaceLightField lo = read_slf_exr(f.dir / "lo.exr");
    EXPECT_EQ(lo.directions().name(), "parabolic:4");
    EXPECT_EQ(lo.width(), li.width());
    double sum = 0;
    size_t n = 0;
    for (size_t t = 0; t < lo.texel_count(); ++t) {
        if (!lo.valid(t)) continue;
        for (size_t d = 0; d < lo.direction_count(); ++d) sum += lo.radiance(t, d).mean(), ++n;
    }
    ASSERT_GT(n, 0u);
    EXPECT_NEAR(sum / n, 0.5 * 2.0, kUniformLoTolerance * 1.0);
    EXPECT_TRUE(test::temporaries(f.dir).empty());
}

TEST(CliMaterial, SwapWritesACompressedSlfAndTimesItsStages) {
    Fixture f;
    auto r = run_slf("swap " + q(f.li) + " --btf " + q(f.btf) + " --basis sh:3 --clusters 4 --components 2 --no-cache --json -o " +
                         q(f.dir / "m.slfc"),
                     f.dir);
    ASSERT_EQ(r.status, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_TRUE(j.contains("seconds_total")) << r.out;
    EXPECT_TRUE(j["seconds"].is_object()) << r.out;
    EXPECT_GT(fs::file_size(f.dir / "m.slfc"), 1000u);
    r = run_slf("eval " + q(f.li) + " " + q(f.dir / "m.slfc"), f.dir);  // a valid .slfc (against any same-size SLF)
    EXPECT_NE(r.status, 2) << r.err;
}

TEST(CliMaterial, SceneExportMeshWritesTheCushionWithItsAtlas) {
    auto dir = test::scratch_dir();
    auto r = run_slf("scene export-mesh cushion-box --json -o " + q(dir / "cushion.obj"), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    Mesh m = load_mesh(dir / "cushion.obj");
    EXPECT_EQ(m.triangles.size(), j["object"]["triangles"].get<size_t>());
    EXPECT_TRUE(m.has_uvs());
    EXPECT_TRUE(m.has_normals());
    EXPECT_EQ(run_slf("scene info cushion-box", dir).status, 0);
    r = run_slf("scene export-mesh no-such-scene -o " + q(dir / "x.obj"), dir);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_FALSE(fs::exists(dir / "x.obj"));
}

TEST(CliMaterial, BadInputsExitTwoWithFileExpectedFound) {
    Fixture f;
    const fs::path missing = f.dir / "missing.btf.exr";
    std::ofstream(f.dir / "junk.btf.exr") << "junk";
    // Missing files.
    expect_error("btf info " + q(missing), f.dir, missing.string(), "");
    expect_error("generate " + q(f.li) + " --btf " + q(missing) + " -o " + q(f.dir / "o.exr"), f.dir, missing.string(), "");
    expect_error("generate " + q(f.dir / "nope.exr") + " --btf " + q(f.btf) + " -o " + q(f.dir / "o.exr"), f.dir,
                 (f.dir / "nope.exr").string(), "");
    expect_error("swap " + q(f.li) + " --btf " + q(missing) + " --no-cache -o " + q(f.dir / "o.slfc"), f.dir, missing.string(), "");
    // Wrong file kinds: an SLF where a BTF belongs and the other way round, and a non-EXR file.
    expect_error("btf info " + q(f.li), f.dir, f.li.string(), "");
    expect_error("generate " + q(f.li) + " --btf " + q(f.li) + " -o " + q(f.dir / "o.exr"), f.dir, f.li.string(), "");
    expect_error("generate " + q(f.btf) + " --btf " + q(f.btf) + " -o " + q(f.dir / "o.exr"), f.dir, f.btf.string(), "a raw SLF");
    expect_error("swap " + q(f.btf) + " --btf " + q(f.btf) + " --no-cache -o " + q(f.dir / "o.slfc"), f.dir, f.btf.string(), "a raw SLF");
    expect_error("btf info " + q(f.dir / "junk.btf.exr"), f.dir, (f.dir / "junk.btf.exr").string(), "");
    // Bad basis spellings (the "file" is the option).
    expect_error("generate " + q(f.li) + " --btf " + q(f.btf) + " --basis sh:x -o " + q(f.dir / "o.exr"), f.dir, "--basis", "a basis");
    expect_error("generate " + q(f.li) + " --btf " + q(f.btf) + " --basis fourier:3 -o " + q(f.dir / "o.exr"), f.dir, "--basis",
                 "a basis");
    expect_error("swap " + q(f.li) + " --btf " + q(f.btf) + " --basis wavelets:8 --no-cache -o " + q(f.dir / "o.slfc"), f.dir, "--basis",
                 "a basis");
    auto r = run_slf("btf make marble -o " + q(f.dir / "m.btf.exr"), f.dir);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("error: "), std::string::npos) << r.err;
    for (const char* out : {"o.exr", "o.slfc", "m.btf.exr"}) EXPECT_FALSE(fs::exists(f.dir / out)) << out;
    EXPECT_TRUE(test::temporaries(f.dir).empty());
}

}  // namespace
}  // namespace slf
