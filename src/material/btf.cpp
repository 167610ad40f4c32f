#include "slf/material/btf.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/directions/resample.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace slf {

Btf::Btf(int width, int height, DirectionSet lights, DirectionSet views)
    : m_width(width), m_height(height), m_lights(std::move(lights)), m_views(std::move(views)) {
    SLF_CHECK(width > 0 && height > 0, "BTF size {} x {}", width, height);
    SLF_CHECK(!m_lights.empty() && !m_views.empty(), "BTF without directions");
    m_data = std::make_unique<float[]>(value_count());
    std::fill_n(m_data.get(), value_count(), 0.0f);
}

std::size_t Btf::texel_at(float u, float v) const {
    auto wrap = [](float x, int n) {
        float f = x - std::floor(x);
        int i = static_cast<int>(f * static_cast<float>(n));
        return std::clamp(i, 0, n - 1);
    };
    return static_cast<std::size_t>(wrap(v, m_height)) * m_width + static_cast<std::size_t>(wrap(u, m_width));
}

namespace {
// The texel index below continuous texel coordinate x (texel centres at i + 0.5), wrapped into
// [0, n), and the weight of the next one.
struct LinearSpan {
    int i0, i1;
    float frac;
};
LinearSpan linear_span(float x, int n) {
    const float f = (x - std::floor(x)) * static_cast<float>(n) - 0.5f;  // in [-0.5, n - 0.5)
    const float lo = std::floor(f);
    LinearSpan s;
    s.frac = std::clamp(f - lo, 0.0f, 1.0f);
    s.i0 = static_cast<int>(lo);
    s.i1 = s.i0 + 1;
    s.i0 = (s.i0 % n + n) % n;
    s.i1 = (s.i1 % n + n) % n;
    return s;
}
}  // namespace

std::array<Btf::SpatialTap, 4> Btf::bilinear_texels(float u, float v, int width, int height) {
    const LinearSpan x = linear_span(u, width), y = linear_span(v, height);
    auto at = [&](int i, int j) { return static_cast<std::size_t>(j) * width + static_cast<std::size_t>(i); };
    return {{{at(x.i0, y.i0), (1 - x.frac) * (1 - y.frac)},
             {at(x.i1, y.i0), x.frac * (1 - y.frac)},
             {at(x.i0, y.i1), (1 - x.frac) * y.frac},
             {at(x.i1, y.i1), x.frac * y.frac}}};
}

std::size_t Btf::texel_at_stochastic(float u, float v, float xi_u, float xi_v) const {
    const LinearSpan x = linear_span(u, m_width), y = linear_span(v, m_height);
    const int i = xi_u < x.frac ? x.i1 : x.i0, j = xi_v < y.frac ? y.i1 : y.i0;
    return static_cast<std::size_t>(j) * m_width + static_cast<std::size_t>(i);
}

Vec3f Btf::interpolate(std::size_t s, const Vec3f& light_local, const Vec3f& view_local) const {
    SLF_CHECK(s < texel_count(), "texel {}", s);
    thread_local std::vector<Resampler::Tap> light_taps, view_taps;
    light_taps.clear();
    view_taps.clear();
    Resampler::taps_at(m_lights, light_local, light_taps, Resampler::Weighting::Cosine);
    Resampler::taps_at(m_views, view_local, view_taps);
    Vec3f sum(0, 0, 0);
    for (const auto& tv : view_taps)
        for (const auto& tl : light_taps) sum += tv.weight * tl.weight * value(s, tl.source, tv.source);
    return sum;
}

Btf Btf::resampled(const DirectionSet& lights, const DirectionSet& views) const {
    Btf out(m_width, m_height, lights, views);
    out.m_name = m_name;
    const Resampler rl(m_lights, lights, Resampler::Weighting::Cosine), rv(m_views, views);
    std::vector<std::vector<Resampler::Tap>> view_taps(views.size());
    for (std::size_t v = 0; v < views.size(); ++v) view_taps[v] = rv.taps(v);
    const std::size_t l_in = light_count() * kChannels;
    parallel_for(texel_count(), 1, [&](std::size_t b, std::size_t e) {
        std::vector<float> mixed(l_in);
        for (std::size_t s = b; s < e; ++s) {
            for (std::size_t v = 0; v < views.size(); ++v) {
                std::fill(mixed.begin(), mixed.end(), 0.0f);
                for (const auto& tap : view_taps[v]) {
                    const float* src = slice(s, tap.source);
                    for (std::size_t i = 0; i < l_in; ++i) mixed[i] += tap.weight * src[i];
                }
                rl.apply(mixed.data(), out.slice(s, v), kChannels);
            }
        }
    });
    return out;
}

void check_btf_values(const Btf& btf, const std::string& where) {
    std::size_t bad = 0, first = 0;
    const float* p = btf.data();
    for (std::size_t i = 0; i < btf.value_count(); ++i)
        if (!std::isfinite(p[i]) || p[i] < 0) {
            if (bad++ == 0) first = i;
        }
    if (bad == 0) return;
    const std::size_t per_texel = btf.view_count() * btf.light_count() * Btf::kChannels;
    const std::size_t s = first / per_texel, rest = first % per_texel;
    const std::size_t v = rest / (btf.light_count() * Btf::kChannels);
    const std::size_t l = (rest / Btf::kChannels) % btf.light_count();
    throw Error(where, "finite, non-negative apparent BRDF values",
                fmt::format("{} bad values (first at texel {}, light {}, view {}: {})", bad, s, l, v, p[first]));
}

BtfStats compute_btf_stats(const Btf& btf) {
    BtfStats st;
    if (btf.value_count() == 0) return st;
    Eigen::Vector3d mn = Eigen::Vector3d::Constant(1e300), mx = Eigen::Vector3d::Constant(-1e300), sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d albedo = Eigen::Vector3d::Zero();
    for (std::size_t s = 0; s < btf.texel_count(); ++s)
        for (std::size_t v = 0; v < btf.view_count(); ++v) {
            const float* p = btf.slice(s, v);
            for (std::size_t l = 0; l < btf.light_count(); ++l)
                for (int c = 0; c < 3; ++c) {
                    double x = p[l * 3 + c];
                    mn[c] = std::min(mn[c], x);
                    mx[c] = std::max(mx[c], x);
                    sum[c] += x;
                    albedo[c] += x * btf.lights().cosine_quadrature_weight(l);
                }
        }
    const double n = static_cast<double>(btf.texel_count() * btf.view_count() * btf.light_count());
    const double nv = static_cast<double>(btf.texel_count() * btf.view_count());
    st.min = mn.cast<float>();
    st.max = mx.cast<float>();
    st.mean = (sum / n).cast<float>();
    st.mean_albedo = (albedo / nv).cast<float>();
    return st;
}

}  // namespace slf
