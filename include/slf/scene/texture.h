// Material textures: decoded images, their samplers (wrap modes, KHR_texture_transform) and their
// evaluation at a material uv (TEXCOORD_0), apart from the materials that use them (pbrt-v4's
// textures.h: a texture evaluation context separate from the material; Filament gltfio's
// ResourceLoader: images decoded apart from the scene structure).
//
// Conventions (docs/conventions.md, "Material textures"): glTF's -- uv (0, 0) is the top-left
// corner of the image's first row, u to the right, v down the rows; texel (x, y) has its centre at
// ((x + 0.5) / W, (y + 0.5) / H). Sampling is bilinear over the four nearest texel centres, each
// texel decoded to linear first (the sRGB transfer function inverted for colour textures, as a GL
// SRGB8_ALPHA8 texture filters), with the wrap mode applied per texel index: repeat, clamp to
// edge, mirrored repeat (glTF 2.0 3.8.4 samplers; GL's REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT).
//
// Khronos Group 2021, "glTF 2.0 Specification" 3.8 (textures, images, samplers); Khronos 2017,
// "KHR_texture_transform" (uv' = T R S uv); IEC 61966-2-1 (sRGB).
#pragma once

#include "slf/core/math.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace slf {

// The largest texture side accepted (texels): larger images are refused as too large.
inline constexpr int kMaxTextureSide = 8192;

// Srgb: colour (the transfer function inverted); Linear: 8-bit data c / 255 (metallic-roughness);
// Normal: a tangent-space normal map, c -> max(-1, (c - 128) / 127) (the SNORM8 decode with 128 as
// zero, so that a flat map (128, 128, 255) is exactly (0, 0, 1); it differs from glTF's
// 2 c / 255 - 1 by at most 0.004, docs/conventions.md "Normal maps").
enum class ColourSpace { Srgb, Linear, Normal };
enum class WrapMode { Repeat, ClampToEdge, MirroredRepeat };
const char* wrap_mode_name(WrapMode w);  // "repeat", "clamp", "mirror"

// A decoded 8-bit image (1 to 4 channels stored as RGBA: grey spreads to RGB, alpha ignored).
class TextureImage {
public:
    TextureImage() = default;
    // `rgba`: width * height * 4 bytes, row 0 first.
    TextureImage(int width, int height, std::vector<std::uint8_t> rgba, ColourSpace space);

    int width() const { return m_width; }
    int height() const { return m_height; }
    ColourSpace colour_space() const { return m_space; }
    const std::vector<std::uint8_t>& rgba() const { return m_rgba; }
    // Linear RGB of texel (x, y), indices already wrapped.
    Vec3f texel(int x, int y) const {
        const std::uint8_t* p =
            &m_rgba[(static_cast<std::size_t>(y) * static_cast<std::size_t>(m_width) + static_cast<std::size_t>(x)) * 4];
        return Vec3f(m_lut[p[0]], m_lut[p[1]], m_lut[p[2]]);
    }
    // Mean linear RGB over all texels.
    Vec3f mean() const { return m_mean; }
    // FNV-1a of the size, colour space and pixels (scene digests).
    std::uint64_t digest() const { return m_digest; }

private:
    int m_width = 0, m_height = 0;
    ColourSpace m_space = ColourSpace::Srgb;
    std::vector<std::uint8_t> m_rgba;
    std::array<float, 256> m_lut{};
    Vec3f m_mean = Vec3f::Zero();
    std::uint64_t m_digest = 0;
};

// Decodes a PNG, JPEG, BMP, TGA, GIF (first frame) or PSD image from memory (stb_image); 16-bit
// channels are rounded to 8 bits. Throws slf::Error(where, ...) naming what it found: not an
// image, an empty image, a side above kMaxTextureSide.
TextureImage decode_texture_image(const std::uint8_t* bytes, std::size_t size, ColourSpace space, const std::string& where);
// Reads and decodes a file; throws slf::Error(where + the file, ...) for a missing or unreadable
// file as well.
TextureImage load_texture_image(const std::filesystem::path& path, ColourSpace space, const std::string& where);

// KHR_texture_transform: uv' = T(offset) R(rotation) S(scale) uv, with R = [[cos, sin], [-sin, cos]]
// (a positive rotation turns the image counter-clockwise as displayed, v down).
struct UvTransform {
    Vec2f offset = Vec2f::Zero();
    float rotation = 0;  // radians
    Vec2f scale = Vec2f::Ones();

    bool is_identity() const { return offset.isZero() && rotation == 0 && scale == Vec2f::Ones(); }
    Vec2f apply(const Vec2f& uv) const;
};

// A texture bound to a material slot: the image, its sampler and the factor it multiplies.
struct MaterialTexture {
    std::filesystem::path file;  // as the scene names it (resolved), for messages and writing
    std::shared_ptr<const TextureImage> image;
    WrapMode wrap_s = WrapMode::Repeat, wrap_t = WrapMode::Repeat;
    UvTransform transform;
    Vec3f factor = Vec3f::Ones();  // the material's factor (e.g. its diffuse colour)

    // Linear RGB at material uv: factor x the bilinearly filtered image at transform(uv).
    Vec3f evaluate(const Vec2f& uv) const;
    // The same filter for data textures (metallic-roughness, normal maps) in lerp form
    // (sample_bilinear_exact): a constant region gives its texel value exactly, so a constant
    // texture is exactly its factor.
    Vec3f evaluate_exact(const Vec2f& uv) const;
    // factor x the image's mean: what a renderer that does not sample textures uses.
    Vec3f mean() const { return factor.cwiseProduct(image->mean()); }
    std::uint64_t digest() const;
};

// Bilinear lookup of `image` at uv (already transformed) with the given wrap modes.
Vec3f sample_bilinear(const TextureImage& image, const Vec2f& uv, WrapMode wrap_s, WrapMode wrap_t);
// The same bilinear filter written as nested lerps a + t (b - a): equal neighbours give their
// value bit for bit (the weighted-sum form above may differ in the last bit).
Vec3f sample_bilinear_exact(const TextureImage& image, const Vec2f& uv, WrapMode wrap_s, WrapMode wrap_t);
// A texel index wrapped into [0, n).
int wrap_index(int i, int n, WrapMode mode);

}  // namespace slf
