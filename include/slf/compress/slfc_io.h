// The compressed SLF file (.slfc): one OpenEXR multi-part file (normative spec:
// docs/file-formats.md, "Compressed SLF (.slfc)").
//
//   part 0 "bases"      RGB FLOAT (HALF bases: HALF, version 3), N x (N * C * (K + 1)): layer c * (K + 1) + k is rows
//                       [l * N, (l + 1) * N) -- the texture array the renderer uploads; carries
//                       the metadata attributes (slfc:format, slfc:version, ...)
//   part "ranges"       (unorm encodings only) FLOAT "lo", "hi", K x C
//   parts "level_LL"    per mip level: UINT "cluster", UINT "valid", and K weight channels
//                       "w00", "w01", ... (HALF for the half encoding, UINT codes otherwise;
//                       none for the block encodings)
//   parts "blocks_LL"   (block encodings bc4, bc5 only, version 2) per mip level: UINT "b0".."b(2B-1)",
//                       one pixel per 4 x 4 RGTC block, ceil(W / 4) x (ceil(H / 4) * layers)
#pragma once

#include "slf/compress/compressed_slf.h"
#include "slf/slf/exr_io.h"

#include <filesystem>

namespace slf {

// Version 3: slfc:clusterBlock 4 (one cluster per 4 x 4 block, CompressedSlf::cluster_block) or
// HALF bases. The newest version read and written (written: the lowest one a file needs; 2 for
// block weights, 3 for cluster blocks or HALF bases).
inline constexpr int kSlfcFormatVersion = 3;
inline constexpr int kMaxClusters = 1 << 16;

struct SlfcWriteOptions {
    ExrCompression compression = ExrCompression::Zip;
    // > 0: the whole file one zstd frame at this level (1 to 22) around the OpenEXR file, whose
    // parts of integer codes are then stored raw (docs/file-formats.md, "Entropy-coded files");
    // 0: plain OpenEXR.
    int zstd_level = 0;
};

// Writes atomically; throws slf::Error on failure.
void write_slfc(const std::filesystem::path& path, const CompressedSlf& slfc, const SlfcWriteOptions& options = {});

// Reads and validates (sizes before allocating, then indices, codes and values); throws
// slf::Error naming the file and what was expected and found.
// Plain OpenEXR files and zstd frames around them alike.
CompressedSlf read_slfc(const std::filesystem::path& path);
// True when the file is a zstd frame (its first 4 bytes the frame magic).
bool slfc_is_zstd(const std::filesystem::path& path);

}  // namespace slf
