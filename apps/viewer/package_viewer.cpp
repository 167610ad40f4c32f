// slf view ROOM.slfscene: a walk through a whole precomputed scene (viewer.h).
//
// Draws what `slf render ROOM.slfscene` draws (apps/slf/cmd_render.cpp, render_package()), with
// the same OffscreenRenderer: every object with its SlfMaterial, then the surfaces without an
// SLF with their emission, then the quad lights with their radiance, over the environment
// (constant radiance or map), then tone-mapped into the window, so that a screenshot from a
// scene camera equals the headless render.
#include "viewer.h"

#include "file_watcher.h"
#include "fly_camera.h"
#include "pick.h"
#include "viewer_ui.h"

#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/package_format/manifest.h"
#include "slf/render/background.h"
#include "slf/render/frame_timer.h"
#include "slf/render/framebuffer.h"
#include "slf/render/gl_context.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/package_scene.h"
#include "slf/scene/mesh.h"
#include "slf/slf/exr_io.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <fmt/format.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

namespace slf::viewer {

namespace {

constexpr float kFitFovDeg = 60.0f;                      // vertical field of view of the fitted camera
constexpr float kLookDegPerPixel = 0.25f;                // mouse look sensitivity
constexpr double kClickSlopPixels = 3.0;                 // a left press that moves further is a drag (look)
constexpr float kWheelSpeedFactor = 1.25f;               // per wheel notch
constexpr float kFastFactor = 4.0f;                      // with shift held
constexpr float kMinSpeed = 0.01f, kMaxSpeed = 1000.0f;  // m/s
constexpr double kMaxFrameDt = 0.25;                     // s: a stall does not teleport the camera

std::string format_bytes(std::uint64_t b) {
    if (b >= 1000000) return fmt::format("{:.2f} MB", static_cast<double>(b) / 1e6);
    if (b >= 1000) return fmt::format("{:.1f} kB", static_cast<double>(b) / 1e3);
    return fmt::format("{} B", b);
}

// What the UI shows of an object.
struct ObjectInfo {
    std::string name;
    int atlas_width = 0, atlas_height = 0, clusters = 0, components = 0, levels = 0;
    std::uint64_t slfc_bytes = 0, texture_bytes = 0;
    double fit_relative_rms = 0;
};

struct CameraControl {
    FlyCamera fly;
    // The exact camera of the last jump (a scene camera or --camera) until the user moves: the
    // fly state drops roll and rounds the view direction through angles.
    std::optional<Camera> pinned;
    Camera current() const { return pinned ? *pinned : fly.camera(); }
    void jump(const Camera& c) {
        fly = FlyCamera::from_camera(c);
        pinned = c;
    }
};

// A package as read from disk (everything that can fail on bad input: render/package_scene.h)
// and what the UI shows of it.
struct SceneData {
    PackageScene scene;  // its meshes in draw order: objects, then surfaces, then lights
    std::vector<const Mesh*> mesh_ptrs;
    std::vector<ObjectInfo> infos;
    Camera fitted;
    float radius = 1;  // of the scene's bounds

    const PackageManifest& m() const { return scene.manifest; }
};

std::unique_ptr<SceneData> load_scene(const std::filesystem::path& folder, float aspect) {
    auto d = std::make_unique<SceneData>();
    d->scene = load_package_scene(folder);
    const PackageManifest& m = d->m();
    for (std::size_t i = 0; i < m.objects.size(); ++i) {
        const PackageObject& ob = m.objects[i];
        const CompressedSlf& s = d->scene.slfcs[i];
        ObjectInfo info{ob.name, s.atlas_width, s.atlas_height, s.clusters, s.components, 0, ob.slfc_bytes, 0, s.fit_relative_rms};
        if (info.slfc_bytes == 0) {
            std::error_code ec;
            const auto size = std::filesystem::file_size(ob.slfc, ec);
            if (!ec) info.slfc_bytes = size;
        }
        d->infos.push_back(info);
    }
    for (const Mesh& mesh : d->scene.meshes) d->mesh_ptrs.push_back(&mesh);
    d->fitted = fit_scene(d->mesh_ptrs, kFitFovDeg, aspect);
    Bounds bounds;
    for (const Mesh& mesh : d->scene.meshes) bounds.extend(mesh_bounds(mesh));
    d->radius = bounds.empty() ? 1.0f : 0.5f * (bounds.hi - bounds.lo).norm();
    return d;
}

// The files a package's view depends on: its manifest and every file the manifest names.
std::vector<std::filesystem::path> scene_files(const std::filesystem::path& folder, const PackageManifest& m) {
    std::vector<std::filesystem::path> files{(m.folder.empty() ? folder : m.folder) / kManifestName};
    for (const PackageObject& ob : m.objects) files.push_back(ob.slfc), files.push_back(ob.mesh);
    for (const PackageSurface& sf : m.surfaces) files.push_back(sf.mesh);
    files.push_back(m.environment_map);  // empty: none (not watched)
    return files;
}

// The GL side of a SceneData: the draw list as `slf render` draws it.
std::unique_ptr<PackageDraws> upload(SceneData& d, const SlfDrawSettings& draw_settings) {
    auto g = std::make_unique<PackageDraws>(upload_package_scene(d.scene, draw_settings));
    for (std::size_t i = 0; i < g->materials.size(); ++i) {
        d.infos[i].levels = g->materials[i]->levels();
        d.infos[i].texture_bytes = g->materials[i]->texture_bytes();
    }
    return g;
}

// The window on a package and everything a frame reads and changes: the scene (CPU and GL),
// the camera, the mouse and keyboard state, the selection and the panel's settings; the frame
// loop is FrameLoop's (viewer_ui.h).
class PackageWindow final : public FrameLoop {
public:
    // Everything that can fail on bad input happens before the window opens. The files are
    // stamped before they are read (file_watcher.h): a change from now on is read again.
    explicit PackageWindow(const ViewerOptions& o)
        : FrameLoop(o),
          m_aspect(static_cast<float>(o.width) / static_cast<float>(o.height)),
          m_watcher(watched_files(o)),
          m_data(load_scene(o.slfc, m_aspect)),
          m_initial(o.camera_given ? package_camera(m_data->m(), o.camera) : m_data->fitted),
          m_speed(o.speed > 0 ? o.speed : std::clamp(0.5f * m_data->radius, 0.1f, 100.0f)),
          m_window("slf view: " + m_data->m().folder.filename().string(), o.width, o.height),
          m_scene(upload(*m_data, o.draw)),
          m_tm(o.tonemap),
          m_ds(o.draw),
          m_imgui(m_window.window()),
          m_msaa(choose_msaa(o.msaa)),
          m_poll_schedule(o.watch_interval_s, glfwGetTime()) {
        m_control.jump(m_initial);
        if (!o.camera_given) m_control.pinned.reset();  // the fitted view is the fly state's own
    }

    GlfwWindowContext& window() { return m_window; }

private:
    static FileWatcher watched_files(const ViewerOptions& o) {
        FileWatcher w;
        if (o.watch) w.watch(scene_files(o.slfc, read_package(o.slfc)));
        return w;
    }

    void jump_to(int index) {
        if (index < 0 || index >= static_cast<int>(m_data->m().cameras.size())) return;
        m_control.jump(Camera::from_scene(m_data->m().cameras[static_cast<std::size_t>(index)]));
        m_bookmark = index;
    }
    void fit() {
        m_control.jump(m_data->fitted);
        m_control.pinned.reset();
        m_bookmark = -1;
    }
    void pick_at(double x, double y) {
        int ww = 0, wh = 0;
        glfwGetWindowSize(m_window.window(), &ww, &wh);
        if (ww <= 0 || wh <= 0) return;
        const Ray ray = camera_ray(m_control.current(), static_cast<float>(x), static_cast<float>(y), static_cast<float>(ww),
                                   static_cast<float>(wh));
        const std::optional<PickHit> hit = pick(m_data->mesh_ptrs, ray);
        m_selected = hit ? hit->mesh : -1;
        m_picked_distance = hit ? hit->t : -1.0f;
        m_picked_sky = !hit;
    }

    void poll_files() override {
        if (!m_o.watch || !m_poll_schedule.due(glfwGetTime())) return;
        const std::vector<std::filesystem::path> changed = m_watcher.poll();
        if (!changed.empty()) reload(changed);
    }

    // Reads the whole package again when one of its files changed (a manifest may name other
    // files) and swaps it in when everything read and uploaded; else the previous version stays,
    // with one warning line naming the file. Camera, speed and settings are kept; a selection or
    // bookmark past the new lists is dropped.
    void reload(const std::vector<std::filesystem::path>& changed) {
        try {
            FileWatcher next_watcher;
            next_watcher.watch(scene_files(m_o.slfc, read_package(m_o.slfc)));
            std::unique_ptr<SceneData> next = load_scene(m_o.slfc, m_aspect);
            std::unique_ptr<PackageDraws> next_gpu = upload(*next, m_ds);
            m_data = std::move(next);
            m_scene = std::move(next_gpu);
            if (m_renderer) m_renderer->invalidate_probes();  // drawn of the old materials
            // The files of the new manifest; those that changed meanwhile are read on their next change.
            m_watcher = std::move(next_watcher);
            if (m_selected >= static_cast<int>(m_data->scene.parts.size())) m_selected = -1;
            if (m_bookmark >= static_cast<int>(m_data->m().cameras.size())) m_bookmark = -1;
            for (const auto& p : changed) std::printf("slf view: reloaded %s\n", p.string().c_str());
            std::fflush(stdout);
            m_status = "reloaded " + changed.front().filename().string() + (changed.size() > 1 ? " and others" : "");
        } catch (const slf::Error& e) {
            // The file named by the error when it is one of the package's, else the changed one.
            std::filesystem::path file = changed.front();
            for (const auto& f : m_watcher.files())
                if (e.where() == f.string()) file = f;
            report_failed_reload(file, e.what(), m_status);
        } catch (const std::exception& e) {
            report_failed_reload(changed.front(), e.what(), m_status);
        }
    }

    // The mouse (look, pick, wheel: speed) and the keyboard (WASD QE move, 1-9 cameras, F fit);
    // presses over the UI belong to it.
    void resize(int fw, int fh) override {
        if (!m_renderer || m_renderer->width() != fw || m_renderer->height() != fh || m_renderer->hdr().samples() != m_msaa)
            m_renderer = std::make_unique<OffscreenRenderer>(fw, fh, m_msaa);
    }

    void handle_input(int, int, float dt) override {
        const ImGuiIO& io = ImGui::GetIO();
        GLFWwindow* w = m_window.window();
        double mx = 0, my = 0;
        glfwGetCursorPos(w, &mx, &my);
        const bool left = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
        const bool right = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
        // A drag that started in the view keeps looking.
        if (left && !m_left_down && !io.WantCaptureMouse) {
            m_left_down = true, m_left_drag = false;
            m_press_x = mx, m_press_y = my;
        } else if (!left && m_left_down) {
            if (!m_left_drag) pick_at(mx, my);
            m_left_down = false;
        }
        if (m_left_down && !m_left_drag && std::hypot(mx - m_press_x, my - m_press_y) > kClickSlopPixels) m_left_drag = true;
        if (right && !m_right_down && !io.WantCaptureMouse) m_right_down = true;
        if (!right) m_right_down = false;
        if ((m_left_down && m_left_drag) || m_right_down) {
            const float dx = static_cast<float>(mx - m_last_x), dy = static_cast<float>(my - m_last_y);
            if (dx != 0 || dy != 0) {
                m_control.fly.look(-dx * kLookDegPerPixel, -dy * kLookDegPerPixel);
                m_control.pinned.reset();
            }
        }
        m_last_x = mx, m_last_y = my;
        if (!io.WantCaptureMouse && io.MouseWheel != 0)
            m_speed = std::clamp(m_speed * std::pow(kWheelSpeedFactor, io.MouseWheel), kMinSpeed, kMaxSpeed);
        if (io.WantCaptureKeyboard) return;
        auto key = [&](int k) { return glfwGetKey(w, k) == GLFW_PRESS; };
        const Vec3f input(static_cast<float>(key(GLFW_KEY_D)) - static_cast<float>(key(GLFW_KEY_A)),
                          static_cast<float>(key(GLFW_KEY_W)) - static_cast<float>(key(GLFW_KEY_S)),
                          static_cast<float>(key(GLFW_KEY_E)) - static_cast<float>(key(GLFW_KEY_Q)));
        if (input.squaredNorm() > 0) {
            const bool fast = key(GLFW_KEY_LEFT_SHIFT) || key(GLFW_KEY_RIGHT_SHIFT);
            m_control.fly.move(input, m_speed * (fast ? kFastFactor : 1.0f), dt);
            m_control.pinned.reset();
        }
        for (int d = 0; d < 9; ++d) {
            const bool down = key(GLFW_KEY_1 + d);
            if (down && !m_digit_was_down[static_cast<std::size_t>(d)]) jump_to(d);
            m_digit_was_down[static_cast<std::size_t>(d)] = down;
        }
        const bool fdown = key(GLFW_KEY_F);
        if (fdown && !m_fit_key_was_down) fit();
        m_fit_key_was_down = fdown;
    }

    // Pipelined: no glFinish; the GPU time arrives frames later from a timer query.
    void draw(int fw, int fh) override {
        m_cam = m_control.current();
        // The reflection probes saw the scene with the previous settings: drawn again with these.
        if (!m_scene->materials.empty() && !(m_scene->materials.front()->settings() == m_ds)) m_renderer->invalidate_probes();
        for (auto& mat : m_scene->materials) mat->settings() = m_ds;
        m_timer.begin();
        m_renderer->render(m_scene->draws, m_cam, m_data->m().environment, m_scene->background.get());
        m_tonemap.run(m_renderer->hdr().color_texture(), fw, fh, m_tm, 0);
        m_timer.end();
        if (const auto ms = m_timer.poll()) m_draw_ms = *ms;
    }

    void panel(int, int fh, bool& take) override {
        const PackageManifest& m = m_data->m();
        ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
        ImGui::SetNextWindowSize(ImVec2(410, static_cast<float>(std::max(200, std::min(fh - 16, 760)))), ImGuiCond_FirstUseEver);
        ImGui::Begin("slf view");
        ImGui::Text("%s", m_window.info().renderer.c_str());
        ImGui::Text("frame %.2f ms (%.0f fps), GPU timer %.2f ms", m_frame_ms, m_frame_ms > 0 ? 1000.0 / m_frame_ms : 0.0, m_draw_ms);
        ImGui::Text("%s: %zu objects, %zu surfaces, %zu lights", m.folder.filename().string().c_str(), m.objects.size(),
                    m.surfaces.size(), m.lights.size());
        ImGui::Text("GPU textures %s", format_bytes(m_scene->texture_bytes).c_str());
        ImGui::Separator();
        camera_panel(m_cam);
        ImGui::Separator();
        selection_panel();
        objects_table();
        ImGui::Separator();
        tone_map_panel(m_tm, m_tonemap);
        ImGui::Separator();
        draw_settings_panel(m_ds, m_msaa);
        if (ImGui::Button("screenshot")) take = true;
        if (!m_status.empty()) ImGui::TextWrapped("%s", m_status.c_str());
        ImGui::End();
    }

    // Camera: position, angles, speed, bookmarks.
    void camera_panel(const Camera& cam) {
        const PackageManifest& m = m_data->m();
        ImGui::Text("eye %.2f, %.2f, %.2f m", cam.eye.x(), cam.eye.y(), cam.eye.z());
        float yaw = m_control.fly.yaw_deg, pitch = m_control.fly.pitch_deg, fov = m_control.fly.fov_y_deg;
        if (ImGui::SliderFloat("yaw", &yaw, -180, 180)) m_control.fly.yaw_deg = yaw, m_control.pinned.reset();
        if (ImGui::SliderFloat("pitch", &pitch, -kMaxPitchDeg, kMaxPitchDeg)) m_control.fly.pitch_deg = pitch, m_control.pinned.reset();
        if (ImGui::SliderFloat("fov", &fov, 10, 120)) m_control.fly.fov_y_deg = fov, m_control.pinned.reset();
        ImGui::SliderFloat("speed m/s", &m_speed, kMinSpeed, kMaxSpeed, "%.2f", ImGuiSliderFlags_Logarithmic);
        const std::string preview = m_bookmark >= 0
                                        ? fmt::format("{} {}", m_bookmark + 1, m.cameras[static_cast<std::size_t>(m_bookmark)].name)
                                        : std::string("(free)");
        if (ImGui::BeginCombo("camera", preview.c_str())) {
            for (int i = 0; i < static_cast<int>(m.cameras.size()); ++i) {
                const std::string label = fmt::format("{} {}", i + 1, m.cameras[static_cast<std::size_t>(i)].name);
                if (ImGui::Selectable(label.c_str(), i == m_bookmark)) jump_to(i);
            }
            ImGui::EndCombo();
        }
        ImGui::SameLine();
        if (ImGui::Button("fit")) fit();
        ImGui::TextDisabled("WASD move, Q/E down/up, shift fast, wheel: speed");
        ImGui::TextDisabled("drag: look, click: pick, 1-9: cameras, F: fit");
    }

    // The selected object, surface or light.
    void selection_panel() {
        const PackageManifest& m = m_data->m();
        if (m_selected < 0) {
            ImGui::TextDisabled(m_picked_sky ? "picked nothing (sky)" : "click an object to pick it");
            return;
        }
        const PackageScene::Part& p = m_data->scene.parts[static_cast<std::size_t>(m_selected)];
        const std::string at = m_picked_distance >= 0 ? fmt::format(" at {:.2f} m", m_picked_distance) : std::string();
        if (p.kind == PackageScene::Kind::Object) {
            const ObjectInfo& info = m_data->infos[p.index];
            ImGui::Text("%s%s", info.name.c_str(), at.c_str());
            ImGui::Text("atlas %d x %d, %d levels", info.atlas_width, info.atlas_height, info.levels);
            ImGui::Text("%d clusters x %d components", info.clusters, info.components);
            ImGui::Text(".slfc %s, GPU %s", format_bytes(info.slfc_bytes).c_str(), format_bytes(info.texture_bytes).c_str());
            ImGui::Text("fit error %.3f%% relative RMS", 100.0 * info.fit_relative_rms);
        } else if (p.kind == PackageScene::Kind::Surface) {
            const PackageSurface& s = m.surfaces[p.index];
            ImGui::Text("%s%s: surface, no SLF", s.name.c_str(), at.c_str());
            ImGui::Text("emission %.3g, %.3g, %.3g", s.emission.x(), s.emission.y(), s.emission.z());
        } else {
            const QuadLight& l = m.lights[p.index];
            ImGui::Text("%s%s: light", l.name.c_str(), at.c_str());
            ImGui::Text("radiance %.3g, %.3g, %.3g", l.radiance.x(), l.radiance.y(), l.radiance.z());
        }
    }

    void objects_table() {
        if (!ImGui::CollapsingHeader("objects") ||
            !ImGui::BeginTable("objects", 5, ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingFixedFit | ImGuiTableFlags_BordersInnerV))
            return;
        for (const char* h : {"name", "atlas", "clusters x K", ".slfc", "error"}) ImGui::TableSetupColumn(h);
        ImGui::TableHeadersRow();
        const std::vector<ObjectInfo>& infos = m_data->infos;
        for (std::size_t i = 0; i < infos.size(); ++i) {  // objects come first in the draw list
            const ObjectInfo& info = infos[i];
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            if (ImGui::Selectable(info.name.c_str(), m_selected == static_cast<int>(i), ImGuiSelectableFlags_SpanAllColumns))
                m_selected = static_cast<int>(i), m_picked_distance = -1, m_picked_sky = false;
            ImGui::TableNextColumn();
            ImGui::Text("%d x %d", info.atlas_width, info.atlas_height);
            ImGui::TableNextColumn();
            ImGui::Text("%d x %d", info.clusters, info.components);
            ImGui::TableNextColumn();
            ImGui::Text("%s", format_bytes(info.slfc_bytes).c_str());
            ImGui::TableNextColumn();
            ImGui::Text("%.2f%%", 100.0 * info.fit_relative_rms);
        }
        ImGui::EndTable();
    }

    const float m_aspect;
    FileWatcher m_watcher;
    std::unique_ptr<SceneData> m_data;
    const Camera m_initial;
    float m_speed;
    GlfwWindowContext m_window;
    std::unique_ptr<PackageDraws> m_scene;
    ToneMapPass m_tonemap;
    ToneMapSettings m_tm;
    SlfDrawSettings m_ds;
    CameraControl m_control;
    ImGuiSession m_imgui;
    std::unique_ptr<OffscreenRenderer> m_renderer;  // the HDR frame, drawn as `slf render` draws it
    int m_msaa;
    double m_draw_ms = 0;
    Camera m_cam;  // this frame's
    FrameTimer m_timer;
    // The selection: a mesh of the draw list (picked in the view or chosen in the object table),
    // with the distance of the pick.
    int m_selected = -1;
    float m_picked_distance = -1;  // m; negative: chosen in the table
    bool m_picked_sky = false;
    int m_bookmark = -1;  // the scene camera last jumped to
    // Mouse: left press position and whether it became a drag; the last cursor position.
    bool m_left_down = false, m_left_drag = false, m_right_down = false;
    double m_press_x = 0, m_press_y = 0, m_last_x = 0, m_last_y = 0;
    std::array<bool, 9> m_digit_was_down{};
    bool m_fit_key_was_down = false;
    PollSchedule m_poll_schedule;
};

}  // namespace

int run_package(const ViewerOptions& o) {
    if (!o.mesh.empty()) throw Error("--mesh", "no mesh with a scene package (its meshes are in it)", o.mesh.string());
    PackageWindow viewer(o);
    return viewer.run(viewer.window());
}

}  // namespace slf::viewer
