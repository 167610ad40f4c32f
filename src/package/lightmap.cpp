// Lightmaps of a surface light field: view average, L1 spherical harmonics, gutter filling.
//
// S. J. Gortler, R. Grzeszczuk, R. Szeliski, M. F. Cohen 1996, "The Lumigraph", SIGGRAPH
// (push-pull). P.-P. Sloan 2008, "Stupid Spherical Harmonics (SH) Tricks", GDC.
#include "slf/package/lightmap.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"
#include "slf/generate/spherical_harmonics.h"
#include "slf/scene/atlas.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace slf {

ViewProjection::ViewProjection(const DirectionSet& set) {
    const std::size_t n = set.size();
    SLF_CHECK(n > 0);
    m_mean.assign(n, 0.0);
    double total = 0;
    for (std::size_t d = 0; d < n; ++d) {
        const double c = std::max(0.0, static_cast<double>(set.direction(d).z()));
        m_mean[d] = c * set.cosine_quadrature_weight(d);
        total += m_mean[d];
    }
    SLF_CHECK(total > 0);
    for (double& w : m_mean) w /= total;

    // Weighted least squares on the hemisphere: c = G^-1 Y^T W L, G = Y^T W Y.
    Eigen::MatrixXd y(n, kLightmapShCoefficients);
    Eigen::VectorXd w(n);
    for (std::size_t d = 0; d < n; ++d) {
        double v[kLightmapShCoefficients];
        sh::evaluate(2, set.direction(d).cast<double>(), v);
        for (int i = 0; i < kLightmapShCoefficients; ++i) y(d, i) = v[i];
        w(d) = set.in_domain(d) ? set.solid_angle(d) : 0.0;
    }
    const Eigen::MatrixXd ytw = y.transpose() * w.asDiagonal();
    const Eigen::Matrix4d g = ytw * y;
    const Eigen::MatrixXd a = g.ldlt().solve(ytw);  // 4 x D
    for (int i = 0; i < kLightmapShCoefficients; ++i) {
        m_sh[i].resize(n);
        for (std::size_t d = 0; d < n; ++d) m_sh[i][d] = a(i, d);
    }
}

void ViewProjection::project(const float* values, float* mean_rgb, float* sh_rgb) const {
    const std::size_t n = m_mean.size();
    for (int ch = 0; ch < 3; ++ch) {
        double m = 0;
        double c[kLightmapShCoefficients] = {0, 0, 0, 0};
        for (std::size_t d = 0; d < n; ++d) {
            const double v = values[d * 3 + ch];
            m += m_mean[d] * v;
            for (int i = 0; i < kLightmapShCoefficients; ++i) c[i] += m_sh[i][d] * v;
        }
        mean_rgb[ch] = static_cast<float>(m);
        for (int i = 0; i < kLightmapShCoefficients; ++i) sh_rgb[i * 3 + ch] = static_cast<float>(c[i]);
    }
}

float BakedLightmap::mean_max() const {
    float m = 0;
    for (std::size_t t = 0; t < valid.size(); ++t)
        if (valid[t]) m = std::max({m, mean[t * 3], mean[t * 3 + 1], mean[t * 3 + 2]});
    return m;
}

Vec3f BakedLightmap::mean_average() const {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    std::size_t count = 0;
    for (std::size_t t = 0; t < valid.size(); ++t)
        if (valid[t]) s += Eigen::Vector3d(mean[t * 3], mean[t * 3 + 1], mean[t * 3 + 2]), ++count;
    return count ? Vec3f((s / static_cast<double>(count)).cast<float>()) : Vec3f::Zero();
}

BakedLightmap bake_lightmap(const CompressedSlf& slfc, int level, bool fill_gutters, const Vec3f& added) {
    SLF_CHECK(level >= 0 && level < static_cast<int>(slfc.levels.size()));
    const CompressedLevel& lv = slfc.levels[level];
    const ViewProjection projection(slfc.directions());
    const std::size_t d = slfc.direction_count();
    BakedLightmap out;
    out.width = lv.width;
    out.height = lv.height;
    out.valid = lv.valid;
    out.mean.assign(lv.texel_count() * 3, 0.0f);
    out.sh.assign(lv.texel_count() * kLightmapShCoefficients * 3, 0.0f);
    parallel_for(lv.texel_count(), 1024, [&](std::size_t b, std::size_t e) {
        std::vector<float> values(d * 3);
        for (std::size_t t = b; t < e; ++t) {
            if (!lv.valid[t]) continue;
            slfc.reconstruct(lv, t, values.data());
            for (std::size_t k = 0; k < d; ++k)
                for (int ch = 0; ch < 3; ++ch) values[k * 3 + static_cast<std::size_t>(ch)] += added[ch];
            projection.project(values.data(), &out.mean[t * 3], &out.sh[t * kLightmapShCoefficients * 3]);
        }
    });
    if (fill_gutters) {
        fill_invalid_texels(out.mean.data(), 3, out.width, out.height, out.valid);
        fill_invalid_texels(out.sh.data(), kLightmapShCoefficients * 3, out.width, out.height, out.valid);
    }
    return out;
}

namespace {

// One pull step: the 2 x 2 weighted mean of `fine` (weights in [0, 1]), coarse weight min(1, sum).
void pull(const std::vector<float>& fine, const std::vector<float>& wf, int fw, int fh, std::size_t ch, std::vector<float>& coarse,
          std::vector<float>& wc, int cw, int chh) {
    coarse.assign(static_cast<std::size_t>(cw) * chh * ch, 0.0f);
    wc.assign(static_cast<std::size_t>(cw) * chh, 0.0f);
    for (int y = 0; y < chh; ++y)
        for (int x = 0; x < cw; ++x) {
            const std::size_t c = static_cast<std::size_t>(y) * cw + x;
            float wsum = 0;
            for (int dy = 0; dy < 2; ++dy)
                for (int dx = 0; dx < 2; ++dx) {
                    const int xx = 2 * x + dx, yy = 2 * y + dy;
                    if (xx >= fw || yy >= fh) continue;
                    const std::size_t f = static_cast<std::size_t>(yy) * fw + xx;
                    if (wf[f] <= 0) continue;
                    wsum += wf[f];
                    for (std::size_t k = 0; k < ch; ++k) coarse[c * ch + k] += wf[f] * fine[f * ch + k];
                }
            if (wsum > 0)
                for (std::size_t k = 0; k < ch; ++k) coarse[c * ch + k] /= wsum;
            wc[c] = std::min(1.0f, wsum);
        }
}

void push_pull(std::vector<float>& data, std::vector<float>& w, int width, int height, std::size_t ch) {
    if (width <= 1 && height <= 1) return;
    const int cw = (width + 1) / 2, chh = (height + 1) / 2;
    std::vector<float> coarse, wc;
    pull(data, w, width, height, ch, coarse, wc, cw, chh);
    push_pull(coarse, wc, cw, chh, ch);
    // Push: texels of weight w < 1 blend in (1 - w) of their parent.
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const std::size_t f = static_cast<std::size_t>(y) * width + x;
            if (w[f] >= 1) continue;
            const std::size_t c = static_cast<std::size_t>(y / 2) * cw + x / 2;
            for (std::size_t k = 0; k < ch; ++k) data[f * ch + k] = w[f] * data[f * ch + k] + (1 - w[f]) * coarse[c * ch + k];
            w[f] = std::max(w[f], wc[c]);
        }
}

}  // namespace

void fill_invalid_texels(float* data, std::size_t channels, int width, int height, const std::vector<std::uint8_t>& valid) {
    const std::size_t n = static_cast<std::size_t>(width) * height;
    SLF_CHECK(valid.size() == n);
    if (std::none_of(valid.begin(), valid.end(), [](std::uint8_t v) { return v != 0; })) return;
    constexpr int kRings = kGutterTexels + 2;
    dilate_gutter(data, channels, width, height, valid, kRings);
    // The rings just filled count as known; push-pull fills the rest.
    std::vector<float> w(n, 0.0f);
    std::vector<float> values(data, data + n * channels);
    {
        // Recompute which texels dilate_gutter reached: ring by ring, as it does.
        std::vector<std::uint8_t> filled = valid;
        for (int ring = 0; ring < kRings; ++ring) {
            std::vector<std::uint8_t> next = filled;
            for (int y = 0; y < height; ++y)
                for (int x = 0; x < width; ++x) {
                    const std::size_t t = static_cast<std::size_t>(y) * width + x;
                    if (filled[t]) continue;
                    for (int dy = -1; dy <= 1 && !next[t]; ++dy)
                        for (int dx = -1; dx <= 1; ++dx) {
                            const int xx = x + dx, yy = y + dy;
                            if (xx < 0 || yy < 0 || xx >= width || yy >= height) continue;
                            if (filled[static_cast<std::size_t>(yy) * width + xx]) {
                                next[t] = 1;
                                break;
                            }
                        }
                }
            filled.swap(next);
        }
        for (std::size_t t = 0; t < n; ++t) w[t] = filled[t] ? 1.0f : 0.0f;
    }
    push_pull(values, w, width, height, channels);
    for (std::size_t t = 0; t < n; ++t)
        if (!valid[t])
            for (std::size_t k = 0; k < channels; ++k) data[t * channels + k] = values[t * channels + k];
}

}  // namespace slf
