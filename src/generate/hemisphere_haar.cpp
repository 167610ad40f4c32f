// Unbalanced Haar wavelets on the equal-area hemisphere square: R. Ng, R. Ramamoorthi and P.
// Hanrahan, 2003, "All-Frequency Shadows Using Non-linear Wavelet Lighting Approximation"; M.
// Girardi and W. Sweldens, 1997, "A New Class of Unbalanced Haar Wavelets that Form an
// Unconditional Basis for Lp on General Measure Spaces"; P. Shirley and K. Chiu, 1997, "A Low
// Distortion Map Between Disk and Square".
#include "slf/generate/hemisphere_haar.h"

#include "slf/core/error.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>

namespace slf {

Vec2f equal_area_square_from_direction(const Vec3f& dir_local) {
    const Vec3f d = dir_local.normalized();
    const float r = std::sqrt(std::max(0.0f, 1 - std::max(0.0f, d.z())));  // Lambert azimuthal
    const float h = std::sqrt(d.x() * d.x() + d.y() * d.y());
    const float x = h > 0 ? r * d.x() / h : 0, y = h > 0 ? r * d.y() / h : 0;
    // Inverse concentric map (disk -> square).
    float a = 0, b = 0;
    if (r > 0) {
        float phi = std::atan2(y, x);
        const float q = kPi / 4;
        if (phi < -q) phi += 2 * kPi;
        if (phi < q) a = r, b = phi * a / q;
        else if (phi < 3 * q) b = r, a = -(phi - 2 * q) * b / q;
        else if (phi < 5 * q) a = -r, b = (phi - 4 * q) * a / q;
        else b = -r, a = -(phi - 6 * q) * b / q;
    }
    return {std::clamp((a + 1) / 2, 0.0f, 1.0f), std::clamp((b + 1) / 2, 0.0f, 1.0f)};
}

Vec3f direction_from_equal_area_square(const Vec2f& uv) {
    const float a = 2 * uv.x() - 1, b = 2 * uv.y() - 1;
    float r = 0, phi = 0;
    if (a == 0 && b == 0) return {0, 0, 1};
    if (std::abs(a) > std::abs(b)) r = a, phi = (kPi / 4) * (b / a);
    else r = b, phi = kPi / 2 - (kPi / 4) * (a / b);
    const float x = r * std::cos(phi), y = r * std::sin(phi);
    const float rr = std::min(1.0f, x * x + y * y);
    const float z = 1 - rr;
    const float s = rr > 0 ? std::sqrt(std::max(0.0f, 1 - z * z)) / std::sqrt(rr) : 0;
    return Vec3f(x * s, y * s, z).normalized();
}

HemisphereHaar::HemisphereHaar(const DirectionSet& set) : m_size(set.size()) {
    SLF_CHECK(m_size > 0, "empty direction set");
    std::vector<Vec2f> uv(m_size);
    m_sqrt_mass.resize(m_size);
    m_leaf_slot.resize(m_size);
    for (std::size_t d = 0; d < m_size; ++d) {
        uv[d] = equal_area_square_from_direction(set.direction(d));
        m_sqrt_mass[d] = std::sqrt(std::max(0.0f, set.solid_angle(d)));
        m_leaf_slot[d] = static_cast<std::uint32_t>(d);
    }
    // Breadth-first kd-tree: each node is a range of `order`; split at the median along u at even
    // depths and v at odd ones (ties broken by direction index, so the tree is deterministic).
    std::vector<std::uint32_t> order(m_size);
    std::iota(order.begin(), order.end(), 0u);
    struct Node {
        std::size_t begin, end;
        int depth;
        double mass;
    };
    std::vector<double> mass(m_size);
    for (std::size_t d = 0; d < m_size; ++d) mass[d] = static_cast<double>(m_sqrt_mass[d]) * m_sqrt_mass[d];
    std::deque<Node> queue;
    queue.push_back({0, m_size, 0, std::accumulate(mass.begin(), mass.end(), 0.0)});
    std::vector<Merge> top_down;
    std::uint32_t next_wavelet = 1;
    while (!queue.empty()) {
        Node node = queue.front();
        queue.pop_front();
        if (node.end - node.begin < 2) continue;
        const int axis = node.depth % 2;
        std::sort(order.begin() + static_cast<std::ptrdiff_t>(node.begin), order.begin() + static_cast<std::ptrdiff_t>(node.end),
                  [&](std::uint32_t p, std::uint32_t q) {
                      if (uv[p][axis] != uv[q][axis]) return uv[p][axis] < uv[q][axis];
                      return p < q;
                  });
        const std::size_t mid = node.begin + (node.end - node.begin) / 2;
        double ma = 0, mb = 0;
        for (std::size_t i = node.begin; i < mid; ++i) ma += mass[order[i]];
        for (std::size_t i = mid; i < node.end; ++i) mb += mass[order[i]];
        Merge mg{};
        // A node's scaling coefficient lives in the slot of its first direction (in `order` at
        // the time its range is final; the children re-sort only inside their own halves, so
        // the slot is fixed below once the children are split). Record ranges, resolve later.
        mg.a = static_cast<std::uint32_t>(node.begin);
        mg.b = static_cast<std::uint32_t>(mid);
        mg.wavelet = next_wavelet++;
        const double total = ma + mb;
        mg.c = total > 0 ? static_cast<float>(std::sqrt(ma / total)) : 1.0f;
        mg.s = total > 0 ? static_cast<float>(std::sqrt(mb / total)) : 0.0f;
        top_down.push_back(mg);
        queue.push_back({node.begin, mid, node.depth + 1, ma});
        queue.push_back({mid, node.end, node.depth + 1, mb});
    }
    // Slots are positions in the final `order`: the first position of a range holds its scaling
    // coefficient. Leaves map direction -> position.
    for (std::size_t i = 0; i < m_size; ++i) m_leaf_slot[order[i]] = static_cast<std::uint32_t>(i);
    m_root_slot = 0;
    m_merges.assign(top_down.rbegin(), top_down.rend());
    SLF_CHECK(next_wavelet == m_size, "Haar tree of {} directions has {} coefficients", m_size, next_wavelet);
}

void HemisphereHaar::forward(const float* in, std::size_t stride, float* out) const {
    thread_local std::vector<float> work;
    work.resize(m_size);
    for (std::size_t d = 0; d < m_size; ++d) work[m_leaf_slot[d]] = in[d * stride] * m_sqrt_mass[d];
    for (const Merge& mg : m_merges) {
        const float sa = work[mg.a], sb = work[mg.b];
        work[mg.a] = mg.c * sa + mg.s * sb;
        out[mg.wavelet] = mg.s * sa - mg.c * sb;
    }
    out[0] = work[m_root_slot];
}

void HemisphereHaar::inverse(const float* coefficients, float* out, std::size_t stride) const {
    thread_local std::vector<float> work;
    work.assign(m_size, 0.0f);
    work[m_root_slot] = coefficients[0];
    for (auto it = m_merges.rbegin(); it != m_merges.rend(); ++it) {
        const float scaling = work[it->a], wavelet = coefficients[it->wavelet];
        work[it->a] = it->c * scaling + it->s * wavelet;
        work[it->b] = it->s * scaling - it->c * wavelet;
    }
    for (std::size_t d = 0; d < m_size; ++d) out[d * stride] = m_sqrt_mass[d] > 0 ? work[m_leaf_slot[d]] / m_sqrt_mass[d] : 0.0f;
}

}  // namespace slf
