// The trust report: how far is the real-time image of the compressed SLF from a converged
// path-traced picture of the same camera, and which stage of the pipeline the difference comes
// from -- each stage measured by successive substitution (budget.h): the images S1..S7 each add
// one approximation to the previous one, and every stage's share is the growth of the relative
// RMSE (over the object's pixels, the reference's noise variance removed) against the reference
// when it is substituted in, so the shares add up exactly to the final image's error:
//   reference  path-traced picture with the BTF on the object (mean of seeds S, S + 1; their
//              difference is its noise)
//   S1  per atlas texel the radiance towards the camera (a bake of the one direction each texel
//       is seen from, eye_bake.h), bilinear on level 0: the atlas discretisation
//   S2  the reference outgoing SLF (path-traced, full GI incl. self-interreflection) on the
//       8 x 8 parabolic map, level 0: + direction discretisation
//   S3  the same SLF through the real-time filter and mip levels: + spatial filtering and mips
//       (S1-S3 are side bakes of two seeds each: their noise is estimated and removed too)
//   S4  naive generation from the baked incoming SLF: + neglected self-interreflection (and
//       the incoming bake's noise: the real-time pipeline's own bake, one seed)
//   S5  generation in the chosen basis (default sh:6): + basis truncation
//   S6  the local PCA .slfc of S5's SLF (C x K): + compression
//   S7  the real-time renderer's image of that .slfc (GPU; MSAA 4): + the real-time renderer
//       against its CPU reference -- the real-time image
// S1..S6 are drawn by the CPU reference renderer (render/reference_renderer.h: the shaders'
// arithmetic, texel shading, bilinear) from SLFs held losslessly (compress/lossless.h).
// The perceptual metric: Delta E of the tone-mapped pictures (colour_difference.h).
//
// Files written into the output folder (atomically where the writer is): report.md,
// report.json, reference.exr/.png, S1_texels ... S7_realtime (.exr HALF, .png), difference.exr
// (real-time minus reference, alpha = the object's pixels), heat_realtime.png, object.obj and
// realtime.slfc (the real-time image's inputs).
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

namespace slf {

// Every option of `slf fidelity` (docs: the command's --help).
struct FidelityOptions {
    std::string scene;                    // scene file (.json) or built-in name
    std::string btf;                      // the object's material (.btf.exr)
    std::string camera;                   // the scene camera (empty: the first)
    std::string object;                   // whole scenes: the object (empty: the first)
    std::string output;                   // the report folder (created)
    std::string basis = "sh:6";           // generation basis of the real-time SLF
    std::string incoming = "hemicube:8";  // direction set of the incoming SLF
    float uv_scale = 1;                   // BTF tile repetitions across the atlas
    int atlas = 64;                       // atlas side of the SLFs in texels
    int spp_image = 512;                  // samples per pixel of the path-traced reference
    int spp_bake = 32;                    // samples per texel and direction of the SLF bakes
    int width = 0, height = 0;            // image size (0: the camera's)
    int clusters = 128, components = 4;   // local PCA of the real-time .slfc
    int threads = 0;                      // worker threads (0: all cores)
    std::uint64_t seed = 1;               // random seed (the noise estimates use seed + 1)
};

// Runs every stage and writes the report's files; returns report.json's contents. Progress
// goes to the progress sink; bad input (files, scene, camera, BTF, no GL 4.5 context) is an
// slf::Error.
nlohmann::json run_fidelity(const FidelityOptions& options);

}  // namespace slf
