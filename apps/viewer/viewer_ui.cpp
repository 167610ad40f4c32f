#include "viewer_ui.h"

#include "slf/core/error.h"
#include "slf/render/framebuffer.h"
#include "slf/render/gl_context.h"
#include "slf/render/gl_util.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <fmt/format.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <algorithm>
#include <cstdio>
#include <string_view>
#include <system_error>
#include <unistd.h>

namespace slf::viewer {

ImGuiSession::ImGuiSession(GLFWwindow* window) {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;
    ImGui::StyleColorsDark();
    m_glfw = ImGui_ImplGlfw_InitForOpenGL(window, true);
    m_gl = ImGui_ImplOpenGL3_Init("#version 450 core");
    if (!m_glfw || !m_gl) {
        shutdown();
        throw Error("Dear ImGui", "GLFW and OpenGL 3 backends to initialise", "a failure");
    }
}

ImGuiSession::~ImGuiSession() { shutdown(); }

void ImGuiSession::shutdown() {
    if (m_gl) ImGui_ImplOpenGL3_Shutdown();
    if (m_glfw) ImGui_ImplGlfw_Shutdown();
    m_gl = m_glfw = false;
    if (ImGui::GetCurrentContext()) ImGui::DestroyContext();
}

void tone_map_panel(ToneMapSettings& tm, const ToneMapPass& pass) {
    static const char* kOps[] = {"clamp", "reinhard", "aces", "neutral", "agx"};
    int op = static_cast<int>(tm.op);
    if (ImGui::Combo("tone mapper", &op, kOps, 5)) tm.op = static_cast<ToneMapper>(op);
    ImGui::SliderFloat("exposure EV", &tm.exposure_ev, -10, 10);
    ImGui::Checkbox("auto exposure", &tm.auto_exposure);
    if (tm.op == ToneMapper::Reinhard) ImGui::SliderFloat("white point", &tm.white, 0.5f, 32.0f);
    ImGui::Text("applied exposure %.2f EV", pass.last_exposure_ev());
}

int choose_msaa(int requested) {
    if (requested > 0) return requested;
    const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    return renderer && std::string_view(renderer).find("llvmpipe") != std::string_view::npos ? 1 : 4;
}

void draw_settings_panel(SlfDrawSettings& s, int& msaa) {
    static const char* kFilters[] = {"nearest", "bilinear", "trilinear"};
    static const char* kViews[] = {"radiance", "clusters", "levels"};
    static const char* kShadings[] = {"texel", "fragment"};
    int filter = static_cast<int>(s.filter);
    if (ImGui::Combo("filter", &filter, kFilters, 3)) s.filter = static_cast<SpatialFilter>(filter);
    int shading = static_cast<int>(s.shading);
    if (ImGui::Combo("shading", &shading, kShadings, 2)) s.shading = static_cast<ShadingSpace>(shading);
    int view = static_cast<int>(s.view);
    if (ImGui::Combo("view", &view, kViews, 3)) s.view = static_cast<DebugView>(view);
    ImGui::SliderFloat("lod bias", &s.lod_bias, -4, 4);
    int samples = msaa;
    if (ImGui::SliderInt("MSAA", &samples, 1, std::min(8, gl::max_samples()))) msaa = samples;
}

std::filesystem::path screenshot_path(const std::filesystem::path& fixed, int counter) {
    return fixed.empty() ? std::filesystem::path(fmt::format("slf_view_{:03d}.png", counter)) : fixed;
}

void write_back_buffer_png(const std::filesystem::path& path, int width, int height) {
    write_image(path, read_rgb8(0, 0, 0, width, height));
}

int FrameLoop::run(GlfwWindowContext& window) {
    GLFWwindow* w = window.window();
    double last_time = glfwGetTime();
    while (!glfwWindowShouldClose(w)) {
        glfwPollEvents();
        poll_files();
        const double now_s = glfwGetTime();
        const double elapsed_s = now_s - last_time;
        const float dt = static_cast<float>(std::clamp(elapsed_s, 0.0, kMaxFrameDt));
        last_time = now_s;
        if (m_frame > 0) m_frame_ms = elapsed_s * 1000.0;
        int fw = 0, fh = 0;
        glfwGetFramebufferSize(w, &fw, &fh);
        if (fw <= 0 || fh <= 0) continue;
        resize(fw, fh);
        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ImGui::NewFrame();
        handle_input(fw, fh, dt);
        draw(fw, fh);
        window.check_errors("slf view");
        ++m_frame;
        bool take = !m_o.screenshot.empty() && m_o.frames > 0 && m_frame == m_o.frames;
        if (m_show_ui) panel(fw, fh, take);
        finish_frame(w, take, m_o.screenshot, m_o.frames, m_frame, m_screenshots, m_status, fw, fh, m_o.screenshot_ui);
        window.swap_buffers();
        apply_replacements(m_o.replacements, m_frame);
        if (m_o.frames > 0 && m_frame >= m_o.frames) glfwSetWindowShouldClose(w, GLFW_TRUE);
    }
    return 0;
}

void finish_frame(GLFWwindow* window, bool take, const std::filesystem::path& screenshot, int frames, int frame, int& screenshots,
                  std::string& status, int width, int height, bool with_ui) {
    auto draw_ui = [&] {
        ImGui::Render();
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glViewport(0, 0, width, height);
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    };
    if (take && with_ui) {
        // The window as it shows: the UI drawn first, then the back buffer read.
        draw_ui();
        const std::filesystem::path path = screenshot_path(screenshot, screenshots);
        write_back_buffer_png(path, width, height);
        ++screenshots;
        status = "saved " + path.string();
        if (frames > 0 && frame >= frames) glfwSetWindowShouldClose(window, GLFW_TRUE);
        return;
    }
    if (take) {
        // The 3D view only: read the window's back buffer before the UI is drawn over it.
        const std::filesystem::path path = screenshot_path(screenshot, screenshots);
        write_back_buffer_png(path, width, height);
        ++screenshots;
        status = "saved " + path.string();
        if (frames > 0 && frame >= frames) glfwSetWindowShouldClose(window, GLFW_TRUE);
    }
    draw_ui();
}

void apply_replacements(const std::vector<ViewerOptions::ScriptedReplace>& replacements, int frame) {
    for (const auto& r : replacements) {
        if (r.frame != frame) continue;
        const std::filesystem::path tmp = r.to.parent_path() / fmt::format(".{}.replace-{}", r.to.filename().string(), ::getpid());
        std::error_code ec;
        std::filesystem::copy_file(r.from, tmp, std::filesystem::copy_options::overwrite_existing, ec);
        if (!ec) std::filesystem::rename(tmp, r.to, ec);
        if (ec) {
            std::filesystem::remove(tmp);
            throw Error("--test-replace", fmt::format("{} copied over {}", r.from.string(), r.to.string()), ec.message());
        }
    }
}

void report_failed_reload(const std::filesystem::path& file, const std::string& why, std::string& status) {
    std::string reason = why;
    if (reason.rfind("error: ", 0) == 0) reason = reason.substr(7);
    if (reason.rfind(file.string() + ": ", 0) == 0) reason = reason.substr(file.string().size() + 2);  // named once
    const std::string line = fmt::format("{}: not reloaded ({}); showing the previous version", file.string(), reason);
    std::fprintf(stderr, "warning: %s\n", line.c_str());
    std::fflush(stderr);
    status = "warning: " + line;
}

}  // namespace slf::viewer
