// Light tracing into the atlases (slf/bake/photons.h).
#include "slf/bake/photons.h"

#include "slf/bake/random.h"
#include "slf/core/clock.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/scene/atlas.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace slf {

namespace {

// The random streams of the photon chunks: past the texels' streams (random.h).
constexpr std::uint64_t kPhotonStream = (std::uint64_t(1) << 32) + 3;
// Chunks traced between two passes that file their deposits, in chunk order.
constexpr std::size_t kChunksPerPass = 64;

using Polygon = std::vector<Vec2f>;

// Sutherland-Hodgman: the part of `p` where the coordinate `axis` is >= (sign +1) or <= (sign
// -1) `bound`.
Polygon clip(const Polygon& p, int axis, float bound, float sign) {
    Polygon out;
    const std::size_t n = p.size();
    for (std::size_t i = 0; i < n; ++i) {
        const Vec2f& a = p[i];
        const Vec2f& b = p[(i + 1) % n];
        const float da = sign * (a[axis] - bound), db = sign * (b[axis] - bound);
        if (da >= 0) out.push_back(a);
        if ((da >= 0) != (db >= 0)) out.push_back(a + (b - a) * (da / (da - db)));
    }
    return out;
}

double polygon_area(const Polygon& p) {
    double a = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const Vec2f& u = p[i];
        const Vec2f& v = p[(i + 1) % p.size()];
        a += double(u.x()) * v.y() - double(v.x()) * u.y();
    }
    return 0.5 * std::abs(a);
}

struct Deposit {
    std::uint32_t object, texel;
    Vec3f flux;
};

}  // namespace

std::vector<float> texel_areas(const Mesh& mesh, int width, int height) {
    SLF_CHECK(mesh.has_uvs() && width > 0 && height > 0);
    std::vector<double> area(static_cast<std::size_t>(width) * height, 0.0);
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
        const auto& t = mesh.triangles[f];
        std::array<Vec2f, 3> uv;  // in texel units
        for (int c = 0; c < 3; ++c) uv[c] = mesh.uvs[t[c]].cwiseProduct(Vec2f(float(width), float(height)));
        const Polygon tri(uv.begin(), uv.end());
        const double uv_area = polygon_area(tri);
        const Vec3f e1 = mesh.positions[t[1]] - mesh.positions[t[0]], e2 = mesh.positions[t[2]] - mesh.positions[t[0]];
        const double world_area = 0.5 * double(e1.cross(e2).norm());
        if (!(uv_area > 0) || !(world_area > 0)) continue;
        const double ratio = world_area / uv_area;  // world area per texel-unit area
        const int x0 = std::max(0, static_cast<int>(std::floor(std::min({uv[0].x(), uv[1].x(), uv[2].x()}))));
        const int x1 = std::min(width - 1, static_cast<int>(std::floor(std::max({uv[0].x(), uv[1].x(), uv[2].x()}))));
        const int y0 = std::max(0, static_cast<int>(std::floor(std::min({uv[0].y(), uv[1].y(), uv[2].y()}))));
        const int y1 = std::min(height - 1, static_cast<int>(std::floor(std::max({uv[0].y(), uv[1].y(), uv[2].y()}))));
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                Polygon p = clip(tri, 0, float(x), 1);
                p = clip(p, 0, float(x + 1), -1);
                p = clip(p, 1, float(y), 1);
                p = clip(p, 1, float(y + 1), -1);
                if (p.size() >= 3) area[static_cast<std::size_t>(y) * width + x] += polygon_area(p) * ratio;
            }
    }
    return std::vector<float>(area.begin(), area.end());
}

PhotonIrradiance trace_photon_irradiance(const Scene& scene, const std::vector<int>& sides, const PhotonOptions& options) {
    const double t0 = steady_seconds();
    const std::size_t n_objects = scene.objects.empty() ? 1 : scene.objects.size();
    SLF_CHECK(sides.size() == n_objects, "{} atlas sides for {} objects", sides.size(), n_objects);
    // Geometry 0 is object 0, geometry k (1 <= k < n) object k: Scene::for_object(0) lists the
    // other SLF objects first among the surfaces, in order.
    const Scene s = scene.objects.empty() ? scene : scene.for_object(0);
    PathTracerOptions po;
    po.max_depth = options.max_depth;
    po.object_material = s.object.material;
    po.object_emits = true;
    const PathTracer tracer(s, po);

    struct Target {
        const Mesh* mesh;
        int side;
        std::vector<float> inverse_area;  // 1 / A_t of the valid texels, 0 elsewhere
    };
    std::vector<Target> targets(n_objects);
    for (std::size_t k = 0; k < n_objects; ++k) {
        const Mesh& mesh = k == 0 ? s.object.mesh : s.surfaces[k - 1].mesh;
        const AtlasSampling atlas = sample_atlas(mesh, sides[k], sides[k], scene.name + ": photon atlas");
        const std::vector<float> area = texel_areas(mesh, sides[k], sides[k]);
        targets[k] = {&mesh, sides[k], std::vector<float>(area.size(), 0.0f)};
        for (std::size_t t = 0; t < area.size(); ++t)
            if (atlas.valid[t] && area[t] > 0) targets[k].inverse_area[t] = 1.0f / area[t];
    }

    PhotonIrradiance result;
    std::vector<std::vector<double>> sum(n_objects);
    for (std::size_t k = 0; k < n_objects; ++k) sum[k].assign(3 * targets[k].inverse_area.size(), 0.0);
    const std::uint64_t chunks = (options.photons + kPhotonChunk - 1) / kPhotonChunk;
    std::vector<std::vector<Deposit>> deposits(kChunksPerPass);
    std::vector<RayCount> counts(kChunksPerPass);
    for (std::uint64_t first = 0; first < chunks; first += kChunksPerPass) {
        const std::size_t pass = static_cast<std::size_t>(std::min<std::uint64_t>(kChunksPerPass, chunks - first));
        parallel_for(pass, 1, [&](std::size_t b, std::size_t e) {
            for (std::size_t i = b; i < e; ++i) {
                const std::uint64_t c = first + i;
                const std::uint64_t n = std::min(kPhotonChunk, options.photons - c * kPhotonChunk);
                Pcg32 rng(stream_key(options.seed, c, kPhotonStream));
                deposits[i].clear();
                counts[i] = RayCount{};
                tracer.trace_photons(n, rng, counts[i], [&](unsigned geom, unsigned prim, float u, float v, const Vec3f& flux) {
                    if (geom >= n_objects) return;
                    const Target& tg = targets[geom];
                    const auto& tri = tg.mesh->triangles[prim];
                    const Vec2f uv = (1 - u - v) * tg.mesh->uvs[tri[0]] + u * tg.mesh->uvs[tri[1]] + v * tg.mesh->uvs[tri[2]];
                    const int x = std::clamp(static_cast<int>(std::floor(uv.x() * float(tg.side))), 0, tg.side - 1);
                    const int y = std::clamp(static_cast<int>(std::floor(uv.y() * float(tg.side))), 0, tg.side - 1);
                    const auto t = static_cast<std::uint32_t>(y * tg.side + x);
                    if (tg.inverse_area[t] > 0) deposits[i].push_back({geom, t, flux});
                });
            }
        });
        for (std::size_t i = 0; i < pass; ++i) {  // in chunk order: the sums do not depend on the threads
            for (const Deposit& d : deposits[i]) {
                double* p = &sum[d.object][3 * std::size_t(d.texel)];
                for (int c = 0; c < 3; ++c) p[c] += d.flux[c];
            }
            result.deposits += deposits[i].size();
            result.rays.rays += counts[i].rays, result.rays.shadow_rays += counts[i].shadow_rays, result.rays.paths += counts[i].paths;
        }
    }
    result.photons = options.photons;
    result.objects.resize(n_objects);
    const double inv_n = options.photons > 0 ? 1.0 / double(options.photons) : 0.0;
    for (std::size_t k = 0; k < n_objects; ++k) {
        const std::vector<float>& inv_a = targets[k].inverse_area;
        result.objects[k].assign(inv_a.size(), Vec3f::Zero());
        for (std::size_t t = 0; t < inv_a.size(); ++t)
            for (int c = 0; c < 3; ++c) result.objects[k][t][c] = static_cast<float>(sum[k][3 * t + c] * inv_n * inv_a[t]);
    }
    result.seconds = steady_seconds() - t0;
    return result;
}

}  // namespace slf
