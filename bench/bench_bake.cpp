// Bake benchmark: path-tracing ray throughput against raw Embree incoherent ray throughput in the
// same scene and run (target: >= 50%), and the time of the demo's default incoming bake of
// cushion-box on 2 threads. Writes --out JSON.
#include "bench_util.h"

#include "slf/bake/bake.h"
#include "slf/core/parallel.h"
#include "slf/scene/builtin.h"

#include <cstdio>

using namespace slf;

namespace {

constexpr std::uint64_t kRawRays = 8'000'000;
constexpr double kTargetRatio = 0.5;
// The demo's default (scripts/demo.sh): slf bake incoming cushion-box --size 128 --directions hemicube:8 --spp 8
constexpr int kDemoSize = 128, kDemoSpp = 8, kDemoHemicube = 8;

}  // namespace

int main(int argc, char** argv) {
    bench::Args args = bench::parse_args(argc, argv);
    ThreadLimit limit(2);
    Scene scene = make_cushion_box();
    size_t triangles = scene.object.mesh.triangles.size();
    for (const auto& s : scene.surfaces) triangles += s.mesh.triangles.size();

    // Raw Embree: rtcIntersect1 of random rays (origins in the room, uniform directions).
    PathTracer tracer(scene);
    tracer.cast_random_rays(kRawRays / 8, 99);  // warm-up
    double raw_s = tracer.cast_random_rays(kRawRays, 1);
    double raw_rate = static_cast<double>(kRawRays) / raw_s;

    // Path tracing: an incoming bake, every ray counted (bounces and shadow rays).
    BakeOptions o;
    o.width = o.height = 64;
    o.directions = DirectionSet::hemicube(8);
    o.spp = 4;
    BakeStats pt;
    bake_incoming(scene, o, &pt);
    double pt_rate = pt.rays_per_second();

    // The demo's default incoming bake.
    BakeOptions demo;
    demo.width = demo.height = kDemoSize;
    demo.directions = DirectionSet::hemicube(kDemoHemicube);
    demo.spp = kDemoSpp;
    BakeStats ds;
    double demo_s = bench::time_seconds([&] { bake_incoming(scene, demo, &ds); });

    nlohmann::json j = {
        {"benchmark", "bake"},
        {"machine", bench::machine_json()},
        {"threads", 2},
        {"scene", {{"name", "cushion-box"}, {"triangles", triangles}}},
        {"raw_embree", {{"rays", kRawRays}, {"seconds", raw_s}, {"rays_per_second", raw_rate}}},
        {"path_tracing", {{"size", o.width}, {"directions", o.directions.name()}, {"spp", o.spp}, {"rays", pt.rays},
                          {"paths", pt.paths}, {"seconds", pt.seconds}, {"rays_per_second", pt_rate},
                          {"rays_per_path", pt.paths ? static_cast<double>(pt.rays) / static_cast<double>(pt.paths) : 0.0}}},
        {"throughput_ratio", pt_rate / raw_rate},
        {"throughput_target", kTargetRatio},
        {"throughput_target_met", pt_rate / raw_rate >= kTargetRatio},
        {"demo_incoming_bake", {{"command", "slf bake incoming cushion-box --size 128 --directions hemicube:8 --spp 8"},
                                {"seconds", demo_s}, {"rays", ds.rays}, {"rays_per_second", ds.rays_per_second()}}},
        {"peak_rss_bytes", bench::peak_rss_bytes()},
    };
    bench::write_json(args, j);
    return 0;
}
