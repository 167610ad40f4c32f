// Benchmarks of the compressor:
//  * paper scale (1024 x 1024 texels, parabolic 8 x 8, RGB, 128 clusters x 4 components), end
//    to end as `slf compress` runs it (read the HALF EXR, compress with a checkpoint, write the
//    .slfc), over kPaperSeeds (cushion: kCushionSeeds) seeds: the median time and the relative
//    RMS, with the stage breakdown of seed 1 (read, resample, fit stages, rim fill, mip levels,
//    quantisation and dilation, write; target <= 15 s on 2 cores), against the reference
//    schedule (previous_schedule: one 131072-row warm start, then up to 30 iterations on all
//    rows to a 1e-3 tolerance: "today's converged result") over the same seeds and data
//    (target: relative RMS within 2%, as the geometric mean of the per-seed ratios; see
//    kPaperSeeds) and against the same schedule with the reduced stage's reassignment among all
//    clusters (seeds 1-3), and the flops the run does against the SGEMM throughput;
//  * one reassignment pass against one cblas_sgemm of the same shape (n x D times D x C(K+1))
//    into a 2 GB result, and against the same SGEMM blocked like the pass (256-row blocks into a
//    cache-resident per-thread buffer), at 1 and 2 threads, median of kPassRepeats;
//  * speed-up of the whole compression from 1 to 2 threads (identical results);
//  * compression ratios against raw HALF (all texels), the valid texels' HALF payload and a ZIP
//    HALF OpenEXR, for the synthetic SLF and for the path-traced cushion Lo (cushion-box's Li,
//    bake-derived: cushion_li.h, with the leather-light BTF), both schedules on each;
//  * local PCA vs global PCA at equal payload bytes on the synthetic SLF (target: error <= 1/2).
// Environment: SLF_BENCH_SIZE overrides the paper-scale atlas side (default 1024);
// SLF_BENCH_QUICK=1 skips the 1-thread run and the PCA comparison. The bake-derived Li is cached
// in <folder of --out>/cache and reused.
#include "bench_util.h"
#include "cushion_li.h"

#include "slf/compress/compressor.h"
#include "slf/compress/metrics.h"
#include "slf/compress/rd_study.h"
#include "slf/compress/slfc_io.h"
#include "slf/core/parallel.h"
#include "slf/material/synthetic.h"
#include "slf/slf/exr_io.h"
#include "slf/slf/synth.h"

#include <cblas.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

using namespace slf;
namespace fs = std::filesystem;

namespace {

constexpr int kRepeats = 3;
// Seeds of the schedule comparisons. The error of a fit is a random variable over seeds (which
// local minimum the k-means++ seeding leads to): at paper scale its spread is about 5% (sd over
// mean; up to 12% between two seeds), more than the 2% the target allows, so a ratio of
// medians over 5 seeds moves by about 2% from one set of seeds to the next. A seed gives both
// schedules the same warm-start subsample and nearly the same seeding (the reduced span keeps
// the distances k-means++ draws by), so their errors are paired by seed: the per-seed ratios
// spread by about 3%. The target statistic is their geometric mean, reported with its standard
// error, the median of the ratios and the ratio of the medians beside it.
constexpr int kPaperSeeds = 8;
constexpr int kCushionSeeds = 5;
constexpr int kAblationSeeds = 3;  // the reduced stage among all clusters
constexpr int kPassRepeats = 5;
constexpr double kTargetSeconds = 15;
constexpr double kTargetRmsRatio = 1.02;
constexpr float kCushionUvScale = 4.0f;

std::string load_average() {
    std::ifstream in("/proc/loadavg");
    std::string line;
    std::getline(in, line);
    return line;
}

// The reference schedule ("today's converged result"): up to 30 iterations on a 131072-row
// warm start in all dimensions, then up to 30 on all rows to a 1e-3 tolerance.
CompressOptions previous_schedule() {
    CompressOptions o;
    o.fit.warm_start_rows = 131072;
    o.fit.warm_start_growth = 0;
    o.fit.warm_start_max_iterations = 0;
    o.fit.final_max_iterations = 0;
    o.fit.reduced_max_iterations = 0;
    o.fit.max_iterations = 30;
    o.fit.tolerance = 1e-3;
    o.fit.stable_fraction = 0;
    o.fit.warm_start_residual = 0;
    return o;
}

std::vector<std::uint32_t> domain_columns(const DirectionSet& set) {
    std::vector<std::uint32_t> cols;
    for (std::size_t d = 0; d < set.size(); ++d)
        if (set.in_domain(d))
            for (std::uint32_t c = 0; c < 3; ++c) cols.push_back(static_cast<std::uint32_t>(d * 3 + c));
    return cols;
}

// The fit model (in-disk values) back from the stored bases.
LocalPcaModel model_of(const CompressedSlf& c, const std::vector<std::uint32_t>& cols) {
    LocalPcaModel m;
    m.clusters = c.clusters, m.components = c.components, m.dims = static_cast<int>(cols.size());
    m.mean.resize(static_cast<std::size_t>(c.clusters) * cols.size());
    m.basis.resize(static_cast<std::size_t>(c.clusters) * c.components * cols.size());
    for (int cl = 0; cl < c.clusters; ++cl)
        for (std::size_t j = 0; j < cols.size(); ++j) {
            m.mean[cl * cols.size() + j] = c.layer(cl, 0)[cols[j]];
            for (int k = 0; k < c.components; ++k)
                m.basis[(static_cast<std::size_t>(cl) * c.components + k) * cols.size() + j] = c.layer(cl, k + 1)[cols[j]];
        }
    return m;
}

nlohmann::json iterations_json(const std::vector<IterationReport>& its) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& it : its)
        a.push_back({{"stage", it.stage},
                     {"rows", it.rows},
                     {"iteration", it.iteration},
                     {"relative_rms", it.relative_rms},
                     {"moved", it.moved},
                     {"seconds", it.seconds},
                     {"seconds_fit", it.seconds_fit},
                     {"seconds_assign", it.seconds_assign},
                     {"accepted", it.accepted}});
    return a;
}

// Floating-point operations of a compression: every reassignment pass (2 n D C(K+1)), every
// covariance (n D (D + 1), SSYRK's triangle) and the mip levels' passes; eigen-solves, means and
// the epilogues are left out (small against these).
// `candidates`: the options' (FitOptions::candidates; 0: the reduced stage on all rows reassigns
// among all clusters).
double run_gflop(const CompressStats& s, const CompressedSlf& c, int candidates) {
    const double D = static_cast<double>(s.weighted_dims), N = double(c.clusters) * (c.components + 1);
    // The reduced warm start: its stages in d dimensions, after a second moment (n D^2, the first
    // subsample) and a projection (2 n D d) of each reduced stage's rows. The reduced stage on all
    // rows reassigns among `candidates` clusters (L (K + 1) products a row instead of N), and so
    // does the last stage's one pass after it when it has no iterations.
    const double d = s.warm_start_dims > 0 ? double(s.warm_start_dims) : D;
    const std::size_t last = s.stages.empty() ? 0 : s.stages.size() - 1;
    const bool reduced_all = s.warm_start_dims > 0 && s.stages.size() >= 3 && s.stages[last - 1].rows == s.stages[last].rows;
    const double among = candidates > 0 ? double(std::min(candidates, c.clusters)) * (c.components + 1) : N;
    double flop = 0;
    auto iteration = [&](const IterationReport& r, double dims, double products) {
        flop += 2.0 * r.rows * dims * products + double(r.rows) * dims * (dims + 1);
    };
    for (const auto& r : s.warm_start_iterations) iteration(r, d, N);
    for (const auto& r : s.iterations) {
        const bool in_reduced = reduced_all && static_cast<std::size_t>(r.stage) + 1 == last;
        iteration(r, in_reduced ? d : D, in_reduced ? among : N);
    }
    for (std::size_t i = 0; i < s.stages.size(); ++i) {  // the pass that starts each stage (exhaustive, but the carried one)
        const bool is_last = i == last, reduced = !is_last && s.warm_start_dims > 0;
        const bool carried = is_last && reduced_all && s.stages[i].iterations == 0;
        flop += 2.0 * s.stages[i].rows * (reduced ? d : D) * (i == 0 ? double(c.clusters) : carried ? among : N);
        if (reduced) flop += double(s.stages[i].rows) * D * ((i == 0 ? D : 0.0) + 2 * d);
    }
    for (std::size_t l = 1; l < c.levels.size(); ++l) {
        std::size_t valid = 0;
        for (auto v : c.levels[l].valid) valid += v;
        flop += 2.0 * valid * D * N;
    }
    return flop / 1e9;
}

nlohmann::json stats_json(const CompressStats& s, const CompressedSlf& c, int candidates) {
    nlohmann::json stages = nlohmann::json::array();
    for (const auto& st : s.stages) stages.push_back({{"rows", st.rows}, {"iterations", st.iterations}, {"seconds", st.seconds}});
    return {{"seconds_compress", s.seconds_total},
            {"seconds_prepare", s.seconds_prepare},
            {"seconds_resample", s.seconds_resample},
            {"seconds_fit", s.seconds_fit},
            {"seconds_fit_seeding", s.seconds_seeding},
            {"seconds_fit_checkpoint", s.seconds_checkpoint},
            {"fit_stages", stages},
            {"seconds_rim_fill", s.seconds_rim},
            {"seconds_levels", s.seconds_levels},
            {"seconds_quantise_dilate", s.seconds_quantise},
            {"iterations", iterations_json(s.iterations)},
            {"warm_start_iterations", iterations_json(s.warm_start_iterations)},
            {"gflop", run_gflop(s, c, candidates)}};
}

// Compression ratios of `c` (written to `file`) against the raw data `slf`.
nlohmann::json ratios_json(const SurfaceLightField& slf, const CompressedSlf& c, const fs::path& file) {
    Metrics m = compute_metrics(slf, c);
    std::error_code ec;
    m.file_bytes = fs::file_size(file, ec);
    m.zip_half_bytes = zip_half_exr_bytes(slf);
    const double valid_half = double(slf.valid_count()) * double(slf.direction_count()) * 3 * 2;
    return {{"relative_rms", m.relative_rms},
            {"psnr_db", m.psnr_db},
            {"payload_bytes", m.payload_bytes},
            {"file_bytes", m.file_bytes},
            {"raw_half_bytes", m.raw_half_bytes},
            {"valid_texels_half_bytes", valid_half},
            {"zip_half_exr_bytes", m.zip_half_bytes},
            {"ratio_raw_half_over_file", m.ratio_raw_half()},
            {"ratio_valid_half_over_payload", valid_half / double(m.payload_bytes)},
            {"ratio_valid_half_over_file", valid_half / double(m.file_bytes)},
            {"ratio_zip_half_over_file", m.ratio_zip_half()},
            {"ratio_zip_half_over_payload", double(m.zip_half_bytes) / double(m.payload_bytes)}};
}

struct Timed {
    CompressResult result;
    double seconds_compress_and_write = 0, seconds_write = 0;
};

// compress + write as `slf compress` does (checkpoint on, removed after the write).
Timed compress_and_write(const SurfaceLightField& slf, CompressOptions o, const fs::path& out) {
    Timed t;
    o.fit.checkpoint = out.string() + ".ckpt";
    remove_fit_checkpoint(o.fit.checkpoint);
    t.seconds_compress_and_write = bench::time_seconds([&] {
        t.result = compress(slf, o);
        t.seconds_write = bench::time_seconds([&] { write_slfc(out, t.result.compressed); });
        remove_fit_checkpoint(o.fit.checkpoint);
    });
    return t;
}

// One schedule run with seeds 1..seeds (the k-means++ seeding decides which local minimum a fit
// ends in: at paper scale the relative RMS differs by up to 9% from seed to seed, more than the
// schedules differ, so both the time and the error are medians over seeds, not repeats of one).
struct ScheduleRuns {
    std::vector<double> totals, rms;
    Timed first;  // seed 1
    nlohmann::json quality_first, runs = nlohmann::json::array();
};

ScheduleRuns run_schedule(const SurfaceLightField& slf, const fs::path& work, const std::string& name, const CompressOptions& base,
                          int seeds, double read_seconds) {
    ScheduleRuns out;
    for (int s = 1; s <= seeds; ++s) {
        CompressOptions o = base;
        o.fit.seed = static_cast<std::uint64_t>(s);
        const fs::path file = work / fmt::format("{}_seed{}.slfc", name, s);
        Timed t = compress_and_write(slf, o, file);
        const nlohmann::json q = ratios_json(slf, t.result.compressed, file);
        out.totals.push_back(t.seconds_compress_and_write + read_seconds);
        out.rms.push_back(q["relative_rms"].get<double>());
        out.runs.push_back({{"seed", s},
                            {"seconds_compress_and_write", t.seconds_compress_and_write},
                            {"seconds_write", t.seconds_write},
                            {"relative_rms", q["relative_rms"]},
                            {"warm_start_iterations", t.result.stats.warm_start_iterations.size()},
                            {"warm_start_dims", t.result.stats.warm_start_dims},
                            {"iterations", t.result.stats.iterations.size()}});
        if (s == 1) out.first = std::move(t), out.quality_first = q;
    }
    return out;
}

// The default schedule against the same with the reduced stage's reassignment among all clusters
// (no candidates: the exhaustive SGEMM) and against the reference schedule (previous_schedule),
// each over the same seeds, on the same data.
nlohmann::json schedules_json(const SurfaceLightField& slf, const fs::path& work, const std::string& name, int seeds, double read_seconds,
                              CompressResult* keep = nullptr) {
    ScheduleRuns now = run_schedule(slf, work, name, CompressOptions{}, seeds, read_seconds);
    CompressOptions exhaustive;
    exhaustive.fit.candidates = 0;
    ScheduleRuns full_dims = run_schedule(slf, work, name + "_exhaustive", exhaustive, std::min(seeds, kAblationSeeds), read_seconds);
    ScheduleRuns before = run_schedule(slf, work, name + "_previous", previous_schedule(), seeds, read_seconds);
    const double t_now = bench::median(now.totals), t_full = bench::median(full_dims.totals), t_before = bench::median(before.totals);
    const double rms_now = bench::median(now.rms), rms_full = bench::median(full_dims.rms), rms_before = bench::median(before.rms);
    // Paired by seed (see kPaperSeeds): the geometric mean of the per-seed ratios and the
    // standard error of its logarithm.
    std::vector<double> per_seed, log_ratio;
    for (std::size_t i = 0; i < now.rms.size(); ++i)
        per_seed.push_back(now.rms[i] / before.rms[i]), log_ratio.push_back(std::log(per_seed.back()));
    double mean_log = 0, var_log = 0;
    for (double v : log_ratio) mean_log += v / static_cast<double>(log_ratio.size());
    for (double v : log_ratio)
        var_log += (v - mean_log) * (v - mean_log) / std::max<double>(1.0, static_cast<double>(log_ratio.size()) - 1);
    const double rms_ratio = std::exp(mean_log);
    const double rms_ratio_se = std::sqrt(var_log / static_cast<double>(log_ratio.size()));
    const double rms_ratio_of_medians = rms_now / rms_before;
    // The exhaustive ablation over its seeds, against the default schedule's same seeds.
    const double rms_now_ablation_seeds = bench::median(
        std::vector<double>(now.rms.begin(), now.rms.begin() + static_cast<std::ptrdiff_t>(full_dims.rms.size())));
    const int candidates = CompressOptions{}.fit.candidates;
    const double gflop = run_gflop(now.first.result.stats, now.first.result.compressed, candidates);
    nlohmann::json breakdown = stats_json(now.first.result.stats, now.first.result.compressed, candidates);
    breakdown["seconds_read"] = read_seconds;
    breakdown["seconds_write"] = now.first.seconds_write;
    breakdown["warm_start_dims"] = now.first.result.stats.warm_start_dims;
    nlohmann::json j = {
        {"seeds", seeds},
        {"end_to_end_seconds_median", t_now},
        {"end_to_end_seconds_runs", now.totals},
        {"relative_rms_median", rms_now},
        {"runs", now.runs},
        {"seconds_read", read_seconds},
        {"breakdown_seed_1", breakdown},
        {"quality_seed_1", now.quality_first},
        {"gflop_seed_1", gflop},
        {"exhaustive_reduced_stage",
         {{"end_to_end_seconds_median", t_full},
          {"relative_rms_median", rms_full},
          {"runs", full_dims.runs},
          {"breakdown_seed_1", stats_json(full_dims.first.result.stats, full_dims.first.result.compressed, exhaustive.fit.candidates)}}},
        {"previous_schedule",
         {{"end_to_end_seconds_median", t_before},
          {"relative_rms_median", rms_before},
          {"runs", before.runs},
          {"breakdown_seed_1", stats_json(before.first.result.stats, before.first.result.compressed, 0)},
          {"quality_seed_1", before.quality_first},
          {"gflop_seed_1", run_gflop(before.first.result.stats, before.first.result.compressed, 0)}}},
        {"speedup_over_previous", t_before / t_now},
        {"speedup_over_exhaustive", t_full / t_now},
        {"relative_rms_over_previous", rms_ratio},
        {"relative_rms_over_previous_statistic", "geometric mean of the per-seed ratios (paired by seed)"},
        {"relative_rms_over_previous_log_standard_error", rms_ratio_se},
        {"relative_rms_over_previous_median_of_ratios", bench::median(per_seed)},
        {"relative_rms_over_previous_ratio_of_medians", rms_ratio_of_medians},
        {"relative_rms_over_exhaustive", rms_now_ablation_seeds / rms_full},
        {"exhaustive_seeds", full_dims.rms.size()},
        {"relative_rms_over_previous_seed_1", now.rms.front() / before.rms.front()},
        {"target_seconds_at_most", kTargetSeconds},
        {"target_relative_rms_over_previous_at_most", kTargetRmsRatio},
        {"met_time", t_now <= kTargetSeconds},
        {"met_quality", rms_ratio <= kTargetRmsRatio}};
    j["relative_rms_over_previous_per_seed"] = per_seed;
    if (seeds > 3) {
        const auto first3 = [](const std::vector<double>& v) { return bench::median(std::vector<double>(v.begin(), v.begin() + 3)); };
        j["relative_rms_over_previous_seeds_1_3"] = first3(now.rms) / first3(before.rms);
        j["end_to_end_seconds_median_seeds_1_3"] = first3(now.totals);
    }
    if (keep) *keep = std::move(now.first.result);
    std::printf(
        "%s: medians over %d seeds: %.1f s end to end, relative RMS %.5f; reduced stage among all clusters %.1f s, %.5f "
        "(%zu seeds); previous schedule %.1f s, %.5f (per-seed ratios: geometric mean %.4f, log standard error %.4f; "
        "ratio of medians %.4f)\n",
        name.c_str(), seeds, t_now, rms_now, t_full, rms_full, full_dims.rms.size(), t_before, rms_before, rms_ratio, rms_ratio_se,
        rms_ratio_of_medians);
    std::fflush(stdout);
    return j;
}

// Global PCA relative RMS at the payload bytes of `target` (log-log interpolation over K).
nlohmann::json pca_at_equal_bytes(const SurfaceLightField& slf, const CompressOptions& base, std::uint64_t target_bytes,
                                  double local_rms) {
    RdStudy study;
    nlohmann::json runs = nlohmann::json::array();
    for (int k = 1; k <= 64; ++k) {
        CompressOptions o = base;
        o.method = CompressionMethod::Pca;
        o.fit.clusters = 1;
        o.fit.components = k;
        CompressResult r = compress(slf, o);
        RdPoint p;
        p.method = CompressionMethod::Pca;
        p.clusters = 1, p.components = k;
        p.payload_bytes = r.compressed.payload_bytes();
        p.relative_rms = compute_metrics(slf, r.compressed).relative_rms;
        study.points.push_back(p);
        runs.push_back({{"components", k}, {"payload_bytes", p.payload_bytes}, {"relative_rms", p.relative_rms}});
        if (p.payload_bytes >= target_bytes) break;
    }
    auto at = error_at_bytes(study, CompressionMethod::Pca, target_bytes);
    return {{"pca_runs", runs},
            {"pca_relative_rms_at_equal_bytes", at ? nlohmann::json(*at) : nlohmann::json(nullptr)},
            {"local_pca_relative_rms", local_rms},
            {"ratio_local_over_pca", at ? nlohmann::json(local_rms / *at) : nlohmann::json(nullptr)},
            {"target_ratio_at_most", 0.5},
            {"met", at ? nlohmann::json(local_rms / *at <= 0.5) : nlohmann::json(nullptr)}};
}

// One reassignment pass against SGEMM of the same shape: whole (into an n x N result) and
// blocked like the pass (kAssignBlockRows-row blocks of pre-gathered rows into a per-thread
// buffer that stays in cache, blocks in parallel), median of kPassRepeats each.
nlohmann::json pass_vs_sgemm(const SurfaceLightField& slf, const CompressedSlf& compressed) {
    const std::vector<std::uint32_t> cols = domain_columns(slf.directions());
    FitData d;
    d.data = slf.data();
    d.stride = slf.texel_stride();
    d.columns = cols;
    for (std::uint32_t t = 0; t < slf.texel_count(); ++t)
        if (slf.valid(t)) d.rows.push_back(t);
    const LocalPcaModel model = model_of(compressed, cols);
    const std::size_t n = d.rows.size(), D = cols.size(), N = static_cast<std::size_t>(model.clusters) * (model.components + 1);
    const double gflop = 2.0 * double(n) * double(D) * double(N) / 1e9;
    std::vector<float> x(n * D), m(D * N);
    for (std::size_t r = 0; r < n; ++r)
        for (std::size_t j = 0; j < D; ++j) x[r * D + j] = slf.texel(d.rows[r])[cols[j]];
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(-1, 1);
    for (auto& v : m) v = u(rng);
    auto blocked = [&] {
        const std::size_t blocks = (n + kAssignBlockRows - 1) / kAssignBlockRows;
        parallel_for(blocks, 1, [&](std::size_t b0, std::size_t b1) {
            thread_local std::vector<float> c;
            c.resize(kAssignBlockRows * N);
            for (std::size_t b = b0; b < b1; ++b) {
                const std::size_t r0 = b * kAssignBlockRows, nb = std::min(n, r0 + kAssignBlockRows) - r0;
                cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, static_cast<int>(nb), static_cast<int>(N), static_cast<int>(D),
                            1.0f, x.data() + r0 * D, static_cast<int>(D), m.data(), static_cast<int>(N), 0.0f, c.data(),
                            static_cast<int>(N));
            }
        });
    };
    auto repeat = [&](auto&& f) {
        f();  // warm-up
        std::vector<double> t;
        for (int i = 0; i < kPassRepeats; ++i) t.push_back(bench::time_seconds(f));
        return bench::median(t);
    };
    nlohmann::json j = {{"shape", fmt::format("{} x {} times {} x {}", n, D, D, N)},
                        {"gflop", gflop},
                        {"repeats", kPassRepeats},
                        {"statistic", "median"}};
    Assignment a;
    for (int threads : {2, 1}) {
        ThreadLimit limit(threads);
        openblas_set_num_threads(1);
        const double pass = repeat([&] { assign_rows(d, model, a); });
        const double block = repeat(blocked);
        const std::string t = threads == 1 ? "1_thread" : "2_threads";
        j["pass_seconds_" + t] = pass;
        j["blocked_sgemm_seconds_" + t] = block;
        j["blocked_sgemm_gflops_" + t] = gflop / block;
        j["ratio_pass_over_blocked_sgemm_" + t] = pass / block;
    }
    // The whole product into an n x N result (2 GB at paper scale), OpenBLAS threading.
    {
        std::vector<float> c(n * N);
        auto whole = [&] {
            cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, static_cast<int>(n), static_cast<int>(N), static_cast<int>(D), 1.0f,
                        x.data(), static_cast<int>(D), m.data(), static_cast<int>(N), 0.0f, c.data(), static_cast<int>(N));
        };
        openblas_set_num_threads(2);
        const double w2 = repeat(whole);
        openblas_set_num_threads(1);
        j["whole_sgemm_seconds_2_threads"] = w2;
        j["whole_sgemm_gflops_2_threads"] = gflop / w2;
        j["ratio_pass_over_whole_sgemm_2_threads"] = j["pass_seconds_2_threads"].get<double>() / w2;
    }
    j["target_ratio_at_most"] = 2;
    j["met"] = j["ratio_pass_over_blocked_sgemm_2_threads"].get<double>() <= 2;
    std::printf("reassignment pass %.3f s vs blocked sgemm %.3f s (%.0f GFLOP/s), 2 threads\n", j["pass_seconds_2_threads"].get<double>(),
                j["blocked_sgemm_seconds_2_threads"].get<double>(), j["blocked_sgemm_gflops_2_threads"].get<double>());
    std::fflush(stdout);
    return j;
}

}  // namespace

int main(int argc, char** argv) {
    bench::Args args = bench::parse_args(argc, argv);
    const int side = std::getenv("SLF_BENCH_SIZE") ? std::atoi(std::getenv("SLF_BENCH_SIZE")) : 1024;
    const bool quick = std::getenv("SLF_BENCH_QUICK") != nullptr;
    const fs::path cache_dir = (args.out.has_parent_path() ? args.out.parent_path() : fs::path(".")) / "cache";
    nlohmann::json out = {
        {"machine", bench::machine_json()}, {"bench", "compress"}, {"threads", 2}, {"load_average_start", load_average()}};
    ThreadLimit two(2);

    // --- paper scale, synthetic SLF ----------------------------------------------------------
    SurfaceLightField slf;
    const double t_synth = bench::time_seconds([&] { slf = SynthObject().make_slf(side, side, DirectionSet::parabolic(8)); });
    const fs::path input = args.work / "paper.exr";
    write_slf_exr(input, slf);  // the input of `slf compress`: HALF, ZIP
    SurfaceLightField read_back;
    const double t_read = bench::time_seconds([&] { read_back = read_slf_exr(input); });
    read_back = SurfaceLightField();
    const double raw = static_cast<double>(slf.raw_float_bytes());
    CompressResult paper;
    out["paper_scale"] = schedules_json(slf, args.work, "paper", quick ? kRepeats : kPaperSeeds, t_read, &paper);
    out["paper_scale"]["texels"] = slf.texel_count();
    out["paper_scale"]["valid_texels"] = paper.stats.valid_texels;
    out["paper_scale"]["weighted_dims"] = paper.stats.weighted_dims;
    out["paper_scale"]["directions"] = "parabolic:8";
    out["paper_scale"]["clusters"] = 128;
    out["paper_scale"]["components"] = 4;
    out["paper_scale"]["synth_seconds"] = t_synth;
    out["paper_scale"]["peak_rss_bytes"] = bench::peak_rss_bytes();
    out["paper_scale"]["peak_over_raw"] = bench::peak_rss_bytes() / raw;
    out["paper_scale"]["raw_float_bytes"] = raw;

    // --- reassignment pass vs SGEMM -----------------------------------------------------------
    out["reassignment_vs_sgemm"] = pass_vs_sgemm(slf, paper.compressed);
    {
        // The physical limit: the run's flops at the blocked SGEMM's throughput.
        const double gflop = out["paper_scale"]["gflop_seed_1"].get<double>();
        const double rate = out["reassignment_vs_sgemm"]["blocked_sgemm_gflops_2_threads"].get<double>();
        const double fit = paper.stats.seconds_fit;
        out["paper_scale"]["sgemm_bound"] = {{"gflop", gflop},
                                             {"blocked_sgemm_gflops_2_threads", rate},
                                             {"seconds_at_sgemm_rate", gflop / rate},
                                             {"seconds_fit_and_levels", fit + paper.stats.seconds_levels},
                                             {"fraction_of_sgemm_rate", (gflop / rate) / (fit + paper.stats.seconds_levels)}};
    }

    // --- thread speed-up of the whole compression ------------------------------------------------
    if (!quick) {
        CompressResult one;
        double t1 = 0, t2 = 0;
        {
            ThreadLimit limit(1);
            t1 = bench::time_seconds([&] { one = compress(slf, CompressOptions{}); });
        }
        t2 = bench::time_seconds([&] { paper = compress(slf, CompressOptions{}); });
        out["thread_speedup"] = {{"compress_seconds_1_thread", t1},
                                 {"compress_seconds_2_threads", t2},
                                 {"speedup", t1 / t2},
                                 {"identical_results", one.compressed.bases == paper.compressed.bases &&
                                                           one.compressed.levels[0].cluster == paper.compressed.levels[0].cluster &&
                                                           one.compressed.levels[0].weights == paper.compressed.levels[0].weights}};
        std::printf("1 thread %.1f s, 2 threads %.1f s\n", t1, t2);
        std::fflush(stdout);
    }

    // --- quality: local PCA vs global PCA at equal bytes ------------------------------------------
    if (!quick) {
        const Metrics pm = compute_metrics(slf, paper.compressed);
        out["quality_paper_scale"] = pca_at_equal_bytes(slf, CompressOptions{}, pm.payload_bytes, pm.relative_rms);
        SurfaceLightField demo = SynthObject().make_slf(256, 256, DirectionSet::parabolic(8));
        CompressResult lp = compress(demo, CompressOptions{});
        Metrics lm = compute_metrics(demo, lp.compressed);
        out["quality_demo_256"] = pca_at_equal_bytes(demo, CompressOptions{}, lm.payload_bytes, lm.relative_rms);
        out["quality_demo_256"]["local_pca_payload_bytes"] = lm.payload_bytes;
    }
    slf = SurfaceLightField();
    paper = CompressResult{};

    // --- the path-traced cushion Lo ---------------------------------------------------------------
    {
        nlohmann::json li_info;
        SurfaceLightField lo;
        {
            ProjectedIncoming li = bench::cushion_projected_li(cache_dir, side, li_info);
            SyntheticBtfOptions bo;
            Btf btf = make_synthetic_btf("leather-light", bo);
            const ProjectedBtf pb = project_btf(btf, li.directions, DirectionSet::parabolic(8), li.basis);
            lo = convolve(li, pb, {kCushionUvScale});
        }
        const fs::path lo_file = args.work / "cushion_lo.exr";
        write_slf_exr(lo_file, lo);
        SurfaceLightField back;
        const double t_lo_read = bench::time_seconds([&] { back = read_slf_exr(lo_file); });
        back = SurfaceLightField();
        out["cushion_lo"] = schedules_json(lo, args.work, "cushion", quick ? 1 : kCushionSeeds, t_lo_read);
        out["cushion_lo"]["incoming"] = li_info;
        out["cushion_lo"]["btf"] = "leather-light (synthetic, 64 x 64 tile)";
        out["cushion_lo"]["uv_scale"] = kCushionUvScale;
        out["cushion_lo"]["valid_texels"] = lo.valid_count();
    }
    out["load_average_end"] = load_average();
    bench::write_json(args, out);
    return 0;
}
