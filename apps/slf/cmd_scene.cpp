// slf scene info|export-mesh|import|generate: what a scene holds, its object's mesh as an OBJ for
// `slf render`, a designer's scene (glTF, FBX, COLLADA, OBJ, PLY) imported into scene JSON + one
// OBJ per object, and a generated large interior written as glTF (slf/package/interior.h).
#include "command.h"

#include "slf/core/error.h"
#include "slf/package/importer.h"
#include "slf/package/interior.h"
#include "slf/package/mesh_output.h"
#include "slf/scene/builtin.h"
#include "slf/scene/scene.h"
#include "slf/slf/synth.h"

#include <nlohmann/json.hpp>

#include <limits>

namespace slf::app {

namespace {

nlohmann::json vec_json(const Vec3f& v) { return {v.x(), v.y(), v.z()}; }

struct ImportArgs {
    std::string input, output;
    float texel_density = 32;
    int max_atlas = 8192;
    std::int64_t texel_budget = 0;
    int max_pages = 1;
    bool json = false, no_lightmap_check = false;
};

int run_import(const ImportArgs& a) {
    ImportOptions options;
    options.texel_density = a.texel_density;
    options.max_atlas_size = a.max_atlas;
    options.texel_budget = a.texel_budget;
    options.max_pages = a.max_pages;
    options.check_lightmap_uvs = !a.no_lightmap_check;
    const ImportReport r = import_scene(a.input, a.output, options);
    if (a.json) {
        nlohmann::json objects = nlohmann::json::array();
        for (const auto& ob : r.objects)
            objects.push_back({{"name", ob.name},
                               {"mesh", ob.mesh},
                               {"vertices", ob.vertices},
                               {"triangles", ob.triangles},
                               {"uv_source", ob.uv_source},
                               {"atlas_size", ob.atlas_size},
                               {"texel_density", ob.texel_density},
                               {"slf", ob.slf},
                               {"emissive", ob.emissive}});
        print(nlohmann::json({{"input", a.input},
                              {"scene", r.scene.string()},
                              {"meshes", r.meshes.string()},
                              {"format", r.format},
                              {"objects", objects},
                              {"lights", r.lights},
                              {"cameras", r.cameras},
                              {"texels", r.texels},
                              {"textures", r.texture_files},
                              {"warnings", r.warnings},
                              {"seconds_read", r.seconds_read},
                              {"seconds_lightmaps", r.seconds_lightmaps},
                              {"seconds_write", r.seconds_write}})
                  .dump(2) +
              "\n");
        return 0;
    }
    if (global_options().quiet) return 0;
    std::string text = fmt::format("{}: {} objects, {} lights, {} cameras, {} textures from {} ({}) in {:.2f} s\n", r.scene.string(),
                                   r.objects.size(), r.lights, r.cameras, r.texture_files, a.input, r.format,
                                   r.seconds_read + r.seconds_lightmaps + r.seconds_write);
    for (const auto& ob : r.objects)
        text += fmt::format("  {}: {} triangles, lightmap {} ({}^2{}){}{}\n", ob.name, ob.triangles, ob.uv_source, ob.atlas_size,
                            ob.slf ? fmt::format(", {:.3g} texels/m", ob.texel_density) : "", ob.emissive ? ", emissive" : "",
                            ob.slf ? "" : ", no SLF (pure emitter)");
    for (const auto& w : r.warnings) text += "  warning: " + w + "\n";
    print(text);
    return 0;
}

struct GenerateArgs {
    std::string output;
    InteriorOptions options;
    bool json = false;
};

int run_generate(const GenerateArgs& a) {
    const InteriorReport r = generate_interior(a.output, a.options);
    if (a.json) {
        print(nlohmann::json({{"output", a.output},
                              {"objects", r.objects},
                              {"emitters", r.emitters},
                              {"meshes", r.meshes},
                              {"cameras", r.cameras},
                              {"triangles", r.triangles},
                              {"vertices", r.vertices},
                              {"kinds", r.kinds},
                              {"room", {r.width, r.depth, r.height}},
                              {"seed", a.options.seed},
                              {"detail", a.options.detail},
                              {"bytes", r.bytes}})
                  .dump(2) +
              "\n");
    } else if (!global_options().quiet) {
        std::string kinds;
        for (const auto& [k, count] : r.kinds) kinds += fmt::format("{}{} {}", kinds.empty() ? "" : ", ", count, k);
        print(fmt::format("{}: {} objects ({} emitters), {} triangles, {} meshes, room {:.1f} x {:.1f} x {:.1f} m, {:.1f} MB\n  {}\n",
                          a.output, r.objects, r.emitters, r.triangles, r.meshes, r.width, r.depth, r.height, r.bytes / 1e6, kinds));
    }
    return 0;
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
    CLI::App* mesh = sub.add_subcommand(
        "export-mesh", "Write the object's mesh (world space, atlas uvs, normals) as OBJ, glTF or GLB (by the extension)");
    mesh->add_option("SCENE", o->scene, "Scene file (.json) or built-in: cushion-box, sphere-furnace")->required();
    mesh->add_option("-o,--output", o->output, "Mesh (.obj, .gltf + .bin, .glb; the format follows the extension)")->required();
    mesh->add_flag("--json", o->json, "Machine-readable summary on stdout");
    auto a = std::make_shared<ImportArgs>();
    CLI::App* imp = sub.add_subcommand("import", "Import a glTF/FBX/COLLADA/OBJ/PLY scene as scene JSON + one OBJ per object");
    imp->add_option("IN", a->input, "Scene file: .gltf, .glb, .fbx, .dae, .obj, .ply (anything Assimp reads)")->required();
    imp->add_option("-o,--output", a->output, "Scene file to write (scene.json; meshes go to scene.meshes/ beside it)")->required();
    imp->add_option("--texel-density", a->texel_density, "Texels per metre of the lightmap atlases (atlas_size)")
        ->capture_default_str()
        ->check(CLI::Range(0.01f, 100000.0f));
    imp->add_option("--max-atlas", a->max_atlas, "Largest atlas side in texels; a larger object gets a lower density (a warning)")
        ->capture_default_str()
        ->check(CLI::Range(16, 8192));
    imp->add_option("--texel-budget", a->texel_budget,
                    "Total atlas texels of all objects (0: none); above it every object's density is scaled by one factor")
        ->capture_default_str()
        ->check(CLI::Range(std::int64_t(0), std::int64_t(1) << 40));
    imp->add_option("--max-pages", a->max_pages,
                    "Atlas pages per object: an object too large for one atlas at the density is cut into up to N objects "
                    "NAME.page1 ... (1: its density is lowered instead)")
        ->capture_default_str()
        ->check(CLI::Range(1, 64));
    imp->add_flag("--no-lightmap-check", a->no_lightmap_check, "Take TEXCOORD_1 as the lightmap without checking it for overlaps");
    imp->add_flag("--json", a->json, "Machine-readable summary on stdout");
    auto g = std::make_shared<GenerateArgs>();
    CLI::App* gen = sub.add_subcommand(
        "generate", "Write a generated office interior as glTF 2.0 (tables, chairs, shelves, lamps, panels; no uvs) to measure on");
    gen->add_option("-o,--output", g->output, "glTF file to write (.gltf with a .bin beside it, or .glb)")->required();
    gen->add_option("--objects", g->options.objects, "Objects (glTF nodes with a mesh), emitters included")
        ->capture_default_str()
        ->check(CLI::Range(kMinInteriorObjects, kMaxInteriorObjects));
    gen->add_option("--seed", g->options.seed, "Layout, colours and vase shapes")->capture_default_str();
    gen->add_option("--detail", g->options.detail, "Tessellation of the curved parts (triangles grow with its square)")
        ->capture_default_str()
        ->check(CLI::Range(kMinInteriorDetail, kMaxInteriorDetail));
    gen->add_flag("--json", g->json, "Machine-readable summary on stdout");
    return [o, a, g, info, mesh, imp, gen] {
        if (gen->parsed()) return run_generate(*g);
        if (imp->parsed()) return run_import(*a);
        if (mesh->parsed()) check_mesh_output(o->output, "--output");
        Scene scene = load_scene_or_builtin(o->scene);
        const Mesh& m = scene.object.mesh;
        Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
        for (const auto& p : m.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        nlohmann::json object = {{"name", scene.object.name}, {"vertices", m.vertex_count()}, {"triangles", m.triangles.size()},
                                 {"area", m.area()},          {"bounds_min", vec_json(lo)},   {"bounds_max", vec_json(hi)}};
        if (mesh->parsed()) {
            if (!m.has_uvs()) throw Error(scene.name + ": object", "an object mesh with a UV atlas", "a mesh without uvs");
            write_mesh(o->output, triangle_mesh_of(m), scene.object.name);
            if (o->json) print(nlohmann::json{{"output", o->output}, {"scene", scene.name}, {"object", object}}.dump(2) + "\n");
            else if (!global_options().quiet)
                print(fmt::format("{}: wrote {} ({} vertices, {} triangles)\n", scene.name, o->output, m.vertex_count(),
                                  m.triangles.size()));
            return 0;
        }
        (void)info;
        nlohmann::json cams = nlohmann::json::array();
        for (const auto& c : scene.cameras)
            cams.push_back({{"name", c.name},
                            {"position", vec_json(c.position)},
                            {"look_at", vec_json(c.look_at)},
                            {"up", vec_json(c.up)},
                            {"fov_deg", c.fov_deg},
                            {"width", c.width},
                            {"height", c.height}});
        // Lights of every kind, as the import summary counts them.
        std::size_t spots = 0;
        for (const auto& l : scene.point_lights) spots += l.is_spot() ? 1 : 0;
        const std::size_t lights = scene.lights.size() + scene.point_lights.size() + scene.directional_lights.size();
        const nlohmann::json light_kinds = {{"quad", scene.lights.size()},
                                            {"point", scene.point_lights.size() - spots},
                                            {"spot", spots},
                                            {"directional", scene.directional_lights.size()}};
        nlohmann::json j = {{"scene", scene.name},
                            {"object", object},
                            {"objects", std::max<std::size_t>(1, scene.objects.size())},
                            {"surfaces", scene.surfaces.size()},
                            {"lights", lights},
                            {"light_kinds", light_kinds},
                            {"cameras", cams}};
        if (o->json) {
            print(j.dump(2) + "\n");
        } else {
            std::string text = fmt::format(
                "scene {}\n  object {}: {} vertices, {} triangles, bounds ({:.3g}, {:.3g}, {:.3g}) .. ({:.3g}, {:.3g}, {:.3g})\n",
                scene.name, scene.object.name, m.vertex_count(), m.triangles.size(), lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
            if (scene.objects.size() > 1) text += fmt::format("  {} SLF objects in all\n", scene.objects.size());
            text += fmt::format("  {} surfaces, {} lights ({} quad, {} point, {} spot, {} directional)\n", scene.surfaces.size(), lights,
                                scene.lights.size(), scene.point_lights.size() - spots, spots, scene.directional_lights.size());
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
