// The random stream of the local PCA fit (k-means++ seeding, the warm-start subsamples), private
// to the compress module.
//
// G. Steele, D. Lea and C. Flood, 2014, "Fast Splittable Pseudorandom Number Generators",
// OOPSLA (SplitMix64).
#pragma once

#include <cstdint>

namespace slf::local_pca {

// SplitMix64 (S. Vigna): a small deterministic generator, identical on every platform.
struct SplitMix64 {
    std::uint64_t state;
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
    std::uint64_t below(std::uint64_t n) { return static_cast<std::uint64_t>(uniform() * static_cast<double>(n)) % n; }
};

}  // namespace slf::local_pca
