// OpenEXR I/O of surface light fields (normative spec: docs/file-formats.md, "Raw SLF").
//
// One multi-part file: part 0 "mask" (UINT channel "valid") carries the manifest attributes;
// parts 1..D "view_NNN" hold RGB radiance of one local direction each (HALF or FLOAT), with the
// direction as a V3f attribute.
#pragma once

#include "slf/core/error.h"
#include "slf/slf/surface_light_field.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <utility>

namespace slf {

enum class ExrPixelType { Half, Float };
enum class ExrCompression { None, Zip, Piz };

struct SlfWriteOptions {
    ExrPixelType pixel_type = ExrPixelType::Half;
    ExrCompression compression = ExrCompression::Zip;
};

struct SlfReadOptions {
    // When false (the default), NaN or Inf radiance is an error that reports the count.
    bool allow_non_finite = false;
    // Only the views of atlas rows [first_row, last_row) are decoded (clamped to the atlas); the
    // other texels' values are zero, and their validity is still read. Default: every row.
    int first_row = 0, last_row = std::numeric_limits<int>::max();
};

// What a raw SLF file holds, read from its headers only (validated, nothing large allocated).
struct SlfFileInfo {
    int version = 0;
    int width = 0, height = 0;
    DirectionSet directions;
    ExrPixelType pixel_type = ExrPixelType::Half;
    std::string compression;
    std::uint64_t file_bytes = 0;
    Provenance provenance;  // kind "unknown" for files written before provenance existed
};

inline constexpr int kSlfFormatVersion = 1;
inline constexpr float kHalfMax = 65504.0f;

// Writes atomically, with slf.provenance() in part 0. Throws slf::Error when HALF cannot represent a value (|v| > 65504).
void write_slf_exr(const std::filesystem::path& path, const SurfaceLightField& slf, const SlfWriteOptions& options = {});
SlfFileInfo read_slf_exr_info(const std::filesystem::path& path);
SurfaceLightField read_slf_exr(const std::filesystem::path& path, const SlfReadOptions& options = {});
// A band of a raw SLF's atlas rows, for a process that holds only its part (slf compress under
// mpirun): rows [first_row, first_row + slf.height()) as an SLF of that height (their validity,
// values and the provenance; default-constructed when the band is empty), the headers'
// information and the validity of every texel of the atlas.
struct SlfBand {
    SlfFileInfo info;
    SurfaceLightField slf;
    int first_row = 0;
    std::vector<std::uint8_t> atlas_mask;  // info.width x info.height, 1 = valid
};
// Rows [first_row, last_row) of the atlas (clamped) and the whole mask; first_row >= last_row:
// only the mask and the headers. Values are not checked for NaN or Inf (the caller checks the
// rows it owns). The memory limit applies to the band's values (and the mask).
SlfBand read_slf_exr_band(const std::filesystem::path& path, int first_row, int last_row);
// The same with the rows chosen from the headers and the whole mask (e.g. compress_band_rows): one
// pass over the file's headers and mask.
SlfBand read_slf_exr_band(const std::filesystem::path& path,
                          const std::function<std::pair<int, int>(const SlfFileInfo&, const std::vector<std::uint8_t>&)>& rows);

// Throws slf::Error(where, ...) if any value is NaN or Inf, with their count and the first one.
void check_finite(const SurfaceLightField& slf, const std::string& where);
// The NaN / Inf among `count` values: how many, and the index and value of the first one.
struct NonFinite {
    std::uint64_t count = 0;
    std::uint64_t first = 0;
    float first_value = 0;
};
NonFinite find_non_finite(const float* values, std::size_t count);
// check_finite's error for `n` (its first index counted from texel 0 of a width-wide atlas of
// `stride` values per texel).
Error non_finite_error(const std::string& where, const NonFinite& n, int width, std::size_t stride);

std::string to_string(ExrPixelType type);
ExrCompression parse_compression(const std::string& name, const std::string& where);

// Plain RGBA images (the per-view files of `slf import` / `slf export`).
struct RgbaImage {
    int width = 0, height = 0;
    bool has_alpha = false;
    std::vector<float> rgba;  // row-major, 4 floats per pixel; alpha = 1 when the file has none
};
RgbaImage read_rgba_exr(const std::filesystem::path& path);
void write_rgba_exr(const std::filesystem::path& path, const RgbaImage& image, ExrPixelType type,
                    ExrCompression compression = ExrCompression::Zip);

// Sizes above which a reader refuses a file before allocating anything.
inline constexpr int kMaxAtlasSide = 1 << 15;
inline constexpr std::size_t kMaxDirections = 1 << 16;

}  // namespace slf
