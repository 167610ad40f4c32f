#include "slf/denoise/seams.h"

#include "slf/core/error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <unordered_map>
#include <vector>

namespace slf {

namespace {

// One side's bilinear lookup: up to four (texel, weight) taps over valid texels, weights summing
// to 1.
struct Lookup {
    std::array<std::uint32_t, 4> texel{};
    std::array<float, 4> weight{};
    int taps = 0;
};

// The bilinear lookup at uv (texel centres at ((x + 0.5) / W, (y + 0.5) / H)) over the valid
// taps; no taps when none is valid.
Lookup lookup(const SurfaceLightField& slf, Vec2f uv) {
    const float x = uv.x() * static_cast<float>(slf.width()) - 0.5f, y = uv.y() * static_cast<float>(slf.height()) - 0.5f;
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
    Lookup l;
    float sum = 0;
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
            const int tx = std::clamp(x0 + i, 0, slf.width() - 1), ty = std::clamp(y0 + j, 0, slf.height() - 1);
            const std::size_t t = static_cast<std::size_t>(ty) * slf.width() + tx;
            const float w = (i ? fx : 1 - fx) * (j ? fy : 1 - fy);
            if (!slf.valid(t) || !(w > 0)) continue;
            l.texel[l.taps] = static_cast<std::uint32_t>(t), l.weight[l.taps] = w, ++l.taps, sum += w;
        }
    for (int k = 0; k < l.taps; ++k) l.weight[k] /= sum;
    return l;
}

// A seam sample: the two sides' lookups at the same point of a seam edge.
struct Sample {
    Lookup a, b;
};

// The seam samples of the mesh: edges whose two triangles give their shared 3D endpoints other uvs.
std::vector<Sample> seam_samples(const SurfaceLightField& slf, const Mesh& mesh, float per_texel, std::size_t& edges) {
    Vec3f lo = Vec3f::Constant(1e30f), hi = Vec3f::Constant(-1e30f);
    for (const Vec3f& p : mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    const float cell = std::max(1e-12f, (hi - lo).maxCoeff() * 1e-6f);
    using Key = std::array<std::int64_t, 3>;
    auto key_of = [&](const Vec3f& p) {
        return Key{std::llround((p.x() - lo.x()) / cell), std::llround((p.y() - lo.y()) / cell), std::llround((p.z() - lo.z()) / cell)};
    };
    struct Side {
        Vec2f uv0, uv1;  // at the edge's first and second endpoint (in key order)
        Vec3f n0, n1;    // the shading normals there (the face's without vertex normals)
    };
    std::map<std::pair<Key, Key>, std::vector<Side>> sides;
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        const auto& tri = mesh.triangles[f];
        const Vec3f face = mesh.face_normal(f);
        for (int e = 0; e < 3; ++e) {
            const std::uint32_t i = tri[e], j = tri[(e + 1) % 3];
            Key ki = key_of(mesh.positions[i]), kj = key_of(mesh.positions[j]);
            Vec2f ui = mesh.uvs[i], uj = mesh.uvs[j];
            Vec3f ni = mesh.has_normals() ? mesh.normals[i] : face, nj = mesh.has_normals() ? mesh.normals[j] : face;
            if (ki == kj) continue;  // degenerate
            if (kj < ki) std::swap(ki, kj), std::swap(ui, uj), std::swap(ni, nj);
            sides[{ki, kj}].push_back(Side{ui, uj, ni, nj});
        }
    }
    const Vec2f size(static_cast<float>(slf.width()), static_cast<float>(slf.height()));
    constexpr float kSameUv = 1e-6f;
    const float kCreaseCos = std::cos(kSeamCreaseDegrees * 3.14159265f / 180.0f);
    std::vector<Sample> samples;
    edges = 0;
    for (const auto& [key, s] : sides) {
        if (s.size() != 2) continue;  // a border or a non-manifold edge
        const Side &a = s[0], &b = s[1];
        if ((a.uv0 - b.uv0).norm() < kSameUv && (a.uv1 - b.uv1).norm() < kSameUv) continue;  // inside a chart
        // A crease (the sides' normals differ): light may differ across it, as it should.
        if (a.n0.dot(b.n0) < kCreaseCos || a.n1.dot(b.n1) < kCreaseCos) continue;
        ++edges;
        const float texels = std::max((a.uv1 - a.uv0).cwiseProduct(size).norm(), (b.uv1 - b.uv0).cwiseProduct(size).norm());
        const int n = std::max(2, static_cast<int>(std::ceil(texels * per_texel)));
        for (int k = 0; k < n; ++k) {
            const float t = (static_cast<float>(k) + 0.5f) / static_cast<float>(n);
            Sample sm{lookup(slf, a.uv0 + t * (a.uv1 - a.uv0)), lookup(slf, b.uv0 + t * (b.uv1 - b.uv0))};
            if (sm.a.taps > 0 && sm.b.taps > 0) samples.push_back(sm);
        }
    }
    return samples;
}

}  // namespace

SeamStats stitch_seams(SurfaceLightField& slf, const Mesh& mesh, const SeamOptions& o) {
    SLF_CHECK(mesh.has_uvs(), "stitch_seams needs the mesh's atlas uvs");
    SLF_CHECK(o.lambda > 0 && o.samples_per_texel > 0 && o.max_iterations >= 0);
    SeamStats stats;
    std::vector<Sample> samples = seam_samples(slf, mesh, o.samples_per_texel, stats.seam_edges);
    stats.samples = samples.size();
    if (samples.empty()) return stats;
    // The unknowns: the valid texels the samples read, renumbered.
    std::unordered_map<std::uint32_t, std::uint32_t> index;
    std::vector<std::uint32_t> texels;
    auto number = [&](Lookup& l) {
        for (int k = 0; k < l.taps; ++k) {
            auto [it, inserted] = index.emplace(l.texel[k], static_cast<std::uint32_t>(texels.size()));
            if (inserted) texels.push_back(l.texel[k]);
            l.texel[k] = it->second;
        }
    };
    for (Sample& s : samples) number(s.a), number(s.b);
    const std::size_t n = texels.size(), dim = slf.texel_stride();
    stats.texels = n;
    std::vector<double> x0(n * dim);
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t c = 0; c < dim; ++c) x0[i * dim + c] = slf.texel(texels[i])[c];

    // y = C x (one dim-vector per sample), and z = (C^T C + lambda I) x.
    std::vector<double> y(samples.size() * dim);
    auto residual_of = [&](const std::vector<double>& x) {
        for (std::size_t k = 0; k < samples.size(); ++k) {
            double* yk = &y[k * dim];
            std::fill(yk, yk + dim, 0.0);
            for (int t = 0; t < samples[k].a.taps; ++t)
                for (std::size_t c = 0; c < dim; ++c) yk[c] += samples[k].a.weight[t] * x[samples[k].a.texel[t] * dim + c];
            for (int t = 0; t < samples[k].b.taps; ++t)
                for (std::size_t c = 0; c < dim; ++c) yk[c] -= samples[k].b.weight[t] * x[samples[k].b.texel[t] * dim + c];
        }
    };
    auto apply = [&](const std::vector<double>& x, std::vector<double>& z) {
        residual_of(x);
        for (std::size_t i = 0; i < x.size(); ++i) z[i] = o.lambda * x[i];
        for (std::size_t k = 0; k < samples.size(); ++k) {
            const double* yk = &y[k * dim];
            for (int t = 0; t < samples[k].a.taps; ++t)
                for (std::size_t c = 0; c < dim; ++c) z[samples[k].a.texel[t] * dim + c] += samples[k].a.weight[t] * yk[c];
            for (int t = 0; t < samples[k].b.taps; ++t)
                for (std::size_t c = 0; c < dim; ++c) z[samples[k].b.texel[t] * dim + c] -= samples[k].b.weight[t] * yk[c];
        }
    };
    // Mismatch: RMS of C x over the RMS of the lookups A x.
    auto mismatch = [&](const std::vector<double>& x) {
        residual_of(x);
        double se = 0, sv = 0;
        for (double v : y) se += v * v;
        for (const Sample& s : samples)
            for (std::size_t c = 0; c < dim; ++c) {
                double v = 0;
                for (int t = 0; t < s.a.taps; ++t) v += s.a.weight[t] * x[s.a.texel[t] * dim + c];
                sv += v * v;
            }
        return sv > 0 ? std::sqrt(se / sv) : 0.0;
    };
    stats.mismatch_before = mismatch(x0);

    // Conjugate gradients, every channel its own system (the same matrix): per-channel scalars.
    std::vector<double> x = x0, r(n * dim), p, q(n * dim);
    apply(x, q);
    for (std::size_t i = 0; i < r.size(); ++i) r[i] = o.lambda * x0[i] - q[i];
    p = r;
    std::vector<double> rr(dim, 0.0), rhs(dim, 0.0);
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t c = 0; c < dim; ++c) rr[c] += r[i * dim + c] * r[i * dim + c], rhs[c] += std::pow(o.lambda * x0[i * dim + c], 2);
    int it = 0;
    for (; it < o.max_iterations; ++it) {
        bool done = true;
        for (std::size_t c = 0; c < dim; ++c) done &= rr[c] <= double(o.tolerance) * o.tolerance * std::max(rhs[c], 1e-30);
        if (done) break;
        apply(p, q);
        std::vector<double> alpha(dim, 0.0), beta(dim, 0.0), rr_new(dim, 0.0);
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t c = 0; c < dim; ++c) alpha[c] += p[i * dim + c] * q[i * dim + c];  // p.q for now
        for (std::size_t c = 0; c < dim; ++c) alpha[c] = alpha[c] > 0 ? rr[c] / alpha[c] : 0.0;
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t c = 0; c < dim; ++c) {
                x[i * dim + c] += alpha[c] * p[i * dim + c];
                r[i * dim + c] -= alpha[c] * q[i * dim + c];
                rr_new[c] += r[i * dim + c] * r[i * dim + c];
            }
        for (std::size_t c = 0; c < dim; ++c) beta[c] = rr[c] > 0 ? rr_new[c] / rr[c] : 0.0;
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t c = 0; c < dim; ++c) p[i * dim + c] = r[i * dim + c] + beta[c] * p[i * dim + c];
        rr = rr_new;
    }
    stats.iterations = it;
    stats.mismatch_after = mismatch(x);
    // Radiance stays non-negative.
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t c = 0; c < dim; ++c) slf.texel(texels[i])[c] = static_cast<float>(std::max(0.0, x[i * dim + c]));
    return stats;
}

}  // namespace slf
