// The SLF renderer: analytic radiance, GPU vs CPU reference, seams, filters and clear errors.
#include "gl_fixture.h"
#include "test_util.h"

#include "slf/compress/compressor.h"
#include "slf/core/image.h"
#include "slf/render/gpu_mesh.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/package_camera.h"
#include "slf/render/reference_renderer.h"
#include "slf/slf/synth.h"

#include <algorithm>
#include <cmath>

namespace slf {
namespace {

constexpr int kAtlas = 64;
constexpr int kImage = 160;
// GPU vs CPU reference: the same formulas; differences come from the rasteriser (edge pixels),
// hardware filter weight precision and float evaluation order.
constexpr double kGpuCpuMaxMeanRelative = 0.004;
constexpr double kGpuCpuP99Relative = 0.03;
// With an albedo detail atlas its own lookup adds to that (its level of detail from quad
// derivatives on the GPU, exact ones on the CPU; llvmpipe's filter weights on sRGB-decoded texels).
constexpr double kGpuCpuAlbedoFactor = 1.5;
// Against the analytic radiance: adds compression error (16 clusters x 4 components on 64 x 64),
// the 8 x 8 parabolic resampling of a glossy lobe and the faceted mesh.
constexpr double kAnalyticMeanRelative = 0.06;
constexpr double kAnalyticP90Relative = 0.15;
// Seams: radiance across chart and cluster borders varies no more than inside clusters.
constexpr double kSeamRatio = 2.0;

Mesh synth_mesh(const SynthObject& obj, int resolution = 24) {
    const TriangleMesh t = obj.make_mesh(resolution);
    Mesh m;
    m.positions = t.positions, m.normals = t.normals, m.uvs = t.uvs, m.triangles = t.triangles;
    return prepare_mesh_for_rendering(m, "synth mesh");
}

struct Fixture {
    SynthObject obj;
    CompressedSlf slfc;
    Mesh mesh;
};

const Fixture& fixture() {
    static const Fixture f = [] {
        Fixture x;
        const SurfaceLightField slf = x.obj.make_slf(kAtlas, kAtlas, DirectionSet::parabolic(8));
        CompressOptions o;
        o.fit.clusters = 16;
        o.fit.components = 4;
        o.fit.max_iterations = 10;
        x.slfc = compress(slf, o).compressed;
        x.mesh = synth_mesh(x.obj);
        return x;
    }();
    return f;
}

struct Stats {
    double mean = 0, p90 = 0, p99 = 0;
    std::size_t count = 0;
};

// Relative error |a - b| / (lum(b) + floor) over pixels both cover and whose 3 x 3 neighbours
// are covered too (away from silhouettes).
Stats compare(const RgbaImage& a, const RgbaImage& b, float floor_value = 0.02f) {
    std::vector<double> e;
    auto covered = [&](const RgbaImage& im, int x, int y) {
        return im.rgba[(static_cast<std::size_t>(y) * im.width + x) * 4 + 3] > 0.5f;
    };
    for (int y = 1; y + 1 < a.height; ++y)
        for (int x = 1; x + 1 < a.width; ++x) {
            bool ok = true;
            for (int dy = -1; dy <= 1 && ok; ++dy)
                for (int dx = -1; dx <= 1 && ok; ++dx) ok = covered(a, x + dx, y + dy) && covered(b, x + dx, y + dy);
            if (!ok) continue;
            const float* p = &a.rgba[(static_cast<std::size_t>(y) * a.width + x) * 4];
            const float* q = &b.rgba[(static_cast<std::size_t>(y) * b.width + x) * 4];
            const double ref = luminance({q[0], q[1], q[2]}) + floor_value;
            e.push_back((std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2])) / 3.0 / ref);
        }
    Stats s;
    s.count = e.size();
    if (e.empty()) return s;
    for (double v : e) s.mean += v / static_cast<double>(e.size());
    std::sort(e.begin(), e.end());
    s.p90 = e[e.size() * 9 / 10];
    s.p99 = e[e.size() * 99 / 100];
    return s;
}

// Exact radiance of the sphere point each pixel shows, towards the eye; alpha 0 where the view
// is grazing (near the silhouette) or the albedo checker changes within kEdgeTexels texels (the
// atlas cannot resolve that edge, and it is not what this test measures).
constexpr float kEdgeTexels = 1.5f;
constexpr float kCheckerJump = 0.1f;  // the checker changes albedo by ~0.5, the tint by < 0.02 per texel
RgbaImage analytic_truth(const Fixture& f, const Camera& cam) {
    RgbaImage truth = render_reference_with(f.mesh, cam, kImage, kImage, [&](const ShadePoint& sp) {
        const auto p = f.obj.surface_at(sp.uv);
        if (!p) return Vec3f(-1, -1, -1);
        const Vec3f d = p->frame.to_local((cam.eye - p->position).normalized());
        if (d.z() < 0.25f) return Vec3f(-1, -1, -1);
        const Vec3f a = f.obj.albedo(p->position);
        const float e = kEdgeTexels / kAtlas;
        for (const Vec2f& o :
             {Vec2f(e, 0), Vec2f(-e, 0), Vec2f(0, e), Vec2f(0, -e), Vec2f(e, e), Vec2f(-e, -e), Vec2f(e, -e), Vec2f(-e, e)}) {
            const auto q = f.obj.surface_at(sp.uv + o);
            if (q && (f.obj.albedo(q->position) - a).norm() > kCheckerJump) return Vec3f(-1, -1, -1);
        }
        return f.obj.radiance(*p, d);
    });
    for (std::size_t i = 0; i < truth.rgba.size() / 4; ++i)
        if (truth.rgba[i * 4] < 0) truth.rgba[i * 4 + 3] = 0;
    return truth;
}

void save_on_failure(const RgbaImage& img, const std::string& name) {
    if (::testing::Test::HasFailure()) write_rgba_exr(name + "_actual.exr", img, ExrPixelType::Float);
}

using Render = test::GlTest;

// GPU against the CPU reference for every filter of both shading spaces, on `slfc` and `mesh`.
// With `albedo` (a mip chain), the SLF is multiplied by that albedo detail atlas's ratio, in
// `albedo_mode`; with `diffuse` too (diffuse_at_levels), only its diffuse part is.
void expect_gpu_matches_cpu(const CompressedSlf& slfc, const Mesh& mesh, const std::string& name,
                            const std::vector<AlbedoAtlas>* albedo = nullptr, AlbedoDetail albedo_mode = AlbedoDetail::Full,
                            const AlbedoLevels* diffuse = nullptr) {
    SlfMaterial material(slfc, mesh, name);
    if (albedo) material.set_albedo_detail(*albedo, name, diffuse);
    GpuMesh gpu_mesh(mesh);
    OffscreenRenderer r(kImage, kImage);
    for (ShadingSpace shading : {ShadingSpace::Texel, ShadingSpace::Fragment})
        for (const Camera& cam : {Camera::orbit(30, 20, 3.2f), Camera::orbit(-120, -35, 9.0f)})
            for (SpatialFilter filter : {SpatialFilter::Nearest, SpatialFilter::Bilinear, SpatialFilter::Trilinear}) {
                SlfDrawSettings s;
                s.filter = filter;
                s.shading = shading;
                s.albedo = albedo_mode;
                material.settings() = s;
                r.render(gpu_mesh, material, cam);
                const RgbaImage gpu = r.read_hdr();
                const RgbaImage cpu = render_reference(mesh, slfc, cam, kImage, kImage, s, nullptr, albedo, diffuse);
                const Stats st = compare(gpu, cpu);
                const std::string what = name + " " + to_string(shading) + " " + to_string(filter) + " albedo " + to_string(albedo_mode) +
                                         (diffuse ? " (diffuse share)" : "");
                EXPECT_GT(st.count, 1000u) << what;
                // Level rounding of nearest/bilinear may flip where GPU quad derivatives and exact
                // derivatives straddle a level boundary: the 99th percentile allows for that.
                const double factor = (filter == SpatialFilter::Trilinear ? 1 : 3) * (albedo ? kGpuCpuAlbedoFactor : 1);
                EXPECT_LT(st.mean, kGpuCpuMaxMeanRelative * factor) << what;
                EXPECT_LT(st.p99, kGpuCpuP99Relative * factor) << what;
                save_on_failure(gpu, "gpu_" + name + "_" + to_string(shading) + "_" + to_string(filter));
                save_on_failure(cpu, "cpu_" + name + "_" + to_string(shading) + "_" + to_string(filter));
            }
}

TEST_F(Render, GpuMatchesCpuReferenceForEveryFilterAndShadingSpace) {
    const Fixture& f = fixture();
    expect_gpu_matches_cpu(f.slfc, f.mesh, "pot");
}

// A textured object: the filtered SLF times the detail ratio of a 4x finer albedo detail atlas
// (smooth bands a few detail texels wide, 8-bit sRGB, its own mip chain), in both albedo modes.
TEST_F(Render, GpuMatchesCpuReferenceWithAnAlbedoDetailAtlas) {
    const Fixture& f = fixture();
    AlbedoAtlas a;
    a.side = 4 * kAtlas;
    a.srgb_rgb.resize(static_cast<std::size_t>(a.side) * static_cast<std::size_t>(a.side) * 3);
    for (int y = 0; y < a.side; ++y)
        for (int x = 0; x < a.side; ++x) {
            const float u = static_cast<float>(x), v = static_cast<float>(y);
            const Vec3f c(0.5f + 0.4f * std::sin(u / 1.3f) * std::cos(v / 2.1f), 0.45f + 0.3f * std::sin((u + v) / 2.7f),
                          0.4f + 0.35f * std::cos(v / 1.7f));
            for (int ch = 0; ch < 3; ++ch)
                a.srgb_rgb[(static_cast<std::size_t>(y) * static_cast<std::size_t>(a.side) + static_cast<std::size_t>(x)) * 3 +
                           static_cast<std::size_t>(ch)] = encode_srgb8(c[ch]);
        }
    const std::vector<AlbedoAtlas> chain = albedo_mip_chain(a);
    ASSERT_EQ(chain.size(), 9u);  // 256 ... 1
    for (AlbedoDetail mode : {AlbedoDetail::Full, AlbedoDetail::None}) expect_gpu_matches_cpu(f.slfc, f.mesh, "albedo", &chain, mode);
    // With a diffuse share (smooth, 0.2 - 0.9 per channel, as a glossy texture's): the ratio scales
    // only that part of the filtered SLF, in both renderers alike.
    std::vector<Vec3f> share(static_cast<std::size_t>(kAtlas) * kAtlas);
    for (int y = 0; y < kAtlas; ++y)
        for (int x = 0; x < kAtlas; ++x)
            share[static_cast<std::size_t>(y) * kAtlas + static_cast<std::size_t>(x)] = Vec3f(
                0.55f + 0.35f * std::sin(x / 5.0f), 0.6f + 0.3f * std::cos(y / 7.0f), 0.5f + 0.3f * std::sin((x + y) / 9.0f));
    const AlbedoLevels diffuse = diffuse_at_levels(f.slfc, share);
    ASSERT_EQ(diffuse.size(), f.slfc.levels.size());
    for (AlbedoDetail mode : {AlbedoDetail::Full, AlbedoDetail::None})
        expect_gpu_matches_cpu(f.slfc, f.mesh, "albedo_share", &chain, mode, &diffuse);
    SlfMaterial m(f.slfc, f.mesh, "albedo");
    const std::uint64_t bytes = m.texture_bytes();
    m.set_albedo_detail(chain, "albedo");
    EXPECT_GT(m.albedo_bytes(), albedo_chain_gpu_bytes(chain));  // the chain and the A_lo levels
    EXPECT_EQ(m.texture_bytes(), bytes + m.albedo_bytes());
    AlbedoAtlas odd = a;
    odd.side = 3 * kAtlas;  // not the SLF atlas's side x a power of two
    odd.srgb_rgb.resize(static_cast<std::size_t>(odd.side) * static_cast<std::size_t>(odd.side) * 3);
    EXPECT_THROW(m.set_albedo_detail({odd}, "albedo"), Error);
    const AlbedoLevels short_levels(diffuse.begin(), diffuse.begin() + 1);
    EXPECT_THROW(m.set_albedo_detail(chain, "albedo", &short_levels), Error);  // not the SLF's levels
    const std::uint64_t without_share = m.albedo_bytes();
    m.set_albedo_detail(chain, "albedo", &diffuse);
    EXPECT_GT(m.albedo_bytes(), without_share);  // the diffuse radiance's levels too
}

// The detail applied to the diffuse part only (apply_albedo_detail), on the demo floor's case: a
// dark (0.025) and a bright (0.55) checker square under irradiance pi (diffuse radiance = albedo)
// with a gloss of 0.04 the same on both, a pixel on the dark side of an edge whose filtered texels
// mix the two squares half and half.
TEST(AlbedoDetail, ScalesOnlyTheDiffusePart) {
    const Vec3f dark = Vec3f::Constant(0.025f), bright = Vec3f::Constant(0.55f), gloss = Vec3f::Constant(0.04f);
    const Vec3f filtered_albedo = 0.5f * (dark + bright);
    const Vec3f filtered_radiance = filtered_albedo + gloss, filtered_diffuse = filtered_albedo;
    const Vec3f ratio = dark.cwiseQuotient(filtered_albedo);  // A_hi at the pixel over filtered A_lo
    // The ratio over the whole SLF darkens the gloss with the albedo (the demo floor's dark rims).
    const Vec3f whole = apply_albedo_detail(filtered_radiance, ratio, nullptr);
    EXPECT_LT(whole.x(), 0.6f * (dark + gloss).x());
    // Over the diffuse part only: the dark square's radiance exactly (piecewise constant light).
    const Vec3f split = apply_albedo_detail(filtered_radiance, ratio, &filtered_diffuse);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(split[c], (dark + gloss)[c], 1e-6f);
    const Vec3f bright_side = apply_albedo_detail(filtered_radiance, bright.cwiseQuotient(filtered_albedo), &filtered_diffuse);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(bright_side[c], (bright + gloss)[c], 1e-6f);
    // No diffuse part: the SLF as filtered; a diffuse part above the radiance (noise, filtering)
    // is capped at it: the ratio over the whole, never negative.
    const Vec3f none = Vec3f::Zero(), above = 2 * filtered_radiance;
    EXPECT_EQ(apply_albedo_detail(filtered_radiance, ratio, &none), filtered_radiance);
    const Vec3f capped = apply_albedo_detail(filtered_radiance, ratio, &above);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(capped[c], whole[c], 1e-6f);
    const Vec3f zero_ratio = apply_albedo_detail(filtered_radiance, Vec3f::Zero(), &above);
    EXPECT_GE(zero_ratio.minCoeff(), 0.0f);
}

// A 48 x 40 atlas: its level sizes (ceil halving) are not GL's, so texel shading uses the packed
// radiance atlas and the shader's own level selection instead of a GL mip chain.
TEST_F(Render, GpuMatchesCpuReferenceOnANonPowerOfTwoAtlas) {
    const Fixture& f = fixture();
    const SurfaceLightField slf = f.obj.make_slf(48, 40, DirectionSet::parabolic(8));
    CompressOptions o;
    o.fit.clusters = 8;
    o.fit.components = 3;
    o.fit.max_iterations = 6;
    const CompressedSlf slfc = compress(slf, o).compressed;
    ASSERT_EQ(slfc.levels[3].width, 6);
    ASSERT_EQ(slfc.levels[3].height, 5);
    ASSERT_EQ(slfc.levels[4].height, 3);  // GL's level 4 would be 2 high
    expect_gpu_matches_cpu(slfc, f.mesh, "npot");
}

// Block-compressed weights (BC4, BC5) sampled by the shaders: the GPU decodes the blocks, the CPU
// reference their decoded codes. On the 48 x 40 atlas the levels' sizes are not multiples of 4:
// the packed atlas starts every level on a block.
TEST_F(Render, GpuMatchesCpuReferenceWithBlockWeights) {
    const Fixture& f = fixture();
    const SurfaceLightField slf = f.obj.make_slf(48, 40, DirectionSet::parabolic(8));
    for (WeightEncoding enc : {WeightEncoding::Bc4, WeightEncoding::Bc5}) {
        CompressOptions o;
        o.fit.clusters = 8;
        o.fit.components = 3;
        o.fit.max_iterations = 6;
        o.encoding = enc;
        const CompressedSlf slfc = compress(slf, o).compressed;
        const LevelPacking packing = pack_levels(slfc);
        for (std::size_t l = 0; l < slfc.levels.size(); ++l) {
            EXPECT_EQ(packing.origin[l][0] % 4, 0);
            EXPECT_EQ(packing.origin[l][1] % 4, 0);
        }
        expect_gpu_matches_cpu(slfc, f.mesh, to_string(enc));
    }
}

// Cluster blocks (one cluster index per 4 x 4 block, SLF_CLUSTER_SHIFT 2) with HALF bases
// (RGBA16F), with BC4 and HALF weights: the shaders read each texel's cluster from the block
// texture at p >> 2, the CPU reference from the level's per-texel clusters (equal on every block).
// HALF bases: the GPU rounds the bases with the ranges folded in (mean + sum_k lo_k B_k and
// (hi_k - lo_k) B_k) to HALF once more, relative 2^-11 of each term, well inside the tolerance.
TEST_F(Render, GpuMatchesCpuReferenceWithClusterBlocks) {
    const Fixture& f = fixture();
    const SurfaceLightField slf = f.obj.make_slf(48, 40, DirectionSet::parabolic(8));
    for (WeightEncoding enc : {WeightEncoding::Bc4, WeightEncoding::Half}) {
        CompressOptions o;
        o.fit.clusters = 8;
        o.fit.components = 3;
        o.fit.max_iterations = 6;
        o.encoding = enc;
        o.cluster_block = 4;
        o.half_bases = true;
        const CompressedSlf slfc = compress(slf, o).compressed;
        const LevelPacking packing = pack_levels(slfc);
        for (std::size_t l = 0; l < slfc.levels.size(); ++l) {
            EXPECT_EQ(packing.origin[l][0] % 4, 0);
            EXPECT_EQ(packing.origin[l][1] % 4, 0);
        }
        const SlfTextureArrays a = slf_texture_arrays(slfc, packing, is_block_encoding(enc));
        ASSERT_EQ(a.cluster_block, 4);
        EXPECT_EQ(a.block_clusters.size(), a.clusters.size() / 16);
        expect_gpu_matches_cpu(slfc, f.mesh, "cluster_blocks_" + to_string(enc));
    }
}

// The two shading spaces differ in the local view direction at which each texel is evaluated:
// texel shading takes the direction from the texel's own surface point in the texel's own frame
// (an exact sample of the SLF, then interpolated), fragment shading the fragment's direction in
// the fragment's frame. On this 64^2 cube-sphere atlas the normal turns by about 0.07 rad per
// texel (90 degrees over ~21 texels), so the two directions differ by up to ~0.035 rad, an
// eighth of a texel of the 8 x 8 parabolic map (~0.25 rad): a few percent of a glossy lobe's
// radiance at the worst pixels, far less on average. Plus the HALF radiance atlas (2^-11).
constexpr double kTexelVsFragmentMeanRelative = 0.004;
constexpr double kTexelVsFragmentP99Relative = 0.05;
TEST_F(Render, TexelAndFragmentShadingAgree) {
    const Fixture& f = fixture();
    SlfMaterial material(f.slfc, f.mesh, "fixture");
    GpuMesh gpu_mesh(f.mesh);
    OffscreenRenderer r(kImage, kImage);
    for (const Camera& cam : {Camera::orbit(30, 20, 2.2f), Camera::orbit(200, -10, 6.0f)})
        for (SpatialFilter filter : {SpatialFilter::Bilinear, SpatialFilter::Trilinear}) {
            material.settings().filter = filter;
            material.settings().shading = ShadingSpace::Texel;
            r.render(gpu_mesh, material, cam);
            const RgbaImage texel = r.read_hdr();
            material.settings().shading = ShadingSpace::Fragment;
            r.render(gpu_mesh, material, cam);
            const RgbaImage fragment = r.read_hdr();
            const Stats st = compare(texel, fragment);
            EXPECT_GT(st.count, 1000u);
            EXPECT_LT(st.mean, kTexelVsFragmentMeanRelative) << to_string(filter);
            EXPECT_LT(st.p99, kTexelVsFragmentP99Relative) << to_string(filter);
            RecordProperty("texel_vs_fragment_mean_" + to_string(filter), std::to_string(st.mean));
            RecordProperty("texel_vs_fragment_p99_" + to_string(filter), std::to_string(st.p99));
        }
}

TEST_F(Render, MatchesAnalyticRadianceAwayFromSilhouettes) {
    const Fixture& f = fixture();
    SlfMaterial material(f.slfc, f.mesh, "fixture");
    material.settings().filter = SpatialFilter::Bilinear;
    GpuMesh gpu_mesh(f.mesh);
    OffscreenRenderer r(kImage, kImage);
    const Camera cam = Camera::orbit(40, 25, 3.0f);
    const RgbaImage masked = analytic_truth(f, cam);
    for (ShadingSpace shading : {ShadingSpace::Texel, ShadingSpace::Fragment}) {
        material.settings().shading = shading;
        r.render(gpu_mesh, material, cam);
        const RgbaImage gpu = r.read_hdr();
        const Stats st = compare(gpu, masked);
        EXPECT_GT(st.count, 5000u);
        EXPECT_LT(st.mean, kAnalyticMeanRelative) << to_string(shading);
        EXPECT_LT(st.p90, kAnalyticP90Relative) << to_string(shading);
        RecordProperty("analytic_mean_" + to_string(shading), std::to_string(st.mean));
        RecordProperty("analytic_p90_" + to_string(shading), std::to_string(st.p90));
        save_on_failure(gpu, "analytic_gpu_" + to_string(shading));
    }
}

// The surface's own emission is not in its SLF: the material adds it to every radiance pixel.
TEST_F(Render, EmissionIsAddedToTheReflectedRadiance) {
    const Fixture& f = fixture();
    SlfMaterial material(f.slfc, f.mesh, "fixture");
    GpuMesh gpu_mesh(f.mesh);
    OffscreenRenderer r(kImage, kImage);
    const Camera cam = Camera::orbit(40, 25, 3.0f);
    const Vec3f emission(0.5f, 0.25f, 2.0f);
    for (ShadingSpace shading : {ShadingSpace::Texel, ShadingSpace::Fragment}) {
        material.settings().shading = shading;
        material.set_emission(Vec3f::Zero());
        r.render(gpu_mesh, material, cam);
        const RgbaImage plain = r.read_hdr();
        material.set_emission(emission);
        r.render(gpu_mesh, material, cam);
        const RgbaImage lit = r.read_hdr();
        std::size_t covered = 0;
        for (std::size_t i = 0; i < plain.rgba.size() / 4; ++i) {
            if (plain.rgba[4 * i + 3] <= 0) continue;  // background
            ++covered;
            // The HDR target is HALF: a sum of two halves rounds to 2^-11 of it.
            for (int c = 0; c < 3; ++c)
                ASSERT_NEAR(lit.rgba[4 * i + c] - plain.rgba[4 * i + c], emission[c], 2e-3f * (1 + lit.rgba[4 * i + c]))
                    << to_string(shading) << " pixel " << i;
        }
        EXPECT_GT(covered, 1000u);
    }
}

// Seam metric: mean error against the analytic radiance of horizontally adjacent pixel pairs whose
// uvs fall in different charts or clusters, over the same for pairs inside one cluster and chart.
TEST_F(Render, NoSeamsAcrossClusterAndChartBorders) {
    const Fixture& f = fixture();
    SlfMaterial material(f.slfc, f.mesh, "fixture");
    GpuMesh gpu_mesh(f.mesh);
    OffscreenRenderer r(kImage, kImage);
    const Camera cam = Camera::orbit(45, 35.26f, 2.6f);  // looks at a cube corner: three charts meet
    const RgbaImage uv_image = render_reference_with(f.mesh, cam, kImage, kImage, [&](const ShadePoint& sp) {
        const auto p = f.obj.surface_at(sp.uv);
        const int x = std::clamp(static_cast<int>(sp.uv.x() * kAtlas), 0, kAtlas - 1);
        const int y = std::clamp(static_cast<int>(sp.uv.y() * kAtlas), 0, kAtlas - 1);
        const float cluster = static_cast<float>(f.slfc.levels[0].cluster[static_cast<std::size_t>(y) * kAtlas + x]);
        return Vec3f(p ? static_cast<float>(p->chart) : -1.0f, cluster, 0);
    });
    const RgbaImage truth = analytic_truth(f, cam);
    for (ShadingSpace shading : {ShadingSpace::Texel, ShadingSpace::Fragment})
        for (SpatialFilter filter : {SpatialFilter::Bilinear, SpatialFilter::Trilinear}) {
            material.settings().filter = filter;
            material.settings().shading = shading;
            const std::string what = to_string(shading) + "_" + to_string(filter);
            r.render(gpu_mesh, material, cam);
            const RgbaImage img = r.read_hdr();
            double across = 0, inside = 0;
            std::size_t n_across = 0, n_inside = 0;
            auto error = [&](std::size_t i) {
                const double ref = luminance({truth.rgba[i * 4], truth.rgba[i * 4 + 1], truth.rgba[i * 4 + 2]}) + 0.02;
                double d = 0;
                for (int c = 0; c < 3; ++c) d += std::abs(img.rgba[i * 4 + c] - truth.rgba[i * 4 + c]);
                return d / 3.0 / ref;
            };
            for (int y = 0; y < kImage; ++y)
                for (int x = 0; x + 1 < kImage; ++x) {
                    const std::size_t a = static_cast<std::size_t>(y) * kImage + x, b = a + 1;
                    if (uv_image.rgba[a * 4 + 3] < 0.5f || uv_image.rgba[b * 4 + 3] < 0.5f) continue;
                    if (truth.rgba[a * 4 + 3] < 0.5f || truth.rgba[b * 4 + 3] < 0.5f) continue;
                    const bool border = uv_image.rgba[a * 4] != uv_image.rgba[b * 4] ||
                                        uv_image.rgba[a * 4 + 1] != uv_image.rgba[b * 4 + 1];
                    const double e = 0.5 * (error(a) + error(b));
                    (border ? across : inside) += e;
                    ++(border ? n_across : n_inside);
                }
            ASSERT_GT(n_across, 20u);
            ASSERT_GT(n_inside, 1000u);
            // Seams would show as extra error where the chart or cluster changes.
            const double ratio = (across / static_cast<double>(n_across)) / (inside / static_cast<double>(n_inside));
            EXPECT_LT(ratio, kSeamRatio) << what << ": " << n_across << " border pairs";
            RecordProperty("seam_ratio_" + what, std::to_string(ratio));
            save_on_failure(img, "seams_" + what);
        }
}

TEST_F(Render, DebugViewsAndMsaaRender) {
    const Fixture& f = fixture();
    SlfMaterial material(f.slfc, f.mesh, "fixture");
    GpuMesh gpu_mesh(f.mesh);
    OffscreenRenderer r(96, 64, 4);
    for (DebugView v : {DebugView::Clusters, DebugView::Levels}) {
        material.settings().view = v;
        r.render(gpu_mesh, material, Camera::orbit(10, 10, 3.5f));
        const RgbaImage img = r.read_hdr();
        std::size_t lit = 0;
        for (std::size_t i = 0; i < img.rgba.size() / 4; ++i)
            lit += img.rgba[i * 4 + 3] > 0.5f && img.rgba[i * 4] + img.rgba[i * 4 + 1] + img.rgba[i * 4 + 2] > 0.05f;
        EXPECT_GT(lit, 1000u) << to_string(v);
    }
    const Image8 png = r.tone_mapped({});
    EXPECT_EQ(png.width(), 96);
    context().check_errors("debug views");
}

TEST_F(Render, DiffuseBaselineShowsItsTexture) {
    const Fixture& f = fixture();
    DiffuseMaterial diffuse(normal_view_texture(f.slfc));
    GpuMesh gpu_mesh(f.mesh);
    OffscreenRenderer r(kImage, kImage);
    r.render(gpu_mesh, diffuse, Camera::orbit(0, 0, 3.0f));
    const RgbaImage img = r.read_hdr();
    const float* centre = &img.rgba[(static_cast<std::size_t>(kImage / 2) * kImage + kImage / 2) * 4];
    EXPECT_GT(centre[0] + centre[1] + centre[2], 0.01f);
    EXPECT_EQ(centre[3], 1.0f);
}

TEST(RenderErrors, MeshWithoutUvsAndAtlasThatDoesNotFit) {
    Mesh m = make_quad_mesh(Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0));
    m.uvs.clear();
    m.tangents.clear();
    try {
        prepare_mesh_for_rendering(m, "plane.obj");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("plane.obj"), std::string::npos);
        EXPECT_NE(std::string(e.what()).find("uv"), std::string::npos);
    }
    const Fixture& f = fixture();
    EXPECT_NO_THROW(check_atlas_fits(f.mesh, f.slfc, "synth.slfc"));
    // The synth atlas has gutters between its 3 x 2 charts: a quad over the whole atlas falls on
    // invalid texels there.
    Mesh quad = prepare_mesh_for_rendering(make_quad_mesh(Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)), "quad");
    for (auto& uv : quad.uvs) uv = Vec2f(uv.x(), 0.5f + (uv.y() - 0.5f) * 0.01f);  // the gutter band between chart rows
    EXPECT_THROW(check_atlas_fits(quad, f.slfc, "synth.slfc"), Error);
    Mesh outside = quad;
    for (auto& uv : outside.uvs) uv *= 2.0f;
    try {
        check_atlas_fits(outside, f.slfc, "synth.slfc");
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("[0, 1]"), std::string::npos) << e.what();
    }
}

// Two quads over the same uv square: no texel geometry. Fragment shading still draws the mesh;
// texel shading is a clear error.
TEST_F(Render, TexelShadingOfOverlappingChartsIsAClearError) {
    const Fixture& f = fixture();
    Mesh a = make_quad_mesh(Vec3f(-1, -1, 0), Vec3f(2, 0, 0), Vec3f(0, 2, 0));
    const Mesh b = make_quad_mesh(Vec3f(-1, -1, 0.5f), Vec3f(2, 0, 0), Vec3f(0, 2, 0));
    const std::uint32_t base = static_cast<std::uint32_t>(a.positions.size());
    a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
    a.normals.insert(a.normals.end(), b.normals.begin(), b.normals.end());
    a.uvs.insert(a.uvs.end(), b.uvs.begin(), b.uvs.end());
    a.tangents.clear();
    for (auto t : b.triangles) a.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
    const Mesh mesh = prepare_mesh_for_rendering(a, "overlap.obj");
    SlfMaterial material(f.slfc, mesh, "overlap.slfc");
    GpuMesh gpu_mesh(mesh);
    OffscreenRenderer r(64, 64);
    material.settings().shading = ShadingSpace::Fragment;
    EXPECT_NO_THROW(r.render(gpu_mesh, material, Camera::orbit(0, 60, 4.0f)));
    material.settings().shading = ShadingSpace::Texel;
    try {
        r.render(gpu_mesh, material, Camera::orbit(0, 60, 4.0f));
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("overlap.slfc"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("overlap"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("--shading fragment"), std::string::npos) << e.what();
    }
    context().check_errors("overlap");
}

// Texel geometry of a flat quad whose uvs cover the left 5/8 of a 16 x 16 atlas: positions
// are affine in uv, so every level's texel centre (the mean of its level-0 texel centres)
// lies exactly where the quad maps it; texels more than kTexelGeometryRings past the chart stay
// undefined; the frame is the quad's.
// Any size: a 400 m scene seen from 500 m is inside the clip planes; a small one keeps the defaults.
TEST(PackageCamera, ClipPlanesHoldTheWholeScene) {
    Camera far = Camera::orbit(30, 35, 500);
    fit_clip_planes(far, Vec3f(-200, -200, -10), Vec3f(200, 200, 10));
    const float radius = 0.5f * Vec3f(400, 400, 20).norm();
    EXPECT_GE(far.far_plane, 500 + radius);
    EXPECT_NEAR(far.near_plane, far.far_plane * 1e-5f, 1e-6f);
    Camera near = Camera::orbit(30, 20, 3);
    fit_clip_planes(near, Vec3f(-1, -1, 0), Vec3f(1, 1, 2));
    EXPECT_EQ(near.far_plane, 100.0f);
    EXPECT_EQ(near.near_plane, 0.01f);
}

TEST(TexelGeometry, FlatQuadLevelsAreExactAndTheGutterIsBounded) {
    Mesh quad = make_quad_mesh(Vec3f(1, 2, 3), Vec3f(2, 0, 0), Vec3f(0, 0, 1));
    constexpr float kU = 10.0f / 16.0f;
    for (auto& uv : quad.uvs) uv.x() *= kU;
    quad = prepare_mesh_for_rendering(quad, "quad");
    CompressedSlf slfc;
    slfc.atlas_width = slfc.atlas_height = 16;
    for (int side = 16; side >= 1; side /= 2) {
        CompressedLevel lv;
        lv.width = lv.height = side;
        slfc.levels.push_back(lv);
    }
    const TexelGeometry g = compute_texel_geometry(quad, slfc, "quad");
    ASSERT_EQ(g.packing.width, 24);
    ASSERT_EQ(g.packing.height, 16);
    const Vec3f n = quad.normals[0].normalized();
    for (std::size_t l = 0; l < slfc.levels.size(); ++l) {
        const int side = slfc.levels[l].width;
        const float texel = static_cast<float>(1 << l) / 16.0f;  // uv per level-l texel
        for (int y = 0; y < side; ++y)
            for (int x = 0; x < side; ++x) {
                const int px = g.packing.origin[l][0] + x, py = g.packing.origin[l][1] + y;
                // Level-0 texel centres on the quad: x < 10 (centre u = (x + 0.5) / 16 < 10/16).
                const int first = x << l, last = std::min(((x + 1) << l) - 1, 9);
                if (first <= 9) {
                    ASSERT_TRUE(g.defined(px, py)) << l << " " << x << " " << y;
                    const float u = 0.5f * static_cast<float>(first + last + 1) / 16.0f / kU;  // of the quad's [0, 1]
                    const float v = (static_cast<float>(y) + 0.5f) * texel;
                    const Vec3f expected = Vec3f(1, 2, 3) + u * Vec3f(2, 0, 0) + v * Vec3f(0, 0, 1);
                    EXPECT_LT((g.position_at(px, py) - expected).norm(), 1e-5f) << l << " " << x << " " << y;
                    EXPECT_LT((g.frame_at(px, py).n - n).norm(), 1e-5f);
                } else if (x - (9 >> l) > kTexelGeometryRings) {
                    EXPECT_FALSE(g.defined(px, py)) << l << " " << x << " " << y;
                } else {
                    EXPECT_TRUE(g.defined(px, py)) << "gutter " << l << " " << x << " " << y;
                }
            }
    }
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

TEST(BoxDownsample, IsTheMeanOfEachBlock) {
    RgbaImage in;
    in.width = 6, in.height = 4;
    in.rgba.resize(6 * 4 * 4);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 6; ++x)
            for (int c = 0; c < 4; ++c) in.rgba[(static_cast<std::size_t>(y) * 6 + x) * 4 + c] = static_cast<float>(x + 10 * y + 100 * c);
    const RgbaImage out = box_downsample(in, 2);
    ASSERT_EQ(out.width, 3);
    ASSERT_EQ(out.height, 2);
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 3; ++x)
            for (int c = 0; c < 4; ++c)  // the block's x: 2x + 0.5 on average, its y: 2y + 0.5
                EXPECT_FLOAT_EQ(out.rgba[(static_cast<std::size_t>(y) * 3 + x) * 4 + c], 2 * x + 0.5f + 10 * (2 * y + 0.5f) + 100 * c);
    const RgbaImage same = box_downsample(in, 1);
    EXPECT_EQ(same.rgba, in.rgba);
}

}  // namespace
}  // namespace slf
