// Bake benchmark: path-tracing ray throughput against raw Embree incoherent ray throughput in the
// same scene and run (target: >= 50%), like with like: the path tracer's closest-hit rays
// (rtcIntersect1) against raw closest-hit rays and its shadow rays (rtcOccluded1, finite segments)
// against raw occlusion segments. The path tracer's efficiency is the time raw Embree would take
// for the same mix of rays, I / rate_I + S / rate_S, over the time it took. Also the time of the
// demo's default incoming bake of cushion-box on 2 threads. Medians of kRepeats. Writes --out JSON.
#include "bench_util.h"

#include "slf/bake/bake.h"
#include "slf/core/parallel.h"
#include "slf/scene/builtin.h"

#include <algorithm>
#include <cstdio>
#include <vector>

using namespace slf;

namespace {

constexpr std::uint64_t kRawRays = 4'000'000;
constexpr int kRepeats = 3;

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

    // Raw Embree, each kind of ray as the path tracer casts it.
    PathTracer tracer(scene);
    tracer.cast_random_rays(kRawRays / 8, 99);  // warm-up
    std::vector<double> raw_i, raw_o;
    for (int r = 0; r < kRepeats; ++r) {
        raw_i.push_back(static_cast<double>(kRawRays) / tracer.cast_random_rays(kRawRays, 1 + r, RayKind::Intersect));
        raw_o.push_back(static_cast<double>(kRawRays) / tracer.cast_random_rays(kRawRays, 1 + r, RayKind::Occluded));
    }
    const double rate_i = bench::median(raw_i), rate_o = bench::median(raw_o);

    // Path tracing: an incoming bake, every ray counted (bounces and shadow rays).
    BakeOptions o;
    o.width = o.height = 64;
    o.directions = DirectionSet::hemicube(8);
    o.spp = 4;
    std::vector<double> pt_seconds;
    BakeStats pt;
    for (int r = 0; r < kRepeats; ++r) {
        bake_incoming(scene, o, &pt);
        pt_seconds.push_back(pt.seconds);
    }
    const double pt_s = bench::median(pt_seconds);
    const double pt_rate = static_cast<double>(pt.rays) / pt_s;
    const std::uint64_t pt_intersect = pt.rays - pt.shadow_rays;
    const double raw_equivalent_s = static_cast<double>(pt_intersect) / rate_i + static_cast<double>(pt.shadow_rays) / rate_o;
    const double efficiency = raw_equivalent_s / pt_s;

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
        {"raw_embree",
         {{"rays_per_kind", kRawRays},
          {"repeats", kRepeats},
          {"intersect_rays_per_second", rate_i},
          {"occluded_rays_per_second", rate_o}}},
        {"path_tracing",
         {{"size", o.width},
          {"directions", o.directions.name()},
          {"spp", o.spp},
          {"rays", pt.rays},
          {"intersect_rays", pt_intersect},
          {"shadow_rays", pt.shadow_rays},
          {"paths", pt.paths},
          {"seconds", pt_s},
          {"rays_per_second", pt_rate},
          {"rays_per_path", pt.paths ? static_cast<double>(pt.rays) / static_cast<double>(pt.paths) : 0.0}}},
        {"raw_embree_seconds_for_the_same_rays", raw_equivalent_s},
        {"throughput_ratio", efficiency},
        {"throughput_ratio_definition",
         "raw Embree time for the path tracer's rays (intersect at the raw intersect rate, "
         "shadow at the raw occlusion rate) / path-tracing time"},
        {"throughput_target", kTargetRatio},
        {"throughput_target_met", efficiency >= kTargetRatio},
        {"demo_incoming_bake",
         {{"command", "slf bake incoming cushion-box --size 128 --directions hemicube:8 --spp 8"},
          {"seconds", demo_s},
          {"rays", ds.rays},
          {"rays_per_second", ds.rays_per_second()}}},
        {"peak_rss_bytes", bench::peak_rss_bytes()},
    };
    bench::write_json(args, j);
    return 0;
}
