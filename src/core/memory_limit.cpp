#include "slf/core/memory_limit.h"

#include "slf/core/error.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <unistd.h>

namespace slf {

namespace {

std::uint64_t g_limit = 0;  // 0: the default

std::uint64_t physical_bytes() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), size = ::sysconf(_SC_PAGE_SIZE);
    if (pages <= 0 || size <= 0) return std::uint64_t(1) << 40;
    return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(size);
}

}  // namespace

std::uint64_t available_memory_bytes() {
    std::ifstream in("/proc/meminfo");
    std::string key;
    std::uint64_t kib = 0;
    std::string unit;
    while (in >> key >> kib >> unit)
        if (key == "MemAvailable:") return kib * 1024;
    return physical_bytes();
}

std::uint64_t memory_limit_bytes() {
    if (g_limit) return g_limit;
    static const std::uint64_t by_default = static_cast<std::uint64_t>(kDefaultMemoryFraction *
                                                                       static_cast<double>(available_memory_bytes()));
    return by_default;
}

void set_memory_limit_bytes(std::uint64_t bytes) { g_limit = bytes; }

std::uint64_t parse_memory_size(const std::string& text, const std::string& where) {
    const char* expected = "a memory size such as 512M, 2G or 1.5G (K, M, G, T: powers of 1024; no suffix: bytes)";
    std::size_t used = 0;
    double value = 0;
    try {
        value = std::stod(text, &used);
    } catch (const std::exception&) {
        throw Error(where, expected, fmt::format("'{}'", text));
    }
    double scale = 1;
    const std::string suffix = text.substr(used);
    if (suffix == "K" || suffix == "k") scale = 1024.0;
    else if (suffix == "M" || suffix == "m") scale = 1024.0 * 1024;
    else if (suffix == "G" || suffix == "g") scale = 1024.0 * 1024 * 1024;
    else if (suffix == "T" || suffix == "t") scale = 1024.0 * 1024 * 1024 * 1024;
    else if (!suffix.empty()) throw Error(where, expected, fmt::format("'{}'", text));
    const double bytes = value * scale;
    if (!std::isfinite(bytes) || bytes < 1 || bytes > 1.8e19) throw Error(where, expected, fmt::format("'{}'", text));
    return static_cast<std::uint64_t>(bytes);
}

}  // namespace slf
