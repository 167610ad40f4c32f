#include "viewer.h"

#include "file_watcher.h"
#include "viewer_ui.h"

#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/render/frame_timer.h"
#include "slf/render/framebuffer.h"
#include "slf/render/gl_context.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/scene/mesh.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace slf::viewer {

namespace {

struct OrbitState {
    float azimuth = 30, elevation = 20, distance = 3;
    Vec3f target = Vec3f::Zero();
    bool dragging = false;
    double last_x = 0, last_y = 0;
};

void init_orbit(OrbitState& s, const Camera& c) {
    const Camera::OrbitAngles a = c.orbit_angles();
    s.distance = a.distance;
    s.elevation = a.elevation_deg;
    s.azimuth = a.azimuth_deg;
    s.target = c.target;
}

// Fit to the object: the orbit's target at the centre of the mesh's bounds, its distance the one
// where the bounding sphere (radius: the farthest vertex) fits the narrower field of view with a
// 5 % margin -- as `slf render` frames a mesh without --camera. The angles are kept.
void fit_orbit(OrbitState& s, const Mesh& mesh, float fov_y_deg, int width, int height) {
    Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
    for (const Vec3f& p : mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    const Vec3f centre = 0.5f * (lo + hi);
    float radius = 0;
    for (const Vec3f& p : mesh.positions) radius = std::max(radius, (p - centre).norm());
    const double half_v = 0.5 * fov_y_deg * kPiD / 180.0;
    const double half = std::min(half_v, std::atan(std::tan(half_v) * double(width) / double(std::max(height, 1))));
    s.target = centre;
    s.distance = static_cast<float>(1.05 * std::max(radius, 1e-6f) / std::sin(half));
}

// --compare's B is of the same object as A: the same atlas, the same mesh hash when both carry one.
void check_same_object(const CompressedSlf& a, const CompressedSlf& b, const std::filesystem::path& a_path,
                       const std::filesystem::path& b_path) {
    if (b.atlas_width != a.atlas_width || b.atlas_height != a.atlas_height)
        throw Error("--compare",
                    fmt::format("a .slfc of the same object as {} (a {} x {} atlas)", a_path.string(), a.atlas_width, a.atlas_height),
                    fmt::format("'{}' with a {} x {} atlas", b_path.string(), b.atlas_width, b.atlas_height));
    if (!a.provenance.mesh_hash.empty() && !b.provenance.mesh_hash.empty() && a.provenance.mesh_hash != b.provenance.mesh_hash)
        throw Error("--compare",
                    fmt::format("a .slfc of the same object as {} (slf:meshHash {})", a_path.string(), a.provenance.mesh_hash),
                    fmt::format("'{}' of mesh {}", b_path.string(), b.provenance.mesh_hash));
}

}  // namespace

bool is_package_input(const std::filesystem::path& path) {
    std::error_code ec;
    return std::filesystem::is_directory(path, ec) || path.extension() == ".slfscene";
}

namespace {

// The window on one .slfc (and its --compare B) on its mesh: the files, the GL side, the orbit
// camera and the panel's settings; the frame loop is FrameLoop's (viewer_ui.h).
class SlfWindow final : public FrameLoop {
public:
    explicit SlfWindow(const ViewerOptions& o)
        : FrameLoop(o),
          m_watcher(watched_files(o)),
          m_slfcs{read_slfc(o.slfc)},
          m_mesh(prepare_mesh_for_rendering(load_mesh(o.mesh), o.mesh.string())),
          m_names{o.slfc.string(), o.compare.string()},
          m_paths{o.slfc, o.compare},
          m_initial(check_inputs_and_camera(o)),
          m_window("slf view: " + o.slfc.filename().string(), o.width, o.height),
          m_gpu_mesh(std::make_unique<GpuMesh>(m_mesh)),
          m_tm(o.tonemap),
          m_imgui(m_window.window()),
          m_msaa(choose_msaa(o.msaa)),
          m_poll_schedule(o.watch_interval_s, glfwGetTime()) {
        for (std::size_t i = 0; i < m_slfcs.size(); ++i) {
            m_materials.push_back(std::make_unique<SlfMaterial>(m_slfcs[i], m_mesh, m_names[i]));
            m_materials.back()->settings() = o.draw;
        }
        m_active = o.show_b && m_materials.size() > 1 ? 1 : 0;
        init_orbit(m_orbit, m_initial);
        if (!o.camera_given) fit_orbit(m_orbit, m_mesh, m_initial.fov_y_deg, o.width, o.height);  // the default frames the object
    }

    GlfwWindowContext& window() { return m_window; }

private:
    // The files shown, stamped before they are read (file_watcher.h): a change from now on is
    // read again.
    static FileWatcher watched_files(const ViewerOptions& o) {
        FileWatcher w;
        if (o.watch) w.watch({o.slfc, o.mesh, o.compare});
        return w;
    }

    // Slot 0: the .slfc; slot 1: --compare (A/B), of the same object. The inputs are checked
    // before the window opens; the camera is --camera's.
    Camera check_inputs_and_camera(const ViewerOptions& o) {
        check_atlas_fits(m_mesh, m_slfcs[0], o.slfc.string());
        if (!o.compare.empty()) {
            m_slfcs.push_back(read_slfc(o.compare));
            check_same_object(m_slfcs[0], m_slfcs[1], o.slfc, o.compare);
        }
        return Camera::parse(o.camera, "--camera");
    }

    void poll_files() override {
        if (!m_o.watch || !m_poll_schedule.due(glfwGetTime())) return;
        const std::vector<std::filesystem::path> changed = m_watcher.poll();
        if (!changed.empty()) reload(changed);
    }

    // Reads the changed files again and swaps them in when all of them read and fit together;
    // else the previous version stays, with one warning line naming the file.
    void reload(const std::vector<std::filesystem::path>& changed) {
        auto has = [&](const std::filesystem::path& p) {
            return !p.empty() && std::find(changed.begin(), changed.end(), p) != changed.end();
        };
        std::filesystem::path reading;  // the file the failure is reported for
        try {
            std::optional<Mesh> new_mesh;
            if (has(m_o.mesh)) {
                reading = m_o.mesh;
                new_mesh = prepare_mesh_for_rendering(load_mesh(m_o.mesh), m_o.mesh.string());
            }
            const Mesh& m = new_mesh ? *new_mesh : m_mesh;
            std::vector<std::optional<CompressedSlf>> fresh(m_slfcs.size());
            for (std::size_t i = 0; i < m_slfcs.size(); ++i) {
                if (!has(m_paths[i])) continue;
                reading = m_paths[i];
                fresh[i] = read_slfc(m_paths[i]);
            }
            auto slot = [&](std::size_t i) -> const CompressedSlf& { return fresh[i] ? *fresh[i] : m_slfcs[i]; };
            for (std::size_t i = 0; i < m_slfcs.size(); ++i) {
                reading = fresh[i] || !new_mesh ? m_paths[i] : m_o.mesh;
                check_atlas_fits(m, slot(i), m_paths[i].string());
            }
            if (m_slfcs.size() > 1) {
                reading = fresh[1] ? m_paths[1] : m_paths[0];
                check_same_object(slot(0), slot(1), m_paths[0], m_paths[1]);
            }
            // The GL side: new materials for the new files (all of them on a new mesh).
            std::vector<std::unique_ptr<SlfMaterial>> next(m_materials.size());
            for (std::size_t i = 0; i < m_materials.size(); ++i) {
                if (!fresh[i] && !new_mesh) continue;
                reading = fresh[i] ? m_paths[i] : m_o.mesh;
                next[i] = std::make_unique<SlfMaterial>(slot(i), m, m_names[i]);
                next[i]->settings() = m_materials[i]->settings();  // filter, shading, view kept
            }
            std::unique_ptr<GpuMesh> next_mesh = new_mesh ? std::make_unique<GpuMesh>(*new_mesh) : nullptr;
            for (std::size_t i = 0; i < m_materials.size(); ++i) {
                if (next[i]) m_materials[i] = std::move(next[i]);
                if (fresh[i]) m_slfcs[i] = std::move(*fresh[i]);
            }
            if (new_mesh) {
                m_mesh = std::move(*new_mesh);
                m_gpu_mesh = std::move(next_mesh);
            }
            for (const auto& p : changed) std::printf("slf view: reloaded %s\n", p.string().c_str());
            std::fflush(stdout);
            m_status = "reloaded " + changed.front().filename().string() + (changed.size() > 1 ? " and others" : "");
        } catch (const std::exception& e) {
            report_failed_reload(reading.empty() ? changed.front() : reading, e.what(), m_status);
        }
    }

    void resize(int fw, int fh) override {
        if (!m_hdr || m_hdr->width() != fw || m_hdr->height() != fh || m_hdr->samples() != m_msaa)
            m_hdr = std::make_unique<HdrFramebuffer>(fw, fh, m_msaa);
    }

    void toggle_ab() {
        m_materials[1 - m_active]->settings() = m_materials[m_active]->settings();  // the same filter, shading, view
        m_active = 1 - m_active;
    }

    // The mouse orbits (left), pans (right or middle) and zooms (wheel); F fits the object
    // again, B toggles A/B. Presses over the UI belong to it.
    void handle_input(int fw, int fh, float) override {
        const ImGuiIO& io = ImGui::GetIO();
        GLFWwindow* w = m_window.window();
        if (!io.WantCaptureMouse) {
            double mx = 0, my = 0;
            glfwGetCursorPos(w, &mx, &my);
            const bool down = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
            if (down && m_orbit.dragging) {
                m_orbit.azimuth -= static_cast<float>(mx - m_orbit.last_x) * 0.4f;
                m_orbit.elevation = std::clamp(m_orbit.elevation + static_cast<float>(my - m_orbit.last_y) * 0.4f, -89.0f, 89.0f);
            }
            // Pan: the right (or middle) button drags the target in the view plane, one window
            // height per 2 tan(fov / 2) x distance.
            const bool pan = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS ||
                             glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS;
            if (pan && m_panning) {
                const Camera c = Camera::orbit(m_orbit.azimuth, m_orbit.elevation, m_orbit.distance, m_orbit.target);
                const Vec3f forward = (c.target - c.eye).normalized();
                const Vec3f right = forward.cross(c.up).normalized(), up = right.cross(forward);
                const float per_pixel = 2 * std::tan(0.5f * m_initial.fov_y_deg * kPi / 180) * m_orbit.distance / float(std::max(fh, 1));
                m_orbit.target += per_pixel *
                                  (-static_cast<float>(mx - m_orbit.last_x) * right + static_cast<float>(my - m_orbit.last_y) * up);
            }
            m_panning = pan;
            m_orbit.dragging = down;
            m_orbit.last_x = mx, m_orbit.last_y = my;
            if (io.MouseWheel != 0) m_orbit.distance = std::max(0.05f, m_orbit.distance * std::pow(0.9f, io.MouseWheel));
        }
        if (!io.WantCaptureKeyboard) {
            const bool f = glfwGetKey(w, GLFW_KEY_F) == GLFW_PRESS;
            if (f && !m_f_down) fit_orbit(m_orbit, m_mesh, m_initial.fov_y_deg, fw, fh);
            m_f_down = f;
            const bool b = glfwGetKey(w, GLFW_KEY_B) == GLFW_PRESS;
            if (b && !m_b_down && m_materials.size() > 1) toggle_ab();
            m_b_down = b;
        }
    }

    // The material drawn this frame (A, or B after the toggle). Pipelined: no glFinish; the GPU
    // time of the draw arrives frames later from a timer query.
    void draw(int fw, int fh) override {
        SlfMaterial& material = *m_materials[m_active];
        Camera cam = Camera::orbit(m_orbit.azimuth, m_orbit.elevation, m_orbit.distance, m_orbit.target);
        cam.fov_y_deg = m_initial.fov_y_deg;
        m_timer.begin();
        const ViewUniforms view = ViewUniforms::from_camera(cam, fw, fh);
        material.prepare(view);  // the texel pass before the target's clear (offscreen_renderer.cpp)
        m_hdr->begin();
        slf::draw(*m_gpu_mesh, material, view);
        m_hdr->resolve();
        m_tonemap.run(m_hdr->color_texture(), fw, fh, m_tm, 0);
        m_timer.end();
        if (const auto ms = m_timer.poll()) m_draw_ms = *ms;
    }

    void panel(int, int, bool& take) override {
        SlfMaterial& material = *m_materials[m_active];
        const CompressedSlf& slfc = m_slfcs[m_active];
        ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
        ImGui::Begin("slf view");
        ImGui::Text("%s", m_window.info().renderer.c_str());
        ImGui::Text("frame %.2f ms (%.0f fps), GPU timer %.2f ms", m_frame_ms, m_frame_ms > 0 ? 1000.0 / m_frame_ms : 0.0, m_draw_ms);
        const SlfMaterial::TexelPassStats& tp = material.last_texel_pass();
        if (tp.tiles_total > 0) ImGui::Text("texel pass: %zu of %zu tiles", tp.tiles_shaded, tp.tiles_total);
        ImGui::Text("%d x %d, %d clusters x %d components, %d levels", slfc.atlas_width, slfc.atlas_height, slfc.clusters,
                    slfc.components, material.levels());
        if (m_materials.size() > 1) {
            ImGui::Text("%s: %s", m_active == 0 ? "A" : "B", m_names[m_active].c_str());
            if (ImGui::Button("A/B (key B)")) toggle_ab();
        }
        ImGui::Separator();
        ImGui::SliderFloat("azimuth", &m_orbit.azimuth, -180, 180);
        ImGui::SliderFloat("elevation", &m_orbit.elevation, -89, 89);
        ImGui::SliderFloat("distance", &m_orbit.distance, 0.1f, 20.0f, "%.2f", ImGuiSliderFlags_Logarithmic);
        ImGui::Separator();
        tone_map_panel(m_tm, m_tonemap);
        ImGui::Separator();
        draw_settings_panel(material.settings(), m_msaa);
        if (ImGui::Button("screenshot")) take = true;
        if (!m_status.empty()) ImGui::TextWrapped("%s", m_status.c_str());
        ImGui::End();
    }

    FileWatcher m_watcher;
    std::vector<CompressedSlf> m_slfcs;
    Mesh m_mesh;
    const std::vector<std::string> m_names;
    const std::vector<std::filesystem::path> m_paths;
    const Camera m_initial;
    GlfwWindowContext m_window;
    std::vector<std::unique_ptr<SlfMaterial>> m_materials;
    std::size_t m_active = 0;
    std::unique_ptr<GpuMesh> m_gpu_mesh;
    ToneMapPass m_tonemap;
    ToneMapSettings m_tm;
    OrbitState m_orbit;
    bool m_panning = false, m_f_down = false, m_b_down = false;
    ImGuiSession m_imgui;
    std::unique_ptr<HdrFramebuffer> m_hdr;
    int m_msaa;
    double m_draw_ms = 0;
    FrameTimer m_timer;
    PollSchedule m_poll_schedule;
};

}  // namespace

int run(const ViewerOptions& o) {
    if (is_package_input(o.slfc)) return run_package(o);
    if (o.mesh.empty()) throw Error("--mesh", "the mesh with the SLF's atlas uvs", "none");
    SlfWindow viewer(o);
    return viewer.run(viewer.window());
}

}  // namespace slf::viewer
