// The memory bound of readers and long jobs (`slf --max-memory`, README "Hardening").
//
// A reader that sizes an allocation from a file's header refuses it up front when it exceeds
// memory_limit_bytes(): by default kDefaultMemoryFraction of the memory available when the
// process started (/proc/meminfo MemAvailable, not the total: other processes' memory is not
// ours to take), or what the application set from --max-memory.
#pragma once

#include <cstdint>
#include <string>

namespace slf {

inline constexpr double kDefaultMemoryFraction = 0.75;

// MemAvailable of /proc/meminfo; physical memory where that cannot be read.
std::uint64_t available_memory_bytes();
// The limit in force: set_memory_limit_bytes()'s value, else the default fraction of available
// memory (read once).
std::uint64_t memory_limit_bytes();
// 0 restores the default. Not thread-safe; call at start-up.
void set_memory_limit_bytes(std::uint64_t bytes);

// "512M", "2G", "1.5G", "100000" (bytes; suffixes K, M, G, T are powers of 1024). Throws
// slf::Error(where, ...) on anything else or on zero.
std::uint64_t parse_memory_size(const std::string& text, const std::string& where);

}  // namespace slf
