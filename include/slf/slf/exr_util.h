// Helpers shared by the OpenEXR-based file formats (raw SLF, .slfc, .btf.exr): compression
// names, OpenEXR's thread pool, exception translation and the memory bound readers check before
// allocating.
#pragma once

#include "slf/core/error.h"
#include "slf/slf/exr_io.h"
#include "slf/slf/provenance.h"

#include <ImfCompression.h>
#include <ImfForward.h>

#include <cstdint>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>

namespace slf::exr {

Imf::Compression to_imf(ExrCompression compression);
std::string compression_name(Imf::Compression compression);  // "zip", "piz", ...

// Provenance attributes (slf:kind, slf:scene, ...; docs/file-formats.md, "Provenance") of a part
// header: written only for known fields; read leniently -- absent attributes leave the field
// unknown, a present one of the wrong type or an unknown kind throws slf::Error(where, ...).
void write_provenance(Imf::Header& header, const Provenance& provenance);
Provenance read_provenance(const Imf::Header& header, const std::string& where);

// Sets OpenEXR's global thread pool to one thread per core, once.
void init_threads();

// The largest allocation a reader accepts: memory_limit_bytes() (slf/core/memory_limit.h, the
// `--max-memory` option; by default a fraction of the memory available). The name is historical.
std::uint64_t physical_memory_bytes();

// What a bounded scan of an OpenEXR file's headers found.
struct ExrScan {
    std::uint64_t file_bytes = 0;
    int parts = 0;
    std::uint64_t pixel_bytes = 0;  // uncompressed bytes of every part's pixels, as declared
};
// Walks the magic number, the version and every header attribute of `path` within the file's
// bytes, before OpenEXR allocates anything from them. Throws slf::Error(path, ...) when a name
// is unterminated, an attribute's declared size runs past the end of the file, the chunk offset
// tables cannot fit in the file, or the declared pixels are more than the file's bytes can
// expand to under its compression (max_expansion()).
ExrScan scan_exr_headers(const std::filesystem::path& path);
// The same over a file's whole content in memory (a zstd frame's, slf/core/zstd_frame.h),
// errors naming `where`.
ExrScan scan_exr_header_bytes(std::string_view bytes, const std::string& where);
// An upper bound of how much OpenEXR compression `compression` (Imf::Compression id) expands
// its bytes on decoding: 1 for none, about 1000 for zip, ... (measured, with a margin).
double max_expansion(int compression);

// Throws slf::Error unless `path` names an existing regular file.
void check_input_file(const std::filesystem::path& path);

// Runs an OpenEXR call, turning its exceptions (Iex::BaseExc derives std::exception) into
// slf::Error(path, expected, what()); slf::Error passes through.
template <class F>
auto guard(const std::filesystem::path& path, const char* expected, F&& f) {
    try {
        return f();
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(path.string(), expected, e.what());
    }
}

// guard() for reading an existing file: checks it exists, scans its headers
// (scan_exr_headers), then runs the OpenEXR call.
template <class F>
auto guard_read(const std::filesystem::path& path, const char* expected, F&& f) {
    check_input_file(path);
    scan_exr_headers(path);
    return guard(path, expected, std::forward<F>(f));
}

}  // namespace slf::exr
