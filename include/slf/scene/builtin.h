// Built-in scenes and procedural objects.
//
//  * cushion-box: the paper's test scene -- a box room with coloured and partially mirroring walls
//    (left red, right green, back and front walls half mirror), a quad area light under the
//    ceiling and a seat cushion in the centre: a rounded, bulging pillow with a clean two-chart
//    atlas (top and bottom halves, meeting at the equator seam), gutters and smooth tangents.
//  * cushion-room: the same room as a whole scene (the paper's Figure 3): every wall, the floor,
//    the ceiling and the five visible pedestal faces carry an SLF beside the cushion (12 objects).
//  * sphere-box: the cushion-box room with a Lambertian sphere (radius 0.25 m, albedo 0.6) on
//    the pedestal instead of the cushion: the convex object of the fidelity targets.
//  * sphere-furnace: a unit-radius cube-sphere (six charts) inside a uniform white environment
//    (radiance 1), for white-furnace validation.
#pragma once

#include "slf/scene/scene.h"

#include <string>
#include <vector>

namespace slf {

struct CushionShape {
    float half_x = 0.45f, half_y = 0.25f;  // footprint half extents (m)
    float half_thickness = 0.07f;          // at the rim
    float bulge = 0.035f;                  // extra height at the centre
    float superellipse = 4;                // footprint exponent (2: ellipse, large: rectangle)
    int rings = 40, segments = 160;        // mesh resolution per chart
};

// The cushion centred at the origin, z up. Top chart: atlas v in [0, 0.5], bottom chart: v in
// [0.5, 1], each inset by kAtlasGutter. Normals and tangents are analytic (central differences).
Mesh make_cushion_mesh(const CushionShape& shape = {});

// A cube-sphere of radius 1 at the origin: six equal-angle faces, a 3 x 2 atlas with gutters.
Mesh make_sphere_mesh(int resolution = 24);

// Atlas gutter of the procedural objects, in atlas units on each side of a chart.
inline constexpr float kAtlasGutter = 0.02f;

Scene make_cushion_box();
Scene make_sphere_furnace(float albedo = 0.5f, float environment = 1.0f);
Scene make_cushion_room();
Scene make_sphere_box();

std::vector<std::string> builtin_scene_names();
// Throws slf::Error listing the names when `name` is not one.
Scene builtin_scene(const std::string& name);

}  // namespace slf
