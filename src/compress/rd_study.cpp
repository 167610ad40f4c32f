#include "slf/compress/rd_study.h"

#include "slf/core/error.h"
#include "slf/core/progress.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace slf {

namespace {

std::string point_name(const RdPoint& p) { return fmt::format("{} C={} K={}", to_string(p.method), p.clusters, p.components); }

}  // namespace

RdStudy run_rd_study(const SurfaceLightField& input, const RdOptions& options, const std::function<void(const RdPoint&)>& on_point) {
    const DirectionSet target = DirectionSet::parabolic(options.map_side);
    std::optional<SurfaceLightField> resampled;
    if (!(input.directions() == target)) resampled = input.resampled(target);
    const SurfaceLightField& slf = resampled ? *resampled : input;
    RdStudy study;
    study.width = slf.width();
    study.height = slf.height();
    study.valid_texels = slf.valid_count();
    study.raw_half_bytes = slf.raw_float_bytes() / 2;
    const std::size_t dims = target.domain_size() * 3;
    struct Config {
        CompressionMethod method;
        int c, k;
    };
    std::vector<Config> configs;
    for (int c : options.local_pca_clusters)
        for (int k : options.local_pca_components) configs.push_back({CompressionMethod::LocalPca, c, k});
    for (int k : options.pca_components) configs.push_back({CompressionMethod::Pca, 1, k});
    for (int c : options.vq_clusters) configs.push_back({CompressionMethod::Vq, c, 0});
    for (const Config& cfg : configs) {
        RdPoint p;
        p.method = cfg.method;
        p.clusters = cfg.c;
        p.components = cfg.k;
        if (static_cast<std::size_t>(cfg.c) > study.valid_texels || cfg.c < 1) {
            study.skipped.push_back(fmt::format("{}: {} clusters for {} valid texels", point_name(p), cfg.c, study.valid_texels));
            continue;
        }
        if (cfg.k < 0 || static_cast<std::size_t>(cfg.k) > dims) {
            study.skipped.push_back(fmt::format("{}: {} components for D = {}", point_name(p), cfg.k, dims));
            continue;
        }
        CompressOptions co;
        co.method = cfg.method;
        co.fit.clusters = cfg.c;
        co.fit.components = cfg.k;
        co.encoding = options.encoding;
        co.fit.seed = options.seed;
        co.fit.max_iterations = options.max_iterations;
        co.fit.tolerance = options.tolerance;
        co.map_side = options.map_side;
        co.levels = 1;
        CompressResult r = compress(slf, co);
        Metrics m = compute_metrics(slf, r.compressed);
        p.payload_bytes = m.payload_bytes;
        p.relative_rms = m.relative_rms;
        p.psnr_db = m.psnr_db;
        p.max_error = m.max_error;
        p.seconds = r.stats.seconds_total;
        p.iterations = r.compressed.iterations;
        study.points.push_back(p);
        progress_message(
            fmt::format("rd {}: {} bytes, relative RMS {:.5f}, {:.2f} s", point_name(p), p.payload_bytes, p.relative_rms, p.seconds));
        if (on_point) on_point(p);
    }
    for (RdPoint& p : study.points)
        if (p.method == CompressionMethod::LocalPca) {
            p.pca_at_bytes = error_at_bytes(study, CompressionMethod::Pca, p.payload_bytes);
            p.vq_at_bytes = error_at_bytes(study, CompressionMethod::Vq, p.payload_bytes);
        }
    return study;
}

std::optional<double> error_at_bytes(const RdStudy& study, CompressionMethod method, std::uint64_t bytes) {
    std::vector<const RdPoint*> pts;
    for (const auto& p : study.points)
        if (p.method == method) pts.push_back(&p);
    std::sort(pts.begin(), pts.end(), [](const RdPoint* a, const RdPoint* b) { return a->payload_bytes < b->payload_bytes; });
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
        const auto b0 = pts[i]->payload_bytes, b1 = pts[i + 1]->payload_bytes;
        if (bytes < b0 || bytes > b1) continue;
        if (b0 == b1) return std::min(pts[i]->relative_rms, pts[i + 1]->relative_rms);
        const double t = (std::log(double(bytes)) - std::log(double(b0))) / (std::log(double(b1)) - std::log(double(b0)));
        const double e0 = std::max(pts[i]->relative_rms, 1e-300), e1 = std::max(pts[i + 1]->relative_rms, 1e-300);
        return std::exp(std::log(e0) * (1 - t) + std::log(e1) * t);
    }
    if (pts.size() == 1 && pts[0]->payload_bytes == bytes) return pts[0]->relative_rms;
    return std::nullopt;
}

std::string rd_markdown(const RdStudy& s) {
    std::string out = fmt::format(
        "# Rate-distortion study\n\n{} x {} texels ({} valid), raw HALF {} bytes. "
        "Relative RMS error over valid texels and in-disk directions; bytes = payload "
        "(bases as float, per texel an index and K weights), level 0 only.\n\n",
        s.width, s.height, s.valid_texels, s.raw_half_bytes);
    out +=
        "| method | C | K | bytes | ratio vs raw HALF | relative RMS | PSNR (dB) | max error | PCA at same bytes | "
        "local PCA / PCA | VQ at same bytes | iterations | seconds |\n";
    out += "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    auto opt = [](const std::optional<double>& v) { return v ? fmt::format("{:.5f}", *v) : std::string("-"); };
    for (const auto& p : s.points) {
        std::string ratio = p.pca_at_bytes && *p.pca_at_bytes > 0 ? fmt::format("{:.3f}", p.relative_rms / *p.pca_at_bytes) : "-";
        out += fmt::format("| {} | {} | {} | {} | {:.1f} | {:.5f} | {:.2f} | {:.4g} | {} | {} | {} | {} | {:.2f} |\n",
                           to_string(p.method), p.clusters, p.components, p.payload_bytes,
                           p.payload_bytes ? double(s.raw_half_bytes) / double(p.payload_bytes) : 0.0, p.relative_rms, p.psnr_db,
                           p.max_error, opt(p.pca_at_bytes), ratio, opt(p.vq_at_bytes), p.iterations, p.seconds);
    }
    if (!s.skipped.empty()) {
        out += "\nSkipped:\n\n";
        for (const auto& k : s.skipped) out += "- " + k + "\n";
    }
    return out;
}

nlohmann::json rd_json(const RdStudy& s) {
    nlohmann::json pts = nlohmann::json::array();
    for (const auto& p : s.points) {
        nlohmann::json j = {{"method", to_string(p.method)},    {"clusters", p.clusters},         {"components", p.components},
                            {"payload_bytes", p.payload_bytes}, {"relative_rms", p.relative_rms}, {"psnr_db", p.psnr_db},
                            {"max_error", p.max_error},         {"iterations", p.iterations},     {"seconds", p.seconds}};
        j["pca_relative_rms_at_bytes"] = p.pca_at_bytes ? nlohmann::json(*p.pca_at_bytes) : nlohmann::json(nullptr);
        j["vq_relative_rms_at_bytes"] = p.vq_at_bytes ? nlohmann::json(*p.vq_at_bytes) : nlohmann::json(nullptr);
        pts.push_back(j);
    }
    return {{"width", s.width}, {"height", s.height},  {"valid_texels", s.valid_texels}, {"raw_half_bytes", s.raw_half_bytes},
            {"points", pts},    {"skipped", s.skipped}};
}

void draw_line(Image8& img, int x0, int y0, int x1, int y1, Rgb8 colour, int thickness) {
    const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0), sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
    int err = dx + dy;
    const int half = (thickness - 1) / 2;
    for (;;) {
        img.fill_rect(x0 - half, y0 - half, thickness, thickness, colour);
        if (x0 == x1 && y0 == y1) break;
        const int e2 = 2 * err;
        if (e2 >= dy) err += dy, x0 += sx;
        if (e2 <= dx) err += dx, y0 += sy;
    }
}

Image8 rd_plot(const RdStudy& s) {
    constexpr int kW = 900, kH = 600, kLeft = 90, kRight = 230, kTop = 40, kBottom = 70;
    const Rgb8 black{0, 0, 0}, grid{225, 225, 225}, white{255, 255, 255};
    Image8 img(kW, kH, white);
    const int pw = kW - kLeft - kRight, ph = kH - kTop - kBottom;
    double bmin = 1e300, bmax = 0, emin = 1e300, emax = 0;
    for (const auto& p : s.points) {
        if (p.payload_bytes == 0 || !(p.relative_rms > 0)) continue;
        bmin = std::min(bmin, double(p.payload_bytes)), bmax = std::max(bmax, double(p.payload_bytes));
        emin = std::min(emin, p.relative_rms), emax = std::max(emax, p.relative_rms);
    }
    img.draw_text(kLeft, 12, "relative RMS error vs payload bytes (log-log)", black, 2);
    if (bmax <= 0) {
        img.draw_text(kLeft, kTop + 20, "no points", black, 2);
        return img;
    }
    const double lx0 = std::floor(std::log10(bmin) * 4) / 4, lx1 = std::ceil(std::log10(bmax) * 4 + 1e-9) / 4 + 0.001;
    const double ly0 = std::floor(std::log10(emin) * 4) / 4, ly1 = std::ceil(std::log10(emax) * 4 + 1e-9) / 4 + 0.001;
    auto px = [&](double b) { return kLeft + static_cast<int>(std::lround((std::log10(b) - lx0) / (lx1 - lx0) * pw)); };
    auto py = [&](double e) { return kTop + ph - static_cast<int>(std::lround((std::log10(e) - ly0) / (ly1 - ly0) * ph)); };
    // Grid and tick labels at 1, 2, 5 x powers of ten.
    for (int dec = static_cast<int>(std::floor(lx0)); dec <= static_cast<int>(std::ceil(lx1)); ++dec)
        for (double m : {1.0, 2.0, 5.0}) {
            const double b = m * std::pow(10.0, dec);
            if (std::log10(b) < lx0 || std::log10(b) > lx1) continue;
            const int x = px(b);
            draw_line(img, x, kTop, x, kTop + ph, grid);
            const std::string label = b >= 1e6   ? fmt::format("{:g}M", b / 1e6)
                                      : b >= 1e3 ? fmt::format("{:g}k", b / 1e3)
                                                 : fmt::format("{:g}", b);
            img.draw_text(x - Image8::text_width(label) / 2, kTop + ph + 6, label, black);
        }
    for (int dec = static_cast<int>(std::floor(ly0)); dec <= static_cast<int>(std::ceil(ly1)); ++dec)
        for (double m : {1.0, 2.0, 5.0}) {
            const double e = m * std::pow(10.0, dec);
            if (std::log10(e) < ly0 || std::log10(e) > ly1) continue;
            const int y = py(e);
            draw_line(img, kLeft, y, kLeft + pw, y, grid);
            const std::string label = fmt::format("{:g}", e);
            img.draw_text(kLeft - 6 - Image8::text_width(label), y - 4, label, black);
        }
    draw_line(img, kLeft, kTop, kLeft, kTop + ph, black);
    draw_line(img, kLeft, kTop + ph, kLeft + pw, kTop + ph, black);
    img.draw_text(kLeft + pw / 2 - 60, kTop + ph + 26, "payload bytes", black, 2);
    img.draw_text(8, kTop - 20, "relative RMS", black, 2);
    // Series: one per local-PCA K (over C), PCA (over K), VQ (over C).
    struct Series {
        std::string name;
        Rgb8 colour;
        std::vector<const RdPoint*> pts;
    };
    std::map<int, std::vector<const RdPoint*>> by_k;
    Series pca{"PCA (C = 1, over K)", {30, 30, 30}, {}}, vq{"VQ (K = 0, over C)", {120, 120, 120}, {}};
    for (const auto& p : s.points) {
        if (p.method == CompressionMethod::LocalPca) by_k[p.components].push_back(&p);
        else (p.method == CompressionMethod::Pca ? pca : vq).pts.push_back(&p);
    }
    static const Rgb8 kColours[] = {{214, 39, 40},   {31, 119, 180}, {44, 160, 44},   {255, 127, 14},
                                    {148, 103, 189}, {140, 86, 75},  {227, 119, 194}, {23, 190, 207}};
    std::vector<Series> series;
    int ci = 0;
    for (auto& [k, pts] : by_k) series.push_back({fmt::format("local PCA K = {} (over C)", k), kColours[ci++ % 8], pts});
    if (!pca.pts.empty()) series.push_back(pca);
    if (!vq.pts.empty()) series.push_back(vq);
    int legend_y = kTop + 4;
    for (Series& se : series) {
        std::sort(se.pts.begin(), se.pts.end(), [](const RdPoint* a, const RdPoint* b) { return a->payload_bytes < b->payload_bytes; });
        const RdPoint* prev = nullptr;
        for (const RdPoint* p : se.pts) {
            if (p->payload_bytes == 0 || !(p->relative_rms > 0)) continue;
            const int x = px(double(p->payload_bytes)), y = py(p->relative_rms);
            if (prev) draw_line(img, px(double(prev->payload_bytes)), py(prev->relative_rms), x, y, se.colour, 2);
            img.fill_rect(x - 3, y - 3, 7, 7, se.colour);
            prev = p;
        }
        img.fill_rect(kLeft + pw + 14, legend_y + 2, 18, 5, se.colour);
        img.draw_text(kLeft + pw + 38, legend_y, se.name, black);
        legend_y += 16;
    }
    return img;
}

}  // namespace slf
