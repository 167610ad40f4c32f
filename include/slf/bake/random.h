// Deterministic random streams for the bake.
//
// Every sample has its own stream, keyed by (seed, item, direction, sample) through SplitMix64,
// so a value depends only on what is computed, never on which thread computed it or in which
// order tiles ran: results are identical for any thread count and after a resume.
//
// M. E. O'Neill 2014, "PCG: A Family of Simple Fast Space-Efficient Statistically Good
// Algorithms for Random Number Generation" (the PCG32 XSH-RR generator);
// G. Steele, D. Lea, C. Flood 2014, "Fast Splittable Pseudorandom Number Generators" (SplitMix64);
// M. Roberts 2018, "The Unreasonable Effectiveness of Quasirandom Sequences" (the R2 sequence
// used to stratify samples within a pixel or a direction cell, with a Cranley-Patterson shift).
#pragma once

#include "slf/core/hash.h"
#include "slf/core/math.h"

#include <cstdint>

namespace slf {

inline std::uint64_t stream_key(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0) {
    return splitmix64(splitmix64(splitmix64(splitmix64(seed) ^ a) ^ b) ^ c);
}

class Pcg32 {
public:
    explicit Pcg32(std::uint64_t key) : m_state(0), m_inc((splitmix64(key) << 1) | 1u) {
        next_u32();
        m_state += key;
        next_u32();
    }
    std::uint32_t next_u32() {
        std::uint64_t old = m_state;
        m_state = old * 6364136223846793005ull + m_inc;
        auto xorshifted = static_cast<std::uint32_t>(((old >> 18u) ^ old) >> 27u);
        auto rot = static_cast<std::uint32_t>(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    }
    // Uniform in [0, 1).
    float next() { return static_cast<float>(next_u32() >> 8) * 0x1p-24f; }
    Vec2f next2() {
        float a = next();
        return {a, next()};
    }

private:
    std::uint64_t m_state, m_inc;
};

// Point k of the R2 sequence shifted by `offset` (both in [0, 1)^2).
inline Vec2f r2_point(std::uint32_t k, const Vec2f& offset) {
    constexpr double kG = 1.32471795724474602596;  // plastic number
    constexpr double kA1 = 1.0 / kG, kA2 = 1.0 / (kG * kG);
    double x = offset.x() + kA1 * (k + 1), y = offset.y() + kA2 * (k + 1);
    Vec2f p(static_cast<float>(x - static_cast<double>(static_cast<long long>(x))),
            static_cast<float>(y - static_cast<double>(static_cast<long long>(y))));
    return {std::min(p.x(), 0x1.fffffep-1f), std::min(p.y(), 0x1.fffffep-1f)};
}

}  // namespace slf
