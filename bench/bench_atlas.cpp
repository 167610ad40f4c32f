// Atlas benchmark: lightmap UV generation (segmentation, LSCM, packing) for
// meshes of ~100 k triangles, beside the time to merely parse the same mesh from an OBJ file.
// Median of kRepeats; the target is <= 10 s on 2 cores.
#include "bench_util.h"

#include "slf/atlas/atlas_generator.h"
#include "slf/scene/mesh.h"
#include "slf/slf/synth.h"

#include <algorithm>
#include <cmath>

using namespace slf;

namespace {

constexpr int kRepeats = 3;

// A torus with a bumpy surface (no uvs): 2 * rings * segments triangles.
Mesh bumpy_torus(int rings, int segments) {
    Mesh m;
    const float big = 1.0f, small = 0.35f;
    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            const float u = 2 * kPi * i / rings, v = 2 * kPi * j / segments;
            const float r = small * (1 + 0.06f * std::sin(7 * u) * std::sin(5 * v));
            m.positions.push_back({(big + r * std::cos(v)) * std::cos(u), (big + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
        }
    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            const auto at = [&](int a, int b) { return static_cast<std::uint32_t>(((a % rings) * segments) + (b % segments)); };
            m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
            m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    compute_vertex_normals(m);
    return m;
}

}  // namespace

int main(int argc, char** argv) {
    const bench::Args args = bench::parse_args(argc, argv);
    const Mesh mesh = bumpy_torus(250, 200);  // 100 000 triangles
    const auto obj = args.work / "torus100k.obj";
    TriangleMesh tm;
    tm.positions = mesh.positions;
    tm.normals = mesh.normals;
    tm.uvs.assign(mesh.positions.size(), Vec2f::Zero());
    tm.triangles = mesh.triangles;
    write_obj(obj, tm);
    std::vector<double> parse, generate;
    GeneratedAtlas g;
    for (int r = 0; r < kRepeats; ++r) {
        Mesh loaded;
        parse.push_back(bench::time_seconds([&] { loaded = load_mesh(obj); }));
        loaded.uvs.clear();
        loaded.tangents.clear();
        AtlasOptions o;
        o.texel_density = 256;
        generate.push_back(bench::time_seconds([&] { g = generate_atlas(loaded, o, "bench"); }));
    }
    bench::write_json(args, {{"machine", bench::machine_json()},
                             {"mesh", "bumpy torus, 100000 triangles, no uvs (OBJ)"},
                             {"triangles", mesh.triangles.size()},
                             {"parse_obj_seconds_median", bench::median(parse)},
                             {"generate_atlas_seconds_median", bench::median(generate)},
                             {"target_seconds", 10},
                             {"charts", g.charts},
                             {"atlas", {{"width", g.width}, {"height", g.height}, {"texel_density", 256}}},
                             {"max_area_distortion", g.max_area_distortion}});
    return 0;
}
