// Shared by the whole-scene benchmarks (bench_room, bench_large): a scene package drawn two ways
// -- every object with its SLF material (texel shading, trilinear; the draw list of
// render/package_scene.h, as `slf render` draws it) and every object with the plain
// diffuse-texture baseline (its level-0 radiance towards the normal, trilinear mip-mapped: the
// same filter), the same meshes, emitters, back-face culling and target -- and the frame time of
// each, pipelined (no glFinish between frames: `frames` over wall time after `warmup`), in
// alternating pairs whose ratios give the median (the shared machine's speed drifts by tens of
// per cent within a minute).
#pragma once

#include "bench_util.h"

#include "slf/render/package_scene.h"
#include "slf/render/slf_material.h"

#include <epoxy/gl.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace slf::bench {

inline constexpr int kFrameWarmup = 3, kFrameCount = 20;

// Wall time per frame of `frames` frames of `draws` issued back to back, one glFinish at the end.
inline double frame_ms(OffscreenRenderer& r, const std::vector<OffscreenRenderer::Draw>& draws, const Camera& cam,
                       int warmup = kFrameWarmup, int frames = kFrameCount) {
    for (int i = 0; i < warmup; ++i) r.render(draws, cam);
    glFinish();
    const double t0 = now_seconds();
    for (int i = 0; i < frames; ++i) r.render(draws, cam);
    glFinish();
    return (now_seconds() - t0) * 1e3 / frames;
}

// A package uploaded for both variants. Needs a current GL context.
struct PackageFrames {
    PackageScene scene;                                     // the manifest and meshes (the .slfc data released by the upload)
    PackageDraws slf;                                       // SLF materials, trilinear
    std::vector<std::unique_ptr<DiffuseMaterial>> diffuse;  // one per object
    std::vector<OffscreenRenderer::Draw> diffuse_draws;     // slf.draws with the objects' materials replaced
    std::uint64_t diffuse_bytes = 0;                        // the baseline's textures (RGBA16F mip chains)

    explicit PackageFrames(const std::filesystem::path& package) : scene(load_package_scene(package)) {
        std::vector<RgbaImage> baseline;
        for (const CompressedSlf& c : scene.slfcs) baseline.push_back(normal_view_texture(c));
        SlfDrawSettings settings;
        settings.filter = SpatialFilter::Trilinear;  // the baseline's filter: like with like
        slf = upload_package_scene(scene, settings);
        diffuse_draws = slf.draws;
        for (std::size_t i = 0, object = 0; i < scene.parts.size(); ++i) {
            if (scene.parts[i].kind != PackageScene::Kind::Object) continue;
            const RgbaImage& b = baseline[object++];
            diffuse.push_back(std::make_unique<DiffuseMaterial>(b));
            // Its RGBA16F mip chain (DiffuseMaterial's storage).
            for (int w = b.width, h = b.height;; w = std::max(1, w / 2), h = std::max(1, h / 2)) {
                diffuse_bytes += std::uint64_t(w) * std::uint64_t(h) * 8;
                if (w == 1 && h == 1) break;
            }
            diffuse_draws[i].material = diffuse.back().get();
        }
    }
};

// Medians over alternating runs of several variants, each timed by its own function.
struct PairedTimes {
    std::vector<std::vector<double>> ms;      // [variant][pair]
    std::vector<std::vector<double>> ratios;  // [variant][pair]: against variant 0
    double median_ms(std::size_t v) const { return median(ms[v]); }
    double median_ratio(std::size_t v) const { return median(ratios[v]); }
};

inline PairedTimes paired_times(int pairs, const std::vector<std::function<double()>>& variants) {
    PairedTimes t;
    t.ms.resize(variants.size());
    t.ratios.resize(variants.size());
    for (int p = 0; p < pairs; ++p)
        for (std::size_t v = 0; v < variants.size(); ++v) {
            t.ms[v].push_back(variants[v]());
            t.ratios[v].push_back(t.ms[v].back() / t.ms[0].back());
        }
    return t;
}

}  // namespace slf::bench
