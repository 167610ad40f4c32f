// Direct light from quad emitters against Lambert's polygon formula (closed form), over a grid of
// floors, light sizes, positions and heights, with an unseen object at two places in the scene.
//
// This grid catches a shadow-ray bug: a shadow ray that leaves the offset origin along the
// direction from the un-offset point crosses the light's plane offset * sin^2 / cos before its
// end point, and the light occludes itself for oblique lights (0.5 % of the radiance is left on
// a 3 m floor lit 35 degrees off-axis). The offset scales with the scene bounds, which is why
// floor size and the unseen object's position matter.
#include "slf/bake/path_tracer.h"
#include "slf/directions/frame.h"
#include "slf/scene/builtin.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace slf {
namespace {

// Each point's estimate must be within 1 % of the closed form. Samples are drawn in batches of
// kBatch until the estimator's measured relative standard error is below kMaxStandardError (most
// points need one batch; large lights close to the floor up to ~30), so a 1 % miss is more than
// 3 standard errors: a bias, not noise.
constexpr double kDirectLightTolerance = 0.01;
constexpr double kMaxStandardError = 0.002;
constexpr int kBatch = 4096;
constexpr int kMaxSamples = 128 * kBatch;
constexpr float kAlbedo = 0.5f;
constexpr float kRadiance = 10.0f;

double polygon_irradiance(const Vec3d& p, const Vec3d& n, const std::vector<Vec3d>& corners, double radiance) {
    double sum = 0;
    for (size_t i = 0; i < corners.size(); ++i) {
        Vec3d a = (corners[i] - p).normalized(), b = (corners[(i + 1) % corners.size()] - p).normalized();
        sum += std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * n.dot(a.cross(b).normalized());
    }
    return std::abs(sum) * radiance / 2;
}

struct Case {
    float floor_side, light_side, x, y, height;
    Vec3f object_at;
    float object_scale;
};

Scene make_case(const Case& c) {
    Scene s;
    s.name = "direct-light grid";
    s.object.name = "ball";
    s.object.mesh = make_sphere_mesh(8);
    Transform t;
    t.linear *= c.object_scale;
    t.translation = c.object_at;
    transform_mesh(s.object.mesh, t);
    Surface floor;
    floor.name = "floor";
    floor.mesh = make_quad_mesh(Vec3f(-c.floor_side / 2, -c.floor_side / 2, 0), Vec3f(c.floor_side, 0, 0), Vec3f(0, c.floor_side, 0));
    floor.material.diffuse = Vec3f::Constant(kAlbedo);
    s.surfaces.push_back(floor);
    QuadLight l;  // facing down: edge_u x edge_v = -z
    l.corner = Vec3f(c.x - c.light_side / 2, c.y - c.light_side / 2, c.height);
    l.edge_u = Vec3f(0, c.light_side, 0);
    l.edge_v = Vec3f(c.light_side, 0, 0);
    l.radiance = Vec3f::Constant(kRadiance);
    s.lights.push_back(l);
    return s;
}

// Mean of the floor radiance estimate at p (a camera ray straight down from just above it, below
// every light), in batches until the relative standard error is below kMaxStandardError; the
// final standard error in *standard_error.
double floor_radiance(const PathTracer& tracer, const Vec3f& p, double expected, std::uint64_t key, double* standard_error = nullptr) {
    Pcg32 rng(stream_key(11, key));
    RayCount rc;
    double sum = 0, sum2 = 0, mean = 0, se = 1;
    const Vec3f eye = p + Vec3f(0, 0, 0.005f);
    for (int n = 0; n < kMaxSamples && se >= kMaxStandardError;) {
        for (int s = 0; s < kBatch; ++s, ++n) {
            const double v = tracer.camera(eye, -Vec3f::UnitZ(), rng, rc).x();
            sum += v, sum2 += v * v;
        }
        mean = sum / n;
        se = expected > 0 ? std::sqrt(std::max(0.0, sum2 / n - mean * mean) / n) / expected : 0;
    }
    if (standard_error) *standard_error = se;
    return mean;
}

TEST(DirectLight, FloorRadianceMatchesLambertsPolygonFormulaOverAGrid) {
    const float floors[] = {1, 2, 3, 4, 8};
    const float lights[] = {0.05f, 0.1f, 0.3f, 1.0f};
    // A dozen light positions (x, y, height): overhead, 0.3 / 0.7 / 1.5 m off-axis in several
    // directions, low and high.
    const Vec3f positions[] = {{0, 0, 1},    {0.3f, 0, 1},    {0.7f, 0, 1},       {0, -0.7f, 1},    {-0.7f, 0.5f, 1}, {1.5f, 1.0f, 1},
                               {0, 0, 0.3f}, {0.7f, 0, 0.3f}, {0.5f, 0.5f, 2.5f}, {-1.5f, 0, 2.5f}, {0.7f, 0.0f, 5},  {3, 3, 1.5f}};
    const Vec3f points[] = {{0, 0, 0}, {0.2f, -0.1f, 0}, {-0.3f, 0.25f, 0}};
    struct Unseen {
        Vec3f at;
        float scale;
    };
    const Unseen objects[] = {{{0, 0, -0.5f}, 0.01f}, {{0, 0, -5}, 1.0f}};
    int checked = 0;
    double worst = 0, worst_se = 0;
    for (float floor_side : floors)
        for (float light_side : lights)
            for (const Vec3f& pos : positions)
                for (const Unseen& obj : objects) {
                    if (pos.z() - 0.01f <= 0) continue;
                    const Case c{floor_side, light_side, pos.x(), pos.y(), pos.z(), obj.at, obj.scale};
                    const Scene scene = make_case(c);
                    const PathTracer tracer(scene);
                    const QuadLight& l = scene.lights.front();
                    const std::vector<Vec3d> corners = {l.corner.cast<double>(), (l.corner + l.edge_u).cast<double>(),
                                                        (l.corner + l.edge_u + l.edge_v).cast<double>(),
                                                        (l.corner + l.edge_v).cast<double>()};
                    for (size_t k = 0; k < std::size(points); ++k) {
                        const Vec3f& p = points[k];
                        if (std::abs(p.x()) >= floor_side / 2 || std::abs(p.y()) >= floor_side / 2) continue;
                        const double expected = kAlbedo / kPiD * polygon_irradiance(p.cast<double>(), Vec3d::UnitZ(), corners, kRadiance);
                        double se = 0;
                        const double mean = floor_radiance(tracer, p, expected, static_cast<std::uint64_t>(checked), &se);
                        const double rel = mean / expected - 1;
                        worst = std::max(worst, std::abs(rel));
                        worst_se = std::max(worst_se, se);
                        EXPECT_LT(std::abs(rel), kDirectLightTolerance)
                            << "floor " << floor_side << " m, light " << light_side << " m at (" << pos.x() << ", " << pos.y() << ", "
                            << pos.z() << "), object at z " << obj.at.z() << ", point (" << p.x() << ", " << p.y() << "): " << mean
                            << " vs " << expected;
                        EXPECT_LT(se, kMaxStandardError) << "too noisy to test at 1 %";
                        ++checked;
                    }
                }
    EXPECT_GT(checked, 400);
    std::printf("direct light grid: %d points, worst relative error %.4f, worst standard error %.4f\n", checked, worst, worst_se);
}

Scene floor_scene() {
    Case c{4, 0.1f, 0, 0, 1, Vec3f(0, 0, -1), 0.01f};
    Scene s = make_case(c);
    s.lights.clear();
    return s;
}

// Point and spot lights (delta lights, next-event estimation only): E = I cos / d^2, zero outside
// a spot's outer cone, I within its inner cone.
TEST(DirectLight, PointAndSpotLightsMatchTheInverseSquareLaw) {
    Scene s = floor_scene();
    PointLight point;
    point.position = Vec3f(0.4f, -0.3f, 1.2f);
    point.intensity = Vec3f::Constant(5);
    s.point_lights.push_back(point);
    PointLight spot = point;
    spot.position = Vec3f(-0.5f, 0.2f, 0.8f);
    spot.direction = Vec3f(0, 0, -1);
    spot.cos_inner = std::cos(radians(20)), spot.cos_outer = std::cos(radians(30));
    spot.intensity = Vec3f::Constant(3);
    s.point_lights.push_back(spot);
    const PathTracer tracer(s);
    int key = 0;
    for (const Vec3f& p : {Vec3f(0, 0, 0), Vec3f(0.3f, 0.1f, 0), Vec3f(-0.5f, 0.25f, 0), Vec3f(-0.9f, 0.2f, 0), Vec3f(1, 1, 0)}) {
        double e = 0;
        for (const PointLight& l : s.point_lights) {
            const Vec3d d = (l.position - p).cast<double>();
            const double dist = d.norm(), cos_floor = d.z() / dist;
            e += l.intensity_towards((-d / dist).cast<float>()).x() * cos_floor / (dist * dist);
        }
        const double expected = kAlbedo / kPiD * e;
        EXPECT_NEAR(floor_radiance(tracer, p, expected, static_cast<std::uint64_t>(key++)), expected, kDirectLightTolerance * expected)
            << p.transpose();
    }
    // Inside the spot's inner cone the falloff is 1; beyond its outer cone 0.
    EXPECT_FLOAT_EQ(spot.intensity_towards(Vec3f(0, 0, -1)).x(), 3.0f);
    EXPECT_FLOAT_EQ(spot.intensity_towards(direction_from_angles(radians(165), 0)).x(), 3.0f);  // 15 deg off the axis
    EXPECT_FLOAT_EQ(spot.intensity_towards(Vec3f(1, 0, -0.2f).normalized()).x(), 0.0f);
}

TEST(DirectLight, DirectionalLightGivesIrradianceTimesCosine) {
    Scene s = floor_scene();
    DirectionalLight sun;
    sun.direction = Vec3f(0.3f, 0.2f, -1).normalized();
    sun.irradiance = Vec3f::Constant(2);
    s.directional_lights.push_back(sun);
    const PathTracer tracer(s);
    const double expected = kAlbedo / kPiD * 2 * -sun.direction.z();
    EXPECT_NEAR(floor_radiance(tracer, Vec3f(0.1f, 0.2f, 0), expected, 1), expected, kDirectLightTolerance * expected);
}

// An emissive surface (two-sided, sampled by next-event estimation triangle by triangle and
// MIS-weighted against BSDF hits) lights the floor as a quad light of the same radiance does:
// Lambert's polygon formula.
TEST(DirectLight, EmissiveSurfacesAreSampledAsAreaLights) {
    Scene s = floor_scene();
    Surface lamp;
    lamp.name = "lamp";
    lamp.mesh = make_quad_mesh(Vec3f(0.3f, -0.2f, 0.6f), Vec3f(0.3f, 0, 0), Vec3f(0, 0.4f, 0.1f));
    lamp.material.diffuse = Vec3f::Zero();
    lamp.material.emission = Vec3f::Constant(4);
    s.surfaces.push_back(lamp);
    const PathTracer tracer(s);
    const Mesh& m = lamp.mesh;
    const std::vector<Vec3d> corners = {m.positions[0].cast<double>(), m.positions[1].cast<double>(), m.positions[2].cast<double>(),
                                        m.positions[3].cast<double>()};
    int key = 100;
    for (const Vec3f& p : {Vec3f(0, 0, 0), Vec3f(0.45f, 0, 0), Vec3f(-0.6f, 0.3f, 0)}) {
        const double expected = kAlbedo / kPiD * polygon_irradiance(p.cast<double>(), Vec3d::UnitZ(), corners, 4);
        EXPECT_NEAR(floor_radiance(tracer, p, expected, static_cast<std::uint64_t>(key++)), expected, kDirectLightTolerance * expected)
            << p.transpose();
    }
}

}  // namespace
}  // namespace slf
