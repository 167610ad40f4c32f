// FNV-1a (64 bit): the content hash behind scene digests, bake and checkpoint identities and the
// provenance's mesh hash. Not cryptographic; stable across platforms for the same bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace slf {

inline constexpr std::uint64_t kFnv1aOffset = 1469598103934665603ull;
inline constexpr std::uint64_t kFnv1aPrime = 1099511628211ull;

// Continues the hash `h` over n bytes at `data`.
inline std::uint64_t fnv1a(std::uint64_t h, const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * kFnv1aPrime;
    return h;
}

inline std::uint64_t fnv1a(std::uint64_t h, std::string_view s) { return fnv1a(h, s.data(), s.size()); }

}  // namespace slf
