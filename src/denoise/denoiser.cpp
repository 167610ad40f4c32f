// Texture-space SLF denoising: the joint bilateral filter of slf/denoise/denoiser.h over 3D
// neighbourhoods from a hash grid.
#include "slf/denoise/denoiser.h"

#include "slf/core/clock.h"
#include "slf/core/colour.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace slf {

namespace {

constexpr float kSeamNormalCos = 0.95f;  // the noise estimate's neighbours: nearly coplanar
constexpr float kNoiseRadius = 1.5f;     // the noise estimate's neighbourhood, texel spacings
constexpr float kMadToSigma = 1.4826f;   // standard deviation of a normal over its median |x|
// The noise estimate's neighbours, with an albedo guide: ln(albedo) within this many albedo_sigma.
constexpr float kNoiseAlbedoSigmas = 2.0f;
constexpr float kAlbedoFloor = 1e-4f;  // the guide's albedo is at least this
constexpr std::size_t kGrain = 256;

// Valid texels sorted by the 3D cell of side `cell` they fall in: the cells around a point are
// contiguous runs found by binary search. Deterministic (ties by texel index).
class HashGrid {
public:
    HashGrid(const std::vector<Vec3f>& positions, const std::vector<std::uint32_t>& texels, float cell) : m_cell(cell) {
        m_entries.reserve(texels.size());
        for (std::uint32_t t : texels) m_entries.push_back({key_of(cell_of(positions[t])), t});
        std::sort(m_entries.begin(), m_entries.end(),
                  [](const Entry& a, const Entry& b) { return a.key != b.key ? a.key < b.key : a.texel < b.texel; });
    }
    // Calls f(q) for every texel in the 27 cells around p (a superset of those within one cell).
    template <class F>
    void for_each_near(const Vec3f& p, F&& f) const {
        const Eigen::Vector3i c = cell_of(p);
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const std::uint64_t k = key_of(c + Eigen::Vector3i(dx, dy, dz));
                    auto it = std::lower_bound(m_entries.begin(), m_entries.end(), k,
                                               [](const Entry& e, std::uint64_t key) { return e.key < key; });
                    for (; it != m_entries.end() && it->key == k; ++it) f(it->texel);
                }
    }

private:
    struct Entry {
        std::uint64_t key;
        std::uint32_t texel;
    };
    // Cell coordinates clamped to +-2^20 (the key's range): far-out points share border cells,
    // which only adds candidates that the distance test then drops.
    Eigen::Vector3i cell_of(const Vec3f& p) const {
        auto c = [&](float v) { return static_cast<int>(std::clamp(std::floor(v / m_cell), -kMaxCell, kMaxCell)); };
        return Eigen::Vector3i(c(p.x()), c(p.y()), c(p.z()));
    }
    static constexpr float kMaxCell = float(1 << 20) - 1;
    static std::uint64_t key_of(const Eigen::Vector3i& c) {  // 21 bits per axis, offset to unsigned
        auto part = [](int v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(v) + (1 << 20)) & 0x1FFFFF; };
        return part(c.x()) | part(c.y()) << 21 | part(c.z()) << 42;
    }
    float m_cell;
    std::vector<Entry> m_entries;
};

std::vector<float> view_mean_luminance(const SurfaceLightField& slf, const std::vector<std::uint32_t>& texels,
                                       const std::vector<float>* albedo) {
    std::vector<float> m(slf.texel_count(), 0.0f);
    const std::size_t dirs = slf.direction_count();
    for (std::uint32_t t : texels) {
        double s = 0;
        for (std::size_t d = 0; d < dirs; ++d) s += luminance(slf.radiance(t, d));
        m[t] = static_cast<float>(s / static_cast<double>(dirs));
        if (albedo) m[t] /= std::max((*albedo)[t], kAlbedoFloor);
    }
    return m;
}

// The relative noise of m: each texel's deviation from the mean of its nearly coplanar neighbours
// within kNoiseRadius spacings, relative to that mean; the median absolute deviation as a sigma,
// corrected for the neighbours' own noise (the difference has variance sigma^2 (1 + 1 / k)).
float estimate_relative_noise(const std::vector<float>& m, const DenoiseGuides& g, const std::vector<std::uint32_t>& texels,
                              const HashGrid& grid, float spacing, float albedo_sigma) {
    const float r2 = kNoiseRadius * kNoiseRadius * spacing * spacing;
    const float max_log_albedo = kNoiseAlbedoSigmas * albedo_sigma;
    auto log_albedo = [&](std::uint32_t t) { return std::log(std::max(g.albedo[t], kAlbedoFloor)); };
    std::vector<float> dev(texels.size(), -1.0f);
    std::vector<float> count(texels.size(), 0.0f);
    parallel_for(texels.size(), kGrain, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
            const std::uint32_t t = texels[i];
            double sum = 0;
            int k = 0;
            grid.for_each_near(g.positions[t], [&](std::uint32_t q) {
                if (q == t || (g.positions[q] - g.positions[t]).squaredNorm() > r2 || g.normals[q].dot(g.normals[t]) < kSeamNormalCos)
                    return;
                if (!g.albedo.empty() && !(std::abs(log_albedo(q) - log_albedo(t)) <= max_log_albedo)) return;
                sum += m[q], ++k;
            });
            if (k < 3 || !(sum > 0)) continue;
            const double mean = sum / k;
            dev[i] = static_cast<float>(std::abs(m[t] - mean) / mean);
            count[i] = static_cast<float>(k);
        }
    });
    std::vector<float> d;
    double k_sum = 0;
    for (std::size_t i = 0; i < dev.size(); ++i)
        if (dev[i] >= 0) d.push_back(dev[i]), k_sum += count[i];
    if (d.empty()) return 0;
    const double k_mean = k_sum / static_cast<double>(d.size());
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
    return static_cast<float>(kMadToSigma * d[d.size() / 2] / std::sqrt(1 + 1 / k_mean));
}

}  // namespace

DenoiseGuides denoise_guides(const AtlasSampling& atlas) {
    DenoiseGuides g;
    g.positions.resize(atlas.texel_count());
    g.normals.resize(atlas.texel_count());
    for (std::size_t t = 0; t < atlas.texel_count(); ++t) {
        g.positions[t] = atlas.texels[t].position;
        g.normals[t] = atlas.texels[t].frame.n;
    }
    return g;
}

SurfaceLightField denoise(const SurfaceLightField& slf, const DenoiseGuides& guides, const DenoiseOptions& o, DenoiseStats* stats_out) {
    const double t0 = steady_seconds();
    SLF_CHECK(guides.positions.size() == slf.texel_count() && guides.normals.size() == slf.texel_count(),
              "guides of {} texels, SLF of {}", guides.positions.size(), slf.texel_count());
    SLF_CHECK(guides.albedo.empty() || guides.albedo.size() == slf.texel_count());
    SLF_CHECK(guides.variance.empty() || guides.variance.size() == slf.texel_count());
    SLF_CHECK(o.radius > 0 && o.normal_power >= 0 && o.range_sigmas > 0 && o.albedo_sigma > 0);
    SurfaceLightField out(slf.width(), slf.height(), slf.directions());
    out.set_provenance(slf.provenance());
    std::copy(slf.data(), slf.data() + slf.value_count(), out.data());
    std::vector<std::uint32_t> texels;
    for (std::size_t t = 0; t < slf.texel_count(); ++t) {
        out.set_valid(t, slf.valid(t));
        if (slf.valid(t)) texels.push_back(static_cast<std::uint32_t>(t));
    }
    DenoiseStats stats;
    const float spacing = guides.texel_spacing > 0 ? guides.texel_spacing
                                                   : median_texel_spacing(slf.width(), slf.height(), guides.positions, slf.mask());
    stats.texel_spacing = spacing;
    if (texels.size() < 2 || !(spacing > 0)) {
        if (stats_out) *stats_out = stats;
        return out;
    }
    const float radius = o.radius * spacing;
    const HashGrid grid(guides.positions, texels, radius);
    const std::vector<float>* albedo = guides.albedo.empty() ? nullptr : &guides.albedo;
    const std::vector<float> m = view_mean_luminance(slf, texels, albedo);
    float s_rel = 0;
    if (guides.variance.empty()) {
        // The grid's cells are `radius` wide: it serves the smaller noise neighbourhood too.
        s_rel = estimate_relative_noise(m, guides, texels, grid, spacing, o.albedo_sigma);
        stats.relative_noise = s_rel;
    }
    auto variance = [&](std::uint32_t t) { return guides.variance.empty() ? s_rel * s_rel * m[t] * m[t] : guides.variance[t]; };

    const std::size_t stride = slf.texel_stride();
    const float inv_2sp2 = 1.0f / (2 * (0.5f * radius) * (0.5f * radius));
    const float inv_2c2 = 1.0f / (2 * o.range_sigmas * o.range_sigmas);
    const float inv_2a2 = 1.0f / (2 * o.albedo_sigma * o.albedo_sigma);
    std::vector<float> log_albedo;
    if (albedo) {
        log_albedo.assign(slf.texel_count(), 0.0f);
        for (std::uint32_t t : texels) log_albedo[t] = std::log(std::max((*albedo)[t], kAlbedoFloor));
    }
    std::vector<double> neighbours(texels.size(), 0.0);
    parallel_for(texels.size(), kGrain, [&](std::size_t b, std::size_t e) {
        std::vector<double> acc(stride);
        for (std::size_t i = b; i < e; ++i) {
            const std::uint32_t t = texels[i];
            const Vec3f& p = guides.positions[t];
            const Vec3f& n = guides.normals[t];
            const float vt = variance(t);
            std::fill(acc.begin(), acc.end(), 0.0);
            double wsum = 0;
            int k = 0;
            grid.for_each_near(p, [&](std::uint32_t q) {
                const float d2 = (guides.positions[q] - p).squaredNorm();
                if (d2 > radius * radius) return;
                const float cos_n = n.dot(guides.normals[q]);
                if (!(cos_n > 0)) return;
                const float v = vt + variance(q);
                const float dm = m[t] - m[q];
                const float w_range = v > 0 ? std::exp(-dm * dm * inv_2c2 / v) : (dm == 0 ? 1.0f : 0.0f);
                float w = std::exp(-d2 * inv_2sp2) * std::pow(cos_n, o.normal_power) * w_range;
                if (albedo) {
                    const float dl = log_albedo[t] - log_albedo[q];
                    w *= std::exp(-dl * dl * inv_2a2);
                }
                if (!(w > 0)) return;
                const float* src = slf.texel(q);
                const float a = albedo ? 1.0f / std::max((*albedo)[q], kAlbedoFloor) : 1.0f;
                for (std::size_t j = 0; j < stride; ++j) acc[j] += double(w * a) * src[j];
                wsum += w, ++k;
            });
            neighbours[i] = k;
            if (!(wsum > 0)) continue;
            float* dst = out.texel(t);
            const double scale = (albedo ? std::max((*albedo)[t], kAlbedoFloor) : 1.0f) / wsum;
            for (std::size_t j = 0; j < stride; ++j) dst[j] = static_cast<float>(acc[j] * scale);
        }
    });
    // Energy: every direction and channel keeps its mean over the valid texels.
    std::vector<double> in_sum(stride, 0.0), out_sum(stride, 0.0);
    for (std::uint32_t t : texels)
        for (std::size_t j = 0; j < stride; ++j) in_sum[j] += slf.texel(t)[j], out_sum[j] += out.texel(t)[j];
    for (std::size_t j = 0; j < stride; ++j) {
        if (!(out_sum[j] > 0)) continue;
        const float s = static_cast<float>(in_sum[j] / out_sum[j]);
        for (std::uint32_t t : texels) out.texel(t)[j] *= s;
    }
    double nsum = 0;
    for (double k : neighbours) nsum += k;
    stats.mean_neighbours = nsum / static_cast<double>(texels.size());
    if (guides.variance.empty())
        stats.relative_noise_after = estimate_relative_noise(view_mean_luminance(out, texels, albedo), guides, texels, grid, spacing,
                                                             o.albedo_sigma);
    stats.seconds = steady_seconds() - t0;
    if (stats_out) *stats_out = stats;
    return out;
}

}  // namespace slf
