// A compressed surface light field: local-PCA cluster bases over a parabolic N x N view map and,
// per spatial mip level, a cluster index and K weights per texel (normative file layout:
// docs/file-formats.md, "Compressed SLF (.slfc)").
//
// Reconstruction of texel t of level l, direction d, channel ch:
//   L(t, d, ch) = mean_c[d, ch] + sum_k w_k(t) * basis_ck[d, ch],   c = cluster(t)
// with the weights decoded from their stored code (HALF bits, or unorm codes with per-cluster
// ranges). The bases cover all N x N parabolic texels: those outside the disk (the rim fill)
// carry no weight in the fit and are filled by least squares from the weights afterwards, so
// that bilinear filtering near the horizon reads meaningful values.
#pragma once

#include "slf/slf/surface_light_field.h"

#include <cstdint>
#include <string>
#include <vector>

namespace slf {

enum class CompressionMethod { LocalPca, Pca, Vq };
std::string to_string(CompressionMethod m);
CompressionMethod parse_compression_method(const std::string& name, const std::string& where);

// How weights are stored: HALF floats, or unsigned codes q with
// w = lo[c][k] + q * (hi[c][k] - lo[c][k]) / (2^bits - 1) for per-cluster, per-component ranges.
// The block encodings hold 8-bit codes (bits = 8) in GPU blocks the shaders sample directly
// (slf/compress/rgtc.h): BC4, one component per block layer; BC5, two (components 2j, 2j + 1).
enum class WeightEncoding { Half, Unorm16, Unorm8, Bc4, Bc5 };
std::string to_string(WeightEncoding e);
WeightEncoding parse_weight_encoding(const std::string& name, const std::string& where);
int weight_bits(WeightEncoding e);       // bits per weight and texel on the GPU: 16, 16, 8, 4, 4
int weight_code_bits(WeightEncoding e);  // bits of a decoded code: 16, 16, 8, 8, 8
bool is_block_encoding(WeightEncoding e);
int block_channels(WeightEncoding e);                // 1 (BC4), 2 (BC5); 0 otherwise
int block_layers(WeightEncoding e, int components);  // K (BC4), ceil(K / 2) (BC5); 0 otherwise

struct CompressedLevel {
    int width = 0, height = 0;
    std::vector<std::uint32_t> cluster;  // per texel
    std::vector<std::uint8_t> valid;     // 1: covers valid level-0 texels; 0: gutter or empty
    std::vector<std::uint16_t> weights;  // per texel, K codes
    // Block encodings only: block_layers(encoding, K) images of ceil(W / 4) x ceil(H / 4) RGTC
    // blocks (layer-major, then row-major); `weights` holds their decoded codes.
    std::vector<std::uint8_t> blocks;
    std::size_t texel_count() const { return static_cast<std::size_t>(width) * height; }
};

struct CompressedSlf {
    CompressionMethod method = CompressionMethod::LocalPca;
    int map_side = 8;  // parabolic:map_side
    int clusters = 0, components = 0;
    int atlas_width = 0, atlas_height = 0;
    WeightEncoding encoding = WeightEncoding::Half;
    // Side of the texel blocks that share one cluster index (1: per texel; 4: per 4 x 4 block,
    // block_clusters.h). With 4 every level's `cluster` is constant over each 4 x 4 block (blocks
    // start at the level's origin) and the GPU holds one index per block.
    int cluster_block = 1;
    // HALF bases: every basis value is representable as a HALF float, and the GPU holds them
    // as HALF (2 bytes a value; false: float, 4 bytes).
    bool half_bases = false;
    // Layer l = c * (K + 1) + k (k = 0: the mean, k >= 1: component k - 1), each an N x N RGB
    // image: bases[((l * N + j) * N + i) * 3 + ch] for parabolic texel (i, j), direction j * N + i.
    std::vector<float> bases;
    std::vector<float> range_lo, range_hi;  // clusters x components (unorm encodings only)
    std::vector<CompressedLevel> levels;
    // Provenance.
    std::uint64_t seed = 0;
    int iterations = 0;
    double fit_relative_rms = 0;  // of the unquantised level-0 fit, over weighted values
    Provenance provenance;        // of the SLF it compresses (slf/slf/provenance.h)

    DirectionSet directions() const { return DirectionSet::parabolic(map_side); }
    std::size_t direction_count() const { return static_cast<std::size_t>(map_side) * map_side; }
    std::size_t layer_count() const { return static_cast<std::size_t>(clusters) * (components + 1); }
    const float* layer(int c, int k) const {  // k = 0: mean
        return bases.data() + (static_cast<std::size_t>(c) * (components + 1) + k) * direction_count() * 3;
    }
    float* layer(int c, int k) { return bases.data() + (static_cast<std::size_t>(c) * (components + 1) + k) * direction_count() * 3; }

    float weight(const CompressedLevel& level, std::size_t t, int k) const;
    // Writes the D * 3 reconstructed values of texel t of `level` to out.
    void reconstruct(const CompressedLevel& level, std::size_t t, float* out) const;
    // The raw SLF of one level (its mask from the level's valid flags, zeros elsewhere).
    SurfaceLightField decompress(int level = 0) const;

    // Bytes the renderer uploads: bases as float (half_bases: HALF), per texel (cluster_block 4:
    // per 4 x 4 block) of every level an index of 1, 2 or 4 bytes (by cluster count), per texel K weights of weight_bits / 8 bytes (the
    // block encodings: their blocks), ranges as float.
    std::uint64_t payload_bytes() const;
    static int index_bytes(int clusters);

    // Throws slf::Error(where, ...) when sizes disagree or a cluster index or value is invalid.
    void validate(const std::string& where) const;
};

// Block encodings: the level's codes from its blocks (the decode the GL driver does).
void decode_level_blocks(CompressedLevel& level, WeightEncoding e, int components);
// Block encodings: the blocks of `target` (codes as floats in [0, 255], texel-major like the
// codes: the unrounded ones where known), each texel's error weighted by importance[t * K + k],
// then the level's codes from the blocks.
void encode_level_blocks(CompressedLevel& level, WeightEncoding e, int components, const std::vector<float>& target,
                         const std::vector<float>& importance);
std::size_t level_block_bytes(const CompressedLevel& level, WeightEncoding e, int components);

// Encoding and decoding one weight.
std::uint16_t encode_weight(float w, WeightEncoding e, float lo, float hi);
float decode_weight(std::uint16_t code, WeightEncoding e, float lo, float hi);

// Number of levels of the full mip chain of a width x height atlas: down to 1 x 1, each level
// (w + 1) / 2 x (h + 1) / 2 of the one before.
int full_mip_chain(int width, int height);

}  // namespace slf
