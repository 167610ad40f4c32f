// slf view: an interactive window (GLFW + Dear ImGui) on a .slfc and its mesh: orbit camera,
// exposure, tone mapper, spatial filter, false-colour views of clusters and levels, frame
// time, screenshots. Runs under Xvfb; --frames and --screenshot make it scriptable.
//
// On a scene package (ROOM.slfscene, slf/package_format/manifest.h) it walks through the whole scene:
// every object with its SLF material (one set of draw settings for all), surfaces and quad
// lights with their emission; a fly-through camera (WASD, Q/E, mouse look, speed in m/s), the
// scene's cameras as bookmarks (keys 1..9), fit-to-scene, and picking of objects by a click
// (name, SLF size, fit error). With --camera NAME the first frame is exactly what
// `slf render ROOM.slfscene --camera NAME` renders.
#pragma once

#include "slf/render/render_settings.h"
#include "slf/render/tonemap.h"

#include <filesystem>
#include <string>
#include <vector>

namespace slf::viewer {

struct ViewerOptions {
    std::filesystem::path slfc;  // a .slfc, or a scene package folder
    std::filesystem::path mesh;  // the .slfc's mesh; empty for a scene package
    std::string camera = "orbit:30,20,3";
    // Scene package: whether `camera` was given (a scene camera NAME / scene:NAME, orbit:, look-at:);
    // when not, the camera is fitted to the bounds of the scene.
    bool camera_given = false;
    float speed = 0;  // scene package: fly speed in m/s (0: from the size of the scene)
    int width = 1280, height = 720;
    int msaa = 0;  // 0: auto (choose_msaa: 1 on llvmpipe, else 4)
    // A/B: a second .slfc of the same object (same atlas; same mesh hash when both carry one);
    // B toggles which is drawn, `show_b` starts with it.
    std::filesystem::path compare;
    bool show_b = false;
    ToneMapSettings tonemap;
    SlfDrawSettings draw;
    bool show_ui = true;
    // When set, the 3D view (without the UI) is written here after `frames` frames and the
    // window closes; with frames = 0 and no screenshot the window stays until closed.
    std::filesystem::path screenshot;
    bool screenshot_ui = false;  // the screenshot includes the UI (the window as it shows)
    int frames = 0;
    // Reload of changed files (file_watcher.h): the shown files are polled every
    // `watch_interval_s` seconds (0: every frame); one whose change has settled is read again,
    // camera and settings kept; one that fails to read leaves the previous version shown with
    // one `warning:` line. Off with watch = false.
    bool watch = true;
    double watch_interval_s = 0.5;
    // Test hook (hidden option --test-replace FRAME SRC DEST): after frame FRAME is drawn, SRC
    // is copied over DEST as slfkit's writers replace a file (a temporary renamed over it), so a
    // test fixes the frame a replacement happens at.
    struct ScriptedReplace {
        int frame = 0;
        std::filesystem::path from, to;
    };
    std::vector<ScriptedReplace> replacements;
};

// True when `path` names a scene package (a folder with a manifest, or a path ending in
// .slfscene, whose absence is then reported as a missing package).
bool is_package_input(const std::filesystem::path& path);

// Opens the window and runs until it is closed (or the frame count is reached). Throws
// slf::Error on bad input or when no window can be opened; bad input is reported before a
// window opens.
int run(const ViewerOptions& options);

// The scene-package viewer (run() dispatches to it for package inputs).
int run_package(const ViewerOptions& options);

}  // namespace slf::viewer
