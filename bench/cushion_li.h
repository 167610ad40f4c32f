// The bake-derived incoming SLF of the compression and swap benchmarks: cushion-box's
// cushion, Li path-traced once over the 768 hemicube directions at a low sample count, projected
// onto spherical harmonics and brought to the benchmark's atlas side, cached and reused.
//
// Baking Li at 1024^2 x 768 directions holds 9.7 GB of float and takes several minutes even at
// 1 spp, so the bake runs at kBakeSide^2 (default 512^2, SLF_BENCH_LI_BAKE overrides) and the
// projection is upsampled to the atlas: projection is linear, so interpolating SH coefficients
// is interpolating Li. Each texel of the side^2 atlas (its own validity mask, sample_atlas)
// takes the bilinear mix of the valid bake texels around its centre (weights renormalised), or
// the nearest valid bake texel within two texels. The raw bake is cached in CACHE_DIR as an SLF
// EXR, the result as a projection cache (docs/file-formats.md) keyed by a stamp file naming
// every setting.
#pragma once

#include "slf/bake/bake.h"
#include "slf/core/error.h"
#include "slf/core/files.h"
#include "slf/core/parallel.h"
#include "slf/generate/generator.h"
#include "slf/generate/projection_cache.h"
#include "slf/scene/atlas.h"
#include "slf/scene/builtin.h"
#include "slf/slf/exr_io.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace slf::bench {

inline constexpr int kCushionLiBakeSide = 512;
inline constexpr int kCushionLiSpp = 1;
inline constexpr int kCushionLiShOrder = 6;

// The projected Li of the cushion at side x side texels (SH order kCushionLiShOrder, hemicube
// directions). `info` receives how it was made and what it cost (bake seconds only when baked
// in this run).
inline ProjectedIncoming cushion_projected_li(const std::filesystem::path& cache_dir, int side, nlohmann::json& info) {
    namespace fs = std::filesystem;
    const int bake_side = std::getenv("SLF_BENCH_LI_BAKE") ? std::max(16, std::atoi(std::getenv("SLF_BENCH_LI_BAKE")))
                                                           : kCushionLiBakeSide;
    const BasisSpec basis = BasisSpec::spherical_harmonics(kCushionLiShOrder);
    const DirectionSet incoming = DirectionSet::hemicube();
    fs::create_directories(cache_dir);
    const std::string key = fmt::format("cushion-box_li_{}_from_{}_{}spp_{}_{}", side, bake_side, kCushionLiSpp, incoming.name(),
                                        basis.name());
    const std::string file_key = portable_file_name(key);
    const fs::path stamp = cache_dir / (file_key + ".stamp"), cache = cache_dir / (file_key + ".proj");
    info = {{"scene", "cushion-box"},
            {"directions", incoming.name()},
            {"basis", basis.name()},
            {"atlas", side},
            {"bake_side", bake_side},
            {"spp", kCushionLiSpp},
            {"cache", cache.string()},
            {"how", fmt::format("Li path-traced at {0}^2 x {1} directions, {2} spp, projected on {3}, upsampled to {4}^2 "
                                "in the basis (bilinear over valid texels)",
                                bake_side, incoming.size(), kCushionLiSpp, basis.name(), side)}};
    if (!fs::exists(stamp)) std::ofstream(stamp) << key << "\n";
    auto t0 = std::chrono::steady_clock::now();
    auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    if (std::optional<ProjectedIncoming> hit = read_projection_cache(cache, stamp, basis)) {
        info["cache_hit"] = true;
        info["seconds_read_cache"] = seconds();
        return std::move(*hit);
    }
    info["cache_hit"] = false;
    const Scene scene = make_cushion_box();
    ProjectedIncoming low;
    {
        // The raw bake is cached too (as `slf bake incoming cushion-box --size B --directions
        // hemicube --spp S` writes it): a cache miss of the projection does not rebake.
        const fs::path raw = cache_dir / fmt::format("cushion_li_{}_hemicube_{}spp.exr", bake_side, kCushionLiSpp);
        SurfaceLightField li;
        if (fs::exists(raw)) {
            li = read_slf_exr(raw);
            info["seconds_read_bake"] = seconds();
        } else {
            BakeOptions bo;
            bo.width = bo.height = bake_side;
            bo.directions = incoming;
            bo.spp = kCushionLiSpp;
            BakeStats stats;
            li = bake_incoming(scene, bo, &stats);
            info["seconds_bake"] = seconds();
            info["bake_rays_per_second"] = stats.rays_per_second();
            write_slf_exr(raw, li);
        }
        if (li.width() != bake_side || li.height() != bake_side || !(li.directions() == incoming))
            throw Error(raw.string(), fmt::format("cushion-box's Li at {0} x {0} over {1}", bake_side, incoming.name()),
                        fmt::format("{} x {} over {}", li.width(), li.height(), li.directions().name()));
        t0 = std::chrono::steady_clock::now();
        low = project_incoming(li, basis);
        info["seconds_project"] = seconds();
    }
    t0 = std::chrono::steady_clock::now();
    ProjectedIncoming out;
    if (side == bake_side) {
        out = std::move(low);
    } else {
        const AtlasSampling atlas = sample_atlas(scene.object.mesh, side, side, "cushion atlas");
        out.basis = low.basis;
        out.width = out.height = side;
        out.directions = low.directions;
        out.dense_size = low.dense_size;
        out.mask = atlas.valid;
        const std::size_t per_texel = 3 * low.dense_size;
        out.dense.assign(out.texel_count() * per_texel, 0.0f);
        const double scale = double(bake_side) / double(side);
        parallel_for(static_cast<std::size_t>(side), 1, [&](std::size_t y0, std::size_t y1) {
            std::vector<double> acc(per_texel);
            for (std::size_t y = y0; y < y1; ++y)
                for (int x = 0; x < side; ++x) {
                    const std::size_t t = y * static_cast<std::size_t>(side) + x;
                    if (!out.mask[t]) continue;
                    const double u = (x + 0.5) * scale - 0.5, v = (static_cast<double>(y) + 0.5) * scale - 0.5;
                    const int x0 = static_cast<int>(std::floor(u)), yb = static_cast<int>(std::floor(v));
                    const double fx = u - x0, fy = v - yb;
                    std::fill(acc.begin(), acc.end(), 0.0);
                    double wsum = 0;
                    for (int dy = 0; dy < 2; ++dy)
                        for (int dx = 0; dx < 2; ++dx) {
                            const int sx = x0 + dx, sy = yb + dy;
                            if (sx < 0 || sy < 0 || sx >= bake_side || sy >= bake_side) continue;
                            const std::size_t s = static_cast<std::size_t>(sy) * bake_side + sx;
                            if (!low.mask[s]) continue;
                            const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
                            if (w <= 0) continue;
                            wsum += w;
                            const float* src = low.dense.data() + s * per_texel;
                            for (std::size_t i = 0; i < per_texel; ++i) acc[i] += w * src[i];
                        }
                    if (wsum <= 0) {  // nearest valid bake texel within two texels
                        const int cx = static_cast<int>(std::lround(u)), cy = static_cast<int>(std::lround(v));
                        double best = 1e300;
                        std::size_t pick = SIZE_MAX;
                        for (int dy = -2; dy <= 2; ++dy)
                            for (int dx = -2; dx <= 2; ++dx) {
                                const int sx = cx + dx, sy = cy + dy;
                                if (sx < 0 || sy < 0 || sx >= bake_side || sy >= bake_side) continue;
                                const std::size_t s = static_cast<std::size_t>(sy) * bake_side + sx;
                                const double d2 = (sx - u) * (sx - u) + (sy - v) * (sy - v);
                                if (low.mask[s] && d2 < best) best = d2, pick = s;
                            }
                        if (pick == SIZE_MAX) continue;  // stays zero (no light known here)
                        const float* src = low.dense.data() + pick * per_texel;
                        for (std::size_t i = 0; i < per_texel; ++i) acc[i] = src[i];
                        wsum = 1;
                    }
                    float* dst = out.dense.data() + t * per_texel;
                    for (std::size_t i = 0; i < per_texel; ++i) dst[i] = static_cast<float>(acc[i] / wsum);
                }
        });
    }
    info["seconds_upsample"] = seconds();
    write_projection_cache(cache, out, stamp);
    return out;
}

}  // namespace slf::bench
