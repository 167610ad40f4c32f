// slf render and slf view from the command line: outputs, clear errors, the viewer under Xvfb.
#include "png_util.h"
#include "test_util.h"
#include "xvfb_run.h"

#include "slf/core/error.h"
#include "slf/slf/exr_io.h"

#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

#include <cstdlib>

namespace slf {

namespace test {
std::vector<unsigned char> load_png(const std::filesystem::path& p, int& w, int& h) {
    int n = 0;
    unsigned char* px = stbi_load(p.string().c_str(), &w, &h, &n, 3);
    if (!px) return {};
    std::vector<unsigned char> v(px, px + static_cast<std::size_t>(w) * h * 3);
    stbi_image_free(px);
    return v;
}
}  // namespace test

namespace {

// Viewer screenshot (GLX under Xvfb, llvmpipe) vs headless render (EGL): 8-bit codes.
constexpr double kViewerMeanCodeTolerance = 1.0;
constexpr double kViewerMaxFractionOff = 0.01;  // pixels differing by more than 8 codes

struct Data {
    std::filesystem::path dir, slfc, obj;
};

const Data& data() {
    static const Data d = [] {
        Data x;
        x.dir = std::filesystem::temp_directory_path() / ("slfkit-render-cli-" + std::to_string(::getpid()));
        std::filesystem::create_directories(x.dir);
        x.slfc = x.dir / "s.slfc";
        x.obj = x.dir / "s.obj";
        auto r = test::run_slf("synth --size 64 -o " + (x.dir / "s.exr").string() + " --mesh-out " + x.obj.string(), x.dir);
        EXPECT_EQ(r.status, 0) << r.err;
        r = test::run_slf("compress " + (x.dir / "s.exr").string() + " -o " + x.slfc.string() + " --clusters 16 --components 4", x.dir);
        EXPECT_EQ(r.status, 0) << r.err;
        return x;
    }();
    return d;
}

TEST(RenderCli, WritesPngAndExrForEveryViewOfATurntable) {
    const Data& d = data();
    const auto dir = test::scratch_dir();
    const auto r = test::run_slf("render " + d.slfc.string() + " --mesh " + d.obj.string() +
                                     " --size 120x80 --views 3 --msaa 4 --filter trilinear --tonemap agx --auto-exposure -o " +
                                     (dir / "v.png").string() + " --hdr " + (dir / "v.exr").string(),
                                 dir);
    ASSERT_EQ(r.status, 0) << r.err;
    for (int i = 0; i < 3; ++i) {
        int w = 0, h = 0;
        EXPECT_EQ(test::load_png(dir / fmt::format("v_{:03d}.png", i), w, h).size(), 120u * 80u * 3u);
        const RgbaImage hdr = read_rgba_exr(dir / fmt::format("v_{:03d}.exr", i));
        EXPECT_EQ(hdr.width, 120);
        float maxv = 0;
        for (float v : hdr.rgba) maxv = std::max(maxv, v);
        EXPECT_GT(maxv, 0.0f);
    }
    EXPECT_TRUE(test::temporaries(dir).empty());
}

TEST(RenderCli, GpuAndCpuRenderersAgree) {
    const Data& d = data();
    const auto dir = test::scratch_dir();
    const std::string common = "render " + d.slfc.string() + " --mesh " + d.obj.string() +
                               " --size 96x96 --msaa 1 --camera orbit:20,10,3 ";
    for (const std::string shading : {"texel", "fragment"}) {
        const std::string opts = common + "--shading " + shading + " ";
        ASSERT_EQ(test::run_slf(opts + "-o " + (dir / "g.png").string() + " --hdr " + (dir / "g.exr").string(), dir).status, 0);
        ASSERT_EQ(test::run_slf(opts + "--cpu -o " + (dir / "c.png").string() + " --hdr " + (dir / "c.exr").string(), dir).status, 0);
        const RgbaImage g = read_rgba_exr(dir / "g.exr"), c = read_rgba_exr(dir / "c.exr");
        double diff = 0, sum = 0;
        for (std::size_t i = 0; i < g.rgba.size(); i += 4)
            if (g.rgba[i + 3] > 0.5f && c.rgba[i + 3] > 0.5f)
                for (int k = 0; k < 3; ++k) diff += std::abs(g.rgba[i + k] - c.rgba[i + k]), sum += c.rgba[i + k];
        EXPECT_LT(diff / sum, 0.01) << shading;
    }
}

// --supersample K: the frame drawn K x larger and filtered down. Inside the object it is the
// same picture (the mean of the K^2 samples of a smooth SLF), at the silhouette it covers the
// pixel's area instead of MSAA's few samples: the mean over the frame stays within 2 %, and the
// CPU filter is the block mean (checked on a constant-per-block image).
TEST(RenderCli, SupersampledFramesFilterDown) {
    const Data& d = data();
    const auto dir = test::scratch_dir();
    const std::string common = "render " + d.slfc.string() + " --mesh " + d.obj.string() + " --size 64x48 --camera orbit:20,10,3 ";
    auto r = test::run_slf(common + "-o " + (dir / "a.png").string() + " --hdr " + (dir / "a.exr").string(), dir);
    if (r.status != 0 && r.err.find("EGL") != std::string::npos) GTEST_SKIP() << r.err;
    ASSERT_EQ(r.status, 0) << r.err;
    r = test::run_slf(common + "--supersample 3 -o " + (dir / "s.png").string() + " --hdr " + (dir / "s.exr").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    const RgbaImage a = read_rgba_exr(dir / "a.exr"), s = read_rgba_exr(dir / "s.exr");
    ASSERT_EQ(s.width, 64);
    ASSERT_EQ(s.height, 48);
    int w = 0, h = 0;
    ASSERT_FALSE(test::load_png(dir / "s.png", w, h).empty());
    EXPECT_EQ(w, 64);
    EXPECT_EQ(h, 48);
    double sa = 0, ss = 0;
    for (std::size_t i = 0; i < a.rgba.size(); i += 4)
        for (int k = 0; k < 3; ++k) sa += a.rgba[i + k], ss += s.rgba[i + k];
    ASSERT_GT(sa, 0);
    EXPECT_NEAR(ss / sa, 1.0, 0.02);
    // Refused: with the CPU renderer, and beyond the largest frame.
    r = test::run_slf(common + "--supersample 2 --cpu -o " + (dir / "c.png").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("--supersample"), std::string::npos) << r.err;
    r = test::run_slf(
        "render " + d.slfc.string() + " --mesh " + d.obj.string() + " --size 4096x2048 --supersample 4 -o " + (dir / "c.png").string(),
        dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("at most 8192 pixels a side"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "c.png"));
}

TEST(RenderCli, ClearErrors) {
    const Data& d = data();
    const auto dir = test::scratch_dir();
    // A mesh without uvs.
    {
        std::ofstream f(dir / "nouv.obj");
        f << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    }
    auto r = test::run_slf("render " + d.slfc.string() + " --mesh " + (dir / "nouv.obj").string() + " -o " + (dir / "x.png").string(),
                           dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("uv"), std::string::npos) << r.err;
    // An atlas that does not fit the mesh: uvs outside [0, 1].
    {
        std::ofstream f(dir / "big.obj");
        f << "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 3 0\nvt 0 3\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n";
    }
    r = test::run_slf("render " + d.slfc.string() + " --mesh " + (dir / "big.obj").string() + " -o " + (dir / "x.png").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("s.slfc"), std::string::npos) << r.err;
    r = test::run_slf("render " + d.slfc.string() + " --mesh " + d.obj.string() + " --tonemap filmic -o " + (dir / "x.png").string(),
                      dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("--tonemap"), std::string::npos) << r.err;
    r = test::run_slf("render " + d.slfc.string() + " --mesh " + d.obj.string() + " --shading vertex -o " + (dir / "x.png").string(),
                      dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("--shading"), std::string::npos) << r.err;
    r = test::run_slf("render " + d.slfc.string() + " --mesh " + d.obj.string() + " --camera orbit:1,2 -o " + (dir / "x.png").string(),
                      dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}

TEST(ViewerSmoke, ScreenshotUnderXvfbEqualsHeadlessRender) {
    ASSERT_EQ(std::system("command -v xvfb-run >/dev/null 2>&1"), 0) << "xvfb-run missing: run scripts/install-deps.sh";
    const Data& d = data();
    const auto dir = test::scratch_dir();
    const std::string view = " --mesh " + d.obj.string() + " --camera orbit:35,20,3 --msaa 1 --tonemap aces --exposure 0.5 ";
    const std::string cmd = test::xvfb_run() + SLF_BINARY + " --quiet view " + d.slfc.string() + view +
                            "--size 200x150 --frames 3 --screenshot " + (dir / "view.png").string() + " >" + (dir / "out.txt").string() +
                            " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << "see " << (dir / "out.txt");
    ASSERT_EQ(test::run_slf("render " + d.slfc.string() + view + "--size 200x150 -o " + (dir / "render.png").string(), dir).status, 0);
    int w1 = 0, h1 = 0, w2 = 0, h2 = 0;
    const auto a = test::load_png(dir / "view.png", w1, h1), b = test::load_png(dir / "render.png", w2, h2);
    ASSERT_EQ(w1, 200);
    ASSERT_EQ(h1, 150);
    ASSERT_EQ(a.size(), b.size());
    double mean = 0;
    std::size_t off = 0, lit = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const int e = std::abs(a[i] - b[i]);
        mean += e;
        off += e > 8;
        lit += b[i] > 20;
    }
    mean /= static_cast<double>(a.size());
    EXPECT_GT(lit, a.size() / 10);
    EXPECT_LT(mean, kViewerMeanCodeTolerance);
    EXPECT_LT(static_cast<double>(off) / static_cast<double>(a.size()), kViewerMaxFractionOff);
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// slf view's MSAA default: auto, i.e. 1 sample on llvmpipe (this machine's GL) --
// the screenshot of the default equals --msaa 1's byte for byte, and --msaa 4's differs (its
// edges are resolved from four samples).
TEST(ViewerSmoke, MsaaIsOffByDefaultOnLlvmpipe) {
    ASSERT_EQ(std::system("command -v xvfb-run >/dev/null 2>&1"), 0) << "xvfb-run missing: run scripts/install-deps.sh";
    const Data& d = data();
    const auto dir = test::scratch_dir();
    auto shot = [&](const std::string& msaa, const std::string& name) {
        const std::string cmd = test::xvfb_run() + SLF_BINARY + " --quiet view " + d.slfc.string() + " --mesh " + d.obj.string() +
                                " --camera orbit:35,20,3 " + msaa + " --size 160x120 --frames 3 --screenshot " + (dir / name).string() +
                                " >" + (dir / (name + ".txt")).string() + " 2>&1";
        EXPECT_EQ(std::system(cmd.c_str()), 0) << "see " << (dir / (name + ".txt"));
        int w = 0, h = 0;
        return test::load_png(dir / name, w, h);
    };
    const auto glinfo = test::run_slf("--version --gl", dir);
    if (glinfo.out.find("llvmpipe") == std::string::npos) GTEST_SKIP() << "not llvmpipe: " << glinfo.out;
    const auto def = shot("", "default.png"), one = shot("--msaa 1", "one.png"), four = shot("--msaa 4", "four.png");
    ASSERT_FALSE(def.empty());
    EXPECT_EQ(def, one);
    EXPECT_NE(def, four);
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// slf view --screenshot-ui: the screenshot holds the control panel drawn over the
// view; without it the 3D view alone (the same size, other pixels where the panel is).
TEST(ViewerSmoke, ScreenshotIncludesTheUiWhenAsked) {
    ASSERT_EQ(std::system("command -v xvfb-run >/dev/null 2>&1"), 0) << "xvfb-run missing: run scripts/install-deps.sh";
    const Data& d = data();
    const auto dir = test::scratch_dir();
    auto shot = [&](const std::string& extra, const std::string& name) {
        const std::string cmd = test::xvfb_run() + SLF_BINARY + " --quiet view " + d.slfc.string() + " --mesh " + d.obj.string() +
                                " --camera orbit:35,20,3 --msaa 1 " + extra + " --size 320x240 --frames 3 --screenshot " +
                                (dir / name).string() + " >" + (dir / (name + ".txt")).string() + " 2>&1";
        EXPECT_EQ(std::system(cmd.c_str()), 0) << "see " << (dir / (name + ".txt"));
        int w = 0, h = 0;
        auto px = test::load_png(dir / name, w, h);
        EXPECT_EQ(w, 320);
        EXPECT_EQ(h, 240);
        return px;
    };
    const auto plain = shot("", "plain.png"), ui = shot("--screenshot-ui", "ui.png"),
               hidden = shot("--screenshot-ui --no-ui", "hidden.png");
    ASSERT_EQ(plain.size(), ui.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < plain.size(); ++i) differ += plain[i] != ui[i];
    EXPECT_GT(differ, plain.size() / 50) << "the panel covers part of the window";
    EXPECT_EQ(plain, hidden);  // no panel shown: the window is the 3D view
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// slf view without --camera frames the object: a mesh 10 x larger and 20 units off
// the origin fills the screenshot without touching its border.
TEST(ViewerSmoke, DefaultCameraFramesTheObject) {
    ASSERT_EQ(std::system("command -v xvfb-run >/dev/null 2>&1"), 0) << "xvfb-run missing: run scripts/install-deps.sh";
    const Data& d = data();
    const auto dir = test::scratch_dir();
    {
        std::ifstream in(d.obj);
        std::ofstream out(dir / "big.obj");
        for (std::string line; std::getline(in, line);) {
            float x = 0, y = 0, z = 0;
            if (line.rfind("v ", 0) == 0 && std::sscanf(line.c_str(), "v %f %f %f", &x, &y, &z) == 3)
                out << "v " << 10 * x + 20 << " " << 10 * y << " " << 10 * z << "\n";
            else out << line << "\n";
        }
    }
    const std::string cmd = test::xvfb_run() + SLF_BINARY + " --quiet view " + d.slfc.string() + " --mesh " + (dir / "big.obj").string() +
                            " --no-ui --size 160x120 --frames 3 --screenshot " + (dir / "v.png").string() + " >" +
                            (dir / "v.txt").string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << "see " << (dir / "v.txt");
    int w = 0, h = 0;
    const auto px = test::load_png(dir / "v.png", w, h);
    ASSERT_EQ(w, 160);
    int x0 = w, x1 = -1, y0 = h, y1 = -1;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = (static_cast<std::size_t>(y) * w + x) * 3;
            if (px[i] + px[i + 1] + px[i + 2] == 0) continue;
            x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
    ASSERT_GE(x1, 0) << "nothing drawn";
    EXPECT_GT(y1 - y0 + 1, h / 2) << y0 << ".." << y1;
    EXPECT_GT(x0, 0);
    EXPECT_GT(y0, 0);
    EXPECT_LT(x1, w - 1);
    EXPECT_LT(y1, h - 1);
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// slf view --compare: A/B of two .slfc of one object -- with --show-b the window
// shows B exactly as `slf view B` does, and not A; a .slfc of another atlas is refused.
TEST(ViewerSmoke, CompareShowsTheSecondSlfcOfTheSameObject) {
    ASSERT_EQ(std::system("command -v xvfb-run >/dev/null 2>&1"), 0) << "xvfb-run missing: run scripts/install-deps.sh";
    const Data& d = data();
    const auto dir = test::scratch_dir();
    // B: the same SLF compressed coarser (1 cluster, no components): another picture of the object.
    ASSERT_EQ(test::run_slf("compress " + (d.dir / "s.exr").string() + " -o " + (dir / "b.slfc").string() +
                                " --clusters 1 --components 0 --no-checkpoint",
                            dir)
                  .status,
              0);
    auto shot = [&](const std::string& input, const std::string& extra, const std::string& name) {
        const std::string cmd = test::xvfb_run() + SLF_BINARY + " --quiet view " + input + " --mesh " + d.obj.string() +
                                " --camera orbit:35,20,3 --msaa 1 --no-ui " + extra + " --size 160x120 --frames 3 --screenshot " +
                                (dir / name).string() + " >" + (dir / (name + ".txt")).string() + " 2>&1";
        const int rc = std::system(cmd.c_str());
        int w = 0, h = 0;
        return std::pair{rc, test::load_png(dir / name, w, h)};
    };
    const std::string b = (dir / "b.slfc").string();
    const auto [rc_a, a] = shot(d.slfc.string(), "", "a.png");
    const auto [rc_b, only_b] = shot(b, "", "b.png");
    const auto [rc_ab, ab] = shot(d.slfc.string(), "--compare " + b + " --show-b", "ab.png");
    const auto [rc_aa, aa] = shot(d.slfc.string(), "--compare " + b, "aa.png");
    ASSERT_EQ(rc_a, 0);
    ASSERT_EQ(rc_b, 0);
    ASSERT_EQ(rc_ab, 0) << "see " << (dir / "ab.png.txt");
    ASSERT_EQ(rc_aa, 0);
    EXPECT_EQ(ab, only_b);
    EXPECT_EQ(aa, a);
    EXPECT_NE(a, only_b);
    // Another object's .slfc (another atlas size): refused with one error line.
    ASSERT_EQ(test::run_slf("synth --size 8 --directions parabolic:2 -o " + (dir / "o.exr").string(), dir).status, 0);
    ASSERT_EQ(test::run_slf("compress " + (dir / "o.exr").string() + " -o " + (dir / "o.slfc").string() +
                                " --clusters 1 --components 0 --no-checkpoint",
                            dir)
                  .status,
              0);
    const auto [rc_bad, bad] = shot(d.slfc.string(), "--compare " + (dir / "o.slfc").string(), "bad.png");
    EXPECT_EQ(WEXITSTATUS(rc_bad), 2);
    std::ifstream log(dir / "bad.png.txt");
    const std::string text((std::istreambuf_iterator<char>(log)), {});
    EXPECT_NE(text.find("error: --compare: expected a .slfc of the same object"), std::string::npos) << text;
}

}  // namespace
}  // namespace slf
