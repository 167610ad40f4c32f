// Pieces of the slf view window shared by the single-SLF and the scene-package viewers: Dear
// ImGui set-up and tear-down, the tone-mapping and SLF draw-settings panels, screenshots of the
// 3D view.
#pragma once

#include "slf/render/render_settings.h"
#include "slf/render/tonemap.h"
#include "slf/render/tonemap_pass.h"

#include "viewer.h"

#include <filesystem>
#include <string>
#include <vector>

struct GLFWwindow;

namespace slf::viewer {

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
void finish_frame(GLFWwindow* window, bool take, const std::filesystem::path& screenshot, int frames, int frame,
                  int& screenshots, std::string& status, int width, int height, bool with_ui = false);

// The test hook of ViewerOptions::replacements: those of frame `frame`, applied in order (a
// copy to DEST's folder, renamed over DEST). Throws slf::Error when one cannot be copied.
void apply_replacements(const std::vector<ViewerOptions::ScriptedReplace>& replacements, int frame);

// A reload that failed: one line on stderr, "warning: FILE: not reloaded (WHY); showing the
// previous version", and the same in the UI's status line.
void report_failed_reload(const std::filesystem::path& file, const std::string& why, std::string& status);

}  // namespace slf::viewer
