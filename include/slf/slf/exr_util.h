// Helpers shared by the OpenEXR-based file formats (raw SLF, .slfc, .btf.exr): compression
// names, OpenEXR's thread pool, exception translation and the memory bound readers check before
// allocating.
#pragma once

#include "slf/core/error.h"
#include "slf/slf/exr_io.h"

#include <ImfCompression.h>

#include <cstdint>
#include <exception>
#include <filesystem>
#include <string>

namespace slf::exr {

Imf::Compression to_imf(ExrCompression compression);
std::string compression_name(Imf::Compression compression);  // "zip", "piz", ...

// Sets OpenEXR's global thread pool to one thread per core, once.
void init_threads();

// Physical memory of this machine: the largest allocation a reader accepts.
std::uint64_t physical_memory_bytes();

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

}  // namespace slf::exr
