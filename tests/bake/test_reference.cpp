// A cross-check of the fast path against the slow one: for an object that cannot see
// itself (a flat quad), naive generation from the baked incoming SLF equals the reference
// outgoing bake with the same BTF, within the Monte Carlo noise of the two bakes.
#include "slf/bake/bake.h"
#include "slf/generate/generator.h"
#include "slf/material/analytic.h"

#include <gtest/gtest.h>

#include <cmath>

namespace slf {
namespace {

// The noise of the comparison is measured, not guessed: two reference bakes with different seeds
// differ by sqrt(2) sigma_ref (relative RMS). generate(naive) adds the incoming bake's noise (at
// kIncomingSpp per cell, averaged over many cells by the integral: smaller than sigma_ref) and the
// quadrature error of evaluating f* at the cell centres of hemicube:8 (cells ~11 degrees, f* of a
// GGX alpha 0.5 lobe varies by a few percent across one). So |gen - ref| should stay below
// kNoiseFactor * sigma_ref + kQuadratureAllowance.
constexpr int kAtlasSize = 16;
constexpr int kIncomingSpp = 32;
constexpr int kReferenceSpp = 256;
constexpr double kNoiseFactor = 3.0;
constexpr double kQuadratureAllowance = 0.03;  // relative RMS
constexpr double kMeanTolerance = 0.02;        // relative, mean over every value (bias check)
constexpr float kMinViewCos = 0.2f;            // compare views at least ~12 degrees above the horizon

// A quad object facing +z, uv over [0.25, 0.75]^2 of the atlas, under an oblique quad light and a
// dim constant sky. Nothing else: no object interreflection, no walls.
Scene flat_quad_scene() {
    Scene scene;
    scene.name = "flat-quad";
    scene.object.name = "quad";
    const float side = 0.2f;
    scene.object.mesh = make_quad_mesh(Vec3f(-side / 2, -side / 2, 0), Vec3f(side, 0, 0), Vec3f(0, side, 0));
    for (auto& uv : scene.object.mesh.uvs) uv = Vec2f(0.25f, 0.25f) + 0.5f * uv;
    QuadLight L;
    L.corner = Vec3f(0.3f, -0.25f, 0.8f);
    L.edge_u = Vec3f(0, 0.5f, 0);
    L.edge_v = Vec3f(0.4f, 0, 0);
    L.radiance = Vec3f(6, 5, 4);
    scene.lights.push_back(L);
    scene.environment.radiance = Vec3f(0.2f, 0.25f, 0.3f);
    return scene;
}

// A 2 x 2 GGX BTF whose texels differ in brightness, so the spatial lookup is checked as well.
Btf checker_ggx_btf() {
    Btf btf = make_ggx_btf(Vec3f(0.6f, 0.5f, 0.4f), 0.5f, DirectionSet::ubo81(), DirectionSet::ubo81(), 2);
    const float scale[4] = {1.0f, 0.5f, 0.25f, 0.75f};
    for (std::size_t s = 0; s < btf.texel_count(); ++s)
        for (std::size_t v = 0; v < btf.view_count(); ++v)
            for (std::size_t l = 0; l < btf.light_count(); ++l) btf.set_value(s, l, v, scale[s] * btf.value(s, l, v));
    return btf;
}

struct Difference {
    double rms = 0, mean = 0;  // relative RMS of a - b over b; relative difference of the means
};

Difference compare(const SurfaceLightField& a, const SurfaceLightField& b) {
    double se = 0, sr = 0, sa = 0, sb = 0;
    for (std::size_t t = 0; t < a.texel_count(); ++t) {
        if (!a.valid(t) || !b.valid(t)) continue;
        for (std::size_t d = 0; d < a.directions().size(); ++d) {
            if (a.directions().direction(d).z() < kMinViewCos) continue;
            const Vec3f x = a.radiance(t, d), y = b.radiance(t, d);
            se += (x - y).cast<double>().squaredNorm();
            sr += y.cast<double>().squaredNorm();
            sa += x.cast<double>().sum();
            sb += y.cast<double>().sum();
        }
    }
    return {std::sqrt(se / sr), std::abs(sa - sb) / sb};
}

TEST(ReferenceOutgoing, NaiveGenerationEqualsTheReferenceBakeWithoutSelfInterreflection) {
    const Scene scene = flat_quad_scene();
    const Btf btf = checker_ggx_btf();
    const float uv_scale = 2;  // each quarter of the quad's atlas square reads one BTF texel... twice over
    const DirectionSet views = DirectionSet::parabolic(4);

    BakeOptions in;
    in.width = in.height = kAtlasSize;
    in.directions = DirectionSet::hemicube(8);
    in.spp = kIncomingSpp;
    const SurfaceLightField li = bake_incoming(scene, in);
    ASSERT_GT(li.valid_count(), 0u);
    const SurfaceLightField generated = generate(li, btf, BasisSpec::naive(), views, {uv_scale});

    BakeOptions out = in;
    out.directions = views;
    out.spp = kReferenceSpp;
    const SurfaceLightField ref_a = bake_outgoing(scene, btf, uv_scale, out);
    out.seed = 2;
    const SurfaceLightField ref_b = bake_outgoing(scene, btf, uv_scale, out);
    ASSERT_EQ(ref_a.valid_count(), li.valid_count());

    const double sigma_ref = compare(ref_a, ref_b).rms / std::sqrt(2.0);
    const Difference d = compare(generated, ref_a);
    const double tolerance = kNoiseFactor * sigma_ref + kQuadratureAllowance;
    EXPECT_LT(d.rms, tolerance) << "sigma_ref " << sigma_ref;
    EXPECT_LT(d.mean, kMeanTolerance);
    // Not vacuous: the noise is small against the tolerance's scale, and the BTF texels differ.
    EXPECT_LT(sigma_ref, 0.05);
    RecordProperty("relative_rms", std::to_string(d.rms));
    RecordProperty("sigma_ref", std::to_string(sigma_ref));
}

TEST(ReferenceOutgoing, ALambertBtfMatchesTheAnalyticLambertBake) {
    // The same path tracer with the BTF route and with its own Lambert material: equal within
    // noise (the Lambert BTF holds exactly rho / pi cos theta_i, and cosine-weighted light
    // interpolation keeps it exact at every sampled direction, down to the horizon).
    const Scene scene = flat_quad_scene();
    const float albedo = 0.5f;
    const Btf btf = make_lambert_btf(Vec3f::Constant(albedo), DirectionSet::ubo81(), DirectionSet::ubo81());
    SurfaceMaterial m;
    m.diffuse = Vec3f::Constant(albedo);
    BakeOptions o;
    o.width = o.height = 8;
    o.directions = DirectionSet::parabolic(4);
    o.spp = kReferenceSpp;
    const SurfaceLightField a = bake_outgoing(scene, btf, 1, o);
    const SurfaceLightField b = bake_outgoing(scene, m, o);
    const Difference d = compare(a, b);
    EXPECT_LT(d.mean, kMeanTolerance + kQuadratureAllowance);
    EXPECT_LT(d.rms, 2 * kQuadratureAllowance + 0.05);
}

}  // namespace
}  // namespace slf
