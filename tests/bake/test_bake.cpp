#include "slf/bake/bake.h"
#include "slf/bake/direction_cells.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/scene/builtin.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <thread>

#include <spawn.h>

extern char** environ;

namespace slf {
namespace {

constexpr float kFurnaceMeanTolerance = 0.01f;     // relative, mean over every value
constexpr float kFurnaceValueTolerance = 0.08f;    // relative, each value
constexpr float kIrradianceTolerance = 0.01f;      // path tracer estimate vs Lambert's formula
constexpr float kCellIrradianceTolerance = 0.03f;  // sum of cell averages * cos * solid angle
constexpr float kMirrorEnergyTolerance = 0.05f;
constexpr float kMirrorAngleDeg = 8.0f;  // hemicube:16 cells are ~7 degrees wide

using test::error_of;

SurfaceMaterial lambert(float a) {
    SurfaceMaterial m;
    m.diffuse = Vec3f::Constant(a);
    return m;
}

// A small quad object facing +z, centred at `centre`; uv over [0.25, 0.75]^2 of the atlas.
Mesh small_quad(const Vec3f& centre, float side) {
    Mesh m = make_quad_mesh(centre - Vec3f(side / 2, side / 2, 0), Vec3f(side, 0, 0), Vec3f(0, side, 0));
    for (auto& uv : m.uvs) uv = Vec2f(0.25f, 0.25f) + 0.5f * uv;
    return m;
}

// Lambert's polygon formula (Arvo 1995): E = L / 2 * sum_i angle_i * (n . unit(v_i x v_{i+1})).
double polygon_irradiance(const Vec3f& p, const Vec3f& n, const std::vector<Vec3f>& corners, double radiance) {
    double sum = 0;
    for (size_t i = 0; i < corners.size(); ++i) {
        Vec3d a = (corners[i] - p).cast<double>().normalized(), b = (corners[(i + 1) % corners.size()] - p).cast<double>().normalized();
        double angle = std::acos(std::clamp(a.dot(b), -1.0, 1.0));
        sum += angle * n.cast<double>().dot(a.cross(b).normalized());
    }
    return std::abs(sum) * radiance / 2;
}

TEST(Furnace, LambertianSphereInUniformEnvironmentReflectsAlbedoTimesRadiance) {
    const float albedo = 0.5f, env = 1.0f;
    Scene scene = make_sphere_furnace(albedo, env);
    BakeOptions o;
    o.width = 24, o.height = 16;
    o.directions = DirectionSet::parabolic(4);
    o.spp = 16;
    SurfaceLightField lo = bake_outgoing(scene, lambert(albedo), o);
    double sum = 0;
    size_t n = 0;
    for (size_t t = 0; t < lo.texel_count(); ++t) {
        if (!lo.valid(t)) continue;
        for (size_t d = 0; d < lo.direction_count(); ++d) {
            Vec3f v = lo.radiance(t, d);
            for (int c = 0; c < 3; ++c) {
                EXPECT_NEAR(v[c], albedo * env, kFurnaceValueTolerance * albedo * env);
                sum += v[c], ++n;
            }
        }
    }
    ASSERT_GT(n, 1000u);
    EXPECT_NEAR(sum / n, albedo * env, kFurnaceMeanTolerance * albedo * env);
}

TEST(Furnace, IncomingRadianceInUniformEnvironmentIsExactlyTheEnvironment) {
    Scene scene = make_sphere_furnace(0.5f, 2.0f);
    BakeOptions o;
    o.width = 24, o.height = 16;
    o.directions = DirectionSet::ubo81();  // cells sampled uniformly in solid angle: weight 1
    o.spp = 4;
    SurfaceLightField li = bake_incoming(scene, o);
    size_t checked = 0;
    for (size_t t = 0; t < li.texel_count(); ++t) {
        if (!li.valid(t)) continue;
        for (size_t d = 0; d < li.direction_count(); ++d) {
            if (li.directions().direction(d).z() < std::cos(radians(60))) continue;  // faceted horizon
            for (int c = 0; c < 3; ++c) EXPECT_NEAR(li.radiance(t, d)[c], 2.0f, 1e-5f);
            ++checked;
        }
    }
    EXPECT_GT(checked, 1000u);
}

TEST(Furnace, ClosedEmissiveRoomConvergesThroughManyBounces) {
    // Every surface (walls and sphere) of albedo a = 0.5 emitting E = 1: the radiance everywhere is
    // E / (1 - a) = 2, of which the sphere reflects a * 2 = 1 (its own emission is not part of the
    // outgoing SLF). Exercises indirect light, emission and Russian roulette.
    Scene scene = make_sphere_furnace(0.5f, 0.0f);
    for (auto& f : make_box_faces(Vec3f::Constant(-3), Vec3f::Constant(3), true)) {
        Surface s;
        s.name = f.name;
        s.mesh = f.mesh;
        s.material.diffuse = Vec3f::Constant(0.5f);
        s.material.emission = Vec3f::Constant(1.0f);
        scene.surfaces.push_back(s);
    }
    BakeOptions o;
    o.width = 24, o.height = 16;
    o.directions = DirectionSet::parabolic(2);
    o.spp = 32;
    SurfaceMaterial sphere = lambert(0.5f);
    sphere.emission = Vec3f::Constant(1.0f);
    SurfaceLightField lo = bake_outgoing(scene, sphere, o);
    SlfStats s = compute_stats(lo);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(s.mean[c], 1.0f, 2 * kFurnaceMeanTolerance);
}

TEST(QuadLight, IrradianceMatchesThePolygonFormula) {
    Scene scene;
    scene.name = "quad-light";
    scene.object.mesh = small_quad(Vec3f::Zero(), 0.1f);
    QuadLight L;
    L.corner = Vec3f(0.2f, -0.3f, 1.0f);
    L.edge_u = Vec3f(0, 0.5f, 0);
    L.edge_v = Vec3f(0.6f, 0, 0);
    L.radiance = Vec3f(3, 2, 1);
    scene.lights.push_back(L);
    ASSERT_LT(L.normal().z(), 0);
    std::vector<Vec3f> corners = {L.corner, L.corner + L.edge_u, L.corner + L.edge_u + L.edge_v, L.corner + L.edge_v};
    const Vec3f p(0, 0, 0), n(0, 0, 1);
    const double expected = polygon_irradiance(p, n, corners, 1.0);

    PathTracer tracer(scene);
    RayCount rc;
    Vec3d sum = Vec3d::Zero();
    const int samples = 20000;
    for (int i = 0; i < samples; ++i) {
        Pcg32 rng(stream_key(7, static_cast<std::uint64_t>(i)));
        sum += tracer.irradiance(p + Vec3f(0, 0, 1e-3f), n, rng, rc).cast<double>();
    }
    sum /= samples;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(sum[c], expected * L.radiance[c], kIrradianceTolerance * expected * L.radiance[c]);

    // The incoming SLF integrates to the same irradiance: sum of L(d) cos(d) omega(d).
    BakeOptions o;
    o.width = o.height = 2;
    o.directions = DirectionSet::hemicube(16);
    o.spp = 64;
    SurfaceLightField li = bake_incoming(scene, o);
    ASSERT_EQ(li.valid_count(), 4u);
    AtlasSampling atlas = sample_atlas(scene.object.mesh, 2, 2);
    for (size_t t = 0; t < 4; ++t) {
        Vec3f q = atlas.texels[t].position;
        double e_expected = polygon_irradiance(q, n, corners, 1.0);
        double e = 0;
        for (size_t d = 0; d < li.direction_count(); ++d)
            e += li.radiance(t, d).x() * li.directions().direction(d).z() * li.directions().solid_angle(d);
        EXPECT_NEAR(e, 3 * e_expected, kCellIrradianceTolerance * 3 * e_expected) << "texel " << t;
    }
}

// Two quad lights of 10:1 power, seen under similar geometry. Both selection rules are unbiased
// (within 4 standard errors of the mean, measured from the samples, of Lambert's formula). Picking
// light k with probability p_k adds a selection variance of about sum_k E_k^2 / p_k - E^2 to the
// per-sample variance: (E1 - E2)^2 = 81 E2^2 for uniform selection, about 0 when p_k is
// proportional to E_k as power selection makes it here; area sampling adds the same to both.
// Power selection must at least halve the variance.
TEST(QuadLight, PowerSelectionIsUnbiasedAndLowersVarianceOverUniform) {
    Scene scene;
    scene.name = "two-lights";
    scene.object.mesh = small_quad(Vec3f::Zero(), 0.1f);
    QuadLight bright, dim;
    bright.corner = Vec3f(-0.6f, -0.05f, 1.0f), bright.edge_u = Vec3f(0, 0.1f, 0), bright.edge_v = Vec3f(0.1f, 0, 0);
    bright.radiance = Vec3f::Constant(200);
    dim.corner = Vec3f(0.1f, -0.5f, 1.0f), dim.edge_u = Vec3f(0, 1, 0), dim.edge_v = Vec3f(1, 0, 0);
    dim.radiance = Vec3f::Constant(0.2f);
    scene.lights = {bright, dim};
    const Vec3f p(0, 0, 0), n(0, 0, 1);
    auto corners = [](const QuadLight& L) {
        return std::vector<Vec3f>{L.corner, L.corner + L.edge_u, L.corner + L.edge_u + L.edge_v, L.corner + L.edge_v};
    };
    const double expected = polygon_irradiance(p, n, corners(bright), 200.0) + polygon_irradiance(p, n, corners(dim), 0.2);
    double variance[2] = {0, 0};
    for (LightSelection sel : {LightSelection::Power, LightSelection::Uniform}) {
        PathTracerOptions po;
        po.light_selection = sel;
        PathTracer tracer(scene, po);
        RayCount rc;
        const int samples = 40000;
        double sum = 0, sum2 = 0;
        for (int i = 0; i < samples; ++i) {
            Pcg32 rng(stream_key(11, static_cast<std::uint64_t>(i)));
            const double e = tracer.irradiance(p + Vec3f(0, 0, 1e-3f), n, rng, rc).x();
            sum += e, sum2 += e * e;
        }
        const double mean = sum / samples, var = sum2 / samples - mean * mean;
        const double standard_error = std::sqrt(var / samples);
        EXPECT_NEAR(mean, expected, 4 * standard_error) << (sel == LightSelection::Power ? "power" : "uniform");
        variance[sel == LightSelection::Power ? 0 : 1] = var;
    }
    EXPECT_LT(variance[0], 0.5 * variance[1]) << "power " << variance[0] << ", uniform " << variance[1];
    RecordProperty("variance_power_over_uniform", std::to_string(variance[0] / variance[1]));
}

TEST(Mirror, WallReflectsAHiddenEmitterIntoTheMirrorDirection) {
    Scene scene;
    scene.name = "mirror";
    scene.object.mesh = small_quad(Vec3f::Zero(), 0.1f);
    Surface wall;
    wall.name = "mirror";
    wall.mesh = make_quad_mesh(Vec3f(1, -3, -1), Vec3f(0, 0, 5), Vec3f(0, 6, 0));  // x = 1, facing -x
    wall.material.diffuse = Vec3f::Zero();
    wall.material.mirror = 1;
    scene.surfaces.push_back(wall);
    QuadLight L;  // faces +x, towards the mirror: its back is all the object sees directly
    L.corner = Vec3f(0.6f, -0.05f, 0.95f);
    L.edge_u = Vec3f(0, 0.1f, 0);
    L.edge_v = Vec3f(0, 0, 0.1f);
    L.radiance = Vec3f::Constant(50);
    scene.lights.push_back(L);
    BakeOptions o;
    o.width = o.height = 1;  // the texel at the quad's centre, the origin
    o.directions = DirectionSet::hemicube(16);
    o.spp = 64;
    SurfaceLightField li = bake_incoming(scene, o);
    ASSERT_EQ(li.valid_count(), 1u);
    // The light's mirror image: centre (1.4, 0, 1), facing -x.
    const Vec3f expected_dir = Vec3f(1.4f, 0, 1).normalized();
    double omega_image = 0;
    const int k = 200;
    for (int i = 0; i < k; ++i)
        for (int j = 0; j < k; ++j) {
            Vec3d q(1.4, -0.05 + 0.1 * (i + 0.5) / k, 0.95 + 0.1 * (j + 0.5) / k);
            double d2 = q.squaredNorm();
            omega_image += (0.01 / (k * k)) * (q.x() / std::sqrt(d2)) / d2;
        }
    size_t best = 0;
    double flux = 0, flux_behind = 0;
    for (size_t d = 0; d < li.direction_count(); ++d) {
        double v = li.radiance(0, d).x() * li.directions().solid_angle(d);
        flux += v;
        if (li.directions().direction(d).x() < 0) flux_behind += v;
        if (li.radiance(0, d).x() > li.radiance(0, best).x()) best = d;
    }
    EXPECT_LT(degrees(std::acos(li.directions().direction(best).dot(expected_dir))), kMirrorAngleDeg);
    EXPECT_NEAR(flux, 50 * omega_image, kMirrorEnergyTolerance * 50 * omega_image);
    EXPECT_EQ(flux_behind, 0.0);
}

TEST(SelfOcclusion, IncomingRadianceIsExactlyZeroWhereTheObjectSeesItself) {
    // The object: a floor [0,1]^2 and a tall wall at x = 1 facing it, in a uniform environment.
    Scene scene;
    scene.name = "corner";
    Mesh floor = make_quad_mesh(Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0));
    for (auto& uv : floor.uvs) uv = Vec2f(0.02f + 0.45f * uv.x(), 0.02f + 0.96f * uv.y());
    Mesh wall = make_quad_mesh(Vec3f(1, -20, 0), Vec3f(0, 0, 20), Vec3f(0, 41, 0));
    for (auto& uv : wall.uvs) uv = Vec2f(0.53f + 0.45f * uv.x(), 0.02f + 0.96f * uv.y());
    floor.append(wall);
    scene.object.mesh = floor;
    scene.environment.radiance = Vec3f::Constant(1);
    BakeOptions o;
    o.width = 16, o.height = 8;
    o.directions = DirectionSet::hemicube(8);
    o.spp = 4;
    SurfaceLightField li = bake_incoming(scene, o);
    AtlasSampling atlas = sample_atlas(scene.object.mesh, o.width, o.height);
    size_t zeros = 0, open = 0;
    for (size_t t = 0; t < li.texel_count(); ++t) {
        if (!li.valid(t) || atlas.texels[t].geometric_normal.z() < 0.5f) continue;  // floor texels
        for (size_t d = 0; d < li.direction_count(); ++d) {
            const Vec3f& dir = li.directions().direction(d);  // floor frame = world frame
            if (dir.x() > 0.3f) {
                EXPECT_EQ(li.radiance(t, d), Vec3f::Zero()) << "texel " << t << " dir " << d;
                ++zeros;
            } else if (dir.x() < -0.3f) {
                EXPECT_GT(li.radiance(t, d).x(), 0.5f);
                ++open;
            }
        }
    }
    EXPECT_GT(zeros, 500u);
    EXPECT_GT(open, 500u);
}

TEST(Convergence, ErrorFallsLikeOneOverSqrtSpp) {
    Scene scene = make_cushion_box();
    BakeOptions o;
    o.width = o.height = 8;
    o.directions = DirectionSet::parabolic(4);
    o.seed = 11;
    o.spp = 512;
    SurfaceLightField ref = bake_incoming(scene, o);
    std::vector<double> log_spp, log_err;
    for (int spp : {2, 8, 32}) {
        o.spp = spp;
        o.seed = 100 + static_cast<std::uint64_t>(spp);
        SurfaceLightField est = bake_incoming(scene, o);
        double se = 0;
        size_t n = 0;
        for (size_t t = 0; t < est.texel_count(); ++t)
            if (est.valid(t))
                for (size_t i = 0; i < est.texel_stride(); ++i) {
                    double e = est.texel(t)[i] - ref.texel(t)[i];
                    se += e * e, ++n;
                }
        log_spp.push_back(std::log(spp));
        log_err.push_back(0.5 * std::log(se / n));
    }
    double mx = (log_spp[0] + log_spp[1] + log_spp[2]) / 3, my = (log_err[0] + log_err[1] + log_err[2]) / 3;
    double sxy = 0, sxx = 0;
    for (int i = 0; i < 3; ++i) sxy += (log_spp[i] - mx) * (log_err[i] - my), sxx += (log_spp[i] - mx) * (log_spp[i] - mx);
    double slope = sxy / sxx;
    EXPECT_NEAR(slope, -0.5, 0.15) << "RMSE " << std::exp(log_err[0]) << " " << std::exp(log_err[1]) << " " << std::exp(log_err[2]);
}

TEST(Determinism, ResultsDoNotDependOnTheThreadCount) {
    Scene scene = make_cushion_box();
    BakeOptions o;
    o.width = o.height = 16;
    o.directions = DirectionSet::hemicube(4);
    o.spp = 2;
    o.tile = 4;
    SurfaceLightField one, two;
    {
        ThreadLimit limit(1);
        one = bake_incoming(scene, o);
    }
    {
        ThreadLimit limit(2);
        two = bake_incoming(scene, o);
    }
    ASSERT_EQ(one.value_count(), two.value_count());
    EXPECT_EQ(std::memcmp(one.data(), two.data(), one.value_count() * sizeof(float)), 0);
    EXPECT_EQ(one.mask(), two.mask());
    RgbaImage a, b;
    const SceneCamera& cam = scene.camera("overview");
    o.width = 32, o.height = 24;
    {
        ThreadLimit limit(1);
        a = bake_image(scene, cam, scene.object.material, o);
    }
    {
        ThreadLimit limit(2);
        b = bake_image(scene, cam, scene.object.material, o);
    }
    EXPECT_EQ(a.rgba, b.rgba);
}

TEST(EnvironmentMap, ConstantMapIsImportanceSampledAndMatchesTheFurnace) {
    auto dir = test::scratch_dir();
    RgbaImage env;
    env.width = 32, env.height = 16;
    env.rgba.assign(32 * 16 * 4, 2.0f);
    write_rgba_exr(dir / "env.exr", env, ExrPixelType::Float);
    Scene scene = make_sphere_furnace(0.5f, 0.0f);
    scene.environment.map = dir / "env.exr";
    scene.environment.scale = 0.5f;  // radiance 1
    BakeOptions o;
    o.width = 24, o.height = 16;
    o.directions = DirectionSet::parabolic(2);
    o.spp = 16;
    SlfStats s = compute_stats(bake_outgoing(scene, lambert(0.5f), o));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(s.mean[c], 0.5f, kFurnaceMeanTolerance * 0.5f);
}

TEST(DirectionCells, CellWeightsIntegrateToOne) {
    // The mean weight over a cell's stratified samples estimates (cell area / solid_angle): 1 for
    // sets whose solid angles are their cells' areas; for uniform:N (nominal 2 pi / N) the
    // Voronoi cells differ a little, but the weights still integrate to the hemisphere.
    for (const char* spec : {"parabolic:4", "hemicube:4", "ubo81", "uniform:24"}) {
        DirectionCells cells(DirectionSet::parse(spec));
        const bool nominal = std::string(spec).rfind("uniform", 0) == 0;
        double total = 0;
        for (size_t d = 0; d < cells.set().size(); ++d) {
            double w = 0;
            const int n = 4096;
            for (int k = 0; k < n; ++k) {
                CellSample s = cells.sample(d, r2_point(static_cast<std::uint32_t>(k), Vec2f(0.3f, 0.6f)));
                w += s.weight;
                if (s.weight > 0) {
                    EXPECT_GE(s.dir_local.z(), 0.0f);
                }
            }
            // Voronoi cells of uniform:N clipped by the horizon are smaller than 2 pi / N;
            // parabolic rim-fill cells sample the rim with weight 1.
            if (!nominal) {
                EXPECT_NEAR(w / n, 1.0, 0.05) << spec << " direction " << d;
            }
            total += w / n * cells.set().solid_angle(d);
        }
        EXPECT_NEAR(total, 2 * kPiD, 0.01 * 2 * kPiD) << spec;
    }
}

TEST(Materials, SpecsParse) {
    SurfaceMaterial base = lambert(0.3f);
    EXPECT_FLOAT_EQ(parse_material_spec("scene", base, "--material").diffuse.x(), 0.3f);
    EXPECT_FLOAT_EQ(parse_material_spec("lambert:0.8", base, "--material").diffuse.y(), 0.8f);
    SurfaceMaterial p = parse_material_spec("plastic:0.5,0.4,0.3:0.2", base, "--material");
    EXPECT_FLOAT_EQ(p.diffuse.z(), 0.3f);
    EXPECT_FLOAT_EQ(p.roughness, 0.2f);
    EXPECT_GT(p.specular, 0);
    EXPECT_FLOAT_EQ(parse_material_spec("mirror:0.25:0.5", base, "--material").mirror, 0.25f);
    EXPECT_NE(error_of([&] { parse_material_spec("lambert:2", base, "--material"); }).find("--material"), std::string::npos);
    EXPECT_NE(error_of([&] { parse_material_spec("velvet", base, "--material"); }).find("plastic"), std::string::npos);
}

// --- the command line ---------------------------------------------------------------------

bool same_bytes(const std::filesystem::path& a, const std::filesystem::path& b) {
    std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
    std::string sa((std::istreambuf_iterator<char>(fa)), {}), sb((std::istreambuf_iterator<char>(fb)), {});
    return !sa.empty() && sa == sb;
}

TEST(Cli, ResumeAfterKillGivesTheSameFileAsAnUninterruptedRun) {
    auto dir = test::scratch_dir();
    const std::string common = " bake incoming cushion-box --size 48 --directions hemicube:8 --spp 8 --tile 4 --threads 1";
    auto resumed = dir / "resumed.exr", ckpt = dir / "resumed.exr.ckpt";
    // Start the bake as a child and kill it (SIGKILL) once a few tiles are in the checkpoint.
    std::string out = resumed.string();
    std::vector<std::string> args = {SLF_BINARY,   "--quiet", "bake", "incoming", "cushion-box", "--size",    "48", "--directions",
                                     "hemicube:8", "--spp",   "8",    "--tile",   "4",           "--threads", "1",  "-o",
                                     out};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    ASSERT_EQ(posix_spawn(&pid, SLF_BINARY, nullptr, nullptr, argv.data(), environ), 0);
    const std::uintmax_t kTileBytes = 16 * 192 * 3 * 4;  // at least one full tile
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    std::error_code ec;
    while (std::chrono::steady_clock::now() < deadline) {
        if (std::filesystem::exists(ckpt, ec) && std::filesystem::file_size(ckpt, ec) > 8 * kTileBytes) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the bake finished before it could be killed";
    EXPECT_FALSE(std::filesystem::exists(resumed)) << "a killed bake left its output";
    ASSERT_TRUE(std::filesystem::exists(ckpt));

    auto r = test::run_slf(common + " -o " + resumed.string() + " --json", dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("\"tiles_resumed\""), std::string::npos);
    EXPECT_EQ(r.out.find("\"tiles_resumed\": 0,"), std::string::npos) << r.out;
    EXPECT_FALSE(std::filesystem::exists(ckpt)) << "the checkpoint outlived a finished bake";

    auto fresh = dir / "fresh.exr";
    r = test::run_slf(common + " -o " + fresh.string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(same_bytes(resumed, fresh));
    SurfaceLightField a = read_slf_exr(resumed), b = read_slf_exr(fresh);
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.value_count() * sizeof(float)), 0);
    EXPECT_TRUE(test::temporaries(dir).empty());
}

TEST(Cli, BakesIncomingOutgoingAndImagesAndReportsBadInput) {
    auto dir = test::scratch_dir();
    auto r = test::run_slf("bake incoming cushion-box --quick --size 16 --directions parabolic:4 -o " + (dir / "li.exr").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    SlfFileInfo info = read_slf_exr_info(dir / "li.exr");
    EXPECT_EQ(info.width, 16);
    EXPECT_EQ(info.directions.name(), "parabolic:4");
    r = test::run_slf(
        "bake outgoing sphere-furnace --quick --size 16 --material lambert:0.5 --spp 8 --json -o " + (dir / "lo.exr").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_NE(r.out.find("rays_per_second"), std::string::npos);
    SlfStats s = compute_stats(read_slf_exr(dir / "lo.exr"));
    EXPECT_NEAR(s.mean.x(), 0.5f, 0.02f);
    r = test::run_slf("bake image cushion-box --camera closeup --width 24 --height 16 --spp 2 -o " + (dir / "img.exr").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    RgbaImage img = read_rgba_exr(dir / "img.exr");
    EXPECT_EQ(img.width, 24);
    EXPECT_EQ(img.height, 16);

    r = test::run_slf("bake incoming " + (dir / "missing.json").string() + " -o " + (dir / "x.exr").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("error: "), std::string::npos);
    EXPECT_NE(r.err.find("expected an existing scene file"), std::string::npos) << r.err;
    std::ofstream(dir / "nouv.obj") << "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n";
    std::ofstream(dir / "nouv.json") << R"({"object": {"mesh": "nouv.obj"}})";
    r = test::run_slf("bake incoming " + (dir / "nouv.json").string() + " -o " + (dir / "x.exr").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("texture coordinates"), std::string::npos) << r.err;
    r = test::run_slf("bake image cushion-box --camera nowhere -o " + (dir / "x.exr").string(), dir);
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.err.find("overview"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "x.exr"));
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// An HDRI whose texels are negative only by half-float / DWA rounding (|v| <= 1e-3 of its
// maximum) is read with those texels clamped to 0; a larger negative value is refused.
TEST(EnvironmentMap, RoundingNegativesAreClampedLargerOnesRefused) {
    auto dir = test::scratch_dir();
    RgbaImage env;
    env.width = 32, env.height = 16;
    env.rgba.assign(32 * 16 * 4, 2.0f);  // maximum 2: rounding allowance 2e-3
    // Every fourth column (8 stripes of 11.25 degrees of azimuth) at -1.5e-3, within the
    // allowance: clamped to 0.
    for (int i = 0; i < 32 * 16; i += 4)
        for (int k = 0; k < 3; ++k) env.rgba[4 * i + k] = -1.5e-3f;
    write_rgba_exr(dir / "env.exr", env, ExrPixelType::Float);
    Scene scene = make_sphere_furnace(0.5f, 0.0f);
    scene.environment.map = dir / "env.exr";
    scene.environment.scale = 0.5f;
    BakeOptions o;
    o.width = 16, o.height = 8;
    o.directions = DirectionSet::parabolic(2);
    o.spp = 8;
    SlfStats s;
    EXPECT_NO_THROW(s = compute_stats(bake_outgoing(scene, lambert(0.5f), o)));
    // The stripes are 0, the rest radiance 1: the Lambert sphere (albedo 0.5) reflects about
    // 0.5 * 3/4 -- exactly for normals at the poles, within a few per cent of it elsewhere (the
    // cosine-weighted share of the stripes in a hemisphere), hence 4x the furnace tolerance.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(s.mean[c], 0.375f, 4 * kFurnaceMeanTolerance * 0.375f);
    for (int c = 0; c < 3; ++c) EXPECT_GE(s.min[c], 0.0f);
    // -3e-3 is beyond 1e-3 of the maximum: refused, naming the file and the pixel.
    env.rgba[4 * 5 + 1] = -3e-3f;
    write_rgba_exr(dir / "bad.exr", env, ExrPixelType::Float);
    scene.environment.map = dir / "bad.exr";
    const std::string e = test::error_of([&] { bake_outgoing(scene, lambert(0.5f), o); });
    EXPECT_NE(e.find("bad.exr"), std::string::npos) << e;
    EXPECT_NE(e.find("negative only by rounding"), std::string::npos) << e;
    EXPECT_NE(e.find("at pixel (5, 0)"), std::string::npos) << e;
}

}  // namespace
}  // namespace slf
