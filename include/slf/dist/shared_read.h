// Reading a raw SLF once for all the processes of an mpirun job (src/dist/shared_read.cpp).
#pragma once

#include "slf/slf/exr_io.h"

namespace slf {

// read_slf_exr for the processes of an mpirun job (dist::world()): each rank decodes only its
// share of the atlas rows (dist::split over whole blocks of kSharedReadRows rows) and the shares
// are exchanged (dist::allgather_in_place), so every rank ends with the whole SLF -- the same
// bits as read_slf_exr -- after about 1/N of the decoding. One process: read_slf_exr.
// options.first_row / last_row must be the defaults.
inline constexpr int kSharedReadRows = 32;  // PIZ's chunk, two of ZIP's: a share decodes whole chunks
SurfaceLightField read_slf_exr_shared(const std::filesystem::path& path, const SlfReadOptions& options = {});

}  // namespace slf
