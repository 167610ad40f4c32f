// The whole-frame trust report (`slf fidelity ROOM.slfscene --camera NAME -o DIR`): a scene
// package's frame from one of its cameras, as `slf render ROOM.slfscene --camera NAME` draws it
// (render/package_scene.h, the GL renderer headless through EGL), against the project's path
// tracer (bake/bake.h: bake_image) rendering the package's source scene from the same camera at
// two seeds, compared per pixel on luminance with the reference's noise removed
// (frame_metrics.h), broken down per object by the path tracer's first hit at each pixel centre.
//
// The reference scene: the manifest's `source` (a built-in name, or a scene file as given to
// slf precompute, absolute or relative to the package's folder), its objects checked against the
// manifest's (names, in order); objects whose atlas slf precompute generated take the package's
// mesh. Every object carries its material: the path tracer holds one BTF at a time, so the first
// BTF object wears its BTF and the others their analytic stand-ins (said in the report).
//
// Files, written only once everything is computed (bad input leaves no folder): report.json,
// report.md, reference.exr/.png (the two-seed mean), test.exr/.png (the real-time frame), heat.png
// (noise-removed |ratio - 1| per pixel, white = kFrameHeatScale), side_by_side.png (reference,
// real-time, heat map), objects.png (the object-id buffer in false colour).
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

namespace slf {

inline constexpr double kFrameHeatScale = 0.5;  // heat map: white = 50 % relative error

struct FrameFidelityOptions {
    std::string package;        // the .slfscene folder
    std::string camera;         // the package camera (NAME or scene:NAME; required)
    std::string output;         // the report folder
    int spp_image = 512;        // samples per pixel of each reference picture
    int width = 0, height = 0;  // 0: the camera's
    int msaa = 4;               // the real-time frame's MSAA (slf render's default)
    // The rendering stage's anti-aliasing figure: the frame also drawn at supersample x the size
    // in each axis and box-filtered down (1: not measured).
    int supersample = 4;
    int threads = 0;
    std::uint64_t seed = 1;  // the reference seeds: seed, seed + 1
    // Non-empty: a folder where the two reference pictures are kept (REFERENCE_KEY.seedN.exr, the
    // key a hash of the source scene, the camera, the size, spp_image and the seed) and read back
    // by later runs with the same key instead of path tracing them again.
    std::string reference_cache;
};

// Checks the input (package, camera, source scene) before any work, then renders, compares and
// writes the report; returns report.json's contents. slf::Error on bad input or no GL 4.5.
nlohmann::json run_frame_fidelity(const FrameFidelityOptions& options);

}  // namespace slf
