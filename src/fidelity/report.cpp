// The trust report (report.h): the stages, the budget by successive substitution and the files.
#include "slf/fidelity/report.h"

#include "slf/bake/bake.h"
#include "slf/compress/compressor.h"
#include "slf/compress/lossless.h"
#include "slf/compress/slfc_io.h"
#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/image.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"
#include "slf/fidelity/budget.h"
#include "slf/fidelity/colour_difference.h"
#include "slf/fidelity/eye_bake.h"
#include "slf/fidelity/metrics.h"
#include "slf/fidelity/renders.h"
#include "slf/generate/generator.h"
#include "slf/material/btf_io.h"
#include "slf/package/mesh_output.h"
#include "slf/scene/scene.h"
#include "slf/slf/exr_io.h"
#include "slf/slf/synth.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

namespace slf {

namespace fs = std::filesystem;

namespace {

constexpr double kHeatScale = 0.10;  // heat map: white = 10 % relative error

// What the options name, read and checked in the command's order (so the first error stays the
// one it has always been).
struct Inputs {
    BasisSpec basis;
    DirectionSet incoming;
    Scene scene;  // the object's one-object view
    SceneCamera camera;
    Btf btf;
    int width = 0, height = 0;
};

Inputs load_inputs(const FidelityOptions& o) {
    Inputs in;
    in.basis = BasisSpec::parse(o.basis, "--basis");
    in.incoming = DirectionSet::parse(o.incoming, "--incoming-directions");
    Scene whole = load_scene_or_builtin(o.scene);
    const std::size_t index = o.object.empty() ? 0 : whole.object_index(o.object);
    if (!whole.objects.empty() && whole.objects[index].needs_atlas)
        throw Error(whole.name, "an object with a lightmap atlas", "one without (run slf precompute or slf scene import)");
    in.scene = whole.for_object(index);
    if (in.scene.cameras.empty()) throw Error(in.scene.name, "a scene with at least one camera", "none");
    in.camera = o.camera.empty() ? in.scene.cameras.front() : in.scene.camera(o.camera);
    in.btf = read_btf_exr(o.btf);
    in.width = o.width ? o.width : in.camera.width;
    in.height = o.height ? o.height : in.camera.height;
    return in;
}

// The reference picture, twice (the noise); writes reference.exr.
struct ReferencePictures {
    RgbaImage a, b, mean;
    std::vector<std::uint8_t> first_hit;  // per pixel: the centre's primary ray hits the object
};

ReferencePictures reference_pictures(const Inputs& in, const FidelityOptions& o, const fs::path& out) {
    BakeOptions bi;
    bi.width = in.width, bi.height = in.height, bi.spp = o.spp_image, bi.seed = o.seed;
    progress_message("fidelity: path-traced reference picture (2 seeds)");
    ReferencePictures r;
    r.a = bake_image(in.scene, in.camera, in.btf, o.uv_scale, bi, nullptr, &r.first_hit);
    bi.seed = o.seed + 1;
    r.b = bake_image(in.scene, in.camera, in.btf, o.uv_scale, bi);
    r.mean = two_seed_mean(r.a, r.b);
    write_rgba_exr(out / "reference.exr", r.mean, ExrPixelType::Float);
    return r;
}

SurfaceLightField mean_of_seeds(const SurfaceLightField& a, const SurfaceLightField& b) {
    SurfaceLightField mean(a.width(), a.height(), a.directions());
    for (std::size_t t = 0; t < mean.texel_count(); ++t) mean.set_valid(t, a.valid(t));
    for (std::size_t i = 0; i < mean.value_count(); ++i) mean.data()[i] = 0.5f * (a.data()[i] + b.data()[i]);
    return mean;
}

CompressedSlf compress_with(const SurfaceLightField& lo, int clusters, int components, std::uint64_t seed) {
    CompressOptions o;
    o.fit.clusters = std::max(1, std::min<int>(clusters, static_cast<int>(lo.valid_count() / 4)));
    o.fit.components = components;
    o.fit.seed = seed;
    return compress(lo, o).compressed;
}

// The SLFs of each stage. The reference outgoing SLF and the bake towards the camera are baked
// with two seeds: their mean is the stage's SLF, their difference its noise.
struct StageSlfs {
    SurfaceLightField ref_a, ref_b, ref;  // reference outgoing (BTF, full GI)
    EyeBake eye_a, eye_b;                 // towards the camera
    SurfaceLightField naive, basis;       // generated from the incoming SLF
    CompressedSlf realtime;               // the real-time .slfc (of `basis`)
    DirectionSet views;
};

StageSlfs stage_slfs(const Inputs& in, const FidelityOptions& o) {
    StageSlfs s;
    s.views = DirectionSet::parabolic(8);
    BakeOptions bo;
    bo.width = bo.height = o.atlas, bo.spp = o.spp_bake, bo.seed = o.seed, bo.directions = s.views;
    progress_message("fidelity: reference outgoing SLF (BTF, full GI; 2 seeds)");
    s.ref_a = bake_outgoing(in.scene, in.btf, o.uv_scale, bo);
    bo.seed = o.seed + 1;
    s.ref_b = bake_outgoing(in.scene, in.btf, o.uv_scale, bo);
    s.ref = mean_of_seeds(s.ref_a, s.ref_b);
    const int eye_spp = kEyeSppFactor * o.spp_bake;
    progress_message(fmt::format("fidelity: radiance towards the camera per texel ({} spp; 2 seeds)", eye_spp));
    s.eye_a = bake_towards_eye(in.scene, in.btf, o.uv_scale, in.camera.position, o.atlas, eye_spp, o.seed);
    s.eye_b = bake_towards_eye(in.scene, in.btf, o.uv_scale, in.camera.position, o.atlas, eye_spp, o.seed + 1);
    BakeOptions bn;
    bn.width = bn.height = o.atlas, bn.spp = o.spp_bake, bn.seed = o.seed, bn.directions = in.incoming;
    progress_message("fidelity: incoming SLF");
    const SurfaceLightField li = bake_incoming(in.scene, bn);
    GenerateOptions g;
    g.uv_scale = o.uv_scale;
    s.naive = generate(li, in.btf, BasisSpec::naive(), s.views, g, nullptr, o.btf);
    s.basis = generate(li, in.btf, in.basis, s.views, g, nullptr, o.btf);
    progress_message("fidelity: compressing the real-time SLF");
    s.realtime = compress_with(s.basis, o.clusters, o.components, o.seed);
    return s;
}

// The stage images: every stage but the last drawn by the CPU reference renderer (the GLSL
// shaders' arithmetic on the CPU) from SLFs held losslessly (one cluster per texel), the last by
// the real-time renderer. Writes object.obj and realtime.slfc (the real-time render's inputs).
struct StageImages {
    RgbaImage eye_a, eye_b, eye_mean;
    // CPU renders: 0-2 the reference SLF's seeds a, b and mean on level 0; 3-5 the same through
    // the mip levels; 6 naive, 7 basis, 8 the real-time .slfc.
    std::vector<RgbaImage> cpu;
    RgbaImage realtime;  // the GPU's
    std::string renderer;
};

StageImages stage_images(const Inputs& in, const StageSlfs& s, const fs::path& out) {
    const CompressedSlf slf_ref_a = lossless_compressed(s.ref_a), slf_ref_b = lossless_compressed(s.ref_b),
                        ref_mean = lossless_compressed(s.ref), naive = lossless_compressed(s.naive),
                        basis_slfc = lossless_compressed(s.basis);
    const fs::path mesh_path = out / "object.obj";
    write_obj(mesh_path, triangle_mesh_of(in.scene.object.mesh));
    write_slfc(out / "realtime.slfc", s.realtime);
    SceneCamera pc = in.camera;
    pc.width = in.width, pc.height = in.height;
    const int w = in.width, h = in.height;
    progress_message("fidelity: stage images (CPU reference renderer)");
    StageImages im;
    const int rings = CompressOptions{}.gutter_rings;
    im.eye_a = render_texel_values_for_fidelity(mesh_path, ref_mean, s.eye_a.dilated(rings), pc, w, h);
    im.eye_b = render_texel_values_for_fidelity(mesh_path, ref_mean, s.eye_b.dilated(rings), pc, w, h);
    im.eye_mean = two_seed_mean(im.eye_a, im.eye_b);
    im.cpu = render_cpu_for_fidelity(mesh_path,
                                     {{&slf_ref_a, 0},
                                      {&slf_ref_b, 0},
                                      {&ref_mean, 0},
                                      {&slf_ref_a, -1},
                                      {&slf_ref_b, -1},
                                      {&ref_mean, -1},
                                      {&naive, -1},
                                      {&basis_slfc, -1},
                                      {&s.realtime, -1}},
                                     pc, w, h);
    progress_message("fidelity: real-time render");
    im.realtime = render_for_fidelity({{out / "realtime.slfc", mesh_path}}, pc, w, h, &im.renderer).at(0);
    return im;
}

// The noise of the two-seed means over the object's pixels (two_seed_noise(): squared sums).
struct Noise {
    double reference = 0, towards_camera = 0, outgoing_level0 = 0, outgoing_filtered = 0;
    double reference_energy = 0;  // squared_sum() of the reference
    double relative(double sq) const { return relative_rmse_of(sq, reference_energy); }
};

Noise noise_estimates(const ReferencePictures& ref, const StageImages& im, const std::vector<std::uint8_t>& mask) {
    Noise n;
    n.reference_energy = squared_sum(ref.mean, mask);
    n.reference = two_seed_noise(ref.a, ref.b, mask);
    n.towards_camera = two_seed_noise(im.eye_a, im.eye_b, mask);
    n.outgoing_level0 = two_seed_noise(im.cpu[0], im.cpu[1], mask);
    n.outgoing_filtered = two_seed_noise(im.cpu[3], im.cpu[4], mask);
    return n;
}

// Successive substitution: each row's image and the noise variance removed from its error.
std::vector<BudgetStage> budget_stages(const StageImages& im, const Noise& n, const BasisSpec& basis, const FidelityOptions& o) {
    return {
        {"S1_texels", "atlas discretisation: radiance towards the camera per texel, bilinear on level 0", &im.eye_mean, n.towards_camera},
        {"S2_directions", "direction discretisation: the reference outgoing SLF on the 8 x 8 parabolic map, level 0", &im.cpu[2],
         n.outgoing_level0},
        {"S3_filter", "spatial filtering and mip selection: the same SLF through the real-time filter and levels", &im.cpu[5],
         n.outgoing_filtered},
        {"S4_naive", "neglected self-interreflection (and the incoming bake's noise): naive generation from the incoming SLF", &im.cpu[6],
         0},
        {"S5_basis", "basis truncation: generation in " + basis.name(), &im.cpu[7], 0},
        {"S6_compression", fmt::format("compression: the local PCA {} x {} .slfc", o.clusters, o.components), &im.cpu[8], 0},
        {"S7_realtime", "real-time renderer against its CPU reference (GPU arithmetic, MSAA 4): the real-time image", &im.realtime, 0}};
}

// Everything the report's two documents say.
struct ReportContent {
    const FidelityOptions& options;
    const Inputs& inputs;
    const StageSlfs& slfs;
    const std::string& renderer;
    const Noise& noise;
    const std::vector<BudgetStage>& stages;
    const std::vector<BudgetEntry>& entries;
};

nlohmann::json report_json(const ReportContent& r) {
    const FidelityOptions& o = r.options;
    const CompressedSlf& realtime = r.slfs.realtime;
    nlohmann::json stage_json = nlohmann::json::array();
    for (size_t k = 0; k < r.stages.size(); ++k)
        stage_json.push_back({{"stage", r.stages[k].key},
                              {"title", r.stages[k].title},
                              {"metrics", metrics_json(r.entries[k].metrics)},
                              {"noise_removed_relative_rmse", r.noise.relative(r.stages[k].removed_sq)},
                              {"added_relative_rmse", r.entries[k].added_relative_rmse}});
    return {{"scene", r.inputs.scene.name},
            {"object", r.inputs.scene.object.name},
            {"camera", r.inputs.camera.name},
            {"btf", o.btf},
            {"uv_scale", o.uv_scale},
            {"image", {{"width", r.inputs.width}, {"height", r.inputs.height}, {"spp", o.spp_image}}},
            {"slf",
             {{"atlas", o.atlas},
              {"spp", o.spp_bake},
              {"spp_towards_camera", kEyeSppFactor * o.spp_bake},
              {"incoming", r.inputs.incoming.name()},
              {"views", r.slfs.views.name()},
              {"basis", r.inputs.basis.name()}}},
            {"realtime_slfc",
             {{"clusters", realtime.clusters}, {"components", realtime.components}, {"fit_relative_rms", realtime.fit_relative_rms}}},
            {"renderer", r.renderer},
            {"reference_noise_relative_rmse", r.noise.relative(r.noise.reference)},
            {"bake_noise_relative_rmse",
             {{"towards_camera", r.noise.relative(r.noise.towards_camera)},
              {"outgoing_level0", r.noise.relative(r.noise.outgoing_level0)},
              {"outgoing_filtered", r.noise.relative(r.noise.outgoing_filtered)}}},
            {"stages", stage_json},
            {"realtime_vs_reference", metrics_json(r.entries.back().metrics)},
            {"budget_rule",
             "successive substitution: each stage's share is the growth of the noise-removed relative RMSE "
             "against the reference when it is substituted in; the shares sum to the real-time image's "
             "noise-removed relative RMSE"}};
}

std::string report_markdown(const ReportContent& r) {
    const FidelityOptions& o = r.options;
    const Inputs& in = r.inputs;
    const FidelityMetrics& final_m = r.entries.back().metrics;
    const double noise_rel = r.noise.relative(r.noise.reference);
    std::string md = fmt::format("# Fidelity report: {} / {} / {}\n\n", in.scene.name, in.scene.object.name, in.camera.name);
    md += fmt::format(
        "Material `{}` (uv scale {}), {} x {} pixels. Reference: path traced, {} spp. Real-time: `slf render` "
        "of the {} x {} local PCA .slfc on {} ({}).\n\n",
        o.btf, o.uv_scale, in.width, in.height, o.spp_image, o.clusters, o.components, r.renderer, in.basis.name());
    md += "| reference (path traced) | real-time | relative error (white = 10 %) |\n|---|---|---|\n";
    md += "| ![reference](reference.png) | ![real-time](S7_realtime.png) | ![heat map](heat_realtime.png) |\n\n";
    md += fmt::format(
        "**Real-time vs reference over the object's {} pixels: relative RMSE {:.2f} % with the "
        "reference's noise removed** ({:.2f} % against the noisy reference, whose own noise is {:.2f} %), per channel "
        "{:.2f} / {:.2f} / {:.2f} %, mean ratio {:.3f} / {:.3f} / {:.3f}; Delta E (blurred CIELAB) mean {:.2f}, "
        "99th percentile {:.2f}.\n\n",
        final_m.pixels, 100 * final_m.rel_rmse_denoised, 100 * final_m.rel_rmse, 100 * noise_rel, 100 * final_m.rel_rmse_rgb.x(),
        100 * final_m.rel_rmse_rgb.y(), 100 * final_m.rel_rmse_rgb.z(), final_m.mean_ratio_rgb.x(), final_m.mean_ratio_rgb.y(),
        final_m.mean_ratio_rgb.z(), final_m.delta_e_mean, final_m.delta_e_p99);
    md += "## Error budget (successive substitution)\n\n";
    md +=
        "The reference is the mean of two path-traced pictures (seeds S and S + 1); their difference estimates its "
        "noise, whose variance is removed from every squared error (an unbiased estimate of the error against the "
        "converged picture). Each row substitutes one more approximation; its share is the growth of that "
        "noise-removed relative RMSE, so the shares add up to the real-time image's error. S1-S3 are measured on "
        "side bakes made only for this report (the real-time image does not use them), each baked with two seeds "
        "whose difference gives its noise, removed as well; the real-time pipeline's own incoming bake is one seed, "
        "so its noise stays in S4's share. A noise estimate has an uncertainty of its own (about +-1 % at the "
        "default samples when the bake's noise is several %), so small or negative shares in S1-S3 are within it. "
        "S1-S6 are drawn by the CPU reference renderer (the shaders' arithmetic; texel shading, bilinear, no MSAA) "
        "from SLFs held losslessly; S7 is `slf render`'s image.\n\n";
    md +=
        "| stage | relative RMSE (noise removed) | against the noisy reference | share | Delta E mean |\n"
        "|---|---:|---:|---:|---:|\n";
    md += fmt::format("| path-tracing noise of the reference (two-seed mean) | | {:.2f} % | (removed) | |\n", 100 * noise_rel);
    md += fmt::format(
        "| noise of the side bakes (two-seed means; removed from S1, S2, S3) | | {:.2f} / {:.2f} / {:.2f} % | "
        "(removed) | |\n",
        100 * r.noise.relative(r.noise.towards_camera), 100 * r.noise.relative(r.noise.outgoing_level0),
        100 * r.noise.relative(r.noise.outgoing_filtered));
    for (size_t k = 0; k < r.stages.size(); ++k) {
        const FidelityMetrics& m = r.entries[k].metrics;
        md += fmt::format("| {}: {} | {:.2f} % | {:.2f} % | {:+.2f} % | {:.2f} |\n", r.stages[k].key, r.stages[k].title,
                          100 * m.rel_rmse_denoised, 100 * m.rel_rmse, 100 * r.entries[k].added_relative_rmse, m.delta_e_mean);
    }
    md += fmt::format("| **sum of the shares = the real-time image's error** | | | **{:.2f} %** | |\n\n",
                      100 * final_m.rel_rmse_denoised);
    md += fmt::format(
        "The real-time .slfc's own fit error: {:.3f} % relative RMS over the SLF's values. Stage images: "
        "S1_texels.png ... S7_realtime.png (HDR: .exr); the signed difference real-time minus reference: "
        "difference.exr. A negative share means that approximation happened to cancel part of an earlier "
        "one, or (S1-S3) lies within a noise estimate's uncertainty.\n",
        100 * r.slfs.realtime.fit_relative_rms);
    return md;
}

void check_options(const FidelityOptions& o) {
    SLF_CHECK(o.atlas >= 1 && o.spp_image >= 1 && o.spp_bake >= 1 && o.width >= 0 && o.height >= 0, "fidelity: sizes and samples");
    SLF_CHECK(o.clusters >= 1 && o.components >= 0 && o.threads >= 0 && o.uv_scale > 0, "fidelity: compression and threads");
}

}  // namespace

nlohmann::json run_fidelity(const FidelityOptions& o) {
    check_options(o);
    ThreadLimit limit(o.threads);
    const fs::path out = o.output;
    const Inputs in = load_inputs(o);
    fs::create_directories(out);

    const ReferencePictures ref = reference_pictures(in, o, out);
    const StageSlfs slfs = stage_slfs(in, o);
    const StageImages images = stage_images(in, slfs, out);

    // Metrics over the object's pixels.
    const std::vector<std::uint8_t> mask = object_pixel_mask(ref.first_hit, images.realtime);
    const float ev = exposure_for_fidelity(ref.mean);
    const Image8 ref_ldr = tone_map_for_fidelity(ref.mean, ev);
    write_png(out / "reference.png", ref_ldr);
    const std::vector<Vec3d> ref_lab = blurred_lab(ref_ldr);
    const Noise noise = noise_estimates(ref, images, mask);
    const std::vector<BudgetStage> stages = budget_stages(images, noise, in.basis, o);
    const std::vector<BudgetEntry> entries = error_budget(stages, ref.mean, ref_lab, mask, ev, noise.reference);
    for (const BudgetStage& st : stages) {
        write_rgba_exr(out / (st.key + ".exr"), *st.image, ExrPixelType::Half);
        write_png(out / (st.key + ".png"), tone_map_for_fidelity(*st.image, ev));
    }
    // The difference (signed, linear) and the relative-error heat map of the real-time image.
    write_rgba_exr(out / "difference.exr", difference_image(images.realtime, ref.mean, mask), ExrPixelType::Float);
    write_png(out / "heat_realtime.png", heat_map(images.realtime, ref.mean, mask, kHeatScale));

    const ReportContent content{o, in, slfs, images.renderer, noise, stages, entries};
    const nlohmann::json report = report_json(content);
    write_file_atomic(out / "report.json", report.dump(2) + "\n");
    write_file_atomic(out / "report.md", report_markdown(content));
    return report;
}

}  // namespace slf
