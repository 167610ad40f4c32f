// Synthetic BTFs rendered from micro-geometry (synthetic.h). References: K. J. Dana,
// B. van Ginneken, S. K. Nayar and J. J. Koenderink, 1999, "Reflectance and Texture of
// Real-World Surfaces"; G. Mueller, J. Meseth, M. Sattler, R. Sarlette and R. Klein, 2005,
// "Acquisition, Synthesis and Rendering of Bidirectional Texture Functions"; F. Policarpo,
// M. M. Oliveira and J. L. D. Comba, 2005, "Real-Time Relief Mapping on Arbitrary Polygonal
// Surfaces"; S. Worley, 1996, "A Cellular Texture Basis Function".
#include "slf/material/synthetic.h"

#include "slf/core/error.h"
#include "slf/core/hash.h"
#include "slf/core/memory_limit.h"
#include "slf/core/parallel.h"
#include "slf/directions/frame.h"
#include "slf/material/analytic.h"
#include "slf/material/btf_io.h"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace slf {

namespace {

constexpr float kMarchStep = 0.5f;    // height-field march step, in micro samples
constexpr int kRefineSteps = 6;       // bisection steps after the first crossing
constexpr float kShadowBias = 0.25f;  // start of the shadow march, in micro samples
constexpr float kMinViewZ = 0.02f;    // views below this elevation are treated as grazing

float uniform01(SplitMix64& rng) { return static_cast<float>(rng.next() >> 40) / static_cast<float>(1 << 24); }

// Lattice value noise with period `period` cells over the tile (periodic, smooth).
struct PeriodicNoise {
    int period;
    std::vector<float> lattice;
    PeriodicNoise(int p, std::uint64_t seed) : period(p), lattice(static_cast<std::size_t>(p) * p) {
        SplitMix64 s{seed};
        for (auto& v : lattice) v = uniform01(s);
    }
    float at(float u, float v) const {
        float x = (u - std::floor(u)) * period, y = (v - std::floor(v)) * period;
        int x0 = static_cast<int>(x) % period, y0 = static_cast<int>(y) % period;
        int x1 = (x0 + 1) % period, y1 = (y0 + 1) % period;
        float fx = x - std::floor(x), fy = y - std::floor(y);
        fx = fx * fx * (3 - 2 * fx), fy = fy * fy * (3 - 2 * fy);
        auto l = [&](int i, int j) { return lattice[static_cast<std::size_t>(j) * period + i]; };
        return (l(x0, y0) * (1 - fx) + l(x1, y0) * fx) * (1 - fy) + (l(x0, y1) * (1 - fx) + l(x1, y1) * fx) * fy;
    }
};

MicroGeometry make_leather(int m, std::uint64_t seed) {
    MicroGeometry g;
    g.size = m;
    const int cells = std::max(2, m / 7);
    g.depth = 0.25f / static_cast<float>(cells);  // grain relief about a quarter of a grain
    SplitMix64 s{seed * 7919 + 1};
    std::vector<Vec2f> points(static_cast<std::size_t>(cells) * cells);
    for (int j = 0; j < cells; ++j)
        for (int i = 0; i < cells; ++i)
            points[static_cast<std::size_t>(j) * cells + i] = Vec2f((i + 0.15f + 0.7f * uniform01(s)) / cells,
                                                                    (j + 0.15f + 0.7f * uniform01(s)) / cells);
    PeriodicNoise fine(std::max(2, m / 3), seed * 31 + 5), tint(4, seed * 131 + 7);
    const std::size_t n = static_cast<std::size_t>(m) * m;
    g.height.resize(n), g.diffuse.resize(n), g.f0.resize(n), g.alpha.resize(n);
    for (int y = 0; y < m; ++y)
        for (int x = 0; x < m; ++x) {
            const float u = (x + 0.5f) / m, v = (y + 0.5f) / m;
            float f1 = 1e9f, f2 = 1e9f;
            const int ci = static_cast<int>(u * cells), cj = static_cast<int>(v * cells);
            for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di) {
                    int i = ((ci + di) % cells + cells) % cells, j = ((cj + dj) % cells + cells) % cells;
                    Vec2f p = points[static_cast<std::size_t>(j) * cells + i];
                    p += Vec2f(static_cast<float>(ci + di - i) / cells, static_cast<float>(cj + dj - j) / cells);
                    float d = (p - Vec2f(u, v)).norm();
                    if (d < f1) f2 = f1, f1 = d;
                    else if (d < f2) f2 = d;
                }
            // Domed grains separated by creases where the two nearest features are equidistant.
            const float crease = std::clamp((f2 - f1) * cells * 2.5f, 0.0f, 1.0f);
            const float h = std::sqrt(crease) * 0.85f + 0.15f * fine.at(u, v);
            const std::size_t k = static_cast<std::size_t>(y) * m + x;
            g.height[k] = h;
            const float shade = 0.8f + 0.2f * h, t = 0.95f + 0.1f * tint.at(u, v);
            g.diffuse[k] = Vec3f(0.80f, 0.73f, 0.62f) * shade * t;
            g.f0[k] = Vec3f::Constant(kDielectricF0);
            g.alpha[k] = 0.30f + 0.25f * (1 - h);
        }
    return g;
}

MicroGeometry make_fabric(int m, std::uint64_t seed) {
    MicroGeometry g;
    g.size = m;
    const int threads = std::max(2, m / 8);
    g.depth = 0.4f / static_cast<float>(threads);  // thread height about 0.4 thread widths
    PeriodicNoise fuzz(std::max(2, m / 2), seed * 17 + 3);
    const std::size_t n = static_cast<std::size_t>(m) * m;
    g.height.resize(n), g.diffuse.resize(n), g.f0.resize(n), g.alpha.resize(n);
    for (int y = 0; y < m; ++y)
        for (int x = 0; x < m; ++x) {
            const float u = (x + 0.5f) / m, v = (y + 0.5f) / m;
            const float tu = u * threads, tv = v * threads;
            const int iu = static_cast<int>(tu), iv = static_cast<int>(tv);
            const float fu = tu - iu, fv = tv - iv;
            // Warp threads run along v (centred in u cells), weft threads along u; a plain weave
            // alternates which one lies on top at each crossing.
            const float cw = std::sqrt(std::max(0.0f, 1 - (2 * fu - 1) * (2 * fu - 1)));
            const float cf = std::sqrt(std::max(0.0f, 1 - (2 * fv - 1) * (2 * fv - 1)));
            const float over_w = 0.5f + 0.5f * std::cos(kPi * (tv + static_cast<float>(iu)));
            const float over_f = 0.5f + 0.5f * std::cos(kPi * (tu + static_cast<float>(iv) + 1));
            const float hw = cw * (0.45f + 0.55f * over_w), hf = cf * (0.45f + 0.55f * over_f);
            const std::size_t k = static_cast<std::size_t>(y) * m + x;
            const float fz = 0.9f + 0.2f * fuzz.at(u, v);
            if (hw >= hf) {
                g.height[k] = hw;
                g.diffuse[k] = Vec3f(0.55f, 0.13f, 0.10f) * fz;
            } else {
                g.height[k] = hf;
                g.diffuse[k] = Vec3f(0.82f, 0.77f, 0.66f) * fz;
            }
            g.f0[k] = Vec3f::Constant(kDielectricF0);
            g.alpha[k] = 0.75f;
        }
    return g;
}

MicroGeometry make_brushed_metal(int m, std::uint64_t seed) {
    MicroGeometry g;
    g.size = m;
    g.depth = 1.2f / static_cast<float>(m);  // groove slopes of about 15 degrees across v
    SplitMix64 s{seed * 104729 + 11};
    // Grooves along u: height varies quickly with v, slowly with u.
    std::vector<float> rows(static_cast<std::size_t>(m));
    for (auto& r : rows) r = uniform01(s);
    PeriodicNoise along(4, seed * 13 + 1), patches(3, seed * 29 + 2);
    const std::size_t n = static_cast<std::size_t>(m) * m;
    g.height.resize(n), g.diffuse.resize(n), g.f0.resize(n), g.alpha.resize(n);
    for (int y = 0; y < m; ++y)
        for (int x = 0; x < m; ++x) {
            const float u = (x + 0.5f) / m, v = (y + 0.5f) / m;
            const float r0 = rows[static_cast<std::size_t>(y)], r1 = rows[static_cast<std::size_t>((y + 1) % m)];
            const std::size_t k = static_cast<std::size_t>(y) * m + x;
            g.height[k] = 0.7f * (0.5f * (r0 + r1)) + 0.3f * along.at(u, v);
            g.diffuse[k] = Vec3f::Zero();
            g.f0[k] = Vec3f(0.91f, 0.92f, 0.92f) * (0.93f + 0.07f * patches.at(u, v));
            g.alpha[k] = 0.22f + 0.06f * patches.at(u + 0.5f, v);
        }
    return g;
}

Vec3f parse_rgb(std::string_view text, const std::string& where, const std::string& spec) {
    std::vector<float> values;
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t end = text.find(',', start);
        if (end == std::string_view::npos) end = text.size();
        std::string part(text.substr(start, end - start));
        float x = 0;
        auto [ptr, ec] = std::from_chars(part.data(), part.data() + part.size(), x);
        // An albedo: in [0, 1] (a surface cannot reflect more than it receives).
        if (ec != std::errc() || ptr != part.data() + part.size() || part.empty() || !(x >= 0 && x <= 1))
            throw Error(where, "a colour A or R,G,B of albedos in [0, 1]", fmt::format("'{}'", spec));
        values.push_back(x);
        start = end + 1;
    }
    if (values.size() == 1) return Vec3f::Constant(values[0]);
    if (values.size() == 3) return Vec3f(values[0], values[1], values[2]);
    throw Error(where, "a colour A or R,G,B", fmt::format("'{}'", spec));
}

}  // namespace

std::size_t MicroGeometry::index_at(float u, float v) const {
    int x = static_cast<int>(std::floor((u - std::floor(u)) * size)), y = static_cast<int>(std::floor((v - std::floor(v)) * size));
    x = std::clamp(x, 0, size - 1), y = std::clamp(y, 0, size - 1);
    return static_cast<std::size_t>(y) * size + x;
}

float MicroGeometry::height_at(float u, float v) const {
    float x = (u - std::floor(u)) * size - 0.5f, y = (v - std::floor(v)) * size - 0.5f;
    int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    float fx = x - x0, fy = y - y0;
    auto h = [&](int i, int j) {
        i = ((i % size) + size) % size, j = ((j % size) + size) % size;
        return height[static_cast<std::size_t>(j) * size + i];
    };
    return depth * ((h(x0, y0) * (1 - fx) + h(x0 + 1, y0) * fx) * (1 - fy) + (h(x0, y0 + 1) * (1 - fx) + h(x0 + 1, y0 + 1) * fx) * fy);
}

Vec3f MicroGeometry::normal_at(float u, float v) const {
    const float e = 1.0f / size;
    const float dhdu = (height_at(u + e, v) - height_at(u - e, v)) / (2 * e);
    const float dhdv = (height_at(u, v + e) - height_at(u, v - e)) / (2 * e);
    return Vec3f(-dhdu, -dhdv, 1).normalized();
}

std::vector<std::string> synthetic_presets() { return {"leather-light", "fabric", "brushed-metal"}; }

MicroGeometry make_micro_geometry(const std::string& preset, int size, std::uint64_t seed) {
    SLF_CHECK(size >= 2, "micro-geometry size {}", size);
    if (preset == "leather-light") return make_leather(size, seed);
    if (preset == "fabric") return make_fabric(size, seed);
    if (preset == "brushed-metal") return make_brushed_metal(size, seed);
    throw Error("preset", "leather-light, fabric or brushed-metal", fmt::format("'{}'", preset));
}

Btf render_btf(const MicroGeometry& g, const SyntheticBtfOptions& options) {
    const int n = options.size;
    SLF_CHECK(n >= 1 && g.size >= 2, "render_btf sizes {} {}", n, g.size);
    const DirectionSet& lights = options.lights;
    const DirectionSet& views = options.views;
    Btf btf(n, n, lights, views);
    const int m = g.size;
    const float micro = 1.0f / m;
    const std::size_t micro_count = static_cast<std::size_t>(m) * m;
    const std::size_t l_count = lights.size();

    // Per micro sample: the surface point, its normal and frame, and whether each light reaches it.
    std::vector<Frame> frames(micro_count);
    std::vector<std::uint8_t> lit(micro_count * l_count);
    parallel_for(micro_count, 64, [&](std::size_t b, std::size_t e) {
        for (std::size_t k = b; k < e; ++k) {
            const float u = (static_cast<float>(k % m) + 0.5f) * micro, v = (static_cast<float>(k / m) + 0.5f) * micro;
            frames[k] = Frame::from_normal_tangent(g.normal_at(u, v), Vec3f(1, 0, 0));
            const float h0 = g.height_at(u, v);
            for (std::size_t l = 0; l < l_count; ++l) {
                const Vec3f& wi = lights.direction(l);
                bool visible = true;
                const float horizontal = std::sqrt(std::max(0.0f, 1 - wi.z() * wi.z()));
                if (horizontal > 1e-6f && g.depth > 0) {
                    // Step so that the horizontal advance is kMarchStep micro samples.
                    const float dt = kMarchStep * micro / horizontal;
                    for (float t = kShadowBias * micro / horizontal;; t += dt) {
                        const float z = h0 + t * wi.z();
                        if (z >= g.depth) break;
                        if (z < g.height_at(u + t * wi.x(), v + t * wi.y())) {
                            visible = false;
                            break;
                        }
                        if (t * horizontal > 1.0f) break;  // wrapped a whole tile: grazing, call it lit
                    }
                }
                lit[k * l_count + l] = visible ? 1 : 0;
            }
        }
    });

    const int ss = SyntheticBtfOptions::kSuperSamples;
    const float weight = 1.0f / static_cast<float>(ss * ss);
    parallel_for(btf.texel_count(), 4, [&](std::size_t b, std::size_t e) {
        for (std::size_t s = b; s < e; ++s) {
            const int tx = static_cast<int>(s % n), ty = static_cast<int>(s / n);
            for (std::size_t vi = 0; vi < views.size(); ++vi) {
                Vec3f wo = views.direction(vi);
                if (wo.z() < kMinViewZ) wo = Vec3f(wo.x(), wo.y(), kMinViewZ).normalized();
                float* out = btf.slice(s, vi);
                for (int sy = 0; sy < ss; ++sy)
                    for (int sx = 0; sx < ss; ++sx) {
                        // The view ray enters the height field's top plane above the sample point.
                        const float u0 = (tx + (sx + 0.5f) / ss) / n, v0 = (ty + (sy + 0.5f) / ss) / n;
                        const float horizontal = std::sqrt(std::max(0.0f, 1 - wo.z() * wo.z()));
                        const float dt = horizontal > 1e-6f ? kMarchStep * micro / horizontal : g.depth + 1e-6f;
                        float t_prev = 0, t = 0;
                        auto below = [&](float tt) { return g.depth - tt * wo.z() <= g.height_at(u0 - tt * wo.x(), v0 - tt * wo.y()); };
                        if (g.depth > 0) {
                            while (!below(t)) {
                                t_prev = t;
                                t += dt;
                                if (g.depth - t * wo.z() < 0) {
                                    t = g.depth / wo.z();
                                    break;
                                }
                            }
                            for (int r = 0; r < kRefineSteps; ++r) {
                                const float mid = 0.5f * (t_prev + t);
                                if (below(mid)) t = mid;
                                else t_prev = mid;
                            }
                        }
                        const float pu = u0 - t * wo.x(), pv = v0 - t * wo.y();
                        const std::size_t k = g.index_at(pu, pv);
                        const Frame& f = frames[k];
                        const Vec3f wo_m = f.to_local(wo);
                        if (wo_m.z() <= 0) continue;
                        for (std::size_t l = 0; l < l_count; ++l) {
                            if (!lit[k * l_count + l]) continue;
                            const Vec3f wi_m = f.to_local(lights.direction(l));
                            if (wi_m.z() <= 0) continue;
                            const Vec3f fr = microfacet_brdf(wi_m, wo_m, g.diffuse[k], g.f0[k], g.alpha[k]);
                            const float w = weight * wi_m.z();
                            out[l * 3] += w * fr.x(), out[l * 3 + 1] += w * fr.y(), out[l * 3 + 2] += w * fr.z();
                        }
                    }
            }
        }
    });
    return btf;
}

Btf make_synthetic_btf(const std::string& preset, const SyntheticBtfOptions& options, const std::string& where) {
    if (preset.rfind("lambert:", 0) == 0) {
        Btf b = make_lambert_btf(parse_rgb(std::string_view(preset).substr(8), where, preset), options.lights, options.views, 1);
        return b;
    }
    if (preset.rfind("ggx:", 0) == 0) {
        std::string_view rest = std::string_view(preset).substr(4);
        std::size_t colon = rest.find(':');
        std::string a(rest.substr(0, colon));
        float alpha = 0;
        auto [ptr, ec] = std::from_chars(a.data(), a.data() + a.size(), alpha);
        if (ec != std::errc() || ptr != a.data() + a.size() || !(alpha > 0 && alpha <= 1))
            throw Error(where, "ggx:ALPHA[:A|R,G,B] with 0 < ALPHA <= 1", fmt::format("'{}'", preset));
        Vec3f diffuse = colon == std::string_view::npos ? Vec3f::Constant(0.5f) : parse_rgb(rest.substr(colon + 1), where, preset);
        return make_ggx_btf(diffuse, alpha, options.lights, options.views, 1);
    }
    const auto presets = synthetic_presets();
    if (std::find(presets.begin(), presets.end(), preset) == presets.end())
        throw Error(where, "a preset leather-light, fabric, brushed-metal, lambert:A|R,G,B or ggx:ALPHA[:A|R,G,B]",
                    fmt::format("'{}'", preset));
    // Refused up front, with the estimate, rather than running out of memory on the way: the BTF
    // itself (floats), at most kMaxBtfValues values as every reader.
    const std::uint64_t values = std::uint64_t(options.size) * options.size * options.lights.size() * options.views.size() * 3;
    const std::uint64_t bytes = values * sizeof(float);
    if (values > kMaxBtfValues || bytes > memory_limit_bytes())
        throw Error(where,
                    fmt::format("a BTF of at most {} values and within the memory limit ({:.1f} GiB, --max-memory)", kMaxBtfValues,
                                memory_limit_bytes() / 1073741824.0),
                    fmt::format("{} values = {:.1f} GiB ({}^2 texels x {} lights x {} views x 3); use a smaller --size or "
                                "direction set",
                                values, bytes / 1073741824.0, options.size, options.lights.size(), options.views.size()));
    MicroGeometry g = make_micro_geometry(preset, options.size * SyntheticBtfOptions::kMicroPerTexel, options.seed);
    Btf btf = render_btf(g, options);
    btf.set_name(preset);
    return btf;
}

}  // namespace slf
