// Generation benchmark: Lo = integral f* Li over 768 hemicube directions into 64 parabolic view
// directions, naive quadrature vs spherical harmonics (orders 3..10) vs Haar wavelets (k = 16..256),
// with Li and the BTF projected once (costs reported separately), on the same data in the same
// run, on the built-in cushion-box's baked incoming SLF (mirroring walls: high-frequency light).
// The material swap (generation + compression) is bench/swap.cpp. Writes JSON (--out), and beside it generate.md (table)
// and generate.png (error vs coefficients plot).
#include "bench_util.h"

#include <fmt/format.h>

#include "slf/bake/bake.h"
#include "slf/core/image.h"
#include "slf/core/parallel.h"
#include "slf/generate/generator.h"
#include "slf/material/synthetic.h"
#include "slf/scene/builtin.h"
#include "slf/slf/exr_io.h"

#include <cmath>
#include <fstream>

using namespace slf;

namespace {

constexpr int kAtlas = 64;           // texels per side for the basis comparison
constexpr int kBtfSize = 16;
constexpr int kThreads = 2;
constexpr double kTargetError = 0.02, kTargetSpeedup = 20;
constexpr int kRepeats = 5;          // convolutions timed as the best of kRepeats
constexpr int kBakeSpp = 4;          // the cushion-box incoming bake for the basis comparison

struct Row {
    std::string basis;
    int coefficients = 0;
    double project_li = 0, project_btf = 0, convolve = 0, error = 0, speedup = 0;
};

void plot(const std::vector<Row>& rows, const std::filesystem::path& path) {
    const int w = 720, h = 420, x0 = 70, y0 = 30, pw = 600, ph = 320;
    Image8 img(w, h, Rgb8{255, 255, 255});
    img.fill_rect(x0, y0 + ph, pw, 1, Rgb8{0, 0, 0});
    img.fill_rect(x0, y0, 1, ph, Rgb8{0, 0, 0});
    const double lx0 = std::log2(8.0), lx1 = std::log2(512.0), ly0 = -5, ly1 = 0;  // error 1e-5 .. 1
    auto px = [&](double c) { return x0 + static_cast<int>((std::log2(c) - lx0) / (lx1 - lx0) * pw); };
    auto py = [&](double e) { return y0 + ph - static_cast<int>((std::log10(std::max(e, 1e-5)) - ly0) / (ly1 - ly0) * ph); };
    for (int e = -5; e <= 0; ++e) {
        img.fill_rect(x0 - 4, py(std::pow(10.0, e)), pw + 4, 1, Rgb8{220, 220, 220});
        img.draw_text(8, py(std::pow(10.0, e)) - 4, fmt::format("1e{}", e), Rgb8{0, 0, 0});
    }
    for (int c : {9, 16, 32, 64, 100, 128, 256}) {
        img.fill_rect(px(c), y0, 1, ph, Rgb8{235, 235, 235});
        img.draw_text(px(c) - 8, y0 + ph + 8, std::to_string(c), Rgb8{0, 0, 0});
    }
    img.fill_rect(x0, py(kTargetError), pw, 1, Rgb8{200, 0, 0});
    img.draw_text(x0 + pw - 90, py(kTargetError) - 12, "2% target", Rgb8{200, 0, 0});
    auto series = [&](const std::string& prefix, Rgb8 colour, int label_y) {
        int lx = -1, ly = -1;
        for (const Row& r : rows) {
            if (r.basis.rfind(prefix, 0) != 0) continue;
            const int x = px(r.coefficients), y = py(r.error);
            img.fill_rect(x - 3, y - 3, 7, 7, colour);
            if (lx >= 0)
                for (int i = 0; i <= 40; ++i) img.fill_rect(lx + (x - lx) * i / 40, ly + (y - ly) * i / 40, 2, 2, colour);
            lx = x, ly = y;
        }
        img.draw_text(x0 + 10, label_y, prefix == "sh" ? "spherical harmonics (order^2 coefficients)" : "Haar wavelets (k kept)", colour);
    };
    series("sh", Rgb8{20, 80, 200}, y0 + ph - 40);
    series("wavelet", Rgb8{20, 150, 40}, y0 + ph - 25);
    img.draw_text(x0, 8, "relative RMS error vs naive quadrature, by coefficients per channel", Rgb8{0, 0, 0}, 1);
    write_png(path, img);
}

}  // namespace

int main(int argc, char** argv) {
    const bench::Args args = bench::parse_args(argc, argv);
    ThreadLimit limit(kThreads);
    nlohmann::json out = {{"benchmark", "generate"}, {"machine", bench::machine_json()}, {"threads", kThreads}};
    const DirectionSet incoming = DirectionSet::hemicube(), views = DirectionSet::parabolic(8);
    BakeOptions bo;
    bo.width = bo.height = kAtlas;
    bo.directions = incoming;
    bo.spp = kBakeSpp;
    SurfaceLightField li;
    const double t_bake = bench::time_seconds([&] { li = bake_incoming(make_cushion_box(), bo); });
    out["incoming"] = {{"source", fmt::format("cushion-box, slf bake incoming --size {} --directions {} --spp {}", kAtlas,
                                              incoming.name(), kBakeSpp)},
                       {"seconds_bake", t_bake}, {"atlas", kAtlas}, {"directions", incoming.name()}, {"views", views.name()}};
    SyntheticBtfOptions so;
    so.size = kBtfSize;
    Btf btf;
    out["btf"] = {{"preset", "leather-light"}, {"size", kBtfSize},
                  {"seconds_render", bench::time_seconds([&] { btf = make_synthetic_btf("leather-light", so); })}};
    const GenerateOptions go{2.0f};

    auto best_convolve = [&](const ProjectedIncoming& pi, const ProjectedBtf& pb, SurfaceLightField& lo) {
        double best = 1e30;
        for (int r = 0; r < kRepeats; ++r) best = std::min(best, bench::time_seconds([&] { lo = convolve(pi, pb, go); }));
        return best;
    };
    std::vector<Row> rows;
    SurfaceLightField naive;
    {
        Row r{"naive", static_cast<int>(incoming.size())};
        ProjectedIncoming pi;
        ProjectedBtf pb;
        r.project_li = bench::time_seconds([&] { pi = project_incoming(li, BasisSpec::naive()); });
        r.project_btf = bench::time_seconds([&] { pb = project_btf(btf, incoming, views, BasisSpec::naive()); });
        r.convolve = best_convolve(pi, pb, naive);
        r.speedup = 1;
        rows.push_back(r);
    }
    const double naive_seconds = rows[0].convolve;
    for (int order = 3; order <= 10; ++order) {
        Row r{fmt::format("sh:{}", order), order * order};
        ProjectedIncoming pi;
        ProjectedBtf pb;
        SurfaceLightField lo;
        r.project_li = bench::time_seconds([&] { pi = project_incoming(li, BasisSpec::spherical_harmonics(order)); });
        r.project_btf = bench::time_seconds([&] { pb = project_btf(btf, incoming, views, BasisSpec::spherical_harmonics(order)); });
        r.convolve = best_convolve(pi, pb, lo);
        r.error = relative_rms_error(lo, naive);
        r.speedup = naive_seconds / r.convolve;
        rows.push_back(r);
    }
    {
        ProjectedIncoming dense;
        ProjectedBtf pb;
        const double t_li = bench::time_seconds([&] { dense = project_incoming(li, BasisSpec::wavelet(0)); });
        const double t_btf = bench::time_seconds([&] { pb = project_btf(btf, incoming, views, BasisSpec::wavelet(0)); });
        for (int k : {16, 32, 64, 128, 256}) {
            Row r{fmt::format("wavelet:{}", k), k};
            ProjectedIncoming pi;
            SurfaceLightField lo;
            r.project_li = t_li + bench::time_seconds([&] { pi = keep_largest(dense, static_cast<std::size_t>(k)); });
            r.project_btf = t_btf;
            r.convolve = best_convolve(pi, pb, lo);
            r.error = relative_rms_error(lo, naive);
            r.speedup = naive_seconds / r.convolve;
            rows.push_back(r);
        }
    }
    nlohmann::json table = nlohmann::json::array();
    std::string md = "| basis | coefficients | project Li (s) | project BTF (s) | convolve (s) | speed-up vs naive | rel. RMS error |\n"
                     "|---|---:|---:|---:|---:|---:|---:|\n";
    const Row* best = nullptr;
    for (const Row& r : rows) {
        table.push_back({{"basis", r.basis}, {"coefficients", r.coefficients}, {"seconds_project_li", r.project_li},
                         {"seconds_project_btf", r.project_btf}, {"seconds_convolve", r.convolve}, {"speedup", r.speedup},
                         {"relative_rms_error", r.error}});
        md += fmt::format("| {} | {} | {:.3f} | {:.3f} | {:.4f} | {:.1f}x | {:.2f}% |\n", r.basis, r.coefficients, r.project_li,
                          r.project_btf, r.convolve, r.speedup, 100 * r.error);
        if (r.basis != "naive" && r.error <= kTargetError && (!best || r.speedup > best->speedup)) best = &r;
    }
    out["table"] = table;
    out["target"] = {{"max_error", kTargetError}, {"min_speedup", kTargetSpeedup},
                     {"best_basis_within_error", best ? best->basis : "none"},
                     {"best_speedup_within_error", best ? best->speedup : 0.0},
                     {"met", best && best->speedup >= kTargetSpeedup}};

    // The material swap (generation + compression on 512 x 512 texels) is bench/swap.cpp.
    const std::filesystem::path base = args.out.parent_path().empty() ? std::filesystem::path(".") : args.out.parent_path();
    std::ofstream(base / "generate.md") << md;
    plot(rows, base / "generate.png");
    out["peak_rss_bytes"] = bench::peak_rss_bytes();
    bench::write_json(args, out);
    return 0;
}
