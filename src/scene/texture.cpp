// Material textures (slf/scene/texture.h). Khronos Group 2021, "glTF 2.0 Specification" 3.8;
// Khronos 2017, "KHR_texture_transform"; IEC 61966-2-1 (sRGB).
#include "slf/scene/texture.h"

#include "slf/core/colour.h"
#include "slf/core/error.h"
#include "slf/core/hash.h"

#include <fmt/format.h>

#include <climits>
#include <cmath>
#include <fstream>

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wcast-qual"
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace slf {

const char* wrap_mode_name(WrapMode w) {
    switch (w) {
    case WrapMode::Repeat: return "repeat";
    case WrapMode::ClampToEdge: return "clamp";
    case WrapMode::MirroredRepeat: break;
    }
    return "mirror";
}

TextureImage::TextureImage(int width, int height, std::vector<std::uint8_t> rgba, ColourSpace space)
    : m_width(width), m_height(height), m_space(space), m_rgba(std::move(rgba)) {
    SLF_CHECK(width > 0 && height > 0 && m_rgba.size() == static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
    if (space == ColourSpace::Srgb) m_lut = srgb8_to_linear_table();
    else if (space == ColourSpace::Normal)
        for (int i = 0; i < 256; ++i) m_lut[static_cast<std::size_t>(i)] = std::max(-1.0f, static_cast<float>(i - 128) / 127.0f);
    else
        for (int i = 0; i < 256; ++i) m_lut[static_cast<std::size_t>(i)] = static_cast<float>(i) / 255.0f;
    double sum[3] = {0, 0, 0};
    const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    for (std::size_t t = 0; t < n; ++t)
        for (std::size_t c = 0; c < 3; ++c) sum[c] += m_lut[m_rgba[4 * t + c]];
    m_mean = Vec3f(float(sum[0] / double(n)), float(sum[1] / double(n)), float(sum[2] / double(n)));
    std::uint64_t h = kFnv1aOffset;
    const int header[3] = {width, height, space == ColourSpace::Srgb ? 1 : space == ColourSpace::Linear ? 0 : 2};
    h = fnv1a(h, header, sizeof header);
    m_digest = fnv1a(h, m_rgba.data(), m_rgba.size());
}

TextureImage decode_texture_image(const std::uint8_t* bytes, std::size_t size, ColourSpace space, const std::string& where) {
    if (size == 0) throw Error(where, "an image (PNG, JPEG, ...)", "an empty file");
    if (size > static_cast<std::size_t>(INT_MAX)) throw Error(where, "an image below 2 GiB", fmt::format("{} bytes", size));
    int w = 0, h = 0, comp = 0;
    const int n = static_cast<int>(size);
    if (!stbi_info_from_memory(bytes, n, &w, &h, &comp))
        throw Error(where, "an image (PNG, JPEG, BMP, TGA, GIF or PSD)", fmt::format("not one: {}", stbi_failure_reason()));
    if (w > kMaxTextureSide || h > kMaxTextureSide)
        throw Error(where, fmt::format("a texture of at most {} x {} texels", kMaxTextureSide, kMaxTextureSide),
                    fmt::format("{} x {} (too large)", w, h));
    if (w < 1 || h < 1) throw Error(where, "an image with texels", fmt::format("{} x {}", w, h));
    unsigned char* data = stbi_load_from_memory(bytes, n, &w, &h, &comp, 4);  // 16-bit files rounded to 8 bits
    if (!data) throw Error(where, "a decodable image", fmt::format("a decoding failure: {}", stbi_failure_reason()));
    std::vector<std::uint8_t> rgba(data, data + static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
    stbi_image_free(data);  // grey (+ alpha) images: stb spread grey to RGB
    return TextureImage(w, h, std::move(rgba), space);
}

TextureImage load_texture_image(const std::filesystem::path& path, ColourSpace space, const std::string& where) {
    const std::string at = fmt::format("{}: texture '{}'", where, path.string());
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw Error(at, "an existing image file", "no such file");
    if (!std::filesystem::is_regular_file(path, ec)) throw Error(at, "an image file", "not a regular file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(at, "a readable image file", "it cannot be opened");
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw Error(at, "a readable image file", "a read error");
    return decode_texture_image(bytes.data(), bytes.size(), space, at);
}

Vec2f UvTransform::apply(const Vec2f& uv) const {
    if (is_identity()) return uv;
    const Vec2f s = uv.cwiseProduct(scale);
    const float c = std::cos(rotation), n = std::sin(rotation);
    return Vec2f(c * s.x() + n * s.y(), -n * s.x() + c * s.y()) + offset;
}

int wrap_index(int i, int n, WrapMode mode) {
    switch (mode) {
    case WrapMode::ClampToEdge: return std::clamp(i, 0, n - 1);
    case WrapMode::Repeat: {
        const int r = i % n;
        return r < 0 ? r + n : r;
    }
    case WrapMode::MirroredRepeat: break;
    }
    const int period = 2 * n;
    int r = i % period;
    if (r < 0) r += period;
    return r < n ? r : period - 1 - r;
}

namespace {

// The four texels around uv (texel centres at (i + 0.5) / W, wrapped) and the weights between them.
struct BilinearTaps {
    Vec3f c00, c10, c01, c11;
    float ax = 0, ay = 0;
};

BilinearTaps bilinear_taps(const TextureImage& image, const Vec2f& uv, WrapMode wrap_s, WrapMode wrap_t) {
    const int w = image.width(), h = image.height();
    // Huge uvs are kept in range of int before the wrap (float repeats lose the fraction there anyway).
    const float x = std::clamp(uv.x() * static_cast<float>(w) - 0.5f, -1e8f, 1e8f);
    const float y = std::clamp(uv.y() * static_cast<float>(h) - 0.5f, -1e8f, 1e8f);
    const float fx = std::floor(x), fy = std::floor(y);
    const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
    const int xa = wrap_index(x0, w, wrap_s), xb = wrap_index(x0 + 1, w, wrap_s);
    const int ya = wrap_index(y0, h, wrap_t), yb = wrap_index(y0 + 1, h, wrap_t);
    return {image.texel(xa, ya), image.texel(xb, ya), image.texel(xa, yb), image.texel(xb, yb), x - fx, y - fy};
}

}  // namespace

Vec3f sample_bilinear(const TextureImage& image, const Vec2f& uv, WrapMode wrap_s, WrapMode wrap_t) {
    if (!uv.allFinite()) return image.texel(0, 0);
    const BilinearTaps t = bilinear_taps(image, uv, wrap_s, wrap_t);
    return (1 - t.ay) * ((1 - t.ax) * t.c00 + t.ax * t.c10) + t.ay * ((1 - t.ax) * t.c01 + t.ax * t.c11);
}

Vec3f sample_bilinear_exact(const TextureImage& image, const Vec2f& uv, WrapMode wrap_s, WrapMode wrap_t) {
    if (!uv.allFinite()) return image.texel(0, 0);
    const BilinearTaps t = bilinear_taps(image, uv, wrap_s, wrap_t);
    const Vec3f top = t.c00 + t.ax * (t.c10 - t.c00), bottom = t.c01 + t.ax * (t.c11 - t.c01);
    return top + t.ay * (bottom - top);
}

Vec3f MaterialTexture::evaluate_exact(const Vec2f& uv) const {
    return factor.cwiseProduct(sample_bilinear_exact(*image, transform.apply(uv), wrap_s, wrap_t));
}

Vec3f MaterialTexture::evaluate(const Vec2f& uv) const {
    return factor.cwiseProduct(sample_bilinear(*image, transform.apply(uv), wrap_s, wrap_t));
}

std::uint64_t MaterialTexture::digest() const {
    std::uint64_t h = image ? image->digest() : 0;
    const int wraps[2] = {static_cast<int>(wrap_s), static_cast<int>(wrap_t)};
    const float t[5] = {transform.offset.x(), transform.offset.y(), transform.rotation, transform.scale.x(), transform.scale.y()};
    h = fnv1a(h, wraps, sizeof wraps);
    h = fnv1a(h, t, sizeof t);
    return fnv1a(h, factor.data(), sizeof(float) * 3);
}

}  // namespace slf
