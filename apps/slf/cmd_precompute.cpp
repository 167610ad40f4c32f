// slf precompute SCENE -o ROOM.slfscene: the whole pipeline on a whole scene -- every SLF object
// baked, generated (BTF objects) and compressed into one scene package that slf render opens.
// Resumable: rerun the same command after a kill (finished objects are kept, a bake in progress
// resumes from its checkpoint). Under mpirun -np N each object's bake and compression are
// shared by the ranks (src/package/scene_package.cpp); the package is the one of one process.
#include "command.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/package/precompute.h"
#include "slf/scene/scene.h"

#include <nlohmann/json.hpp>

namespace slf::app {

std::function<int()> setup_precompute(CLI::App& sub) {
    struct Options {
        std::string scene, output, quality = "preview", mirrors = "render", indirect = "photons";
        float texel_density = 0, target_error = 0;
        double time_limit = 0;
        std::int64_t texel_budget = 0;
        int spp = 0, clusters = 0, threads = 0, max_spp = 0;
        std::uint64_t seed = 1;
        bool json = false, independent = false, no_denoise = false, stitch_seams = false;
        int zstd = 0;
        int albedo_max_side = kDefaultAlbedoMaxSide;
        float photons = kDefaultPhotonsPerSample;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("SCENE", o->scene, "Scene file (.json) or built-in: cushion-room, cushion-box, sphere-furnace")->required();
    sub.add_option("-o,--output", o->output, "Scene package folder (ROOM.slfscene)")->required();
    sub.add_option("--quality", o->quality, "preview (16 texels/m, 4 spp, 32 clusters) or final (64 texels/m, 16 spp, 128 clusters)")
        ->capture_default_str();
    sub.add_option("--texel-density", o->texel_density, "Texels per metre (default: the preset's); objects' atlas_size wins")
        ->check(CLI::Range(0.01f, 100000.0f));
    sub.add_option("--texel-budget", o->texel_budget,
                   "Total atlas texels of all objects (0: none); above it every atlas side is scaled by one factor (predictable "
                   "bake time)")
        ->capture_default_str()
        ->check(CLI::Range(std::int64_t(0), std::int64_t(1) << 40));
    sub.add_option("--spp", o->spp, "Samples per texel and direction (default: the preset's)")->check(CLI::Range(1, 1 << 20));
    sub.add_option("--clusters", o->clusters, "Local PCA clusters per object (default: the preset's)")->check(CLI::Range(1, 1 << 16));
    sub.add_option("--seed", o->seed, "Random seed");
    sub.add_option("--threads", o->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 4096));
    sub.add_flag("--independent-directions", o->independent,
                 "Outgoing bakes: trace --spp paths per direction on their own instead of sharing each texel's samples among its "
                 "directions (the same rays, more noise; for comparisons)");
    auto* target = sub.add_option("--target-error", o->target_error,
                                  "Outgoing bakes, adaptive sampling: each texel takes batches of samples until the estimated "
                                  "relative standard error of its radiance is at most this (e.g. 0.02); --spp is the minimum")
                       ->check(CLI::Range(1e-6, 1.0));
    sub.add_option("--max-spp", o->max_spp, "Adaptive sampling: most samples per texel and direction (default: 8 x the minimum)")
        ->check(CLI::Range(1, 1 << 20))
        ->needs(target);
    sub.add_option("--time-limit", o->time_limit,
                   "Adaptive sampling: seconds for the whole precomputation; each object's texels stop at their minimum once its "
                   "share of the time is spent (the result then depends on timing)")
        ->check(CLI::Range(0.001, 1e9))
        ->needs(target);
    sub.add_flag("--stitch-seams", o->stitch_seams,
                 "Move each SLF's texels along its chart seams so that bilinear lookups on both sides agree (least squares; "
                 "creases left alone)");
    sub.add_option("--mirrors", o->mirrors,
                   "Objects with a mirror part: 'render' (the renderers draw their reflection -- flat ones as planar mirrors, "
                   "curved ones from a reflection probe; the SLF keeps the rest) or 'baked' (the mirror image baked into the SLF, "
                   "blurred to its view directions)")
        ->capture_default_str()
        ->check(CLI::IsMember({"render", "baked"}));
    sub.add_option("--indirect", o->indirect,
                   "Analytic-material objects' diffuse light scattered at least once: 'photons' (light tracing, one pass for the "
                   "whole scene: small bright secondary sources without fireflies) or 'paths' (each texel's own sample paths)")
        ->capture_default_str()
        ->check(CLI::IsMember({"photons", "paths"}));
    sub.add_option("--photons", o->photons, "With --indirect photons: photons per sample (x the preset's spp x the atlas texels)")
        ->capture_default_str()
        ->check(CLI::Range(1e-3f, 1e4f));
    sub.add_flag("--no-denoise", o->no_denoise, "Keep the baked SLFs as they are (by default each is denoised before compression)");
    sub.add_option("--zstd", o->zstd, "Write every object's .slfc as a zstd frame at this level (1 to 22; 0: plain OpenEXR)")
        ->check(CLI::Range(0, 22));
    sub.add_option("--albedo-max-side", o->albedo_max_side,
                   fmt::format("Textured objects: the albedo detail atlas's side at most this many texels (or the SLF atlas's, if "
                               "larger; 1 to {}, default {})",
                               kMaxAlbedoAtlasSide, kDefaultAlbedoMaxSide))
        ->check(CLI::Range(1, kMaxAlbedoAtlasSide));
    sub.add_flag("--json", o->json, "Print a JSON summary to stdout");
    return [o] {
        ThreadLimit limit(o->threads);
        PrecomputeOptions p;
        p.quality = parse_quality(o->quality, "--quality");
        p.texel_density = o->texel_density;
        p.texel_budget = o->texel_budget;
        p.spp = o->spp;
        p.clusters = o->clusters;
        p.shared_directions = !o->independent;
        p.denoise = !o->no_denoise;
        p.stitch_seams = o->stitch_seams;
        p.mirrors_at_render = o->mirrors == "render";
        p.light_tracing = o->indirect == "photons";
        p.photons_per_sample = o->photons;
        p.zstd_level = o->zstd;
        p.albedo_max_side = o->albedo_max_side;
        p.seed = o->seed;
        if (o->target_error > 0 && o->independent) throw Error("--target-error", "shared view directions", "--independent-directions");
        p.target_error = o->target_error;
        p.max_spp = o->max_spp;
        p.time_limit = o->time_limit;
        const Scene scene = load_scene_or_builtin(o->scene);
        const PrecomputeReport r = precompute_scene(scene, o->output, p);
        if (o->json) {
            nlohmann::json objects = nlohmann::json::array();
            for (const auto& ob : r.objects)
                objects.push_back({{"name", ob.name},
                                   {"route", ob.route},
                                   {"mirror", ob.mirror.empty() ? nlohmann::json(nullptr) : nlohmann::json(ob.mirror)},
                                   {"atlas_size", ob.atlas_size},
                                   {"texel_density", ob.texel_density},
                                   {"seconds_bake", ob.seconds_bake},
                                   {"seconds_generate", ob.seconds_generate},
                                   {"seconds_denoise", ob.seconds_denoise},
                                   {"covered_texels", ob.covered_texels},
                                   {"relative_noise", ob.relative_noise},
                                   {"relative_noise_after", ob.relative_noise_after},
                                   {"seam_edges", ob.seam_edges},
                                   {"seam_mismatch_before", ob.seam_mismatch_before},
                                   {"seam_mismatch_after", ob.seam_mismatch_after},
                                   {"seconds_compress", ob.seconds_compress},
                                   {"adaptive", p.target_error > 0 && ob.route == "reference"
                                                    ? nlohmann::json({{"mean_spp", ob.mean_spp},
                                                                      {"rms_relative_error", ob.rms_relative_error},
                                                                      {"texels_at_max_spp", ob.texels_at_max_spp},
                                                                      {"deadline_reached", ob.deadline_reached}})
                                                    : nlohmann::json(nullptr)},
                                   {"slfc_bytes", ob.slfc_bytes},
                                   {"albedo_side", ob.albedo_side},
                                   {"albedo_gpu_bytes", ob.albedo_gpu_bytes},
                                   {"resumed", ob.resumed}});
            print(nlohmann::json({{"package", o->output},
                                  {"seconds", r.seconds},
                                  {"package_bytes", r.package_bytes},
                                  {"texels", r.texels},
                                  {"photons", r.photons},
                                  {"photon_deposits", r.photon_deposits},
                                  {"seconds_photons", r.seconds_photons},
                                  {"warnings", r.warnings},
                                  {"objects", objects}})
                      .dump(2) +
                  "\n");
        } else if (!global_options().quiet) {
            std::string text = fmt::format("{}: {} objects, {:.1f} MB, {:.1f} s\n", o->output, r.objects.size(), r.package_bytes / 1e6,
                                           r.seconds);
            for (const auto& ob : r.objects)
                if (ob.albedo_side > 0)
                    text += fmt::format("  {}: albedo detail {}^2 over a {}^2 SLF atlas ({:.2f} MB of GPU texture with mips)\n", ob.name,
                                        ob.albedo_side, ob.atlas_size, ob.albedo_gpu_bytes / 1e6);
            for (const auto& w : r.warnings) text += "  warning: " + w + "\n";
            print(text);
        }
        return 0;
    };
}

}  // namespace slf::app
