#include "slf/core/zstd_frame.h"

#include "slf/core/error.h"

#include <zstd.h>

#include <thread>

namespace slf {

bool is_zstd_frame(std::string_view b) {
    return b.size() >= 4 && static_cast<unsigned char>(b[0]) == 0x28 && static_cast<unsigned char>(b[1]) == 0xb5 &&
           static_cast<unsigned char>(b[2]) == 0x2f && static_cast<unsigned char>(b[3]) == 0xfd;
}

std::string zstd_compress(std::string_view bytes, int level) {
    SLF_CHECK(level >= 1 && level <= ZSTD_maxCLevel(), "zstd level {}", level);
    ZSTD_CCtx* cctx = ZSTD_createCCtx();
    SLF_CHECK(cctx != nullptr, "ZSTD_createCCtx");
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, level);
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_checksumFlag, 1);
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_contentSizeFlag, 1);
    // Multithreaded when the library was built so (Debian's is); the output does not depend
    // on the worker count (zstd's jobs are fixed by the level, not by the threads).
    ZSTD_CCtx_setParameter(cctx, ZSTD_c_nbWorkers, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
    std::string out(ZSTD_compressBound(bytes.size()), '\0');
    const std::size_t n = ZSTD_compress2(cctx, out.data(), out.size(), bytes.data(), bytes.size());
    ZSTD_freeCCtx(cctx);
    SLF_CHECK(!ZSTD_isError(n), "ZSTD_compress2: {}", ZSTD_getErrorName(n));
    out.resize(n);
    return out;
}

std::string zstd_decompress(std::string_view frame, const std::string& where, std::uint64_t max_bytes) {
    const unsigned long long size = ZSTD_getFrameContentSize(frame.data(), frame.size());
    if (size == ZSTD_CONTENTSIZE_ERROR) throw Error(where, "a zstd frame", "a corrupt frame header");
    if (size == ZSTD_CONTENTSIZE_UNKNOWN) throw Error(where, "a zstd frame that declares its content size", "none declared");
    if (size > max_bytes)
        throw Error(where, fmt::format("a zstd frame of at most {} bytes of content", max_bytes), fmt::format("{} bytes declared", size));
    const std::size_t frame_bytes = ZSTD_findFrameCompressedSize(frame.data(), frame.size());
    if (ZSTD_isError(frame_bytes))
        throw Error(where, fmt::format("a whole zstd frame ({} bytes in the file)", frame.size()),
                    fmt::format("{} (truncated or corrupt)", ZSTD_getErrorName(frame_bytes)));
    if (frame_bytes != frame.size())
        throw Error(where, "one zstd frame filling the file", fmt::format("{} bytes after the frame", frame.size() - frame_bytes));
    std::string out(static_cast<std::size_t>(size), '\0');
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), frame.data(), frame.size());
    if (ZSTD_isError(n)) throw Error(where, "a zstd frame that decodes", fmt::format("{} (the file is corrupt)", ZSTD_getErrorName(n)));
    if (n != size) throw Error(where, fmt::format("{} bytes of content", size), fmt::format("{} bytes", n));
    return out;
}

}  // namespace slf
