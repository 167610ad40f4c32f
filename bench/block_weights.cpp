// Block-compressed weights and entropy-coded files (issue 29, items 1 and 4): for each case --
// the paper-scale synthetic SLF (1024 x 1024 texels, parabolic 8 x 8, 128 clusters x 4
// components) and a small one (256 x 256, the same C x K: the bases weigh more) -- every weight
// encoding on the same fit (same seed, same schedule as `slf compress`):
//   GPU bytes (CompressedSlf::payload_bytes, and what SlfMaterial allocates for the SLF's
//   textures), file bytes (OpenEXR ZIP as today, and a zstd frame at kZstdLevels), relative RMS
//   against the SLF, compression time (compress(); for the cluster-block candidates also paired
//   against HALF in alternating rounds, the median ratio) and the time to
//   write each file; then frame times at 1920 x 1080 on the cube-sphere mesh (texel and fragment
//   shading, trilinear), HALF and block weights in paired, alternating batches (bench/render.cpp's
//   method). Also BC4 with more components at equal error (K = 5, 6), since BC4's 8-bit codes
//   cannot reach HALF's error at the same K.
// Targets (issue 29): relative RMS within 2 % of HALF 128 x 4; GPU bytes >= 4x smaller and files
// >= 6x smaller at that error; frame time <= 1.1x; compression time <= 1.2x.
// Environment: SLF_BENCH_SIZE overrides the paper-scale side; SLF_BENCH_QUICK=1 skips K = 5, 6
// and the small case's frame times; SLF_BENCH_NO_FRAMES=1 all frame times, SLF_BENCH_NO_SMALL=1
// the small case; SLF_BENCH_BLOCK_VARIANTS=",a,b," only the cluster-block entries named.
#include "bench_util.h"

#include "slf/compress/block_clusters.h"
#include "slf/compress/compressor.h"
#include "slf/compress/metrics.h"
#include "slf/compress/slfc_io.h"
#include "slf/render/gl_context.h"
#include "slf/render/gpu_mesh.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/slf_material.h"
#include "slf/slf/synth.h"

#include <fmt/format.h>

#include <cstdlib>
#include <functional>

using namespace slf;
namespace fs = std::filesystem;

namespace {

constexpr int kWidth = 1920, kHeight = 1080;
constexpr int kBatch = 8, kRounds = 5, kWarmup = 2;
constexpr int kTimeRounds = 3;
constexpr int kZstdLevels[] = {3, 12, 19};
constexpr double kTargetRms = 1.02, kTargetGpu = 4.0, kTargetFile = 6.0, kTargetFrame = 1.1, kTargetCompress = 1.2;

struct Entry {
    std::string name;
    WeightEncoding encoding;
    int components;
    CompressedSlf slfc;
    double seconds = 0, rms = 0;
    int clusters = 128;
    int cluster_block = 1;  // CompressOptions::cluster_block
    bool half_bases = false;
    int block_refits = CompressOptions{}.block_refits;
    int reduced_iterations = CompressOptions::kReducedMaxIterations;
};

Entry blocked(std::string name, WeightEncoding e, int clusters, int components, bool half_bases = true, int refits = -1) {
    Entry x{std::move(name), e, components, {}};
    x.clusters = clusters, x.cluster_block = kClusterBlockSide, x.half_bases = half_bases;
    if (refits >= 0) x.block_refits = refits;
    return x;
}

CompressOptions options_of(const Entry& e) {
    CompressOptions o;
    o.fit.clusters = e.clusters;
    o.fit.components = e.components;
    o.encoding = e.encoding;
    o.cluster_block = e.cluster_block;
    o.half_bases = e.half_bases;
    o.block_refits = e.block_refits;
    o.fit.reduced_max_iterations = e.reduced_iterations;
    return o;
}

nlohmann::json measure(Entry& e, const SurfaceLightField& slf, const fs::path& work) {
    nlohmann::json j;
    j["weights"] = to_string(e.encoding);
    j["clusters"] = e.slfc.clusters;
    j["components"] = e.components;
    j["cluster_block"] = e.slfc.cluster_block;
    j["half_bases"] = e.slfc.half_bases;
    j["block_refits"] = e.block_refits;
    j["reduced_iterations"] = e.reduced_iterations;
    j["compress_seconds"] = e.seconds;
    e.rms = compute_metrics(slf, e.slfc).relative_rms;
    j["relative_rms"] = e.rms;
    j["gpu_bytes"] = e.slfc.payload_bytes();
    const fs::path zip = work / (e.name + ".slfc");
    j["write_seconds_zip"] = bench::time_seconds([&] { write_slfc(zip, e.slfc); });
    j["file_bytes_zip"] = fs::file_size(zip);
    for (int level : kZstdLevels) {
        const fs::path z = work / fmt::format("{}.zstd{}.slfc", e.name, level);
        SlfcWriteOptions wo;
        wo.zstd_level = level;
        j[fmt::format("write_seconds_zstd{}", level)] = bench::time_seconds([&] { write_slfc(z, e.slfc, wo); });
        j[fmt::format("file_bytes_zstd{}", level)] = fs::file_size(z);
        j[fmt::format("read_seconds_zstd{}", level)] = bench::time_seconds([&] { (void)read_slfc(z); });
        fs::remove(z);
    }
    j["read_seconds_zip"] = bench::time_seconds([&] { (void)read_slfc(zip); });
    fs::remove(zip);
    return j;
}

double batch_ms(OffscreenRenderer& r, const GpuMesh& mesh, const Material& m, const Camera& cam) {
    glFinish();
    const double t0 = bench::now_seconds();
    for (int i = 0; i < kBatch; ++i) {
        r.render(mesh, m, cam);
        glFlush();
    }
    glFinish();
    return (bench::now_seconds() - t0) * 1e3 / kBatch;
}

// Frame times of the HALF baseline and each other entry, paired batches in alternating order.
nlohmann::json frame_times(const std::vector<Entry>& entries, const Mesh& mesh) {
    nlohmann::json out;
    OffscreenRenderer r(kWidth, kHeight);
    GpuMesh gpu(mesh);
    const Camera cam = Camera::orbit(30, 20, 2.6f);
    std::vector<std::unique_ptr<SlfMaterial>> mats;
    for (const Entry& e : entries) mats.push_back(std::make_unique<SlfMaterial>(e.slfc, mesh, e.name));
    for (std::size_t i = 0; i < entries.size(); ++i) out[entries[i].name]["texture_bytes"] = mats[i]->texture_bytes();
    for (ShadingSpace shading : {ShadingSpace::Texel, ShadingSpace::Fragment}) {
        for (auto& m : mats) {
            m->settings().shading = shading;
            m->settings().filter = SpatialFilter::Trilinear;
            for (int i = 0; i < kWarmup; ++i) r.render(gpu, *m, cam);
        }
        for (std::size_t i = 1; i < entries.size(); ++i) {
            std::vector<double> base, other, ratio;
            for (int round = 0; round < kRounds; ++round) {
                double a = 0, b = 0;
                if (round % 2 == 0) a = batch_ms(r, gpu, *mats[0], cam), b = batch_ms(r, gpu, *mats[i], cam);
                else b = batch_ms(r, gpu, *mats[i], cam), a = batch_ms(r, gpu, *mats[0], cam);
                base.push_back(a), other.push_back(b), ratio.push_back(b / a);
            }
            nlohmann::json& j = out[entries[i].name][to_string(shading)];
            j["baseline_ms"] = bench::median(base);
            j["ms"] = bench::median(other);
            j["ratio_median"] = bench::median(ratio);
            j["target_met"] = bench::median(ratio) <= kTargetFrame;
        }
    }
    return out;
}

nlohmann::json run_case(const std::string& name, int side, bool frames, bool more_components, const fs::path& work) {
    fmt::print("== {}: {} x {}\n", name, side, side);
    SynthObject obj;
    const SurfaceLightField slf = obj.make_slf(side, side, DirectionSet::parabolic(8));
    std::vector<Entry> entries = {{"half_128x4", WeightEncoding::Half, 4, {}},
                                  {"u8_128x4", WeightEncoding::Unorm8, 4, {}},
                                  {"bc4_128x4", WeightEncoding::Bc4, 4, {}},
                                  {"bc5_128x4", WeightEncoding::Bc5, 4, {}}};
    if (more_components) {
        entries.push_back({"bc4_128x5", WeightEncoding::Bc4, 5, {}});
        entries.push_back({"bc4_128x6", WeightEncoding::Bc4, 6, {}});
    }
    // Cluster blocks (one cluster per 4 x 4 block, the model refitted to them: _rN N refits, else
    // 2), HALF bases.
    const char* variants = std::getenv("SLF_BENCH_BLOCK_VARIANTS");
    const std::string want = variants ? variants : "all";
    auto add = [&](Entry e) {
        if (want == "all" || want.find("," + e.name + ",") != std::string::npos || want == e.name) entries.push_back(std::move(e));
    };
    add(blocked("half_128x4_blk", WeightEncoding::Half, 128, 4, true, 2));
    add(blocked("bc4_128x4_blk", WeightEncoding::Bc4, 128, 4, true, 2));
    add(blocked("bc4_128x4_blk_float_bases", WeightEncoding::Bc4, 128, 4, false, 2));
    add(blocked("bc5_128x4_blk", WeightEncoding::Bc5, 128, 4, true, 2));
    add(blocked("bc4_128x4_blk_r0", WeightEncoding::Bc4, 128, 4, true, 0));
    add(blocked("bc4_128x4_blk_r6", WeightEncoding::Bc4, 128, 4, true, 6));
    add(blocked("bc4_160x4_blk", WeightEncoding::Bc4, 160, 4, true, 2));
    add(blocked("bc4_192x4_blk", WeightEncoding::Bc4, 192, 4, true, 2));
    add(blocked("bc4_192x4_blk_r6", WeightEncoding::Bc4, 192, 4, true, 6));
    add(blocked("bc4_192x4_blk_r12", WeightEncoding::Bc4, 192, 4, true, 12));
    add(blocked("bc4_176x4_blk_r12", WeightEncoding::Bc4, 176, 4, true, 12));
    {
        // Fewer per-texel iterations before the block refits (which converge the blocks' fit).
        Entry e = blocked("bc4_192x4_blk_r12_fast", WeightEncoding::Bc4, 192, 4, true, 12);
        e.reduced_iterations = 8;
        add(std::move(e));
    }
    {
        Entry e{"half_256x4", WeightEncoding::Half, 4, {}};  // per-texel clusters: the fit's own error at C = 256
        e.clusters = 256;
        add(std::move(e));
    }
    add(blocked("bc4_256x4_blk", WeightEncoding::Bc4, 256, 4, true, 2));
    add(blocked("bc4_128x5_blk", WeightEncoding::Bc4, 128, 5, true, 2));
    nlohmann::json out;
    out["texels"] = slf.texel_count();
    for (Entry& e : entries) {
        const CompressOptions o = options_of(e);
        CompressResult r;
        e.seconds = bench::time_seconds([&] { r = compress(slf, o); });
        e.slfc = std::move(r.compressed);
        out["entries"][e.name] = measure(e, slf, work);
        out["entries"][e.name]["quantise_seconds"] = r.stats.seconds_quantise;
        out["entries"][e.name]["fit_seconds"] = r.stats.seconds_fit;
        out["entries"][e.name]["block_fit_seconds"] = r.stats.seconds_block_fit;
        fmt::print("{}: rms {:.6f}, gpu {} B, file {} B (zip) {} B (zstd12), {:.2f} s\n", e.name, e.rms, e.slfc.payload_bytes(),
                   out["entries"][e.name]["file_bytes_zip"].get<std::uint64_t>(),
                   out["entries"][e.name]["file_bytes_zstd12"].get<std::uint64_t>(), e.seconds);
        std::fflush(stdout);
    }
    // Against the HALF default of this run.
    const nlohmann::json& base = out["entries"]["half_128x4"];
    for (auto& [k, j] : out["entries"].items()) {
        j["rms_ratio"] = j["relative_rms"].get<double>() / base["relative_rms"].get<double>();
        j["rms_target_met"] = j["rms_ratio"].get<double>() <= kTargetRms;
        j["gpu_ratio"] = base["gpu_bytes"].get<double>() / j["gpu_bytes"].get<double>();
        j["file_ratio_zstd12"] = base["file_bytes_zip"].get<double>() / j["file_bytes_zstd12"].get<double>();
        j["file_ratio_zstd19"] = base["file_bytes_zip"].get<double>() / j["file_bytes_zstd19"].get<double>();
        j["compress_time_ratio"] = j["compress_seconds"].get<double>() / base["compress_seconds"].get<double>();
        j["gpu_target_met"] = j["rms_target_met"].get<bool>() && j["gpu_ratio"].get<double>() >= kTargetGpu;
        j["file_target_met"] = j["rms_target_met"].get<bool>() && j["file_ratio_zstd19"].get<double>() >= kTargetFile;
        j["compress_time_target_met"] = j["compress_time_ratio"].get<double>() <= kTargetCompress;
    }
    // Compression time of the entries named in SLF_BENCH_TIME_ENTRIES (",a,b,"; default: the
    // cluster-block candidates) against HALF 128 x 4: kTimeRounds paired runs in alternating
    // order on the shared machine, the median of the per-round ratios.
    const char* timed_env = std::getenv("SLF_BENCH_TIME_ENTRIES");
    const std::string timed = timed_env ? timed_env : ",bc4_192x4_blk_r12,bc4_192x4_blk_r12_fast,";
    for (const Entry& e : entries) {
        if (e.name == "half_128x4" || timed.find("," + e.name + ",") == std::string::npos) continue;
        const CompressOptions half_options = options_of(entries[0]), other = options_of(e);
        std::vector<double> a, b, ratio;
        for (int round = 0; round < kTimeRounds; ++round) {
            double ta = 0, tb = 0;
            auto run_a = [&] { ta = bench::time_seconds([&] { (void)compress(slf, half_options); }); };
            auto run_b = [&] { tb = bench::time_seconds([&] { (void)compress(slf, other); }); };
            if (round % 2 == 0) run_a(), run_b();
            else run_b(), run_a();
            a.push_back(ta), b.push_back(tb), ratio.push_back(tb / ta);
        }
        nlohmann::json& j = out["entries"][e.name];
        j["paired_compress_seconds_baseline"] = a;
        j["paired_compress_seconds"] = b;
        j["compress_time_ratio_paired_median"] = bench::median(ratio);
        j["compress_time_target_met"] = bench::median(ratio) <= kTargetCompress;
        fmt::print("{}: compression time {:.2f}x HALF 128 x 4 (median of {} paired rounds)\n", e.name, bench::median(ratio), kTimeRounds);
        std::fflush(stdout);
    }
    if (frames) {
        const TriangleMesh t = obj.make_mesh(64);
        Mesh m;
        m.positions = t.positions, m.normals = t.normals, m.uvs = t.uvs, m.triangles = t.triangles;
        const Mesh mesh = prepare_mesh_for_rendering(m, "cube sphere");
        std::vector<Entry> shown;
        for (Entry& e : entries)
            if (e.name == "half_128x4" || e.name == "bc4_128x4" || e.name == "bc5_128x4" || e.name == "bc4_128x6" ||
                e.name == "bc4_192x4_blk_r12")
                shown.push_back(e);
        out["frames"] = frame_times(shown, mesh);
        out["frames"]["size"] = fmt::format("{}x{}", kWidth, kHeight);
    }
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    const bench::Args args = bench::parse_args(argc, argv);
    const bool quick = std::getenv("SLF_BENCH_QUICK") != nullptr;
    const int side = std::getenv("SLF_BENCH_SIZE") ? std::atoi(std::getenv("SLF_BENCH_SIZE")) : 1024;
    auto context = create_headless_context();
    nlohmann::json out;
    out["machine"] = bench::machine_json();
    out["gl"] = context->info().summary();
    out["targets"] = {{"rms_ratio", kTargetRms},
                      {"gpu_ratio", kTargetGpu},
                      {"file_ratio", kTargetFile},
                      {"frame_ratio", kTargetFrame},
                      {"compress_time_ratio", kTargetCompress}};
    const bool frames = std::getenv("SLF_BENCH_NO_FRAMES") == nullptr;
    if (std::getenv("SLF_BENCH_NO_SMALL") == nullptr) out["small"] = run_case("small", 256, frames && !quick, !quick, args.work);
    out["paper_scale"] = run_case("paper_scale", side, frames, !quick, args.work);
    std::ofstream(args.out) << out.dump(2) << "\n";
    fmt::print("bench block_weights: {}\n", args.out.string());
    return 0;
}
