// Texel geometry for texel-space shading (see the header).
#include "slf/render/texel_geometry.h"

#include "slf/core/error.h"
#include "slf/scene/atlas.h"

#include <algorithm>

namespace slf {

LevelPacking pack_levels(const CompressedSlf& slfc) {
    LevelPacking p;
    // Block-compressed weights: every level starts on a block (4 x 4) boundary, and the atlas
    // is whole blocks, so that each level's blocks are copied into the packed atlas as they are.
    // Cluster blocks (CompressedSlf::cluster_block): the same, so that each packed 4 x 4 block
    // is one block of one level, whose cluster is one index of the block-resolution texture.
    const int align = is_block_encoding(slfc.encoding) || slfc.cluster_block > 1 ? 4 : 1;
    auto up = [&](int v) { return (v + align - 1) / align * align; };
    int y = 0;
    for (std::size_t l = 0; l < slfc.levels.size(); ++l) {
        const auto& lv = slfc.levels[l];
        if (l == 0) {
            p.origin.push_back({0, 0});
        } else {
            p.origin.push_back({up(slfc.levels[0].width), y});
            y += up(lv.height);
        }
        p.size.push_back({lv.width, lv.height});
        p.width = std::max(p.width, up(p.origin.back()[0] + lv.width));
        p.height = std::max(p.height, up(p.origin.back()[1] + lv.height));
    }
    return p;
}

Frame TexelGeometry::frame_at(int x, int y) const { return Frame::from_normal_tangent(at(normal, x, y), at(tangent, x, y)); }

TexelGeometry compute_texel_geometry(const Mesh& mesh, const CompressedSlf& slfc, const std::string& where) {
    SLF_CHECK(!slfc.levels.empty(), "compressed SLF without levels");
    const int w0 = slfc.levels[0].width, h0 = slfc.levels[0].height;
    AtlasSampling atlas;
    try {
        atlas = sample_atlas(mesh, w0, h0, where);
    } catch (const Error& e) {
        throw Error(where, "a mesh whose charts do not overlap (texel-space shading; --shading fragment draws it)", e.what());
    }

    TexelGeometry g;
    g.packing = pack_levels(slfc);
    const std::size_t packed = static_cast<std::size_t>(g.packing.width) * static_cast<std::size_t>(g.packing.height);
    g.position.assign(packed * 4, 0.0f);
    g.normal.assign(packed * 4, 0.0f);
    g.tangent.assign(packed * 4, 0.0f);

    // Per level: means of position, normal and tangent (9 floats) over the covered level-0
    // texels with a surface point, and a 10th value 1 marking texels that hold a mean; the
    // gutter is then filled from neighbours (the marker with it) and the result written packed.
    constexpr std::size_t kStride = 10;
    for (std::size_t l = 0; l < slfc.levels.size(); ++l) {
        const int wl = g.packing.size[l][0], hl = g.packing.size[l][1];
        const std::size_t n = static_cast<std::size_t>(wl) * static_cast<std::size_t>(hl);
        std::vector<float> sum(n * kStride, 0.0f);
        std::vector<std::uint32_t> count(n, 0);
        for (int y = 0; y < h0; ++y)
            for (int x = 0; x < w0; ++x) {
                const std::size_t t0 = static_cast<std::size_t>(y) * static_cast<std::size_t>(w0) + static_cast<std::size_t>(x);
                if (!atlas.valid[t0]) continue;
                const int xl = x >> l, yl = y >> l;
                if (xl >= wl || yl >= hl) continue;
                const std::size_t t = static_cast<std::size_t>(yl) * static_cast<std::size_t>(wl) + static_cast<std::size_t>(xl);
                const AtlasTexel& a = atlas.texels[t0];
                float* s = &sum[t * kStride];
                for (int c = 0; c < 3; ++c) s[c] += a.position[c], s[3 + c] += a.frame.n[c], s[6 + c] += a.frame.t[c];
                ++count[t];
            }
        std::vector<std::uint8_t> valid(n, 0);
        for (std::size_t t = 0; t < n; ++t) {
            if (count[t] == 0) continue;
            valid[t] = 1;
            for (std::size_t c = 0; c + 1 < kStride; ++c) sum[t * kStride + c] /= static_cast<float>(count[t]);
            sum[t * kStride + kStride - 1] = 1.0f;
        }
        dilate_gutter(sum.data(), kStride, wl, hl, valid, kTexelGeometryRings);
        const auto [ox, oy] = g.packing.origin[l];
        for (int y = 0; y < hl; ++y)
            for (int x = 0; x < wl; ++x) {
                const std::size_t t = static_cast<std::size_t>(y) * static_cast<std::size_t>(wl) + static_cast<std::size_t>(x);
                const float* s = &sum[t * kStride];
                if (s[kStride - 1] < 0.5f) continue;
                const Frame f = Frame::from_normal_tangent(Vec3f(s[3], s[4], s[5]), Vec3f(s[6], s[7], s[8]));
                const std::size_t p = g.index(ox + x, oy + y) * 4;
                for (int c = 0; c < 3; ++c) {
                    g.position[p + static_cast<std::size_t>(c)] = s[c];
                    g.normal[p + static_cast<std::size_t>(c)] = f.n[c];
                    g.tangent[p + static_cast<std::size_t>(c)] = f.t[c];
                }
                g.position[p + 3] = 1.0f;
            }
    }
    return g;
}

}  // namespace slf
