// slf bake incoming|outgoing|image: the path-traced precomputation (src/bake).
#include "command.h"

#include "slf/bake/bake.h"
#include "slf/bake/quality.h"
#include "slf/core/clock.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"
#include "slf/dist/dist.h"
#include "slf/material/btf_io.h"
#include "slf/scene/builtin.h"
#include "slf/slf/image_output.h"

#include <nlohmann/json.hpp>

#include <functional>

namespace slf::app {

namespace {

// --quality presets of the SLF bakes (slf/bake/quality.h; options given on the command line win).
const BakePreset kPreview = bake_preset(Quality::Preview);
const BakePreset kFinal = bake_preset(Quality::Final);

// The sample a bake's time is estimated from: its scene, directions and depth on this atlas
// side at 1 spp.
constexpr int kEstimateSampleSide = 32;

struct BakeCli {
    std::string scene, output, checkpoint, directions, material = "scene", camera, compression = "zip", btf, object, quality = "preview";
    float uv_scale = 1, target_error = 0;
    double time_limit = 0;
    int max_spp = 0;
    int size = kPreview.size, spp = kPreview.spp, max_depth = 64, tile = 16, threads = 0, width = 0, height = 0;
    std::uint64_t seed = 1;
    bool no_checkpoint = false, as_float = false, quick = false, json = false, independent = false;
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

void add_slf_outputs(CLI::App& c, BakeCli& o, const char* default_dirs, const std::string& final_dirs) {
    c.add_option("--quality", o.quality,
                 fmt::format("Preset of --size, --spp{}: preview ({}^2, {} spp{}: minutes) or final ({}^2, {} spp{}: hours)",
                             final_dirs.empty() ? "" : " and --directions", kPreview.size, kPreview.spp,
                             final_dirs.empty() ? "" : std::string(", ") + default_dirs, kFinal.size, kFinal.spp,
                             final_dirs.empty() ? "" : ", " + final_dirs))
        ->check(CLI::IsMember({"preview", "final"}));
    c.add_option("--size", o.size, "Atlas width and height in texels (--quality final: 512)")->check(CLI::Range(1, 8192));
    o.directions = default_dirs;
    c.add_option("--directions", o.directions, "Direction set: hemicube, hemicube:N, uniform:N, parabolic:N, ubo81");
    c.add_flag("--float", o.as_float, "Write FLOAT instead of HALF");
    c.add_option("--compression", o.compression, "EXR compression: none, zip, piz");
}

// --quick replaces the defaults of the options the command line leaves out.
// default_dirs: the subcommand's own (o.directions is shared by incoming and outgoing, and holds
// the default of whichever was set up last unless --directions is given).
BakeOptions make_options(const BakeCli& o, const CLI::App& cmd, const std::string& quick_dirs, int quick_size, int quick_spp,
                         const std::string& default_dirs = "") {
    BakeOptions b;
    auto given = [&](const char* name) {
        const CLI::Option* opt = cmd.get_option_no_throw(name);
        return opt && opt->count() > 0;
    };
    bool q = o.quick;
    // --quality final (SLF bakes only: images have --width/--height) replaces the preview defaults.
    const bool final_quality = cmd.get_option_no_throw("--quality") != nullptr && parse_quality(o.quality, "--quality") == Quality::Final;
    const int size = final_quality && !given("--size") ? kFinal.size : o.size;
    const int spp = final_quality && !given("--spp") ? kFinal.spp : o.spp;
    std::string preset_dirs = given("--directions") || default_dirs.empty() ? o.directions : default_dirs;
    if (final_quality && !given("--directions") && cmd.get_name() == "incoming") preset_dirs = kFinal.incoming_directions;
    b.width = b.height = (q && !given("--size")) ? quick_size : size;
    b.spp = (q && !given("--spp")) ? quick_spp : spp;
    std::string dirs = (q && !given("--directions")) ? quick_dirs : preset_dirs;
    if (!dirs.empty()) b.directions = DirectionSet::parse(dirs, "--directions");
    b.seed = o.seed;
    b.max_depth = o.max_depth;
    b.tile = o.tile;
    if (!o.no_checkpoint) b.checkpoint = o.checkpoint.empty() ? o.output + ".ckpt" : o.checkpoint;
    return b;
}

// The bake's time, estimated before it starts from a timed sample: the same scene, directions,
// depth and seed on a kEstimateSampleSide^2 atlas at 1 spp (no checkpoint, no progress lines),
// the full bake taking (W H / side^2) x spp times the sample's rays at the sample's rays/s.
// Printed as a status line; 0 (and nothing printed) when the bake is no larger than the sample
// or runs under mpirun (the sample would be a collective job).
double estimate_seconds(const BakeOptions& full, const std::function<void(const BakeOptions&, BakeStats*)>& bake) {
    if (dist::world().distributed() || full.width * full.height <= kEstimateSampleSide * kEstimateSampleSide) return 0;
    BakeOptions sample = full;
    sample.width = sample.height = kEstimateSampleSide;
    sample.spp = 1;
    sample.target_error = 0;  // adaptive bakes: the estimate is of their minimum, spp per direction
    sample.checkpoint.clear();
    BakeStats s;
    const bool had_sink = progress_sink() != nullptr;
    set_progress_sink(nullptr);
    try {
        bake(sample, &s);
    } catch (...) {
        if (had_sink) set_progress_sink(make_stderr_progress_sink());
        throw;
    }
    if (had_sink) set_progress_sink(make_stderr_progress_sink());
    if (s.rays == 0 || !(s.rays_per_second() > 0)) return 0;
    const double scale = double(full.width) * full.height / (double(kEstimateSampleSide) * kEstimateSampleSide) * full.spp;
    const double seconds = double(s.rays) * scale / s.rays_per_second();
    progress_message(fmt::format(
        "estimate: about {} for {} x {} texels x {} directions x {} spp (basis: a {}^2-texel, 1-spp sample "
        "traced {} rays at {:.3g} rays/s in {:.2f} s; its rays scaled by texels and spp)",
        seconds < 120    ? fmt::format("{:.0f} s", seconds)
        : seconds < 7200 ? fmt::format("{:.0f} min", seconds / 60)
                         : fmt::format("{:.1f} h", seconds / 3600),
        full.width, full.height, full.directions.size(), full.spp, kEstimateSampleSide, s.rays, s.rays_per_second(), s.seconds));
    return seconds;
}

void report(const BakeCli& o, const BakeStats& s, nlohmann::json extra) {
    if (!o.json) return;
    nlohmann::json j = {{"output", o.output},
                        {"seconds", s.seconds},
                        {"rays", s.rays},
                        {"paths", s.paths},
                        {"rays_per_second", s.rays_per_second()},
                        {"tiles", s.tiles},
                        {"tiles_resumed", s.tiles_resumed},
                        {"processes", dist::world().size}};
    j.update(extra);
    print(j.dump(2) + "\n");
}

// What adaptive sampling did (null for a bake without a target error).
nlohmann::json adaptive_json(const BakeOptions& b, const BakeStats& s) {
    if (!(b.target_error > 0)) return nullptr;
    return {{"target_error", b.target_error},
            {"max_spp", b.max_spp > 0 ? b.max_spp : kDefaultMaxSppFactor * b.spp},
            {"mean_spp", s.mean_spp},
            {"rms_relative_error", s.rms_relative_error},
            {"texels_at_max_spp", s.texels_at_max},
            {"deadline_reached", s.deadline_reached}};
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
    add_slf_outputs(*incoming, *o, kPreview.incoming_directions, kFinal.incoming_directions);
    CLI::App* outgoing = sub.add_subcommand("outgoing", "Reference outgoing SLF with full global illumination (analytic BRDF or BTF)");
    add_common(*outgoing, *o, "Output raw SLF (.exr)");
    add_slf_outputs(*outgoing, *o, "parabolic:8", "");
    outgoing->add_option("--material", o->material, "BRDF: scene, lambert:A|R,G,B, plastic:A|R,G,B:ROUGHNESS, mirror:F:A|R,G,B");
    auto* btf_opt = outgoing->add_option("--btf", o->btf, "The object wears this BTF (.btf.exr) instead of --material");
    outgoing->add_option("--uv-scale", o->uv_scale, "BTF tile repetitions across the atlas (as slf generate)")
        ->check(CLI::PositiveNumber)
        ->needs(btf_opt);
    outgoing
        ->add_flag("--independent-directions", o->independent,
                   "Trace --spp paths per direction on their own instead of sharing all the texel's samples among its directions "
                   "(the same rays, more noise on diffuse and rough surfaces; for comparisons)")
        ->excludes(btf_opt);
    auto* target = outgoing
                       ->add_option("--target-error", o->target_error,
                                    "Adaptive sampling: each texel takes batches of samples until the estimated relative standard error "
                                    "of its radiance is at most this (e.g. 0.02), --spp being the minimum")
                       ->check(CLI::Range(1e-6, 1.0))
                       ->excludes(btf_opt);
    outgoing->add_option("--max-spp", o->max_spp, "Adaptive sampling: most samples per texel and direction (default: 8 x --spp)")
        ->check(CLI::Range(1, 1 << 20))
        ->needs(target);
    outgoing
        ->add_option("--time-limit", o->time_limit,
                     "Adaptive sampling: seconds after which texels stop at their minimum (the result then depends on timing)")
        ->check(CLI::Range(0.001, 1e9))
        ->needs(target);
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
                throw Error(scene.name,
                            fmt::format("object '{}' with a lightmap atlas (uvs in [0, 1], no overlaps)", scene.objects[i].surface.name),
                            "a mesh without one: slf precompute generates it, or slf scene import");
            scene = scene.for_object(i);
        }
        if (incoming->parsed()) {
            BakeOptions b = make_options(*o, *incoming, "hemicube:8", 64, 4, kPreview.incoming_directions);
            const double estimate = estimate_seconds(b, [&](const BakeOptions& s, BakeStats* st) { bake_incoming(scene, s, st); });
            BakeStats stats;
            SurfaceLightField slf = bake_incoming(scene, b, &stats);
            slf.provenance().tool = "slf bake incoming";
            if (!dist::world().is_root()) return 0;  // mpirun: the root writes
            write_slf_exr(o->output, slf, write_options(*o));
            remove_checkpoint(b.checkpoint);
            report(*o, stats,
                   {{"kind", "incoming"},
                    {"size", b.width},
                    {"directions", b.directions.name()},
                    {"spp", b.spp},
                    {"valid_texels", slf.valid_count()},
                    {"estimated_seconds", estimate}});
            return 0;
        }
        if (outgoing->parsed()) {
            BakeOptions b = make_options(*o, *outgoing, "parabolic:8", 64, 4, "parabolic:8");
            b.shared_directions = !o->independent;
            if (o->target_error > 0 && o->independent)
                throw Error("--target-error", "shared view directions", "--independent-directions");
            b.target_error = o->target_error;
            b.max_spp = o->max_spp;
            if (o->max_spp > 0 && o->max_spp < b.spp)
                throw Error("--max-spp", fmt::format("at least --spp ({})", b.spp), std::to_string(o->max_spp));
            if (o->time_limit > 0) b.deadline = steady_deadline(o->time_limit);
            const CLI::Option* material_opt = outgoing->get_option_no_throw("--material");
            if (!o->btf.empty() && material_opt && material_opt->count() > 0)
                throw Error("--material", "either --material or --btf", "both");
            BakeStats stats;
            SurfaceLightField slf;
            std::string material_name;
            double estimate = 0;
            if (!o->btf.empty()) {
                Btf btf = read_btf_exr(o->btf);
                material_name = "btf:" + btf.name();
                estimate = estimate_seconds(b,
                                            [&](const BakeOptions& s, BakeStats* st) { bake_outgoing(scene, btf, o->uv_scale, s, st); });
                slf = bake_outgoing(scene, btf, o->uv_scale, b, &stats);
            } else {
                SurfaceMaterial m = parse_material_spec(o->material, scene.object.material, "--material");
                material_name = o->material;
                estimate = estimate_seconds(b, [&](const BakeOptions& s, BakeStats* st) { bake_outgoing(scene, m, s, st); });
                slf = bake_outgoing(scene, m, b, &stats);
            }
            if (!dist::world().is_root()) return 0;  // mpirun: the root writes
            slf.provenance().tool = "slf bake outgoing";
            if (!o->btf.empty()) slf.provenance().btf = o->btf;  // the file, as generate records it
            write_slf_exr(o->output, slf, write_options(*o));
            remove_checkpoint(b.checkpoint);
            report(*o, stats,
                   {{"kind", "outgoing"},
                    {"size", b.width},
                    {"directions", b.directions.name()},
                    {"spp", b.spp},
                    {"valid_texels", slf.valid_count()},
                    {"material", material_name},
                    {"samples", o->btf.empty() && b.shared_directions ? "shared" : "per direction"},
                    {"uv_scale", o->uv_scale},
                    {"estimated_seconds", estimate},
                    {"adaptive", adaptive_json(b, stats)}});
            return 0;
        }
        check_hdr_image_output(o->output, "--output");  // before the bake
        if (scene.cameras.empty()) throw Error(scene.name, "a scene with at least one camera", "none");
        const SceneCamera& cam = o->camera.empty() ? scene.cameras.front() : scene.camera(o->camera);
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
        if (!dist::world().is_root()) return 0;            // mpirun: the root writes
        write_image(o->output, img, ExrPixelType::Float);  // .exr or .hdr by the extension
        remove_checkpoint(b.checkpoint);
        report(*o, stats, {{"kind", "image"}, {"camera", cam.name}, {"width", b.width}, {"height", b.height}, {"spp", b.spp}});
        return 0;
    };
}

}  // namespace slf::app
