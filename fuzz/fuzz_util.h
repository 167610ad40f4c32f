// Shared helpers of the libFuzzer targets (fuzz/README section in the top-level README).
//
// Every target feeds one input to one library reader and swallows slf::Error only: anything else
// -- a crash, an abort (SLF_CHECK), a sanitizer report, an escaping exception of another type, a
// timeout or an allocation above -malloc_limit_mb -- is a finding.
#pragma once

#include "slf/core/error.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include <unistd.h>

namespace slf::fuzz {

// A scratch folder of this process (removed by nobody: the fuzz runs are short-lived, and
// `make fuzz` points TMPDIR at build-fuzz/tmp).
inline const std::filesystem::path& scratch_dir() {
    static const std::filesystem::path dir = [] {
        std::filesystem::path d = std::filesystem::temp_directory_path() / ("slf-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(d);
        return d;
    }();
    return dir;
}

inline void write_bytes(const std::filesystem::path& path, const void* data, std::size_t size) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
}

// Writes the input to scratch_dir()/name (readers that take a path) and returns the path.
inline std::filesystem::path write_input(const std::uint8_t* data, std::size_t size, const std::string& name) {
    std::filesystem::path path = scratch_dir() / name;
    write_bytes(path, data, size);
    return path;
}

// Runs a reader; slf::Error is the expected outcome of bad input, everything else propagates.
template <class F>
void expect_error_or_success(F&& f) {
    try {
        f();
    } catch (const slf::Error&) {
    }
}

}  // namespace slf::fuzz
