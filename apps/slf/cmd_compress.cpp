#include "command.h"

#include "slf/compress/compressor.h"
#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/dist/dist.h"
#include "slf/slf/exr_io.h"

#include <nlohmann/json.hpp>

#include <filesystem>

#include <sys/resource.h>

namespace slf::app {

namespace {

// How the iterations split over the schedule's stages (docs/architecture.md, "Compressing"):
// empty for a fit on all texels alone.
std::string schedule_summary(const CompressStats& st) {
    if (st.warm_start_iterations.empty()) return {};
    const std::size_t last = st.stages.empty() ? 0 : st.stages.size() - 1;
    std::size_t reduced = 0;
    for (const auto& it : st.iterations) reduced += static_cast<std::size_t>(it.stage) != last;
    const std::string dims = st.warm_start_dims > 0 ? fmt::format(" in {} dimensions", st.warm_start_dims) : std::string();
    std::string out = fmt::format(" after {} on a subsample{}", st.warm_start_iterations.size(), dims);
    if (reduced > 0 || (st.stages.size() > 2 && st.stages[last - 1].rows == st.valid_texels))
        out = fmt::format(" ({} in all dimensions) after {} on a subsample and {} on all texels{}", st.iterations.size() - reduced,
                          st.warm_start_iterations.size(), reduced, dims);
    return out;
}

// The command line of `slf compress`.
struct CompressCli {
    std::string input, output, method = "local-pca", checkpoint, weights;
    int clusters = 128, components = 4, bits = 0, threads = 0, levels = 0, iterations = CompressOptions{}.fit.max_iterations,
        final_iterations = std::max(0, CompressOptions::kFinalMaxIterations), reduced_iterations = CompressOptions::kReducedMaxIterations,
        candidates = FitOptions::kCandidates, gutter = 2, map_side = 8, warm_start_growth = 0;
    std::uint64_t seed = 1;
    std::size_t shard_rows = FitOptions::kShardRows, scatter_bytes = FitOptions::kScatterBytes,
                warm_start_rows = FitOptions::kWarmStartRows;
    double tolerance = 1e-3, warm_start_residual = FitOptions::kWarmStartResidual;
    bool json = false, no_checkpoint = false;
    int zstd = 0;
    int cluster_block = 1, block_refits = CompressOptions{}.block_refits;
    std::string bases = "float";
};

// The options whose presence, not only their value, decides something.
struct GivenOptions {
    CLI::Option *clusters, *components, *iterations;
};

GivenOptions add_compress_options(CLI::App& sub, CompressCli& o) {
    sub.add_option("INPUT", o.input, "Raw SLF (.exr)")->required();
    sub.add_option("-o,--output", o.output, "Compressed SLF (.slfc)")->required();
    auto* clusters = sub.add_option("--clusters", o.clusters, "Clusters C (local-pca, vq)")->check(CLI::Range(1, 1 << 16));
    auto* components =
        sub.add_option("--components", o.components, "PCA components K per cluster (local-pca, pca)")->check(CLI::Range(0, 1 << 16));
    sub.add_option("--method", o.method, "local-pca, pca (C = 1) or vq (K = 0)");
    sub.add_option("--bits", o.bits, "Quantise weights to 16 or 8 bits with per-cluster ranges (default: HALF)")
        ->check(CLI::IsMember({16, 8}));
    sub.add_option("--weights", o.weights,
                   "Weight encoding: half, u16, u8 (per-cluster ranges) or the GPU block formats bc4, bc5 (8-bit codes in "
                   "RGTC blocks the shaders sample; default: half, or --bits)")
        ->check(CLI::IsMember({"half", "u16", "u8", "unorm16", "unorm8", "bc4", "bc5"}));
    sub.add_option("--cluster-block", o.cluster_block,
                   "One cluster per 1 x 1 (default) or 4 x 4 texel block: BC4/BC5 blocks of one cluster, one cluster index per "
                   "block on the GPU (one process)")
        ->check(CLI::IsMember({1, 4}));
    sub.add_option("--block-refits", o.block_refits, "With --cluster-block 4: most refits of the model to the blocks (default: 12)")
        ->check(CLI::Range(0, 100));
    sub.add_option("--bases", o.bases, "Basis values: float (default) or half (half their GPU bytes)")
        ->check(CLI::IsMember({"float", "half"}));
    sub.add_option("--zstd", o.zstd,
                   "Write the file as one zstd frame at this level (1 to 22; 0: plain OpenEXR with ZIP); readers take both")
        ->check(CLI::Range(0, 22));
    sub.add_option("--threads", o.threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
    sub.add_option("--seed", o.seed, "Seed of the k-means++ seeding");
    sub.add_option("--levels", o.levels, "Spatial mip levels (0: down to 1 x 1)")->check(CLI::Range(0, 32));
    auto* iterations = sub.add_option("--iterations", o.iterations,
                                      "Most fit/reassign iterations per stage (default: 30, and 20 for a subsample stage)")
                           ->check(CLI::Range(1, 10000));
    sub.add_option("--final-iterations", o.final_iterations,
                   "Most iterations on all texels in all dimensions after the subsample and reduced stages (large inputs; "
                   "0: none; see docs/architecture.md)")
        ->check(CLI::Range(0, 10000));
    sub.add_option("--reduced-iterations", o.reduced_iterations,
                   "Most iterations on all texels in the subsample stage's reduced dimensions, before the final "
                   "iterations in all dimensions (0: none; see docs/architecture.md)")
        ->check(CLI::Range(0, 10000));
    sub.add_option("--candidates", o.candidates,
                   "In the reduced iterations on all texels, reassign each texel only among its this many clusters of "
                   "least error (0: among all)")
        ->check(CLI::Range(0, static_cast<int>(FitOptions::kMaxCandidates)));
    sub.add_option("--tolerance", o.tolerance, "Stop when the error improves by less than this fraction")->check(CLI::Range(0.0, 1.0));
    sub.add_option("--warm-start-residual", o.warm_start_residual,
                   "Subsample stages fit in the top principal directions of the data that leave at most this relative "
                   "RMS residual (0: in all directions; see docs/architecture.md)")
        ->check(CLI::Range(0.0, 1.0));
    sub.add_option("--warm-start-growth", o.warm_start_growth,
                   "Coarse-to-fine: after the first subsample stage, nested stages of this many times the rows each "
                   "while a stage holds less than half the texels (0 or 1: one subsample stage; see docs/architecture.md)")
        ->check(CLI::Range(0, 64));
    sub.add_option("--gutter", o.gutter, "Rings of gutter dilation per level")->check(CLI::Range(0, 1024));
    sub.add_option("--map-side", o.map_side, "Resample view directions to parabolic:N")->check(CLI::Range(2, 64));
    sub.add_option("--checkpoint", o.checkpoint,
                   "Fit checkpoint, written after every iteration (default: OUTPUT.ckpt); rerun the same command to resume");
    sub.add_flag("--no-checkpoint", o.no_checkpoint, "Do not write a checkpoint");
    sub.add_option("--warm-start-rows", o.warm_start_rows,
                   "Rows of the subsample stage; used above twice as many valid texels (0: no subsample stage)")
        ->check(CLI::Range(std::size_t(0), std::size_t(1) << 40));
    sub.add_option("--shard-rows", o.shard_rows,
                   "Texels per shard, the unit in which mpirun's ranks share the fit (a multiple of 256; the result "
                   "depends on it, not on the rank count)")
        ->check(CLI::Range(std::size_t(256), std::size_t(1) << 30));
    // Hidden (tests): the fit's clusters in smaller groups (FitOptions::scatter_bytes).
    sub.add_option("--fit-scatter-bytes", o.scatter_bytes, "")->group("")->check(CLI::Range(std::size_t(1), std::size_t(1) << 40));
    sub.add_flag("--json", o.json, "Machine-readable summary on stdout");
    return {clusters, components, iterations};
}

CompressOptions compress_options_of(const CompressCli& o, const GivenOptions& given) {
    CompressOptions co;
    co.method = parse_compression_method(o.method, "--method");
    co.fit.clusters = o.clusters;
    co.fit.components = o.components;
    if (co.method == CompressionMethod::Pca) {
        if (given.clusters->count() > 0 && o.clusters != 1)
            throw Error("--clusters", "1 (or nothing) with --method pca", std::to_string(o.clusters));
        co.fit.clusters = 1;
    }
    if (co.method == CompressionMethod::Vq) {
        if (given.components->count() > 0 && o.components != 0)
            throw Error("--components", "0 (or nothing) with --method vq", std::to_string(o.components));
        co.fit.components = 0;
    }
    co.encoding = o.bits == 16 ? WeightEncoding::Unorm16 : o.bits == 8 ? WeightEncoding::Unorm8 : WeightEncoding::Half;
    if (!o.weights.empty()) {
        const WeightEncoding e = parse_weight_encoding(o.weights == "u16"  ? "unorm16"
                                                       : o.weights == "u8" ? "unorm8"
                                                                           : o.weights,
                                                       "--weights");
        if (o.bits != 0 && e != co.encoding)
            throw Error("--weights", fmt::format("an encoding that agrees with --bits {} (or no --bits)", o.bits), o.weights);
        co.encoding = e;
    }
    co.cluster_block = o.cluster_block;
    co.block_refits = o.block_refits;
    co.half_bases = o.bases == "half";
    co.fit.seed = o.seed;
    co.levels = o.levels;
    co.fit.max_iterations = o.iterations;
    co.fit.final_max_iterations = o.final_iterations > 0 ? o.final_iterations : -1;
    co.fit.reduced_max_iterations = o.reduced_iterations;
    co.fit.candidates = o.candidates;
    if (given.iterations->count() > 0) co.fit.warm_start_max_iterations = o.iterations;
    co.fit.tolerance = o.tolerance;
    co.fit.warm_start_residual = o.warm_start_residual;
    co.fit.warm_start_growth = o.warm_start_growth;
    co.gutter_rings = o.gutter;
    co.map_side = o.map_side;
    if (o.shard_rows % kAssignBlockRows != 0)
        throw Error("--shard-rows", fmt::format("a multiple of {}", kAssignBlockRows), std::to_string(o.shard_rows));
    co.fit.shard_rows = o.shard_rows;
    co.fit.warm_start_rows = o.warm_start_rows;
    co.fit.scatter_bytes = o.scatter_bytes;
    if (!o.no_checkpoint) co.fit.checkpoint = o.checkpoint.empty() ? o.output + ".ckpt" : o.checkpoint;
    return co;
}

// The --json summary.
nlohmann::json summary_json(const CompressCli& o, const CompressResult& r, std::uint64_t file_bytes, std::uint64_t raw_half,
                            double peak_rss, double peak_rss_largest) {
    const CompressedSlf& c = r.compressed;
    nlohmann::json its = nlohmann::json::array();
    for (const auto& it : r.stats.iterations)
        its.push_back({{"iteration", it.iteration},
                       {"stage", it.stage},
                       {"relative_rms", it.relative_rms},
                       {"moved", it.moved},
                       {"reseeded", it.reseeded},
                       {"seconds", it.seconds},
                       {"accepted", it.accepted}});
    nlohmann::json stages = nlohmann::json::array();
    for (const auto& st : r.stats.stages) stages.push_back({{"rows", st.rows}, {"iterations", st.iterations}, {"seconds", st.seconds}});
    return {{"input", o.input},
            {"output", o.output},
            {"method", to_string(c.method)},
            {"clusters", c.clusters},
            {"components", c.components},
            {"weight_encoding", to_string(c.encoding)},
            {"levels", c.levels.size()},
            {"valid_texels", r.stats.valid_texels},
            {"weighted_dims", r.stats.weighted_dims},
            {"fit_relative_rms", c.fit_relative_rms},
            {"iterations", its},
            {"warm_start_iterations", r.stats.warm_start_iterations.size()},
            {"warm_start_dims", r.stats.warm_start_dims},
            {"stages", stages},
            {"resumed_iterations", r.stats.resumed_iterations},
            {"payload_bytes", c.payload_bytes()},
            {"file_bytes", file_bytes},
            {"raw_half_bytes", raw_half},
            {"ratio_raw_half", file_bytes ? double(raw_half) / double(file_bytes) : 0.0},
            {"seconds", r.stats.seconds_total},
            {"seconds_fit", r.stats.seconds_fit},
            {"seconds_levels", r.stats.seconds_levels},
            {"peak_rss_bytes", peak_rss},
            {"peak_rss_bytes_largest_rank", peak_rss_largest}};
}

// The summary without --json.
std::string summary_text(const CompressCli& o, const CompressResult& r, std::uint64_t file_bytes, std::uint64_t raw_half) {
    const CompressedSlf& c = r.compressed;
    return fmt::format(
        "compressed {} -> {}: {} {} clusters x {} components, {} weights, {} levels\n"
        "fit:     {} iterations{}, relative RMS {:.6f} over {} valid texels x {} values\n"
        "bytes:   {} payload, {} file; raw HALF {} (1:{:.1f})\n"
        "time:    {:.2f} s (fit {:.2f} s, levels {:.2f} s)\n",
        o.input, o.output, to_string(c.method), c.clusters, c.components, to_string(c.encoding), c.levels.size(), c.iterations,
        schedule_summary(r.stats), c.fit_relative_rms, r.stats.valid_texels, r.stats.weighted_dims, c.payload_bytes(), file_bytes,
        raw_half, file_bytes ? double(raw_half) / double(file_bytes) : 0.0, r.stats.seconds_total, r.stats.seconds_fit,
        r.stats.seconds_levels);
}

int run_compress(const CompressCli& o, const GivenOptions& given) {
    const CompressOptions co = compress_options_of(o, given);
    ThreadLimit limit(o.threads);
    // mpirun: each process reads only the rows it compresses (one process: every row), the
    // ranks share the fit's work (local_pca_distributed.h) and the root writes.
    SlfBand band = read_slf_exr_band(o.input, [&](const SlfFileInfo& info, const std::vector<std::uint8_t>& mask) {
        return compress_band_rows(mask, info.width, info.height, co);
    });
    CompressResult r = compress_band(band, o.input, co);
    band = SlfBand{};
    // Peak resident memory (--json): the root's and the largest of every rank's.
    struct rusage usage {};
    getrusage(RUSAGE_SELF, &usage);
    const double peak_rss = static_cast<double>(usage.ru_maxrss) * 1024.0;
    const double peak_rss_largest = dist::max(peak_rss);
    if (!dist::world().is_root()) return 0;
    SlfcWriteOptions wo;
    wo.zstd_level = o.zstd;
    write_slfc(o.output, r.compressed, wo);
    remove_fit_checkpoint(co.fit.checkpoint);
    std::error_code ec;
    const std::uint64_t file_bytes = std::filesystem::file_size(o.output, ec);
    const CompressedSlf& c = r.compressed;
    const std::uint64_t raw_half = static_cast<std::uint64_t>(c.atlas_width) * c.atlas_height * c.direction_count() * 3 * 2;
    if (o.json) print(summary_json(o, r, file_bytes, raw_half, peak_rss, peak_rss_largest).dump(2) + "\n");
    else print(summary_text(o, r, file_bytes, raw_half));
    return 0;
}

}  // namespace

std::function<int()> setup_compress(CLI::App& sub) {
    auto o = std::make_shared<CompressCli>();
    const GivenOptions given = add_compress_options(sub, *o);
    return [o, given] { return run_compress(*o, given); };
}

}  // namespace slf::app
