#include "slf/slf/surface_light_field.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/directions/resample.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace slf {

SurfaceLightField::SurfaceLightField(int width, int height, DirectionSet directions)
    : m_width(width), m_height(height), m_directions(std::move(directions)) {
    SLF_CHECK(width > 0 && height > 0 && !m_directions.empty());
    m_data = allocate_large<float>(value_count());
    float* p = m_data.get();
    const size_t stride = texel_stride();
    parallel_for(texel_count(), 4096, [&](size_t b, size_t e) { std::memset(p + b * stride, 0, (e - b) * stride * sizeof(float)); });
    m_mask.assign(texel_count(), 1);
}

std::size_t SurfaceLightField::valid_count() const { return static_cast<size_t>(std::count(m_mask.begin(), m_mask.end(), 1)); }

SurfaceLightField SurfaceLightField::resampled(const DirectionSet& to) const {
    SurfaceLightField out(m_width, m_height, to);
    out.m_mask = m_mask;
    out.m_provenance = m_provenance;
    Resampler resampler(m_directions, to);
    parallel_for(texel_count(), 1024, [&](size_t b, size_t e) {
        for (size_t t = b; t < e; ++t) resampler.apply(texel(t), out.texel(t), kChannels);
    });
    return out;
}

SlfStats compute_stats(const SurfaceLightField& slf) {
    struct Partial {
        size_t valid = 0, non_finite = 0;
        Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::infinity());
        Vec3f hi = Vec3f::Constant(-std::numeric_limits<float>::infinity());
        Vec3d sum = Vec3d::Zero();
        size_t count = 0;
    };
    const size_t texels = slf.texel_count();
    constexpr size_t kBlock = 4096;
    std::vector<Partial> parts((texels + kBlock - 1) / kBlock);
    const size_t d = slf.direction_count();
    parallel_for(parts.size(), 1, [&](size_t b, size_t e) {
        for (size_t blk = b; blk < e; ++blk) {
            Partial& p = parts[blk];
            for (size_t t = blk * kBlock; t < std::min(texels, (blk + 1) * kBlock); ++t) {
                const float* v = slf.texel(t);
                bool valid = slf.valid(t);
                p.valid += valid;
                for (size_t k = 0; k < d; ++k)
                    for (int c = 0; c < 3; ++c) {
                        float x = v[k * 3 + c];
                        if (!std::isfinite(x)) {
                            ++p.non_finite;
                            continue;
                        }
                        if (!valid) continue;
                        p.lo[c] = std::min(p.lo[c], x);
                        p.hi[c] = std::max(p.hi[c], x);
                        p.sum[c] += x;
                        if (c == 0) ++p.count;
                    }
            }
        }
    });
    Partial all;
    for (auto& p : parts) {  // combined in block order: deterministic
        all.valid += p.valid, all.non_finite += p.non_finite, all.count += p.count;
        all.lo = all.lo.cwiseMin(p.lo), all.hi = all.hi.cwiseMax(p.hi), all.sum += p.sum;
    }
    SlfStats s;
    s.valid_texels = all.valid;
    s.non_finite = all.non_finite;
    if (all.count > 0) {
        s.min = all.lo, s.max = all.hi;
        s.mean = (all.sum / static_cast<double>(all.count)).cast<float>();
    }
    return s;
}

}  // namespace slf
