#include "slf/slf/exr_io.h"
#include "slf/slf/synth.h"
#include "test_util.h"

#include <fstream>

namespace slf {
namespace {

// Float round-off on unit vectors.
constexpr float kEps = 1e-5f;

TEST(Synth, StoredRadianceIsTheAnalyticValue) {
    SynthObject object;
    DirectionSet set = DirectionSet::parabolic(8);
    SurfaceLightField slf = object.make_slf(48, 48, set);
    size_t valid = 0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 48; ++x) {
            size_t t = slf.texel_index(x, y);
            auto p = object.surface_at(Vec2f((x + 0.5f) / 48, (y + 0.5f) / 48));
            ASSERT_EQ(slf.valid(t), p.has_value());
            if (!p) continue;
            ++valid;
            for (size_t d = 0; d < set.size(); ++d) ASSERT_EQ(slf.radiance(t, d), object.radiance(*p, set.direction(d)));
        }
    // Charts cover (1 - 2 gutter)^2 of the atlas.
    double expected = (1 - 2 * SynthObject::kGutter) * (1 - 2 * SynthObject::kGutter);
    EXPECT_NEAR(double(valid) / (48 * 48), expected, 0.05);
}

TEST(Synth, RadianceHasTheClosedFormInSimpleCases) {
    SynthObject object;
    // A point whose normal faces away from every light sees only the ambient term.
    for (int chart = 0; chart < 6; ++chart)
        for (float a : {0.1f, 0.5f, 0.9f})
            for (float b : {0.2f, 0.7f}) {
                float u0 = (chart % 3 + SynthObject::kGutter) / 3, v0 = (chart / 3 + SynthObject::kGutter) / 2;
                float du = (1 - 2 * SynthObject::kGutter) / 3, dv = (1 - 2 * SynthObject::kGutter) / 2;
                auto p = object.surface_at(Vec2f(u0 + a * du, v0 + b * dv));
                ASSERT_TRUE(p);
                EXPECT_EQ(p->chart, chart);
                EXPECT_NEAR(p->position.norm(), 1, kEps);
                EXPECT_NEAR((p->frame.n - p->position).norm(), 0, kEps);  // sphere: normal = position
                bool lit = false;
                for (const auto& l : object.lights()) lit |= p->frame.n.dot(l.direction) > 0;
                Vec3f lo = object.radiance(*p, Vec3f(0, 0, 1));
                if (!lit) {
                    EXPECT_NEAR((lo - object.albedo(p->position).cwiseProduct(object.ambient())).norm(), 0, 1e-6f);
                }
                Vec3f lambert = object.albedo(p->position).cwiseProduct(object.ambient());
                for (const auto& l : object.lights())
                    lambert += object.albedo(p->position) / kPi * std::max(0.0f, p->frame.n.dot(l.direction)) * l.irradiance.x();
                EXPECT_GE(lo.x(), lambert.x() - 1e-5f);  // specular adds, never subtracts
            }
    EXPECT_FALSE(object.surface_at(Vec2f(0.001f, 0.001f)));  // gutter
}

TEST(Synth, MeshUvsMapToTheSurfaceAndWindOutwards) {
    SynthObject object;
    TriangleMesh mesh = object.make_mesh(6);
    EXPECT_EQ(mesh.triangles.size(), 6u * 6 * 6 * 2);
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        auto p = object.surface_at(mesh.uvs[i]);
        ASSERT_TRUE(p) << i;
        EXPECT_NEAR((p->position - mesh.positions[i]).norm(), 0, 1e-4f);
    }
    for (const auto& tri : mesh.triangles) {
        Vec3f a = mesh.positions[tri[0]], b = mesh.positions[tri[1]], c = mesh.positions[tri[2]];
        EXPECT_GT((b - a).cross(c - a).dot(a + b + c), 0);  // counter-clockwise seen from outside
        // The tangent (+u on the atlas) agrees with the analytic frame's t.
        Vec2f ta = mesh.uvs[tri[0]], tb = mesh.uvs[tri[1]], tc = mesh.uvs[tri[2]];
        Eigen::Matrix2f duv;
        duv << tb.x() - ta.x(), tc.x() - ta.x(), tb.y() - ta.y(), tc.y() - ta.y();
        Eigen::Matrix<float, 3, 2> dp;
        dp << b - a, c - a;
        Vec3f dpdu = (dp * duv.inverse()).col(0);
        auto p = object.surface_at((ta + tb + tc) / 3);
        EXPECT_GT(dpdu.normalized().dot(p->frame.t), 0.95f);
    }
    auto dir = test::scratch_dir();
    write_obj(dir / "m.obj", mesh);
    std::ifstream in(dir / "m.obj");
    int v = 0, vt = 0, f = 0;
    for (std::string line; std::getline(in, line);) {
        v += line.rfind("v ", 0) == 0;
        vt += line.rfind("vt ", 0) == 0;
        f += line.rfind("f ", 0) == 0;
    }
    EXPECT_EQ(v, int(mesh.positions.size()));
    EXPECT_EQ(vt, int(mesh.uvs.size()));
    EXPECT_EQ(f, int(mesh.triangles.size()));
}

}  // namespace
}  // namespace slf
