// CPU reference renderer (see the header). Same formulas as shaders/slf.frag:
// W. Heidrich and H.-P. Seidel 1998, "View-independent Environment Maps" (parabolic map).
#include "slf/render/reference_renderer.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/directions/parabolic.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace slf {

Vec3f sample_parabolic_bilinear(const float* layer, int n, const Vec2f& pm) {
    const float x = pm.x() * static_cast<float>(n) - 0.5f, y = pm.y() * static_cast<float>(n) - 0.5f;
    const float x0 = std::floor(x), y0 = std::floor(y);
    const float fx = x - x0, fy = y - y0;
    auto at = [&](int i, int j) {
        i = std::clamp(i, 0, n - 1), j = std::clamp(j, 0, n - 1);
        const float* p = layer + (static_cast<std::size_t>(j) * static_cast<std::size_t>(n) + static_cast<std::size_t>(i)) * 3;
        return Vec3f(p[0], p[1], p[2]);
    };
    const int i0 = static_cast<int>(x0), j0 = static_cast<int>(y0);
    return (1 - fx) * (1 - fy) * at(i0, j0) + fx * (1 - fy) * at(i0 + 1, j0) + (1 - fx) * fy * at(i0, j0 + 1) +
           fx * fy * at(i0 + 1, j0 + 1);
}

Vec3f reconstruct_texel(const CompressedSlf& slfc, int level, int x, int y, const Vec2f& pm) {
    const CompressedLevel& lv = slfc.levels[static_cast<std::size_t>(level)];
    const std::size_t t = static_cast<std::size_t>(y) * static_cast<std::size_t>(lv.width) + static_cast<std::size_t>(x);
    const int c = static_cast<int>(lv.cluster[t]);
    Vec3f l = sample_parabolic_bilinear(slfc.layer(c, 0), slfc.map_side, pm);
    for (int k = 0; k < slfc.components; ++k)
        l += slfc.weight(lv, t, k) * sample_parabolic_bilinear(slfc.layer(c, k + 1), slfc.map_side, pm);
    return l.cwiseMax(0.0f);  // as the shaders: radiance is never negative
}

namespace {

Vec2f level_coord(const CompressedSlf& s, int l, const Vec2f& uv) {
    const float scale = std::exp2(static_cast<float>(l));
    return {uv.x() * static_cast<float>(s.atlas_width) / scale, uv.y() * static_cast<float>(s.atlas_height) / scale};
}

Vec3f nearest(const CompressedSlf& s, int l, const Vec2f& uv, const TexelRadiance& texel) {
    const auto& lv = s.levels[static_cast<std::size_t>(l)];
    const Vec2f q = level_coord(s, l, uv);
    const int x = std::clamp(static_cast<int>(std::floor(q.x())), 0, lv.width - 1);
    const int y = std::clamp(static_cast<int>(std::floor(q.y())), 0, lv.height - 1);
    return texel(l, x, y);
}

Vec3f bilinear(const CompressedSlf& s, int l, const Vec2f& uv, const TexelRadiance& texel) {
    const auto& lv = s.levels[static_cast<std::size_t>(l)];
    const Vec2f q = level_coord(s, l, uv) - Vec2f(0.5f, 0.5f);
    const float qx0 = std::floor(q.x()), qy0 = std::floor(q.y());
    const float fx = q.x() - qx0, fy = q.y() - qy0;
    const int ix = static_cast<int>(qx0), iy = static_cast<int>(qy0);
    const int ax = std::clamp(ix, 0, lv.width - 1), bx = std::clamp(ix + 1, 0, lv.width - 1);
    const int ay = std::clamp(iy, 0, lv.height - 1), by = std::clamp(iy + 1, 0, lv.height - 1);
    return (1 - fx) * (1 - fy) * texel(l, ax, ay) + fx * (1 - fy) * texel(l, bx, ay) + (1 - fx) * fy * texel(l, ax, by) +
           fx * fy * texel(l, bx, by);
}

}  // namespace

Vec3f filter_radiance(const CompressedSlf& s, const Vec2f& uv, float lambda, SpatialFilter filter, const TexelRadiance& texel) {
    const int levels = static_cast<int>(s.levels.size());
    switch (filter) {
    case SpatialFilter::Nearest: return nearest(s, static_cast<int>(std::floor(lambda + 0.5f)), uv, texel);
    case SpatialFilter::Bilinear: return bilinear(s, static_cast<int>(std::floor(lambda + 0.5f)), uv, texel);
    case SpatialFilter::Trilinear: {
        const int l0 = static_cast<int>(std::floor(lambda));
        const int l1 = std::min(l0 + 1, levels - 1);
        const float t = lambda - static_cast<float>(l0);
        Vec3f r = bilinear(s, l0, uv, texel);
        if (t > 0) r = r * (1 - t) + bilinear(s, l1, uv, texel) * t;
        return r;
    }
    }
    return Vec3f::Zero();
}

Vec3f filter_radiance(const CompressedSlf& s, const Vec2f& uv, float lambda, const Vec2f& pm, SpatialFilter filter) {
    return filter_radiance(s, uv, lambda, filter, [&](int l, int x, int y) { return reconstruct_texel(s, l, x, y, pm); });
}

Vec3f texel_space_radiance(const CompressedSlf& s, const TexelGeometry& g, const Vec3f& eye, int l, int x, int y) {
    const auto& o = g.packing.origin[static_cast<std::size_t>(l)];
    const int px = o[0] + x, py = o[1] + y;
    if (!g.defined(px, py)) return Vec3f::Zero();
    const Vec3f d = g.frame_at(px, py).to_local((eye - g.position_at(px, py)).normalized());
    return reconstruct_texel(s, l, x, y, parabolic::map_from_direction(d));
}

float level_of_detail(const Vec2f& duv_dx, const Vec2f& duv_dy, int aw, int ah, float bias, int levels) {
    const Vec2f dx(duv_dx.x() * static_cast<float>(aw), duv_dx.y() * static_cast<float>(ah));
    const Vec2f dy(duv_dy.x() * static_cast<float>(aw), duv_dy.y() * static_cast<float>(ah));
    const float rho2 = std::max({dx.squaredNorm(), dy.squaredNorm(), kMinLodRho2});
    return std::clamp(0.5f * std::log2(rho2) + bias, 0.0f, static_cast<float>(levels - 1));
}

RgbaImage render_reference_with(const Mesh& mesh, const Camera& camera, int width, int height,
                                const std::function<Vec3f(const ShadePoint&)>& shade) {
    SLF_CHECK(mesh.has_uvs() && mesh.normals.size() == mesh.positions.size() && mesh.tangents.size() == mesh.positions.size(),
              "mesh not prepared for rendering");
    const Mat4f vp = camera.view_projection(static_cast<float>(width) / static_cast<float>(height));
    struct ScreenVertex {
        float x, y, z, inv_w;
        bool ok;
    };
    std::vector<ScreenVertex> sv(mesh.positions.size());
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
        const Eigen::Vector4f c = vp * mesh.positions[i].homogeneous();
        const bool ok = c.w() > camera.near_plane * 0.5f;
        const float iw = ok ? 1.0f / c.w() : 0.0f;
        sv[i] = {(c.x() * iw + 1.0f) * 0.5f * static_cast<float>(width), (c.y() * iw + 1.0f) * 0.5f * static_cast<float>(height),
                 c.z() * iw, iw, ok};
    }
    // Visibility: triangle index and screen-space barycentrics per pixel (GL rows: bottom up).
    const std::size_t npix = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    std::vector<float> depth(npix, std::numeric_limits<float>::infinity());
    std::vector<std::int32_t> tri_of(npix, -1);
    for (std::size_t ti = 0; ti < mesh.triangles.size(); ++ti) {
        const auto& tri = mesh.triangles[ti];
        const ScreenVertex &a = sv[tri[0]], &b = sv[tri[1]], &c = sv[tri[2]];
        if (!a.ok || !b.ok || !c.ok) continue;
        const float area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        if (std::abs(area) < 1e-12f) continue;
        const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x, b.x, c.x}))));
        const int x1 = std::min(width - 1, static_cast<int>(std::ceil(std::max({a.x, b.x, c.x}))));
        const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y, b.y, c.y}))));
        const int y1 = std::min(height - 1, static_cast<int>(std::ceil(std::max({a.y, b.y, c.y}))));
        for (int py = y0; py <= y1; ++py)
            for (int px = x0; px <= x1; ++px) {
                const float x = static_cast<float>(px) + 0.5f, y = static_cast<float>(py) + 0.5f;
                const float w0 = ((b.x - x) * (c.y - y) - (b.y - y) * (c.x - x)) / area;
                const float w1 = ((c.x - x) * (a.y - y) - (c.y - y) * (a.x - x)) / area;
                const float w2 = 1.0f - w0 - w1;
                if (w0 < 0 || w1 < 0 || w2 < 0) continue;
                const float z = w0 * a.z + w1 * b.z + w2 * c.z;
                if (z < -1.0f || z > 1.0f) continue;
                const std::size_t p = static_cast<std::size_t>(py) * static_cast<std::size_t>(width) + static_cast<std::size_t>(px);
                if (z < depth[p]) depth[p] = z, tri_of[p] = static_cast<std::int32_t>(ti);
            }
    }
    RgbaImage out;
    out.width = width;
    out.height = height;
    out.has_alpha = true;
    out.rgba.assign(npix * 4, 0.0f);
    parallel_for(static_cast<std::size_t>(height), 8, [&](std::size_t r0, std::size_t r1) {
        for (std::size_t py = r0; py < r1; ++py)
            for (int px = 0; px < width; ++px) {
                const std::size_t p = py * static_cast<std::size_t>(width) + static_cast<std::size_t>(px);
                if (tri_of[p] < 0) continue;
                const auto& tri = mesh.triangles[static_cast<std::size_t>(tri_of[p])];
                const ScreenVertex &a = sv[tri[0]], &b = sv[tri[1]], &c = sv[tri[2]];
                const float area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
                // Perspective-correct barycentrics at a screen point (extrapolated off the triangle
                // for the derivatives).
                auto bary = [&](float x, float y) {
                    const float w0 = ((b.x - x) * (c.y - y) - (b.y - y) * (c.x - x)) / area;
                    const float w1 = ((c.x - x) * (a.y - y) - (c.y - y) * (a.x - x)) / area;
                    const float w2 = 1.0f - w0 - w1;
                    Vec3f q(w0 * a.inv_w, w1 * b.inv_w, w2 * c.inv_w);
                    return Vec3f(q / q.sum());
                };
                auto interp2 = [&](const std::vector<Vec2f>& v, const Vec3f& w) {
                    return Vec2f(w.x() * v[tri[0]] + w.y() * v[tri[1]] + w.z() * v[tri[2]]);
                };
                auto interp3 = [&](const std::vector<Vec3f>& v, const Vec3f& w) {
                    return Vec3f(w.x() * v[tri[0]] + w.y() * v[tri[1]] + w.z() * v[tri[2]]);
                };
                const float x = static_cast<float>(px) + 0.5f, y = static_cast<float>(py) + 0.5f;
                const Vec3f w = bary(x, y);
                ShadePoint sp;
                sp.x = px;
                sp.y = height - 1 - static_cast<int>(py);
                sp.position = interp3(mesh.positions, w);
                sp.frame = Frame::from_normal_tangent(interp3(mesh.normals, w), interp3(mesh.tangents, w));
                sp.uv = interp2(mesh.uvs, w);
                sp.duv_dx = interp2(mesh.uvs, bary(x + 1.0f, y)) - sp.uv;
                sp.duv_dy = interp2(mesh.uvs, bary(x, y + 1.0f)) - sp.uv;
                sp.dir_local = sp.frame.to_local((camera.eye - sp.position).normalized());
                const Vec3f rgb = shade(sp);
                float* o =
                    &out.rgba[(static_cast<std::size_t>(sp.y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(px)) * 4];
                o[0] = rgb.x(), o[1] = rgb.y(), o[2] = rgb.z(), o[3] = 1.0f;
            }
    });
    return out;
}

std::vector<std::array<int, 2>> level_sizes_of(const CompressedSlf& slfc) {
    std::vector<std::array<int, 2>> sizes;
    for (const CompressedLevel& lv : slfc.levels) sizes.push_back({lv.width, lv.height});
    return sizes;
}

AlbedoLevels means_at_levels(const std::vector<Vec3f>& base, const std::vector<std::array<int, 2>>& level_sizes) {
    SLF_CHECK(!level_sizes.empty());
    const int w = level_sizes[0][0], h = level_sizes[0][1];
    SLF_CHECK(base.size() == static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
    AlbedoLevels out{base};
    for (std::size_t l = 1; l < level_sizes.size(); ++l) {
        const int lw = level_sizes[l][0], lh = level_sizes[l][1], s = 1 << l;
        std::vector<Vec3f> level(static_cast<std::size_t>(lw) * static_cast<std::size_t>(lh), Vec3f::Zero());
        for (int y = 0; y < lh; ++y)
            for (int x = 0; x < lw; ++x) {
                Vec3f sum = Vec3f::Zero();
                int n = 0;
                for (int yy = y * s; yy < std::min(h, (y + 1) * s); ++yy)
                    for (int xx = x * s; xx < std::min(w, (x + 1) * s); ++xx)
                        sum += base[static_cast<std::size_t>(yy) * static_cast<std::size_t>(w) + static_cast<std::size_t>(xx)], ++n;
                if (n > 0)
                    level[static_cast<std::size_t>(y) * static_cast<std::size_t>(lw) + static_cast<std::size_t>(x)] =
                        sum / static_cast<float>(n);
            }
        out.push_back(std::move(level));
    }
    return out;
}

AlbedoLevels albedo_at_levels(const AlbedoAtlas& detail, const std::vector<std::array<int, 2>>& level_sizes) {
    SLF_CHECK(!level_sizes.empty());
    return means_at_levels(albedo_at_atlas(detail, level_sizes[0][0], level_sizes[0][1]), level_sizes);
}

AlbedoLevels diffuse_at_levels(const CompressedSlf& slfc, const std::vector<Vec3f>& share) {
    SLF_CHECK(!slfc.levels.empty());
    const CompressedLevel& lv = slfc.levels[0];
    SLF_CHECK(share.size() == lv.texel_count(), "a diffuse share of {} texels for {}", share.size(), lv.texel_count());
    // Level 0 from its reconstruction; the others the means of it, as the SLF's levels are of its
    // texels (the mean of the shares times the mean radiance would not be: the diffuse radiance
    // of a level texel over a dark and a bright square is the mean of theirs).
    std::vector<Vec3f> base(lv.texel_count());
    const std::size_t dcount = slfc.direction_count();
    parallel_for(lv.texel_count(), 256, [&](std::size_t b, std::size_t e) {
        std::vector<float> values(dcount * 3);
        for (std::size_t t = b; t < e; ++t) {
            slfc.reconstruct(lv, t, values.data());
            Eigen::Vector3d mean = Eigen::Vector3d::Zero();
            for (std::size_t d = 0; d < dcount; ++d) mean += Eigen::Vector3d(values[3 * d], values[3 * d + 1], values[3 * d + 2]);
            base[t] = share[t].cwiseProduct((mean / static_cast<double>(dcount)).cast<float>().cwiseMax(0.0f));
        }
    });
    return means_at_levels(base, level_sizes_of(slfc));
}

Vec3f apply_albedo_detail(const Vec3f& radiance, const Vec3f& ratio, const Vec3f* filtered_diffuse) {
    if (!filtered_diffuse) return radiance.cwiseProduct(ratio);
    return radiance + filtered_diffuse->cwiseMin(radiance).cwiseProduct(ratio - Vec3f::Ones());
}

Vec3f albedo_ratio(const std::vector<AlbedoAtlas>& chain, const Vec3f& filtered_lo, const Vec2f& uv, const Vec2f& duv_dx,
                   const Vec2f& duv_dy) {
    return sample_albedo_footprint(chain, uv, duv_dx, duv_dy).cwiseQuotient(filtered_lo.cwiseMax(kAlbedoRatioFloor));
}

RgbaImage render_reference(const Mesh& mesh, const CompressedSlf& slfc, const Camera& camera, int width, int height,
                           const SlfDrawSettings& settings, const TexelGeometry* geometry, const std::vector<AlbedoAtlas>* albedo,
                           const AlbedoLevels* diffuse) {
    SLF_CHECK(settings.view == DebugView::Radiance, "the reference renderer draws radiance only");
    SLF_CHECK(!albedo || !albedo->empty(), "an empty albedo chain");
    const int all = static_cast<int>(slfc.levels.size());
    const int levels = settings.max_level >= 0 ? std::min(all, settings.max_level + 1) : all;
    const bool ratio = albedo && settings.albedo == AlbedoDetail::Full;
    AlbedoLevels lo;
    if (ratio) lo = albedo_at_levels(albedo->at(0), level_sizes_of(slfc));
    SLF_CHECK(!diffuse || diffuse->size() == slfc.levels.size(), "diffuse radiance of {} levels for {}", diffuse ? diffuse->size() : 0,
              slfc.levels.size());
    const TexelRadiance lo_texel = [&](int l, int x, int y) {
        const std::size_t w = static_cast<std::size_t>(slfc.levels[static_cast<std::size_t>(l)].width);
        return lo[static_cast<std::size_t>(l)][static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x)];
    };
    const TexelRadiance diffuse_texel = [&](int l, int x, int y) {
        const std::size_t w = static_cast<std::size_t>(slfc.levels[static_cast<std::size_t>(l)].width);
        return (*diffuse)[static_cast<std::size_t>(l)][static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x)];
    };
    // The SLF's filtered radiance at a pixel, its detail applied with A_lo (and the diffuse
    // radiance) filtered alike.
    auto times_ratio = [&](const ShadePoint& sp, float lambda, const Vec3f& radiance) {
        if (!ratio) return radiance;
        const Vec3f filtered_lo = filter_radiance(slfc, sp.uv, lambda, settings.filter, lo_texel);
        const Vec3f r = albedo_ratio(*albedo, filtered_lo, sp.uv, sp.duv_dx, sp.duv_dy);
        if (!diffuse) return apply_albedo_detail(radiance, r, nullptr);
        const Vec3f filtered_diffuse = filter_radiance(slfc, sp.uv, lambda, settings.filter, diffuse_texel);
        return apply_albedo_detail(radiance, r, &filtered_diffuse);
    };
    if (settings.shading == ShadingSpace::Fragment)
        return render_reference_with(mesh, camera, width, height, [&](const ShadePoint& sp) {
            const Vec2f pm = parabolic::map_from_direction(sp.dir_local);
            const float lambda = level_of_detail(sp.duv_dx, sp.duv_dy, slfc.atlas_width, slfc.atlas_height, settings.lod_bias, levels);
            return times_ratio(sp, lambda, filter_radiance(slfc, sp.uv, lambda, pm, settings.filter));
        });
    std::optional<TexelGeometry> own;
    if (!geometry) geometry = &own.emplace(compute_texel_geometry(mesh, slfc, "reference renderer"));
    return render_reference_with(mesh, camera, width, height, [&](const ShadePoint& sp) {
        const float lambda = level_of_detail(sp.duv_dx, sp.duv_dy, slfc.atlas_width, slfc.atlas_height, settings.lod_bias, levels);
        return times_ratio(sp, lambda, filter_radiance(slfc, sp.uv, lambda, settings.filter, [&](int l, int x, int y) {
                               return texel_space_radiance(slfc, *geometry, camera.eye, l, x, y);
                           }));
    });
}

}  // namespace slf
