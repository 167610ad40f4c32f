// Pieces of the slf view window shared by the single-SLF and the scene-package viewers: the
// frame loop, Dear ImGui set-up and tear-down, the tone-mapping and SLF draw-settings panels,
// screenshots of the 3D view.
#pragma once

#include "slf/render/render_settings.h"
#include "slf/render/tonemap.h"
#include "slf/render/tonemap_pass.h"

#include "viewer.h"

#include <filesystem>
#include <string>
#include <vector>

struct GLFWwindow;

namespace slf {
class GlfwWindowContext;
}

namespace slf::viewer {

// The frame loop of both viewers (viewer.cpp: one .slfc; package_viewer.cpp: a scene package).
// Each frame: the window's events, the watched files (poll_files), the framebuffer's size
// (skipped while minimised; resize), a new ImGui frame, then the viewer's input, draw and panel
// (with the UI shown), the screenshot and scripted frames (finish_frame), the swap and the
// scripted file replacements (apply_replacements); the window closes after ViewerOptions::frames.
class FrameLoop {
public:
    virtual ~FrameLoop() = default;
    int run(GlfwWindowContext& window);

protected:
    explicit FrameLoop(const ViewerOptions& o) : m_o(o), m_show_ui(o.show_ui) {}

    virtual void poll_files() = 0;
    virtual void resize(int fw, int fh) = 0;  // the render targets for an fw x fh framebuffer
    // dt: the seconds since the previous frame, at most kMaxFrameDt (a stall does not teleport).
    virtual void handle_input(int fw, int fh, float dt) = 0;
    virtual void draw(int fw, int fh) = 0;
    virtual void panel(int fw, int fh, bool& take) = 0;  // take: a screenshot of this frame

    static constexpr double kMaxFrameDt = 0.25;
    const ViewerOptions& m_o;
    bool m_show_ui;
    int m_frame = 0, m_screenshots = 0;  // frames drawn, screenshots taken
    double m_frame_ms = 0;               // wall time of the previous frame
    std::string m_status;                // the panel's status line
};

// Creates the ImGui context and its GLFW + OpenGL 3 backends; the destructor shuts down what
// was initialised. Throws slf::Error when a backend fails to initialise.
class ImGuiSession {
public:
    explicit ImGuiSession(GLFWwindow* window);
    ~ImGuiSession();
    ImGuiSession(const ImGuiSession&) = delete;
    ImGuiSession& operator=(const ImGuiSession&) = delete;

private:
    void shutdown();
    bool m_glfw = false, m_gl = false;
};

// Tone mapper, exposure, auto exposure, white point and the applied exposure.
void tone_map_panel(ToneMapSettings& tm, const ToneMapPass& pass);
// Spatial filter, shading space, debug view, lod bias and the MSAA sample count.
void draw_settings_panel(SlfDrawSettings& settings, int& msaa);
// The MSAA sample count for the window: `requested` when > 0; 0 (auto): 1 on llvmpipe (Mesa's
// software rasteriser, where every sample is shaded on the CPU), else 4. Needs the GL context.
int choose_msaa(int requested);

// The next free default screenshot name: slf_view_NNN.png (NNN = counter), or `fixed` if set.
std::filesystem::path screenshot_path(const std::filesystem::path& fixed, int counter);
// Writes the window's back buffer (the 3D view, before the UI is drawn) as PNG.
void write_back_buffer_png(const std::filesystem::path& path, int width, int height);

// The end of a frame before the buffer swap: with `take`, the 3D view is saved as a screenshot
// (numbered, or `screenshot` when set; `status` says where) and the window closes when `frames`
// (> 0) have been drawn; then the UI is drawn over the view. With `with_ui` the screenshot is
// taken after the UI is drawn: the window as it shows.
void finish_frame(GLFWwindow* window, bool take, const std::filesystem::path& screenshot, int frames, int frame, int& screenshots,
                  std::string& status, int width, int height, bool with_ui = false);

// The test hook of ViewerOptions::replacements: those of frame `frame`, applied in order (a
// copy to DEST's folder, renamed over DEST). Throws slf::Error when one cannot be copied.
void apply_replacements(const std::vector<ViewerOptions::ScriptedReplace>& replacements, int frame);

// A reload that failed: one line on stderr, "warning: FILE: not reloaded (WHY); showing the
// previous version", and the same in the UI's status line.
void report_failed_reload(const std::filesystem::path& file, const std::string& why, std::string& status);

}  // namespace slf::viewer
