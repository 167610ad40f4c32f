#include "slf/compress/metrics.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/slf/exr_io.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>

#include <unistd.h>

namespace slf {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMetricBlockTexels = 4096;
// Histogram blocks of the exact percentile (integer counts: the order of summation is irrelevant).
constexpr std::size_t kPercentileBlocks = 64;
// Heat maps: the colour scale is the kHeatPercentile of per-texel, per-view errors, estimated
// from at most kHeatScaleSamples evenly strided values.
constexpr double kHeatPercentile = 0.99;
constexpr std::size_t kHeatScaleSamples = 1u << 22;
constexpr int kMinHeatWidth = 256;
constexpr int kLegendHeight = 28;

std::uint32_t ordered_key(float v) {
    std::uint32_t b = std::bit_cast<std::uint32_t>(v);
    return (b & 0x80000000u) ? ~b : (b | 0x80000000u);
}

std::vector<std::uint32_t> domain_values(const DirectionSet& set) {
    std::vector<std::uint32_t> cols;
    for (std::size_t d = 0; d < set.size(); ++d)
        if (set.in_domain(d))
            for (std::uint32_t c = 0; c < 3; ++c) cols.push_back(static_cast<std::uint32_t>(d * 3 + c));
    return cols;
}

}  // namespace

float value_percentile(const SurfaceLightField& slf, double q) {
    SLF_CHECK(q >= 0 && q <= 1);
    const std::vector<std::uint32_t> cols = domain_values(slf.directions());
    const std::size_t texels = slf.texel_count();
    const std::size_t per_block = (texels + kPercentileBlocks - 1) / kPercentileBlocks;
    std::vector<std::vector<std::uint64_t>> hist(kPercentileBlocks);
    parallel_for(kPercentileBlocks, 1, [&](std::size_t b0, std::size_t b1) {
        for (std::size_t b = b0; b < b1; ++b) {
            hist[b].assign(1u << 16, 0);
            for (std::size_t t = b * per_block; t < std::min(texels, (b + 1) * per_block); ++t) {
                if (!slf.valid(t)) continue;
                const float* x = slf.texel(t);
                for (auto c : cols) ++hist[b][ordered_key(x[c]) >> 16];
            }
        }
    });
    std::vector<std::uint64_t> total(1u << 16, 0);
    std::uint64_t n = 0;
    for (const auto& h : hist)
        for (std::size_t i = 0; i < h.size(); ++i) total[i] += h[i], n += h[i];
    if (n == 0) return 0.0f;
    // Nearest rank: the value with rank ceil(q n) (1-based).
    std::uint64_t rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(n)));
    rank = std::clamp<std::uint64_t>(rank, 1, n) - 1;
    std::size_t bin = 0;
    std::uint64_t below = 0;
    while (below + total[bin] <= rank) below += total[bin++];
    std::vector<float> in_bin;
    in_bin.reserve(total[bin]);
    for (std::size_t t = 0; t < texels; ++t) {
        if (!slf.valid(t)) continue;
        const float* x = slf.texel(t);
        for (auto c : cols)
            if ((ordered_key(x[c]) >> 16) == bin) in_bin.push_back(x[c]);
    }
    const std::size_t k = static_cast<std::size_t>(rank - below);
    std::nth_element(in_bin.begin(), in_bin.begin() + static_cast<std::ptrdiff_t>(k), in_bin.end());
    return in_bin[k];
}

namespace {

// The metrics of `actual` against `ref`, `actual` given per texel by fill(t, out) (the texel's
// values in ref's layout). Blocks are reduced in index order: deterministic.
template <class Fill>
Metrics metrics_of(const SurfaceLightField& ref, Fill&& fill) {
    const std::vector<std::uint32_t> cols = domain_values(ref.directions());
    const std::size_t texels = ref.texel_count(), blocks = (texels + kMetricBlockTexels - 1) / kMetricBlockTexels;
    struct Partial {
        double err2 = 0, ref2 = 0, err2_sa = 0, ref2_sa = 0, max = 0;
        std::size_t n = 0;
    };
    std::vector<Partial> parts(blocks);
    parallel_for(blocks, 1, [&](std::size_t b0, std::size_t b1) {
        std::vector<float> rec(ref.texel_stride());
        for (std::size_t b = b0; b < b1; ++b) {
            Partial& p = parts[b];
            for (std::size_t t = b * kMetricBlockTexels; t < std::min(texels, (b + 1) * kMetricBlockTexels); ++t) {
                if (!ref.valid(t)) continue;
                fill(t, rec.data());
                const float* x = ref.texel(t);
                for (auto c : cols) {
                    const double e = double(x[c]) - rec[c], w = ref.directions().solid_angle(c / 3);
                    p.err2 += e * e;
                    p.ref2 += double(x[c]) * x[c];
                    p.err2_sa += w * e * e;
                    p.ref2_sa += w * double(x[c]) * x[c];
                    p.max = std::max(p.max, std::abs(e));
                }
                p.n += cols.size();
            }
        }
    });
    Partial all;
    for (const auto& p : parts)
        all.err2 += p.err2, all.ref2 += p.ref2, all.err2_sa += p.err2_sa, all.ref2_sa += p.ref2_sa, all.max = std::max(all.max, p.max),
                                                                                                    all.n += p.n;
    Metrics m;
    m.values = all.n;
    m.relative_rms = all.ref2 > 0 ? std::sqrt(all.err2 / all.ref2) : 0.0;
    m.relative_rms_solid_angle = all.ref2_sa > 0 ? std::sqrt(all.err2_sa / all.ref2_sa) : 0.0;
    m.rmse = all.n ? std::sqrt(all.err2 / static_cast<double>(all.n)) : 0.0;
    m.max_error = all.max;
    m.peak = value_percentile(ref, kPsnrPercentile);
    m.psnr_db = m.rmse > 0 && m.peak > 0 ? 20.0 * std::log10(m.peak / m.rmse) : std::numeric_limits<double>::infinity();
    m.raw_half_bytes = ref.raw_float_bytes() / 2;
    m.raw_float_bytes = ref.raw_float_bytes();
    return m;
}

}  // namespace

Metrics compute_metrics(const SurfaceLightField& ref, const CompressedSlf& cs, int level_index) {
    SLF_CHECK(level_index >= 0 && static_cast<std::size_t>(level_index) < cs.levels.size());
    const CompressedLevel& level = cs.levels[static_cast<std::size_t>(level_index)];
    if (!(ref.directions() == cs.directions()))
        throw Error("metrics", fmt::format("a reference over {}", cs.directions().name()), ref.directions().name());
    if (ref.width() != level.width || ref.height() != level.height)
        throw Error("metrics", fmt::format("a reference of {} x {} texels", level.width, level.height),
                    fmt::format("{} x {}", ref.width(), ref.height()));
    Metrics m = metrics_of(ref, [&](std::size_t t, float* out) { cs.reconstruct(level, t, out); });
    m.payload_bytes = cs.payload_bytes();
    return m;
}

Metrics compute_metrics(const SurfaceLightField& ref, const SurfaceLightField& actual) {
    if (!(ref.directions() == actual.directions()))
        throw Error("metrics", fmt::format("an SLF over {}", ref.directions().name()), actual.directions().name());
    if (ref.width() != actual.width() || ref.height() != actual.height())
        throw Error("metrics", fmt::format("an SLF of {} x {} texels", ref.width(), ref.height()),
                    fmt::format("{} x {}", actual.width(), actual.height()));
    return metrics_of(ref, [&](std::size_t t, float* out) { std::copy_n(actual.texel(t), ref.texel_stride(), out); });
}

std::uint64_t zip_half_exr_bytes(const SurfaceLightField& slf) {
    static std::atomic<int> counter{0};
    const fs::path tmp = fs::temp_directory_path() / fmt::format("slfkit-zip-size-{}-{}.exr", ::getpid(), counter++);
    SlfWriteOptions wo;
    wo.pixel_type = ExrPixelType::Half;
    wo.compression = ExrCompression::Zip;
    write_slf_exr(tmp, slf, wo);
    std::error_code ec;
    const std::uint64_t bytes = fs::file_size(tmp, ec);
    fs::remove(tmp, ec);
    return bytes;
}

Rgb8 heat_colour(float x) {
    static constexpr std::array<std::array<float, 3>, 5> kStops = {
        {{0, 0, 0}, {80, 18, 123}, {182, 54, 121}, {251, 136, 97}, {252, 253, 191}}};
    x = std::clamp(std::isfinite(x) ? x : 1.0f, 0.0f, 1.0f) * (kStops.size() - 1);
    const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(x), kStops.size() - 2);
    const float f = x - static_cast<float>(i);
    auto mix = [&](int c) { return static_cast<std::uint8_t>(std::lround(kStops[i][c] * (1 - f) + kStops[i + 1][c] * f)); };
    return {mix(0), mix(1), mix(2)};
}

std::vector<fs::path> write_error_heat_maps(const SurfaceLightField& ref, const CompressedSlf& cs, const fs::path& dir) {
    if (!(ref.directions() == cs.directions()) || ref.width() != cs.atlas_width || ref.height() != cs.atlas_height)
        throw Error("heat maps", fmt::format("a reference of {} x {} over {}", cs.atlas_width, cs.atlas_height, cs.directions().name()),
                    fmt::format("{} x {} over {}", ref.width(), ref.height(), ref.directions().name()));
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw Error(dir.string(), "a directory that can be created", ec.message());
    const DirectionSet& set = ref.directions();
    std::vector<std::size_t> views;
    for (std::size_t d = 0; d < set.size(); ++d)
        if (set.in_domain(d)) views.push_back(d);
    const std::size_t texels = ref.texel_count(), V = views.size();
    // err[t * (V + 1) + v]: RMS over RGB of view v; entry V: RMS over all in-disk views.
    std::vector<float> err(texels * (V + 1), 0.0f);
    const CompressedLevel& level = cs.levels[0];
    parallel_for(texels, kMetricBlockTexels, [&](std::size_t b, std::size_t e) {
        std::vector<float> rec(ref.texel_stride());
        for (std::size_t t = b; t < e; ++t) {
            if (!ref.valid(t)) continue;
            cs.reconstruct(level, t, rec.data());
            const float* x = ref.texel(t);
            double all = 0;
            for (std::size_t v = 0; v < V; ++v) {
                double s = 0;
                for (int c = 0; c < 3; ++c) {
                    const double diff = double(x[views[v] * 3 + c]) - rec[views[v] * 3 + c];
                    s += diff * diff;
                }
                all += s;
                err[t * (V + 1) + v] = static_cast<float>(std::sqrt(s / 3));
            }
            err[t * (V + 1) + V] = static_cast<float>(std::sqrt(all / (3.0 * std::max<std::size_t>(V, 1))));
        }
    });
    std::vector<float> sample;
    {
        const std::size_t valid = ref.valid_count(), total = valid * V;
        const std::size_t stride = std::max<std::size_t>(1, total / kHeatScaleSamples);
        std::size_t i = 0;
        for (std::size_t t = 0; t < texels; ++t) {
            if (!ref.valid(t)) continue;
            for (std::size_t v = 0; v < V; ++v, ++i)
                if (i % stride == 0) sample.push_back(err[t * (V + 1) + v]);
        }
    }
    float scale = 0;
    if (!sample.empty()) {
        const std::size_t k = std::min(sample.size() - 1, static_cast<std::size_t>(kHeatPercentile * (sample.size() - 1)));
        std::nth_element(sample.begin(), sample.begin() + static_cast<std::ptrdiff_t>(k), sample.end());
        scale = sample[k];
    }
    if (!(scale > 0)) scale = 1e-30f;
    const int W = ref.width(), H = ref.height();
    const int zoom = std::max(1, (kMinHeatWidth + W - 1) / W);
    std::vector<fs::path> written;
    for (std::size_t v = 0; v <= V; ++v) {
        Image8 img(W * zoom, H * zoom + kLegendHeight, Rgb8{255, 255, 255});
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const std::size_t t = ref.texel_index(x, y);
                const Rgb8 col = ref.valid(t) ? heat_colour(err[t * (V + 1) + v] / scale) : Rgb8{128, 128, 128};
                img.fill_rect(x * zoom, y * zoom, zoom, zoom, col);
            }
        const int bar_y = H * zoom + 3, bar_w = std::min(img.width() / 2, 160);
        for (int x = 0; x < bar_w; ++x) img.fill_rect(4 + x, bar_y, 1, 8, heat_colour(float(x) / float(bar_w - 1)));
        img.draw_text(4, bar_y + 11, "0", Rgb8{0, 0, 0});
        const std::string top = fmt::format("{:.3g}", scale);
        img.draw_text(4 + bar_w - Image8::text_width(top), bar_y + 11, top, Rgb8{0, 0, 0});
        std::string label;
        if (v < V) {
            const Vec3f& w = set.direction(views[v]);
            label = fmt::format("view {} ({:.2f}, {:.2f}, {:.2f})", views[v], w.x(), w.y(), w.z());
        } else {
            label = "all views (RMS)";
        }
        img.draw_text(bar_w + 12, bar_y, label, Rgb8{0, 0, 0});
        img.draw_text(bar_w + 12, bar_y + 11, "RMS error over RGB", Rgb8{0, 0, 0});
        const fs::path path = dir / (v < V ? fmt::format("error_view_{:03d}.png", views[v]) : std::string("error_all.png"));
        write_png(path, img);
        written.push_back(path);
    }
    return written;
}

}  // namespace slf
