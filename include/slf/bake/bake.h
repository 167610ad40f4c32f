// The bake: incoming SLF, reference outgoing SLF and camera images, with checkpoints.
//
// Work is split into square tiles of texels (or pixels), run in parallel (TBB); each finished
// tile is appended to a checkpoint file, so a killed bake restarted with the same settings
// resumes where it stopped. Every texel draws from its own random streams (random.h): results
// do not depend on the thread count or on resumes. The final file is written atomically and the
// checkpoint removed.
//
// Under mpirun (slf/dist/dist.h, several ranks) the bakes are collective: every rank calls them
// with the same arguments, tiles are handed out dynamically and sent to the root, which keeps
// the checkpoint and returns the result, bit-identical to one process; the other ranks return
// an empty SLF / image (their stats hold the whole job's ray counts).
#pragma once

#include "slf/bake/path_tracer.h"
#include "slf/directions/direction_set.h"
#include "slf/material/btf.h"
#include "slf/scene/albedo_atlas.h"
#include "slf/scene/scene.h"
#include "slf/slf/exr_io.h"
#include "slf/slf/surface_light_field.h"

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>

namespace slf {

struct BakeOptions {
    int width = 512, height = 512;  // atlas texels (or image pixels)
    DirectionSet directions = DirectionSet::hemicube();
    int spp = 16;  // samples per texel and direction (per pixel)
    // Outgoing bakes of analytic materials: the directions share their samples
    // (PathTracer::outgoing_shared: spp x directions samples for the non-mirror part, the mirror
    // part per direction) instead of spp independent paths per direction. The same rays.
    bool shared_directions = true;
    // Outgoing bakes with shared directions: the material's perfect-mirror part left out of the
    // SLF (no mirror samples; the non-mirror part as before), for a planar mirror whose
    // reflection the renderers draw (slf/render/planar_mirror.h).
    bool leave_out_mirror = false;
    // A textured object's texel albedo (texel_albedo) from an albedo detail atlas of at most this
    // side (albedo_atlas_side; the package's A_hi has the same).
    int albedo_max_side = kMaxAlbedoAtlasSide;
    // SLF bakes: texels covered by other geometry (at least kCoveredFraction of kCoverageRays rays
    // blocked: a hit within half a texel spacing or on the back of a face -- inside an object
    // resting on the surface or pressed against it) take the mean of their visible atlas
    // neighbours (ring by ring inwards), so that bilinear filtering at the edge of what is visible
    // does not bleed their darkness into it. An SLF covered everywhere keeps its values.
    bool hide_covered = true;
    // Adaptive sampling (outgoing bakes with shared directions only; 0: every texel takes `spp`).
    // Texels draw batches of adaptive_batch_spp(spp) samples per direction: first the minimum
    // (kMinAdaptiveBatches batches and at least `spp`), then as many more as make the estimated
    // relative standard error of the radiance (the batches' variance, averaged over the
    // directions, over the batch count, relative to the mean luminance) at most target_error,
    // judged from the texel's atlas neighbours so that the estimate stays unbiased (bake.cpp,
    // bake_adaptive), up to max_spp (0: kDefaultMaxSppFactor x spp), and none once the deadline
    // has passed (the result then depends on timing: BakeStats::deadline_reached says so).
    float target_error = 0;
    int max_spp = 0;
    std::optional<std::chrono::steady_clock::time_point> deadline;
    // Outgoing bakes with shared directions of an analytic material: when set (W x H texels,
    // row-major), the irradiance from light scattered at least once (light tracing,
    // slf/bake/photons.h), which the diffuse term takes instead of its samples' scattered light
    // (PathTracer::outgoing_shared). Not owned.
    const std::vector<Vec3f>* indirect_irradiance = nullptr;
    // bake_image only: Burley's diffuse instead of Lambert's (PathTracerOptions::burley_diffuse).
    bool burley_diffuse = false;
    std::uint64_t seed = 1;
    int max_depth = 64;
    int tile = 16;                     // tile side in texels
    std::filesystem::path checkpoint;  // empty: none
};

inline constexpr int kCoverageRays = 32;
inline constexpr int kMinAdaptiveBatches = 4;
inline constexpr int kDefaultMaxSppFactor = 8;
// The samples per direction of one adaptive batch: a quarter of spp, at least 1.
inline int adaptive_batch_spp(int spp) { return spp >= 4 ? spp / 4 : 1; }
inline constexpr float kCoveredFraction = 0.9f;

struct BakeStats {
    std::uint64_t rays = 0, paths = 0;
    std::size_t covered_texels = 0;  // filled from their neighbours (BakeOptions::hide_covered)
    std::uint64_t shadow_rays = 0;   // of `rays`, the rtcOccluded1 ones (the rest are rtcIntersect1)
    std::size_t tiles = 0, tiles_resumed = 0;
    double seconds = 0;
    // Adaptive bakes (BakeOptions::target_error > 0), over the valid texels: per texel (W x H,
    // row-major, 0 elsewhere) the variance of the estimate of its view-mean luminance (the
    // denoiser's guide, DenoiseGuides::variance), its estimated relative standard error and its
    // samples per direction; the
    // mean samples per direction taken, the root mean square of the relative errors, the texels
    // that stopped at max_spp, and whether the deadline cut any texel short.
    std::vector<float> variance, relative_error, spp;
    // A textured object's shared-sample bake (an analytic material with a diffuse texture, shared
    // directions): per texel (W x H, row-major; zero outside the charts) and channel, the share of
    // its view-mean radiance (the plain mean over the directions) that is the Lambertian term,
    // (1 - mirror) albedo / pi times the estimated integral of Li cos, from the same samples; in
    // [0, 1] (1 where the mean is 0). The renderers scale only this share by the albedo detail
    // ratio (docs/conventions.md, "Albedo detail"). Empty otherwise, and on ranks but the root.
    std::vector<Vec3f> diffuse_share;
    double mean_spp = 0;
    double rms_relative_error = 0;
    std::size_t texels_at_max = 0;
    bool deadline_reached = false;
    double rays_per_second() const { return seconds > 0 ? static_cast<double>(rays) / seconds : 0; }
};

// The incoming SLF: for every valid texel and direction, incident radiance averaged over the
// direction's solid-angle cell (direction_cells.h); zero where the ray hits the object.
SurfaceLightField bake_incoming(const Scene& scene, const BakeOptions& options, BakeStats* stats = nullptr);

// The albedo of every texel of a width x height SLF atlas of `mesh` for a material with a diffuse
// texture: the albedo detail atlas (slf/scene/albedo_atlas.h) box-filtered to the texels; empty
// for an untextured material, a mesh without material uvs or a non-square atlas.
std::vector<Vec3f> texel_albedo(const Mesh& mesh, const SurfaceMaterial& material, int width, int height,
                                int albedo_max_side = kMaxAlbedoAtlasSide);

// The reference outgoing SLF of the object wearing `material`, full global illumination
// (object interreflection included), radiance point-sampled at each view direction: from samples
// the directions share (options.shared_directions), or spp paths per direction. With a diffuse
// texture, a texel's own diffuse colour is texel_albedo()'s (its footprint's mean); every deeper
// hit reads the textures at its material uv.
SurfaceLightField bake_outgoing(const Scene& scene, const SurfaceMaterial& material, const BakeOptions& options,
                                BakeStats* stats = nullptr);

// The reference outgoing SLF of the object wearing a BTF (btf.h: the apparent BRDF, cosine
// included), full global illumination. Atlas texel (x, y) reads the BTF spatial texel at tile
// coordinates uv_scale * ((x + 0.5) / W, (y + 0.5) / H), as generate() does; object hits deeper in
// a path read it at uv_scale * their atlas uv. The ground truth that generation is judged against.
SurfaceLightField bake_outgoing(const Scene& scene, const Btf& btf, float uv_scale, const BakeOptions& options,
                                BakeStats* stats = nullptr);

// A path-traced picture from a camera of the scene (the object wears `material`); RGBA, alpha 1.
// `object_mask`, when given, receives per pixel 1 where the pixel centre's primary ray hits the
// object first, else 0.
RgbaImage bake_image(const Scene& scene, const SceneCamera& camera, const SurfaceMaterial& material, const BakeOptions& options,
                     BakeStats* stats = nullptr, std::vector<std::uint8_t>* object_mask = nullptr);
// The same with the object wearing a BTF, read at uv_scale * the atlas uv of each hit (as
// bake_outgoing with a BTF does): the path-traced reference picture of a material.
RgbaImage bake_image(const Scene& scene, const SceneCamera& camera, const Btf& btf, float uv_scale, const BakeOptions& options,
                     BakeStats* stats = nullptr, std::vector<std::uint8_t>* object_mask = nullptr);

// Removes a finished bake's checkpoint (call after its output is written), and an adaptive
// bake's second-pass checkpoint beside it (CHECKPOINT.adaptive).
void remove_checkpoint(const std::filesystem::path& checkpoint);

// Analytic BRDFs by name, for `slf bake outgoing --material`:
//   lambert:A | lambert:R,G,B          Lambertian albedo
//   plastic:A|R,G,B:ROUGHNESS          Lambert + GGX (F0 0.04, alpha ROUGHNESS)
//   mirror:F:A|R,G,B                   fraction F perfect mirror, the rest Lambertian
//   scene                              the object's material in the scene file
// Throws slf::Error(where, ...) on a bad spelling.
SurfaceMaterial parse_material_spec(const std::string& spec, const SurfaceMaterial& scene_material, const std::string& where);

}  // namespace slf
