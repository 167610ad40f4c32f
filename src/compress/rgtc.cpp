// BC4 / BC5 (RGTC1 / RGTC2, unsigned) encoder and decoder. The format: EXT_texture_compression_rgtc
// and the OpenGL 4.5 specification, appendix C.1 "RGTC Compressed Texture Image Formats";
// Microsoft, "Block Compression (Direct3D 10)", BC4 and BC5. The encoder: endpoints from the
// block's range, refined by weighted least squares over the chosen indices (as in
// S. Brown's and J. M. P. van Waveren's DXT5 alpha encoders: J. M. P. van Waveren and
// I. Castaño 2007, "Real-Time Normal Map DXT Compression"), then a +-1 search around the best
// pair, in both modes (six interpolated codes, or four with the constants 0 and 255).
#include "slf/compress/rgtc.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace slf {

std::array<std::uint8_t, 8> bc4_palette(std::uint8_t r0, std::uint8_t r1) {
    // Interpolant i: r0 + ((r1 - r0) W_i) >> 8 (arithmetic shift), W_i = floor((i - 1) 255 / n),
    // n = 7 (r0 > r1) or 5: llvmpipe's fixed-point lerp, which the GL tests check for every
    // (r0, r1) and index. It is within 2 codes of the exact quotient the format defines.
    std::array<std::uint8_t, 8> p{};
    p[0] = r0, p[1] = r1;
    const int a = r0, d = static_cast<int>(r1) - static_cast<int>(r0);
    const int n = a > r1 ? 7 : 5;
    for (int i = 2; i < (n == 7 ? 8 : 6); ++i) {
        const int w = (i - 1) * 255 / n;
        p[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(a + ((d * w) >> 8));
    }
    if (n == 5) p[6] = 0, p[7] = 255;
    return p;
}

void decode_bc4_block(const std::uint8_t* block, std::uint8_t* codes) {
    const std::array<std::uint8_t, 8> p = bc4_palette(block[0], block[1]);
    std::uint64_t bits = 0;
    for (int i = 0; i < 6; ++i) bits |= static_cast<std::uint64_t>(block[2 + i]) << (8 * i);
    for (int i = 0; i < 16; ++i) codes[i] = p[(bits >> (3 * i)) & 7u];
}

namespace {

constexpr int kSearch = 1;  // the +-search around the refined pair

struct Fit {
    double cost = std::numeric_limits<double>::infinity();
    int r0 = 0, r1 = 0;
};

// The weighted squared error of the best index per texel under the palette of (r0, r1).
double block_cost(const float* t, const float* s, int r0, int r1) {
    const std::array<std::uint8_t, 8> p = bc4_palette(static_cast<std::uint8_t>(r0), static_cast<std::uint8_t>(r1));
    double cost = 0;
    for (int i = 0; i < 16; ++i) {
        if (s[i] <= 0) continue;
        float best = std::numeric_limits<float>::infinity();
        for (int j = 0; j < 8; ++j) {
            const float d = t[i] - static_cast<float>(p[static_cast<std::size_t>(j)]);
            best = std::min(best, d * d);
        }
        cost += static_cast<double>(s[i]) * best;
    }
    return cost;
}

int best_index(const std::array<std::uint8_t, 8>& p, float t) {
    int best = 0;
    float bd = std::numeric_limits<float>::infinity();
    for (int j = 0; j < 8; ++j) {
        const float d = std::abs(t - static_cast<float>(p[static_cast<std::size_t>(j)]));
        if (d < bd) bd = d, best = j;
    }
    return best;
}

int clamp_code(double v) { return static_cast<int>(std::clamp(std::lround(v), 0l, 255l)); }

// Weighted least squares for the endpoints given each texel's index (the fraction of r1 its
// interpolant takes); texels on the constants 0 / 255 are left out.
bool refine(const float* t, const float* s, int r0, int r1, int& n0, int& n1) {
    const std::array<std::uint8_t, 8> p = bc4_palette(static_cast<std::uint8_t>(r0), static_cast<std::uint8_t>(r1));
    const bool six = r0 > r1;
    double a00 = 0, a01 = 0, a11 = 0, b0 = 0, b1 = 0;
    for (int i = 0; i < 16; ++i) {
        if (s[i] <= 0) continue;
        const int j = best_index(p, t[i]);
        double f;
        if (j == 0) f = 0;
        else if (j == 1) f = 1;
        else if (six) f = (j - 1) / 7.0;
        else if (j < 6) f = (j - 1) / 5.0;
        else continue;
        const double w = s[i], g = 1 - f;
        a00 += w * g * g, a01 += w * g * f, a11 += w * f * f;
        b0 += w * g * t[i], b1 += w * f * t[i];
    }
    const double det = a00 * a11 - a01 * a01;
    if (!(std::abs(det) > 1e-12 * std::max(1.0, a00 * a11))) return false;
    n0 = clamp_code((b0 * a11 - b1 * a01) / det);
    n1 = clamp_code((b1 * a00 - b0 * a01) / det);
    return true;
}

void consider(Fit& best, const float* t, const float* s, int r0, int r1) {
    if (r0 < 0 || r0 > 255 || r1 < 0 || r1 > 255) return;
    const double c = block_cost(t, s, r0, r1);
    if (c < best.cost) best.cost = c, best.r0 = r0, best.r1 = r1;
}

// The best pair of one mode (six: r0 > r1), starting from (r0, r1).
void search_mode(Fit& best, const float* t, const float* s, int r0, int r1, bool six) {
    auto valid = [&](int a, int b) { return six ? a > b : a <= b; };
    Fit mode;
    if (valid(r0, r1)) consider(mode, t, s, r0, r1);
    for (int it = 0; it < 2 && mode.cost < std::numeric_limits<double>::infinity(); ++it) {
        int n0 = 0, n1 = 0;
        if (!refine(t, s, mode.r0, mode.r1, n0, n1)) break;
        if (!six && n0 > n1) std::swap(n0, n1);
        if (six && n0 < n1) std::swap(n0, n1);
        if (six && n0 == n1) n0 < 255 ? ++n0 : --n1;
        const double before = mode.cost;
        consider(mode, t, s, n0, n1);
        if (!(mode.cost < before)) break;
    }
    if (mode.cost == std::numeric_limits<double>::infinity()) return;
    const int c0 = mode.r0, c1 = mode.r1;
    for (int d0 = -kSearch; d0 <= kSearch; ++d0)
        for (int d1 = -kSearch; d1 <= kSearch; ++d1)
            if ((d0 || d1) && valid(c0 + d0, c1 + d1)) consider(mode, t, s, c0 + d0, c1 + d1);
    if (mode.cost < best.cost) best = mode;
}

}  // namespace

void encode_bc4_block(const float* target, const float* importance, std::uint8_t* block) {
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (int i = 0; i < 16; ++i)
        if (importance[i] > 0) lo = std::min(lo, target[i]), hi = std::max(hi, target[i]);
    Fit best;
    if (!(lo <= hi)) {
        best.r0 = best.r1 = 0;  // nothing to fit: a constant block
    } else {
        const int a = clamp_code(std::floor(lo)), b = clamp_code(std::ceil(hi));
        consider(best, target, importance, clamp_code(lo), clamp_code(lo));  // constant (mode B, index 0)
        if (best.cost > 0) {
            // Six interpolants from the outer and the nearest codes of the range; four (with 0
            // and 255) from the outer ones.
            search_mode(best, target, importance, b > a ? b : std::min(a + 1, 255), b > a ? a : std::max(a - 1, 0), true);
            const int ra = clamp_code(lo), rb = clamp_code(hi);
            if (rb > ra && (ra != a || rb != b)) search_mode(best, target, importance, rb, ra, true);
            search_mode(best, target, importance, a, b, false);
            // Four interpolants between the values the constants 0 and 255 do not take.
            float in_lo = std::numeric_limits<float>::infinity(), in_hi = -in_lo;
            for (int i = 0; i < 16; ++i)
                if (importance[i] > 0 && target[i] > 0.5f && target[i] < 254.5f)
                    in_lo = std::min(in_lo, target[i]), in_hi = std::max(in_hi, target[i]);
            if (in_lo <= in_hi && (clamp_code(std::floor(in_lo)) != a || clamp_code(std::ceil(in_hi)) != b))
                search_mode(best, target, importance, clamp_code(std::floor(in_lo)), clamp_code(std::ceil(in_hi)), false);
        }
    }
    const std::array<std::uint8_t, 8> p = bc4_palette(static_cast<std::uint8_t>(best.r0), static_cast<std::uint8_t>(best.r1));
    std::uint64_t bits = 0;
    for (int i = 0; i < 16; ++i) bits |= static_cast<std::uint64_t>(best_index(p, target[i])) << (3 * i);
    block[0] = static_cast<std::uint8_t>(best.r0);
    block[1] = static_cast<std::uint8_t>(best.r1);
    for (int i = 0; i < 6; ++i) block[2 + i] = static_cast<std::uint8_t>(bits >> (8 * i));
}

std::vector<std::uint8_t> encode_rgtc_image(const std::vector<float>& target, const std::vector<float>& importance, int width, int height,
                                            int channels) {
    SLF_CHECK(channels == 1 || channels == 2, "RGTC of {} channels", channels);
    const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * static_cast<std::size_t>(channels);
    SLF_CHECK(target.size() == n && importance.size() == n, "RGTC image of {} values: {} targets", n, target.size());
    const int bx = (width + 3) / 4, by = (height + 3) / 4;
    const std::size_t block_bytes = channels == 1 ? kBc4BlockBytes : kBc5BlockBytes;
    std::vector<std::uint8_t> out(static_cast<std::size_t>(bx) * static_cast<std::size_t>(by) * block_bytes, 0);
    parallel_for(static_cast<std::size_t>(bx) * static_cast<std::size_t>(by), 256, [&](std::size_t b, std::size_t e) {
        float t[16], s[16];
        for (std::size_t blk = b; blk < e; ++blk) {
            const int x0 = static_cast<int>(blk % static_cast<std::size_t>(bx)) * 4,
                      y0 = static_cast<int>(blk / static_cast<std::size_t>(bx)) * 4;
            for (int ch = 0; ch < channels; ++ch) {
                for (int i = 0; i < 16; ++i) {
                    const int x = std::min(x0 + (i & 3), width - 1), y = std::min(y0 + (i >> 2), height - 1);
                    const bool inside = x0 + (i & 3) < width && y0 + (i >> 2) < height;
                    const std::size_t v = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) *
                                              static_cast<std::size_t>(channels) +
                                          static_cast<std::size_t>(ch);
                    t[i] = target[v];
                    s[i] = inside ? importance[v] : 0.0f;
                }
                encode_bc4_block(t, s, out.data() + blk * block_bytes + static_cast<std::size_t>(ch) * kBc4BlockBytes);
            }
        }
    });
    return out;
}

std::vector<std::uint8_t> decode_rgtc_image(const std::uint8_t* blocks, int width, int height, int channels) {
    SLF_CHECK(channels == 1 || channels == 2, "RGTC of {} channels", channels);
    const int bx = (width + 3) / 4, by = (height + 3) / 4;
    const std::size_t block_bytes = channels == 1 ? kBc4BlockBytes : kBc5BlockBytes;
    std::vector<std::uint8_t> out(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) *
                                  static_cast<std::size_t>(channels));
    std::uint8_t codes[16];
    for (int yb = 0; yb < by; ++yb)
        for (int xb = 0; xb < bx; ++xb)
            for (int ch = 0; ch < channels; ++ch) {
                const std::size_t blk = static_cast<std::size_t>(yb) * static_cast<std::size_t>(bx) + static_cast<std::size_t>(xb);
                decode_bc4_block(blocks + blk * block_bytes + static_cast<std::size_t>(ch) * kBc4BlockBytes, codes);
                for (int i = 0; i < 16; ++i) {
                    const int x = xb * 4 + (i & 3), y = yb * 4 + (i >> 2);
                    if (x >= width || y >= height) continue;
                    out[(static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) *
                            static_cast<std::size_t>(channels) +
                        static_cast<std::size_t>(ch)] = codes[i];
                }
            }
    return out;
}

}  // namespace slf
