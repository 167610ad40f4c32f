// A synthetic high-frequency incoming SLF for tests and benchmarks when no baked one is at hand:
// per texel a dim sky gradient, two small bright sources (Gaussian lobes of kLobeWidth radians,
// like lamps and their mirror images), a rectangular bright window and a self-occluded wedge
// near the horizon (radiance 0, as the bake writes for rays that hit the object). Sources,
// window and wedge move smoothly with the texel position, so neighbouring texels differ.
// Values are cell-centre samples (no cell averaging). Deterministic.
#pragma once

#include "slf/slf/surface_light_field.h"

namespace slf {

inline constexpr float kLobeWidth = 0.12f;

SurfaceLightField make_synthetic_incoming(int width, int height, const DirectionSet& directions);

// Uniform incident radiance `radiance` from every direction, every texel valid.
SurfaceLightField make_uniform_incoming(int width, int height, const DirectionSet& directions, const Vec3f& radiance);

}  // namespace slf
