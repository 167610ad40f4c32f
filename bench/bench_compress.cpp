// Benchmarks of the compressor against the targets of issue 3:
//  * paper scale (1024 x 1024 texels, parabolic 8 x 8, RGB, 128 clusters x 4 components): whole
//    compression time (target <= 60 s on 2 cores) and peak memory (target <= 3x raw float data);
//  * one reassignment pass vs one cblas_sgemm of the same shape (n x D times D x C(K+1)),
//    both at 1 and 2 threads (target: pass <= 2x SGEMM);
//  * speed-up of the whole compression from 1 to 2 threads;
//  * local PCA vs global PCA at equal payload bytes on the synthetic SLF (target: error <= 1/2).
// Environment: SLF_BENCH_SIZE overrides the paper-scale atlas side (default 1024).
#include "bench_util.h"

#include "slf/compress/compressor.h"
#include "slf/compress/metrics.h"
#include "slf/compress/rd_study.h"
#include "slf/compress/slfc_io.h"
#include "slf/core/parallel.h"
#include "slf/slf/synth.h"

#include <cblas.h>
#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>

using namespace slf;

namespace {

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
        a.push_back({{"iteration", it.iteration}, {"relative_rms", it.relative_rms}, {"moved", it.moved}, {"seconds", it.seconds},
                     {"accepted", it.accepted}});
    return a;
}

// Global PCA relative RMS at the payload bytes of `target` (log-log interpolation over K).
nlohmann::json pca_at_equal_bytes(const SurfaceLightField& slf, const CompressOptions& base, std::uint64_t target_bytes,
                                  double local_rms) {
    RdStudy study;
    nlohmann::json runs = nlohmann::json::array();
    for (int k = 1; k <= 64; ++k) {
        CompressOptions o = base;
        o.method = CompressionMethod::Pca;
        o.clusters = 1;
        o.components = k;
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

}  // namespace

int main(int argc, char** argv) {
    bench::Args args = bench::parse_args(argc, argv);
    const int side = std::getenv("SLF_BENCH_SIZE") ? std::atoi(std::getenv("SLF_BENCH_SIZE")) : 1024;
    nlohmann::json out = {{"machine", bench::machine_json()}, {"bench", "compress"}};

    // --- paper scale -------------------------------------------------------------------------
    SurfaceLightField slf;
    const double t_synth = bench::time_seconds([&] { slf = SynthObject().make_slf(side, side, DirectionSet::parabolic(8)); });
    const double raw = static_cast<double>(slf.raw_float_bytes());
    const double rss_with_data = bench::current_rss_bytes();
    CompressOptions po;  // defaults: local PCA 128 x 4, HALF weights, full mip chain
    CompressResult paper;
    double t_whole2 = 0;
    {
        ThreadLimit limit(2);
        t_whole2 = bench::time_seconds([&] {
            paper = compress(slf, po);
            write_slfc(args.work / "paper.slfc", paper.compressed);
        });
    }
    const double peak = bench::peak_rss_bytes();
    Metrics pm = compute_metrics(slf, paper.compressed);
    std::error_code ec;
    pm.file_bytes = std::filesystem::file_size(args.work / "paper.slfc", ec);
    pm.zip_half_bytes = zip_half_exr_bytes(slf);
    out["paper_scale"] = {
        {"texels", slf.texel_count()}, {"valid_texels", paper.stats.valid_texels}, {"directions", "parabolic:8"},
        {"weighted_dims", paper.stats.weighted_dims}, {"clusters", 128}, {"components", 4},
        {"synth_seconds", t_synth}, {"threads", 2},
        {"compress_and_write_seconds", t_whole2}, {"target_seconds_at_most", 60}, {"met_time", t_whole2 <= 60},
        {"seconds_fit", paper.stats.seconds_fit}, {"seconds_levels", paper.stats.seconds_levels},
        {"seconds_quantise_dilate", paper.stats.seconds_quantise},
        {"iterations", iterations_json(paper.stats.iterations)},
        {"warm_start_iterations", iterations_json(paper.stats.warm_start_iterations)},
        {"raw_float_bytes", raw}, {"rss_with_data_bytes", rss_with_data}, {"peak_rss_bytes", peak},
        {"peak_over_raw", peak / raw}, {"target_peak_over_raw_at_most", 3}, {"met_memory", peak / raw <= 3},
        {"relative_rms", pm.relative_rms}, {"psnr_db", pm.psnr_db}, {"max_error", pm.max_error},
        {"payload_bytes", pm.payload_bytes}, {"file_bytes", pm.file_bytes}, {"raw_half_bytes", pm.raw_half_bytes},
        {"zip_half_bytes", pm.zip_half_bytes}, {"ratio_raw_half", pm.ratio_raw_half()}, {"ratio_zip_half", pm.ratio_zip_half()}};
    std::printf("paper scale: %.1f s, peak %.2fx raw, relative RMS %.5f\n", t_whole2, peak / raw, pm.relative_rms);
    std::fflush(stdout);

    // --- reassignment pass vs SGEMM ------------------------------------------------------------
    {
        const std::vector<std::uint32_t> cols = domain_columns(slf.directions());
        FitData d;
        d.data = slf.data();
        d.stride = slf.texel_stride();
        d.columns = cols;
        for (std::uint32_t t = 0; t < slf.texel_count(); ++t)
            if (slf.valid(t)) d.rows.push_back(t);
        LocalPcaModel model = model_of(paper.compressed, cols);
        const std::size_t n = d.rows.size(), D = cols.size(), N = static_cast<std::size_t>(model.clusters) * (model.components + 1);
        double pass1 = 0, pass2 = 0;
        {
            ThreadLimit limit(2);
            assign_rows(d, model);  // warm-up
            pass2 = bench::time_seconds([&] { assign_rows(d, model); });
        }
        {
            ThreadLimit limit(1);
            pass1 = bench::time_seconds([&] { assign_rows(d, model); });
        }
        std::vector<float> x(n * D), m(D * N), c(n * N);
        for (std::size_t r = 0; r < n; ++r)
            for (std::size_t j = 0; j < D; ++j) x[r * D + j] = slf.texel(d.rows[r])[cols[j]];
        std::mt19937 rng(1);
        std::uniform_real_distribution<float> u(-1, 1);
        for (auto& v : m) v = u(rng);
        auto sgemm = [&] {
            cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, static_cast<int>(n), static_cast<int>(N), static_cast<int>(D),
                        1.0f, x.data(), static_cast<int>(D), m.data(), static_cast<int>(N), 0.0f, c.data(), static_cast<int>(N));
        };
        openblas_set_num_threads(2);
        sgemm();  // warm-up (pages of c)
        const double g2 = bench::time_seconds(sgemm);
        openblas_set_num_threads(1);
        const double g1 = bench::time_seconds(sgemm);
        const double gflop = 2.0 * double(n) * double(D) * double(N) / 1e9;
        out["reassignment_vs_sgemm"] = {
            {"shape", fmt::format("{} x {} times {} x {}", n, D, D, N)}, {"gflop", gflop},
            {"pass_seconds_2_threads", pass2}, {"sgemm_seconds_2_threads", g2}, {"ratio_2_threads", pass2 / g2},
            {"pass_seconds_1_thread", pass1}, {"sgemm_seconds_1_thread", g1}, {"ratio_1_thread", pass1 / g1},
            {"sgemm_gflops_2_threads", gflop / g2}, {"pass_speedup_1_to_2_threads", pass1 / pass2},
            {"target_ratio_at_most", 2}, {"met", pass2 / g2 <= 2}};
        std::printf("reassignment pass %.2f s vs sgemm %.2f s (2 threads)\n", pass2, g2);
        std::fflush(stdout);
    }

    // --- thread speed-up of the whole compression ------------------------------------------------
    {
        CompressResult one;
        double t1 = 0;
        {
            ThreadLimit limit(1);
            t1 = bench::time_seconds([&] { one = compress(slf, po); });
        }
        out["thread_speedup"] = {{"compress_seconds_1_thread", t1}, {"compress_seconds_2_threads", paper.stats.seconds_total},
                                 {"speedup", t1 / paper.stats.seconds_total},
                                 {"identical_results", one.compressed.bases == paper.compressed.bases &&
                                                           one.compressed.levels[0].cluster == paper.compressed.levels[0].cluster}};
        std::printf("1 thread %.1f s, 2 threads %.1f s\n", t1, paper.stats.seconds_total);
        std::fflush(stdout);
    }

    // --- quality: local PCA vs global PCA at equal bytes ------------------------------------------
    out["quality_paper_scale"] = pca_at_equal_bytes(slf, po, pm.payload_bytes, pm.relative_rms);
    {
        SurfaceLightField demo = SynthObject().make_slf(256, 256, DirectionSet::parabolic(8));
        CompressResult lp = compress(demo, po);
        Metrics lm = compute_metrics(demo, lp.compressed);
        out["quality_demo_256"] = pca_at_equal_bytes(demo, po, lm.payload_bytes, lm.relative_rms);
        out["quality_demo_256"]["local_pca_payload_bytes"] = lm.payload_bytes;
    }
    bench::write_json(args, out);
    return 0;
}
