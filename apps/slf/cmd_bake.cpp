// slf bake incoming|outgoing|image: the path-traced precomputation (src/bake).
#include "command.h"

#include "slf/slf/image_output.h"
#include "slf/bake/bake.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/dist/dist.h"
#include "slf/material/btf_io.h"
#include "slf/scene/builtin.h"

#include <nlohmann/json.hpp>

namespace slf::app {

namespace {

struct BakeCli {
    std::string scene, output, checkpoint, directions, material = "scene", camera, compression = "zip", btf, object;
    float uv_scale = 1;
    int size = 512, spp = 16, max_depth = 64, tile = 16, threads = 0, width = 0, height = 0;
    std::uint64_t seed = 1;
    bool no_checkpoint = false, as_float = false, quick = false, json = false;
};

void add_common(CLI::App& c, BakeCli& o, const std::string& what) {
    c.add_option("SCENE", o.scene, "Scene file (.json) or built-in: cushion-box, sphere-furnace")->required();
    c.add_option("-o,--output", o.output, what)->required();
    c.add_option("--object", o.object, "Whole scenes: the object to bake (default: the first); the others light and occlude it");
    c.add_option("--spp", o.spp, "Samples per texel and direction (per pixel for images)")->check(CLI::Range(1, 1 << 20));
    c.add_option("--seed", o.seed, "Random seed (results are deterministic for a seed)");
    c.add_option("--max-depth", o.max_depth, "Most bounces per path (Russian roulette ends most earlier)")->check(CLI::Range(1, 1024));
    c.add_option("--tile", o.tile, "Tile side in texels (the unit of work and of checkpoints)")->check(CLI::Range(1, 1024));
    c.add_option("--threads", o.threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 4096));
    c.add_option("--checkpoint", o.checkpoint, "Checkpoint file (default: OUTPUT.ckpt); rerun the same command to resume");
    c.add_flag("--no-checkpoint", o.no_checkpoint, "Do not write a checkpoint");
    c.add_flag("--quick", o.quick, "Small, fast settings for tests and previews (explicit options win)");
    c.add_flag("--json", o.json, "Print a JSON summary to stdout");
}

void add_slf_outputs(CLI::App& c, BakeCli& o, const char* default_dirs) {
    c.add_option("--size", o.size, "Atlas width and height in texels")->check(CLI::Range(1, 8192));
    o.directions = default_dirs;
    c.add_option("--directions", o.directions, "Direction set: hemicube, hemicube:N, uniform:N, parabolic:N, ubo81");
    c.add_flag("--float", o.as_float, "Write FLOAT instead of HALF");
    c.add_option("--compression", o.compression, "EXR compression: none, zip, piz");
}

// --quick replaces the defaults of the options the command line leaves out.
BakeOptions make_options(const BakeCli& o, const CLI::App& cmd, const std::string& quick_dirs, int quick_size, int quick_spp) {
    BakeOptions b;
    auto given = [&](const char* name) {
        const CLI::Option* opt = cmd.get_option_no_throw(name);
        return opt && opt->count() > 0;
    };
    bool q = o.quick;
    b.width = b.height = (q && !given("--size")) ? quick_size : o.size;
    b.spp = (q && !given("--spp")) ? quick_spp : o.spp;
    std::string dirs = (q && !given("--directions")) ? quick_dirs : o.directions;
    if (!dirs.empty()) b.directions = DirectionSet::parse(dirs, "--directions");
    b.seed = o.seed;
    b.max_depth = o.max_depth;
    b.tile = o.tile;
    if (!o.no_checkpoint) b.checkpoint = o.checkpoint.empty() ? o.output + ".ckpt" : o.checkpoint;
    return b;
}

void report(const BakeCli& o, const BakeStats& s, nlohmann::json extra) {
    if (!o.json) return;
    nlohmann::json j = {{"output", o.output}, {"seconds", s.seconds}, {"rays", s.rays}, {"paths", s.paths},
                        {"rays_per_second", s.rays_per_second()}, {"tiles", s.tiles}, {"tiles_resumed", s.tiles_resumed},
                        {"processes", dist::world().size}};
    j.update(extra);
    print(j.dump(2) + "\n");
}

SlfWriteOptions write_options(const BakeCli& o) {
    SlfWriteOptions w;
    w.pixel_type = o.as_float ? ExrPixelType::Float : ExrPixelType::Half;
    w.compression = parse_compression(o.compression, "--compression");
    return w;
}

}  // namespace

std::function<int()> setup_bake(CLI::App& sub) {
    auto o = std::make_shared<BakeCli>();
    sub.require_subcommand(1);
    CLI::App* incoming = sub.add_subcommand("incoming", "Incoming SLF: incident radiance per texel and direction cell (self-hits zero)");
    add_common(*incoming, *o, "Output raw SLF (.exr)");
    add_slf_outputs(*incoming, *o, "hemicube");
    CLI::App* outgoing = sub.add_subcommand("outgoing", "Reference outgoing SLF with full global illumination (analytic BRDF or BTF)");
    add_common(*outgoing, *o, "Output raw SLF (.exr)");
    add_slf_outputs(*outgoing, *o, "parabolic:8");
    outgoing->add_option("--material", o->material,
                         "BRDF: scene, lambert:A|R,G,B, plastic:A|R,G,B:ROUGHNESS, mirror:F:A|R,G,B");
    auto* btf_opt = outgoing->add_option("--btf", o->btf, "The object wears this BTF (.btf.exr) instead of --material");
    outgoing->add_option("--uv-scale", o->uv_scale, "BTF tile repetitions across the atlas (as slf generate)")
        ->check(CLI::PositiveNumber)
        ->needs(btf_opt);
    CLI::App* image = sub.add_subcommand("image", "Path-traced reference picture from a named camera (RGBA EXR)");
    add_common(*image, *o, "Output image (.exr)");
    image->add_option("--camera", o->camera, "Camera name (default: the scene's first camera)");
    image->add_option("--width", o->width, "Image width (default: the camera's)")->check(CLI::Range(1, 16384));
    image->add_option("--height", o->height, "Image height (default: the camera's)")->check(CLI::Range(1, 16384));
    image->add_option("--material", o->material, "The object's BRDF, as for outgoing");
    auto* image_btf = image->add_option("--btf", o->btf, "The object wears this BTF (.btf.exr) instead of --material");
    image->add_option("--uv-scale", o->uv_scale, "BTF tile repetitions across the atlas (as slf generate)")
        ->check(CLI::PositiveNumber)
        ->needs(image_btf);
    return [o, incoming, outgoing, image] {
        ThreadLimit limit(o->threads);
        Scene scene = load_scene_or_builtin(o->scene);
        if (!o->object.empty() || !scene.objects.empty()) {
            const std::size_t i = o->object.empty() ? 0 : scene.object_index(o->object);
            if (!scene.objects.empty() && scene.objects[i].needs_atlas)
                throw Error(scene.name, fmt::format("object '{}' with a lightmap atlas (uvs in [0, 1], no overlaps)", scene.objects[i].surface.name),
                            "a mesh without one: slf precompute generates it, or slf scene import");
            scene = scene.for_object(i);
        }
        if (incoming->parsed()) {
            BakeOptions b = make_options(*o, *incoming, "hemicube:8", 64, 4);
            BakeStats stats;
            SurfaceLightField slf = bake_incoming(scene, b, &stats);
            slf.provenance().tool = "slf bake incoming";
            if (!dist::world().is_root()) return 0;  // mpirun: the root writes
            write_slf_exr(o->output, slf, write_options(*o));
            remove_checkpoint(b.checkpoint);
            report(*o, stats, {{"kind", "incoming"}, {"size", b.width}, {"directions", b.directions.name()},
                               {"spp", b.spp}, {"valid_texels", slf.valid_count()}});
            return 0;
        }
        if (outgoing->parsed()) {
            BakeOptions b = make_options(*o, *outgoing, "parabolic:8", 64, 4);
            const CLI::Option* material_opt = outgoing->get_option_no_throw("--material");
            if (!o->btf.empty() && material_opt && material_opt->count() > 0)
                throw Error("--material", "either --material or --btf", "both");
            BakeStats stats;
            SurfaceLightField slf;
            std::string material_name;
            if (!o->btf.empty()) {
                Btf btf = read_btf_exr(o->btf);
                material_name = "btf:" + btf.name();
                slf = bake_outgoing(scene, btf, o->uv_scale, b, &stats);
            } else {
                Material m = parse_material_spec(o->material, scene.object.material, "--material");
                material_name = o->material;
                slf = bake_outgoing(scene, m, b, &stats);
            }
            if (!dist::world().is_root()) return 0;  // mpirun: the root writes
            slf.provenance().tool = "slf bake outgoing";
            if (!o->btf.empty()) slf.provenance().btf = o->btf;  // the file, as generate records it
            write_slf_exr(o->output, slf, write_options(*o));
            remove_checkpoint(b.checkpoint);
            report(*o, stats, {{"kind", "outgoing"}, {"size", b.width}, {"directions", b.directions.name()},
                               {"spp", b.spp}, {"valid_texels", slf.valid_count()}, {"material", material_name},
                               {"uv_scale", o->uv_scale}});
            return 0;
        }
        check_hdr_image_output(o->output, "--output");  // before the bake
        if (scene.cameras.empty()) throw Error(scene.name, "a scene with at least one camera", "none");
        const Camera& cam = o->camera.empty() ? scene.cameras.front() : scene.camera(o->camera);
        BakeOptions b = make_options(*o, *image, "", 0, 8);
        b.width = o->width ? o->width : (o->quick ? std::max(1, cam.width / 2) : cam.width);
        b.height = o->height ? o->height : (o->quick ? std::max(1, cam.height / 2) : cam.height);
        const CLI::Option* image_material = image->get_option_no_throw("--material");
        if (!o->btf.empty() && image_material && image_material->count() > 0)
            throw Error("--material", "either --material or --btf", "both");
        BakeStats stats;
        RgbaImage img;
        if (!o->btf.empty()) {
            const Btf btf = read_btf_exr(o->btf);
            img = bake_image(scene, cam, btf, o->uv_scale, b, &stats);
        } else {
            img = bake_image(scene, cam, parse_material_spec(o->material, scene.object.material, "--material"), b, &stats);
        }
        if (!dist::world().is_root()) return 0;  // mpirun: the root writes
        write_image(o->output, img, ExrPixelType::Float);  // .exr or .hdr by the extension
        remove_checkpoint(b.checkpoint);
        report(*o, stats, {{"kind", "image"}, {"camera", cam.name}, {"width", b.width}, {"height", b.height}, {"spp", b.spp}});
        return 0;
    };
}

}  // namespace slf::app
