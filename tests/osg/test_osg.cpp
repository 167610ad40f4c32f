// osgSLF (src/osg): the same package and camera rendered by OpenSceneGraph with the kit
// (osgslf_render: an OSG pbuffer under Xvfb, RGBA16F target) and by `slf render` agree, in both
// shading spaces; the osgDB plugin reads packages and single .slfc files; bad input comes back
// as a ReadResult naming the file; a context older than GL 4.5 fails with one line.
#include "osgSLF/osgSLF.h"

#include "slf/slf/exr_io.h"

#include "test_util.h"
#include "xvfb_run.h"

#include <osg/DisplaySettings>
#include <osg/MatrixTransform>
#include <osgDB/ReadFile>
#include <osgDB/Registry>
#include <osgGA/TrackballManipulator>

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <optional>
#include <thread>

namespace slf {
namespace {

namespace fs = std::filesystem;

// Two SLF objects (a glossy ball over a floor), the ceiling lamp they are lit by and a wall lamp
// in view (the package's emitters, drawn with their radiance by both renderers). The ball's
// 32^2 atlas makes its radiance atlas a GL mip chain, the floor's 24^2 the packed layout.
constexpr const char* kScene = R"({"version": 1,
 "objects": [
   {"name": "ball", "builtin": "sphere", "transform": {"translate": [0, 0, 0.5], "scale": 0.3},
    "material": {"diffuse": 0.6, "specular": 0.5, "roughness": 0.2}, "atlas_size": 32},
   {"name": "floor", "quad": {"corner": [-1, -1, 0], "edge_u": [2, 0, 0], "edge_v": [0, 2, 0]},
    "material": {"diffuse": [0.5, 0.4, 0.3]}, "atlas_size": 24}],
 "lights": [{"name": "lamp", "corner": [-0.2, -0.2, 1.95], "edge_u": [0, 0.4, 0], "edge_v": [0.4, 0, 0], "radiance": 8},
            {"name": "wall", "corner": [-0.3, 0.9, 0.7], "edge_u": [0.6, 0, 0], "edge_v": [0, 0, 0.3], "radiance": 4}]})";
constexpr const char* kCamera = "look-at:0,-2,1.2,0,0,0.4";
constexpr const char* kSize = "160x120";
constexpr float kWallRadiance = 4.0f;

// Both renderers run the same shaders on the same GL implementation with the same textures;
// what differs is float arithmetic outside them: OSG builds the view and projection in double
// (slf in float) and the eye comes from inverting OSG's model-view, so view directions differ
// in the last bits and a pixel whose centre lies on a silhouette can change side. Measured on
// llvmpipe (160 x 120, image mean 0.155): mean |d| 1e-8 to 3e-8, i.e. at most 2.1e-7 of the
// mean, and a 99th percentile of 0 (a handful of pixels differ, by half-float steps). The
// tolerances leave room for a GPU whose rasteriser rounds differently: 1e-3 of the mean on
// average (a few dozen flipped silhouette pixels) and 1e-2 of the mean at the 99th percentile
// (every pixel but 1% within a few half-float steps of values around the mean).
constexpr double kMeanTolerance = 1e-3;
constexpr double kP99Tolerance = 1e-2;

struct Comparison {
    double image_mean = 0, mean_abs = 0, p99_abs = 0;
    float max_value = 0;
};

Comparison compare(const RgbaImage& a, const RgbaImage& b) {
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    Comparison c;
    std::vector<float> d;
    const std::size_t n = static_cast<std::size_t>(b.width) * b.height;
    for (std::size_t i = 0; i < n; ++i)
        for (int ch = 0; ch < 3; ++ch) {
            const float x = a.rgba[i * 4 + ch], y = b.rgba[i * 4 + ch];
            d.push_back(std::abs(x - y));
            c.image_mean += y;
            c.max_value = std::max(c.max_value, y);
        }
    c.image_mean /= static_cast<double>(d.size());
    for (float v : d) c.mean_abs += v;
    c.mean_abs /= static_cast<double>(d.size());
    std::sort(d.begin(), d.end());
    c.p99_abs = d[static_cast<std::size_t>(0.99 * static_cast<double>(d.size() - 1))];
    return c;
}

int run(const std::string& cmd) {
    const int raw = std::system(cmd.c_str());
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + (WIFSIGNALED(raw) ? WTERMSIG(raw) : 0);
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::string xvfb() { return test::xvfb_run(); }

class OsgSlf : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        // The plugins: <build>/lib/osgPlugins-3.6.5/osgdb_slf*.so (docs/osg.md: OSG_LIBRARY_PATH).
        osgDB::Registry::instance()->getLibraryFilePathList().push_front(OSGSLF_LIBRARY_DIR);
    }
    // A package precomputed once per test (a second: preview quality, 32^2 atlases, 1 spp).
    fs::path make_package(const fs::path& dir) {
        std::ofstream(dir / "two.json") << kScene;
        const fs::path pkg = dir / "two.slfscene";
        const auto r = test::run_slf("precompute " + (dir / "two.json").string() + " --spp 1 --clusters 4 -o " + pkg.string(), dir);
        EXPECT_EQ(r.status, 0) << r.err;
        return pkg;
    }
};

TEST_F(OsgSlf, RendersAPackageAsSlfRenderDoesInBothShadingSpaces) {
    ASSERT_EQ(std::system("command -v xvfb-run >/dev/null 2>&1"), 0) << "xvfb-run missing: run scripts/install-deps.sh";
    const fs::path dir = test::scratch_dir();
    const fs::path pkg = make_package(dir);
    // The last run lets OSG fit near and far to the scene after culling, as osgviewer does: the
    // matrices the shaders get are the ones OSG draws with, not the cull's.
    // Three frames there: the texel pass and the eye are per frame, not once.
    struct Run {
        const char *shading, *filter, *near_far;
        int frames;
    };
    const Run runs[] = {{"texel", "bilinear", "camera", 1},
                        {"texel", "trilinear", "camera", 1},
                        {"fragment", "bilinear", "camera", 1},
                        {"texel", "bilinear", "auto", 3}};
    for (const auto& [shading, filter, near_far, frames] : runs) {
        const std::string tag = std::string(shading) + "_" + filter + "_" + near_far;
        SCOPED_TRACE(tag);
        const fs::path ours = dir / ("slf_" + tag + ".exr"), theirs = dir / ("osg_" + tag + ".exr");
        const auto r = test::run_slf(
            fmt::format("render {} --camera {} --size {} --msaa 1 --shading {} --filter {} --hdr {} -o {}", pkg.string(), kCamera, kSize,
                        shading, filter, ours.string(), (dir / ("slf_" + tag + ".png")).string()),
            dir);
        ASSERT_EQ(r.status, 0) << r.err;
        const std::string cmd = xvfb() + OSGSLF_RENDER +
                                fmt::format(" {} --camera {} --size {} --shading {} --filter {} --near-far {} --frames {} --hdr {} -o {}",
                                            pkg.string(), kCamera, kSize, shading, filter, near_far, frames, theirs.string(),
                                            (dir / ("osg_" + tag + ".png")).string()) +
                                " >" + (dir / "osg.out").string() + " 2>" + (dir / "osg.err").string();
        ASSERT_EQ(run(cmd), 0) << slurp(dir / "osg.err");
        const Comparison c = compare(read_rgba_exr(theirs), read_rgba_exr(ours));
        // Real content: the SLF objects lit (mean), the wall lamp drawn with its radiance.
        EXPECT_GT(c.image_mean, 0.005);
        EXPECT_NEAR(c.max_value, kWallRadiance, 1e-2);
        EXPECT_LE(c.mean_abs, kMeanTolerance * c.image_mean) << "mean |osg - slf| " << c.mean_abs << ", image mean " << c.image_mean;
        EXPECT_LE(c.p99_abs, kP99Tolerance * c.image_mean) << "p99 |osg - slf| " << c.p99_abs << ", image mean " << c.image_mean;
        std::printf("[%s] image mean %.4g, mean |osg - slf| %.3g (%.2g of the mean), p99 %.3g\n", tag.c_str(), c.image_mean, c.mean_abs,
                    c.mean_abs / c.image_mean, c.p99_abs);
    }
}

TEST_F(OsgSlf, PluginReadsAPackageAndASingleSlfc) {
    const fs::path dir = test::scratch_dir();
    const fs::path pkg = make_package(dir);
    osg::ref_ptr<osg::Node> node = osgDB::readRefNodeFile(pkg.string());
    ASSERT_TRUE(node.valid());
    osg::Group* group = node->asGroup();
    ASSERT_NE(group, nullptr);
    ASSERT_EQ(group->getNumChildren(), 4u);  // ball, floor, two lamps
    EXPECT_EQ(group->getChild(0)->getName(), "ball");
    EXPECT_EQ(group->getChild(1)->getName(), "floor");
    EXPECT_EQ(group->getChild(2)->getName(), "lamp");
    EXPECT_NE(dynamic_cast<osg::MatrixTransform*>(group->getChild(0)), nullptr);
    // A single .slfc with its mesh as an osgDB option; the shading space as another.
    osg::ref_ptr<osgDB::Options> options = new osgDB::Options("mesh=" + (pkg / "meshes" / "ball.obj").string() + " shading=fragment");
    osg::ref_ptr<osg::Node> one = osgDB::readRefNodeFile((pkg / "objects" / "ball.slfc").string(), options.get());
    ASSERT_TRUE(one.valid());
    ASSERT_NE(one->asGroup(), nullptr);
    EXPECT_EQ(one->asGroup()->getNumChildren(), 1u);  // fragment shading: the mesh only, no texel pass
}

TEST_F(OsgSlf, BadInputIsAReadResultNamingTheFile) {
    const fs::path dir = test::scratch_dir();
    const fs::path pkg = make_package(dir);
    osgDB::ReaderWriter* rw = osgDB::Registry::instance()->getReaderWriterForExtension("slfscene");
    ASSERT_NE(rw, nullptr) << "osgdb_slfscene not found under " << OSGSLF_LIBRARY_DIR;
    auto read = [&](const fs::path& p, const std::string& opts = "") {
        osg::ref_ptr<osgDB::Options> o = new osgDB::Options(opts);
        return rw->readNode(p.string(), o.get());
    };
    auto expect_error = [&](osgDB::ReaderWriter::ReadResult r, const std::string& names) {
        EXPECT_TRUE(r.error()) << r.statusMessage();
        EXPECT_FALSE(r.validNode());
        EXPECT_EQ(r.message().rfind("error: ", 0), 0u) << r.message();
        EXPECT_NE(r.message().find(names), std::string::npos) << r.message();
        EXPECT_EQ(r.message().find('\n'), std::string::npos) << r.message();
    };
    // A package folder that does not exist, a .slfc without its mesh option, an unknown option.
    expect_error(read(dir / "none.slfscene"), "none.slfscene");
    expect_error(read(pkg / "objects" / "ball.slfc"), "mesh=");
    expect_error(read(pkg, "colour=red"), "colour=red");
    // A .slfc whose mesh does not exist.
    expect_error(read(pkg / "objects" / "ball.slfc", "mesh=" + (dir / "nothing.obj").string()), "nothing.obj");
    // A corrupt .slfc in the package (truncated): the error names it.
    fs::copy(pkg, dir / "cut.slfscene", fs::copy_options::recursive);
    const fs::path slfc = dir / "cut.slfscene" / "objects" / "floor.slfc";
    fs::resize_file(slfc, fs::file_size(slfc) / 2);
    expect_error(read(dir / "cut.slfscene"), slfc.string());
    // A manifest that is not JSON, and one whose mesh is missing.
    fs::copy(pkg, dir / "bad.slfscene", fs::copy_options::recursive);
    std::ofstream(dir / "bad.slfscene" / "scene.json") << "{ not json";
    expect_error(read(dir / "bad.slfscene"), (dir / "bad.slfscene" / "scene.json").string());
    fs::copy(pkg, dir / "nomesh.slfscene", fs::copy_options::recursive);
    fs::remove(dir / "nomesh.slfscene" / "meshes" / "ball.obj");
    expect_error(read(dir / "nomesh.slfscene"), "ball.obj");
}

TEST_F(OsgSlf, OlderContextFailsWithOneLine) {
    ASSERT_EQ(std::system("command -v xvfb-run >/dev/null 2>&1"), 0) << "xvfb-run missing: run scripts/install-deps.sh";
    const fs::path dir = test::scratch_dir();
    const fs::path pkg = make_package(dir);
    // Mesa reports the version it is told to: a 3.3 compatibility context.
    const std::string cmd = "MESA_GL_VERSION_OVERRIDE=3.3COMPAT MESA_GLSL_VERSION_OVERRIDE=330 " + xvfb() + OSGSLF_RENDER + " " +
                            pkg.string() + " --size 64x48 -o " + (dir / "old.png").string() + " >" + (dir / "old.out").string() + " 2>" +
                            (dir / "old.err").string();
    EXPECT_EQ(run(cmd), 2);
    const std::string err = slurp(dir / "old.err");
    EXPECT_EQ(err.rfind("error: osgSLF needs an OpenGL 4.5 context", 0), 0u) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_FALSE(fs::exists(dir / "old.png"));
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// Stock OSG tools read what the plugin reads -- osgconv (which asks osgDB for an
// object, not a node) converts a package and a single .slfc to .osgt without a GL context.
TEST_F(OsgSlf, OsgconvConvertsAPackageAndASlfc) {
    const fs::path dir = test::scratch_dir();
    const fs::path pkg = make_package(dir);
    const std::string env = std::string(OSGSLF_TOOL_PRELOAD) + "OSG_LIBRARY_PATH=" + OSGSLF_LIBRARY_DIR + " timeout 120 osgconv ";
    ASSERT_EQ(run(env + pkg.string() + " " + (dir / "two.osgt").string() + " >" + (dir / "conv.txt").string() + " 2>&1"), 0)
        << slurp(dir / "conv.txt");
    const std::string text = slurp(dir / "two.osgt");
    std::size_t geometries = 0;
    for (std::size_t at = text.find("osg::Geometry"); at != std::string::npos; at = text.find("osg::Geometry", at + 1)) ++geometries;
    EXPECT_GE(geometries, 3u);  // ball, floor, lamp
    for (const char* name : {"\"ball\"", "\"floor\"", "\"lamp\""}) EXPECT_NE(text.find(name), std::string::npos) << name;
    EXPECT_NE(text.find("osg::Program"), std::string::npos);  // the SLF material's GLSL program travels
    const fs::path ball = pkg / "objects" / "ball.slfc";
    ASSERT_EQ(run(env + "-O 'mesh=" + (pkg / "meshes" / "ball.obj").string() + "' " + ball.string() + " " + (dir / "ball.osgt").string() +
                  " >" + (dir / "conv2.txt").string() + " 2>&1"),
              0)
        << slurp(dir / "conv2.txt");
    EXPECT_NE(slurp(dir / "ball.osgt").find("osg::Geometry"), std::string::npos);
    // Without its mesh the .slfc is refused, with the plugin's one error line.
    EXPECT_NE(run(env + ball.string() + " " + (dir / "x.osgt").string() + " >" + (dir / "conv3.txt").string() + " 2>&1"), 0);
    EXPECT_NE(slurp(dir / "conv3.txt").find("expected the mesh with the SLF's atlas uvs"), std::string::npos) << slurp(dir / "conv3.txt");
    EXPECT_FALSE(fs::exists(dir / "x.osgt"));
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// Every threading model of OSG draws what SingleThreaded draws. osgslf_render checks
// the context in the viewer's realize operation (not by making it current from the main thread
// once the draw threads own it, which fails with GLX BadAccess) and reads the frame
// after its final draw callback. Three frames each, so that with a draw thread the cull of one
// frame overlaps the draw of the one before (the per-frame eye StateSets of EyeCallback, the
// texel pass re-run). Same tolerances as against slf render: the same OSG code and GL; what may
// differ is only the draw's timing, which must not change a pixel (measured: identical images).
TEST_F(OsgSlf, EveryThreadingModelRendersWhatSingleThreadedRenders) {
    ASSERT_EQ(std::system("command -v xvfb-run >/dev/null 2>&1"), 0) << "xvfb-run missing: run scripts/install-deps.sh";
    const fs::path dir = test::scratch_dir();
    const fs::path pkg = make_package(dir);
    for (const char* shading : {"texel", "fragment"}) {
        auto render = [&](const std::string& model) {
            const fs::path out = dir / fmt::format("{}_{}.exr", shading, model);
            const std::string cmd = xvfb() + OSGSLF_RENDER +
                                    fmt::format(
                                        " {} --camera {} --size {} --shading {} --near-far auto --frames 3 --threading {} --hdr {}",
                                        pkg.string(), kCamera, kSize, shading, model, out.string()) +
                                    " >" + (dir / "mt.out").string() + " 2>" + (dir / "mt.err").string();
            EXPECT_EQ(run(cmd), 0) << model << ": " << slurp(dir / "mt.err");
            EXPECT_NE(slurp(dir / "mt.out").find("(" + model + ")"), std::string::npos) << slurp(dir / "mt.out");
            return out;
        };
        const fs::path single = render("SingleThreaded");
        ASSERT_TRUE(fs::exists(single));
        const RgbaImage reference = read_rgba_exr(single);
        for (const char* model : {"CullDrawThreadPerContext", "DrawThreadPerContext", "CullThreadPerCameraDrawThreadPerContext"}) {
            SCOPED_TRACE(std::string(shading) + " " + model);
            const fs::path out = render(model);
            ASSERT_TRUE(fs::exists(out));
            const Comparison c = compare(read_rgba_exr(out), reference);
            EXPECT_GT(c.image_mean, 0.005);
            EXPECT_NEAR(c.max_value, kWallRadiance, 1e-2);
            EXPECT_LE(c.mean_abs, kMeanTolerance * c.image_mean) << "mean |mt - single| " << c.mean_abs;
            EXPECT_LE(c.p99_abs, kP99Tolerance * c.image_mean) << "p99 |mt - single| " << c.p99_abs;
            std::printf("[%s %s] mean |mt - single| %.3g, p99 %.3g (image mean %.4g)\n", shading, model, c.mean_abs, c.p99_abs,
                        c.image_mean);
        }
    }
    // OSG's own choice (osgviewer's: DrawThreadPerContext on a multi-core machine) is the default.
    const std::string cmd = xvfb() + OSGSLF_RENDER +
                            fmt::format(" {} --camera {} --size {} --hdr {}", pkg.string(), kCamera, kSize, (dir / "auto.exr").string()) +
                            " >" + (dir / "auto.out").string() + " 2>&1";
    EXPECT_EQ(run(cmd), 0) << slurp(dir / "auto.out");
    EXPECT_EQ(run(xvfb() + OSGSLF_RENDER + " " + pkg.string() + " --threading Many -o " + (dir / "x.png").string() + " 2>" +
                  (dir / "bad.err").string()),
              2);
    EXPECT_EQ(slurp(dir / "bad.err").rfind("error: --threading: expected auto, SingleThreaded", 0), 0u) << slurp(dir / "bad.err");
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// ---- Debian's stock osgviewer, in a window under Xvfb -----------------------------------------
//
// osgviewer loads the plugin (OSG_LIBRARY_PATH) and draws in its default threading model
// (DrawThreadPerContext on a multi-core machine) into a 24-bit window filling an Xvfb screen
// whose framebuffer Xvfb keeps in a file (-fbdir, XWD format): the test reads the window from
// there while osgviewer runs (OSG_RUN_FRAME_COUNT bounds it), once two reads agree and show the
// scene, then ends it. The camera is osgviewer's home view: the test computes it with the same
// OSG code (osgGA::TrackballManipulator's home position of the node the plugin reads, osgViewer's
// default vertical field of view from osg::DisplaySettings) and renders it with osgslf_render
// (near/far fitted by OSG as osgviewer does). The window holds linear radiance clamped to 8 bits
// (no tone mapping) over osgviewer's clear colour; osgslf_render's EXR is the same radiance, so
// on the pixels it covers (alpha 1: the SLF objects and the emitters) the two agree to the 8-bit
// rounding of a half float: tolerance mean 1 code, at most 1% of the pixels more than 8 codes
// off (a silhouette pixel whose centre moves side with the projection's last bits).
// Skips only without xvfb-run or osgviewer (Debian's openscenegraph package), and fails then
// under SLF_REQUIRE_GL=1.
constexpr int kWindowWidth = 160, kWindowHeight = 120;
constexpr double kWindowMeanCodes = 1.0;
constexpr double kWindowMaxFractionOff = 0.01;
const std::array<int, 3> kOsgClearCodes = {51, 51, 102};  // osg::Camera's default clear colour (0.2, 0.2, 0.4)

struct Rgb8 {
    int width = 0, height = 0;
    std::vector<unsigned char> rgb;
    bool operator==(const Rgb8&) const = default;
};

// An XWD file (Xvfb's -fbdir framebuffer): ZPixmap, 24-bit depth in 32-bit pixels.
std::optional<Rgb8> read_xwd(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    const std::string b((std::istreambuf_iterator<char>(in)), {});
    if (b.size() < 100) return std::nullopt;
    auto word = [&](std::size_t at, bool big) {
        const auto* u = reinterpret_cast<const unsigned char*>(b.data() + at);
        return big ? (std::uint32_t(u[0]) << 24 | std::uint32_t(u[1]) << 16 | std::uint32_t(u[2]) << 8 | u[3])
                   : (std::uint32_t(u[3]) << 24 | std::uint32_t(u[2]) << 16 | std::uint32_t(u[1]) << 8 | u[0]);
    };
    const bool big_header = word(4, true) == 7;  // file_version
    auto field = [&](int i) { return word(static_cast<std::size_t>(i) * 4, big_header); };
    const std::uint32_t header = field(0), format = field(2), width = field(4), height = field(5), byte_order = field(7), bpp = field(11),
                        line = field(12), masks[3] = {field(14), field(15), field(16)}, ncolors = field(19);
    if (format != 2 || bpp != 32 || width == 0 || height == 0) return std::nullopt;
    const std::size_t data = header + std::size_t(ncolors) * 12;
    if (b.size() < data + std::size_t(line) * height) return std::nullopt;
    Rgb8 img;
    img.width = static_cast<int>(width), img.height = static_cast<int>(height);
    img.rgb.resize(std::size_t(width) * height * 3);
    for (std::uint32_t y = 0; y < height; ++y)
        for (std::uint32_t x = 0; x < width; ++x) {
            const std::uint32_t v = word(data + std::size_t(y) * line + std::size_t(x) * 4, byte_order == 1);
            for (int c = 0; c < 3; ++c) {
                int shift = 0;
                while (shift < 32 && !((masks[c] >> shift) & 1u)) ++shift;
                img.rgb[(std::size_t(y) * width + x) * 3 + std::size_t(c)] = static_cast<unsigned char>((v & masks[c]) >> shift);
            }
        }
    return img;
}

// osgviewer's home view of `node` in a kWindowWidth x kWindowHeight window: what its
// TrackballManipulator computes (bounding sphere of the node, the camera's frustum) with the
// projection osgViewer::View starts with (vertical field of view from osg::DisplaySettings'
// screen height and distance; the window's aspect ratio).
struct HomeView {
    osg::Vec3d eye, center, up;
    double fov_y_deg = 0;
};

HomeView osgviewer_home(osg::Node* node) {
    const osg::DisplaySettings* ds = osg::DisplaySettings::instance().get();
    HomeView h;
    h.fov_y_deg = osg::RadiansToDegrees(std::atan2(ds->getScreenHeight() / 2.0, ds->getScreenDistance()) * 2.0);
    osg::ref_ptr<osg::Camera> camera = new osg::Camera;
    camera->setProjectionMatrixAsPerspective(h.fov_y_deg, double(kWindowWidth) / kWindowHeight, 1.0, 10000.0);
    osg::ref_ptr<osgGA::TrackballManipulator> m = new osgGA::TrackballManipulator;
    m->setNode(node);
    // The bounding sphere, not the box: OSG 3.6's DEFAULT_SETTINGS leave COMPUTE_HOME_USING_BBOX out
    // (the texel pass's absolute-frame cameras have no bound in the sphere, unlike in a box).
    m->computeHomePosition(camera.get(), false);
    m->getHomePosition(h.eye, h.center, h.up);
    return h;
}

// Runs osgviewer on `args` in a window filling an Xvfb screen and returns the window once it
// shows the scene and two reads agree (or nothing, with the log, within 60 s).
std::optional<Rgb8> osgviewer_window(const std::string& args, const std::string& env, const fs::path& dir, std::string& log) {
    const fs::path fb = dir / "fb";
    fs::remove_all(fb);  // no screen of an earlier run: Xvfb creates the file when it starts
    fs::create_directories(fb);
    const std::string cmd = "exec " + test::xvfb_run(fmt::format("{}x{}x24", kWindowWidth, kWindowHeight), "-fbdir " + fb.string()) +
                            fmt::format("env {}{}OSG_LIBRARY_PATH={} OSG_RUN_FRAME_COUNT=100000 osgviewer --window 0 0 {} {} {} >{} 2>&1",
                                        OSGSLF_TOOL_PRELOAD, env, OSGSLF_LIBRARY_DIR, kWindowWidth, kWindowHeight, args,
                                        (dir / "osgviewer.log").string());
    const pid_t pid = ::fork();
    if (pid == 0) {
        ::setpgid(0, 0);
        ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        ::_exit(127);
    }
    if (pid < 0) return std::nullopt;
    ::setpgid(pid, pid);
    std::optional<Rgb8> last, shown;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    int status = 0;
    bool exited = false;
    while (std::chrono::steady_clock::now() < deadline) {
        if (::waitpid(pid, &status, WNOHANG) == pid) {
            exited = true;
            break;
        }
        std::optional<Rgb8> now = read_xwd(fb / "Xvfb_screen0");
        // The scene is up: something other than the clear colour and the black of an unmapped screen.
        bool content = false;
        if (now && now->width == kWindowWidth && now->height == kWindowHeight) {
            std::size_t clear = 0;
            for (std::size_t i = 0; i < now->rgb.size(); i += 3)
                clear += now->rgb[i] == kOsgClearCodes[0] && now->rgb[i + 1] == kOsgClearCodes[1] && now->rgb[i + 2] == kOsgClearCodes[2];
            content = clear > now->rgb.size() / 3 / 10 && clear < now->rgb.size() / 3;
        }
        if (content && last && *now == *last) {
            shown = now;
            break;
        }
        last = content ? now : std::nullopt;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the next look; the condition decides, not the time
    }
    if (!exited) {
        ::kill(-pid, SIGTERM);
        ::waitpid(pid, &status, 0);
    }
    log = slurp(dir / "osgviewer.log");
    return shown;
}

class StockOsgviewer : public OsgSlf {
protected:
    void SetUp() override {
        std::string why;
        if (std::system("command -v xvfb-run >/dev/null 2>&1") != 0) why = "xvfb-run missing (scripts/install-deps.sh: xvfb)";
        else if (std::system("command -v osgviewer >/dev/null 2>&1") != 0)
            why = "osgviewer missing (scripts/install-deps.sh: Debian's openscenegraph)";
        if (!why.empty()) SLF_SKIP_WITHOUT_GL(why);
    }

    // osgviewer on `input` against osgslf_render of its home view.
    // `env`: e.g. "OSG_THREADING=DrawThreadPerContext " (osgviewer's threading model; none: its default).
    void check(const std::string& input, const std::string& read_options, const std::string& render_args, const fs::path& dir,
               const std::string& env = "") {
        osg::ref_ptr<osgDB::Options> o = new osgDB::Options(read_options);
        osg::ref_ptr<osg::Node> node = osgDB::readRefNodeFile(input, o.get());
        ASSERT_TRUE(node.valid());
        const HomeView h = osgviewer_home(node.get());
        std::string log;
        const std::optional<Rgb8> window = osgviewer_window((read_options.empty() ? "" : "-O '" + read_options + "' ") + input, env, dir,
                                                            log);
        ASSERT_TRUE(window.has_value()) << "no settled window with the scene within 60 s; osgviewer said:\n" << log;
        {  // kept for a look when the comparison fails
            std::ofstream ppm(dir / "window.ppm", std::ios::binary);
            ppm << "P6\n" << window->width << " " << window->height << "\n255\n";
            ppm.write(reinterpret_cast<const char*>(window->rgb.data()), static_cast<std::streamsize>(window->rgb.size()));
        }
        const fs::path exr = dir / "home.exr";
        const std::string cmd = xvfb() + OSGSLF_RENDER +
                                fmt::format(
                                    " {} {} --camera look-at:{},{},{},{},{},{} --fov {} --size {}x{} --near-far auto --hdr {} -o {}",
                                    input, render_args, h.eye.x(), h.eye.y(), h.eye.z(), h.center.x(), h.center.y(), h.center.z(),
                                    h.fov_y_deg, kWindowWidth, kWindowHeight, exr.string(), (dir / "home.png").string()) +
                                " >" + (dir / "home.out").string() + " 2>&1";
        ASSERT_EQ(run(cmd), 0) << slurp(dir / "home.out");
        ASSERT_NEAR(h.up.z(), 1.0, 1e-9);  // osgslf_render's look-at is z-up, as the home view
        const RgbaImage ref = read_rgba_exr(exr);
        ASSERT_EQ(ref.width, kWindowWidth);
        ASSERT_EQ(ref.height, kWindowHeight);
        {  // osgslf_render's radiance as the window would hold it (clamped, 8 bits), for a look
            std::ofstream ppm(dir / "home_linear.ppm", std::ios::binary);
            ppm << "P6\n" << ref.width << " " << ref.height << "\n255\n";
            for (std::size_t i = 0; i < std::size_t(ref.width) * std::size_t(ref.height); ++i)
                for (int c = 0; c < 3; ++c)
                    ppm.put(static_cast<char>(std::lround(std::clamp(ref.rgba[i * 4 + std::size_t(c)], 0.0f, 1.0f) * 255.0f)));
        }
        double diff = 0, covered_codes = 0;
        std::size_t covered = 0, off = 0, background = 0, background_clear = 0;
        for (int y = 0; y < kWindowHeight; ++y)
            for (int x = 0; x < kWindowWidth; ++x) {
                const std::size_t i = std::size_t(y) * kWindowWidth + std::size_t(x);  // both top row first
                const unsigned char* w = &window->rgb[i * 3];
                if (ref.rgba[i * 4 + 3] < 0.5f) {
                    ++background;
                    background_clear += std::abs(w[0] - kOsgClearCodes[0]) <= 1 && std::abs(w[1] - kOsgClearCodes[1]) <= 1 &&
                                        std::abs(w[2] - kOsgClearCodes[2]) <= 1;
                    continue;
                }
                ++covered;
                for (int c = 0; c < 3; ++c) {
                    const double code = std::lround(std::clamp(ref.rgba[i * 4 + std::size_t(c)], 0.0f, 1.0f) * 255.0f);
                    const double e = std::abs(double(w[c]) - code);
                    diff += e;
                    off += e > 8;
                    covered_codes += w[c];
                }
            }
        ASSERT_GT(covered, 0u);
        const double mean = diff / (3.0 * double(covered)), fraction_off = double(off) / (3.0 * double(covered));
        std::printf(
            "[osgviewer %s %s] %zu covered pixels (mean code %.1f), mean |window - osgslf_render| %.3f codes, %.4f off by > 8; "
            "background %zu of %zu the clear colour\n",
            fs::path(input).filename().string().c_str(), env.empty() ? "default threading" : env.c_str(), covered,
            covered_codes / (3.0 * double(covered)), mean, fraction_off, background_clear, background);
        // osgviewer's home view is distant (3.5 bounding radii): the objects cover a few hundred pixels.
        EXPECT_GT(covered, std::size_t(kWindowWidth * kWindowHeight / 100)) << "the SLF objects cover too little of the view";
        EXPECT_GT(covered_codes / (3.0 * double(covered)), 5.0);  // lit: radiance, not black
        EXPECT_LE(mean, kWindowMeanCodes);
        EXPECT_LE(fraction_off, kWindowMaxFractionOff);
        EXPECT_GE(double(background_clear), 0.99 * double(background));
    }
};

TEST_F(StockOsgviewer, ShowsAPackageAsOsgslfRenderDoes) {
    const fs::path dir = test::scratch_dir();
    const fs::path pkg = make_package(dir);
    check(pkg.string(), "", "", dir);
    // And in each threading model (OSG_THREADING, which osgviewer honours): the plugin's scene
    // graph needs none of them (docs/osg.md).
    for (const char* model :
         {"SingleThreaded", "CullDrawThreadPerContext", "DrawThreadPerContext", "CullThreadPerCameraDrawThreadPerContext"}) {
        SCOPED_TRACE(model);
        check(pkg.string(), "", "", dir, std::string("OSG_THREADING=") + model + " ");
    }
}

TEST_F(StockOsgviewer, ShowsASlfcOnItsMeshAsOsgslfRenderDoes) {
    const fs::path dir = test::scratch_dir();
    const fs::path pkg = make_package(dir);
    const fs::path mesh = pkg / "meshes" / "ball.obj";
    check((pkg / "objects" / "ball.slfc").string(), "mesh=" + mesh.string(), "--mesh " + mesh.string(), dir);
}

}  // namespace
}  // namespace slf
