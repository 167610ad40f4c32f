// Light tracing into the atlases: the indirect irradiance of every SLF object of a scene at once.
//
// The outgoing bake's shared samples (PathTracer::outgoing_shared) estimate a texel's diffuse
// term from the light arriving along their rays. Light scattered on its way there is found only
// when a ray happens to hit what scatters it: a small, bright secondary source -- the 1 cm gap
// between an emissive ceiling panel and the ceiling, or a mirror's caustic -- is hit by few
// samples, each carrying a large value: fireflies. Photons carry light forwards instead: every
// photon leaves an emitter with a bounded flux and deposits it wherever it arrives after at least
// one bounce, so that such light reaches the texels it lights in proportion to its power, without
// fireflies. The split is exact: the shared samples keep the direct light (emitters seen along
// their rays and by next-event estimation), the photons bring everything scattered at least once
// (paths of two segments or more), for the Lambertian term only; the GGX term keeps its
// per-view estimate from the samples.
//
// Estimator: for a valid texel t of object k, with A_t the world area of the part of the texel's
// square (in the atlas) that the object's triangles cover,
//   E_t = sum of the flux of the photons arriving in that part, from the front of the face,
//         divided by N A_t
// (N photons in all), the mean over the texel's square of the irradiance from scattered light.
// H. W. Jensen 1996, "Global Illumination using Photon Maps", EGWR (photons as a density
// estimate of irradiance); J. Arvo 1986, "Backward Ray Tracing" (light deposited in texture maps
// of the surfaces, the "illumination maps").
#pragma once

#include "slf/bake/path_tracer.h"
#include "slf/scene/scene.h"

#include <cstdint>
#include <vector>

namespace slf {

struct PhotonOptions {
    std::uint64_t photons = 0;  // photon paths in all
    std::uint64_t seed = 1;
    int max_depth = 64;  // bounces, as the path tracer's
};

struct PhotonIrradiance {
    // Per SLF object (Scene::objects order), W x H texels row-major: E_t above (RGB, W m^-2 for
    // emitters in W sr^-1 m^-2), zero outside the valid texels.
    std::vector<std::vector<Vec3f>> objects;
    std::uint64_t photons = 0, deposits = 0;
    RayCount rays;
    double seconds = 0;
};

// Chunks of this many photons draw from their own random streams (stream_key(seed, chunk)): the
// result does not depend on the thread count.
inline constexpr std::uint64_t kPhotonChunk = 4096;

// World area of the part of each texel's square covered by the mesh's triangles (W x H,
// row-major): the triangles clipped to the squares in the atlas, times each one's ratio of world
// to atlas area.
std::vector<float> texel_areas(const Mesh& mesh, int width, int height);

// Light tracing for every object of `scene` (Scene::objects; scene.object alone when there are
// none), atlas sides[k] x sides[k] texels each. The photons see every SLF object with its
// analytic material (a BTF object's `material`), and every emissive surface and SLF object
// emits. Deterministic for a seed.
PhotonIrradiance trace_photon_irradiance(const Scene& scene, const std::vector<int>& sides, const PhotonOptions& options);

}  // namespace slf
