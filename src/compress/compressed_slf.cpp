#include "slf/compress/compressed_slf.h"

#include "slf/compress/block_clusters.h"
#include "slf/compress/rgtc.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"

#include <Imath/half.h>

#include <algorithm>
#include <cmath>

namespace slf {

std::string to_string(CompressionMethod m) {
    switch (m) {
    case CompressionMethod::LocalPca: return "local-pca";
    case CompressionMethod::Pca: return "pca";
    case CompressionMethod::Vq: return "vq";
    }
    return "local-pca";
}

CompressionMethod parse_compression_method(const std::string& name, const std::string& where) {
    if (name == "local-pca") return CompressionMethod::LocalPca;
    if (name == "pca") return CompressionMethod::Pca;
    if (name == "vq") return CompressionMethod::Vq;
    throw Error(where, "method local-pca, pca or vq", fmt::format("'{}'", name));
}

std::string to_string(WeightEncoding e) {
    switch (e) {
    case WeightEncoding::Half: return "half";
    case WeightEncoding::Unorm16: return "unorm16";
    case WeightEncoding::Unorm8: return "unorm8";
    case WeightEncoding::Bc4: return "bc4";
    case WeightEncoding::Bc5: return "bc5";
    }
    return "half";
}

WeightEncoding parse_weight_encoding(const std::string& name, const std::string& where) {
    if (name == "half") return WeightEncoding::Half;
    if (name == "unorm16") return WeightEncoding::Unorm16;
    if (name == "unorm8") return WeightEncoding::Unorm8;
    if (name == "bc4") return WeightEncoding::Bc4;
    if (name == "bc5") return WeightEncoding::Bc5;
    throw Error(where, "weight encoding half, unorm16, unorm8, bc4 or bc5", fmt::format("'{}'", name));
}

int weight_bits(WeightEncoding e) { return is_block_encoding(e) ? 4 : e == WeightEncoding::Unorm8 ? 8 : 16; }
int weight_code_bits(WeightEncoding e) { return e == WeightEncoding::Half || e == WeightEncoding::Unorm16 ? 16 : 8; }
bool is_block_encoding(WeightEncoding e) { return e == WeightEncoding::Bc4 || e == WeightEncoding::Bc5; }
int block_channels(WeightEncoding e) { return e == WeightEncoding::Bc4 ? 1 : e == WeightEncoding::Bc5 ? 2 : 0; }
int block_layers(WeightEncoding e, int components) {
    return e == WeightEncoding::Bc4 ? components : e == WeightEncoding::Bc5 ? (components + 1) / 2 : 0;
}

std::size_t level_block_bytes(const CompressedLevel& level, WeightEncoding e, int components) {
    if (!is_block_encoding(e)) return 0;
    return static_cast<std::size_t>(block_layers(e, components)) * rgtc_image_bytes(level.width, level.height, block_channels(e));
}

void decode_level_blocks(CompressedLevel& lv, WeightEncoding e, int K) {
    SLF_CHECK(lv.blocks.size() == level_block_bytes(lv, e, K), "level blocks of {} bytes, {} expected", lv.blocks.size(),
              level_block_bytes(lv, e, K));
    const int ch = block_channels(e), layers = block_layers(e, K);
    const std::size_t n = lv.texel_count(), image = rgtc_image_bytes(lv.width, lv.height, ch);
    lv.weights.assign(n * static_cast<std::size_t>(K), 0);
    for (int j = 0; j < layers; ++j) {
        const std::vector<std::uint8_t> codes = decode_rgtc_image(lv.blocks.data() + static_cast<std::size_t>(j) * image, lv.width,
                                                                  lv.height, ch);
        for (int c = 0; c < ch; ++c) {
            const int k = j * ch + c;
            if (k >= K) break;
            for (std::size_t t = 0; t < n; ++t)
                lv.weights[t * static_cast<std::size_t>(K) + static_cast<std::size_t>(k)] =
                    codes[t * static_cast<std::size_t>(ch) + static_cast<std::size_t>(c)];
        }
    }
}

void encode_level_blocks(CompressedLevel& lv, WeightEncoding e, int K, const std::vector<float>& codes,
                         const std::vector<float>& importance) {
    const int ch = block_channels(e), layers = block_layers(e, K);
    SLF_CHECK(ch > 0, "block encoding expected, {} found", to_string(e));
    const std::size_t n = lv.texel_count(), Ks = static_cast<std::size_t>(K);
    SLF_CHECK(importance.size() == n * Ks && codes.size() == n * Ks, "level of {} texels x {} weights", n, K);
    lv.blocks.clear();
    std::vector<float> target(n * static_cast<std::size_t>(ch)), weight(n * static_cast<std::size_t>(ch));
    for (int j = 0; j < layers; ++j) {
        for (int c = 0; c < ch; ++c) {
            const int k = j * ch + c;
            for (std::size_t t = 0; t < n; ++t) {
                const std::size_t v = t * static_cast<std::size_t>(ch) + static_cast<std::size_t>(c);
                target[v] = k < K ? codes[t * Ks + static_cast<std::size_t>(k)] : 0.0f;
                weight[v] = k < K ? importance[t * Ks + static_cast<std::size_t>(k)] : 0.0f;
            }
        }
        const std::vector<std::uint8_t> b = encode_rgtc_image(target, weight, lv.width, lv.height, ch);
        lv.blocks.insert(lv.blocks.end(), b.begin(), b.end());
    }
    decode_level_blocks(lv, e, K);
}

std::uint16_t encode_weight(float w, WeightEncoding e, float lo, float hi) {
    if (e == WeightEncoding::Half) return Imath::half(w).bits();
    const float top = e == WeightEncoding::Unorm16 ? 65535.0f : 255.0f;  // 8-bit and block codes: 255
    if (!(hi > lo)) return 0;
    float q = std::round((w - lo) / (hi - lo) * top);
    return static_cast<std::uint16_t>(std::clamp(q, 0.0f, top));
}

float decode_weight(std::uint16_t code, WeightEncoding e, float lo, float hi) {
    if (e == WeightEncoding::Half) {
        Imath::half h;
        h.setBits(code);
        return static_cast<float>(h);
    }
    const float top = e == WeightEncoding::Unorm16 ? 65535.0f : 255.0f;
    return lo + static_cast<float>(code) * ((hi - lo) / top);
}

float CompressedSlf::weight(const CompressedLevel& level, std::size_t t, int k) const {
    const std::uint16_t code = level.weights[t * static_cast<std::size_t>(components) + k];
    if (encoding == WeightEncoding::Half) return decode_weight(code, encoding, 0, 0);
    const std::size_t r = static_cast<std::size_t>(level.cluster[t]) * components + k;
    return decode_weight(code, encoding, range_lo[r], range_hi[r]);
}

void CompressedSlf::reconstruct(const CompressedLevel& level, std::size_t t, float* out) const {
    const int c = static_cast<int>(level.cluster[t]);
    const std::size_t n = direction_count() * 3;
    const float* mean = layer(c, 0);
    std::copy(mean, mean + n, out);
    for (int k = 0; k < components; ++k) {
        const float w = weight(level, t, k);
        const float* b = layer(c, k + 1);
        for (std::size_t i = 0; i < n; ++i) out[i] += w * b[i];
    }
    // Radiance is never negative: a basis fitted through an outlier undershoots beside it.
    for (std::size_t i = 0; i < n; ++i) out[i] = std::max(out[i], 0.0f);
}

SurfaceLightField CompressedSlf::decompress(int level_index) const {
    SLF_CHECK(level_index >= 0 && static_cast<std::size_t>(level_index) < levels.size());
    const CompressedLevel& level = levels[static_cast<std::size_t>(level_index)];
    SurfaceLightField out(level.width, level.height, directions());
    out.set_provenance(provenance);
    parallel_for(level.texel_count(), 4096, [&](std::size_t b, std::size_t e) {
        for (std::size_t t = b; t < e; ++t) {
            out.set_valid(t, level.valid[t] != 0);
            if (level.valid[t]) reconstruct(level, t, out.texel(t));
        }
    });
    return out;
}

int CompressedSlf::index_bytes(int clusters) { return clusters <= 256 ? 1 : clusters <= 65536 ? 2 : 4; }

std::uint64_t CompressedSlf::payload_bytes() const {
    std::uint64_t bytes = bases.size() * (half_bases ? 2 : sizeof(float)) + (range_lo.size() + range_hi.size()) * sizeof(float);
    const bool blocks = is_block_encoding(encoding);
    const std::uint64_t per_texel = blocks ? 0 : static_cast<std::uint64_t>(components) * (weight_bits(encoding) / 8);
    const std::uint64_t cb = static_cast<std::uint64_t>(std::max(1, cluster_block));
    for (const auto& l : levels) {
        const std::uint64_t indices = ((static_cast<std::uint64_t>(l.width) + cb - 1) / cb) *
                                      ((static_cast<std::uint64_t>(l.height) + cb - 1) / cb);
        bytes += indices * static_cast<std::uint64_t>(index_bytes(clusters)) + l.texel_count() * per_texel +
                 level_block_bytes(l, encoding, components);
    }
    return bytes;
}

void CompressedSlf::validate(const std::string& where) const {
    if (map_side < 1 || map_side > 64) throw Error(where, "a parabolic map of 1 to 64 texels a side", std::to_string(map_side));
    if (clusters < 1) throw Error(where, "at least 1 cluster", std::to_string(clusters));
    if (components < 0 || static_cast<std::size_t>(components) > direction_count() * 3)
        throw Error(where, fmt::format("0 to {} components", direction_count() * 3), std::to_string(components));
    if (bases.size() != layer_count() * direction_count() * 3)
        throw Error(where, fmt::format("{} basis values", layer_count() * direction_count() * 3), std::to_string(bases.size()));
    for (float v : bases)
        if (!std::isfinite(v)) throw Error(where, "finite basis values", "NaN or Inf");
    if (cluster_block != 1 && cluster_block != kClusterBlockSide)
        throw Error(where, fmt::format("a cluster block of 1 or {} texels", kClusterBlockSide), std::to_string(cluster_block));
    if (half_bases)
        for (float v : bases)
            if (static_cast<float>(Imath::half(v)) != v) throw Error(where, "HALF basis values", fmt::format("{}", v));
    const bool ranged = encoding != WeightEncoding::Half && components > 0;
    const std::size_t nr = ranged ? static_cast<std::size_t>(clusters) * components : 0;
    if (range_lo.size() != nr || range_hi.size() != nr)
        throw Error(where, fmt::format("{} weight ranges", nr), std::to_string(range_lo.size()));
    for (std::size_t i = 0; i < nr; ++i)
        if (!std::isfinite(range_lo[i]) || !std::isfinite(range_hi[i]) || range_hi[i] < range_lo[i])
            throw Error(where, "finite weight ranges with lo <= hi", fmt::format("[{}, {}] at {}", range_lo[i], range_hi[i], i));
    if (levels.empty()) throw Error(where, "at least one mip level", "none");
    if (levels[0].width != atlas_width || levels[0].height != atlas_height)
        throw Error(where, fmt::format("level 0 of {} x {}", atlas_width, atlas_height),
                    fmt::format("{} x {}", levels[0].width, levels[0].height));
    for (std::size_t l = 0; l < levels.size(); ++l) {
        const CompressedLevel& lv = levels[l];
        if (l > 0 && (lv.width != (levels[l - 1].width + 1) / 2 || lv.height != (levels[l - 1].height + 1) / 2))
            throw Error(where, fmt::format("level {} of {} x {}", l, (levels[l - 1].width + 1) / 2, (levels[l - 1].height + 1) / 2),
                        fmt::format("{} x {}", lv.width, lv.height));
        const std::size_t n = lv.texel_count();
        if (lv.cluster.size() != n || lv.valid.size() != n || lv.weights.size() != n * static_cast<std::size_t>(components))
            throw Error(where, fmt::format("level {} arrays of {} texels", l, n), "other sizes");
        for (std::size_t t = 0; t < n; ++t)
            if (lv.cluster[t] >= static_cast<std::uint32_t>(clusters))
                throw Error(where, fmt::format("cluster indices below {} in level {}", clusters, l),
                            fmt::format("{} at texel ({}, {})", lv.cluster[t], t % lv.width, t / lv.width));
        if (cluster_block > 1) {
            bool coherent = true;
            (void)block_cluster_map(lv.cluster, lv.width, lv.height, cluster_block, &coherent);
            if (!coherent)
                throw Error(where, fmt::format("one cluster per {0} x {0} block in level {1} (cluster block {0})", cluster_block, l),
                            "a block of several clusters");
        }
        if (encoding == WeightEncoding::Half)
            for (std::size_t i = 0; i < lv.weights.size(); ++i)
                if ((lv.weights[i] & 0x7c00u) == 0x7c00u)
                    throw Error(where, fmt::format("finite HALF weights in level {}", l), "NaN or Inf");
        if (weight_code_bits(encoding) == 8)
            for (std::size_t i = 0; i < lv.weights.size(); ++i)
                if (lv.weights[i] > 255) throw Error(where, "8-bit weight codes (0..255)", std::to_string(lv.weights[i]));
        if (is_block_encoding(encoding)) {
            if (lv.blocks.size() != level_block_bytes(lv, encoding, components))
                throw Error(
                    where,
                    fmt::format("{} bytes of {} blocks in level {}", level_block_bytes(lv, encoding, components), to_string(encoding), l),
                    fmt::format("{} bytes", lv.blocks.size()));
            CompressedLevel decoded;
            decoded.width = lv.width, decoded.height = lv.height, decoded.blocks = lv.blocks;
            decode_level_blocks(decoded, encoding, components);
            if (decoded.weights != lv.weights)
                throw Error(where, fmt::format("weight codes equal to the decode of the {} blocks in level {}", to_string(encoding), l),
                            "other codes");
        } else if (!lv.blocks.empty()) {
            throw Error(where, fmt::format("no blocks in level {} ({} weights)", l, to_string(encoding)),
                        fmt::format("{} bytes", lv.blocks.size()));
        }
    }
}

int full_mip_chain(int width, int height) {
    int levels = 1;
    while (width > 1 || height > 1) width = (width + 1) / 2, height = (height + 1) / 2, ++levels;
    return levels;
}

}  // namespace slf
