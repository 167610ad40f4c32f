// A generated large interior (issue 29, "a generated large scene to measure on"): an open-plan
// office as a designer's tool would hand it over -- a glTF 2.0 file, +Y up, metres, one node per
// piece of furniture (instanced meshes), metallic-roughness materials, emissive ceiling panels and
// desk-lamp bulbs (KHR_materials_emissive_strength; pure emitters: black base colour), two
// perspective cameras, and meshes WITHOUT texture coordinates (slf scene import generates the
// lightmap atlases).
//
// What it holds, for N objects (glTF nodes with a mesh; InteriorOptions::objects):
//   - the room shell: floor, ceiling and four walls (6 objects);
//   - desk groups on a grid: a table, four chairs around it, a desk lamp and its bulb (7 each);
//   - shelves along the walls, acoustic panels above them, ceiling light panels (emitters);
//   - vases (lathe surfaces) on the shelves' boards and the tables, filling the count up to N.
// Curved parts are tessellated finely (rounded boxes, cylinders, lathes) as CAD exports are:
// about 1.24 M triangles at N = 200 and detail 1. No part is a perfect mirror (perceptual
// roughness >= 0.35 everywhere): the scene measures the SLF path, not the reflection passes.
//
// Deterministic: the same options give the same bytes (SplitMix64 from the seed; no clock, no
// thread count).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

namespace slf {

inline constexpr int kMinInteriorObjects = 16;    // the shell, one desk group, a shelf, a panel and a light
inline constexpr int kMaxInteriorObjects = 1000;  // 88 desk groups; the walls hold the shelves and panels up to here
inline constexpr float kMinInteriorDetail = 0.25f, kMaxInteriorDetail = 8.0f;

struct InteriorOptions {
    int objects = 200;       // objects to write, in [kMinInteriorObjects, kMaxInteriorObjects]
    std::uint64_t seed = 1;  // layout jitter, colours, vase profiles
    // Tessellation: every curved part's segment counts scale with it (triangles roughly with its
    // square), in [kMinInteriorDetail, kMaxInteriorDetail].
    float detail = 1.0f;
};

struct InteriorReport {
    int objects = 0;   // nodes with a mesh (each one object of the imported scene)
    int emitters = 0;  // of which pure emitters (ceiling panels, bulbs: no SLF)
    int meshes = 0;    // distinct glTF meshes (instanced by the nodes)
    int cameras = 0;
    std::size_t triangles = 0, vertices = 0;  // over every node (instances counted each time)
    std::map<std::string, int> kinds;         // objects by kind: "chair", "table", ...
    float width = 0, depth = 0, height = 0;   // the room, metres
    std::uint64_t bytes = 0;                  // files written
};

// Writes the interior to `output` (.gltf with a .bin beside it, or .glb), atomically. Throws
// slf::Error on options out of range or an output that is not .gltf / .glb or cannot be written.
InteriorReport generate_interior(const std::filesystem::path& output, const InteriorOptions& options);

}  // namespace slf
