// slf view reloads the files it shows when they change on disk (apps/viewer/file_watcher.h),
// tested end to end without timing: the viewer looks at its files every frame
// (--watch-interval 0) and the hidden --test-replace FRAME SRC DEST replaces a file after frame
// FRAME, as slfkit's writers do (a temporary renamed over it). The change is seen at the next
// frame and settled at the one after, so the screenshot at the last frame shows the new file --
// compared with `slf render` of it (GLX under Xvfb vs headless EGL, the tolerances of
// ViewerSmoke) -- or, for a corrupt replacement, still the old one, with one warning line.
#include "png_util.h"
#include "test_util.h"
#include "viewer_test_util.h"
#include "xvfb_run.h"

#include "slf/core/error.h"
#include "slf/render/gl_context.h"

#include <cstdlib>
#include <optional>

namespace slf {
namespace {

using test::no_gl_reason;

namespace fs = std::filesystem;

// Viewer screenshot (GLX under Xvfb, llvmpipe) vs headless render (EGL) of the same file,
// camera, size and tone mapper: 8-bit codes, as ViewerSmoke bounds the viewer without a reload.
constexpr double kMeanCodeTolerance = 1.0;
constexpr double kMaxFractionOff = 0.01;  // pixels differing by more than 8 codes
// The two SLFs of the test differ visibly: a mean difference of many codes (measured ~6).
constexpr double kDistinctMeanCodes = 2.0;

struct Diff {
    double mean = 0, fraction_off = 0;
};

Diff diff(const std::vector<unsigned char>& a, const std::vector<unsigned char>& b) {
    Diff d;
    EXPECT_EQ(a.size(), b.size());
    if (a.size() != b.size() || a.empty()) return {1e9, 1};
    std::size_t off = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const int e = std::abs(a[i] - b[i]);
        d.mean += e;
        off += e > 8;
    }
    d.mean /= static_cast<double>(a.size());
    d.fraction_off = static_cast<double>(off) / static_cast<double>(a.size());
    return d;
}

struct ViewRun {
    int status = -1;
    std::string out, err;
};

std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

ViewRun run_view(const std::string& args, const fs::path& dir) {
    const std::string cmd = test::xvfb_run() + SLF_BINARY + " --quiet view " + args + " >" + (dir / "view_out.txt").string() + " 2>" +
                            (dir / "view_err.txt").string();
    const int raw = std::system(cmd.c_str());
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : 128, slurp(dir / "view_out.txt"), slurp(dir / "view_err.txt")};
}

std::vector<std::string> warning_lines(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        if (line.rfind("warning:", 0) == 0) lines.push_back(line);
    return lines;
}

// One SLF compressed twice (16 clusters x 4 components, and 1 x 0: another picture of the same
// object), a corrupt copy of the second (its first half) and the mesh.
struct Files {
    fs::path dir, a, b, corrupt, obj;
    Files() {
        dir = fs::temp_directory_path() / ("slfkit-view-reload-" + std::to_string(::getpid()));
        fs::create_directories(dir);
        a = dir / "a.slfc", b = dir / "b.slfc", corrupt = dir / "corrupt.slfc", obj = dir / "s.obj";
        auto r = test::run_slf("synth --size 64 -o " + (dir / "s.exr").string() + " --mesh-out " + obj.string(), dir);
        EXPECT_EQ(r.status, 0) << r.err;
        r = test::run_slf("compress " + (dir / "s.exr").string() + " -o " + a.string() + " --clusters 16 --components 4 --no-checkpoint",
                          dir);
        EXPECT_EQ(r.status, 0) << r.err;
        r = test::run_slf("compress " + (dir / "s.exr").string() + " -o " + b.string() + " --clusters 1 --components 0 --no-checkpoint",
                          dir);
        EXPECT_EQ(r.status, 0) << r.err;
        const std::string bytes = slurp(b);
        std::ofstream(corrupt, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    }
    ~Files() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
};

const Files& files() {
    static const Files f;
    return f;
}

const std::string kView = " --camera orbit:35,20,3 --msaa 1 --tonemap aces --size 160x120 ";

// `slf render` of `slfc` with the viewer's camera and settings.
std::vector<unsigned char> render(const fs::path& slfc, const fs::path& dir, const std::string& name) {
    const auto r = test::run_slf("render " + slfc.string() + " --mesh " + files().obj.string() + kView + "-o " + (dir / name).string(),
                                 dir);
    EXPECT_EQ(r.status, 0) << r.err;
    int w = 0, h = 0;
    return test::load_png(dir / name, w, h);
}

// The viewer on dir/shown.slfc (a copy of A) for `frames` frames with the scripted replacements,
// its last frame's screenshot.
std::pair<ViewRun, std::vector<unsigned char>> view_with_replacements(const fs::path& dir, const std::string& replacements, int frames) {
    fs::copy_file(files().a, dir / "shown.slfc", fs::copy_options::overwrite_existing);
    const ViewRun v = run_view((dir / "shown.slfc").string() + " --mesh " + files().obj.string() + kView + "--no-ui --watch-interval 0 " +
                                   replacements + " --frames " + std::to_string(frames) + " --screenshot " + (dir / "view.png").string(),
                               dir);
    int w = 0, h = 0;
    return {v, test::load_png(dir / "view.png", w, h)};
}

std::string replace(int frame, const fs::path& from, const fs::path& dir) {
    return " --test-replace " + std::to_string(frame) + " " + from.string() + " " + (dir / "shown.slfc").string();
}

TEST(ViewReload, AReplacedSlfcShowsWithoutARestart) {
    SLF_SKIP_WITHOUT_GL(no_gl_reason());
    const auto dir = test::scratch_dir();
    const auto ref_a = render(files().a, dir, "a.png"), ref_b = render(files().b, dir, "b.png");
    ASSERT_GT(diff(ref_a, ref_b).mean, kDistinctMeanCodes);
    // Replaced after frame 2: seen at 3, settled and read at 4; frames 4 to 6 show B.
    const auto [v, shot] = view_with_replacements(dir, replace(2, files().b, dir), 6);
    ASSERT_EQ(v.status, 0) << v.err;
    EXPECT_TRUE(warning_lines(v.err).empty()) << v.err;
    EXPECT_NE(v.out.find("reloaded " + (dir / "shown.slfc").string()), std::string::npos) << v.out;
    const Diff d = diff(shot, ref_b);
    EXPECT_LT(d.mean, kMeanCodeTolerance);
    EXPECT_LT(d.fraction_off, kMaxFractionOff);
    // Without a replacement the same run shows A (the reload is what changed the picture).
    const auto [v0, shot0] = view_with_replacements(dir, "", 6);
    ASSERT_EQ(v0.status, 0) << v0.err;
    EXPECT_LT(diff(shot0, ref_a).mean, kMeanCodeTolerance);
    EXPECT_EQ(v0.out.find("reloaded"), std::string::npos) << v0.out;
}

TEST(ViewReload, ACorruptReplacementKeepsTheOldImageWithOneWarningThenTheNextChangeLoads) {
    SLF_SKIP_WITHOUT_GL(no_gl_reason());
    const auto dir = test::scratch_dir();
    const auto ref_a = render(files().a, dir, "a.png"), ref_b = render(files().b, dir, "b.png");
    // A half-written .slfc after frame 2: read at 4, refused; A stays on screen.
    {
        const auto [v, shot] = view_with_replacements(dir, replace(2, files().corrupt, dir), 8);
        ASSERT_EQ(v.status, 0) << v.err;
        const auto warnings = warning_lines(v.err);
        ASSERT_EQ(warnings.size(), 1u) << v.err;  // once, not at every frame after
        EXPECT_EQ(warnings[0].rfind("warning: " + (dir / "shown.slfc").string() + ": not reloaded (", 0), 0u) << warnings[0];
        EXPECT_NE(warnings[0].find("showing the previous version"), std::string::npos) << warnings[0];
        const Diff d = diff(shot, ref_a);
        EXPECT_LT(d.mean, kMeanCodeTolerance);
        EXPECT_LT(d.fraction_off, kMaxFractionOff);
    }
    // The writer finishes (B over it after frame 5): the next change is read and shows.
    {
        const auto [v, shot] = view_with_replacements(dir, replace(2, files().corrupt, dir) + replace(5, files().b, dir), 9);
        ASSERT_EQ(v.status, 0) << v.err;
        EXPECT_EQ(warning_lines(v.err).size(), 1u) << v.err;
        const Diff d = diff(shot, ref_b);
        EXPECT_LT(d.mean, kMeanCodeTolerance);
        EXPECT_LT(d.fraction_off, kMaxFractionOff);
    }
}

TEST(ViewReload, CompareSlfcAndMeshAreWatchedToo) {
    SLF_SKIP_WITHOUT_GL(no_gl_reason());
    const auto dir = test::scratch_dir();
    const auto ref_b = render(files().b, dir, "b.png");
    // --compare's B slot (shown with --show-b) replaced by B: the window shows B.
    fs::copy_file(files().a, dir / "other.slfc", fs::copy_options::overwrite_existing);
    fs::copy_file(files().a, dir / "shown.slfc", fs::copy_options::overwrite_existing);
    ViewRun v = run_view((dir / "shown.slfc").string() + " --compare " + (dir / "other.slfc").string() + " --show-b --mesh " +
                             files().obj.string() + kView + "--no-ui --watch-interval 0 --test-replace 2 " + files().b.string() + " " +
                             (dir / "other.slfc").string() + " --frames 6 --screenshot " + (dir / "view.png").string(),
                         dir);
    ASSERT_EQ(v.status, 0) << v.err;
    int w = 0, h = 0;
    EXPECT_LT(diff(test::load_png(dir / "view.png", w, h), ref_b).mean, kMeanCodeTolerance);
    // A mesh replaced by one the atlas does not fit (uvs outside [0, 1]): refused, named.
    fs::copy_file(files().obj, dir / "m.obj", fs::copy_options::overwrite_existing);
    std::ofstream(dir / "big.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 3 0\nvt 0 3\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n";
    v = run_view((dir / "shown.slfc").string() + " --mesh " + (dir / "m.obj").string() + kView +
                     "--no-ui --watch-interval 0 --test-replace 2 " + (dir / "big.obj").string() + " " + (dir / "m.obj").string() +
                     " --frames 6 --screenshot " + (dir / "view2.png").string(),
                 dir);
    ASSERT_EQ(v.status, 0) << v.err;
    const auto warnings = warning_lines(v.err);
    ASSERT_EQ(warnings.size(), 1u) << v.err;
    EXPECT_EQ(warnings[0].rfind("warning: " + (dir / "m.obj").string() + ": not reloaded (", 0), 0u) << warnings[0];
}

// A scene package: one object's .slfc (the cushion) replaced (its SLF decompressed and compressed coarser: 1
// cluster, no components) -- the window from a scene camera shows what `slf render` shows of the
// package with that file; a corrupt replacement of it keeps the old picture and is named.
TEST(ViewReload, APackageObjectReplacedShowsAndACorruptOneIsNamed) {
    SLF_SKIP_WITHOUT_GL(no_gl_reason());
    const auto dir = test::scratch_dir();
    const fs::path pkg = dir / "room.slfscene";
    auto r = test::run_slf("precompute cushion-room --spp 1 --texel-density 8 -o " + pkg.string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    // The cushion: glossy, so that its coarse SLF (its mean over the views) shows differently.
    const fs::path object = pkg / "objects" / "cushion.slfc";
    ASSERT_TRUE(fs::exists(object));
    ASSERT_EQ(test::run_slf("decompress " + object.string() + " -o " + (dir / "raw.exr").string(), dir).status, 0);
    r = test::run_slf("compress " + (dir / "raw.exr").string() + " -o " + (dir / "coarse.slfc").string() +
                          " --clusters 1 --components 0 --no-checkpoint",
                      dir);
    ASSERT_EQ(r.status, 0) << r.err;
    {
        const std::string bytes = slurp(object);
        std::ofstream(dir / "cut.slfc", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    }
    // The references: the package as it is, and with the coarse file in place.
    const std::string opts = " --camera corner --msaa 1 --tonemap aces --size 160x120 ";
    fs::copy(pkg, dir / "coarse.slfscene", fs::copy_options::recursive);
    fs::copy_file(dir / "coarse.slfc", dir / "coarse.slfscene" / "objects" / object.filename(), fs::copy_options::overwrite_existing);
    auto render_png = [&](const fs::path& package, const std::string& name) {
        const auto rr = test::run_slf("render " + package.string() + opts + "-o " + (dir / name).string(), dir);
        EXPECT_EQ(rr.status, 0) << rr.err;
        int w = 0, h = 0;
        return test::load_png(dir / name, w, h);
    };
    const auto before = render_png(pkg, "before.png"), after = render_png(dir / "coarse.slfscene", "after.png");
    ASSERT_GT(diff(before, after).mean, 0.5) << "the replaced object must change the picture";
    auto view = [&](const std::string& replacements, int frames) {
        const ViewRun v = run_view(pkg.string() + opts + "--no-ui --watch-interval 0 " + replacements + " --frames " +
                                       std::to_string(frames) + " --screenshot " + (dir / "view.png").string(),
                                   dir);
        int w = 0, h = 0;
        return std::pair{v, test::load_png(dir / "view.png", w, h)};
    };
    // Corrupt first: the old picture, one warning naming the object's file.
    const fs::path original = dir / "original.slfc";
    fs::copy_file(object, original);
    {
        const auto [v, shot] = view("--test-replace 2 " + (dir / "cut.slfc").string() + " " + object.string(), 7);
        ASSERT_EQ(v.status, 0) << v.err;
        const auto warnings = warning_lines(v.err);
        ASSERT_EQ(warnings.size(), 1u) << v.err;
        EXPECT_EQ(warnings[0].rfind("warning: " + object.string() + ": not reloaded (", 0), 0u) << warnings[0];
        const Diff d = diff(shot, before);
        EXPECT_LT(d.mean, kMeanCodeTolerance);
        EXPECT_LT(d.fraction_off, kMaxFractionOff);
    }
    fs::copy_file(original, object, fs::copy_options::overwrite_existing);
    {
        const auto [v, shot] = view("--test-replace 2 " + (dir / "coarse.slfc").string() + " " + object.string(), 7);
        ASSERT_EQ(v.status, 0) << v.err;
        EXPECT_TRUE(warning_lines(v.err).empty()) << v.err;
        EXPECT_NE(v.out.find("reloaded " + object.string()), std::string::npos) << v.out;
        const Diff d = diff(shot, after);
        EXPECT_LT(d.mean, kMeanCodeTolerance);
        EXPECT_LT(d.fraction_off, kMaxFractionOff);
    }
}

}  // namespace
}  // namespace slf
