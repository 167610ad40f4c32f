#include "slf/slf/image_output.h"

#include "slf/core/atomic_file.h"
#include "slf/core/error.h"

#include <stb_image_write.h>

namespace slf {

void write_image(const std::filesystem::path& path, const RgbaImage& image, ExrPixelType exr_type) {
    const ImageFormat f = image_format_of(path, path.string());
    if (f == ImageFormat::Exr) return write_rgba_exr(path, image, exr_type);
    if (f != ImageFormat::Hdr) throw Error(path.string(), "an HDR image file (.exr, .hdr)", "an 8-bit extension for linear radiance");
    SLF_CHECK(image.width > 0 && image.height > 0);
    std::vector<float> rgb(static_cast<std::size_t>(image.width) * image.height * 3);
    for (std::size_t p = 0; p < rgb.size() / 3; ++p)
        for (int ch = 0; ch < 3; ++ch) rgb[p * 3 + ch] = image.rgba[p * 4 + ch];
    AtomicFile file(path);
    if (!stbi_write_hdr(file.temp_path().c_str(), image.width, image.height, 3, rgb.data()))
        throw Error(path.string(), "a writable Radiance HDR file", "stbi_write_hdr failed");
    file.commit();
}

}  // namespace slf
