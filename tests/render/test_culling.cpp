// Culling: closed-mesh detection and back faces, and the texel pass that shades only the atlas
// tiles a view can read (its image must equal the image of the unculled pass).
#include "gl_fixture.h"

#include "slf/compress/compressor.h"
#include "slf/render/face_culling.h"
#include "slf/render/gpu_mesh.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/texel_tiles.h"
#include "slf/slf/synth.h"

#include <cstring>

namespace slf {
namespace {

constexpr int kAtlas = 128;
constexpr int kImage = 192;
// A radiance no texel pass writes: a fragment that reads an unshaded texel changes the image.
constexpr float kPoison = 1.0e4f;

Mesh sphere_mesh(int resolution = 24) {
    const TriangleMesh t = SynthObject().make_mesh(resolution);
    Mesh m;
    m.positions = t.positions, m.normals = t.normals, m.uvs = t.uvs, m.triangles = t.triangles;
    return prepare_mesh_for_rendering(m, "sphere");
}

// The sphere without its first chart's triangles: an open shell seen inside through the hole.
Mesh open_sphere_mesh() {
    Mesh m = sphere_mesh();
    m.triangles.erase(m.triangles.begin(), m.triangles.begin() + static_cast<std::ptrdiff_t>(m.triangles.size() / 6));
    return m;
}

const CompressedSlf& sphere_slfc() {
    static const CompressedSlf c = [] {
        const SurfaceLightField slf = SynthObject().make_slf(kAtlas, kAtlas, DirectionSet::parabolic(8));
        CompressOptions o;
        o.fit.clusters = 16;
        o.fit.components = 4;
        o.fit.max_iterations = 6;
        return compress(slf, o).compressed;
    }();
    return c;
}

std::size_t differing_pixels(const RgbaImage& a, const RgbaImage& b) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.rgba.size() / 4; ++i) n += std::memcmp(&a.rgba[i * 4], &b.rgba[i * 4], 4 * sizeof(float)) != 0;
    return n;
}

std::size_t covered_pixels(const RgbaImage& a) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.rgba.size() / 4; ++i) n += a.rgba[i * 4 + 3] > 0.5f;
    return n;
}

TEST(FaceCulling, ClosedMeshesAreDetectedAcrossChartSeams) {
    const Mesh sphere = sphere_mesh();
    EXPECT_TRUE(is_closed_mesh(sphere));  // 6 charts: vertices split along every seam
    EXPECT_FALSE(is_closed_mesh(open_sphere_mesh()));
    Mesh one_missing = sphere;
    one_missing.triangles.pop_back();
    EXPECT_FALSE(is_closed_mesh(one_missing));
    Mesh flipped = sphere;
    std::swap(flipped.triangles[100][1], flipped.triangles[100][2]);
    EXPECT_FALSE(is_closed_mesh(flipped));  // inconsistent orientation
    Mesh doubled = sphere;
    doubled.append(sphere);
    EXPECT_FALSE(is_closed_mesh(doubled));  // every edge used by four triangles
    EXPECT_FALSE(is_closed_mesh(make_quad_mesh(Vec3f::Zero(), Vec3f::UnitX(), Vec3f::UnitY())));
    Mesh room;
    for (const NamedMesh& f : make_box_faces(Vec3f(-1, -2, 0), Vec3f(3, 2, 2.5f), true)) room.append(f.mesh);
    EXPECT_TRUE(is_closed_mesh(room));  // closed, facing inwards
    Mesh room_with_a_door;
    for (const NamedMesh& f : make_box_faces(Vec3f(-1, -2, 0), Vec3f(3, 2, 2.5f), true))
        if (f.name != "+x") room_with_a_door.append(f.mesh);
    EXPECT_FALSE(is_closed_mesh(room_with_a_door));
    EXPECT_TRUE(culls_back_faces(room_with_a_door, FaceCulling::Back));
    EXPECT_FALSE(culls_back_faces(sphere, FaceCulling::None));
    EXPECT_TRUE(culls_back_faces(sphere, FaceCulling::Auto));
}

using Culling = test::GlTest;

TEST_F(Culling, BackFacesOfClosedMeshesOnlyAreCulled) {
    const Mesh sphere = sphere_mesh();
    const Mesh quad = prepare_mesh_for_rendering(make_quad_mesh(Vec3f(-1, -1, 0), Vec3f(2, 0, 0), Vec3f(0, 2, 0)), "quad");
    const GpuMesh culled(sphere), unculled(sphere, FaceCulling::None), quad_gpu(quad);
    EXPECT_TRUE(culled.culls_back_faces());
    EXPECT_FALSE(unculled.culls_back_faces());
    EXPECT_FALSE(quad_gpu.culls_back_faces());
    RgbaImage white;
    white.width = white.height = 4;
    white.rgba.assign(4 * 4 * 4, 1.0f);
    const DiffuseMaterial diffuse(white);
    OffscreenRenderer r(kImage, kImage);
    // Outside the closed sphere: culling changes no pixel (front faces hide every back face).
    for (const Camera& cam : {Camera::orbit(30, 20, 3.0f), Camera::orbit(-100, -50, 1.6f)}) {
        r.render(culled, diffuse, cam);
        const RgbaImage a = r.read_hdr();
        r.render(unculled, diffuse, cam);
        const RgbaImage b = r.read_hdr();
        EXPECT_GT(covered_pixels(a), 1000u);
        EXPECT_EQ(differing_pixels(a, b), 0u);
    }
    // Inside it only back faces face the eye: culled, nothing; unculled, everything.
    const Camera inside = Camera::look_at(Vec3f(0.1f, 0.05f, 0.0f), Vec3f(1, 0.2f, 0.1f));
    r.render(culled, diffuse, inside);
    EXPECT_EQ(covered_pixels(r.read_hdr()), 0u);
    r.render(unculled, diffuse, inside);
    EXPECT_EQ(covered_pixels(r.read_hdr()), static_cast<std::size_t>(kImage) * kImage);
    // An open quad shows from both sides.
    for (float z : {2.0f, -2.0f}) {
        r.render(quad_gpu, diffuse, Camera::look_at(Vec3f(0.1f, 0.2f, z), Vec3f::Zero()));
        EXPECT_GT(covered_pixels(r.read_hdr()), 1000u) << "eye at z = " << z;
    }
    context().check_errors("back faces");
}

// Culled texel pass (poisoned atlas: only what this frame shades is valid) against the unculled
// pass, bit for bit, for every filter and views around, close to, far from and inside the mesh.
void expect_culling_keeps_the_image(const Mesh& mesh, const std::vector<Camera>& cameras, const std::string& name,
                                    std::size_t& culled_tiles) {
    const CompressedSlf& slfc = sphere_slfc();
    SlfMaterial full(slfc, mesh, name), culled(slfc, mesh, name);
    full.settings().cull_texels = false;
    const GpuMesh gpu(mesh);
    EXPECT_EQ(culled.culls_back_faces(), gpu.culls_back_faces());
    // The compute pass with every level in one dispatch (as many as the context's image units
    // allow), with 2 levels per dispatch, and the rasterised pass.
    const int all_levels = culled.compute_levels_per_dispatch();
    for (int variant : {0, 1, 2})
        for (int msaa : {1, 4}) {
            const TexelPassKind kind = variant == 2 ? TexelPassKind::Raster : TexelPassKind::Compute;
            culled.settings().texel_pass = kind;
            culled.set_compute_levels_per_dispatch(variant == 1 ? 2 : all_levels);
            OffscreenRenderer r(kImage, kImage, msaa);
            for (SpatialFilter filter : {SpatialFilter::Nearest, SpatialFilter::Bilinear, SpatialFilter::Trilinear})
                for (std::size_t i = 0; i < cameras.size(); ++i) {
                    if (msaa == 4 && filter != SpatialFilter::Bilinear) continue;
                    full.settings().filter = culled.settings().filter = filter;
                    r.render(gpu, full, cameras[i]);
                    const RgbaImage a = r.read_hdr();
                    culled.fill_radiance_atlas(kPoison);
                    r.render(gpu, culled, cameras[i]);
                    const RgbaImage b = r.read_hdr();
                    const SlfMaterial::TexelPassStats& st = culled.last_texel_pass();
                    const std::string what = name + " " + to_string(kind) + (variant == 1 ? " (2 levels per dispatch)" : "") + " view " +
                                             std::to_string(i) + " " + to_string(filter) + " msaa " + std::to_string(msaa);
                    if (kind == TexelPassKind::Compute && st.tiles_shaded > 0) {
                        const int per = culled.compute_levels_per_dispatch();
                        EXPECT_GE(st.dispatches, 1u) << what;
                        EXPECT_LE(st.dispatches, static_cast<std::size_t>((culled.levels() + per - 1) / per)) << what;
                    }
                    EXPECT_EQ(differing_pixels(a, b), 0u) << what << ": " << st.tiles_shaded << " of " << st.tiles_total << " tiles";
                    EXPECT_LE(st.tiles_shaded, st.tiles_total) << what;
                    EXPECT_EQ(full.last_texel_pass().texels_shaded, full.last_texel_pass().texels_total) << what;
                    culled_tiles += st.tiles_total - st.tiles_shaded;
                    if (::testing::Test::HasFailure()) {
                        write_rgba_exr(name + "_culled_actual.exr", b, ExrPixelType::Float);
                        write_rgba_exr(name + "_unculled_actual.exr", a, ExrPixelType::Float);
                        return;
                    }
                }
        }
}

std::vector<Camera> views_around(float min_distance) {
    std::vector<Camera> c;
    for (float d : {min_distance, 1.75f, 3.0f, 40.0f, 150.0f})
        for (float az : {0.0f, 130.0f, -75.0f}) c.push_back(Camera::orbit(az, d > 10 ? 25.0f : -35.0f + az / 5, d));
    c.push_back(Camera::look_at(Vec3f(1.02f, 0.0f, 0.0f), Vec3f(1.02f, 1.0f, 0.3f)));  // grazing, just above the surface
    return c;
}

TEST_F(Culling, TexelTilesKeepTheImageOfAClosedMesh) {
    const Mesh sphere = sphere_mesh();
    std::vector<Camera> cams = views_around(1.2f);
    cams.push_back(Camera::look_at(Vec3f(0.2f, 0.1f, 0.0f), Vec3f(1, 0.3f, 0.2f)));  // inside: every tile faces away
    std::size_t culled_tiles = 0;
    expect_culling_keeps_the_image(sphere, cams, "closed", culled_tiles);
    EXPECT_GT(culled_tiles, 0u);
    context().check_errors("texel tiles, closed");
}

TEST_F(Culling, TexelTilesKeepTheImageOfAnOpenMesh) {
    const Mesh shell = open_sphere_mesh();
    ASSERT_FALSE(is_closed_mesh(shell));
    std::vector<Camera> cams = views_around(1.3f);
    cams.push_back(Camera::look_at(Vec3f(3.0f, 0.2f, 0.1f), Vec3f::Zero()));  // through the hole onto the inside
    cams.push_back(Camera::look_at(Vec3f(0.2f, 0.1f, 0.0f), Vec3f(-1, 0.3f, 0.2f)));
    std::size_t culled_tiles = 0;
    expect_culling_keeps_the_image(shell, cams, "open", culled_tiles);
    EXPECT_GT(culled_tiles, 0u);
    context().check_errors("texel tiles, open");
}

TEST_F(Culling, ShadedTilesShrinkWithTheViewsCoverage) {
    const Mesh sphere = sphere_mesh(48);
    const CompressedSlf& slfc = sphere_slfc();
    SlfMaterial m(slfc, sphere, "sphere");
    const GpuMesh gpu(sphere);
    OffscreenRenderer r(kImage, kImage);
    auto shaded = [&](const Camera& cam) {
        r.render(gpu, m, cam);
        return m.last_texel_pass();
    };
    const auto close = shaded(Camera::orbit(30, 15, 1.3f)), mid = shaded(Camera::orbit(30, 15, 3.0f)),
               far = shaded(Camera::orbit(30, 15, 150.0f));
    EXPECT_GT(close.tiles_total, 0u);
    // The whole front half in the frustum at 3 m: back-facing tiles go, but not much more.
    EXPECT_LT(mid.texels_shaded, mid.texels_total * 7 / 10);
    EXPECT_GT(mid.texels_shaded, mid.texels_total * 3 / 10);
    // Close: the frustum removes most of the front half.
    EXPECT_LT(close.texels_shaded, mid.texels_shaded);
    // Far, a few pixels: no fine level is read.
    EXPECT_LT(far.texels_shaded * 20, mid.texels_shaded);
}

}  // namespace
}  // namespace slf
