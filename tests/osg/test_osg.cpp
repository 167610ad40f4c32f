// osgSLF (src/osg): the same package and camera rendered by OpenSceneGraph with the kit
// (osgslf_render: an OSG pbuffer under Xvfb, RGBA16F target) and by `slf render` agree, in both
// shading spaces; the osgDB plugin reads packages and single .slfc files; bad input comes back
// as a ReadResult naming the file; a context older than GL 4.5 fails with one line.
#include "osgSLF/osgSLF.h"

#include "slf/slf/exr_io.h"

#include "test_util.h"

#include <osg/MatrixTransform>
#include <osgDB/ReadFile>
#include <osgDB/Registry>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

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

std::string xvfb() { return "timeout 120 xvfb-run -a -s '-screen 0 640x480x24' "; }

class OsgSlf : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        // The plugins: <build>/lib/osgPlugins-3.6.5/osgdb_slf*.so (README: OSG_LIBRARY_PATH).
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
    const Run runs[] = {{"texel", "bilinear", "camera", 1}, {"texel", "trilinear", "camera", 1}, {"fragment", "bilinear", "camera", 1},
                        {"texel", "bilinear", "auto", 3}};
    for (const auto& [shading, filter, near_far, frames] : runs) {
        const std::string tag = std::string(shading) + "_" + filter + "_" + near_far;
        SCOPED_TRACE(tag);
        const fs::path ours = dir / ("slf_" + tag + ".exr"), theirs = dir / ("osg_" + tag + ".exr");
        const auto r = test::run_slf(fmt::format("render {} --camera {} --size {} --msaa 1 --shading {} --filter {} --hdr {} -o {}",
                                                 pkg.string(), kCamera, kSize, shading, filter, ours.string(),
                                                 (dir / ("slf_" + tag + ".png")).string()),
                                     dir);
        ASSERT_EQ(r.status, 0) << r.err;
        const std::string cmd = xvfb() + OSGSLF_RENDER +
                                fmt::format(" {} --camera {} --size {} --shading {} --filter {} --near-far {} --frames {} --hdr {} -o {}",
                                            pkg.string(), kCamera, kSize, shading, filter, near_far, frames, theirs.string(), (dir / ("osg_" + tag + ".png")).string()) +
                                " >" + (dir / "osg.out").string() + " 2>" + (dir / "osg.err").string();
        ASSERT_EQ(run(cmd), 0) << slurp(dir / "osg.err");
        const Comparison c = compare(read_rgba_exr(theirs), read_rgba_exr(ours));
        // Real content: the SLF objects lit (mean), the wall lamp drawn with its radiance.
        EXPECT_GT(c.image_mean, 0.005);
        EXPECT_NEAR(c.max_value, kWallRadiance, 1e-2);
        EXPECT_LE(c.mean_abs, kMeanTolerance * c.image_mean) << "mean |osg - slf| " << c.mean_abs << ", image mean " << c.image_mean;
        EXPECT_LE(c.p99_abs, kP99Tolerance * c.image_mean) << "p99 |osg - slf| " << c.p99_abs << ", image mean " << c.image_mean;
        std::printf("[%s] image mean %.4g, mean |osg - slf| %.3g (%.2g of the mean), p99 %.3g\n", tag.c_str(), c.image_mean,
                    c.mean_abs, c.mean_abs / c.image_mean, c.p99_abs);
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

// Issue 11: stock OSG tools read what the plugin reads -- osgconv (which asks osgDB for an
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

// Issue 11: every threading model of OSG draws what SingleThreaded draws. osgslf_render checks
// the context in the viewer's realize operation (not by making it current from the main thread
// once the draw threads own it: GLX BadAccess, the crash this replaced) and reads the frame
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
                                    fmt::format(" {} --camera {} --size {} --shading {} --near-far auto --frames 3 --threading {} --hdr {}",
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
    const std::string cmd = xvfb() + OSGSLF_RENDER + fmt::format(" {} --camera {} --size {} --hdr {}", pkg.string(), kCamera, kSize,
                                                                 (dir / "auto.exr").string()) +
                            " >" + (dir / "auto.out").string() + " 2>&1";
    EXPECT_EQ(run(cmd), 0) << slurp(dir / "auto.out");
    EXPECT_EQ(run(xvfb() + OSGSLF_RENDER + " " + pkg.string() + " --threading Many -o " + (dir / "x.png").string() + " 2>" +
                  (dir / "bad.err").string()),
              2);
    EXPECT_EQ(slurp(dir / "bad.err").rfind("error: --threading: expected auto, SingleThreaded", 0), 0u) << slurp(dir / "bad.err");
}

}  // namespace
}  // namespace slf
