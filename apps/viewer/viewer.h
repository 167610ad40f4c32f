// slf view: an interactive window (GLFW + Dear ImGui) on a .slfc and its mesh: orbit camera,
// exposure, tone mapper, spatial filter, false-colour views of clusters and levels, frame
// time, screenshots. Runs under Xvfb; --frames and --screenshot make it scriptable.
#pragma once

#include "slf/render/render_settings.h"
#include "slf/render/tonemap.h"

#include <filesystem>
#include <string>

namespace slf::viewer {

struct ViewerOptions {
    std::filesystem::path slfc, mesh;
    std::string camera = "orbit:30,20,3";
    int width = 1280, height = 720;
    int msaa = 4;
    ToneMapSettings tonemap;
    SlfDrawSettings draw;
    bool show_ui = true;
    // When set, the 3D view (without the UI) is written here after `frames` frames and the
    // window closes; with frames = 0 and no screenshot the window stays until closed.
    std::filesystem::path screenshot;
    int frames = 0;
};

// Opens the window and runs until it is closed (or the frame count is reached). Throws
// slf::Error on bad input or when no window can be opened.
int run(const ViewerOptions& options);

}  // namespace slf::viewer
