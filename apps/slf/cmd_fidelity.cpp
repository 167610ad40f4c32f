// slf fidelity SCENE --btf M.btf.exr --camera NAME -o report/: the trust report. How far is the
// real-time image of the compressed SLF from a converged path-traced picture of the same camera,
// and which stage of the pipeline the difference comes from -- each stage measured by successive
// substitution: the images S1..S7 each add one approximation to the previous one, and every
// stage's share is the growth of the relative RMSE (over the object's pixels, the reference's
// noise variance removed) against the reference when it is substituted in, so the shares add up
// exactly to the final image's error (a telescoping sum):
//   reference  path-traced picture with the BTF on the object (mean of seeds S, S + 1; their
//              difference is its noise)
//   S1  per atlas texel the radiance towards the camera (a bake of the one direction each texel
//       is seen from), bilinear on level 0: the atlas discretisation
//   S2  the reference outgoing SLF (path-traced, full GI incl. self-interreflection) on the
//       8 x 8 parabolic map, level 0: + direction discretisation
//   S3  the same SLF through the real-time filter and mip levels: + spatial filtering and mips
//       (S1-S3 are side bakes of two seeds each: their noise is estimated and removed too)
//   S4  naive generation from the baked incoming SLF: + neglected self-interreflection (and
//       the incoming bake's noise: the real-time pipeline's own bake, one seed)
//   S5  generation in the chosen basis (default sh:6): + basis truncation
//   S6  the local PCA .slfc of S5's SLF (C x K): + compression
//   S7  `slf render` of that .slfc (GPU; MSAA 4): + the real-time renderer against its CPU
//       reference -- the real-time image
// S1..S6 are drawn by the CPU reference renderer (render/reference_renderer.h: the shaders'
// arithmetic, texel shading, bilinear) from SLFs held losslessly (compress/lossless.h).
//
// The perceptual metric is a FLIP-like difference of the tone-mapped pictures: the mean and 99th
// percentile of CIE76 Delta E between the CIELAB values of the two 8-bit sRGB images after a 3 x 3
// binomial blur (a crude stand-in for the eye's contrast sensitivity, as S-CIELAB and FLIP filter
// before comparing colours; X. Zhang and B. Wandell 1996, "A spatial extension of CIELAB";
// P. Andersson et al. 2020, "FLIP: A Difference Evaluator for Alternating Images").
#include "command.h"
#include "fidelity.h"

#include "slf/bake/bake.h"
#include "slf/bake/path_tracer.h"
#include "slf/bake/random.h"
#include "slf/compress/compressor.h"
#include "slf/compress/lossless.h"
#include "slf/compress/metrics.h"
#include "slf/compress/slfc_io.h"
#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"
#include "slf/generate/generator.h"
#include "slf/material/btf_io.h"
#include "slf/package/mesh_output.h"
#include "slf/scene/atlas.h"
#include "slf/scene/scene.h"
#include "slf/slf/synth.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

namespace slf::app {

namespace fs = std::filesystem;

PackageCamera scene_camera(const std::string& scene_name, const std::string& name) {
    const Scene scene = load_scene_or_builtin(scene_name);
    const Camera& c = scene.camera(name);
    return {c.name, c.position, c.look_at, c.up, c.fov_deg, c.width, c.height};
}

namespace {

// Samples per texel of the bake towards the camera, per sample of the SLF bakes: it traces one
// direction per texel where they trace 64, so 16 x the samples cost a quarter of their rays.
constexpr int kEyeSppFactor = 16;

// Per atlas texel, the radiance leaving it towards the camera's eye: the outgoing bake with the
// one direction the camera sees each texel from, where the SLF interpolates an 8 x 8 map. Traced
// as bake_outgoing() traces the BTF (the same carrier material, stochastic bilinear BTF texels).
struct EyeBake {
    int side = 0;
    std::vector<Vec3f> radiance;
    std::vector<std::uint8_t> valid;
    // The values with the compressor's gutter dilation (dilate_level: rings of the
    // 8-neighbourhood), so that bilinear filtering at chart edges reads what it reads in an .slfc.
    std::vector<Vec3f> dilated(int rings) const {
        CompressedLevel level;  // each texel its own "cluster": dilation copies the index
        level.width = level.height = side;
        level.cluster.resize(radiance.size());
        std::iota(level.cluster.begin(), level.cluster.end(), 0u);
        level.valid = valid;
        dilate_level(level, 0, rings);
        std::vector<Vec3f> v(radiance.size());
        for (size_t t = 0; t < v.size(); ++t) v[t] = radiance[level.cluster[t]];
        return v;
    }
};

EyeBake bake_towards_eye(const Scene& scene, const Btf& btf, float uv_scale, const Vec3f& eye, int side, int spp, std::uint64_t seed) {
    const AtlasSampling atlas = sample_atlas(scene.object.mesh, side, side, scene.name + ": object");
    PathTracerOptions po;
    po.object_material = scene.object.material;
    po.object_material.emission = Vec3f::Zero();
    po.object_material.mirror = 0;
    po.object_btf = &btf;
    po.btf_uv_scale = uv_scale;
    const PathTracer tracer(scene, po);
    EyeBake e;
    e.side = side;
    e.radiance.assign(static_cast<size_t>(side) * side, Vec3f::Zero());
    e.valid = atlas.valid;
    constexpr std::uint64_t kStream = 0x657965;  // "eye": streams apart from the SLF bakes'
    parallel_for(static_cast<size_t>(side), 1, [&](size_t y0, size_t y1) {
        RayCount rc;
        for (size_t y = y0; y < y1; ++y)
            for (int x = 0; x < side; ++x) {
                const size_t t = y * static_cast<size_t>(side) + static_cast<size_t>(x);
                if (!atlas.valid[t]) continue;
                const AtlasTexel& texel = atlas.texels[t];
                Vec3f local = texel.frame.to_local((eye - texel.position).normalized());
                local.z() = std::max(local.z(), 1e-3f);  // seen from below: not drawn (masked)
                const Vec3f wo = texel.frame.to_world(local.normalized());
                const float u = uv_scale * (static_cast<float>(x) + 0.5f) / static_cast<float>(side);
                const float v = uv_scale * (static_cast<float>(y) + 0.5f) / static_cast<float>(side);
                Pcg32 rng(stream_key(seed, t, kStream));
                Vec3f sum = Vec3f::Zero();
                for (int s = 0; s < spp; ++s) {
                    const float xi_u = rng.next(), xi_v = rng.next();
                    sum += tracer.outgoing(texel, btf.texel_at_stochastic(u, v, xi_u, xi_v), wo, rng, rc);
                }
                e.radiance[t] = sum / static_cast<float>(spp);
            }
    });
    return e;
}

struct Metrics {
    double rel_rmse = 0;
    // With the reference's noise variance removed: sqrt(max(0, rmse^2 - sigma^2)) / rms(reference),
    // sigma^2 the per-pixel variance of the two-seed mean (|a - b|^2 / 4): an unbiased estimate of
    // the squared error against the converged picture.
    double rel_rmse_denoised = 0;
    Vec3d rel_rmse_rgb = Vec3d::Zero(), mean_ratio_rgb = Vec3d::Zero();
    double delta_e_mean = 0, delta_e_p99 = 0;
    std::size_t pixels = 0;
};

// The object's pixels: first hit of the reference's pixel centre is the object, in its 4-
// neighbourhood too (edges mix object and background differently in the two renderers), and
// fully covered in the real-time render.
std::vector<std::uint8_t> object_mask(const std::vector<std::uint8_t>& first_hit, const RgbaImage& render) {
    const int w = render.width, h = render.height;
    std::vector<std::uint8_t> m(static_cast<size_t>(w) * h, 0);
    auto ref_alpha = [&](int x, int y) { return first_hit[static_cast<size_t>(y) * w + x] ? 1.0f : 0.0f; };
    for (int y = 1; y + 1 < h; ++y)
        for (int x = 1; x + 1 < w; ++x) {
            const size_t i = static_cast<size_t>(y) * w + x;
            const bool inside = ref_alpha(x, y) > 0.5f && ref_alpha(x - 1, y) > 0.5f && ref_alpha(x + 1, y) > 0.5f &&
                                ref_alpha(x, y - 1) > 0.5f && ref_alpha(x, y + 1) > 0.5f;
            m[i] = inside && render.rgba[i * 4 + 3] > 0.999f ? 1 : 0;
        }
    return m;
}

Vec3d srgb_to_lab(const Rgb8& c) {
    auto lin = [](std::uint8_t v) {
        const double s = v / 255.0;
        return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
    };
    const double r = lin(c.r), g = lin(c.g), b = lin(c.b);
    const double x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047, y = 0.2126 * r + 0.7152 * g + 0.0722 * b,
                 z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
    auto f = [](double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116; };
    return {116 * f(y) - 16, 500 * (f(x) - f(y)), 200 * (f(y) - f(z))};
}

// CIELAB of an 8-bit image after a 3 x 3 binomial blur (per channel of Lab).
std::vector<Vec3d> blurred_lab(const Image8& img) {
    const int w = img.width(), h = img.height();
    std::vector<Vec3d> lab(static_cast<size_t>(w) * h), out(lab.size());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) lab[static_cast<size_t>(y) * w + x] = srgb_to_lab(img.at(x, y));
    const double k[3] = {0.25, 0.5, 0.25};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            Vec3d s = Vec3d::Zero();
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const int xx = std::clamp(x + dx, 0, w - 1), yy = std::clamp(y + dy, 0, h - 1);
                    s += k[dx + 1] * k[dy + 1] * lab[static_cast<size_t>(yy) * w + xx];
                }
            out[static_cast<size_t>(y) * w + x] = s;
        }
    return out;
}

// `ref_lab`: blurred_lab() of the tone-mapped reference (the same for every comparison).
Metrics compare(const RgbaImage& a, const RgbaImage& ref, const std::vector<Vec3d>& ref_lab, const std::vector<std::uint8_t>& mask,
                float ev, double noise_sq_sum) {
    Metrics m;
    Vec3d diff2 = Vec3d::Zero(), ref2 = Vec3d::Zero(), sum_a = Vec3d::Zero(), sum_r = Vec3d::Zero();
    for (size_t i = 0; i < mask.size(); ++i) {
        if (!mask[i]) continue;
        ++m.pixels;
        for (int c = 0; c < 3; ++c) {
            const double va = a.rgba[i * 4 + static_cast<size_t>(c)], vr = ref.rgba[i * 4 + static_cast<size_t>(c)];
            diff2[c] += (va - vr) * (va - vr);
            ref2[c] += vr * vr;
            sum_a[c] += va;
            sum_r[c] += vr;
        }
    }
    if (m.pixels == 0) return m;
    m.rel_rmse = std::sqrt(diff2.sum() / std::max(ref2.sum(), 1e-30));
    m.rel_rmse_denoised = std::sqrt(std::max(0.0, diff2.sum() - noise_sq_sum) / std::max(ref2.sum(), 1e-30));
    for (int c = 0; c < 3; ++c) {
        m.rel_rmse_rgb[c] = std::sqrt(diff2[c] / std::max(ref2[c], 1e-30));
        m.mean_ratio_rgb[c] = sum_a[c] / std::max(sum_r[c], 1e-30);
    }
    const std::vector<Vec3d> la = blurred_lab(tone_map_for_fidelity(a, ev));
    std::vector<double> de;
    for (size_t i = 0; i < mask.size(); ++i)
        if (mask[i]) de.push_back((la[i] - ref_lab[i]).norm());
    double sum = 0;
    for (double d : de) sum += d;
    m.delta_e_mean = sum / static_cast<double>(de.size());
    std::sort(de.begin(), de.end());
    m.delta_e_p99 = de[std::min(de.size() - 1, static_cast<size_t>(0.99 * static_cast<double>(de.size())))];
    return m;
}

nlohmann::json metrics_json(const Metrics& m) {
    return {{"relative_rmse", m.rel_rmse},
            {"relative_rmse_noise_removed", m.rel_rmse_denoised},
            {"relative_rmse_rgb", {m.rel_rmse_rgb.x(), m.rel_rmse_rgb.y(), m.rel_rmse_rgb.z()}},
            {"mean_ratio_rgb", {m.mean_ratio_rgb.x(), m.mean_ratio_rgb.y(), m.mean_ratio_rgb.z()}},
            {"delta_e_mean", m.delta_e_mean},
            {"delta_e_p99", m.delta_e_p99},
            {"pixels", m.pixels}};
}

// |a - r| / r on luminance as a heat map (0 .. `scale` relative error), black off the object.
Image8 heat_map(const RgbaImage& a, const RgbaImage& r, const std::vector<std::uint8_t>& mask, double scale) {
    Image8 img(r.width, r.height);
    for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x) {
            const size_t i = static_cast<size_t>(y) * r.width + x;
            if (!mask[i]) continue;
            auto lum = [&](const RgbaImage& im) {
                return 0.2126 * im.rgba[i * 4] + 0.7152 * im.rgba[i * 4 + 1] + 0.0722 * im.rgba[i * 4 + 2];
            };
            const double lr = lum(r), e = std::abs(lum(a) - lr) / std::max(lr, 1e-6);
            img.at(x, y) = heat_colour(static_cast<float>(std::min(1.0, e / scale)));
        }
    return img;
}

CompressedSlf compress_with(const SurfaceLightField& lo, int clusters, int components, std::uint64_t seed) {
    CompressOptions o;
    o.fit.clusters = std::max(1, std::min<int>(clusters, static_cast<int>(lo.valid_count() / 4)));
    o.fit.components = components;
    o.fit.seed = seed;
    return compress(lo, o).compressed;
}

}  // namespace

std::function<int()> setup_fidelity(CLI::App& sub) {
    struct Options {
        std::string scene, btf, camera, output, object, basis = "sh:6", incoming = "hemicube:8";
        float uv_scale = 1;
        int atlas = 64, spp_image = 512, spp_bake = 32, width = 0, height = 0, clusters = 128, components = 4, threads = 0;
        std::uint64_t seed = 1;
        bool json = false;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("SCENE", o->scene, "Scene file (.json) or built-in: cushion-box, sphere-box, ...")->required();
    sub.add_option("--btf", o->btf, "The object's material (.btf.exr)")->required();
    sub.add_option("--uv-scale", o->uv_scale, "BTF tile repetitions across the atlas")->check(CLI::Range(1e-3f, 1e4f))->capture_default_str();
    sub.add_option("--camera", o->camera, "Scene camera (default: the first)");
    sub.add_option("--object", o->object, "Whole scenes: the object (default: the first)");
    sub.add_option("-o,--output", o->output, "Report folder (report.md, report.json, images)")->required();
    sub.add_option("--atlas", o->atlas, "Atlas side of the SLFs in texels")->check(CLI::Range(8, 2048))->capture_default_str();
    sub.add_option("--spp-image", o->spp_image, "Samples per pixel of the path-traced reference picture")
        ->check(CLI::Range(1, 1 << 20))->capture_default_str();
    sub.add_option("--spp", o->spp_bake, "Samples per texel and direction of the SLF bakes")->check(CLI::Range(1, 1 << 20))->capture_default_str();
    sub.add_option("--incoming-directions", o->incoming, "Direction set of the incoming SLF")->capture_default_str();
    sub.add_option("--basis", o->basis, "Generation basis of the real-time SLF (sh:N, wavelet:K, naive)")->capture_default_str();
    sub.add_option("--clusters", o->clusters, "Local PCA clusters of the real-time .slfc")->check(CLI::Range(1, 1 << 16))->capture_default_str();
    sub.add_option("--components", o->components, "Local PCA components")->check(CLI::Range(0, 16))->capture_default_str();
    sub.add_option("--width", o->width, "Image width (default: the camera's)")->check(CLI::Range(8, 16384));
    sub.add_option("--height", o->height, "Image height (default: the camera's)")->check(CLI::Range(8, 16384));
    sub.add_option("--seed", o->seed, "Random seed (the noise estimate uses seed + 1)");
    sub.add_option("--threads", o->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 4096));
    sub.add_flag("--json", o->json, "Print report.json to stdout");
    return [o] {
        ThreadLimit limit(o->threads);
        const fs::path out = o->output;
        const BasisSpec basis = BasisSpec::parse(o->basis, "--basis");
        const DirectionSet incoming = DirectionSet::parse(o->incoming, "--incoming-directions");
        Scene whole = load_scene_or_builtin(o->scene);
        const std::size_t index = o->object.empty() ? 0 : whole.object_index(o->object);
        if (!whole.objects.empty() && whole.objects[index].needs_atlas)
            throw Error(whole.name, "an object with a lightmap atlas", "one without (run slf precompute or slf scene import)");
        const Scene scene = whole.for_object(index);
        if (scene.cameras.empty()) throw Error(scene.name, "a scene with at least one camera", "none");
        const Camera& cam = o->camera.empty() ? scene.cameras.front() : scene.camera(o->camera);
        const Btf btf = read_btf_exr(o->btf);
        const int width = o->width ? o->width : cam.width, height = o->height ? o->height : cam.height;
        fs::create_directories(out);

        // The reference picture, twice (the noise).
        BakeOptions bi;
        bi.width = width, bi.height = height, bi.spp = o->spp_image, bi.seed = o->seed;
        progress_message("fidelity: path-traced reference picture (2 seeds)");
        std::vector<std::uint8_t> first_hit;
        const RgbaImage ref_a = bake_image(scene, cam, btf, o->uv_scale, bi, nullptr, &first_hit);
        bi.seed = o->seed + 1;
        const RgbaImage ref_b = bake_image(scene, cam, btf, o->uv_scale, bi);
        RgbaImage ref = ref_a;  // the reference: the mean of the two seeds
        for (size_t i = 0; i < ref.rgba.size(); ++i)
            if (i % 4 != 3) ref.rgba[i] = 0.5f * (ref_a.rgba[i] + ref_b.rgba[i]);
        write_rgba_exr(out / "reference.exr", ref, ExrPixelType::Float);

        // The SLFs of each stage. The reference outgoing SLF is baked with two seeds: their mean is
        // the stage's SLF, their difference its noise.
        const DirectionSet views = DirectionSet::parabolic(8);
        BakeOptions bo;
        bo.width = bo.height = o->atlas, bo.spp = o->spp_bake, bo.seed = o->seed, bo.directions = views;
        progress_message("fidelity: reference outgoing SLF (BTF, full GI; 2 seeds)");
        const SurfaceLightField lo_ref_a = bake_outgoing(scene, btf, o->uv_scale, bo);
        bo.seed = o->seed + 1;
        const SurfaceLightField lo_ref_b = bake_outgoing(scene, btf, o->uv_scale, bo);
        SurfaceLightField lo_ref(lo_ref_a.width(), lo_ref_a.height(), lo_ref_a.directions());
        for (std::size_t t = 0; t < lo_ref.texel_count(); ++t) lo_ref.set_valid(t, lo_ref_a.valid(t));
        for (std::size_t i = 0; i < lo_ref.value_count(); ++i) lo_ref.data()[i] = 0.5f * (lo_ref_a.data()[i] + lo_ref_b.data()[i]);
        progress_message(fmt::format("fidelity: radiance towards the camera per texel ({} spp; 2 seeds)", kEyeSppFactor * o->spp_bake));
        const EyeBake eye_a = bake_towards_eye(scene, btf, o->uv_scale, cam.position, o->atlas, kEyeSppFactor * o->spp_bake, o->seed);
        const EyeBake eye_b = bake_towards_eye(scene, btf, o->uv_scale, cam.position, o->atlas, kEyeSppFactor * o->spp_bake, o->seed + 1);
        BakeOptions bn;
        bn.width = bn.height = o->atlas, bn.spp = o->spp_bake, bn.seed = o->seed, bn.directions = incoming;
        progress_message("fidelity: incoming SLF");
        const SurfaceLightField li = bake_incoming(scene, bn);
        GenerateOptions g;
        g.uv_scale = o->uv_scale;
        const SurfaceLightField lo_naive = generate(li, btf, BasisSpec::naive(), views, g, nullptr, o->btf);
        const SurfaceLightField lo_basis = generate(li, btf, basis, views, g, nullptr, o->btf);
        progress_message("fidelity: compressing the real-time SLF");
        const CompressedSlf realtime = compress_with(lo_basis, o->clusters, o->components, o->seed);

        // The stage images: every stage but the last drawn by the CPU reference renderer (the
        // GLSL shaders' arithmetic on the CPU, render/reference_renderer.h) from SLFs held
        // losslessly (compress/lossless.h: one cluster per texel), the last by `slf render`.
        const CompressedSlf slf_ref_a = lossless_compressed(lo_ref_a), slf_ref_b = lossless_compressed(lo_ref_b),
                            ref_mean = lossless_compressed(lo_ref), naive = lossless_compressed(lo_naive),
                            basis_slfc = lossless_compressed(lo_basis);
        const fs::path mesh_path = out / "object.obj";
        write_obj(mesh_path, triangle_mesh_of(scene.object.mesh));
        write_slfc(out / "realtime.slfc", realtime);
        const PackageCamera pc{cam.name, cam.position, cam.look_at, cam.up, cam.fov_deg, width, height};
        progress_message("fidelity: stage images (CPU reference renderer)");
        const RgbaImage e_a = render_texel_values_for_fidelity(mesh_path, ref_mean, eye_a.dilated(CompressOptions{}.gutter_rings), pc, width, height);
        const RgbaImage e_b = render_texel_values_for_fidelity(mesh_path, ref_mean, eye_b.dilated(CompressOptions{}.gutter_rings), pc, width, height);
        RgbaImage e_mean = e_a;
        for (size_t i = 0; i < e_mean.rgba.size(); ++i) e_mean.rgba[i] = 0.5f * (e_a.rgba[i] + e_b.rgba[i]);
        const std::vector<RgbaImage> cpu = render_cpu_for_fidelity(
            mesh_path,
            {{&slf_ref_a, 0}, {&slf_ref_b, 0}, {&ref_mean, 0}, {&slf_ref_a, -1}, {&slf_ref_b, -1}, {&ref_mean, -1}, {&naive, -1},
             {&basis_slfc, -1}, {&realtime, -1}},
            pc, width, height);
        progress_message("fidelity: real-time render");
        std::string renderer;
        const std::vector<RgbaImage> gpu = render_for_fidelity({{out / "realtime.slfc", mesh_path}}, pc, width, height, &renderer);

        // Metrics over the object's pixels.
        const std::vector<std::uint8_t> mask = object_mask(first_hit, gpu.back());
        const float ev = exposure_for_fidelity(ref);
        const Image8 ref_ldr = tone_map_for_fidelity(ref, ev);
        write_png(out / "reference.png", ref_ldr);
        const std::vector<Vec3d> ref_lab = blurred_lab(ref_ldr);
        // A two-seed mean's noise: |a - b|^2 / 4 summed over the object's pixels is its variance;
        // relative to the reference's energy, its square root is the noise RMSE.
        auto noise_of = [&](const RgbaImage& a, const RgbaImage& b) {
            double sq = 0;
            for (size_t i = 0; i < mask.size(); ++i)
                if (mask[i])
                    for (int c = 0; c < 3; ++c) {
                        const double d = a.rgba[i * 4 + static_cast<size_t>(c)] - b.rgba[i * 4 + static_cast<size_t>(c)];
                        sq += d * d / 4;
                    }
            return sq;
        };
        double ref_sq = 0;
        for (size_t i = 0; i < mask.size(); ++i)
            if (mask[i])
                for (int c = 0; c < 3; ++c) ref_sq += double(ref.rgba[i * 4 + static_cast<size_t>(c)]) * ref.rgba[i * 4 + static_cast<size_t>(c)];
        const double noise_sq = noise_of(ref_a, ref_b), eye_noise_sq = noise_of(e_a, e_b), bake_noise_sq = noise_of(cpu[0], cpu[1]),
                     filtered_bake_noise_sq = noise_of(cpu[3], cpu[4]);
        auto relative = [&](double sq) { return std::sqrt(sq / std::max(ref_sq, 1e-30)); };
        const double noise_rel = relative(noise_sq);

        // Successive substitution: each row's image and the noise variance removed from its error.
        struct Stage {
            std::string key, title;
            const RgbaImage* image;
            double removed_sq;  // noise variance removed besides the reference's
        };
        const std::vector<Stage> stages = {
            {"S1_texels", "atlas discretisation: radiance towards the camera per texel, bilinear on level 0", &e_mean, eye_noise_sq},
            {"S2_directions", "direction discretisation: the reference outgoing SLF on the 8 x 8 parabolic map, level 0", &cpu[2],
             bake_noise_sq},
            {"S3_filter", "spatial filtering and mip selection: the same SLF through the real-time filter and levels", &cpu[5],
             filtered_bake_noise_sq},
            {"S4_naive", "neglected self-interreflection (and the incoming bake's noise): naive generation from the incoming SLF",
             &cpu[6], 0},
            {"S5_basis", "basis truncation: generation in " + basis.name(), &cpu[7], 0},
            {"S6_compression", fmt::format("compression: the local PCA {} x {} .slfc", o->clusters, o->components), &cpu[8], 0},
            {"S7_realtime", "real-time renderer against its CPU reference (GPU arithmetic, MSAA 4): the real-time image", &gpu[0], 0}};
        nlohmann::json stage_json = nlohmann::json::array();
        double previous = 0;
        std::vector<Metrics> ms;
        for (const Stage& st : stages) {
            const Metrics m = compare(*st.image, ref, ref_lab, mask, ev, noise_sq + st.removed_sq);
            ms.push_back(m);
            write_rgba_exr(out / (st.key + ".exr"), *st.image, ExrPixelType::Half);
            write_png(out / (st.key + ".png"), tone_map_for_fidelity(*st.image, ev));
            stage_json.push_back({{"stage", st.key},
                                  {"title", st.title},
                                  {"metrics", metrics_json(m)},
                                  {"noise_removed_relative_rmse", relative(st.removed_sq)},
                                  {"added_relative_rmse", m.rel_rmse_denoised - previous}});
            previous = m.rel_rmse_denoised;
        }
        const Metrics& final_m = ms.back();
        const RgbaImage& realtime_image = gpu[0];
        // The difference (signed, linear) and the relative-error heat map of the real-time image.
        RgbaImage diff = ref;
        for (size_t i = 0; i < mask.size(); ++i)
            for (int c = 0; c < 4; ++c)
                diff.rgba[i * 4 + static_cast<size_t>(c)] =
                    c == 3 ? float(mask[i]) : mask[i] ? realtime_image.rgba[i * 4 + static_cast<size_t>(c)] - ref.rgba[i * 4 + static_cast<size_t>(c)] : 0.0f;
        write_rgba_exr(out / "difference.exr", diff, ExrPixelType::Float);
        constexpr double kHeatScale = 0.10;  // white = 10 % relative error
        write_png(out / "heat_realtime.png", heat_map(realtime_image, ref, mask, kHeatScale));

        nlohmann::json report = {
            {"scene", scene.name}, {"object", scene.object.name}, {"camera", cam.name}, {"btf", o->btf}, {"uv_scale", o->uv_scale},
            {"image", {{"width", width}, {"height", height}, {"spp", o->spp_image}}},
            {"slf", {{"atlas", o->atlas}, {"spp", o->spp_bake}, {"spp_towards_camera", kEyeSppFactor * o->spp_bake},
                     {"incoming", incoming.name()}, {"views", views.name()}, {"basis", basis.name()}}},
            {"realtime_slfc", {{"clusters", realtime.clusters}, {"components", realtime.components},
                               {"fit_relative_rms", realtime.fit_relative_rms}}},
            {"renderer", renderer},
            {"reference_noise_relative_rmse", noise_rel},
            {"bake_noise_relative_rmse", {{"towards_camera", relative(eye_noise_sq)}, {"outgoing_level0", relative(bake_noise_sq)},
                                          {"outgoing_filtered", relative(filtered_bake_noise_sq)}}},
            {"stages", stage_json},
            {"realtime_vs_reference", metrics_json(final_m)},
            {"budget_rule", "successive substitution: each stage's share is the growth of the noise-removed relative RMSE "
                            "against the reference when it is substituted in; the shares sum to the real-time image's "
                            "noise-removed relative RMSE"}};
        write_file_atomic(out / "report.json", report.dump(2) + "\n");

        std::string md = fmt::format("# Fidelity report: {} / {} / {}\n\n", scene.name, scene.object.name, cam.name);
        md += fmt::format("Material `{}` (uv scale {}), {} x {} pixels. Reference: path traced, {} spp. Real-time: `slf render` "
                          "of the {} x {} local PCA .slfc on {} ({}).\n\n",
                          o->btf, o->uv_scale, width, height, o->spp_image, o->clusters, o->components, renderer, basis.name());
        md += "| reference (path traced) | real-time | relative error (white = 10 %) |\n|---|---|---|\n";
        md += "| ![reference](reference.png) | ![real-time](S7_realtime.png) | ![heat map](heat_realtime.png) |\n\n";
        md += fmt::format("**Real-time vs reference over the object's {} pixels: relative RMSE {:.2f} % with the "
                          "reference's noise removed** ({:.2f} % against the noisy reference, whose own noise is {:.2f} %), per channel "
                          "{:.2f} / {:.2f} / {:.2f} %, mean ratio {:.3f} / {:.3f} / {:.3f}; Delta E (blurred CIELAB) mean {:.2f}, "
                          "99th percentile {:.2f}.\n\n",
                          final_m.pixels, 100 * final_m.rel_rmse_denoised, 100 * final_m.rel_rmse, 100 * noise_rel, 100 * final_m.rel_rmse_rgb.x(), 100 * final_m.rel_rmse_rgb.y(),
                          100 * final_m.rel_rmse_rgb.z(), final_m.mean_ratio_rgb.x(), final_m.mean_ratio_rgb.y(),
                          final_m.mean_ratio_rgb.z(), final_m.delta_e_mean, final_m.delta_e_p99);
        md += "## Error budget (successive substitution)\n\n";
        md += "The reference is the mean of two path-traced pictures (seeds S and S + 1); their difference estimates its "
              "noise, whose variance is removed from every squared error (an unbiased estimate of the error against the "
              "converged picture). Each row substitutes one more approximation; its share is the growth of that "
              "noise-removed relative RMSE, so the shares add up to the real-time image's error. S1-S3 are measured on "
              "side bakes made only for this report (the real-time image does not use them), each baked with two seeds "
              "whose difference gives its noise, removed as well; the real-time pipeline's own incoming bake is one seed, "
              "so its noise stays in S4's share. A noise estimate has an uncertainty of its own (about +-1 % at the "
              "default samples when the bake's noise is several %), so small or negative shares in S1-S3 are within it. "
              "S1-S6 are drawn by the CPU reference renderer (the shaders' arithmetic; texel shading, bilinear, no MSAA) "
              "from SLFs held losslessly; S7 is `slf render`'s image.\n\n";
        md += "| stage | relative RMSE (noise removed) | against the noisy reference | share | Delta E mean |\n"
              "|---|---:|---:|---:|---:|\n";
        md += fmt::format("| path-tracing noise of the reference (two-seed mean) | | {:.2f} % | (removed) | |\n", 100 * noise_rel);
        md += fmt::format("| noise of the side bakes (two-seed means; removed from S1, S2, S3) | | {:.2f} / {:.2f} / {:.2f} % | "
                          "(removed) | |\n",
                          100 * relative(eye_noise_sq), 100 * relative(bake_noise_sq), 100 * relative(filtered_bake_noise_sq));
        previous = 0;
        for (size_t k = 0; k < stages.size(); ++k) {
            md += fmt::format("| {}: {} | {:.2f} % | {:.2f} % | {:+.2f} % | {:.2f} |\n", stages[k].key, stages[k].title,
                              100 * ms[k].rel_rmse_denoised, 100 * ms[k].rel_rmse, 100 * (ms[k].rel_rmse_denoised - previous),
                              ms[k].delta_e_mean);
            previous = ms[k].rel_rmse_denoised;
        }
        md += fmt::format("| **sum of the shares = the real-time image's error** | | | **{:.2f} %** | |\n\n",
                          100 * final_m.rel_rmse_denoised);
        md += fmt::format("The real-time .slfc's own fit error: {:.3f} % relative RMS over the SLF's values. Stage images: "
                          "S1_texels.png ... S7_realtime.png (HDR: .exr); the signed difference real-time minus reference: "
                          "difference.exr. A negative share means that approximation happened to cancel part of an earlier "
                          "one, or (S1-S3) lies within a noise estimate's uncertainty.\n",
                          100 * realtime.fit_relative_rms);
        write_file_atomic(out / "report.md", md);
        if (o->json) print(report.dump(2) + "\n");
        else if (!global_options().quiet)
            print(fmt::format("{}: real-time vs reference relative RMSE {:.2f} % (noise removed; {:.2f} % against the noisy "
                              "reference) over {} pixels\n",
                              (out / "report.md").string(), 100 * final_m.rel_rmse_denoised, 100 * final_m.rel_rmse, final_m.pixels));
        return 0;
    };
}

}  // namespace slf::app
