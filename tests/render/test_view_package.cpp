// slf view on a scene package: picking (CPU ray cast over the meshes), the fly camera and the
// fitted start view, the viewer's screenshot from a scene camera against `slf render` of the same
// camera (GLX under Xvfb vs headless EGL), and bad input.
#include "png_util.h"
#include "test_util.h"
#include "viewer_test_util.h"
#include "xvfb_run.h"

#include "../../apps/viewer/fly_camera.h"
#include "../../apps/viewer/pick.h"

#include "slf/core/error.h"
#include "slf/render/gl_context.h"

#include <cstdlib>
#include <optional>

namespace slf {
namespace {

using test::no_gl_reason;

using viewer::Bounds;
using viewer::FlyCamera;
using viewer::Ray;

// Viewer screenshot (GLX under Xvfb, llvmpipe) vs headless render (EGL) of the same scene
// camera, same size, MSAA and tone mapper: 8-bit codes, as ViewerSmoke bounds a single .slfc.
constexpr double kPackageViewMeanCodeTolerance = 1.0;
constexpr double kPackageViewMaxFractionOff = 0.01;  // pixels differing by more than 8 codes
constexpr float kGeometryTolerance = 1e-4f;

// A quad in the plane y = y0 spanning [-h, h]^2 in x and z, facing -y (towards the origin).
Mesh wall(float y0, float h) { return make_quad_mesh(Vec3f(-h, y0, -h), Vec3f(2 * h, 0, 0), Vec3f(0, 0, 2 * h)); }

// The camera of the two-mesh tests: at the origin, looking along +y, 90 degrees vertically.
Camera forward_camera() {
    Camera c = Camera::look_at(Vec3f::Zero(), Vec3f(0, 1, 0));
    c.fov_y_deg = 90;
    return c;
}

TEST(ViewPick, RayThroughAPixelProjectsBackOntoThatPixel) {
    Camera c = Camera::look_at(Vec3f(1, -2, 0.5f), Vec3f(0, 0.3f, 0.2f));
    c.fov_y_deg = 50;
    const float w = 320, h = 200;
    for (const auto& [x, y] : std::vector<std::pair<float, float>>{{160, 100}, {0.5f, 0.5f}, {300, 20}, {17, 190}}) {
        const Ray r = viewer::camera_ray(c, x, y, w, h);
        EXPECT_NEAR(r.dir.norm(), 1.0f, kGeometryTolerance);
        const Eigen::Vector4f clip = c.view_projection(w / h) * (r.origin + 2.0f * r.dir).homogeneous();
        EXPECT_NEAR((clip.x() / clip.w() + 1) * 0.5f * w, x, 1e-2f);
        EXPECT_NEAR((1 - clip.y() / clip.w()) * 0.5f * h, y, 1e-2f);
    }
}

TEST(ViewPick, HitsTheNearerOfTwoMeshesAndMissesTheSky) {
    const Mesh far_wall = wall(3, 2), near_wall = wall(1, 0.5f);
    const std::vector<const Mesh*> meshes{&far_wall, &near_wall};  // the far one first: order must not matter
    const Camera cam = forward_camera();
    const float w = 200, h = 200;

    // The centre: both walls are on the ray, the near one wins.
    auto hit = viewer::pick(meshes, viewer::camera_ray(cam, 100, 100, w, h));
    ASSERT_TRUE(hit.has_value());
    EXPECT_EQ(hit->mesh, 1);
    EXPECT_NEAR(hit->t, 1.0f, kGeometryTolerance);
    EXPECT_NEAR(hit->position.y(), 1.0f, kGeometryTolerance);
    EXPECT_TRUE(hit->front_facing);
    EXPECT_NEAR(hit->normal.y(), -1.0f, kGeometryTolerance);

    // 90 degrees view: pixel x = 160 looks at x = 0.6 at y = 1, past the near wall's edge (0.5),
    // and at x = 1.8 at y = 3: the far wall only.
    hit = viewer::pick(meshes, viewer::camera_ray(cam, 160, 100, w, h));
    ASSERT_TRUE(hit.has_value());
    EXPECT_EQ(hit->mesh, 0);
    EXPECT_NEAR(hit->position.y(), 3.0f, kGeometryTolerance);

    // A corner pixel sees x = z = +-3 at y = 3: beyond both walls, empty sky.
    EXPECT_FALSE(viewer::pick(meshes, viewer::camera_ray(cam, 1, 1, w, h)).has_value());
    // Looking away from both.
    EXPECT_FALSE(viewer::pick(meshes, Ray{Vec3f::Zero(), Vec3f(0, -1, 0)}).has_value());
    // Nothing to hit.
    EXPECT_FALSE(viewer::pick({}, viewer::camera_ray(cam, 100, 100, w, h)).has_value());
    // From behind the far wall the hit is its back face.
    hit = viewer::pick(meshes, Ray{Vec3f(0, 5, 0), Vec3f(0, -1, 0)});
    ASSERT_TRUE(hit.has_value());
    EXPECT_EQ(hit->mesh, 0);
    EXPECT_FALSE(hit->front_facing);
}

TEST(ViewFlyCamera, MovementIsFrameRateIndependentAndPitchIsClamped) {
    FlyCamera a = FlyCamera::from_camera(Camera::look_at(Vec3f(0, 0, 1), Vec3f(1, 1, 1)));
    EXPECT_NEAR(a.yaw_deg, 45.0f, 1e-3f);
    EXPECT_NEAR(a.pitch_deg, 0.0f, 1e-3f);
    FlyCamera b = a;
    const Vec3f wd(0, 1, 0);  // W
    for (int i = 0; i < 60; ++i) a.move(wd, 2.0f, 1.0f / 60.0f);
    for (int i = 0; i < 7; ++i) b.move(wd, 2.0f, 1.0f / 7.0f);
    EXPECT_LT((a.position - b.position).norm(), kGeometryTolerance);
    EXPECT_NEAR((a.position - Vec3f(0, 0, 1)).norm(), 2.0f, kGeometryTolerance);  // 1 s at 2 m/s
    // D moves right (horizontally), E up.
    FlyCamera c = FlyCamera::from_camera(Camera::look_at(Vec3f::Zero(), Vec3f(0, 1, 0)));
    c.move(Vec3f(1, 0, 0), 1, 1);
    EXPECT_NEAR(c.position.x(), 1.0f, kGeometryTolerance);
    c.move(Vec3f(0, 0, 1), 1, 0.5f);
    EXPECT_NEAR(c.position.z(), 0.5f, kGeometryTolerance);
    c.look(0, 500);
    EXPECT_FLOAT_EQ(c.pitch_deg, viewer::kMaxPitchDeg);
    c.look(0, -1000);
    EXPECT_FLOAT_EQ(c.pitch_deg, -viewer::kMaxPitchDeg);
    // A scene camera's view survives the trip through yaw and pitch.
    const Camera s = Camera::look_at(Vec3f(1.2f, -1.25f, 1.9f), Vec3f(-0.3f, 0.4f, 0.5f));
    const Camera back = FlyCamera::from_camera(s).camera();
    EXPECT_LT((back.eye - s.eye).norm(), kGeometryTolerance);
    EXPECT_LT(((back.target - back.eye).normalized() - (s.target - s.eye).normalized()).norm(), kGeometryTolerance);
}

TEST(ViewFlyCamera, FitSeesAnObjectFromOutsideAndARoomFromInside) {
    // An object: the fitted eye is outside its bounds and every corner is in view.
    const Mesh box = [] {
        Mesh m;
        for (const auto& f : make_box_faces(Vec3f(-1, -0.5f, 0), Vec3f(1, 0.5f, 0.8f), false)) m.append(f.mesh);
        return m;
    }();
    const float aspect = 16.0f / 9.0f;
    Camera c = viewer::fit_scene({&box}, 60, aspect);
    const Bounds b = viewer::mesh_bounds(box);
    EXPECT_TRUE((c.eye.array() < b.lo.array()).any() || (c.eye.array() > b.hi.array()).any());
    for (const Vec3f& p : box.positions) {
        const Eigen::Vector4f clip = c.view_projection(aspect) * p.homogeneous();
        EXPECT_GT(clip.w(), 0);
        EXPECT_LE(std::abs(clip.x() / clip.w()), 1.0f);
        EXPECT_LE(std::abs(clip.y() / clip.w()), 1.0f);
    }
    // A room (faces pointing inwards): the eye moves inside.
    Mesh room;
    for (const auto& f : make_box_faces(Vec3f(-1.5f, -1.5f, 0), Vec3f(1.5f, 1.5f, 2.4f), true)) room.append(f.mesh);
    c = viewer::fit_scene({&room}, 60, aspect);
    const Bounds rb = viewer::mesh_bounds(room);
    EXPECT_TRUE((c.eye.array() > rb.lo.array()).all() && (c.eye.array() < rb.hi.array()).all()) << c.eye.transpose();
    const auto hit = viewer::pick({&room}, Ray{c.eye, (c.target - c.eye).normalized()});
    ASSERT_TRUE(hit.has_value());
    EXPECT_TRUE(hit->front_facing);
}

// ---- the viewer on a precomputed package --------------------------------------------------

// A small cushion-room package, precomputed once per process (a second or two), removed at exit.
struct SmallPackage {
    std::filesystem::path dir, package;
    SmallPackage() {
        dir = std::filesystem::temp_directory_path() / ("slfkit-view-package-" + std::to_string(::getpid()));
        std::filesystem::create_directories(dir);
        package = dir / "room.slfscene";
        const auto r = test::run_slf("precompute cushion-room --spp 1 --texel-density 8 -o " + package.string(), dir);
        EXPECT_EQ(r.status, 0) << r.err;
    }
    ~SmallPackage() {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
    }
};

const std::filesystem::path& small_package() {
    static const SmallPackage p;
    return p.package;
}

struct ViewRun {
    int status = -1;
    std::string output;
};

ViewRun run_view(const std::string& args, const std::filesystem::path& dir) {
    const auto out = dir / "view_out.txt";
    const std::string cmd = test::xvfb_run() + SLF_BINARY + " --quiet view " + args + " >" + out.string() + " 2>&1";
    const int raw = std::system(cmd.c_str());
    ViewRun r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128;
    std::ifstream in(out);
    std::stringstream ss;
    ss << in.rdbuf();
    r.output = ss.str();
    return r;
}

// The viewer opened no window (no GLX visual, GLFW failed): a reason to skip, not a failure.
std::optional<std::string> no_window_reason(const ViewRun& r) {
    if (r.status == 2 && r.output.find("GLFW") != std::string::npos) return "no GLFW window under Xvfb: " + r.output;
    return std::nullopt;
}

TEST(ViewPackage, ScreenshotFromASceneCameraEqualsSlfRender) {
    SLF_SKIP_WITHOUT_GL(no_gl_reason());
    const auto& pkg = small_package();
    ASSERT_TRUE(std::filesystem::exists(pkg / "scene.json"));
    const auto dir = test::scratch_dir();
    const std::string opts = " --camera corner --msaa 4 --tonemap aces --exposure 0.5 --size 200x150 ";
    const ViewRun v = run_view(pkg.string() + opts + "--frames 3 --screenshot " + (dir / "view.png").string(), dir);
    SLF_SKIP_WITHOUT_GL(no_window_reason(v));
    ASSERT_EQ(v.status, 0) << v.output;
    // The window under Xvfb is Mesa's (llvmpipe); render with Mesa too where it exists (a machine
    // with an NVIDIA EGL device would otherwise compare two rasterisers), else with the default.
    const std::string render = "render " + pkg.string() + opts + "-o " + (dir / "render.png").string();
    test::RunResult r;
    {
        const char* old = std::getenv("SLF_EGL_PLATFORM");
        const std::optional<std::string> saved = old ? std::optional<std::string>(old) : std::nullopt;
        ::setenv("SLF_EGL_PLATFORM", "surfaceless", 1);
        r = test::run_slf(render, dir);
        if (saved) ::setenv("SLF_EGL_PLATFORM", saved->c_str(), 1);
        else ::unsetenv("SLF_EGL_PLATFORM");
    }
    if (r.status != 0) r = test::run_slf(render, dir);
    ASSERT_EQ(r.status, 0) << r.err;
    int w1 = 0, h1 = 0, w2 = 0, h2 = 0;
    const auto a = test::load_png(dir / "view.png", w1, h1), b = test::load_png(dir / "render.png", w2, h2);
    ASSERT_EQ(w1, 200);
    ASSERT_EQ(h1, 150);
    ASSERT_EQ(w2, 200);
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
    const double fraction_off = static_cast<double>(off) / static_cast<double>(a.size());
    RecordProperty("mean_code_difference", std::to_string(mean));
    RecordProperty("fraction_off", std::to_string(fraction_off));
    std::printf("viewer vs render: mean |difference| %.4f codes, %.4f%% of values off by more than 8\n", mean, 100 * fraction_off);
    EXPECT_GT(lit, a.size() / 2);  // a room seen from inside: light almost everywhere
    EXPECT_LT(mean, kPackageViewMeanCodeTolerance);
    EXPECT_LT(fraction_off, kPackageViewMaxFractionOff);
}

TEST(ViewPackage, FittedStartViewShowsTheRoom) {
    SLF_SKIP_WITHOUT_GL(no_gl_reason());
    const auto& pkg = small_package();
    const auto dir = test::scratch_dir();
    const ViewRun v = run_view(pkg.string() + " --size 160x90 --msaa 1 --no-ui --frames 2 --screenshot " + (dir / "fit.png").string(),
                               dir);
    SLF_SKIP_WITHOUT_GL(no_window_reason(v));
    ASSERT_EQ(v.status, 0) << v.output;
    int w = 0, h = 0;
    const auto a = test::load_png(dir / "fit.png", w, h);
    ASSERT_EQ(w, 160);
    std::size_t lit = 0;
    for (unsigned char c : a) lit += c > 20;
    EXPECT_GT(lit, a.size() / 2);
}

TEST(ViewPackage, BadInputIsReportedBeforeAWindowOpens) {
    const auto dir = test::scratch_dir();
    // No display needed: these fail before GLFW is asked for a window.
    auto r = test::run_slf("view " + (dir / "missing.slfscene").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("missing.slfscene"), std::string::npos) << r.err;
    // A folder without a manifest.
    std::filesystem::create_directories(dir / "empty.slfscene");
    r = test::run_slf("view " + (dir / "empty.slfscene").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("scene.json"), std::string::npos) << r.err;
    // A .slfc without its mesh.
    {
        std::ofstream f(dir / "x.slfc");
        f << "not an exr";
    }
    r = test::run_slf("view " + (dir / "x.slfc").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("--mesh"), std::string::npos) << r.err;

    const auto& pkg = small_package();
    r = test::run_slf("view " + pkg.string() + " --camera nowhere", dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("corner"), std::string::npos) << r.err;  // the names it has
    r = test::run_slf("view " + pkg.string() + " --mesh " + (dir / "x.obj").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("--mesh"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace slf
