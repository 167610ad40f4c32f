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
        throw Error("--compare", fmt::format("a .slfc of the same object as {} (a {} x {} atlas)", a_path.string(), a.atlas_width, a.atlas_height),
                    fmt::format("'{}' with a {} x {} atlas", b_path.string(), b.atlas_width, b.atlas_height));
    if (!a.provenance.mesh_hash.empty() && !b.provenance.mesh_hash.empty() && a.provenance.mesh_hash != b.provenance.mesh_hash)
        throw Error("--compare", fmt::format("a .slfc of the same object as {} (slf:meshHash {})", a_path.string(), a.provenance.mesh_hash),
                    fmt::format("'{}' of mesh {}", b_path.string(), b.provenance.mesh_hash));
}

}  // namespace

bool is_package_input(const std::filesystem::path& path) {
    std::error_code ec;
    return std::filesystem::is_directory(path, ec) || path.extension() == ".slfscene";
}

int run(const ViewerOptions& o) {
    if (is_package_input(o.slfc)) return run_package(o);
    if (o.mesh.empty()) throw Error("--mesh", "the mesh with the SLF's atlas uvs", "none");
    // The files shown, stamped before they are read (file_watcher.h): a change from now on is
    // read again.
    FileWatcher watcher;
    if (o.watch) watcher.watch({o.slfc, o.mesh, o.compare});
    // Slot 0: the .slfc; slot 1: --compare (A/B), of the same object.
    std::vector<CompressedSlf> slfcs{read_slfc(o.slfc)};
    Mesh mesh = prepare_mesh_for_rendering(load_mesh(o.mesh), o.mesh.string());
    check_atlas_fits(mesh, slfcs[0], o.slfc.string());
    if (!o.compare.empty()) {
        slfcs.push_back(read_slfc(o.compare));
        check_same_object(slfcs[0], slfcs[1], o.slfc, o.compare);
    }
    const std::vector<std::string> names{o.slfc.string(), o.compare.string()};
    const std::vector<std::filesystem::path> paths{o.slfc, o.compare};
    const Camera initial = Camera::parse(o.camera, "--camera");

    GlfwWindowContext window("slf view: " + o.slfc.filename().string(), o.width, o.height);
    std::vector<std::unique_ptr<SlfMaterial>> materials;
    for (std::size_t i = 0; i < slfcs.size(); ++i) {
        materials.push_back(std::make_unique<SlfMaterial>(slfcs[i], mesh, names[i]));
        materials.back()->settings() = o.draw;
    }
    std::size_t active = o.show_b && materials.size() > 1 ? 1 : 0;
    bool b_down = false;
    auto gpu_mesh = std::make_unique<GpuMesh>(mesh);
    ToneMapPass tonemap;
    ToneMapSettings tm = o.tonemap;
    OrbitState orbit;
    init_orbit(orbit, initial);
    if (!o.camera_given) fit_orbit(orbit, mesh, initial.fov_y_deg, o.width, o.height);  // the default frames the object
    bool panning = false, f_down = false;

    ImGuiSession imgui(window.window());

    std::unique_ptr<HdrFramebuffer> hdr;
    int msaa = choose_msaa(o.msaa);
    bool show_ui = o.show_ui;
    int frame = 0, screenshots = 0;
    double frame_ms = 0, draw_ms = 0;
    FrameTimer timer;
    std::string status;
    auto last = std::chrono::steady_clock::now();
    PollSchedule poll_schedule(o.watch_interval_s, glfwGetTime());

    // Reads the changed files again and swaps them in when all of them read and fit together;
    // else the previous version stays, with one warning line naming the file.
    auto reload = [&](const std::vector<std::filesystem::path>& changed) {
        auto has = [&](const std::filesystem::path& p) { return !p.empty() && std::find(changed.begin(), changed.end(), p) != changed.end(); };
        std::filesystem::path reading;  // the file the failure is reported for
        try {
            std::optional<Mesh> new_mesh;
            if (has(o.mesh)) {
                reading = o.mesh;
                new_mesh = prepare_mesh_for_rendering(load_mesh(o.mesh), o.mesh.string());
            }
            const Mesh& m = new_mesh ? *new_mesh : mesh;
            std::vector<std::optional<CompressedSlf>> fresh(slfcs.size());
            for (std::size_t i = 0; i < slfcs.size(); ++i) {
                if (!has(paths[i])) continue;
                reading = paths[i];
                fresh[i] = read_slfc(paths[i]);
            }
            auto slot = [&](std::size_t i) -> const CompressedSlf& { return fresh[i] ? *fresh[i] : slfcs[i]; };
            for (std::size_t i = 0; i < slfcs.size(); ++i) {
                reading = fresh[i] || !new_mesh ? paths[i] : o.mesh;
                check_atlas_fits(m, slot(i), paths[i].string());
            }
            if (slfcs.size() > 1) {
                reading = fresh[1] ? paths[1] : paths[0];
                check_same_object(slot(0), slot(1), paths[0], paths[1]);
            }
            // The GL side: new materials for the new files (all of them on a new mesh).
            std::vector<std::unique_ptr<SlfMaterial>> next(materials.size());
            for (std::size_t i = 0; i < materials.size(); ++i) {
                if (!fresh[i] && !new_mesh) continue;
                reading = fresh[i] ? paths[i] : o.mesh;
                next[i] = std::make_unique<SlfMaterial>(slot(i), m, names[i]);
                next[i]->settings() = materials[i]->settings();  // filter, shading, view kept
            }
            std::unique_ptr<GpuMesh> next_mesh = new_mesh ? std::make_unique<GpuMesh>(*new_mesh) : nullptr;
            for (std::size_t i = 0; i < materials.size(); ++i) {
                if (next[i]) materials[i] = std::move(next[i]);
                if (fresh[i]) slfcs[i] = std::move(*fresh[i]);
            }
            if (new_mesh) {
                mesh = std::move(*new_mesh);
                gpu_mesh = std::move(next_mesh);
            }
            for (const auto& p : changed) std::printf("slf view: reloaded %s\n", p.string().c_str());
            std::fflush(stdout);
            status = "reloaded " + changed.front().filename().string() + (changed.size() > 1 ? " and others" : "");
        } catch (const std::exception& e) {
            report_failed_reload(reading.empty() ? changed.front() : reading, e.what(), status);
        }
    };

    while (!glfwWindowShouldClose(window.window())) {
        glfwPollEvents();
        if (o.watch && poll_schedule.due(glfwGetTime())) {
            const std::vector<std::filesystem::path> changed = watcher.poll();
            if (!changed.empty()) reload(changed);
        }
        int fw = 0, fh = 0;
        glfwGetFramebufferSize(window.window(), &fw, &fh);
        if (fw <= 0 || fh <= 0) continue;
        if (!hdr || hdr->width() != fw || hdr->height() != fh || hdr->samples() != msaa)
            hdr = std::make_unique<HdrFramebuffer>(fw, fh, msaa);

        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ImGui::NewFrame();
        const ImGuiIO& io = ImGui::GetIO();
        if (!io.WantCaptureMouse) {
            double mx = 0, my = 0;
            glfwGetCursorPos(window.window(), &mx, &my);
            const bool down = glfwGetMouseButton(window.window(), GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
            if (down && orbit.dragging) {
                orbit.azimuth -= static_cast<float>(mx - orbit.last_x) * 0.4f;
                orbit.elevation = std::clamp(orbit.elevation + static_cast<float>(my - orbit.last_y) * 0.4f, -89.0f, 89.0f);
            }
            // Pan: the right (or middle) button drags the target in the view plane, one window
            // height per 2 tan(fov / 2) x distance.
            const bool pan = glfwGetMouseButton(window.window(), GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS ||
                             glfwGetMouseButton(window.window(), GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS;
            if (pan && panning) {
                const Camera c = Camera::orbit(orbit.azimuth, orbit.elevation, orbit.distance, orbit.target);
                const Vec3f forward = (c.target - c.eye).normalized();
                const Vec3f right = forward.cross(c.up).normalized(), up = right.cross(forward);
                const float per_pixel = 2 * std::tan(0.5f * initial.fov_y_deg * kPi / 180) * orbit.distance / float(std::max(fh, 1));
                orbit.target += per_pixel * (-static_cast<float>(mx - orbit.last_x) * right + static_cast<float>(my - orbit.last_y) * up);
            }
            panning = pan;
            orbit.dragging = down;
            orbit.last_x = mx, orbit.last_y = my;
            if (io.MouseWheel != 0) orbit.distance = std::max(0.05f, orbit.distance * std::pow(0.9f, io.MouseWheel));
        }
        if (!io.WantCaptureKeyboard) {  // F: fit to the object again; B: A/B
            const bool f = glfwGetKey(window.window(), GLFW_KEY_F) == GLFW_PRESS;
            if (f && !f_down) fit_orbit(orbit, mesh, initial.fov_y_deg, fw, fh);
            f_down = f;
            const bool b = glfwGetKey(window.window(), GLFW_KEY_B) == GLFW_PRESS;
            if (b && !b_down && materials.size() > 1) {
                materials[1 - active]->settings() = materials[active]->settings();  // the same filter, shading, view
                active = 1 - active;
            }
            b_down = b;
        }
        // The material drawn this frame (A, or B after the toggle) and its file.
        SlfMaterial& material = *materials[active];
        const CompressedSlf& slfc = slfcs[active];
        Camera cam = Camera::orbit(orbit.azimuth, orbit.elevation, orbit.distance, orbit.target);
        cam.fov_y_deg = initial.fov_y_deg;

        // Pipelined: no glFinish; the GPU time of the draw arrives frames later from a timer
        // query, the frame time is wall time between swaps.
        timer.begin();
        const ViewUniforms view = ViewUniforms::from_camera(cam, fw, fh);
        material.prepare(view);  // the texel pass before the target's clear (offscreen_renderer.cpp)
        hdr->begin();
        draw(*gpu_mesh, material, view);
        hdr->resolve();
        tonemap.run(hdr->color_texture(), fw, fh, tm, 0);
        timer.end();
        if (const auto ms = timer.poll()) draw_ms = *ms;
        window.check_errors("slf view");
        ++frame;

        bool take = !o.screenshot.empty() && o.frames > 0 && frame == o.frames;
        if (show_ui) {
            ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
            ImGui::Begin("slf view");
            ImGui::Text("%s", window.info().renderer.c_str());
            ImGui::Text("frame %.2f ms (%.0f fps), GPU timer %.2f ms", frame_ms, frame_ms > 0 ? 1000.0 / frame_ms : 0.0, draw_ms);
            const SlfMaterial::TexelPassStats& tp = material.last_texel_pass();
            if (tp.tiles_total > 0) ImGui::Text("texel pass: %zu of %zu tiles", tp.tiles_shaded, tp.tiles_total);
            ImGui::Text("%d x %d, %d clusters x %d components, %d levels", slfc.atlas_width, slfc.atlas_height, slfc.clusters,
                        slfc.components, material.levels());
            if (materials.size() > 1) {
                ImGui::Text("%s: %s", active == 0 ? "A" : "B", names[active].c_str());
                if (ImGui::Button("A/B (key B)")) {
                    materials[1 - active]->settings() = materials[active]->settings();
                    active = 1 - active;
                }
            }
            ImGui::Separator();
            ImGui::SliderFloat("azimuth", &orbit.azimuth, -180, 180);
            ImGui::SliderFloat("elevation", &orbit.elevation, -89, 89);
            ImGui::SliderFloat("distance", &orbit.distance, 0.1f, 20.0f, "%.2f", ImGuiSliderFlags_Logarithmic);
            ImGui::Separator();
            tone_map_panel(tm, tonemap);
            ImGui::Separator();
            draw_settings_panel(material.settings(), msaa);
            if (ImGui::Button("screenshot")) take = true;
            if (!status.empty()) ImGui::TextWrapped("%s", status.c_str());
            ImGui::End();
        }
        finish_frame(window.window(), take, o.screenshot, o.frames, frame, screenshots, status, fw, fh, o.screenshot_ui);
        window.swap_buffers();
        const auto now = std::chrono::steady_clock::now();
        frame_ms = std::chrono::duration<double, std::milli>(now - last).count();
        last = now;
        apply_replacements(o.replacements, frame);
        if (o.frames > 0 && frame >= o.frames) glfwSetWindowShouldClose(window.window(), GLFW_TRUE);
    }
    return 0;
}

}  // namespace slf::viewer
