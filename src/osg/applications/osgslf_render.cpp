// osgslf_render: renders a scene package (or one .slfc on its mesh) through OpenSceneGraph with
// osgSLF, off-screen, to a linear HDR EXR and a tone-mapped PNG -- the same camera spellings,
// image conventions and tone mapping as `slf render`, so the two can be compared (tests/osg)
// and shown side by side (scripts/demo.sh). The context is an OSG pbuffer (GLX: needs an X
// display, e.g. xvfb-run); the frame is drawn into an RGBA16F framebuffer object, as slf render's.
//
//   osgslf_render INPUT [--mesh M] [--shading texel|fragment] [--filter F] [--lod-bias X] [--camera C]
//                 [--fov DEG] [--size WxH] [--near-far camera|auto] [--frames N] [--threading MODEL]
//                 [--auto-exposure] [--hdr OUT.exr] [-o OUT.png]
//
// Any of OSG's threading models (--threading; default: OSG's own choice, $OSG_THREADING or
// DrawThreadPerContext on a multi-core machine): the context is only ever current in the thread
// OSG gives it to (its version is checked by the viewer's realize operation, before the draw
// threads start), and the frame is read after the draw thread reports the last frame drawn (a
// final draw callback): with a draw thread, viewer.frame() returns before the draw is done.
#include "osgSLF/osgSLF.h"

#include "slf/core/error.h"
#include "slf/core/image.h"
#include "slf/package_format/manifest.h"
#include "slf/render/camera.h"
#include "slf/render/package_camera.h"
#include "slf/render/tonemap.h"
#include "slf/slf/exr_io.h"

#include <osg/GLExtensions>
#include <osg/ValueObject>
#include <osg/Version>
#include <osgViewer/Viewer>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>

namespace {

int fail(const std::string& message) {
    std::fprintf(stderr, "%s\n", message.rfind("error:", 0) == 0 ? message.c_str() : ("error: " + message).c_str());
    return 2;
}

slf::Camera camera_of(const std::string& input, const std::string& spec, bool given) {
    if (!slf::is_scene_package(input)) return slf::Camera::parse(spec, "--camera");
    const slf::PackageManifest m = slf::read_package(input);
    return given ? slf::package_camera(m, spec) : slf::default_package_camera(m);
}

// The viewer's realize operation: runs once per context, with it current, in realize() before
// any graphics thread starts; the version check needs a current context, and making it current
// from the main thread after realize() would take it from a draw thread (GLX: BadAccess).
class CheckContextOperation final : public osg::GraphicsOperation {
public:
    CheckContextOperation() : osg::GraphicsOperation("osgslf_render check context", false) {}
    void operator()(osg::GraphicsContext* gc) override {
        const std::string message = osgSLF::check_context(gc->getState()->getContextID());
        const osg::GLExtensions* ext = osg::GLExtensions::Get(gc->getState()->getContextID(), true);
        std::lock_guard<std::mutex> lock(mutex);
        if (!message.empty()) error = message;
        gl_version = ext ? ext->glVersion : 0.0f;
        ran = true;
    }
    std::mutex mutex;
    std::string error;
    float gl_version = 0;
    bool ran = false;
};

// Counts the frames the camera has drawn (after the read-back of its attached image, which
// RenderStage does before the final draw callback), in whichever thread draws them.
class FramesDrawn final : public osg::Camera::DrawCallback {
public:
    void operator()(osg::RenderInfo&) const override {
        {
            std::lock_guard<std::mutex> lock(m_mutex);
            ++m_frames;
        }
        m_changed.notify_all();
    }
    // Waits until `frames` frames are drawn; false after `timeout` without.
    bool wait_for(int frames, std::chrono::seconds timeout) const {
        std::unique_lock<std::mutex> lock(m_mutex);
        return m_changed.wait_for(lock, timeout, [&] { return m_frames >= frames; });
    }

private:
    mutable std::mutex m_mutex;
    mutable std::condition_variable m_changed;
    mutable int m_frames = 0;
};

osgViewer::ViewerBase::ThreadingModel threading_model(const std::string& name) {
    using V = osgViewer::ViewerBase;
    if (name == "auto") return V::AutomaticSelection;
    if (name == "SingleThreaded") return V::SingleThreaded;
    if (name == "CullDrawThreadPerContext") return V::CullDrawThreadPerContext;
    if (name == "DrawThreadPerContext") return V::DrawThreadPerContext;
    if (name == "CullThreadPerCameraDrawThreadPerContext") return V::CullThreadPerCameraDrawThreadPerContext;
    throw slf::Error("--threading",
                     "auto, SingleThreaded, CullDrawThreadPerContext, DrawThreadPerContext or CullThreadPerCameraDrawThreadPerContext",
                     "'" + name + "'");
}

std::string fmt_frames(int frames) { return std::to_string(frames) + " frames drawn"; }

const char* threading_name(osgViewer::ViewerBase::ThreadingModel m) {
    using V = osgViewer::ViewerBase;
    switch (m) {
    case V::SingleThreaded: return "SingleThreaded";
    case V::CullDrawThreadPerContext: return "CullDrawThreadPerContext";
    case V::DrawThreadPerContext: return "DrawThreadPerContext";
    case V::CullThreadPerCameraDrawThreadPerContext: return "CullThreadPerCameraDrawThreadPerContext";
    default: return "automatic";
    }
}

}  // namespace

int main(int argc, char** argv) {
    std::map<std::string, std::string> opt = {
        {"--camera", "orbit:30,20,3"}, {"--size", "640x480"},    {"--shading", "texel"}, {"--filter", "bilinear"},
        {"--lod-bias", "0"},           {"--near-far", "camera"}, {"--frames", "1"},      {"--threading", "auto"}};
    std::string input;
    bool camera_given = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "-h" || a == "--help") {
            std::printf(
                "usage: osgslf_render INPUT(.slfscene | .slfc) [--mesh M] [--shading texel|fragment] "
                "[--filter nearest|bilinear|trilinear] [--lod-bias X] [--camera orbit:...|look-at:...|NAME] [--fov DEG] [--size WxH] "
                "[--near-far camera|auto] [--frames N] "
                "[--threading auto|SingleThreaded|CullDrawThreadPerContext|DrawThreadPerContext|CullThreadPerCameraDrawThreadPerContext] "
                "[--auto-exposure] [--hdr OUT.exr] [-o OUT.png]\n");
            return 0;
        }
        if (a == "--auto-exposure") {
            opt[a] = "1";
        } else if (a.rfind("-", 0) == 0) {
            if (i + 1 >= argc) return fail(a + ": expected a value, found none");
            if (a != "--mesh" && a != "--shading" && a != "--filter" && a != "--lod-bias" && a != "--near-far" && a != "--frames" &&
                a != "--threading" && a != "--fov" && a != "--camera" && a != "--size" && a != "--hdr" && a != "-o")
                return fail(a +
                            ": expected one of --mesh --shading --filter --lod-bias --near-far --frames --threading --fov --camera "
                            "--size --hdr -o, found an unknown option");
            opt[a] = argv[++i];
            camera_given = camera_given || a == "--camera";
        } else if (input.empty()) {
            input = a;
        } else {
            return fail("'" + a + "': expected one input, found a second");
        }
    }
    if (input.empty()) return fail("input: expected a scene package or a .slfc, found none");
    if (!opt.count("--hdr") && !opt.count("-o")) return fail("-o/--hdr: expected an output (PNG and/or EXR), found none");
    try {
        const auto [width, height] = slf::parse_image_size(opt["--size"], "--size");
        char extra = 0;
        slf::Camera cam = camera_of(input, opt["--camera"], camera_given);
        if (opt.count("--fov")) {  // the vertical field of view, e.g. osgviewer's 30 degrees
            const std::string& f = opt["--fov"];
            if (std::sscanf(f.c_str(), "%f%c", &cam.fov_y_deg, &extra) != 1 || !(cam.fov_y_deg > 0 && cam.fov_y_deg < 180))
                throw slf::Error("--fov", "a vertical field of view in degrees in (0, 180)", "'" + f + "'");
        }
        const osgSLF::Options o = osgSLF::parse_options("shading=" + opt["--shading"] + " filter=" + opt["--filter"] +
                                                        " lod_bias=" + opt["--lod-bias"]);
        osg::ref_ptr<osg::Group> scene;
        osg::Vec3 environment(0, 0, 0);
        if (slf::is_scene_package(input)) {
            scene = osgSLF::read_package(input, o);
            scene->getUserValue("slf_environment", environment);
        } else {
            if (!opt.count("--mesh")) throw slf::Error("--mesh", "the mesh with the SLF's atlas uvs", "none");
            scene = osgSLF::create_object(input, opt["--mesh"], o);
        }

        osg::ref_ptr<osg::GraphicsContext::Traits> traits = new osg::GraphicsContext::Traits;
        traits->readDISPLAY();  // $DISPLAY (xvfb-run sets it)
        traits->setUndefinedScreenDetailsToDefaultScreen();
        traits->width = width;
        traits->height = height;
        traits->pbuffer = true;
        traits->doubleBuffer = false;
        traits->alpha = 8;
        traits->depth = 24;
        osg::ref_ptr<osg::GraphicsContext> gc = osg::GraphicsContext::createGraphicsContext(traits.get());
        if (!gc || !gc->valid())
            throw slf::Error("OpenSceneGraph", "a pbuffer graphics context (GLX: an X display; run under xvfb-run)", "none");

        int frames = 0;
        if (std::sscanf(opt["--frames"].c_str(), "%d%c", &frames, &extra) != 1 || frames < 1 || frames > 1000)
            throw slf::Error("--frames", "a frame count in [1, 1000]", "'" + opt["--frames"] + "'");
        const osgViewer::ViewerBase::ThreadingModel model = threading_model(opt["--threading"]);
        osgViewer::Viewer viewer;
        viewer.setThreadingModel(model == osgViewer::ViewerBase::AutomaticSelection ? viewer.suggestBestThreadingModel() : model);
        viewer.setCameraManipulator(nullptr);
        osg::ref_ptr<CheckContextOperation> check = new CheckContextOperation;
        viewer.setRealizeOperation(check.get());
        osg::ref_ptr<FramesDrawn> drawn = new FramesDrawn;
        osg::Camera* camera = viewer.getCamera();
        camera->setGraphicsContext(gc.get());
        camera->setViewport(0, 0, width, height);
        camera->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
        osg::ref_ptr<osg::Image> image = new osg::Image;
        image->allocateImage(width, height, 1, GL_RGBA, GL_FLOAT);
        image->setInternalTextureFormat(GL_RGBA16F_ARB);  // slf render's HDR target
        camera->attach(osg::Camera::COLOR_BUFFER0, image.get());
        camera->attach(osg::Camera::DEPTH_BUFFER, GL_DEPTH_COMPONENT24);
        camera->setClearColor(osg::Vec4(environment, 0.0f));
        camera->setClearMask(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        camera->setFinalDrawCallback(drawn.get());
        // camera: slf's near and far planes (0.01, 100); auto: OSG fits them to the scene's bounds
        // after the cull traversal, as osgviewer does.
        if (opt["--near-far"] != "camera" && opt["--near-far"] != "auto")
            throw slf::Error("--near-far", "camera or auto", "'" + opt["--near-far"] + "'");
        camera->setComputeNearFarMode(opt["--near-far"] == "auto" ? osg::CullSettings::COMPUTE_NEAR_FAR_USING_BOUNDING_VOLUMES
                                                                  : osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
        camera->setProjectionMatrixAsPerspective(cam.fov_y_deg, static_cast<double>(width) / height, cam.near_plane, cam.far_plane);
        camera->setViewMatrixAsLookAt(osg::Vec3d(cam.eye.x(), cam.eye.y(), cam.eye.z()),
                                      osg::Vec3d(cam.target.x(), cam.target.y(), cam.target.z()),
                                      osg::Vec3d(cam.up.x(), cam.up.y(), cam.up.z()));
        viewer.setSceneData(scene.get());
        viewer.realize();
        if (!viewer.isRealized()) throw slf::Error("OpenSceneGraph", "a realized viewer", "none");
        float gl_version = 0;
        {
            std::lock_guard<std::mutex> lock(check->mutex);
            if (!check->ran) throw slf::Error("OpenSceneGraph", "the realize operation run on the context", "none");
            if (!check->error.empty()) return fail(check->error);
            gl_version = check->gl_version;
        }
        for (int f = 0; f < frames; ++f) viewer.frame();
        // With a draw thread the last frame may still be drawing: wait for it, then stop the threads.
        if (!drawn->wait_for(frames, std::chrono::seconds(60)))
            throw slf::Error("OpenSceneGraph", fmt_frames(frames), "fewer within 60 s");
        viewer.stopThreading();

        // Rows bottom first (GL) -> top first (slf's image order).
        slf::RgbaImage hdr;
        hdr.width = width;
        hdr.height = height;
        hdr.has_alpha = true;
        hdr.rgba.resize(static_cast<std::size_t>(width) * height * 4);
        const auto* src = reinterpret_cast<const float*>(image->data());
        for (int y = 0; y < height; ++y)
            std::copy_n(src + static_cast<std::size_t>(height - 1 - y) * width * 4, static_cast<std::size_t>(width) * 4,
                        hdr.rgba.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(y) * width * 4));
        if (opt.count("--hdr")) slf::write_rgba_exr(opt["--hdr"], hdr, slf::ExrPixelType::Half);
        slf::ToneMapSettings tm;  // slf render's defaults: neutral, exposure 0
        tm.auto_exposure = opt.count("--auto-exposure") > 0;
        if (opt.count("-o")) slf::write_png(opt["-o"], slf::tone_map_image(hdr, tm));
        std::printf("%s: %dx%d through OpenSceneGraph %s (%s), OpenGL %.1f\n", opt.count("-o") ? opt["-o"].c_str() : opt["--hdr"].c_str(),
                    width, height, osgGetVersion(), threading_name(viewer.getThreadingModel()), gl_version);
        return 0;
    } catch (const std::exception& e) {
        return fail(e.what());
    }
}
