// A projected incoming SLF on disk, so that a material swap does not re-project Li: a small
// binary file (not an interchange format; little-endian, this build only):
//   "SLFPROJ1", u32 header bytes, JSON header {basis, width, height, directions, dense_size,
//   source_bytes, source_mtime}, then the mask (W*H bytes) and the dense coefficients (floats).
// Written atomically. A cache whose header does not match the Li file it stands for (size,
// modification time, basis) is ignored and rewritten.
//
// A projected BTF (the once-per-material cost of a swap) is cached the same way
// (docs/file-formats.md, "Projection caches"):
//   "SLFPBTF1", u32 header bytes, JSON header {basis, width, height, incoming, views, dense_size,
//   source_bytes, source_mtime}, then the transfer matrices (floats, ProjectedBtf::transfer).
#pragma once

#include "slf/generate/generator.h"

#include <filesystem>
#include <optional>

namespace slf {

// Where `slf swap` keeps the caches unless told: beside the file they stand for, in .slf-cache/:
// <Li file name>.<basis>.proj and <BTF file name>.<basis>.<Li directions>.proj, each file name
// made portable (portable_file_name: the ':' of sh:6 or hemicube:8 becomes '_').
inline constexpr const char* kCacheFolder = ".slf-cache";
std::filesystem::path default_projection_cache_path(const std::filesystem::path& li, const BasisSpec& basis);
std::filesystem::path default_btf_projection_cache_path(const std::filesystem::path& btf, const BasisSpec& basis,
                                                        const DirectionSet& incoming);

void write_projection_cache(const std::filesystem::path& path, const ProjectedIncoming& li, const std::filesystem::path& source);
// Nothing when the file is missing or stands for another source or basis; throws slf::Error
// when it is corrupt.
std::optional<ProjectedIncoming> read_projection_cache(const std::filesystem::path& path, const std::filesystem::path& source,
                                                       const BasisSpec& basis);

void write_btf_projection_cache(const std::filesystem::path& path, const ProjectedBtf& btf, const std::filesystem::path& source);
// Nothing when the file is missing or stands for another BTF file, basis, incoming or view
// direction set; throws slf::Error when it is corrupt.
std::optional<ProjectedBtf> read_btf_projection_cache(const std::filesystem::path& path, const std::filesystem::path& source,
                                                      const BasisSpec& basis, const DirectionSet& incoming, const DirectionSet& views);

}  // namespace slf
