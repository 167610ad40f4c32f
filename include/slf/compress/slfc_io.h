// The compressed SLF file (.slfc): one OpenEXR multi-part file (normative spec:
// docs/file-formats.md, "Compressed SLF (.slfc)").
//
//   part 0 "bases"      RGB FLOAT, N x (N * C * (K + 1)): layer c * (K + 1) + k is rows
//                       [l * N, (l + 1) * N) -- the texture array the renderer uploads; carries
//                       the metadata attributes (slfc:format, slfc:version, ...)
//   part "ranges"       (unorm encodings only) FLOAT "lo", "hi", K x C
//   parts "level_LL"    per mip level: UINT "cluster", UINT "valid", and K weight channels
//                       "w00", "w01", ... (HALF for the half encoding, UINT codes otherwise)
#pragma once

#include "slf/compress/compressed_slf.h"
#include "slf/slf/exr_io.h"

#include <filesystem>

namespace slf {

inline constexpr int kSlfcFormatVersion = 1;
inline constexpr int kMaxClusters = 1 << 16;

struct SlfcWriteOptions {
    ExrCompression compression = ExrCompression::Zip;
};

// Writes atomically; throws slf::Error on failure.
void write_slfc(const std::filesystem::path& path, const CompressedSlf& slfc, const SlfcWriteOptions& options = {});

// Reads and validates (sizes before allocating, then indices, codes and values); throws
// slf::Error naming the file and what was expected and found.
CompressedSlf read_slfc(const std::filesystem::path& path);

}  // namespace slf
