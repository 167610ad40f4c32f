// The whole-frame trust report (frame_report.h).
#include "slf/fidelity/frame_report.h"

#include "slf/bake/bake.h"
#include "slf/bake/path_tracer.h"
#include "slf/compress/metrics.h"
#include "slf/core/atomic_file.h"
#include "slf/core/clock.h"
#include "slf/core/error.h"
#include "slf/core/hash.h"
#include "slf/core/image.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"
#include "slf/fidelity/frame_metrics.h"
#include "slf/fidelity/metrics.h"
#include "slf/material/btf_io.h"
#include "slf/package_format/manifest.h"
#include "slf/render/gl_context.h"
#include "slf/render/offscreen_renderer.h"
#include "slf/render/package_scene.h"
#include "slf/scene/builtin.h"
#include "slf/scene/scene.h"
#include "slf/slf/exr_io.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

namespace slf {

namespace fs = std::filesystem;

namespace {

constexpr std::uint32_t kOtherId = 0xffffffffu;
constexpr const char* kOtherName = "(surfaces, emitters, background)";

// The package, its camera and the scene the reference path-traces, checked before any work.
struct FrameInputs {
    PackageManifest manifest;
    Scene scene;  // the source scene, objects as in the manifest
    SceneCamera camera;
    std::size_t reference_object = 0;  // the object that wears its BTF in the reference (if any)
    std::vector<std::string> notes;    // what the reference approximates
};

[[noreturn]] void not_a_package(const std::string& input) {
    bool is_scene = false;
    try {
        (void)load_scene_or_builtin(input);
        is_scene = true;
    } catch (const Error&) {
    }
    if (is_scene)
        throw Error(input,
                    "a scene package (the whole-frame report compares a precomputed package; run `slf precompute " + input +
                        " -o ROOM.slfscene` first, or give --btf for the one-object report)",
                    "a scene, not a package");
    throw Error(input, "a scene package (a folder written by slf precompute, holding scene.json)",
                fs::exists(input) ? "no scene.json in it" : "no such folder");
}

Scene source_scene(const PackageManifest& m) {
    const fs::path package_parent = fs::absolute(m.folder).parent_path();
    std::vector<std::string> tried = {m.source};
    const auto names = builtin_scene_names();
    const bool builtin = std::find(names.begin(), names.end(), m.source) != names.end();
    if (!builtin && !fs::path(m.source).is_absolute() && !fs::exists(m.source)) {
        const fs::path alt = package_parent / m.source;
        tried.push_back(alt.string());
        if (fs::exists(alt)) return load_scene(alt);
    }
    if (builtin || fs::exists(m.source)) return load_scene_or_builtin(m.source);
    throw Error((m.folder / kManifestName).string() + ": source",
                "the scene the package was precomputed from (the reference path-traces it)",
                fmt::format("none at {}", fmt::join(tried, " or ")));
}

FrameInputs load_frame_inputs(const FrameFidelityOptions& o) {
    if (!is_scene_package(o.package)) not_a_package(o.package);
    FrameInputs in;
    in.manifest = read_package(o.package);
    const PackageManifest& m = in.manifest;
    std::vector<std::string> names;
    for (const SceneCamera& c : m.cameras) names.push_back(c.name);
    const std::string listed = names.empty() ? std::string("it has none") : fmt::format("{}", fmt::join(names, ", "));
    if (o.camera.empty()) throw Error("--camera", fmt::format("a camera of the package ({})", listed), "none");
    const std::string wanted = o.camera.rfind("scene:", 0) == 0 ? o.camera.substr(6) : o.camera;
    const auto cam = std::find_if(m.cameras.begin(), m.cameras.end(), [&](const SceneCamera& c) { return c.name == wanted; });
    if (cam == m.cameras.end()) throw Error("--camera", fmt::format("a camera of the package ({})", listed), "'" + o.camera + "'");
    in.camera = *cam;
    if (o.width) in.camera.width = o.width;
    if (o.height) in.camera.height = o.height;

    in.scene = source_scene(m);
    const std::string where = (m.folder / kManifestName).string();
    if (in.scene.objects.size() != m.objects.size())
        throw Error(where, fmt::format("the {} objects of its source scene {}", in.scene.objects.size(), m.source),
                    fmt::format("{} objects (the scene changed since slf precompute?)", m.objects.size()));
    bool btf_seen = false;
    for (size_t i = 0; i < m.objects.size(); ++i) {
        SlfObject& so = in.scene.objects[i];
        if (so.surface.name != m.objects[i].name)
            throw Error(where, fmt::format("object {} named '{}' as in the source scene", i, so.surface.name),
                        "'" + m.objects[i].name + "'");
        if (so.needs_atlas) {  // the atlas slf precompute generated: the package's mesh
            so.surface.mesh = load_mesh(m.objects[i].mesh);
            so.needs_atlas = false;
        }
        so.btf = m.objects[i].btf;
        so.uv_scale = m.objects[i].uv_scale;
        if (!so.btf.empty()) {
            if (!btf_seen) {
                in.reference_object = i;
                btf_seen = true;
            } else {
                in.notes.push_back(
                    fmt::format("object '{}' wears its analytic stand-in in the reference (the path tracer carries one "
                                "BTF at a time)",
                                so.surface.name));
            }
        }
    }
    if (!in.scene.objects.empty()) in.scene.object = in.scene.objects[0].surface;
    // Paths from the camera cannot find a delta light (point, spot, directional) through a
    // perfect mirror: its caustics are missing from the reference, though light tracing
    // (slf precompute's photons) puts them in the package.
    bool mirror = false;
    for (const SlfObject& so : in.scene.objects) mirror = mirror || so.surface.material.mirror > 0;
    for (const Surface& su : in.scene.surfaces) mirror = mirror || su.material.mirror > 0;
    if (mirror && (!in.scene.point_lights.empty() || !in.scene.directional_lights.empty()))
        in.notes.push_back(
            "the point, spot and directional lights' caustics through perfect mirrors are missing (no path from the camera "
            "reaches a delta light through a mirror; the package's photons carry them, so the real-time frame is brighter "
            "where they fall)");
    return in;
}

// The two reference pictures: the scene with object `reference_object` as the bake's object.
struct Reference {
    RgbaImage a, b, mean;
    double seconds = 0;
    std::uint64_t rays = 0;
};

// What both sides of the comparison implement (and what they do not), for a designer who compares
// with another renderer.
constexpr const char* kMaterialModel =
    "Both pictures use slfkit's material model: the glTF 2.0 metallic-roughness BRDF as the importer maps it "
    "(docs/conventions.md, \"Imported scenes\"): a Lambertian diffuse lobe, a GGX lobe with height-correlated Smith "
    "visibility and Schlick's Fresnel, and a perfect-mirror fraction for polished metals. Blender's Principled BSDF uses "
    "Burley's diffuse instead of Lambert's, which makes a closed room a few per cent brighter: compare with Blender "
    "knowing that difference (measured below for this frame); slfkit bakes Lambert's.";

// The picture with Burley's diffuse against Lambert's (Blender's Principled BSDF v1 against the
// glTF BRDF), both path-traced from the same seed at spp_image / kModelSppDivisor (at least
// kModelMinSpp) so that their ratio of mean luminance is far less noisy than either picture.
constexpr int kModelSppDivisor = 16;
constexpr int kModelMinSpp = 4;
constexpr std::uint64_t kModelSeedOffset = 100;
struct ModelComparison {
    bool measured = false;
    std::string why;
    int spp = 0;
    double burley_over_lambert = 0, seconds = 0;
};

// The reference cache's key: what the pictures depend on.
std::uint64_t reference_key(const Scene& one, const SlfObject& obj, const SceneCamera& c, const FrameFidelityOptions& o) {
    std::uint64_t h = fnv1a(kFnv1aOffset, "frame-reference-1");
    const std::uint64_t d = one.digest();
    h = fnv1a(h, &d, sizeof d);
    h = fnv1a(h, obj.btf.string());
    const float cam[11] = {c.position.x(), c.position.y(), c.position.z(), c.look_at.x(), c.look_at.y(), c.look_at.z(),
                           c.up.x(),       c.up.y(),       c.up.z(),       c.fov_deg,     obj.uv_scale};
    h = fnv1a(h, cam, sizeof cam);
    const std::int64_t v[4] = {c.width, c.height, o.spp_image, static_cast<std::int64_t>(o.seed)};
    return fnv1a(h, v, sizeof v);
}

double mean_luminance(const RgbaImage& img) {
    const LuminanceImage l = luminance_of(img);
    double sum = 0;
    for (double v : l.values) sum += v;
    return l.values.empty() ? 0.0 : sum / double(l.values.size());
}

ModelComparison model_comparison(const FrameInputs& in, const FrameFidelityOptions& o) {
    ModelComparison m;
    const SlfObject& obj = in.scene.objects[in.reference_object];
    if (!obj.btf.empty()) {
        m.why = "the reference object wears a BTF, which has no diffuse lobe to swap";
        return m;
    }
    const double t0 = steady_seconds();
    const Scene one = in.scene.for_object(in.reference_object);
    BakeOptions bo;
    bo.width = in.camera.width, bo.height = in.camera.height;
    bo.spp = m.spp = std::max(kModelMinSpp, o.spp_image / kModelSppDivisor);
    bo.seed = o.seed + kModelSeedOffset;
    const fs::path cache = o.reference_cache;
    FrameFidelityOptions ko = o;
    ko.spp_image = bo.spp, ko.seed = bo.seed;
    const std::string key = cache.empty() ? std::string() : fmt::format("{:016x}", reference_key(one, obj, in.camera, ko));
    double mean[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
        bo.burley_diffuse = k == 1;
        const fs::path cached = cache.empty() ? fs::path() : cache / fmt::format("{}.{}.exr", key, k == 1 ? "burley" : "lambert");
        std::error_code ec;
        RgbaImage img;
        if (!cached.empty() && fs::is_regular_file(cached, ec)) {
            img = read_rgba_exr(cached);
        } else {
            progress_message(
                fmt::format("fidelity: {}'s diffuse, {} spp (the material model's comparison)", k == 1 ? "Burley" : "Lambert", bo.spp));
            img = bake_image(one, in.camera, obj.surface.material, bo);
            if (!cached.empty()) {
                fs::create_directories(cache, ec);
                if (!ec) write_rgba_exr(cached, img, ExrPixelType::Float);
            }
        }
        mean[k] = mean_luminance(img);
    }
    m.measured = mean[0] > 0;
    if (!m.measured) m.why = "the frame is black";
    m.burley_over_lambert = m.measured ? mean[1] / mean[0] : 0.0;
    m.seconds = steady_seconds() - t0;
    return m;
}

Reference reference_pictures(const FrameInputs& in, const FrameFidelityOptions& o) {
    const Scene one = in.scene.for_object(in.reference_object);
    const SlfObject& obj = in.scene.objects[in.reference_object];
    BakeOptions bo;
    bo.width = in.camera.width, bo.height = in.camera.height, bo.spp = o.spp_image;
    Reference r;
    const double t0 = steady_seconds();
    std::optional<Btf> btf;
    if (!obj.btf.empty()) btf = read_btf_exr(obj.btf);
    const fs::path cache = o.reference_cache;
    const std::string key = cache.empty() ? std::string() : fmt::format("{:016x}", reference_key(one, obj, in.camera, o));
    for (int k = 0; k < 2; ++k) {
        bo.seed = o.seed + static_cast<std::uint64_t>(k);
        const fs::path cached = cache.empty() ? fs::path() : cache / fmt::format("{}.seed{}.exr", key, bo.seed);
        std::error_code ec;
        RgbaImage img;
        if (!cached.empty() && fs::is_regular_file(cached, ec)) {
            progress_message(fmt::format("fidelity: path-traced reference, seed {}, from {}", bo.seed, cached.string()));
            img = read_rgba_exr(cached);
        } else {
            progress_message(fmt::format("fidelity: path-traced reference, seed {} ({} spp)", bo.seed, bo.spp));
            BakeStats stats;
            img = btf ? bake_image(one, in.camera, *btf, obj.uv_scale, bo, &stats)
                      : bake_image(one, in.camera, obj.surface.material, bo, &stats);
            r.rays += stats.rays;
            if (!cached.empty()) {
                fs::create_directories(cache, ec);
                if (ec) throw Error(cache.string(), "a writable folder for the reference cache", ec.message());
                write_rgba_exr(cached, img, ExrPixelType::Float);
            }
        }
        if (img.width != in.camera.width || img.height != in.camera.height)
            throw Error(cached.string(), fmt::format("a {} x {} reference picture", in.camera.width, in.camera.height),
                        fmt::format("{} x {}", img.width, img.height));
        (k == 0 ? r.a : r.b) = std::move(img);
    }
    r.mean = two_seed_mean(r.a, r.b);
    r.seconds = steady_seconds() - t0;
    return r;
}

// Per pixel: the object the pixel centre's primary ray hits first (kOtherId: none of them), by
// the path tracer's first hit in each object's one-object view (bake_image's primary rays).
std::vector<std::uint32_t> object_ids(const FrameInputs& in) {
    const SceneCamera& cam = in.camera;
    const int w = cam.width, h = cam.height;
    const Vec3f forward = (cam.look_at - cam.position).normalized();
    const Vec3f right = forward.cross(cam.up).normalized();
    const Vec3f up = right.cross(forward);
    const float tan_half = std::tan(radians(cam.fov_deg) / 2);
    const float aspect = static_cast<float>(w) / static_cast<float>(h);
    std::vector<std::uint32_t> ids(static_cast<size_t>(w) * h, kOtherId);
    for (size_t i = 0; i < in.scene.objects.size(); ++i) {
        const PathTracer tracer(in.scene.for_object(i));
        parallel_for(static_cast<size_t>(h), 1, [&](size_t y0, size_t y1) {
            for (size_t y = y0; y < y1; ++y)
                for (int x = 0; x < w; ++x) {
                    const float sx = (2 * (static_cast<float>(x) + 0.5f) / static_cast<float>(w) - 1) * tan_half * aspect;
                    const float sy = (1 - 2 * (static_cast<float>(y) + 0.5f) / static_cast<float>(h)) * tan_half;
                    const Vec3f dir = (forward + sx * right + sy * up).normalized();
                    if (tracer.first_hit_is_object(cam.position, dir))
                        ids[y * static_cast<size_t>(w) + static_cast<size_t>(x)] = static_cast<std::uint32_t>(i);
                }
        });
    }
    return ids;
}

// The real-time frame, as slf render ROOM.slfscene --camera NAME draws it (default draw settings).
// A package with albedo detail atlases also gives the frame without the detail (AlbedoDetail::None:
// the SLF as baked, its texels' albedo at atlas resolution) and the frame time with and without
// the detail's lookups, pipelined frames in the same context.
struct Realtime {
    RgbaImage image;
    std::optional<RgbaImage> atlas_albedo;  // without the detail; textured packages only
    std::string renderer;
    double seconds = 0;
    double ms_full = 0, ms_none = 0;          // per frame, textured packages only
    std::vector<std::uint64_t> albedo_bytes;  // per object (0: none)
};

constexpr int kTimingWarmup = 2, kTimingFrames = 8, kTimingBatches = 3;

// The supersampling factor used: o.supersample, lowered so that the large frame stays within
// kFidelitySupersampledSide pixels a side (its MSAA framebuffer within a few hundred MB).
constexpr int kFidelitySupersampledSide = 4096;
int supersample_factor(const FrameFidelityOptions& o, const SceneCamera& camera) {
    return std::max(1, std::min(o.supersample, kFidelitySupersampledSide / std::max({camera.width, camera.height, 1})));
}

// The real-time frame as slf render draws it; with `supersample` k > 1 also drawn at k times the
// size in each axis and box-filtered down (k^2 x MSAA samples per pixel): the same frame with
// its edges anti-aliased nearly as the path tracer's pixel filter does.
Realtime realtime_frame(const FrameFidelityOptions& o, const FrameInputs& in, RgbaImage* supersampled) {
    progress_message("fidelity: real-time frame (slf render's package route)");
    const double t0 = steady_seconds();
    PackageScene scene = load_package_scene(o.package);
    std::unique_ptr<GlContext> context = create_headless_context();
    PackageDraws d = upload_package_scene(scene, SlfDrawSettings{});
    OffscreenRenderer renderer(in.camera.width, in.camera.height, o.msaa);
    const Camera cam = Camera::from_scene(in.camera);
    auto draw = [&] { renderer.render(d.draws, cam, scene.manifest.environment, d.background.get()); };
    auto set_albedo = [&](AlbedoDetail a) {
        for (auto& m : d.materials) m->settings().albedo = a;
        renderer.invalidate_probes();  // what the probes saw changed with it
    };
    draw();
    Realtime r;
    r.image = renderer.read_hdr();
    bool textured = false;
    for (const auto& m : d.materials) r.albedo_bytes.push_back(m->albedo_bytes()), textured = textured || m->has_albedo_detail();
    if (textured) {
        set_albedo(AlbedoDetail::None);
        draw();
        r.atlas_albedo = renderer.read_hdr();
        // Frame times: batches of pipelined frames, alternating, the fastest batch of each.
        auto batch_ms = [&](AlbedoDetail a) {
            set_albedo(a);
            for (int i = 0; i < kTimingWarmup; ++i) draw();
            glFinish();
            const double t = steady_seconds();
            for (int i = 0; i < kTimingFrames; ++i) draw();
            glFinish();
            return (steady_seconds() - t) * 1e3 / kTimingFrames;
        };
        r.ms_full = r.ms_none = 1e300;
        for (int b = 0; b < kTimingBatches; ++b) {
            r.ms_full = std::min(r.ms_full, batch_ms(AlbedoDetail::Full));
            r.ms_none = std::min(r.ms_none, batch_ms(AlbedoDetail::None));
        }
        set_albedo(AlbedoDetail::Full);
    }
    const int k = supersample_factor(o, in.camera);
    if (supersampled && k > 1) {
        SceneCamera big = in.camera;
        big.width *= k, big.height *= k;
        OffscreenRenderer large(big.width, big.height, o.msaa);
        large.render(d.draws, Camera::from_scene(big), scene.manifest.environment, d.background.get());
        *supersampled = box_downsample(large.read_hdr(), k);
    }
    context->check_errors("slf fidelity");
    r.renderer = context->info().summary();
    r.seconds = steady_seconds() - t0;
    return r;
}

Image8 heat_image(const std::vector<double>& rel, int w, int h) {
    Image8 img(w, h, Rgb8{40, 40, 40});  // grey: below the reference floor
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double e = rel[static_cast<size_t>(y) * w + x];
            if (e >= 0) img.at(x, y) = heat_colour(static_cast<float>(std::min(1.0, e / kFrameHeatScale)));
        }
    return img;
}

Image8 id_image(const std::vector<std::uint32_t>& ids, int w, int h) {
    Image8 img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::uint32_t id = ids[static_cast<size_t>(y) * w + x];
            if (id == kOtherId) continue;
            const std::uint64_t c = splitmix64(0x5eedull + id);
            img.at(x, y) = Rgb8{static_cast<std::uint8_t>(64 + (c & 0xbf)), static_cast<std::uint8_t>(64 + ((c >> 8) & 0xbf)),
                                static_cast<std::uint8_t>(64 + ((c >> 16) & 0xbf))};
        }
    return img;
}

Image8 side_by_side(const std::vector<const Image8*>& images, const std::vector<std::string>& labels) {
    const int w = images[0]->width(), h = images[0]->height(), gap = 4, label = Image8::text_height(1) + 4;
    Image8 out(static_cast<int>(images.size()) * (w + gap) - gap, h + label, Rgb8{255, 255, 255});
    for (size_t k = 0; k < images.size(); ++k) {
        const int x0 = static_cast<int>(k) * (w + gap);
        out.draw_text(x0 + 2, 2, labels[k], Rgb8{0, 0, 0});
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) out.at(x0 + x, label + y) = images[k]->at(x, y);
    }
    return out;
}

std::string pct(double x) { return fmt::format("{:.2f} %", 100 * x); }

// The rendering stage's anti-aliasing part: the frame's figures with its edges supersampled
// (realtime_frame) beside the frame's own; null when not measured.
nlohmann::json antialiasing_stage(const FrameFidelityOptions& o, int k, const FrameFigures& frame, const FrameFigures* ss) {
    if (!ss) return nullptr;
    nlohmann::json scales = nlohmann::json::array();
    for (std::size_t i = 0; i < frame.scales.size(); ++i)
        scales.push_back({{"blur", frame.scales[i].blur},
                          {"relative_rmse", frame.scales[i].relative_rmse},
                          {"relative_rmse_supersampled", ss->scales[i].relative_rmse}});
    return {{"stage", "rendering: anti-aliasing"},
            {"measured", true},
            {"what", fmt::format("the same package drawn at {0} x {0} the size and box-filtered down ({1} samples per pixel instead of "
                                 "MSAA {2}): the error left once edges are anti-aliased nearly as the reference's pixel filter does",
                                 k, k * k * o.msaa, o.msaa)},
            {"supersample", k},
            {"scales", scales},
            {"firefly_p999", frame.firefly},
            {"firefly_p999_supersampled", ss->firefly},
            {"mean_ratio_supersampled", ss->mean_ratio}};
}

nlohmann::json stages_json(const nlohmann::json& antialiasing, const std::optional<nlohmann::json>& albedo_stage) {
    // Successive substitution needs each stage's image; what the package holds today does not
    // separate them, so they are reported as not measured rather than invented.
    auto row = [](const char* stage, const char* why) { return nlohmann::json{{"stage", stage}, {"measured", false}, {"why", why}}; };
    nlohmann::json rows = nlohmann::json::array(
        {row("bake noise", "the package keeps one bake per object (no second seed to estimate its noise)"),
         row("denoising",
             "the package keeps only the denoised SLFs: compare with a package made by `slf precompute --no-denoise` "
             "(the same --reference-cache reuses the reference pictures)"),
         row("sharing across view directions",
             "the package keeps one estimator's bake: compare with a package made by `slf precompute "
             "--independent-directions`"),
         row("compression", "the package keeps only the compressed .slfc of analytic objects (the uncompressed SLF is not kept)"),
         row("rendering: shading",
             "no CPU reference renderer for a whole package frame (the GPU image is compared with the path tracer "
             "directly)")});
    if (!antialiasing.is_null()) rows.push_back(antialiasing);
    if (albedo_stage) rows.push_back(*albedo_stage);
    return rows;
}

}  // namespace

nlohmann::json run_frame_fidelity(const FrameFidelityOptions& o) {
    SLF_CHECK(o.spp_image >= 1 && o.width >= 0 && o.height >= 0 && o.msaa >= 1 && o.threads >= 0 && o.supersample >= 1,
              "frame fidelity options");
    ThreadLimit limit(o.threads);
    const double t_start = steady_seconds();
    const FrameInputs in = load_frame_inputs(o);
    const int w = in.camera.width, h = in.camera.height;

    // The real-time frame first: a missing GL context fails before the long path tracing.
    RgbaImage supersampled;
    const Realtime rt = realtime_frame(o, in, &supersampled);
    const Reference ref = reference_pictures(in, o);
    const ModelComparison model = model_comparison(in, o);
    progress_message("fidelity: object ids (first hit per pixel)");
    const double t_ids = steady_seconds();
    const std::vector<std::uint32_t> ids = object_ids(in);
    const double seconds_ids = steady_seconds() - t_ids;

    const LuminanceImage lt = luminance_of(rt.image), la = luminance_of(ref.a), lb = luminance_of(ref.b);
    const FrameFigures f = frame_figures(lt, la, lb);
    std::optional<FrameFigures> f_ss;
    if (!supersampled.rgba.empty()) f_ss = frame_figures(luminance_of(supersampled), la, lb);
    const nlohmann::json aa = antialiasing_stage(o, supersample_factor(o, in.camera), f, f_ss ? &*f_ss : nullptr);
    std::vector<std::string> names;
    for (const PackageObject& ob : in.manifest.objects) names.push_back(ob.name);
    std::vector<std::uint32_t> group(ids.size());
    for (size_t i = 0; i < ids.size(); ++i) group[i] = ids[i] == kOtherId ? static_cast<std::uint32_t>(names.size()) : ids[i];
    const std::vector<ObjectFigures> objects = object_figures(lt, la, lb, group, names, kOtherName);

    // Albedo detail (docs/conventions.md): the frame with the albedo at atlas resolution against
    // the same reference, and what the detail costs.
    std::optional<nlohmann::json> albedo_stage;
    nlohmann::json albedo_json = nullptr;
    std::string albedo_md;
    if (rt.atlas_albedo) {
        const LuminanceImage lt_atlas = luminance_of(*rt.atlas_albedo);
        const FrameFigures fa = frame_figures(lt_atlas, la, lb);
        const std::vector<ObjectFigures> objects_atlas = object_figures(lt_atlas, la, lb, group, names, kOtherName);
        nlohmann::json rmse = nlohmann::json::object();
        for (size_t k = 0; k < f.scales.size() && k < fa.scales.size(); ++k)
            rmse[fmt::format("{0}x{0}", f.scales[k].blur)] = {{"with_detail", f.scales[k].relative_rmse},
                                                              {"without", fa.scales[k].relative_rmse}};
        albedo_stage = nlohmann::json{
            {"stage", "albedo detail"},
            {"measured", true},
            {"what",
             "textured objects: the renderers scale the diffuse part of the filtered SLF (the whole SLF in packages without a "
             "diffuse share) by the full-resolution albedo atlas over the albedo at atlas resolution filtered as the SLF is; "
             "approximate where the irradiance varies within an SLF texel"},
            {"relative_rmse", rmse},
            {"mean_ratio", {{"with_detail", f.mean_ratio}, {"without", fa.mean_ratio}}}};
        nlohmann::json per_object = nlohmann::json::array();
        std::uint64_t total = 0;
        albedo_md =
            "\n## Albedo detail\n\nTextured objects keep their texture finer than the SLF atlas: the renderers multiply the "
            "diffuse part of the filtered SLF (the bake's diffuse share of it; the whole SLF in packages without one) by the "
            "full-resolution albedo atlas (an sRGB mip chain) over the albedo at atlas resolution filtered as the SLF is. "
            "Approximation: exact where the irradiance and the gloss are constant across the filtered SLF texels "
            "(docs/conventions.md, \"Albedo detail\").\n\n"
            "| frame | relative RMSE 1 x 1 | 5 x 5 | mean ratio |\n|---|---:|---:|---:|\n";
        albedo_md += fmt::format("| with the detail (full-resolution albedo) | {} | {} | {:.4f} |\n", pct(f.scales[0].relative_rmse),
                                 pct(f.scales.size() > 1 ? f.scales[1].relative_rmse : 0.0), f.mean_ratio);
        albedo_md += fmt::format("| without (the SLF as baked: albedo at atlas resolution) | {} | {} | {:.4f} |\n\n",
                                 pct(fa.scales[0].relative_rmse), pct(fa.scales.size() > 1 ? fa.scales[1].relative_rmse : 0.0),
                                 fa.mean_ratio);
        albedo_md +=
            "| object | SLF atlas | albedo atlas | GPU bytes (albedo textures) | pixels | relative RMSE (mean ratio) with the detail | "
            "without |\n|---|---:|---:|---:|---:|---:|---:|\n";
        for (size_t i = 0; i < in.manifest.objects.size(); ++i) {
            const PackageObject& ob = in.manifest.objects[i];
            if (ob.albedo_detail.empty()) continue;
            const std::uint64_t bytes = i < rt.albedo_bytes.size() ? rt.albedo_bytes[i] : 0;
            total += bytes;
            const ObjectFigures& with = objects[i];
            const ObjectFigures& without = objects_atlas[i];
            per_object.push_back({{"name", ob.name},
                                  {"atlas_size", ob.atlas_size},
                                  {"albedo_side", ob.albedo_side},
                                  {"gpu_bytes", bytes},
                                  {"pixels", with.pixels},
                                  {"relative_rmse", {{"with_detail", with.relative_rmse}, {"without", without.relative_rmse}}},
                                  {"mean_ratio", {{"with_detail", with.mean_ratio}, {"without", without.mean_ratio}}}});
            albedo_md += fmt::format("| {} | {}² | {}² | {} | {} | {} ({:.3f}) | {} ({:.3f}) |\n", ob.name, ob.atlas_size, ob.albedo_side,
                                     bytes, with.pixels, pct(with.relative_rmse), with.mean_ratio, pct(without.relative_rmse),
                                     without.mean_ratio);
        }
        albedo_md += fmt::format(
            "\nGPU bytes of the albedo atlases: {} in all. Frame time (pipelined, fastest of {} batches of {} frames, MSAA {}): "
            "{:.2f} ms with the detail, {:.2f} ms without it, {:.3f} x.\n",
            total, kTimingBatches, kTimingFrames, o.msaa, rt.ms_full, rt.ms_none, rt.ms_none > 0 ? rt.ms_full / rt.ms_none : 0.0);
        albedo_json = {
            {"objects", per_object},
            {"gpu_bytes", total},
            {"frame_without_detail", frame_figures_json(fa)},
            {"frame_ms",
             {{"with_detail", rt.ms_full}, {"without_detail", rt.ms_none}, {"frames", kTimingFrames}, {"batches", kTimingBatches}}}};
    }

    // The pictures, tone-mapped with the reference's automatic exposure.
    const float ev = exposure_for_fidelity(ref.mean);
    const Image8 ref_ldr = tone_map_for_fidelity(ref.mean, ev), test_ldr = tone_map_for_fidelity(rt.image, ev);
    const Image8 heat = heat_image(relative_error_noise_removed(lt, la, lb, f.floor), w, h);
    const Image8 sbs = side_by_side({&ref_ldr, &test_ldr, &heat}, {"path-traced reference", "real-time (slf render)",
                                                                   fmt::format("|ratio - 1|, white = {:.0f} %", 100 * kFrameHeatScale)});

    nlohmann::json report = {
        {"kind", "whole-frame"},
        {"package", fs::absolute(o.package).lexically_normal().string()},
        {"source", in.manifest.source},
        {"quality", in.manifest.quality},
        {"material_model", kMaterialModel},
        {"burley_diffuse", model.measured ? nlohmann::json({{"mean_luminance_over_lambert", model.burley_over_lambert},
                                                            {"spp", model.spp},
                                                            {"seconds", model.seconds}})
                                          : nlohmann::json({{"measured", false}, {"why", model.why}})},
        {"camera", in.camera.name},
        {"image", {{"width", w}, {"height", h}}},
        {"reference",
         {{"spp", o.spp_image},
          {"seeds", {o.seed, o.seed + 1}},
          {"btf_object", in.scene.objects.empty() || in.scene.objects[in.reference_object].btf.empty()
                             ? nlohmann::json(nullptr)
                             : nlohmann::json(names[in.reference_object])},
          {"notes", in.notes},
          {"rays", ref.rays}}},
        {"renderer", rt.renderer},
        {"msaa", o.msaa},
        {"luminance", "Rec. 709"},
        {"frame", frame_figures_json(f)},
        {"objects", object_figures_json(objects)},
        {"stages", stages_json(aa, albedo_stage)},
        {"estimators",
         {{"relative_rmse", "sqrt(max(0, sum((t - m)^2 - v)) / sum(m^2 - v)), m = (a + b) / 2, v = (a - b)^2 / 4 per pixel"},
          {"per_pixel", fmt::format("|ratio - 1| = sqrt(max(0, (t - m)^2 - v_local)) / m, v_local the {0} x {0} box mean of v; "
                                    "pixels with m at or below {1} x the frame's mean reference luminance left out",
                                    kNoiseWindow, kReferenceFloor)},
          {"worst_1pct_share", "share of sum max(0, (t - m)^2 - v_local) held by the 1 % of pixels with the largest"},
          {"objects",
           "pixels whose centre's primary ray hits the object first; error_share = sum over them of (t - m)^2 - v over the "
           "frame's; the shares add up to 1"}}},
        {"seconds",
         {{"reference", ref.seconds}, {"realtime", rt.seconds}, {"object_ids", seconds_ids}, {"total", steady_seconds() - t_start}}}};

    std::string md = fmt::format("# Whole-frame fidelity: {} / camera {}\n\n", in.manifest.source, in.camera.name);
    md += fmt::format(
        "Package `{}` ({} quality), {} x {} pixels. Real-time: `slf render` of the package on {} (MSAA {}). Reference: "
        "slfkit's path tracer on the package's source scene, two seeds ({}, {}) of {} spp each, every object with its "
        "material and every emitter.{}\n\n",
        report["package"].get<std::string>(), in.manifest.quality, w, h, rt.renderer, o.msaa, o.seed, o.seed + 1, o.spp_image,
        in.notes.empty() ? std::string() : " Approximations: " + fmt::format("{}", fmt::join(in.notes, "; ")) + ".");
    md += "![reference | real-time | heat map](side_by_side.png)\n\n";
    md +=
        "Figures on luminance, the reference's noise removed (estimators below).\n\n| figure | value | against the noisy reference |\n"
        "|---|---:|---:|\n";
    for (const FrameScale& s : f.scales)
        md += fmt::format("| relative RMSE, {0} x {0} box blur | {1} | {2} |\n", s.blur, pct(s.relative_rmse), pct(s.raw_relative_rmse));
    md += fmt::format("| mean ratio (real-time / reference) | {:.4f} | |\n", f.mean_ratio);
    md += fmt::format("| pixels more than 10 % off after a 5 x 5 blur | {} | {} |\n", pct(f.fraction_off_5x5),
                      pct(f.raw_fraction_off_5x5));
    md += fmt::format("| firefly figure: 99.9th percentile of abs(ratio - 1) | {:.3f} | {:.3f} |\n", f.firefly, f.raw_firefly);
    md += fmt::format("| share of the squared error in the worst 1 % of pixels | {} | |\n", pct(f.worst_1pct_share));
    md += fmt::format("| the reference's own noise (relative RMSE of the two-seed mean, 1 x 1) | {} | |\n\n",
                      pct(f.scales[0].reference_noise));
    md +=
        "## Per object\n\nPixels whose centre's primary ray hits the object first (objects.png).\n\n"
        "| object | pixels | relative RMSE | mean ratio | share of the frame's squared error |\n|---|---:|---:|---:|---:|\n";
    for (const ObjectFigures& ob : objects)
        md += fmt::format("| {} | {} | {} | {:.3f} | {} |\n", ob.name, ob.pixels, pct(ob.relative_rmse), ob.mean_ratio,
                          pct(ob.error_share));
    md += "\n## Material model\n\n" + std::string(kMaterialModel) + "\n";
    md += model.measured ? fmt::format(
                               "\nThe same frame path-traced with Burley's diffuse (Blender's Principled BSDF) on every surface "
                               "is {:+.1f} % brighter on average than with Lambert's ({} spp each, the same seed).\n",
                               100 * (model.burley_over_lambert - 1), model.spp)
                         : "\nBurley's diffuse against Lambert's: not measured (" + model.why + ").\n";
    md += "\n## Stages\n\n| stage | measured | figures, or why not |\n|---|---|---|\n";
    for (const auto& s : report["stages"]) {
        if (!s["measured"].get<bool>()) {
            md += fmt::format("| {} | no | {} |\n", s["stage"].get<std::string>(), s["why"].get<std::string>());
            continue;
        }
        if (!s.contains("scales")) {  // the albedo detail stage: its own section below
            md += fmt::format("| {} | yes (below) | |\n", s["stage"].get<std::string>());
            continue;
        }
        std::string figures;
        for (const auto& sc : s["scales"])
            figures += fmt::format("{0} x {0}: {1} (as drawn {2}); ", sc["blur"].get<int>(), pct(sc["relative_rmse_supersampled"]),
                                   pct(sc["relative_rmse"]));
        md += fmt::format("| {} | yes | {}: relative RMSE {}99.9th percentile {:.3f} (as drawn {:.3f}) |\n",
                          s["stage"].get<std::string>(), s["what"].get<std::string>(), figures,
                          s["firefly_p999_supersampled"].get<double>(), s["firefly_p999"].get<double>());
    }
    md += albedo_md;
    md += fmt::format(
        "\n## Estimators\n\nm = (a + b) / 2 is the reference, a and b its two seeds; v = (a - b)^2 / 4 per pixel estimates the "
        "variance of m without bias. Relative RMSE = sqrt(max(0, sum((t - m)^2 - v)) / sum(m^2 - v)) over every pixel of the "
        "frame, after a box blur of t, a and b at each scale. Per-pixel figures subtract v_local, the {0} x {0} box mean of v, "
        "and clamp at 0; ratios only where the reference is above {1:.4g} ({2} x the frame's mean luminance: {3} of {4} "
        "pixels). Times: reference {5:.1f} s, real-time frame {6:.1f} s, object ids {7:.1f} s.\n",
        kNoiseWindow, f.floor, kReferenceFloor, f.ratio_pixels, f.pixels, ref.seconds, rt.seconds, seconds_ids);

    if (!albedo_json.is_null()) report["albedo_detail"] = albedo_json;
    // Everything computed: now the folder and its files.
    const fs::path out = o.output;
    fs::create_directories(out);
    write_rgba_exr(out / "reference.exr", ref.mean, ExrPixelType::Float);
    write_rgba_exr(out / "test.exr", rt.image, ExrPixelType::Float);
    write_png(out / "reference.png", ref_ldr);
    write_png(out / "test.png", test_ldr);
    write_png(out / "heat.png", heat);
    write_png(out / "side_by_side.png", sbs);
    write_png(out / "objects.png", id_image(ids, w, h));
    report["seconds"]["total"] = steady_seconds() - t_start;
    write_file_atomic(out / "report.json", report.dump(2) + "\n");
    write_file_atomic(out / "report.md", md);
    return report;
}

}  // namespace slf
