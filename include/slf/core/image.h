// 8-bit RGB images for pictures the tools write (contact sheets, heat maps, plots), PNG output
// and a small vector font (stb_easy_font) for labels.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace slf {

struct Rgb8 {
    std::uint8_t r = 0, g = 0, b = 0;
};

class Image8 {
public:
    Image8() = default;
    Image8(int width, int height, Rgb8 fill = {});

    int width() const { return m_width; }
    int height() const { return m_height; }
    Rgb8& at(int x, int y) { return m_pixels[static_cast<size_t>(y) * m_width + x]; }
    const Rgb8& at(int x, int y) const { return m_pixels[static_cast<size_t>(y) * m_width + x]; }
    const std::vector<Rgb8>& pixels() const { return m_pixels; }

    void fill_rect(int x0, int y0, int w, int h, Rgb8 colour);  // clipped to the image
    // Draws `text` with its top-left corner at (x, y); `scale` multiplies the 7-pixel-high font.
    void draw_text(int x, int y, const std::string& text, Rgb8 colour, int scale = 1);
    static int text_width(const std::string& text, int scale = 1);
    static int text_height(int scale = 1) { return 10 * scale; }

private:
    int m_width = 0, m_height = 0;
    std::vector<Rgb8> m_pixels;
};

// An image size spelled WIDTHxHEIGHT (e.g. 1920x1080), each side in [1, kMaxImageSide]: the
// --size of the renderers and viewers. Throws slf::Error(where, ...) on anything else.
inline constexpr int kMaxImageSide = 16384;
struct ImageSize {
    int width = 0, height = 0;
};
ImageSize parse_image_size(const std::string& spec, const std::string& where);

// Writes a PNG atomically; throws slf::Error on failure.
void write_png(const std::filesystem::path& path, const Image8& image);

// Image outputs follow their extension (case-insensitive), everywhere: .png, .jpg / .jpeg
// (8-bit, tone-mapped pictures) and .exr, .hdr (linear HDR: slf/slf/image_output.h). Anything
// else is an error, raised before any work starts (check_*_image_output).
enum class ImageFormat { Png, Jpeg, Exr, Hdr };
// The format a path's extension names; throws slf::Error(where, ...) for any other extension.
ImageFormat image_format_of(const std::filesystem::path& path, const std::string& where);
bool is_hdr_format(ImageFormat f);
// Throws slf::Error(option, ...) unless `path` names an 8-bit format (.png, .jpg, .jpeg).
void check_ldr_image_output(const std::filesystem::path& path, const std::string& option);
// Throws slf::Error(option, ...) unless `path` names an HDR format (.exr, .hdr).
void check_hdr_image_output(const std::filesystem::path& path, const std::string& option);
// Writes a PNG or a JPEG (quality kJpegQuality) by the extension, atomically. Throws slf::Error
// for other extensions.
inline constexpr int kJpegQuality = 95;
void write_image(const std::filesystem::path& path, const Image8& image);
// The PNG file's bytes (for containers such as glTF).
std::vector<std::uint8_t> encode_png(const Image8& image);

// Linear value -> sRGB-encoded 8-bit (IEC 61966-2-1 transfer function), clamped to [0, 1].
std::uint8_t encode_srgb8(float linear);

}  // namespace slf
