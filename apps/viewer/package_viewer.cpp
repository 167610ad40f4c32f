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

constexpr float kFitFovDeg = 60.0f;        // vertical field of view of the fitted camera
constexpr float kLookDegPerPixel = 0.25f;  // mouse look sensitivity
constexpr double kClickSlopPixels = 3.0;   // a left press that moves further is a drag (look)
constexpr float kWheelSpeedFactor = 1.25f;  // per wheel notch
constexpr float kFastFactor = 4.0f;         // with shift held
constexpr float kMinSpeed = 0.01f, kMaxSpeed = 1000.0f;  // m/s
constexpr double kMaxFrameDt = 0.25;        // s: a stall does not teleport the camera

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

}  // namespace

int run_package(const ViewerOptions& o) {
    if (!o.mesh.empty()) throw Error("--mesh", "no mesh with a scene package (its meshes are in it)", o.mesh.string());
    // Everything that can fail on bad input happens before the window opens. The files are
    // stamped before they are read (file_watcher.h): a change from now on is read again.
    const float aspect = static_cast<float>(o.width) / static_cast<float>(o.height);
    FileWatcher watcher;
    if (o.watch) watcher.watch(scene_files(o.slfc, read_package(o.slfc)));
    std::unique_ptr<SceneData> data = load_scene(o.slfc, aspect);
    const Camera initial = o.camera_given ? package_camera(data->m(), o.camera) : data->fitted;
    float speed = o.speed > 0 ? o.speed : std::clamp(0.5f * data->radius, 0.1f, 100.0f);

    GlfwWindowContext window("slf view: " + data->m().folder.filename().string(), o.width, o.height);
    std::unique_ptr<PackageDraws> scene = upload(*data, o.draw);
    ToneMapPass tonemap;
    ToneMapSettings tm = o.tonemap;
    SlfDrawSettings ds = o.draw;
    CameraControl control;
    control.jump(initial);
    if (!o.camera_given) control.pinned.reset();  // the fitted view is the fly state's own

    ImGuiSession imgui(window.window());

    std::unique_ptr<OffscreenRenderer> renderer;  // the HDR frame, drawn as `slf render` draws it
    int msaa = choose_msaa(o.msaa);
    bool show_ui = o.show_ui;
    int frame = 0, screenshots = 0;
    double frame_ms = 0, draw_ms = 0;
    FrameTimer timer;
    std::string status;
    // The selection: a mesh of the draw list (picked in the view or chosen in the object table),
    // with the distance of the pick.
    int selected = -1;
    float picked_distance = -1;  // m; negative: chosen in the table
    bool picked_sky = false;
    int bookmark = -1;  // the scene camera last jumped to
    // Mouse: left press position and whether it became a drag; the last cursor position.
    bool left_down = false, left_drag = false, right_down = false;
    double press_x = 0, press_y = 0, last_x = 0, last_y = 0;
    std::array<bool, 9> digit_was_down{};
    bool fit_key_was_down = false;
    double last_time = glfwGetTime();

    auto jump_to = [&](int index) {
        if (index < 0 || index >= static_cast<int>(data->m().cameras.size())) return;
        control.jump(Camera::from_scene(data->m().cameras[static_cast<std::size_t>(index)]));
        bookmark = index;
    };
    auto fit = [&] {
        control.jump(data->fitted);
        control.pinned.reset();
        bookmark = -1;
    };
    auto pick_at = [&](double x, double y) {
        int ww = 0, wh = 0;
        glfwGetWindowSize(window.window(), &ww, &wh);
        if (ww <= 0 || wh <= 0) return;
        const Ray ray = camera_ray(control.current(), static_cast<float>(x), static_cast<float>(y), static_cast<float>(ww),
                                   static_cast<float>(wh));
        const std::optional<PickHit> hit = pick(data->mesh_ptrs, ray);
        selected = hit ? hit->mesh : -1;
        picked_distance = hit ? hit->t : -1.0f;
        picked_sky = !hit;
    };

    // Reads the whole package again when one of its files changed (a manifest may name other
    // files) and swaps it in when everything read and uploaded; else the previous version stays,
    // with one warning line naming the file. Camera, speed and settings are kept; a selection or
    // bookmark past the new lists is dropped.
    PollSchedule poll_schedule(o.watch_interval_s, glfwGetTime());
    auto reload = [&](const std::vector<std::filesystem::path>& changed) {
        try {
            FileWatcher next_watcher;
            next_watcher.watch(scene_files(o.slfc, read_package(o.slfc)));
            std::unique_ptr<SceneData> next = load_scene(o.slfc, aspect);
            std::unique_ptr<PackageDraws> next_gpu = upload(*next, ds);
            data = std::move(next);
            scene = std::move(next_gpu);
            // The files of the new manifest; those that changed meanwhile are read on their next change.
            watcher = std::move(next_watcher);
            if (selected >= static_cast<int>(data->scene.parts.size())) selected = -1;
            if (bookmark >= static_cast<int>(data->m().cameras.size())) bookmark = -1;
            for (const auto& p : changed) std::printf("slf view: reloaded %s\n", p.string().c_str());
            std::fflush(stdout);
            status = "reloaded " + changed.front().filename().string() + (changed.size() > 1 ? " and others" : "");
        } catch (const slf::Error& e) {
            // The file named by the error when it is one of the package's, else the changed one.
            std::filesystem::path file = changed.front();
            for (const auto& f : watcher.files())
                if (e.where() == f.string()) file = f;
            report_failed_reload(file, e.what(), status);
        } catch (const std::exception& e) {
            report_failed_reload(changed.front(), e.what(), status);
        }
    };

    while (!glfwWindowShouldClose(window.window())) {
        glfwPollEvents();
        if (o.watch && poll_schedule.due(glfwGetTime())) {
            const std::vector<std::filesystem::path> changed = watcher.poll();
            if (!changed.empty()) reload(changed);
        }
        const PackageManifest& m = data->m();
        const std::vector<PackageScene::Part>& pickables = data->scene.parts;
        const std::vector<ObjectInfo>& infos = data->infos;
        // Frame-rate independent movement: the time since the previous frame, from GLFW's clock.
        const double now_s = glfwGetTime();
        const double elapsed_s = now_s - last_time;
        const float dt = static_cast<float>(std::clamp(elapsed_s, 0.0, kMaxFrameDt));
        last_time = now_s;
        if (frame > 0) frame_ms = elapsed_s * 1000.0;
        int fw = 0, fh = 0;
        glfwGetFramebufferSize(window.window(), &fw, &fh);
        if (fw <= 0 || fh <= 0) continue;
        if (!renderer || renderer->width() != fw || renderer->height() != fh || renderer->hdr().samples() != msaa)
            renderer = std::make_unique<OffscreenRenderer>(fw, fh, msaa);

        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ImGui::NewFrame();
        const ImGuiIO& io = ImGui::GetIO();
        GLFWwindow* w = window.window();
        double mx = 0, my = 0;
        glfwGetCursorPos(w, &mx, &my);
        const bool left = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
        const bool right = glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
        // Presses over the UI belong to it; a drag that started in the view keeps looking.
        if (left && !left_down && !io.WantCaptureMouse) {
            left_down = true, left_drag = false;
            press_x = mx, press_y = my;
        } else if (!left && left_down) {
            if (!left_drag) pick_at(mx, my);
            left_down = false;
        }
        if (left_down && !left_drag && std::hypot(mx - press_x, my - press_y) > kClickSlopPixels) left_drag = true;
        if (right && !right_down && !io.WantCaptureMouse) right_down = true;
        if (!right) right_down = false;
        if ((left_down && left_drag) || right_down) {
            const float dx = static_cast<float>(mx - last_x), dy = static_cast<float>(my - last_y);
            if (dx != 0 || dy != 0) {
                control.fly.look(-dx * kLookDegPerPixel, -dy * kLookDegPerPixel);
                control.pinned.reset();
            }
        }
        last_x = mx, last_y = my;
        if (!io.WantCaptureMouse && io.MouseWheel != 0)
            speed = std::clamp(speed * std::pow(kWheelSpeedFactor, io.MouseWheel), kMinSpeed, kMaxSpeed);
        if (!io.WantCaptureKeyboard) {
            auto key = [&](int k) { return glfwGetKey(w, k) == GLFW_PRESS; };
            const Vec3f input(static_cast<float>(key(GLFW_KEY_D)) - static_cast<float>(key(GLFW_KEY_A)),
                              static_cast<float>(key(GLFW_KEY_W)) - static_cast<float>(key(GLFW_KEY_S)),
                              static_cast<float>(key(GLFW_KEY_E)) - static_cast<float>(key(GLFW_KEY_Q)));
            if (input.squaredNorm() > 0) {
                const bool fast = key(GLFW_KEY_LEFT_SHIFT) || key(GLFW_KEY_RIGHT_SHIFT);
                control.fly.move(input, speed * (fast ? kFastFactor : 1.0f), dt);
                control.pinned.reset();
            }
            for (int d = 0; d < 9; ++d) {
                const bool down = key(GLFW_KEY_1 + d);
                if (down && !digit_was_down[static_cast<std::size_t>(d)]) jump_to(d);
                digit_was_down[static_cast<std::size_t>(d)] = down;
            }
            const bool fdown = key(GLFW_KEY_F);
            if (fdown && !fit_key_was_down) fit();
            fit_key_was_down = fdown;
        }
        const Camera cam = control.current();

        // Pipelined: no glFinish; the GPU time arrives frames later from a timer query.
        for (auto& mat : scene->materials) mat->settings() = ds;
        timer.begin();
        renderer->render(scene->draws, cam, m.environment, scene->background.get());
        tonemap.run(renderer->hdr().color_texture(), fw, fh, tm, 0);
        timer.end();
        if (const auto ms = timer.poll()) draw_ms = *ms;
        window.check_errors("slf view");
        ++frame;

        bool take = !o.screenshot.empty() && o.frames > 0 && frame == o.frames;
        if (show_ui) {
            ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
            ImGui::SetNextWindowSize(ImVec2(410, static_cast<float>(std::max(200, std::min(fh - 16, 760)))), ImGuiCond_FirstUseEver);
            ImGui::Begin("slf view");
            ImGui::Text("%s", window.info().renderer.c_str());
            ImGui::Text("frame %.2f ms (%.0f fps), GPU timer %.2f ms", frame_ms, frame_ms > 0 ? 1000.0 / frame_ms : 0.0, draw_ms);
            ImGui::Text("%s: %zu objects, %zu surfaces, %zu lights", m.folder.filename().string().c_str(), m.objects.size(),
                        m.surfaces.size(), m.lights.size());
            ImGui::Text("GPU textures %s", format_bytes(scene->texture_bytes).c_str());
            ImGui::Separator();
            // Camera: position, angles, speed, bookmarks.
            ImGui::Text("eye %.2f, %.2f, %.2f m", cam.eye.x(), cam.eye.y(), cam.eye.z());
            float yaw = control.fly.yaw_deg, pitch = control.fly.pitch_deg, fov = control.fly.fov_y_deg;
            if (ImGui::SliderFloat("yaw", &yaw, -180, 180)) control.fly.yaw_deg = yaw, control.pinned.reset();
            if (ImGui::SliderFloat("pitch", &pitch, -kMaxPitchDeg, kMaxPitchDeg)) control.fly.pitch_deg = pitch, control.pinned.reset();
            if (ImGui::SliderFloat("fov", &fov, 10, 120)) control.fly.fov_y_deg = fov, control.pinned.reset();
            ImGui::SliderFloat("speed m/s", &speed, kMinSpeed, kMaxSpeed, "%.2f", ImGuiSliderFlags_Logarithmic);
            const std::string preview = bookmark >= 0 ? fmt::format("{} {}", bookmark + 1, m.cameras[static_cast<std::size_t>(bookmark)].name)
                                                      : std::string("(free)");
            if (ImGui::BeginCombo("camera", preview.c_str())) {
                for (int i = 0; i < static_cast<int>(m.cameras.size()); ++i) {
                    const std::string label = fmt::format("{} {}", i + 1, m.cameras[static_cast<std::size_t>(i)].name);
                    if (ImGui::Selectable(label.c_str(), i == bookmark)) jump_to(i);
                }
                ImGui::EndCombo();
            }
            ImGui::SameLine();
            if (ImGui::Button("fit")) fit();
            ImGui::TextDisabled("WASD move, Q/E down/up, shift fast, wheel: speed");
            ImGui::TextDisabled("drag: look, click: pick, 1-9: cameras, F: fit");
            ImGui::Separator();
            // The selected object.
            if (selected >= 0) {
                const PackageScene::Part& p = pickables[static_cast<std::size_t>(selected)];
                const std::string at = picked_distance >= 0 ? fmt::format(" at {:.2f} m", picked_distance) : std::string();
                if (p.kind == PackageScene::Kind::Object) {
                    const ObjectInfo& info = infos[p.index];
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
            } else {
                ImGui::TextDisabled(picked_sky ? "picked nothing (sky)" : "click an object to pick it");
            }
            if (ImGui::CollapsingHeader("objects") &&
                ImGui::BeginTable("objects", 5, ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingFixedFit | ImGuiTableFlags_BordersInnerV)) {
                for (const char* h : {"name", "atlas", "clusters x K", ".slfc", "error"}) ImGui::TableSetupColumn(h);
                ImGui::TableHeadersRow();
                for (std::size_t i = 0; i < infos.size(); ++i) {  // objects come first in the draw list
                    const ObjectInfo& info = infos[i];
                    ImGui::TableNextRow();
                    ImGui::TableNextColumn();
                    if (ImGui::Selectable(info.name.c_str(), selected == static_cast<int>(i), ImGuiSelectableFlags_SpanAllColumns))
                        selected = static_cast<int>(i), picked_distance = -1, picked_sky = false;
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
            ImGui::Separator();
            tone_map_panel(tm, tonemap);
            ImGui::Separator();
            draw_settings_panel(ds, msaa);
            if (ImGui::Button("screenshot")) take = true;
            if (!status.empty()) ImGui::TextWrapped("%s", status.c_str());
            ImGui::End();
        }
        finish_frame(window.window(), take, o.screenshot, o.frames, frame, screenshots, status, fw, fh, o.screenshot_ui);
        window.swap_buffers();
        apply_replacements(o.replacements, frame);
        if (o.frames > 0 && frame >= o.frames) glfwSetWindowShouldClose(window.window(), GLFW_TRUE);
    }
    return 0;
}

}  // namespace slf::viewer
