// slf export-gltf: the baked result as glTF 2.0 (a scene package, or one .slfc on its mesh):
// meshes with the atlas as TEXCOORD_1, the view-averaged lightmap as emissive texture and the
// L1 directional part under SLFKIT_directional_lightmap (docs/file-formats.md, "glTF export").
#include "command.h"

#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/package/gltf_export.h"
#include "slf/package_format/manifest.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>

namespace slf::app {

std::function<int()> setup_export_gltf(CLI::App& sub) {
    struct Options {
        std::string input, output, mesh;
        bool no_directional = false, no_fill = false, json = false;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("INPUT", o->input, "Scene package (.slfscene folder) or one compressed SLF (.slfc, with --mesh)")->required();
    sub.add_option("-o,--output", o->output, "glTF output: .glb (one file) or .gltf (with STEM.bin and STEM_*.png beside it)")
        ->required();
    sub.add_option("--mesh", o->mesh, "The .slfc's mesh (.obj, .gltf, .glb) with its atlas uvs (a single .slfc only)");
    sub.add_flag("--no-directional", o->no_directional, "Leave out the L1 directional coefficients (SLFKIT_directional_lightmap)");
    sub.add_flag("--no-fill", o->no_fill, "Leave texels outside the charts black (default: filled by dilation and push-pull)");
    sub.add_flag("--json", o->json, "Machine-readable summary on stdout");
    return [o] {
        namespace fs = std::filesystem;
        std::string ext = fs::path(o->output).extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        if (ext != ".glb" && ext != ".gltf") throw Error("--output", "a .glb or .gltf file", "'" + o->output + "'");
        check_outputs({{"--output", o->output}}, {{"INPUT", o->input}, {"--mesh", o->mesh}});
        GltfExportOptions options;
        options.directional = !o->no_directional;
        options.fill_gutters = !o->no_fill;
        GltfExportReport r;
        if (is_scene_package(o->input)) {
            if (!o->mesh.empty()) throw Error("--mesh", "no --mesh with a scene package (its meshes are in it)", "'" + o->mesh + "'");
            r = export_package_gltf(read_package(o->input), o->output, options);
        } else {
            std::error_code ec;
            if (fs::is_directory(o->input, ec))
                throw Error(o->input, "a scene package (a folder with scene.json) or a .slfc file", "a folder without scene.json");
            if (!fs::exists(o->input, ec)) throw Error(o->input, "an existing .slfscene or .slfc", "no such file");
            if (o->mesh.empty()) throw Error("--mesh", "the mesh of the .slfc " + o->input + " (a single .slfc needs --mesh)", "none");
            GltfObjectInput in;
            in.slfc = read_slfc(o->input);
            in.mesh = load_mesh(o->mesh);
            if (!in.mesh.has_uvs()) throw Error(o->mesh, "a mesh with the .slfc's atlas uvs", "a mesh without texture coordinates");
            in.name = fs::path(o->input).stem().string();
            r = export_gltf({std::move(in)}, {}, o->output, options);
        }
        if (o->json) {
            nlohmann::json objects = nlohmann::json::array();
            for (const auto& ob : r.objects)
                objects.push_back({{"name", ob.name},
                                   {"atlas", {ob.width, ob.height}},
                                   {"triangles", ob.triangles},
                                   {"lightmap_max", ob.lightmap_max},
                                   {"lightmap_mean", {ob.lightmap_mean.x(), ob.lightmap_mean.y(), ob.lightmap_mean.z()}}});
            print(nlohmann::json(
                      {{"output", o->output}, {"objects", objects}, {"emitters", r.emitters}, {"cameras", r.cameras}, {"bytes", r.bytes}})
                      .dump(2) +
                  "\n");
        } else if (!global_options().quiet) {
            print(fmt::format("{}: {} objects, {} emitters, {} cameras, {} bytes\n", o->output, r.objects.size(), r.emitters, r.cameras,
                              r.bytes));
        }
        return 0;
    };
}

}  // namespace slf::app
