#include "slf/directions/resample.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/directions/parabolic.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace slf {

namespace {

constexpr float kSnap = 1e-3f;  // texel-coordinate distance at which a target is a texel centre

void bilinear_taps(const Vec3f& dir, int n, std::vector<Resampler::Tap>& out) {
    Vec2f uv = parabolic::map_from_direction(dir);
    auto axis = [n](float u, int& i0, int& i1, float& w1) {
        float x = u * static_cast<float>(n) - 0.5f;
        float r = std::round(x);
        if (std::abs(x - r) < kSnap) x = r;
        float f = std::floor(x);
        w1 = x - f;
        i0 = std::clamp(static_cast<int>(f), 0, n - 1);
        i1 = std::clamp(static_cast<int>(f) + 1, 0, n - 1);
    };
    int i0, i1, j0, j1;
    float wx, wy;
    axis(uv.x(), i0, i1, wx);
    axis(uv.y(), j0, j1, wy);
    const std::array<std::pair<int, float>, 4> corners = {
        {{j0 * n + i0, (1 - wx) * (1 - wy)}, {j0 * n + i1, wx * (1 - wy)}, {j1 * n + i0, (1 - wx) * wy}, {j1 * n + i1, wx * wy}}};
    size_t first = out.size();
    for (const auto& corner : corners) {
        // Not a structured binding: clang before 16 cannot capture one (the fuzz build uses clang).
        const int idx = corner.first;
        const float w = corner.second;
        if (w <= 0) continue;
        auto it = std::find_if(out.begin() + static_cast<std::ptrdiff_t>(first), out.end(),
                               [idx](const Resampler::Tap& t) { return t.source == std::uint32_t(idx); });
        if (it != out.end()) it->weight += w;
        else out.push_back({static_cast<std::uint32_t>(idx), w});
    }
}

void shepard_taps(const Vec3f& dir, const DirectionSet& from, std::vector<Resampler::Tap>& out) {
    const size_t count = from.size();
    const size_t k = std::min<size_t>(Resampler::kNeighbours, count);
    std::vector<std::pair<float, std::uint32_t>> best;  // (squared chord, index), k smallest
    best.reserve(k + 1);
    for (size_t s = 0; s < count; ++s) {
        float d2 = (from.direction(s) - dir).squaredNorm();
        if (best.size() < k || d2 < best.back().first) {
            auto pos = std::upper_bound(best.begin(), best.end(), std::make_pair(d2, std::uint32_t(s)));
            best.insert(pos, {d2, static_cast<std::uint32_t>(s)});
            if (best.size() > k) best.pop_back();
        }
    }
    if (best.front().first <= DirectionSet::kMatchChord * DirectionSet::kMatchChord) {
        out.push_back({best.front().second, 1.0f});
        return;
    }
    double total = 0;
    for (auto& [d2, s] : best) total += 1.0 / d2;
    for (auto& [d2, s] : best) out.push_back({s, static_cast<float>((1.0 / d2) / total)});
}

}  // namespace

Resampler::Resampler(const DirectionSet& from, const DirectionSet& to, Weighting weighting) : m_source_size(from.size()) {
    SLF_CHECK(!from.empty() && !to.empty());
    m_identity = from == to;
    const size_t targets = to.size();
    std::vector<std::vector<Tap>> rows(targets);
    parallel_for(targets, 16, [&](size_t begin, size_t end) {
        for (size_t t = begin; t < end; ++t) {
            if (m_identity) rows[t].push_back({static_cast<std::uint32_t>(t), 1.0f});
            else taps_at(from, to.direction(t), rows[t], weighting);
        }
    });
    m_row_start.push_back(0);
    for (auto& row : rows) {
        m_taps.insert(m_taps.end(), row.begin(), row.end());
        m_row_start.push_back(static_cast<std::uint32_t>(m_taps.size()));
    }
}

void Resampler::apply(const float* src, float* dst, int channels) const {
    const size_t targets = target_size();
    for (size_t t = 0; t < targets; ++t) {
        float* out = dst + t * channels;
        for (int c = 0; c < channels; ++c) out[c] = 0.0f;
        for (std::uint32_t k = m_row_start[t]; k < m_row_start[t + 1]; ++k) {
            const Tap& tap = m_taps[k];
            const float* in = src + static_cast<size_t>(tap.source) * channels;
            for (int c = 0; c < channels; ++c) out[c] += tap.weight * in[c];
        }
    }
}

void Resampler::taps_at(const DirectionSet& from, const Vec3f& dir_local, std::vector<Tap>& out, Weighting weighting) {
    SLF_CHECK(!from.empty());
    const std::size_t first = out.size();
    if (from.kind() == DirectionSetKind::Parabolic) bilinear_taps(dir_local, from.parameter(), out);
    else shepard_taps(dir_local, from, out);
    if (weighting == Weighting::Cosine) {
        const float cos_target = std::max(0.0f, dir_local.z());
        for (std::size_t k = first; k < out.size(); ++k) {
            const float cos_source = std::max(from.direction(out[k].source).z(), kMinCosine);
            out[k].weight *= cos_target / cos_source;
        }
    }
}

std::vector<Resampler::Tap> Resampler::taps(std::size_t t) const {
    return {m_taps.begin() + m_row_start[t], m_taps.begin() + m_row_start[t + 1]};
}

}  // namespace slf
