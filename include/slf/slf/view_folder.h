// Per-view image folders: the interchange with renderers elsewhere (docs/file-formats.md,
// "View folders"). A folder holds one RGB(A) EXR per local view direction and a manifest
//   directions.json: {"directions": [[x, y, z], ...], "files": ["view_000.exr", ...]}
// (unit local directions in the upper hemisphere, one per file, in order; other keys ignored).
// Texels are valid where every view's alpha is > 0 (all valid when the images have no alpha).
#pragma once

#include "slf/slf/exr_io.h"

#include <filesystem>

namespace slf {

// `manifest` empty: DIR/directions.json. File names in the manifest are relative to DIR.
// Directions that coincide with a named set (parabolic:N, ubo81, ...) are stored as that set.
SurfaceLightField import_view_folder(const std::filesystem::path& dir, const std::filesystem::path& manifest = {});

// Writes view_NNN.exr (RGBA, alpha = validity) and directions.json (written last, atomically).
void export_view_folder(const SurfaceLightField& slf, const std::filesystem::path& dir, ExrPixelType pixel_type = ExrPixelType::Half);

}  // namespace slf
