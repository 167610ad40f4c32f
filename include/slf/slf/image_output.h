// HDR image outputs by extension (slf/core/image.h, "Image outputs follow their extension"):
// .exr (OpenEXR RGBA, HALF unless asked otherwise) and .hdr (Radiance RGBE, RGB; alpha dropped).
#pragma once

#include "slf/core/image.h"
#include "slf/slf/exr_io.h"

namespace slf {

// Writes `image` by the extension of `path`, atomically; .png/.jpg and others are an slf::Error
// (check_hdr_image_output up front).
void write_image(const std::filesystem::path& path, const RgbaImage& image, ExrPixelType exr_type = ExrPixelType::Half);

}  // namespace slf
