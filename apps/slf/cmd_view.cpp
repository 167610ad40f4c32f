// slf view: the interactive viewer (apps/viewer), on a .slfc with its mesh or on a whole scene
// package (ROOM.slfscene).
#include "command.h"

#ifdef SLF_HAVE_RENDER
#include "slf/core/error.h"
#include "slf/core/image.h"
#include "viewer.h"

#include <cstdio>
#include <filesystem>
#endif

namespace slf::app {

std::function<int()> setup_view(CLI::App& sub) {
    struct Options {
        std::string input, mesh, camera = "orbit:30,20,3", size = "1280x720", tonemap = "neutral", filter = "bilinear", shading = "texel",
                                 view = "radiance", screenshot, compare;
        float exposure = 0, speed = 0;
        double watch_interval = 0.5;
        bool auto_exposure = false, no_ui = false, screenshot_ui = false, show_b = false, no_reload = false;
        int msaa = 0, frames = 0;
        std::vector<std::string> test_replace;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("input", o->input, "Compressed SLF (.slfc), or a scene package (ROOM.slfscene)")->required();
    sub.add_option("--mesh", o->mesh, "Mesh with the SLF's atlas uvs (required for a .slfc; not for a scene package)");
    auto* camera_opt = sub.add_option(
        "--camera", o->camera,
        "Initial camera: orbit:AZ,EL,DIST[,TX,TY,TZ] or look-at:...; for a scene package also a "
        "scene camera NAME / scene:NAME (default: fitted to the scene, or for a .slfc azimuth 30, elevation 20 "
        "framing its mesh; F fits again, the right or middle button pans)");
    sub.add_option("--speed", o->speed, "Scene package: fly speed in m/s (default: from the size of the scene)")
        ->check(CLI::Range(0.01f, 1000.0f));
    sub.add_option("--size", o->size, "Window size WIDTHxHEIGHT");
    sub.add_option("--tonemap", o->tonemap, "clamp, reinhard, aces, neutral, agx");
    sub.add_option("--exposure", o->exposure, "Exposure in EV");
    sub.add_flag("--auto-exposure", o->auto_exposure, "Exposure from the log-average luminance");
    sub.add_option("--filter", o->filter, "nearest, bilinear, trilinear");
    sub.add_option("--shading", o->shading, "texel or fragment");
    sub.add_option("--view", o->view, "radiance, clusters, levels");
    sub.add_option("--msaa", o->msaa, "Samples per pixel (0: auto -- 1 on llvmpipe, where MSAA is shaded in software, else 4)")
        ->check(CLI::Range(0, 32));
    sub.add_option("--frames", o->frames, "Close after N frames (0: when the window is closed)")->check(CLI::Range(0, 1000000));
    sub.add_option("--screenshot", o->screenshot, "With --frames: write the 3D view at the last frame (.png, .jpg by the extension)");
    sub.add_flag("--no-ui", o->no_ui, "Hide the control panel");
    sub.add_flag("--screenshot-ui", o->screenshot_ui, "Screenshots (--screenshot, the UI's button) include the control panel");
    sub.add_option("--compare", o->compare, "A/B: a second .slfc of the same object (key B or the UI toggles which is drawn)");
    sub.add_flag("--show-b", o->show_b, "With --compare: start with the second .slfc");
    sub.add_flag("--no-reload", o->no_reload,
                 "Do not reload the shown files (.slfc, mesh, --compare, a package's files) when they change on disk");
    sub.add_option("--watch-interval", o->watch_interval, "Seconds between looks at the shown files (0: every frame)")
        ->check(CLI::Range(0.0, 3600.0));
    // Test hook (tests/render): after frame FRAME, SRC is copied over DEST (a temporary renamed
    // over it), so that a test fixes the frame a file is replaced at. Not in --help.
    sub.add_option("--test-replace", o->test_replace, "FRAME SRC DEST")->type_size(3)->expected(1, 1000)->group("");
    return [o, camera_opt]() -> int {
#ifdef SLF_HAVE_RENDER
        std::error_code ec;
        if (!std::filesystem::exists(o->input, ec))
            throw Error(o->input,
                        viewer::is_package_input(o->input) ? "a scene package (a folder with scene.json)"
                                                           : "a compressed SLF (.slfc) or a scene package",
                        "no such file or folder");
        viewer::ViewerOptions v;
        v.slfc = o->input;
        v.mesh = o->mesh;
        v.camera = o->camera;
        v.camera_given = camera_opt->count() > 0;
        v.speed = o->speed;
        const ImageSize size = parse_image_size(o->size, "--size");
        v.width = size.width, v.height = size.height;
        v.msaa = o->msaa;
        v.tonemap.op = parse_tone_mapper(o->tonemap, "--tonemap");
        v.tonemap.exposure_ev = o->exposure;
        v.tonemap.auto_exposure = o->auto_exposure;
        v.draw.filter = parse_spatial_filter(o->filter, "--filter");
        v.draw.view = parse_debug_view(o->view, "--view");
        v.draw.shading = parse_shading_space(o->shading, "--shading");
        v.show_ui = !o->no_ui;
        if (!o->screenshot.empty()) check_ldr_image_output(o->screenshot, "--screenshot");
        v.screenshot = o->screenshot;
        v.screenshot_ui = o->screenshot_ui;
        if (!o->compare.empty() && viewer::is_package_input(o->input))
            throw Error("--compare", "a .slfc as input (A/B of one object)", "a scene package");
        if (o->show_b && o->compare.empty()) throw Error("--show-b", "--compare B.slfc", "none");
        v.compare = o->compare;
        v.show_b = o->show_b;
        v.frames = o->frames;
        v.watch = !o->no_reload;
        v.watch_interval_s = o->watch_interval;
        for (std::size_t i = 0; i + 2 < o->test_replace.size(); i += 3) {
            int frame = 0;
            char extra = 0;
            if (std::sscanf(o->test_replace[i].c_str(), "%d%c", &frame, &extra) != 1 || frame < 1)
                throw Error("--test-replace", "FRAME SRC DEST with FRAME >= 1", "'" + o->test_replace[i] + "'");
            v.replacements.push_back({frame, o->test_replace[i + 1], o->test_replace[i + 2]});
        }
        if (!v.screenshot.empty() && v.frames == 0) v.frames = 3;
        return viewer::run(v);
#else
        throw std::runtime_error("slf was built without the render module");
#endif
    };
}

}  // namespace slf::app
