// Whole-scene frames (OffscreenRenderer::render of a draw list): draws whose meshes lie outside
// the view are skipped before any GL work, and the frame is the same as without them.
#include "gl_fixture.h"
#include "test_util.h"

#include "slf/render/gpu_mesh.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/slf_material.h"
#include "slf/scene/mesh.h"

#include <memory>
#include <vector>

namespace slf {
namespace {

class SceneFrame : public test::GlTest {};

TEST_F(SceneFrame, DrawsOutsideTheViewAreSkippedAndChangeNothing) {
    const Mesh front = make_quad_mesh(Vec3f(-0.5f, -0.5f, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0));                // in view
    const Mesh behind = make_quad_mesh(Vec3f(-0.5f, -0.5f, 6), Vec3f(1, 0, 0), Vec3f(0, 1, 0));               // behind the eye
    const Mesh aside = make_quad_mesh(Vec3f(40, -0.5f, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0));                   // far to the right
    const Mesh straddling = make_quad_mesh(Vec3f(-0.2f, -0.1f, 2.5f), Vec3f(0.4f, 0, 0), Vec3f(0, 0.5f, 1));  // crosses the near plane
    EmissiveMaterial red(Vec3f(1, 0, 0)), green(Vec3f(0, 1, 0)), blue(Vec3f(0, 0, 1)), white(Vec3f(1, 1, 1));
    GpuMesh g_front(front), g_behind(behind), g_aside(aside), g_straddling(straddling);
    const Camera cam = Camera::look_at(Vec3f(0, 0, 3), Vec3f(0, 0, 0));
    OffscreenRenderer r(64, 64, 1);
    r.render({{&g_front, &red}, {&g_behind, &green}, {&g_aside, &blue}, {&g_straddling, &white}}, cam);
    EXPECT_EQ(r.last_culled_draws(), 2);  // behind and aside; the straddling quad may show
    const RgbaImage all = r.read_hdr();
    r.render({{&g_front, &red}, {&g_straddling, &white}}, cam);
    EXPECT_EQ(r.last_culled_draws(), 0);
    const RgbaImage shown = r.read_hdr();
    EXPECT_EQ(all.rgba, shown.rgba);
    // Something was drawn: the red quad at the centre.
    const std::size_t centre = (32 * 64 + 32) * 4;
    EXPECT_GT(all.rgba[centre], 0.9f);
}

}  // namespace
}  // namespace slf
