// OpenEXR I/O of BTFs (normative spec: docs/file-formats.md, "BTF files").
//
// One multi-part file: part 0 "btf" (a 1 x 1 FLOAT channel "unused") carries the manifest
// attributes (format, version, tile size, both direction sets with their directions, name);
// parts 1..V "view_NNN" hold one view direction each: an RGB image W x (L * H) whose rows
// [l * H, (l + 1) * H) are the tile lit from light l -- a strip any EXR viewer shows.
#pragma once

#include "slf/material/btf.h"
#include "slf/slf/exr_io.h"

#include <filesystem>

namespace slf {

inline constexpr int kBtfFormatVersion = 1;
// Refused before allocating anything: larger files are not BTFs this toolkit can hold.
inline constexpr std::uint64_t kMaxBtfValues = std::uint64_t(1) << 32;

struct BtfWriteOptions {
    ExrPixelType pixel_type = ExrPixelType::Half;
    ExrCompression compression = ExrCompression::Zip;
};

struct BtfFileInfo {
    int version = 0;
    int width = 0, height = 0;
    DirectionSet lights, views;
    std::string name;
    ExrPixelType pixel_type = ExrPixelType::Half;
    std::string compression;
    std::uint64_t file_bytes = 0;
};

// Writes atomically; throws slf::Error when HALF cannot represent a value.
void write_btf_exr(const std::filesystem::path& path, const Btf& btf, const BtfWriteOptions& options = {});
// Headers only, validated.
BtfFileInfo read_btf_info(const std::filesystem::path& path);
// Throws slf::Error naming the file, what was expected and what was found.
Btf read_btf_exr(const std::filesystem::path& path);

}  // namespace slf
