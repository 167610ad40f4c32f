// The whole-scene precomputation into a scene package (manifest.h) and the per-object swap.
#pragma once

#include "slf/bake/quality.h"
#include "slf/package_format/manifest.h"
#include "slf/scene/albedo_atlas.h"
#include "slf/scene/scene.h"

#include <cstdint>
#include <string>
#include <vector>

namespace slf {

// PrecomputeOptions::photons_per_sample.
inline constexpr float kDefaultPhotonsPerSample = 16;

struct PrecomputeOptions {
    Quality quality = Quality::Preview;  // the preset (scene_preset)
    float texel_density = 0;             // texels per metre; 0: the preset's
    // Total texels of all objects' atlases (0: none): above it every object's atlas side is
    // scaled by one factor (precompute_scene; a warning in the report).
    std::int64_t texel_budget = 0;
    std::uint64_t seed = 1;
    // Overrides of the preset (0: the preset's).
    int spp = 0;
    int clusters = 0;
    // Analytic-material objects: the outgoing bake's view directions share their samples
    // (BakeOptions::shared_directions); false: independent paths per direction, for comparisons.
    bool shared_directions = true;
    // Every object's outgoing SLF is denoised (slf/denoise/denoiser.h) before it is compressed.
    bool denoise = true;
    // Every object's chart seams stitched (slf/denoise/seams.h) after denoising, before
    // compression. Off by default: on the cushion-room it removes the line along the cushion's
    // rim seam but pulls the texels on both sides of that tightly curved rim together, and the
    // cushion's per-pixel error against the path tracer rises from 6 to 7 % (docs/architecture.md).
    bool stitch_seams = false;
    // Adaptive sampling of the outgoing bakes (BakeOptions::target_error, max_spp; 0: off), the
    // preset's or --spp's samples being each texel's minimum. time_limit (seconds, 0: none) caps
    // the whole precomputation's bakes: each object gets a deadline at its share of the time
    // left, in proportion to its work, after which its texels stop at their minimum.
    float target_error = 0;
    int max_spp = 0;
    double time_limit = 0;
    // > 0: every objects/NAME.slfc written as a zstd frame at this level (SlfcWriteOptions).
    int zstd_level = 0;
    // Objects with a perfect-mirror part (an analytic material, shared directions) whose
    // reflection the renderers draw: a flat one (fit_mirror_plane) becomes a planar mirror, a
    // curved one gets a reflection probe at its bounds' centre. Their SLF is baked without the
    // mirror part (BakeOptions::leave_out_mirror), and the manifest carries the plane or the
    // probe's centre and the mean reflected radiance (mean_reflected_radiance). false: the mirror
    // part baked into the SLF like the rest (its image blurred to the direction set's cells).
    bool mirrors_at_render = true;
    // A textured object's albedo detail atlas side at most this (or its SLF atlas's side, if
    // larger; albedo_atlas_side), in [1, kMaxAlbedoAtlasSide].
    int albedo_max_side = kDefaultAlbedoMaxSide;
    // The analytic-material objects' diffuse terms take the light scattered at least once from
    // light tracing (slf/bake/photons.h; BakeOptions::indirect_irradiance) instead of their
    // shared samples' paths: photons_per_sample x the preset's spp x the objects' atlas texels
    // photons, one pass for the whole scene before the bakes. Objects with a BTF and
    // independent-direction bakes keep their paths. false: every object's paths (the old route).
    bool light_tracing = true;
    float photons_per_sample = kDefaultPhotonsPerSample;
};

// Samples of mean_reflected_radiance.
inline constexpr int kMirrorMeanSamples = 4096;

// The mean radiance a mirror reflects: `samples` points on the mesh (by area), each seen from a
// cosine-distributed direction about its triangle's normal, the radiance the path tracer of
// `scene` finds along the reflected ray; deterministic for a seed.
Vec3f mean_reflected_radiance(const Scene& scene, const Mesh& mesh, std::uint64_t seed, int samples = kMirrorMeanSamples);

struct PrecomputeObjectReport {
    std::string name;
    int atlas_size = 0;
    float texel_density = 0;  // texels per metre of its atlas at atlas_size
    double seconds_bake = 0, seconds_generate = 0, seconds_denoise = 0, seconds_compress = 0;
    float relative_noise = 0, relative_noise_after = 0;  // the denoiser's estimates before and after
    std::size_t covered_texels = 0;                      // left to the compressor's fill (BakeStats)
    std::size_t seam_edges = 0;                          // stitched (SeamStats)
    double seam_mismatch_before = 0, seam_mismatch_after = 0;
    // Adaptive bakes (PrecomputeOptions::target_error): BakeStats' figures; 0 otherwise.
    double mean_spp = 0, rms_relative_error = 0;
    std::size_t texels_at_max_spp = 0;
    bool deadline_reached = false;
    std::uint64_t slfc_bytes = 0;
    int albedo_side = 0;                 // a textured object's albedo detail atlas (0: none)
    std::uint64_t albedo_gpu_bytes = 0;  // its mip chain on the GPU (RGBA8)
    bool resumed = false;                // finished by an earlier, interrupted run
    std::string route;                   // "reference" (analytic material) or "btf" (incoming + generate)
    std::string mirror;                  // "planar", "probe" (PrecomputeOptions::mirrors_at_render) or empty
};

struct PrecomputeReport {
    std::vector<PrecomputeObjectReport> objects;
    std::int64_t texels = 0;            // over all objects' atlases
    std::vector<std::string> warnings;  // densities lowered (the atlas limit, the texel budget), one line each
    double seconds = 0;
    std::uint64_t package_bytes = 0;
    // Light tracing (PrecomputeOptions::light_tracing): photons traced, their deposits on the
    // objects' texels, seconds; 0 when off.
    std::uint64_t photons = 0, photon_deposits = 0;
    double seconds_photons = 0;
};

// Bakes, generates and compresses every SLF object of `scene` into the package `output`
// (see the header comment). Objects with an analytic material get the reference outgoing bake
// (full global illumination, the other objects lit by the same path tracer); objects with a BTF
// get the incoming bake (self-hits zero: the fast path neglects only the object's own
// interreflection; the other objects appear with their analytic materials) and naive generation.
// Any unit, any size: an object without a usable atlas gets a generated one whose density is
// lowered until it fits the preset's largest atlas (AtlasOptions::fit_density; a warning names
// the object and the density). With options.texel_budget, when the objects' atlases sum above
// it, every side is scaled by one factor sqrt(budget / sum) (at least 16 texels; up to four
// rounds); an object whose side more than halves (its gutters would go) or whose uvs overlap at
// the new side gets an atlas generated at it.
// Throws slf::Error before any work on bad input (too many charts for any atlas, unreadable BTF).
PrecomputeReport precompute_scene(const Scene& scene, const std::filesystem::path& output, const PrecomputeOptions& options);

// Re-generates and re-compresses one BTF object of a package from its cached incoming SLF with
// another BTF; rewrites its .slfc and the manifest. Returns seconds taken.
double swap_package_object(const std::filesystem::path& package, const std::string& object, const std::filesystem::path& btf,
                           float uv_scale, const PrecomputeOptions& options);

}  // namespace slf
