// Albedo detail atlases (slf/scene/albedo_atlas.h).
#include "slf/scene/albedo_atlas.h"

#include "slf/core/colour.h"
#include "slf/core/error.h"
#include "slf/core/image.h"
#include "slf/core/parallel.h"
#include "slf/scene/texture.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace slf {

namespace {

constexpr int kFillRings = 8;  // rings filled around the charts at detail resolution

}  // namespace

Vec3f AlbedoAtlas::texel(int x, int y) const {
    const auto& lut = srgb8_to_linear_table();
    const std::uint8_t* p = &srgb_rgb[(static_cast<std::size_t>(y) * static_cast<std::size_t>(side) + static_cast<std::size_t>(x)) * 3];
    return Vec3f(lut[p[0]], lut[p[1]], lut[p[2]]);
}

int albedo_atlas_side(const Mesh& mesh, const MaterialTexture& texture, int atlas_side, int max_side) {
    SLF_CHECK(atlas_side > 0 && mesh.uvs.size() == mesh.positions.size() && mesh.material_uvs.size() == mesh.positions.size());
    SLF_CHECK(max_side >= 1 && max_side <= kMaxAlbedoAtlasSide, "albedo detail side cap {}", max_side);
    double texture_area = 0, atlas_area = 0;
    for (const auto& t : mesh.triangles) {
        auto area = [&](const std::vector<Vec2f>& uv) {
            const Vec2f a = uv[t[1]] - uv[t[0]], b = uv[t[2]] - uv[t[0]];
            return 0.5 * std::abs(double(a.x()) * b.y() - double(a.y()) * b.x());
        };
        texture_area += area(mesh.material_uvs);
        atlas_area += area(mesh.uvs);
    }
    const double scale = std::abs(double(texture.transform.scale.x()) * texture.transform.scale.y());
    const double texels = texture_area * scale * texture.image->width() * texture.image->height();
    const double wanted = atlas_area > 0 ? std::sqrt(texels / atlas_area) : 0;
    const int cap = std::max(max_side, atlas_side);
    int side = atlas_side;
    while (side < wanted && side * 2 <= cap) side *= 2;
    return side;
}

AlbedoAtlas rasterise_albedo_atlas(const Mesh& mesh, const MaterialTexture& texture, int side) {
    SLF_CHECK(side > 0 && mesh.uvs.size() == mesh.positions.size() && mesh.material_uvs.size() == mesh.positions.size());
    const std::size_t n = static_cast<std::size_t>(side) * static_cast<std::size_t>(side);
    std::vector<Vec3f> linear(n, Vec3f::Zero());
    std::vector<std::uint8_t> covered(n, 0);
    const float s = static_cast<float>(side);
    // Triangles in order; a texel centre is the first triangle's that covers it (the atlas's charts
    // do not overlap). Rows in parallel: each row's texels written by one thread.
    parallel_for(static_cast<std::size_t>(side), 16, [&](std::size_t y0, std::size_t y1) {
        for (const auto& t : mesh.triangles) {
            const Vec2f a = mesh.uvs[t[0]] * s, b = mesh.uvs[t[1]] * s, c = mesh.uvs[t[2]] * s;
            const float det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
            if (!(std::abs(det) > 1e-12f)) continue;
            const float lo_y = std::min({a.y(), b.y(), c.y()}), hi_y = std::max({a.y(), b.y(), c.y()});
            const int ya = std::max(static_cast<int>(y0), static_cast<int>(std::floor(lo_y - 0.5f)));
            const int yb = std::min(static_cast<int>(y1) - 1, static_cast<int>(std::ceil(hi_y - 0.5f)));
            if (ya > yb) continue;
            const float lo_x = std::min({a.x(), b.x(), c.x()}), hi_x = std::max({a.x(), b.x(), c.x()});
            const int xa = std::max(0, static_cast<int>(std::floor(lo_x - 0.5f)));
            const int xb = std::min(side - 1, static_cast<int>(std::ceil(hi_x - 0.5f)));
            for (int y = ya; y <= yb; ++y)
                for (int x = xa; x <= xb; ++x) {
                    const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(side) + static_cast<std::size_t>(x);
                    if (covered[i]) continue;
                    const Vec2f p(static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
                    const float w1 = ((p.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (p.y() - a.y())) / det;
                    const float w2 = ((b.x() - a.x()) * (p.y() - a.y()) - (p.x() - a.x()) * (b.y() - a.y())) / det;
                    const float w0 = 1 - w1 - w2;
                    constexpr float kTol = 1e-4f;
                    if (w0 < -kTol || w1 < -kTol || w2 < -kTol) continue;
                    const Vec2f uv = w0 * mesh.material_uvs[t[0]] + w1 * mesh.material_uvs[t[1]] + w2 * mesh.material_uvs[t[2]];
                    linear[i] = texture.evaluate(uv);
                    covered[i] = 1;
                }
        }
    });
    // Fill outside the charts, ring by ring: each new texel the mean of its covered 8-neighbours.
    std::vector<std::uint8_t> next = covered;
    for (int ring = 0; ring < kFillRings; ++ring) {
        bool any = false;
        for (int y = 0; y < side; ++y)
            for (int x = 0; x < side; ++x) {
                const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(side) + static_cast<std::size_t>(x);
                if (covered[i]) continue;
                Vec3f sum = Vec3f::Zero();
                int k = 0;
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        const int xx = x + dx, yy = y + dy;
                        if (xx < 0 || yy < 0 || xx >= side || yy >= side) continue;
                        const std::size_t j = static_cast<std::size_t>(yy) * static_cast<std::size_t>(side) +
                                              static_cast<std::size_t>(xx);
                        if (covered[j]) sum += linear[j], ++k;
                    }
                if (k > 0) linear[i] = sum / static_cast<float>(k), next[i] = 1, any = true;
            }
        covered = next;
        if (!any) break;
    }
    AlbedoAtlas out;
    out.side = side;
    out.srgb_rgb.resize(n * 3);
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t ch = 0; ch < 3; ++ch) out.srgb_rgb[3 * i + ch] = encode_srgb8(linear[i][static_cast<Eigen::Index>(ch)]);
    return out;
}

std::vector<Vec3f> albedo_at_atlas(const AlbedoAtlas& atlas, int width, int height) {
    SLF_CHECK(width > 0 && height > 0 && atlas.side % width == 0 && atlas.side % height == 0);
    const int bx = atlas.side / width, by = atlas.side / height;
    std::vector<Vec3f> out(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
    const float inv = 1.0f / static_cast<float>(bx * by);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            Vec3f sum = Vec3f::Zero();
            for (int j = 0; j < by; ++j)
                for (int i = 0; i < bx; ++i) sum += atlas.texel(x * bx + i, y * by + j);
            out[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)] = sum * inv;
        }
    return out;
}

Vec3f sample_linear_rgb(const std::vector<Vec3f>& image, int width, int height, const Vec2f& uv) {
    const float x = uv.x() * static_cast<float>(width) - 0.5f, y = uv.y() * static_cast<float>(height) - 0.5f;
    const float fx = std::floor(x), fy = std::floor(y), ax = x - fx, ay = y - fy;
    const int x0 = std::clamp(static_cast<int>(fx), 0, width - 1), x1 = std::clamp(static_cast<int>(fx) + 1, 0, width - 1);
    const int y0 = std::clamp(static_cast<int>(fy), 0, height - 1), y1 = std::clamp(static_cast<int>(fy) + 1, 0, height - 1);
    auto at = [&](int xx, int yy) {
        return image[static_cast<std::size_t>(yy) * static_cast<std::size_t>(width) + static_cast<std::size_t>(xx)];
    };
    return (1 - ay) * ((1 - ax) * at(x0, y0) + ax * at(x1, y0)) + ay * ((1 - ax) * at(x0, y1) + ax * at(x1, y1));
}

Vec3f sample_albedo(const AlbedoAtlas& atlas, const Vec2f& uv) {
    const int n = atlas.side;
    const float x = uv.x() * static_cast<float>(n) - 0.5f, y = uv.y() * static_cast<float>(n) - 0.5f;
    const float fx = std::floor(x), fy = std::floor(y), ax = x - fx, ay = y - fy;
    const int x0 = std::clamp(static_cast<int>(fx), 0, n - 1), x1 = std::clamp(static_cast<int>(fx) + 1, 0, n - 1);
    const int y0 = std::clamp(static_cast<int>(fy), 0, n - 1), y1 = std::clamp(static_cast<int>(fy) + 1, 0, n - 1);
    return (1 - ay) * ((1 - ax) * atlas.texel(x0, y0) + ax * atlas.texel(x1, y0)) +
           ay * ((1 - ax) * atlas.texel(x0, y1) + ax * atlas.texel(x1, y1));
}

std::vector<AlbedoAtlas> albedo_mip_chain(const AlbedoAtlas& atlas) {
    SLF_CHECK(!atlas.empty());
    std::vector<AlbedoAtlas> chain{atlas};
    while (chain.back().side > 1) {
        const AlbedoAtlas& fine = chain.back();
        AlbedoAtlas coarse;
        coarse.side = std::max(1, fine.side / 2);
        coarse.srgb_rgb.resize(static_cast<std::size_t>(coarse.side) * static_cast<std::size_t>(coarse.side) * 3);
        for (int y = 0; y < coarse.side; ++y)
            for (int x = 0; x < coarse.side; ++x) {
                Vec3f sum = Vec3f::Zero();
                int k = 0;
                for (int j = 0; j < 2; ++j)
                    for (int i = 0; i < 2; ++i) {
                        const int xx = std::min(fine.side - 1, 2 * x + i), yy = std::min(fine.side - 1, 2 * y + j);
                        sum += fine.texel(xx, yy), ++k;
                    }
                sum /= static_cast<float>(k);
                std::uint8_t* p =
                    &coarse.srgb_rgb[(static_cast<std::size_t>(y) * static_cast<std::size_t>(coarse.side) + static_cast<std::size_t>(x)) *
                                     3];
                for (int ch = 0; ch < 3; ++ch) p[ch] = encode_srgb8(sum[ch]);
            }
        chain.push_back(std::move(coarse));
    }
    return chain;
}

Vec3f sample_albedo_trilinear(const std::vector<AlbedoAtlas>& chain, const Vec2f& uv, float lambda, float min_lod) {
    SLF_CHECK(!chain.empty());
    const float top = static_cast<float>(chain.size() - 1);
    lambda = std::clamp(lambda, std::min(min_lod, top), top);
    const int l0 = static_cast<int>(std::floor(lambda));
    const int l1 = std::min(l0 + 1, static_cast<int>(chain.size()) - 1);
    const float t = lambda - static_cast<float>(l0);
    Vec3f a = sample_albedo(chain[static_cast<std::size_t>(l0)], uv);
    if (t > 0) a = a * (1 - t) + sample_albedo(chain[static_cast<std::size_t>(l1)], uv) * t;
    return a;
}

Vec3f sample_albedo_footprint(const std::vector<AlbedoAtlas>& chain, const Vec2f& uv, const Vec2f& duv_dx, const Vec2f& duv_dy) {
    SLF_CHECK(!chain.empty());
    const float side = static_cast<float>(chain[0].side);
    const float lx = (duv_dx * side).squaredNorm(), ly = (duv_dy * side).squaredNorm();
    const Vec2f major = lx >= ly ? duv_dx : duv_dy;
    const float major_len = std::sqrt(std::max(lx, ly)), minor_len = std::sqrt(std::min(lx, ly));
    constexpr float kTaps = static_cast<float>(kAlbedoTaps);
    const float lambda = std::log2(std::max(std::max(minor_len, major_len / kTaps), 1e-10f));
    Vec3f sum = Vec3f::Zero();
    for (int i = 0; i < kAlbedoTaps; ++i)
        sum += sample_albedo_trilinear(chain, uv + major * ((static_cast<float>(i) + 0.5f) / kTaps - 0.5f), lambda);
    return sum / kTaps;
}

std::size_t albedo_chain_gpu_bytes(const std::vector<AlbedoAtlas>& chain) {
    std::size_t bytes = 0;
    for (const AlbedoAtlas& a : chain) bytes += a.gpu_bytes();
    return bytes;
}

void write_albedo_png(const std::filesystem::path& path, const AlbedoAtlas& atlas) {
    Image8 img(atlas.side, atlas.side);
    for (int y = 0; y < atlas.side; ++y)
        for (int x = 0; x < atlas.side; ++x) {
            const std::uint8_t* p =
                &atlas.srgb_rgb[(static_cast<std::size_t>(y) * static_cast<std::size_t>(atlas.side) + static_cast<std::size_t>(x)) * 3];
            img.at(x, y) = Rgb8{p[0], p[1], p[2]};
        }
    write_png(path, img);
}

AlbedoAtlas read_albedo_png(const std::filesystem::path& path) {
    const TextureImage img = load_texture_image(path, ColourSpace::Srgb, "albedo detail atlas");
    if (img.width() != img.height())
        throw Error(path.string(), "a square albedo detail atlas", fmt::format("{} x {}", img.width(), img.height()));
    AlbedoAtlas a;
    a.side = img.width();
    const std::size_t n = static_cast<std::size_t>(a.side) * static_cast<std::size_t>(a.side);
    a.srgb_rgb.resize(n * 3);
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t ch = 0; ch < 3; ++ch) a.srgb_rgb[3 * i + ch] = img.rgba()[4 * i + ch];
    return a;
}

}  // namespace slf
