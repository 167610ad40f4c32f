#include "slf/scene/atlas.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace slf {

namespace {

constexpr float kDegenerateUvArea = 1e-14f;

struct Coverage {
    std::vector<std::int32_t> owner;  // triangle covering the texel centre, -1: none
    std::vector<float> inside;        // the owner's smallest barycentric coordinate
};

// Rasterises every triangle's uv footprint at texel centres. On the first texel whose centre lies
// well inside two triangles (min barycentric > kOverlapInterior), reports the pair.
Coverage rasterise(const Mesh& mesh, int width, int height, const std::string& where) {
    Coverage cov;
    const size_t n = static_cast<size_t>(width) * height;
    cov.owner.assign(n, -1);
    cov.inside.assign(n, -std::numeric_limits<float>::infinity());
    for (size_t ti = 0; ti < mesh.triangles.size(); ++ti) {
        const auto& tri = mesh.triangles[ti];
        Vec2f a = mesh.uvs[tri[0]], b = mesh.uvs[tri[1]], c = mesh.uvs[tri[2]];
        float area = (b - a).x() * (c - a).y() - (c - a).x() * (b - a).y();
        if (std::abs(area) < kDegenerateUvArea) continue;
        float umin = std::min({a.x(), b.x(), c.x()}), umax = std::max({a.x(), b.x(), c.x()});
        float vmin = std::min({a.y(), b.y(), c.y()}), vmax = std::max({a.y(), b.y(), c.y()});
        int x0 = std::max(0, static_cast<int>(std::floor(umin * width - 0.5f)));
        int x1 = std::min(width - 1, static_cast<int>(std::ceil(umax * width - 0.5f)));
        int y0 = std::max(0, static_cast<int>(std::floor(vmin * height - 0.5f)));
        int y1 = std::min(height - 1, static_cast<int>(std::ceil(vmax * height - 0.5f)));
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                Vec2f p((x + 0.5f) / width, (y + 0.5f) / height);
                float w0 = ((b - p).x() * (c - p).y() - (c - p).x() * (b - p).y()) / area;
                float w1 = ((c - p).x() * (a - p).y() - (a - p).x() * (c - p).y()) / area;
                float w2 = 1.0f - w0 - w1;
                float m = std::min({w0, w1, w2});
                if (m < -kEdgeTolerance) continue;
                size_t t = static_cast<size_t>(y) * width + x;
                if (cov.owner[t] >= 0 && m > kOverlapInterior && cov.inside[t] > kOverlapInterior)
                    throw Error(where, "a UV atlas whose charts do not overlap",
                                fmt::format("triangles {} and {} both covering uv ({:.4f}, {:.4f})", cov.owner[t], ti, p.x(), p.y()));
                if (m > cov.inside[t]) {
                    cov.owner[t] = static_cast<std::int32_t>(ti);
                    cov.inside[t] = m;
                }
            }
    }
    return cov;
}

}  // namespace

std::size_t AtlasSampling::valid_count() const { return static_cast<size_t>(std::count(valid.begin(), valid.end(), 1)); }

AtlasSampling sample_atlas(const Mesh& mesh, int width, int height, const std::string& where) {
    SLF_CHECK(width > 0 && height > 0);
    if (!mesh.has_uvs()) throw Error(where, "a mesh with texture coordinates (a UV atlas)", "none");
    SLF_CHECK(mesh.has_normals() && mesh.tangents.size() == mesh.positions.size(), "atlas meshes carry normals and tangents");
    Coverage cov = rasterise(mesh, width, height, where);
    AtlasSampling s;
    s.width = width;
    s.height = height;
    const size_t n = static_cast<size_t>(width) * height;
    s.texels.resize(n);
    s.valid.assign(n, 0);
    s.gutter.assign(n, 0);
    parallel_for(static_cast<size_t>(height), 8, [&](size_t y0, size_t y1) {
        for (size_t y = y0; y < y1; ++y)
            for (int x = 0; x < width; ++x) {
                size_t t = y * static_cast<size_t>(width) + static_cast<size_t>(x);
                if (cov.owner[t] < 0) continue;
                const auto& tri = mesh.triangles[static_cast<size_t>(cov.owner[t])];
                Vec2f a = mesh.uvs[tri[0]], b = mesh.uvs[tri[1]], c = mesh.uvs[tri[2]];
                Vec2f p((x + 0.5f) / width, (static_cast<float>(y) + 0.5f) / height);
                float area = (b - a).x() * (c - a).y() - (c - a).x() * (b - a).y();
                float w0 = ((b - p).x() * (c - p).y() - (c - p).x() * (b - p).y()) / area;
                float w1 = ((c - p).x() * (a - p).y() - (a - p).x() * (c - p).y()) / area;
                w0 = std::clamp(w0, 0.0f, 1.0f);
                w1 = std::clamp(w1, 0.0f, 1.0f - w0);
                float w2 = 1.0f - w0 - w1;
                AtlasTexel& tx = s.texels[t];
                tx.triangle = static_cast<std::uint32_t>(cov.owner[t]);
                tx.position = w0 * mesh.positions[tri[0]] + w1 * mesh.positions[tri[1]] + w2 * mesh.positions[tri[2]];
                tx.geometric_normal = mesh.face_normal(tx.triangle);
                Vec3f normal = w0 * mesh.normals[tri[0]] + w1 * mesh.normals[tri[1]] + w2 * mesh.normals[tri[2]];
                Vec3f tangent = w0 * mesh.tangents[tri[0]] + w1 * mesh.tangents[tri[1]] + w2 * mesh.tangents[tri[2]];
                if (!(normal.norm() > 0)) normal = tx.geometric_normal;
                tx.frame = Frame::from_normal_tangent(normal, tangent);
                if (mesh.material_uvs.size() == mesh.positions.size())
                    tx.material_uv = w0 * mesh.material_uvs[tri[0]] + w1 * mesh.material_uvs[tri[1]] + w2 * mesh.material_uvs[tri[2]];
                if (mesh.material_tangents.size() == mesh.positions.size()) {
                    const Vec4f& t0 = mesh.material_tangents[tri[0]];
                    const Vec3f mt = w0 * t0.head<3>() + w1 * mesh.material_tangents[tri[1]].head<3>() +
                                     w2 * mesh.material_tangents[tri[2]].head<3>();
                    tx.material_tangent = Vec4f(mt.x(), mt.y(), mt.z(), t0.w());
                }
                s.valid[t] = 1;
            }
    });
    // Gutter: invalid texels within kGutterTexels (Chebyshev distance) of a valid one.
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            size_t t = static_cast<size_t>(y) * width + x;
            if (s.valid[t]) continue;
            bool near = false;
            for (int dy = -kGutterTexels; dy <= kGutterTexels && !near; ++dy)
                for (int dx = -kGutterTexels; dx <= kGutterTexels && !near; ++dx) {
                    int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= width || yy >= height) continue;
                    near = s.valid[static_cast<size_t>(yy) * width + xx] != 0;
                }
            s.gutter[t] = near ? 1 : 0;
        }
    return s;
}

void validate_atlas(const Mesh& mesh, const std::string& where) {
    if (!mesh.has_uvs() || mesh.uvs.size() != mesh.positions.size())
        throw Error(where, "a mesh with texture coordinates (a UV atlas)", "none");
    for (size_t i = 0; i < mesh.uvs.size(); ++i) {
        const Vec2f& uv = mesh.uvs[i];
        if (!(uv.x() >= -kEdgeTolerance && uv.x() <= 1 + kEdgeTolerance && uv.y() >= -kEdgeTolerance && uv.y() <= 1 + kEdgeTolerance))
            throw Error(where, "texture coordinates in [0, 1]^2", fmt::format("({}, {}) at vertex {}", uv.x(), uv.y(), i));
    }
    rasterise(mesh, kOverlapCheckSize, kOverlapCheckSize, where);
}

void dilate_gutter(float* data, std::size_t stride, int width, int height, const std::vector<std::uint8_t>& valid, int rings,
                   const std::vector<std::uint8_t>* fillable) {
    SLF_CHECK(valid.size() == static_cast<size_t>(width) * height);
    SLF_CHECK(!fillable || fillable->size() == valid.size());
    std::vector<std::uint8_t> filled = valid;
    std::vector<float> sum(stride);
    for (int ring = 0; ring < rings; ++ring) {
        std::vector<std::uint8_t> next = filled;
        bool grew = false;
        for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x) {
                size_t t = static_cast<size_t>(y) * width + x;
                if (filled[t] || (fillable && !(*fillable)[t])) continue;
                std::fill(sum.begin(), sum.end(), 0.0f);
                int count = 0;
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        int xx = x + dx, yy = y + dy;
                        if (xx < 0 || yy < 0 || xx >= width || yy >= height) continue;
                        size_t s = static_cast<size_t>(yy) * width + xx;
                        if (!filled[s]) continue;
                        const float* src = data + s * stride;
                        for (size_t k = 0; k < stride; ++k) sum[k] += src[k];
                        ++count;
                    }
                if (count == 0) continue;
                float* dst = data + t * stride;
                for (size_t k = 0; k < stride; ++k) dst[k] = sum[k] / static_cast<float>(count);
                next[t] = 1;
                grew = true;
            }
        if (!grew) break;  // every later ring would fill nothing either
        filled.swap(next);
    }
}

float median_texel_spacing(int width, int height, const std::vector<Vec3f>& positions, const std::vector<std::uint8_t>& valid) {
    SLF_CHECK(positions.size() == valid.size() && valid.size() == static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
    std::vector<float> dx, dy;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const std::size_t t = static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x);
            if (!valid[t]) continue;
            if (x + 1 < width && valid[t + 1]) dx.push_back((positions[t + 1] - positions[t]).norm());
            const std::size_t below = t + static_cast<std::size_t>(width);
            if (y + 1 < height && valid[below]) dy.push_back((positions[below] - positions[t]).norm());
        }
    auto median = [](std::vector<float>& d) {
        if (d.empty()) return 0.0f;
        std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
        return d[d.size() / 2];
    };
    return std::max(median(dx), median(dy));
}

float median_texel_spacing(const AtlasSampling& atlas) {
    std::vector<Vec3f> positions(atlas.texel_count());
    for (std::size_t t = 0; t < atlas.texel_count(); ++t) positions[t] = atlas.texels[t].position;
    return median_texel_spacing(atlas.width, atlas.height, positions, atlas.valid);
}

}  // namespace slf
