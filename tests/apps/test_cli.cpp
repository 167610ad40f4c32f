// The `slf` command line: help, exit codes, error messages and outputs of every subcommand of
// the foundation (docs/cli.md).
#include "slf/slf/exr_io.h"
#include "test_util.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>

namespace slf {
namespace {

namespace fs = std::filesystem;
using test::run_slf;

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

TEST(Cli, HelpAndUsageErrors) {
    auto dir = test::scratch_dir();
    auto r = run_slf("--help", dir);
    EXPECT_EQ(r.status, 0);
    for (const char* cmd : {"info", "import", "export", "slices", "synth", "resample"})
        EXPECT_NE(r.out.find(cmd), std::string::npos) << cmd;
    EXPECT_EQ(run_slf("synth --help", dir).status, 0);
    EXPECT_EQ(run_slf("", dir).status, 2);
    EXPECT_EQ(run_slf("frobnicate", dir).status, 2);
    EXPECT_EQ(run_slf("synth", dir).status, 2);  // -o is required
    r = run_slf("synth -o " + q(dir / "x.exr") + " --directions spiral:3", dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("error: --directions: expected a direction set"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "x.exr"));
}

// Every floating-point option refuses non-finite values (NaN passes
// CLI11's range checks), and command-line errors are one line with the `error:` prefix.
TEST(Cli, NonFiniteNumbersAndParseErrorsAreOneErrorLine) {
    auto dir = test::scratch_dir();
    const std::string out = " -o " + q(dir / "out.png");
    const char* cases[][2] = {
        {"render x.slfc --mesh m.obj --lod-bias nan", "--lod-bias"},
        {"render x.slfc --mesh m.obj --exposure -inf", "--exposure"},
        {"generate li.exr --btf m.btf.exr --uv-scale nan", "--uv-scale"},
        {"bake outgoing cushion-box --btf m.btf.exr --uv-scale nan", "--uv-scale"},
        {"compress lo.exr --tolerance nan", "--tolerance"},
        {"precompute cushion-room --texel-density inf", "--texel-density"},
        {"btf make fabric --size 0", "--size"},
        {"synth --size abc", "--size"},
        {"btf make lambert:2", "albedos in [0, 1]"},  // an albedo > 1
        {"btf slices m.btf.exr --light-theta 200", "--light-theta"},
    };
    for (const auto& c : cases) {
        auto r = run_slf(std::string(c[0]) + out, dir);
        EXPECT_EQ(r.status, 2) << c[0];
        EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << c[0] << ": " << r.err;
        EXPECT_NE(r.err.find(c[1]), std::string::npos) << c[0] << ": " << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c[0] << ": " << r.err;
        EXPECT_FALSE(fs::exists(dir / "out.png"));
    }
}

// A command with two outputs checks both before writing either, and refuses
// an output that names an input.
TEST(Cli, TwoOutputsAreCheckedBeforeEitherIsWritten) {
    auto dir = test::scratch_dir();
    auto r = run_slf("synth --size 8 -o " + q(dir / "s.exr") + " --mesh-out /proc/m.obj", dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("--mesh-out"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "s.exr"));
    r = run_slf("synth --size 8 -o " + q(dir / "s.exr") + " --mesh-out " + q(dir / "no-such-folder" / "m.obj"), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_FALSE(fs::exists(dir / "s.exr"));
    r = run_slf("synth --size 8 -o " + q(dir / "s.exr") + " --mesh-out " + q(dir / "s.exr"), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("an output other than -o"), std::string::npos) << r.err;
    ASSERT_EQ(run_slf("synth --size 8 -o " + q(dir / "s.exr") + " --mesh-out " + q(dir / "m.obj"), dir).status, 0);
    r = run_slf("render " + q(dir / "none.slfc") + " --mesh " + q(dir / "m.obj") + " -o " + q(dir / "o.png") + " --hdr /proc/x.exr", dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("--hdr"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "o.png"));
    r = run_slf("render " + q(dir / "none.slfc") + " --mesh " + q(dir / "m.obj") + " -o " + q(dir / "m.obj"), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("other than the input --mesh"), std::string::npos) << r.err;
    EXPECT_TRUE(test::temporaries(dir).empty());
}

TEST(Cli, SynthInfoSlicesExportImportResample) {
    auto dir = test::scratch_dir();
    auto r = run_slf("synth --size 24 --directions parabolic:4 -o " + q(dir / "s.exr") + " --mesh-out " + q(dir / "s.obj"), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(fs::exists(dir / "s.obj"));
    r = run_slf("info --json " + q(dir / "s.exr"), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["width"], 24);
    EXPECT_EQ(j["directions"], 16);
    EXPECT_EQ(j["direction_set"], "parabolic:4");
    EXPECT_EQ(j["pixel_type"], "half");
    EXPECT_GT(j["valid_texels"].get<int>(), 300);
    EXPECT_EQ(j["non_finite"], 0);
    r = run_slf("info " + q(dir / "s.exr"), dir);
    EXPECT_NE(r.out.find("24 x 24 texels"), std::string::npos) << r.out;

    r = run_slf("slices --count 5 " + q(dir / "s.exr") + " -o " + q(dir / "sheet.png"), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_GT(fs::file_size(dir / "sheet.png"), 1000u);

    ASSERT_EQ(run_slf("export " + q(dir / "s.exr") + " -o " + q(dir / "views"), dir).status, 0);
    ASSERT_EQ(run_slf("import " + q(dir / "views") + " -o " + q(dir / "back.exr"), dir).status, 0);
    SurfaceLightField a = read_slf_exr(dir / "s.exr"), b = read_slf_exr(dir / "back.exr");
    EXPECT_EQ(b.directions().name(), "parabolic:4");
    for (size_t i = 0; i < a.value_count(); ++i) ASSERT_EQ(a.data()[i], b.data()[i]);  // HALF -> HALF: lossless

    ASSERT_EQ(run_slf("resample " + q(dir / "s.exr") + " --directions ubo81 --float -o " + q(dir / "u.exr"), dir).status, 0);
    SlfFileInfo info = read_slf_exr_info(dir / "u.exr");
    EXPECT_EQ(info.directions.name(), "ubo81");
    EXPECT_EQ(info.pixel_type, ExrPixelType::Float);
    EXPECT_TRUE(test::temporaries(dir).empty());
}

TEST(Cli, BadInputsExitTwoWithFileExpectedFound) {
    auto dir = test::scratch_dir();
    ASSERT_EQ(run_slf("synth --size 16 --directions parabolic:2 -o " + q(dir / "s.exr"), dir).status, 0);
    std::ifstream in(dir / "s.exr", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(dir / "cut.exr", std::ios::binary).write(bytes.data(), std::streamsize(bytes.size() / 2));
    std::ofstream(dir / "junk.exr") << "junk";
    fs::create_directories(dir / "empty");
    fs::create_directories(dir / "lower");
    std::ofstream(dir / "lower" / "directions.json") << R"({"directions": [[0, 0.6, -0.8]], "files": ["a.exr"]})";
    fs::create_directories(dir / "nonunit");
    std::ofstream(dir / "nonunit" / "directions.json") << R"({"directions": [[0, 0, 3]], "files": ["a.exr"]})";
    struct Case {
        std::string args, expected;
    };
    const Case cases[] = {
        {"info " + q(dir / "missing.exr"), "missing.exr: expected an existing file, found no such file"},
        {"info " + q(dir / "cut.exr"), "cut.exr: expected a readable OpenEXR file"},
        {"info " + q(dir / "junk.exr"), "junk.exr: expected a readable OpenEXR file"},
        {"slices " + q(dir / "cut.exr") + " -o " + q(dir / "o.png"), "cut.exr"},
        {"export " + q(dir / "junk.exr") + " -o " + q(dir / "o"), "junk.exr"},
        {"import " + q(dir / "empty") + " -o " + q(dir / "o.exr"), "expected a directions manifest, found an empty folder"},
        {"import " + q(dir / "lower") + " -o " + q(dir / "o.exr"), "in the upper hemisphere"},
        {"import " + q(dir / "nonunit") + " -o " + q(dir / "o.exr"), "unit direction 0"},
        {"resample " + q(dir / "s.exr") + " --directions hemicube:3 -o " + q(dir / "o.exr"), "hemicube:N with even"},
        {"slices " + q(dir / "s.exr") + " --pick 9 -o " + q(dir / "o.png"), "direction indices below 4"},
    };
    for (const auto& c : cases) {
        auto r = run_slf(c.args, dir);
        EXPECT_EQ(r.status, 2) << c.args << "\n" << r.err;
        EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
        EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.args << "\n" << r.err;
        EXPECT_TRUE(r.out.empty()) << r.out;
    }
    EXPECT_FALSE(fs::exists(dir / "o.exr"));
    EXPECT_FALSE(fs::exists(dir / "o.png"));
    EXPECT_TRUE(test::temporaries(dir).empty());
}

TEST(Cli, StandardToolsReadWhatSlfWrites) {
    // docs/file-formats.md: exrheader and oiiotool --info must read raw SLF files.
    auto dir = test::scratch_dir();
    ASSERT_EQ(run_slf("synth --size 16 --directions parabolic:2 -o " + q(dir / "s.exr"), dir).status, 0);
    // parabolic:2 = 4 views + the mask part.
    const std::pair<std::string, std::string> tools[] = {{"exrheader", "view_003"}, {"oiiotool --info -v", "5 subimages"}};
    for (const auto& [tool, expected] : tools) {
        const std::string cmd = tool + " " + q(dir / "s.exr") + " > " + q(dir / "tool.txt") + " 2>&1";
        ASSERT_EQ(std::system(cmd.c_str()), 0) << tool;
        std::ifstream in(dir / "tool.txt");
        const std::string text((std::istreambuf_iterator<char>(in)), {});
        EXPECT_NE(text.find("slf:directionSet"), std::string::npos) << tool << ":\n" << text;
        EXPECT_NE(text.find(expected), std::string::npos) << tool << ":\n" << text;
    }
}

TEST(Cli, NanValuesAreCountedByInfoAndRefusedElsewhere) {
    auto dir = test::scratch_dir();
    SurfaceLightField slf(4, 4, DirectionSet::parabolic(2));
    slf.set_radiance(3, 1, Vec3f(NAN, 1, INFINITY));
    SlfWriteOptions o;
    o.pixel_type = ExrPixelType::Float;
    write_slf_exr(dir / "nan.exr", slf, o);
    auto r = run_slf("info --json " + q(dir / "nan.exr"), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["non_finite"], 2);
    r = run_slf("slices " + q(dir / "nan.exr") + " -o " + q(dir / "o.png"), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("2 NaN/Inf values (first at texel (3, 0), direction 1"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

nlohmann::json info_json(const fs::path& file, const fs::path& dir) {
    auto r = test::run_slf("info --json '" + file.string() + "'", dir);
    EXPECT_EQ(r.status, 0) << r.err;
    return r.status == 0 ? nlohmann::json::parse(r.out) : nlohmann::json::object();
}

// Provenance: what each command writes into its SLF, what `slf info` shows, and the
// checks it enables -- generate refuses an outgoing SLF, render a mesh the SLF was not made on
// (a warning with --force), swap adopts the warm start's uv scale and cluster count.
TEST(Cli, ProvenanceIsWrittenShownAndChecked) {
    auto dir = test::scratch_dir();
    auto must = [&](const std::string& args) {
        auto r = test::run_slf(args, dir);
        EXPECT_EQ(r.status, 0) << args << ": " << r.err;
        return r;
    };
    must("synth --size 16 --directions parabolic:2 -o " + q(dir / "s.exr") + " --mesh-out " + q(dir / "m.obj"));
    must("synth --size 16 --directions parabolic:2 -o " + q(dir / "s3.exr") + " --mesh-resolution 3 --mesh-out " + q(dir / "m3.obj"));
    must("btf make lambert:0.5 --size 2 --directions parabolic:8 -o " + q(dir / "b.btf.exr"));  // views near every output view
    const nlohmann::json s = info_json(dir / "s.exr", dir)["provenance"];
    EXPECT_EQ(s["kind"], "synthetic");
    EXPECT_EQ(s["tool"], "slf synth");
    const std::string mesh = s.value("mesh_hash", "");
    EXPECT_EQ(mesh.rfind("fnv1a64:", 0), 0u) << s.dump();
    EXPECT_NE(info_json(dir / "s3.exr", dir)["provenance"].value("mesh_hash", ""), mesh);

    // generate: outgoing, with the BTF, the uv scale and the incoming SLF's directions; the mesh kept.
    must("generate " + q(dir / "s.exr") + " --btf " + q(dir / "b.btf.exr") + " --uv-scale 2 --basis naive -o " + q(dir / "lo.exr"));
    const nlohmann::json lo = info_json(dir / "lo.exr", dir)["provenance"];
    EXPECT_EQ(lo["kind"], "outgoing");
    EXPECT_EQ(lo["btf"], (dir / "b.btf.exr").string());
    EXPECT_EQ(lo["uv_scale"], 2.0);
    EXPECT_EQ(lo["source_directions"], "parabolic:2");
    EXPECT_EQ(lo["mesh_hash"], mesh);
    EXPECT_EQ(lo["tool"], "slf generate");
    auto r = test::run_slf("generate " + q(dir / "lo.exr") + " --btf " + q(dir / "b.btf.exr") + " -o " + q(dir / "lo2.exr"), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("expected an incoming SLF"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "lo2.exr"));

    // compress and decompress keep it; info shows a .slfc too.
    must("compress " + q(dir / "lo.exr") + " -o " + q(dir / "lo.slfc") + " --clusters 3 --components 1 --iterations 2 --no-checkpoint");
    const nlohmann::json c = info_json(dir / "lo.slfc", dir);
    EXPECT_EQ(c["format"], "slf-compressed");
    EXPECT_EQ(c["clusters"], 3);
    EXPECT_EQ(c["provenance"], lo);
    must("decompress " + q(dir / "lo.slfc") + " -o " + q(dir / "d.exr"));
    EXPECT_EQ(info_json(dir / "d.exr", dir)["provenance"], lo);
    r = must("info " + q(dir / "lo.slfc"));
    EXPECT_NE(r.out.find("provenance:  outgoing"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("uv scale 2"), std::string::npos) << r.out;

    // swap --warm-start: the warm start's uv scale (2) and cluster count (3) unless given.
    r = must("swap " + q(dir / "s.exr") + " --btf " + q(dir / "b.btf.exr") + " --basis lights --no-cache --components 1 --warm-start " +
             q(dir / "lo.slfc") + " -o " + q(dir / "sw.slfc") + " --json");
    const nlohmann::json sw = nlohmann::json::parse(r.out);
    EXPECT_EQ(sw["clusters"], 3);
    EXPECT_EQ(sw["uv_scale"], 2.0);
    const nlohmann::json swp = info_json(dir / "sw.slfc", dir)["provenance"];
    EXPECT_EQ(swp["kind"], "outgoing");
    EXPECT_EQ(swp["uv_scale"], 2.0);
    EXPECT_EQ(swp["tool"], "slf swap");
    r = must("swap " + q(dir / "s.exr") + " --btf " + q(dir / "b.btf.exr") + " --basis lights --no-cache --components 1 --warm-start " +
             q(dir / "lo.slfc") + " --uv-scale 4 -o " + q(dir / "sw4.slfc") + " --json");
    EXPECT_EQ(nlohmann::json::parse(r.out)["uv_scale"], 4.0);
    r = test::run_slf(
        "swap " + q(dir / "lo.exr") + " --btf " + q(dir / "b.btf.exr") + " --basis lights --no-cache -o " + q(dir / "x.slfc"), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("expected an incoming SLF"), std::string::npos) << r.err;

    // render: the mesh it was made on (written as OBJ and read back: the same hash) renders, another
    // is refused, or rendered with a warning under --force.
    const std::string render = "render " + q(dir / "lo.slfc") + " --cpu --size 32x24 -o ";
    must(render + q(dir / "ok.png") + " --mesh " + q(dir / "m.obj"));
    r = test::run_slf(render + q(dir / "no.png") + " --mesh " + q(dir / "m3.obj"), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("error: --mesh: expected the mesh"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(mesh), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "no.png"));
    r = must(render + q(dir / "forced.png") + " --mesh " + q(dir / "m3.obj") + " --force");
    EXPECT_NE(r.err.find("warning: --mesh"), std::string::npos) << r.err;
    EXPECT_TRUE(fs::exists(dir / "forced.png"));
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// slf eval compares any two SLFs: raw vs raw, raw vs .slfc either way round, and
// over different direction sets (the reference resampled to the input's) -- against errors
// computed by hand.
TEST(Cli, EvalComparesAnyTwoSlfsAgainstHandComputedErrors) {
    auto dir = test::scratch_dir();
    // Reference: radiance 1 + d in direction d (every channel, every texel) over parabolic:2;
    // input: the same plus 0.5 in direction 0. Relative RMS = sqrt(0.5^2 / sum_d (1 + d)^2)
    // = sqrt(0.25 / 30); the four directions of parabolic:2 have equal solid angles (symmetry),
    // so the solid-angle-weighted value is the same.
    const DirectionSet p2 = DirectionSet::parabolic(2);
    SurfaceLightField ref(4, 4, p2), in(4, 4, p2);
    for (std::size_t t = 0; t < ref.texel_count(); ++t)
        for (std::size_t d = 0; d < 4; ++d) {
            ref.set_radiance(t, d, Vec3f::Constant(1.0f + d));
            in.set_radiance(t, d, Vec3f::Constant(1.0f + d + (d == 0 ? 0.5f : 0.0f)));
        }
    SlfWriteOptions fo;
    fo.pixel_type = ExrPixelType::Float;
    write_slf_exr(dir / "ref.exr", ref, fo);
    write_slf_exr(dir / "in.exr", in, fo);
    auto eval = [&](const std::string& a, const std::string& b) {
        auto r = run_slf("eval " + q(dir / a) + " " + q(dir / b) + " --json", dir);
        EXPECT_EQ(r.status, 0) << a << " " << b << ": " << r.err;
        return r.status == 0 ? nlohmann::json::parse(r.out) : nlohmann::json::object();
    };
    const double expected = std::sqrt(0.25 / 30.0);
    nlohmann::json j = eval("ref.exr", "in.exr");
    EXPECT_NEAR(j["relative_rms"].get<double>(), expected, 1e-6);
    EXPECT_NEAR(j["relative_rms_solid_angle"].get<double>(), expected, 1e-6);
    EXPECT_NEAR(j["max_error"].get<double>(), 0.5, 1e-6);
    EXPECT_EQ(j["values"], 4 * 4 * 4 * 3);

    // Constant fields: 1 (reference) and 1.1 (input), relative RMS 0.1 whatever the directions.
    // A constant resamples to itself, and compresses exactly (the cluster mean; weights 0).
    SurfaceLightField one(4, 4, DirectionSet::parabolic(4)), more(4, 4, p2);
    for (std::size_t t = 0; t < one.texel_count(); ++t) {
        for (std::size_t d = 0; d < one.direction_count(); ++d) one.set_radiance(t, d, Vec3f::Constant(1.0f));
        for (std::size_t d = 0; d < more.direction_count(); ++d) more.set_radiance(t, d, Vec3f::Constant(1.1f));
    }
    write_slf_exr(dir / "one.exr", one, fo);
    write_slf_exr(dir / "more.exr", more, fo);
    ASSERT_EQ(run_slf("compress " + q(dir / "one.exr") + " -o " + q(dir / "one.slfc") +
                          " --clusters 1 --components 1 --iterations 2 --no-checkpoint",
                      dir)
                  .status,
              0);
    ASSERT_EQ(run_slf("compress " + q(dir / "more.exr") + " -o " + q(dir / "more.slfc") +
                          " --clusters 1 --components 1 --iterations 2 --no-checkpoint",
                      dir)
                  .status,
              0);
    // float 1.1 is 1.10000002384; HALF weights of 0 are exact: 1e-6 covers float arithmetic.
    constexpr double kTol = 1e-6;
    j = eval("one.exr", "more.exr");  // parabolic:4 reference resampled to parabolic:2
    EXPECT_NEAR(j["relative_rms"].get<double>(), 0.1, kTol);
    EXPECT_EQ(j["reference_resampled_to"], "parabolic:2");
    EXPECT_NEAR(eval("one.exr", "more.slfc")["relative_rms"].get<double>(), 0.1, kTol);   // raw vs .slfc (parabolic:8)
    EXPECT_NEAR(eval("one.slfc", "more.exr")["relative_rms"].get<double>(), 0.1, kTol);   // .slfc vs raw
    EXPECT_NEAR(eval("one.slfc", "more.slfc")["relative_rms"].get<double>(), 0.1, kTol);  // .slfc vs .slfc
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// The default render camera frames the object: a mesh 10 x larger and 20 units off
// the origin (rendered with --force: it is not the SLF's own) fills the picture without touching
// its border, where a fixed orbit:30,20,3 about the origin would not see it whole.
TEST(Cli, DefaultRenderCameraFramesTheMesh) {
    auto dir = test::scratch_dir();
    ASSERT_EQ(run_slf("synth --size 16 --directions parabolic:2 -o " + q(dir / "s.exr") + " --mesh-out " + q(dir / "m.obj"), dir).status,
              0);
    ASSERT_EQ(run_slf("compress " + q(dir / "s.exr") + " -o " + q(dir / "s.slfc") +
                          " --clusters 2 --components 1 --iterations 2 --no-checkpoint",
                      dir)
                  .status,
              0);
    {
        std::ifstream in(dir / "m.obj");
        std::ofstream out(dir / "big.obj");
        for (std::string line; std::getline(in, line);) {
            if (line.rfind("v ", 0) == 0) {
                float x = 0, y = 0, z = 0;
                std::sscanf(line.c_str(), "v %f %f %f", &x, &y, &z);
                out << "v " << 10 * x + 20 << " " << 10 * y << " " << 10 * z << "\n";
            } else {
                out << line << "\n";
            }
        }
    }
    auto r = run_slf("render " + q(dir / "s.slfc") + " --mesh " + q(dir / "big.obj") + " --force --cpu --size 64x48 -o " +
                         q(dir / "f.png") + " --hdr " + q(dir / "f.exr"),
                     dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const RgbaImage img = read_rgba_exr(dir / "f.exr");
    int x0 = img.width, x1 = -1, y0 = img.height, y1 = -1;
    std::size_t covered = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const float* p = &img.rgba[(static_cast<std::size_t>(y) * img.width + x) * 4];
            if (p[0] + p[1] + p[2] <= 0) continue;
            ++covered, x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
    ASSERT_GT(covered, 0u);
    // Framed: the sphere of the bounds fits the height with a 5 % margin, so the object spans
    // most of it (a cube-sphere's silhouette is within its bounding sphere) and touches no edge.
    EXPECT_GT(y1 - y0 + 1, img.height / 2) << y0 << ".." << y1;
    EXPECT_GT(x0, 0);
    EXPECT_GT(y0, 0);
    EXPECT_LT(x1, img.width - 1);
    EXPECT_LT(y1, img.height - 1);
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// bake --quality: preview by default (128^2, hemicube:8, 8 spp: minutes), final the
// paper-scale settings (512^2, hemicube = 768 directions, 16 spp), explicit options winning; an
// estimated time printed before the bake (from a timed 32^2, 1-spp sample).
TEST(Cli, BakeQualityPresetsAndTimeEstimate) {
    auto dir = test::scratch_dir();
    auto r = run_slf("bake incoming --help", dir);
    EXPECT_NE(r.out.find("=preview"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("in [1 - 8192]=128"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("--directions TEXT=hemicube:8"), std::string::npos) << r.out;
    r = run_slf("bake incoming sphere-furnace --quality final --size 8 --spp 1 --no-checkpoint --json -o " + q(dir / "f.exr"), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["directions"], "hemicube");  // final's 768 directions; --size and --spp given win
    EXPECT_EQ(j["size"], 8);
    EXPECT_EQ(j["spp"], 1);
    EXPECT_EQ(j["estimated_seconds"], 0.0);  // no larger than the sample: no estimate
    r = run_slf("bake incoming sphere-furnace --size 40 --spp 2 --no-checkpoint --json -o " + q(dir / "p.exr"), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["directions"], "hemicube:8");  // preview's
    EXPECT_GT(j["estimated_seconds"].get<double>(), 0.0);
    // (The status line "estimate: about ... (basis: ...)" goes to the progress sink, silent under
    // the --quiet the tests run with.)
    r = run_slf("bake outgoing sphere-furnace --quality best -o " + q(dir / "x.exr"), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("--quality"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace slf
