#include "slf/core/image.h"

#include "slf/core/atomic_file.h"
#include "slf/core/error.h"

#include <stb_easy_font.h>
#include <stb_image_write.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

namespace slf {

ImageSize parse_image_size(const std::string& spec, const std::string& where) {
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(spec.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 1 || h < 1 || w > kMaxImageSide ||
        h > kMaxImageSide)
        throw Error(where, fmt::format("WIDTHxHEIGHT, e.g. 1920x1080, each side in [1, {}]", kMaxImageSide), "'" + spec + "'");
    return {w, h};
}

Image8::Image8(int width, int height, Rgb8 fill) : m_width(width), m_height(height), m_pixels(static_cast<size_t>(width) * height, fill) {
    SLF_CHECK(width >= 0 && height >= 0);
}

void Image8::fill_rect(int x0, int y0, int w, int h, Rgb8 colour) {
    int xa = std::max(x0, 0), ya = std::max(y0, 0);
    int xb = std::min(x0 + w, m_width), yb = std::min(y0 + h, m_height);
    for (int y = ya; y < yb; ++y)
        for (int x = xa; x < xb; ++x) at(x, y) = colour;
}

void Image8::draw_text(int x, int y, const std::string& text, Rgb8 colour, int scale) {
    // stb_easy_font emits axis-aligned quads, 4 vertices of 16 bytes each (x, y, z, colour).
    std::vector<char> buffer(text.size() * 300 + 1000);
    std::string copy = text;
    int quads = stb_easy_font_print(0, 0, copy.data(), nullptr, buffer.data(), static_cast<int>(buffer.size()));
    for (int q = 0; q < quads; ++q) {
        const float* v = reinterpret_cast<const float*>(buffer.data() + q * 64);
        float qx0 = v[0], qy0 = v[1], qx1 = v[8], qy1 = v[9];
        int px0 = x + static_cast<int>(std::lround(std::min(qx0, qx1) * scale));
        int py0 = y + static_cast<int>(std::lround(std::min(qy0, qy1) * scale));
        int pw = static_cast<int>(std::lround(std::abs(qx1 - qx0) * scale));
        int ph = static_cast<int>(std::lround(std::abs(qy1 - qy0) * scale));
        fill_rect(px0, py0, std::max(pw, 1), std::max(ph, 1), colour);
    }
}

int Image8::text_width(const std::string& text, int scale) {
    std::string copy = text;
    return stb_easy_font_width(copy.data()) * scale;
}

void write_png(const std::filesystem::path& path, const Image8& image) {
    SLF_CHECK(image.width() > 0 && image.height() > 0);
    AtomicFile file(path);
    int ok = stbi_write_png(file.temp_path().c_str(), image.width(), image.height(), 3, image.pixels().data(), image.width() * 3);
    if (!ok) throw Error(path.string(), "a writable PNG file", "stbi_write_png failed");
    file.commit();
}

ImageFormat image_format_of(const std::filesystem::path& path, const std::string& where) {
    std::string e = path.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (e == ".png") return ImageFormat::Png;
    if (e == ".jpg" || e == ".jpeg") return ImageFormat::Jpeg;
    if (e == ".exr") return ImageFormat::Exr;
    if (e == ".hdr") return ImageFormat::Hdr;
    throw Error(where, "an image file named .png, .jpg, .jpeg, .exr or .hdr",
                "'" + path.string() + "'" + (e.empty() ? " (no extension)" : " (extension " + e + ")"));
}

bool is_hdr_format(ImageFormat f) { return f == ImageFormat::Exr || f == ImageFormat::Hdr; }

void check_ldr_image_output(const std::filesystem::path& path, const std::string& option) {
    if (is_hdr_format(image_format_of(path, option)))
        throw Error(option, "an 8-bit image (.png, .jpg, .jpeg) for the tone-mapped picture",
                    "'" + path.string() + "' (an HDR format: use the HDR output option)");
}

void check_hdr_image_output(const std::filesystem::path& path, const std::string& option) {
    if (!is_hdr_format(image_format_of(path, option)))
        throw Error(option, "an HDR image (.exr, .hdr) for linear radiance", "'" + path.string() + "' (an 8-bit format would clip it)");
}

void write_image(const std::filesystem::path& path, const Image8& image) {
    const ImageFormat f = image_format_of(path, path.string());
    if (f == ImageFormat::Png) return write_png(path, image);
    if (f != ImageFormat::Jpeg)
        throw Error(path.string(), "an 8-bit image file (.png, .jpg, .jpeg)", "an HDR extension for an 8-bit picture");
    SLF_CHECK(image.width() > 0 && image.height() > 0);
    AtomicFile file(path);
    int ok = stbi_write_jpg(file.temp_path().c_str(), image.width(), image.height(), 3, image.pixels().data(), kJpegQuality);
    if (!ok) throw Error(path.string(), "a writable JPEG file", "stbi_write_jpg failed");
    file.commit();
}

std::vector<std::uint8_t> encode_png(const Image8& image) {
    SLF_CHECK(image.width() > 0 && image.height() > 0);
    std::vector<std::uint8_t> bytes;
    auto append = [](void* context, void* data, int size) {
        auto* out = static_cast<std::vector<std::uint8_t>*>(context);
        const auto* p = static_cast<const std::uint8_t*>(data);
        out->insert(out->end(), p, p + size);
    };
    int ok = stbi_write_png_to_func(append, &bytes, image.width(), image.height(), 3, image.pixels().data(), image.width() * 3);
    if (!ok) throw Error("PNG encoder", "an encoded image", "stbi_write_png_to_func failed");
    return bytes;
}

std::uint8_t encode_srgb8(float linear) {
    float x = std::clamp(std::isfinite(linear) ? linear : 0.0f, 0.0f, 1.0f);
    float s = x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
    return static_cast<std::uint8_t>(std::lround(s * 255.0f));
}

}  // namespace slf
