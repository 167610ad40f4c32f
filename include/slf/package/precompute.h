// The whole-scene precomputation into a scene package (manifest.h) and the per-object swap.
#pragma once

#include "slf/bake/quality.h"
#include "slf/package_format/manifest.h"
#include "slf/scene/scene.h"

namespace slf {

struct PrecomputeOptions {
    Quality quality = Quality::Preview;  // the preset (scene_preset)
    float texel_density = 0;             // texels per metre; 0: the preset's
    std::uint64_t seed = 1;
    // Overrides of the preset (0: the preset's).
    int spp = 0;
    int clusters = 0;
    // Analytic-material objects: the outgoing bake's view directions share their samples
    // (BakeOptions::shared_directions); false: independent paths per direction, for comparisons.
    bool shared_directions = true;
    // Every object's outgoing SLF is denoised (slf/denoise/denoiser.h) before it is compressed.
    bool denoise = true;
};

struct PrecomputeObjectReport {
    std::string name;
    int atlas_size = 0;
    double seconds_bake = 0, seconds_generate = 0, seconds_denoise = 0, seconds_compress = 0;
    float relative_noise = 0, relative_noise_after = 0;  // the denoiser's estimates before and after
    std::size_t covered_texels = 0;                      // left to the compressor's fill (BakeStats)
    std::uint64_t slfc_bytes = 0;
    int albedo_side = 0;                 // a textured object's albedo detail atlas (0: none)
    std::uint64_t albedo_gpu_bytes = 0;  // its mip chain on the GPU (RGBA8)
    bool resumed = false;                // finished by an earlier, interrupted run
    std::string route;                   // "reference" (analytic material) or "btf" (incoming + generate)
};

struct PrecomputeReport {
    std::vector<PrecomputeObjectReport> objects;
    double seconds = 0;
    std::uint64_t package_bytes = 0;
};

// Bakes, generates and compresses every SLF object of `scene` into the package `output`
// (see the header comment). Objects with an analytic material get the reference outgoing bake
// (full global illumination, the other objects lit by the same path tracer); objects with a BTF
// get the incoming bake (self-hits zero: the fast path neglects only the object's own
// interreflection; the other objects appear with their analytic materials) and naive generation.
// Throws slf::Error before any work on bad input (atlas too large, unreadable BTF).
PrecomputeReport precompute_scene(const Scene& scene, const std::filesystem::path& output, const PrecomputeOptions& options);

// Re-generates and re-compresses one BTF object of a package from its cached incoming SLF with
// another BTF; rewrites its .slfc and the manifest. Returns seconds taken.
double swap_package_object(const std::filesystem::path& package, const std::string& object, const std::filesystem::path& btf,
                           float uv_scale, const PrecomputeOptions& options);

}  // namespace slf
