// A unidirectional path tracer over Embree 3 for the bake.
//
// Next-event estimation at every non-specular vertex, towards one emitter chosen in proportion to
// its power (or uniformly, PathTracerOptions::light_selection): quad lights by uniform area
// sampling, the environment by its importance-sampled equirectangular map, or cosine sampling
// around the vertex normal for a constant environment. Combined with BSDF sampling by multiple
// importance sampling with the power heuristic; Russian roulette after kRouletteDepth bounces.
// Surfaces are two-sided.
//
// E. Veach and L. Guibas 1995, "Optimally Combining Sampling Techniques for Monte Carlo
// Rendering", SIGGRAPH (MIS, power heuristic);
// J. Arvo 1995, "Stratified Sampling of Spherical Triangles", SIGGRAPH (and its area sampling of
// planar emitters, solid-angle pdf d^2 / (A cos));
// M. Pharr, W. Jakob, G. Humphreys 2016, "Physically Based Rendering", 3rd ed., 13.6 and 14.2
// (piecewise-constant 2D distributions for environment maps, Russian roulette);
// M. Pharr, W. Jakob, G. Humphreys 2023, "Physically Based Rendering", 4th ed., 12.6 (light
// sampling in proportion to power; an infinite light's power pi r^2 * 4 pi * mean radiance);
// B. Walter, S. Marschner, H. Li, K. Torrance 2007, "Microfacet Models for Refraction through
// Rough Surfaces", EGSR (GGX D and its sampling);
// E. Heitz 2014, "Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT
// (height-correlated Smith visibility);
// I. Wald, S. Woop, C. Benthin, G. Johnson, M. Ernst 2014, "Embree: A Kernel Framework for
// Efficient CPU Ray Tracing", SIGGRAPH.
//
// Embree errors are recorded in the device callback (which never throws) and raised as
// slf::Error after the call that produced them.
#pragma once

#include "slf/bake/random.h"
#include "slf/material/btf.h"
#include "slf/scene/atlas.h"
#include "slf/scene/scene.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace slf {

class DirectionCells;

struct RayCount {
    std::uint64_t rays = 0;         // intersection rays (rtcIntersect1) plus shadow rays (rtcOccluded1)
    std::uint64_t shadow_rays = 0;  // of which shadow rays
    std::uint64_t paths = 0;
};

// The kind of ray a throughput measurement casts.
enum class RayKind {
    Intersect,  // rtcIntersect1: the closest hit (path segments)
    Occluded,   // rtcOccluded1: any hit on a finite segment (shadow rays)
};

// How next-event estimation picks the emitter it samples.
enum class LightSelection {
    Power,    // probability proportional to emitted power (luminance): quad pi A L, environment
              // pi r^2 * 4 pi * mean L over the sphere (r: the scene's bounding radius)
    Uniform,  // every quad light and the environment equally likely
};

struct PathTracerOptions {
    LightSelection light_selection = LightSelection::Power;
    int max_depth = 64;  // bounces after the first hit; Russian roulette ends most paths
    // How the object reflects (outgoing, image, and indirect hits). Textured materials of the
    // object and the surfaces are read at every hit through the meshes' material uvs, bilinearly
    // filtered (slf/scene/texture.h).
    SurfaceMaterial object_material;
    // When set, the object reflects by this BTF instead (its emission and mirror fraction are
    // object_material's, which should then be zero): the apparent BRDF f*(wi, wo) of btf.h, which
    // already holds the foreshortening cos theta_i, so a vertex adds f* Li (not f Li cos). The
    // spatial texel is drawn at btf_uv_scale * the atlas uv of the hit by stochastic bilinear
    // filtering (Btf::texel_at_stochastic: the bilinearly reconstructed tile, as generate() and
    // the renderer's GL_LINEAR atlas reconstruct it), directions
    // in the vertex's local frame (docs/conventions.md, "Local frame"), interpolated as
    // Btf::interpolate does (the Resampler that generate() uses). Sampled uniformly over the
    // hemisphere (f* is bounded, f* / cos need not be). Not owned; must outlive the tracer.
    const Btf* object_btf = nullptr;
    float btf_uv_scale = 1;
    // The object's emission is an emitter too (light tracing of a whole scene, whose object is
    // one SLF object among the others); otherwise only the surfaces' emission is.
    bool object_emits = false;
    // The ray-tracing BVH built for few rays: Embree's medium build quality (binned SAH) instead
    // of high (SAH with spatial splits), several times faster to build, a little slower to trace.
    // The hits are the same (each triangle's intersection does not depend on the BVH). For bakes
    // that trace few paths per triangle of the scene (fast_build_pays), e.g. one small object of
    // a scene of a million triangles, where the build would cost more than the tracing.
    bool fast_build = false;
    // Pictures only (camera paths, bake_image): every surface's diffuse lobe is Burley's (Blender's
    // Principled BSDF v1) instead of Lambert's, for the report's comparison of the two models. The
    // texel estimators (outgoing_shared, incoming) keep Lambert's.
    bool burley_diffuse = false;
};

// Paths per scene triangle below which PathTracerOptions::fast_build pays. On the generated
// office (bench/bench_large.cpp, 1.24 M triangles, 2 shared cores) the high-quality build cost
// about 1 s per object: vases (0.1 paths per triangle) went from 1.7 to 0.7 s, chairs (0.6) from
// 2.0 to 1.7 s with the medium build, but at 16 the shelves (3 paths per triangle) went from 2.1
// to 4.7 s (the medium BVH's slower tracing, or the machine's load): 2 keeps them on the high one.
inline constexpr double kFastBuildPathsPerTriangle = 2;
// True when `paths` (texels x samples) are fewer than kFastBuildPathsPerTriangle per triangle of
// `triangles`.
inline bool fast_build_pays(double paths, double triangles) { return paths < kFastBuildPathsPerTriangle * triangles; }

// A photon's arrival at a surface (trace_photons): the geometry (0 the object, 1 + i surface i),
// the triangle and the hit's barycentrics (u, v) on it, and the flux it carries (RGB watts per
// photon before the division by the photon count).
using PhotonDeposit = std::function<void(unsigned geom, unsigned prim, float u, float v, const Vec3f& flux)>;

class PathTracer {
public:
    PathTracer(const Scene& scene, const PathTracerOptions& options = {});
    ~PathTracer();
    PathTracer(const PathTracer&) = delete;
    PathTracer& operator=(const PathTracer&) = delete;

    // Radiance arriving at the texel's surface point from world direction `dir` (pointing away
    // from the surface). Rays that hit the object itself return exactly zero, as do directions
    // below the geometric surface.
    Vec3f incident(const AtlasTexel& texel, const Vec3f& dir, Pcg32& rng, RayCount& count) const;
    // Radiance leaving the texel's surface point towards world direction `wo`, with full global
    // illumination including the object's interreflection (the reference outgoing SLF). A
    // textured object_material is read at the texel's material uv; `texel_diffuse`, when given,
    // is the texel's diffuse colour instead (its footprint's mean albedo, bake.h).
    Vec3f outgoing(const AtlasTexel& texel, const Vec3f& wo, Pcg32& rng, RayCount& count, const Vec3f* texel_diffuse = nullptr) const;
    // The same with the object's BTF spatial texel given (options.object_btf set): the bake reads
    // it at the atlas texel's centre, as generate() does.
    Vec3f outgoing(const AtlasTexel& texel, std::size_t btf_texel, const Vec3f& wo, Pcg32& rng, RayCount& count) const;
    // Radiance leaving the texel towards every direction of `wo_local` (local, above the surface)
    // at once, into out[3 d .. 3 d + 2]; an analytic material only (no object_btf). The non-mirror
    // part is estimated from `shared_samples` samples that every direction uses: each one light
    // sample and one direction drawn from the mixture of the cosine lobe and all the directions'
    // GGX lobes, MIS-weighted against each other (power heuristic) and evaluated for every view;
    // the diffuse integral so gets all the samples instead of one direction's. The mirror part
    // takes `mirror_samples` paths per direction along its reflection: of views drawn in the
    // direction's cell of `mirror_cells` (its cell average, direction_cells.h), or of the direction
    // itself when null. Unbiased, as outgoing() (for the cell average, of that average).
    // `texel_diffuse` as for outgoing(). `lambert_out`, when given, receives the estimate's
    // Lambertian term, (1 - mirror) diffuse / pi times the estimate of the integral of Li cos: the
    // part of every direction's radiance that is the same for all (the renderers' albedo detail
    // scales only this part; docs/conventions.md, "Albedo detail"). `indirect_irradiance`, when
    // given, is the texel's irradiance from light scattered at least once (light tracing,
    // slf/bake/photons.h): the integral of Li cos in the diffuse term is then the samples'
    // direct light (emitters met along their rays, next-event estimation) plus it, and the light
    // scattered at their hits reaches only the GGX term, traced with a probability from that
    // lobe's share of the reflectance (divided by it; not at all without a GGX lobe).
    void outgoing_shared(const AtlasTexel& texel, const std::vector<Vec3f>& wo_local, const DirectionCells* mirror_cells,
                         int shared_samples, int mirror_samples, Pcg32& rng, RayCount& count, float* out,
                         const Vec3f* texel_diffuse = nullptr, Vec3f* lambert_out = nullptr,
                         const Vec3f* indirect_irradiance = nullptr) const;
    // Light tracing: `photons` paths from the emitters (chosen in proportion to power, as next-
    // event estimation chooses them; points uniform on each, directions cosine-distributed, two-
    // sided emitting triangles on either side with probability 1/2), scattered by BSDF sampling
    // with Russian roulette. After each path's first bounce, every hit on the front of a face
    // (the side its winding's normal faces) of the object or a surface is passed to `deposit`.
    // The deposits' flux over `photons`, summed over a region of area A of a surface, estimates
    // A times the irradiance there of the light that has been scattered at least once.
    void trace_photons(std::uint64_t photons, Pcg32& rng, RayCount& count, const PhotonDeposit& deposit) const;
    // Radiance along a camera ray.
    Vec3f camera(const Vec3f& origin, const Vec3f& dir, Pcg32& rng, RayCount& count) const;
    // True when the first surface along the ray is the object (the pixel mask of a picture).
    bool first_hit_is_object(const Vec3f& origin, const Vec3f& dir) const;
    // The fraction of `rays` cosine-distributed rays from the texel's surface point that hit
    // other geometry (not a light) closer than `near` or on the back of a face: ~1 for a point
    // inside a closed object resting on the surface or pressed against it, far less under a
    // table or a sofa, whose sides let rays out.
    float covered_fraction(const AtlasTexel& texel, int rays, float near, Pcg32& rng) const;
    // Irradiance at a point with normal n, from everything but the object (one estimate).
    Vec3f irradiance(const Vec3f& point, const Vec3f& normal, Pcg32& rng, RayCount& count) const;

    // Raw Embree throughput in this scene, for the rays/s comparison: casts `count` incoherent rays
    // over all worker threads, with the same context flags as the path tracer. Intersect: random
    // origins in the scene bounds, random directions, unbounded. Occluded: segments between two
    // random points in the bounds (like shadow rays to a light sample). Returns wall seconds.
    double cast_random_rays(std::uint64_t count, std::uint64_t seed, RayKind kind = RayKind::Intersect) const;

    static constexpr int kRouletteDepth = 3;
    static constexpr float kRouletteMaxSurvival = 0.95f;
    static constexpr float kRayOffset = 1e-4f;  // relative to the scene's extent
    // Environment-map values in [-kEnvNegativeRounding * max, 0) are rounding (HALF, DWA), clamped
    // to 0 with a warning; more negative ones are refused.
    static constexpr float kEnvNegativeRounding = 1e-3f;

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

}  // namespace slf
