// zstd frames (RFC 8878, "Zstandard Compression and the application/zstd Media Type") around
// whole files on disk: a file that starts with the frame magic 28 b5 2f fd holds its content
// compressed (docs/file-formats.md, "Entropy-coded files"). Readers accept both forms.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace slf {

inline constexpr int kDefaultZstdLevel = 12;

// True when `bytes` starts with the zstd frame magic number.
bool is_zstd_frame(std::string_view bytes);
// One frame with its content size, at `level` (1 to 22), over all cores.
std::string zstd_compress(std::string_view bytes, int level = kDefaultZstdLevel);
// The content of one whole frame; throws slf::Error(where, ...) when the frame is corrupt or
// truncated, declares no content size, or more than `max_bytes`, naming what was found.
std::string zstd_decompress(std::string_view frame, const std::string& where, std::uint64_t max_bytes);

}  // namespace slf
