#include "slf/compress/lossless.h"

#include "slf/compress/compressor.h"
#include "slf/core/error.h"

#include <cmath>
#include <optional>

namespace slf {

CompressedSlf lossless_compressed(const SurfaceLightField& slf, int levels, int gutter_rings) {
    const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(slf.direction_count()))));
    if (!(slf.directions() == DirectionSet::parabolic(side)))
        throw Error("lossless .slfc", "an SLF on a parabolic N x N map", slf.directions().name());
    CompressedSlf out;
    out.method = CompressionMethod::Vq;
    out.map_side = side;
    out.components = 0;
    out.atlas_width = slf.width();
    out.atlas_height = slf.height();
    out.encoding = WeightEncoding::Half;
    const int chain = full_mip_chain(slf.width(), slf.height());
    const int count = levels > 0 ? std::min(levels, chain) : chain;
    out.levels.resize(static_cast<std::size_t>(count));
    const std::size_t values = slf.texel_stride();
    std::uint32_t next = 0;
    // One level: a cluster (its mean the texel's values) per texel with valid level-0 texels
    // under it, then the gutter dilation the compressor applies.
    auto store = [&](int l, const SurfaceLightField& s, const std::vector<std::uint32_t>& under) {
        CompressedLevel& lv = out.levels[static_cast<std::size_t>(l)];
        lv.width = s.width(), lv.height = s.height();
        lv.cluster.assign(lv.texel_count(), 0);
        lv.valid.assign(lv.texel_count(), 0);
        for (std::size_t t = 0; t < lv.texel_count(); ++t) {
            if (under[t] == 0) continue;
            lv.cluster[t] = next++;
            lv.valid[t] = 1;
            out.bases.insert(out.bases.end(), s.texel(t), s.texel(t) + values);
        }
        dilate_level(lv, 0, gutter_rings);
    };
    std::vector<std::uint32_t> under(slf.texel_count()), coarse_under;
    for (std::size_t t = 0; t < under.size(); ++t) under[t] = slf.valid(t) ? 1u : 0u;
    store(0, slf, under);
    std::optional<SurfaceLightField> fine;
    for (int l = 1; l < count; ++l) {
        SurfaceLightField coarse = downsample_level(fine ? *fine : slf, under, coarse_under);
        store(l, coarse, coarse_under);
        fine = std::move(coarse);
        under.swap(coarse_under);
    }
    if (next == 0) throw Error("lossless .slfc", "at least one valid texel", "none");
    out.clusters = static_cast<int>(next);
    return out;
}

}  // namespace slf
