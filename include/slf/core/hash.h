// Hashing shared by the modules, stable across platforms for the same bytes, not cryptographic:
// FNV-1a (64 bit), the content hash behind scene digests, bake and checkpoint identities and the
// provenance's mesh hash; SplitMix64 (G. Steele, D. Lea, C. Flood 2014, "Fast Splittable
// Pseudorandom Number Generators"), the mixer behind random streams and seeds.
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

inline constexpr std::uint64_t kSplitMixGamma = 0x9e3779b97f4a7c15ull;

// SplitMix64's output for the state x (before its increment): a bijective 64-bit mix.
inline std::uint64_t splitmix64(std::uint64_t x) {
    x += kSplitMixGamma;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

// The SplitMix64 generator: a small deterministic stream, identical on every platform.
struct SplitMix64 {
    std::uint64_t state;
    std::uint64_t next() {
        const std::uint64_t r = splitmix64(state);
        state += kSplitMixGamma;
        return r;
    }
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
    std::uint64_t below(std::uint64_t n) { return static_cast<std::uint64_t>(uniform() * static_cast<double>(n)) % n; }
};

}  // namespace slf
