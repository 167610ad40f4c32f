// Light tracing into the atlases (slf/bake/photons.h): texel areas, the flux of every kind of
// emitter, the closed emissive room, determinism, and agreement with the path tracer's own
// indirect light.
#include "slf/bake/bake.h"
#include "slf/bake/photons.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/scene/atlas.h"
#include "slf/scene/builtin.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace slf;

namespace {

SurfaceMaterial lambert(float a) {
    SurfaceMaterial m;
    m.diffuse = Vec3f::Constant(a);
    return m;
}

// A closed box of inward faces, each an SLF object of albedo `albedo` (atlas [0, 1]^2).
Scene closed_box(float albedo, float half = 1.0f) {
    Scene scene;
    scene.name = "closed box";
    for (auto& f : make_box_faces(Vec3f::Constant(-half), Vec3f::Constant(half), true)) {
        SlfObject o;
        o.surface.name = f.name;
        o.surface.mesh = f.mesh;
        o.surface.material = lambert(albedo);
        o.atlas_size = 16;
        scene.objects.push_back(o);
    }
    scene.object = scene.objects[0].surface;
    return scene;
}

// Sum over every object's valid texels of E_t A_t: the flux that arrived after a bounce.
double deposited_flux(const Scene& scene, const PhotonIrradiance& p, int side) {
    double total = 0;
    for (std::size_t k = 0; k < scene.objects.size(); ++k) {
        const std::vector<float> area = texel_areas(scene.objects[k].surface.mesh, side, side);
        for (std::size_t t = 0; t < area.size(); ++t) total += double(p.objects[k][t].x()) * area[t];
    }
    return total;
}

}  // namespace

TEST(Photons, TexelAreasAreTheCoveredWorldArea) {
    // A 2 x 3 quad over uv [0.1, 0.7] x [0.2, 0.5] of a 10 x 10 atlas: the areas sum to its world
    // area, a texel wholly inside holds world area / uv area / 100, a half-covered one half that.
    Mesh m = make_quad_mesh(Vec3f::Zero(), Vec3f(2, 0, 0), Vec3f(0, 3, 0));
    for (auto& uv : m.uvs) uv = Vec2f(0.1f + 0.6f * uv.x(), 0.2f + 0.3f * uv.y());
    const std::vector<float> a = texel_areas(m, 10, 10);
    double sum = 0;
    for (float v : a) sum += v;
    EXPECT_NEAR(sum, 6.0, 1e-4);
    const double full = 6.0 / (0.6 * 0.3) / 100;
    EXPECT_NEAR(a[3 * 10 + 3], full, 1e-5 * full);  // texel (3, 3): inside
    EXPECT_NEAR(a[2 * 10 + 0], 0.0, 1e-9);          // texel (0, 2): left of u = 0.1
    EXPECT_NEAR(a[2 * 10 + 1], full, 1e-5 * full);  // texel (1, 2): u in [0.1, 0.2], v in [0.2, 0.3]
    EXPECT_NEAR(a[3 * 10 + 7], 0.0, 1e-6 * full);   // texel (7, 3): right of u = 0.7 (but for rounding)
    // A texel half covered: the quad over u in [0.1, 0.65] instead.
    Mesh h = m;
    for (auto& uv : h.uvs) uv.x() = 0.1f + (uv.x() - 0.1f) * (0.55f / 0.6f);
    const double hfull = 6.0 / (0.55 * 0.3) / 100;
    EXPECT_NEAR(texel_areas(h, 10, 10)[3 * 10 + 6], 0.5 * hfull, 1e-4 * hfull);
    // A triangle cutting texels diagonally: the areas still sum to its world area.
    Mesh t;
    t.positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
    t.uvs = {Vec2f(0.05f, 0.05f), Vec2f(0.93f, 0.11f), Vec2f(0.2f, 0.87f)};
    t.triangles = {{0, 1, 2}};
    double tsum = 0;
    for (float v : texel_areas(t, 7, 7)) tsum += v;
    EXPECT_NEAR(tsum, 0.5, 1e-5);
}

// In a closed box of albedo a, light of flux F is reflected at every bounce: the flux arriving
// after the first bounce is F (a + a^2 + ...) = F a / (1 - a). For a point light F = 4 pi I, a
// spot light its profile's integral, a one-sided quad light pi A L, a two-sided emitting triangle
// mesh 2 pi A L. The quad light's and
// the emitting surface's own faces absorb what hits them (under 0.1 % of the box's area here).
// Tolerance: 2 %, over 5 standard errors of the estimate from 200 k photons (each path's flux
// has a relative spread of about 1.2 at a = 0.6).
TEST(Photons, EveryEmitterKindCarriesItsFlux) {
    const float a = 0.6f;
    const double bounce = a / (1 - a);
    PhotonOptions po;
    po.photons = 200000;
    {
        Scene scene = closed_box(a);
        PointLight L;
        L.position = Vec3f(0.2f, -0.1f, 0.3f);
        L.intensity = Vec3f::Constant(2.0f);
        scene.point_lights.push_back(L);
        const PhotonIrradiance p = trace_photon_irradiance(scene, std::vector<int>(6, 16), po);
        EXPECT_NEAR(deposited_flux(scene, p, 16), 4 * kPi * 2.0 * bounce, 0.02 * 4 * kPi * 2.0 * bounce);
        EXPECT_GT(p.deposits, po.photons);
    }
    {
        // A spot: KHR_lights_punctual's profile, I inside the inner cone and I t^2 between the
        // cones (t linear in cos): flux 2 pi I ((1 - cos_inner) + (cos_inner - cos_outer) / 3).
        Scene scene = closed_box(a);
        PointLight L;
        L.position = Vec3f(0.1f, 0.0f, 0.5f);
        L.direction = Vec3f(0.2f, 0.1f, -1.0f).normalized();
        L.intensity = Vec3f::Constant(3.0f);
        L.cos_inner = std::cos(0.35f), L.cos_outer = std::cos(0.6f);
        scene.point_lights.push_back(L);
        const double flux = 2 * kPi * 3.0 * ((1 - L.cos_inner) + (L.cos_inner - L.cos_outer) / 3);
        const PhotonIrradiance p = trace_photon_irradiance(scene, std::vector<int>(6, 16), po);
        EXPECT_NEAR(deposited_flux(scene, p, 16), flux * bounce, 0.02 * flux * bounce);
    }
    {
        Scene scene = closed_box(a);
        QuadLight L;
        L.corner = Vec3f(-0.05f, -0.05f, 0.9f);
        L.edge_u = Vec3f(0, 0.1f, 0);
        L.edge_v = Vec3f(0.1f, 0, 0);  // facing -z, into the box
        L.radiance = Vec3f::Constant(5.0f);
        scene.lights.push_back(L);
        const double flux = kPi * 0.01 * 5.0;
        const PhotonIrradiance p = trace_photon_irradiance(scene, std::vector<int>(6, 16), po);
        EXPECT_NEAR(deposited_flux(scene, p, 16), flux * bounce, 0.02 * flux * bounce);
    }
    {
        Scene scene = closed_box(a);
        Surface panel;
        panel.name = "panel";
        panel.mesh = make_quad_mesh(Vec3f(-0.05f, -0.05f, 0.0f), Vec3f(0.1f, 0, 0), Vec3f(0, 0.1f, 0));
        panel.material = lambert(0.0f);
        panel.material.emission = Vec3f::Constant(5.0f);
        scene.surfaces.push_back(panel);
        const double flux = 2 * kPi * 0.01 * 5.0;
        const PhotonIrradiance p = trace_photon_irradiance(scene, std::vector<int>(6, 16), po);
        EXPECT_NEAR(deposited_flux(scene, p, 16), flux * bounce, 0.02 * flux * bounce);
    }
}

// The sphere furnace closed by emissive walls (test_bake.cpp's ClosedEmissiveRoom...): every
// surface of albedo 0.5 emits 1, so the radiance everywhere is 2 and the sphere's irradiance
// from scattered light is pi (the reflected half of 2 pi). With that irradiance the bake's
// diffuse term takes only direct light from its samples, and the SLF is 0.5 / pi * 2 pi = 1.
TEST(Photons, ClosedEmissiveRoomGetsItsScatteredLight) {
    Scene scene = make_sphere_furnace(0.5f, 0.0f);
    for (auto& f : make_box_faces(Vec3f::Constant(-3), Vec3f::Constant(3), true)) {
        Surface s;
        s.name = f.name;
        s.mesh = f.mesh;
        s.material.diffuse = Vec3f::Constant(0.5f);
        s.material.emission = Vec3f::Constant(1.0f);
        scene.surfaces.push_back(s);
    }
    scene.object.material = lambert(0.5f);
    scene.object.material.emission = Vec3f::Constant(1.0f);
    if (!scene.objects.empty()) scene.objects[0].surface.material = scene.object.material;
    PhotonOptions po;
    po.photons = 400000;
    const PhotonIrradiance p = trace_photon_irradiance(scene, {24}, po);
    const AtlasSampling atlas = sample_atlas(scene.object.mesh, 24, 24);
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t t = 0; t < atlas.valid.size(); ++t)
        if (atlas.valid[t]) sum += p.objects[0][t].x(), ++n;
    ASSERT_GT(n, 100u);
    // The sphere's texels are of very unequal areas (a uv sphere): the mean over texels is
    // within 3 % (each texel's own estimate is noisy; their mean over ~300 texels is not).
    EXPECT_NEAR(sum / double(n), kPi, 0.03 * kPi);

    BakeOptions o;
    o.width = o.height = 24;
    o.directions = DirectionSet::parabolic(2);
    o.spp = 32;
    o.indirect_irradiance = &p.objects[0];
    const SlfStats s = compute_stats(bake_outgoing(scene, scene.object.material, o));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(s.mean[c], 1.0f, 0.03f);
}

TEST(Photons, DoNotDependOnTheThreadCount) {
    Scene scene = closed_box(0.5f);
    PointLight L;
    L.position = Vec3f(0.1f, 0.2f, -0.3f);
    scene.point_lights.push_back(L);
    PhotonOptions po;
    po.photons = 3 * kPhotonChunk + 17;  // a partial last chunk
    PhotonIrradiance one, two;
    {
        ThreadLimit limit(1);
        one = trace_photon_irradiance(scene, std::vector<int>(6, 8), po);
    }
    {
        ThreadLimit limit(2);
        two = trace_photon_irradiance(scene, std::vector<int>(6, 8), po);
    }
    EXPECT_EQ(one.deposits, two.deposits);
    for (std::size_t k = 0; k < 6; ++k)
        for (std::size_t t = 0; t < one.objects[k].size(); ++t) ASSERT_EQ(one.objects[k][t], two.objects[k][t]) << k << " " << t;
}

// A floor and a wall meeting at a right angle, lit by a directional light and a constant sky:
// the wall's light scattered once off the floor, from photons, agrees with the path tracer's
// estimate of it (the SLF baked with paths only, minus the SLF baked with direct light only:
// photons of zero flux). Tolerance 3 % of the wall's mean radiance: both estimates' standard
// errors are under 0.5 % at these counts.
TEST(Photons, AgreeWithThePathTracerUnderSunAndSky) {
    Scene scene;
    scene.name = "floor and wall";
    SlfObject floor, wall;
    floor.surface.name = "floor";
    floor.surface.mesh = make_quad_mesh(Vec3f(-1, -1, 0), Vec3f(2, 0, 0), Vec3f(0, 2, 0));
    floor.surface.material = lambert(0.8f);
    floor.atlas_size = 8;
    wall.surface.name = "wall";
    wall.surface.mesh = make_quad_mesh(Vec3f(-1, 1, 0), Vec3f(2, 0, 0), Vec3f(0, 0, 2));  // facing -y
    wall.surface.material = lambert(0.5f);
    wall.atlas_size = 8;
    scene.objects = {wall, floor};
    scene.object = wall.surface;
    DirectionalLight sun;
    sun.direction = Vec3f(0.3f, 0.4f, -1.0f).normalized();
    sun.irradiance = Vec3f::Constant(3.0f);
    scene.directional_lights.push_back(sun);
    scene.environment.radiance = Vec3f::Constant(0.5f);
    PhotonOptions po;
    po.photons = 400000;
    const PhotonIrradiance p = trace_photon_irradiance(scene, {8, 8}, po);
    const Scene one = scene.for_object(0);
    BakeOptions o;
    o.width = o.height = 8;
    o.directions = DirectionSet::parabolic(2);
    o.spp = 256;
    const SlfStats paths = compute_stats(bake_outgoing(one, wall.surface.material, o));
    const std::vector<Vec3f> none(p.objects[0].size(), Vec3f::Zero());
    o.indirect_irradiance = &none;
    const SlfStats direct = compute_stats(bake_outgoing(one, wall.surface.material, o));
    o.indirect_irradiance = &p.objects[0];
    const SlfStats with_photons = compute_stats(bake_outgoing(one, wall.surface.material, o));
    const float scattered_paths = paths.mean.x() - direct.mean.x();
    const float scattered_photons = with_photons.mean.x() - direct.mean.x();
    ASSERT_GT(scattered_paths, 0.05f * paths.mean.x());  // the floor's light is a real share
    EXPECT_NEAR(scattered_photons, scattered_paths, 0.03f * paths.mean.x());
}

TEST(Photons, RefusedForBtfAndIndependentDirections) {
    Scene scene = closed_box(0.5f);
    BakeOptions o;
    o.width = o.height = 16;
    o.directions = DirectionSet::parabolic(2);
    o.spp = 1;
    o.shared_directions = false;
    const std::vector<Vec3f> e(256, Vec3f::Zero());
    o.indirect_irradiance = &e;
    EXPECT_THROW(bake_outgoing(scene.for_object(0), lambert(0.5f), o), Error);
}
