// read_slf_exr_shared (shared_read.h): the raw SLF read by the processes of an mpirun job, each
// decoding a share of the rows and exchanging them.
#include "slf/dist/shared_read.h"

#include "slf/core/error.h"
#include "slf/dist/dist.h"

#include <algorithm>
#include <tuple>
#include <vector>

namespace slf {

namespace fs = std::filesystem;

SurfaceLightField read_slf_exr_shared(const fs::path& path, const SlfReadOptions& options) {
    SLF_CHECK(options.first_row == 0 && options.last_row == std::numeric_limits<int>::max(),
              "read_slf_exr_shared reads every row ({} to {} asked)", options.first_row, options.last_row);
    const dist::Context& w = dist::world();
    if (!w.distributed()) return read_slf_exr(path, options);
    // Every rank's rows: a split of whole kSharedReadRows-row blocks. A rank that fails to read
    // throws here, before the exchange (its error ends the job: dist::error_exit).
    const SlfFileInfo info = read_slf_exr_info(path);
    const std::size_t blocks = (static_cast<std::size_t>(info.height) + kSharedReadRows - 1) / kSharedReadRows;
    auto rows_of = [&](int r) {
        const dist::Range b = dist::split(blocks, r, w.size);
        return std::pair{static_cast<int>(std::min<std::size_t>(info.height, b.begin * kSharedReadRows)),
                         static_cast<int>(std::min<std::size_t>(info.height, b.end * kSharedReadRows))};
    };
    SlfReadOptions mine = options;
    std::tie(mine.first_row, mine.last_row) = rows_of(w.rank);
    mine.allow_non_finite = true;  // checked below on the whole SLF, as one process would
    SurfaceLightField slf = read_slf_exr(path, mine);
    SLF_CHECK(slf.width() == info.width && slf.height() == info.height, "{}: {} x {} read, {} x {} in the headers", path.string(),
              slf.width(), slf.height(), info.width, info.height);
    const std::size_t row_bytes = static_cast<std::size_t>(info.width) * slf.texel_stride() * sizeof(float);
    std::vector<std::size_t> offsets(static_cast<std::size_t>(w.size) + 1, 0);
    for (int r = 0; r < w.size; ++r) {
        const auto [y0, y1] = rows_of(r);
        offsets[static_cast<std::size_t>(r)] = static_cast<std::size_t>(y0) * row_bytes;
        offsets[static_cast<std::size_t>(r) + 1] = static_cast<std::size_t>(y1) * row_bytes;
    }
    dist::allgather_in_place(slf.data(), offsets);
    if (!options.allow_non_finite) check_finite(slf, path.string());
    return slf;
}

}  // namespace slf
