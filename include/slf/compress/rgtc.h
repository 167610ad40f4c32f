// GPU block compression of one- and two-channel data: BC4 (GL_COMPRESSED_RED_RGTC1) and BC5
// (GL_COMPRESSED_RG_RGTC2), unsigned. The format: EXT_texture_compression_rgtc (OpenGL 3.0 core,
// "RGTC Compressed Texture Image Formats" in the OpenGL 4.5 specification, appendix C.1) and
// Microsoft's "Block Compression" (Direct3D 10, BC4/BC5). A BC4 block is 8 bytes for 4 x 4
// texels: endpoints r0, r1 (bytes 0, 1), then 16 3-bit indices, texel (x, y) at bits 3 (4 y + x)
// of the 48-bit little-endian word in bytes 2..7. Index 0 decodes to r0, 1 to r1; for r0 > r1,
// indices 2..7 to about ((8 - i) r0 + (i - 1) r1) / 7; otherwise 2..5 to about ((6 - i) r0 +
// (i - 1) r1) / 5, 6 to 0 and 7 to 255. A BC5 block is the red BC4 block followed by the green one.
//
// Decoded values are 8-bit codes. The specification leaves the interpolants' rounding to the
// implementation; this decoder computes llvmpipe's, r0 + ((r1 - r0) floor((i - 1) 255 / n)) >> 8
// with n = 7 or 5 (tests/render/test_rgtc_gl.cpp checks it against the driver's own decode
// for every endpoint pair and index), within 2 codes of the exact quotient. A sampler returns
// code / 255.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace slf {

inline constexpr int kRgtcBlockSide = 4;
inline constexpr int kBc4BlockBytes = 8;
inline constexpr int kBc5BlockBytes = 16;

// The 8 codes the indices of a block with endpoints r0, r1 decode to.
std::array<std::uint8_t, 8> bc4_palette(std::uint8_t r0, std::uint8_t r1);

// Encodes 16 target codes (texel 4 y + x, floats in [0, 255]) with per-texel importance
// (>= 0; the squared error of texel i counts importance[i] times) into one BC4 block,
// minimising the weighted squared error of the decoded codes over both modes. Deterministic.
void encode_bc4_block(const float* target, const float* importance, std::uint8_t* block);
// The 16 decoded codes of one BC4 block (texel 4 y + x).
void decode_bc4_block(const std::uint8_t* block, std::uint8_t* codes);

// Images: `width` x `height` codes, row-major, `channels` (1: BC4, 2: BC5) interleaved, into
// ceil(width / 4) x ceil(height / 4) blocks, row-major (texels past the edge carry no weight).
std::vector<std::uint8_t> encode_rgtc_image(const std::vector<float>& target, const std::vector<float>& importance, int width, int height,
                                            int channels);
// The codes of such an image (interleaved channels, row-major): the inverse of the encoder's layout.
std::vector<std::uint8_t> decode_rgtc_image(const std::uint8_t* blocks, int width, int height, int channels);
inline std::size_t rgtc_image_bytes(int width, int height, int channels) {
    return static_cast<std::size_t>((width + 3) / 4) * static_cast<std::size_t>((height + 3) / 4) *
           static_cast<std::size_t>(channels == 1 ? kBc4BlockBytes : kBc5BlockBytes);
}

}  // namespace slf
