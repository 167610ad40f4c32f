// Generation benchmark: Lo = integral f* Li over 768 hemicube directions into 64 parabolic view
// directions, naive quadrature and the exact quadrature on the BTF's 81 light directions (basis
// `lights`, the fair baseline: the same result at 81 instead of 768 coefficients) vs spherical
// harmonics (orders 3..10) vs Haar wavelets (k = 16..256),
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

#include <algorithm>
#include <cmath>
#include <fstream>

using namespace slf;

namespace {

constexpr int kAtlas = 64;  // texels per side for the basis comparison
constexpr int kBtfSize = 16;
constexpr int kThreads = 2;
constexpr double kTargetError = 0.02, kTargetSpeedup = 20;
constexpr int kRepeats = 5;  // every timing: the median of kRepeats runs
constexpr int kBakeSpp = 4;  // the cushion-box incoming bake for the basis comparison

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
    out["incoming"] = {
        {"source", fmt::format("cushion-box, slf bake incoming --size {} --directions {} --spp {}", kAtlas, incoming.name(), kBakeSpp)},
        {"seconds_bake", t_bake},
        {"atlas", kAtlas},
        {"directions", incoming.name()},
        {"views", views.name()}};
    SyntheticBtfOptions so;
    so.size = kBtfSize;
    Btf btf;
    out["btf"] = {{"preset", "leather-light"},
                  {"size", kBtfSize},
                  {"seconds_render", bench::time_seconds([&] { btf = make_synthetic_btf("leather-light", so); })}};
    const GenerateOptions go{2.0f};

    // Every timing is the median of kRepeats runs on the same data.
    auto median_of = [&](auto&& f) {
        std::vector<double> t;
        for (int r = 0; r < kRepeats; ++r) t.push_back(bench::time_seconds(f));
        return bench::median(t);
    };
    std::vector<Row> rows;
    // A basis projected once for Li and once for the BTF, then convolved.
    auto measure = [&](const std::string& label, int coefficients, const BasisSpec& basis, SurfaceLightField& lo) {
        Row r{label, coefficients};
        ProjectedIncoming pi;
        ProjectedBtf pb;
        r.project_btf = bench::time_seconds([&] { pb = project_btf(btf, incoming, views, basis); });
        r.project_li = median_of([&] { pi = project_incoming(li, pb.basis); });
        r.convolve = median_of([&] { lo = convolve(pi, pb, go); });
        return r;
    };
    SurfaceLightField naive, exact;
    rows.push_back(measure("naive", static_cast<int>(incoming.size()), BasisSpec::naive(), naive));
    // The exact quadrature on the BTF's own light directions (zero error: naive reassociated).
    rows.push_back(measure("lights", static_cast<int>(btf.light_count()), BasisSpec::btf_lights(btf.lights()), exact));
    rows.back().error = relative_rms_error(exact, naive);
    for (int order = 3; order <= 10; ++order) {
        SurfaceLightField lo;
        rows.push_back(measure(fmt::format("sh:{}", order), order * order, BasisSpec::spherical_harmonics(order), lo));
        rows.back().error = relative_rms_error(lo, naive);
    }
    {
        ProjectedIncoming dense;
        ProjectedBtf pb;
        const double t_btf = bench::time_seconds([&] { pb = project_btf(btf, incoming, views, BasisSpec::wavelet(0)); });
        const double t_li = median_of([&] { dense = project_incoming(li, BasisSpec::wavelet(0)); });
        for (int k : {16, 32, 64, 128, 256}) {
            Row r{fmt::format("wavelet:{}", k), k};
            ProjectedIncoming pi;
            SurfaceLightField lo;
            r.project_li = t_li + median_of([&] { pi = keep_largest(dense, static_cast<std::size_t>(k)); });
            r.project_btf = t_btf;
            r.convolve = median_of([&] { lo = convolve(pi, pb, go); });
            r.error = relative_rms_error(lo, naive);
            rows.push_back(r);
        }
    }
    const Row& naive_row = rows[0];
    const Row& lights_row = rows[1];
    nlohmann::json table = nlohmann::json::array();
    std::string md =
        "Speed-ups of the convolution alone (a swap with cached projections) and of a first, uncached generation "
        "(Li projection + convolution; the BTF projection is per material and listed apart), each against naive "
        "768-direction quadrature and against the exact quadrature on the BTF's 81 light directions (`lights`). "
        "Median of " +
        std::to_string(kRepeats) +
        " runs.\n\n"
        "| basis | coefficients | project Li (s) | project BTF (s) | convolve (s) | vs naive | vs lights | "
        "first run vs naive | first run vs lights | rel. RMS error |\n"
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    const Row* best = nullptr;
    for (Row& r : rows) {
        r.speedup = naive_row.convolve / r.convolve;
        const double vs_lights = lights_row.convolve / r.convolve;
        const double first = r.project_li + r.convolve;
        const double first_vs_naive = (naive_row.project_li + naive_row.convolve) / first;
        const double first_vs_lights = (lights_row.project_li + lights_row.convolve) / first;
        table.push_back({{"basis", r.basis},
                         {"coefficients", r.coefficients},
                         {"seconds_project_li", r.project_li},
                         {"seconds_project_btf", r.project_btf},
                         {"seconds_convolve", r.convolve},
                         {"speedup", r.speedup},
                         {"speedup_vs_lights", vs_lights},
                         {"speedup_with_li_projection", first_vs_naive},
                         {"speedup_with_li_projection_vs_lights", first_vs_lights},
                         {"relative_rms_error", r.error}});
        md += fmt::format("| {} | {} | {:.4f} | {:.3f} | {:.4f} | {:.1f}x | {:.2f}x | {:.1f}x | {:.2f}x | {:.2f}% |\n", r.basis,
                          r.coefficients, r.project_li, r.project_btf, r.convolve, r.speedup, vs_lights, first_vs_naive, first_vs_lights,
                          100 * r.error);
        if (r.basis != "naive" && r.basis != "lights" && r.error <= kTargetError && (!best || r.speedup > best->speedup)) best = &r;
    }
    out["table"] = table;
    out["target"] = {{"max_error", kTargetError},
                     {"min_speedup", kTargetSpeedup},
                     {"best_basis_within_error", best ? best->basis : "none"},
                     {"best_speedup_within_error", best ? best->speedup : 0.0},
                     {"best_speedup_within_error_vs_lights", best ? lights_row.convolve / best->convolve : 0.0},
                     {"met", best && best->speedup >= kTargetSpeedup}};

    // The material swap (generation + compression on 512 x 512 texels) is bench/swap.cpp.
    const std::filesystem::path base = args.out.parent_path().empty() ? std::filesystem::path(".") : args.out.parent_path();
    std::ofstream(base / "generate.md") << md;
    plot(rows, base / "generate.png");
    out["peak_rss_bytes"] = bench::peak_rss_bytes();
    bench::write_json(args, out);
    return 0;
}
