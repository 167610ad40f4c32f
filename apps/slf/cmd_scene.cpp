// slf scene info|export-mesh: what a scene holds, and its object's mesh as an OBJ for `slf render`.
#include "command.h"

#include "slf/core/error.h"
#include "slf/scene/builtin.h"
#include "slf/scene/scene.h"
#include "slf/slf/synth.h"

#include <nlohmann/json.hpp>

#include <limits>

namespace slf::app {

namespace {

nlohmann::json vec_json(const Vec3f& v) { return {v.x(), v.y(), v.z()}; }

// The object's mesh in world space, as written for the renderer: positions, atlas uvs and
// shading normals share one index per corner (the renderer recomputes tangents along +u).
TriangleMesh to_triangle_mesh(const Mesh& m, const std::string& where) {
    if (!m.has_uvs()) throw Error(where, "an object mesh with a UV atlas", "a mesh without uvs");
    TriangleMesh t;
    t.positions = m.positions;
    t.uvs = m.uvs;
    if (m.has_normals()) {
        t.normals = m.normals;
    } else {
        Mesh copy = m;
        compute_vertex_normals(copy);
        t.normals = copy.normals;
    }
    t.triangles = m.triangles;
    return t;
}

}  // namespace

std::function<int()> setup_scene(CLI::App& sub) {
    struct Options {
        std::string scene, output;
        bool json = false;
    };
    auto o = std::make_shared<Options>();
    sub.require_subcommand(1);
    CLI::App* info = sub.add_subcommand("info", "The scene's object, surfaces, lights and cameras");
    info->add_option("SCENE", o->scene, "Scene file (.json) or built-in: cushion-box, sphere-furnace")->required();
    info->add_flag("--json", o->json, "Machine-readable summary on stdout");
    CLI::App* mesh = sub.add_subcommand("export-mesh", "Write the object's mesh (world space, atlas uvs, normals) as an OBJ");
    mesh->add_option("SCENE", o->scene, "Scene file (.json) or built-in: cushion-box, sphere-furnace")->required();
    mesh->add_option("-o,--output", o->output, "Mesh (.obj)")->required();
    mesh->add_flag("--json", o->json, "Machine-readable summary on stdout");
    return [o, info, mesh] {
        Scene scene = load_scene_or_builtin(o->scene);
        const Mesh& m = scene.object.mesh;
        Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
        for (const auto& p : m.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        nlohmann::json object = {{"name", scene.object.name}, {"vertices", m.vertex_count()},
                                 {"triangles", m.triangles.size()}, {"area", m.area()},
                                 {"bounds_min", vec_json(lo)}, {"bounds_max", vec_json(hi)}};
        if (mesh->parsed()) {
            write_obj(o->output, to_triangle_mesh(m, scene.name + ": object"));
            if (o->json) print(nlohmann::json{{"output", o->output}, {"scene", scene.name}, {"object", object}}.dump(2) + "\n");
            else if (!global_options().quiet)
                print(fmt::format("{}: wrote {} ({} vertices, {} triangles)\n", scene.name, o->output, m.vertex_count(),
                                  m.triangles.size()));
            return 0;
        }
        (void)info;
        nlohmann::json cams = nlohmann::json::array();
        for (const auto& c : scene.cameras)
            cams.push_back({{"name", c.name}, {"position", vec_json(c.position)}, {"look_at", vec_json(c.look_at)},
                            {"up", vec_json(c.up)}, {"fov_deg", c.fov_deg}, {"width", c.width}, {"height", c.height}});
        nlohmann::json j = {{"scene", scene.name}, {"object", object}, {"surfaces", scene.surfaces.size()},
                            {"lights", scene.lights.size()}, {"cameras", cams}};
        if (o->json) {
            print(j.dump(2) + "\n");
        } else {
            std::string text = fmt::format("scene {}\n  object {}: {} vertices, {} triangles, bounds ({:.3g}, {:.3g}, {:.3g}) .. ({:.3g}, {:.3g}, {:.3g})\n",
                                           scene.name, scene.object.name, m.vertex_count(), m.triangles.size(), lo.x(), lo.y(),
                                           lo.z(), hi.x(), hi.y(), hi.z());
            text += fmt::format("  {} surfaces, {} lights\n", scene.surfaces.size(), scene.lights.size());
            for (const auto& c : scene.cameras)
                text += fmt::format("  camera {}: eye ({:.3g}, {:.3g}, {:.3g}) target ({:.3g}, {:.3g}, {:.3g}) fov {:.3g}\n", c.name,
                                    c.position.x(), c.position.y(), c.position.z(), c.look_at.x(), c.look_at.y(), c.look_at.z(),
                                    c.fov_deg);
            print(text);
        }
        return 0;
    };
}

}  // namespace slf::app
