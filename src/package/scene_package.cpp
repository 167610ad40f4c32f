// Scene packages: the manifest, the whole-scene precomputation and the per-object material swap.
// The method per object is the paper's (README, "The method"; the SLF pipeline of
// docs/architecture.md): bake -> generate -> compress, object by object.
#include "slf/package/precompute.h"

#include "slf/atlas/atlas_generator.h"
#include "slf/bake/bake.h"
#include "slf/bake/path_tracer.h"
#include "slf/bake/photons.h"
#include "slf/bake/random.h"
#include "slf/compress/compressor.h"
#include "slf/compress/slfc_io.h"
#include "slf/core/atomic_file.h"
#include "slf/core/clock.h"
#include "slf/core/colour.h"
#include "slf/core/error.h"
#include "slf/core/files.h"
#include "slf/core/hash.h"
#include "slf/core/progress.h"
#include "slf/core/zstd_frame.h"
#include "slf/denoise/denoiser.h"
#include "slf/denoise/seams.h"
#include "slf/directions/frame.h"
#include "slf/dist/dist.h"
#include "slf/generate/generate_distributed.h"
#include "slf/generate/generator.h"
#include "slf/material/btf_io.h"
#include "slf/package/mesh_output.h"
#include "slf/scene/albedo_atlas.h"
#include "slf/scene/atlas.h"
#include "slf/slf/exr_io.h"
#include "slf/slf/synth.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

namespace slf {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A file name for an object: its name made portable, "object" when it has none.
std::string file_stem(const std::string& name) { return name.empty() ? "object" : portable_file_name(name); }

ScenePreset preset_of(const PrecomputeOptions& o) {
    ScenePreset p = scene_preset(o.quality);
    if (o.texel_density > 0) p.texel_density = o.texel_density;
    if (o.spp > 0) p.spp_outgoing = p.spp_incoming = o.spp;
    if (o.clusters > 0) p.clusters = o.clusters;
    return p;
}

CompressOptions compress_options_for(const SurfaceLightField& lo, const ScenePreset& p, std::uint64_t seed) {
    CompressOptions c;
    // Small objects (a pedestal face) have few texels: at least 16 texels per cluster.
    c.fit.clusters = std::max(1, std::min<int>(p.clusters, static_cast<int>(lo.valid_count() / 16)));
    c.fit.components = p.components;
    c.fit.seed = seed;
    return c;
}

// Identity of one object's work: the scene it is baked in (the digest of the whole scene the
// bakes see and the object's index: its one-object view, Scene::for_object, follows from them;
// hashing each one-object view instead cost 0.16 s an object on the 1.24 M-triangle generated
// office, 27 s of its precompute), the route and the settings.
std::uint64_t object_identity(std::uint64_t scene_digest, std::size_t index, const SlfObject& o, const ScenePreset& p, std::uint64_t seed,
                              int atlas, bool shared, bool denoised, bool stitched, float adaptive_target, int adaptive_max_spp,
                              bool textured, int albedo_max_side, const std::string& mirror) {
    std::uint64_t h = fnv1a(scene_digest, &index, sizeof index);
    auto mix = [&](const void* d, size_t n) {
        const auto* b = static_cast<const unsigned char*>(d);
        for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
    };
    const std::string btf = o.btf.string();
    mix(btf.data(), btf.size());
    mix(&o.uv_scale, sizeof o.uv_scale);
    int v[6] = {atlas, p.spp_outgoing, p.spp_incoming, p.clusters, p.components, static_cast<int>(p.incoming.size())};
    mix(v, sizeof v);
    mix(&seed, sizeof seed);
    const char* samples = shared ? "shared" : "independent";  // the outgoing bake's estimator
    mix(samples, std::strlen(samples));
    if (denoised) mix("denoised", 8);
    if (denoised && textured) mix("albedo-guided", 13);           // the denoiser's albedo guide (textured objects)
    if (textured) mix(&albedo_max_side, sizeof albedo_max_side);  // the texel albedo's detail atlas
    if (stitched) mix("stitched", 8);
    if (!mirror.empty()) mix(mirror.data(), mirror.size());  // its mirror part left to the renderers
    if (o.btf.empty() && adaptive_target > 0) {
        mix(&adaptive_target, sizeof adaptive_target);
        mix(&adaptive_max_spp, sizeof adaptive_max_spp);
    }
    return h;
}

// A textured object's diffuse share (BakeStats::diffuse_share) as the package keeps it: RGB HALF,
// W x H, the texels outside the charts filled from their neighbours (as the SLF's gutter is, so
// that the renderers' filtered share at chart borders stays the surface's).
void write_diffuse_share(const fs::path& path, const std::vector<Vec3f>& share, const SurfaceLightField& lo) {
    SLF_CHECK(share.size() == lo.texel_count());
    std::vector<float> data(3 * share.size());
    for (std::size_t t = 0; t < share.size(); ++t)
        for (int c = 0; c < 3; ++c) data[3 * t + static_cast<std::size_t>(c)] = share[t][c];
    std::vector<std::uint8_t> filled = lo.mask();
    dilate_gutter(data.data(), 3, lo.width(), lo.height(), filled, std::max(lo.width(), lo.height()));
    RgbaImage img;
    img.width = lo.width(), img.height = lo.height();
    img.rgba.assign(4 * share.size(), 1.0f);
    for (std::size_t t = 0; t < share.size(); ++t)
        for (std::size_t c = 0; c < 3; ++c) img.rgba[4 * t + c] = data[3 * t + c];
    write_rgba_exr(path, img, ExrPixelType::Half);
}

// A textured analytic object's albedo detail atlas (slf/scene/albedo_atlas.h), as the bake's
// texel_albedo() computes it; none for an untextured or BTF object, or a mesh without material uvs.
std::optional<AlbedoAtlas> albedo_detail_of(const Scene& one, const SlfObject& o, int atlas_side, int max_side) {
    const Mesh& mesh = one.object.mesh;
    const SurfaceMaterial& m = o.surface.material;
    if (!o.btf.empty() || !m.diffuse_texture || !mesh.has_material_uvs() || !mesh.has_uvs()) return std::nullopt;
    return rasterise_albedo_atlas(mesh, *m.diffuse_texture, albedo_atlas_side(mesh, *m.diffuse_texture, atlas_side, max_side));
}

}  // namespace

namespace {

// mpirun: the root's SLF (side x side texels over `directions`) on every rank (a distributed bake
// returns its result on the root and an empty SLF elsewhere).
void broadcast_slf(SurfaceLightField& s, int side, const DirectionSet& directions) {
    if (!dist::world().distributed()) return;
    if (!dist::world().is_root()) s = SurfaceLightField(side, side, directions);
    std::vector<std::uint8_t> mask = s.mask();
    dist::broadcast(mask);
    SLF_CHECK(mask.size() == s.texel_count(), "mask of {} texels, SLF of {}", mask.size(), s.texel_count());
    for (std::size_t t = 0; t < mask.size(); ++t) s.set_valid(t, mask[t] != 0);
    dist::broadcast(s.data(), s.value_count() * sizeof(float));
}

}  // namespace

// mpirun -np N: every rank runs this loop; the bakes, the generations and the compressions are
// collective (their work shared: bake.h, generate_distributed.h, compressor.h), and the root
// alone reads the finished stamps and writes files.
namespace {

constexpr int kBudgetMinAtlas = 16;  // the texel budget lowers no atlas below this side

// A generated atlas for `o` at `density` within max_side texels (the density lowered to fit),
// square (uvs rescaled), in `o` and in `work_scene`. Returns the side.
int generate_object_atlas(const Scene& scene, std::size_t i, SlfObject& o, float density, int max_side, Scene& work_scene) {
    AtlasOptions ao;
    ao.texel_density = density;
    ao.max_size = max_side;
    ao.min_size = std::min(ao.min_size, max_side);
    ao.fit_density = true;
    GeneratedAtlas g = generate_atlas(o.surface.mesh, ao, scene.name + ": object '" + o.surface.name + "'");
    o.surface.mesh = std::move(g.mesh);
    o.needs_atlas = false;
    // The SLF atlas is square (the bake's texel grid): the larger side, uvs rescaled.
    const int side = std::max(g.width, g.height);
    for (auto& uv : o.surface.mesh.uvs) uv = Vec2f(uv.x() * g.width / side, uv.y() * g.height / side);
    compute_vertex_tangents(o.surface.mesh);
    if (!work_scene.objects.empty()) work_scene.objects[i] = o;
    return side;
}

// Objects without a usable atlas get a generated one (src/atlas) at the preset's texel density
// (lowered to fit the preset's largest atlas), in `objects` and in `work_scene` (the copy of the
// scene the bakes see); then the texel budget. Returns each object's atlas side; `warnings`
// receives a line per lowered density.
std::vector<int> prepare_atlases(const Scene& scene, const ScenePreset& preset, std::int64_t texel_budget,
                                 std::vector<SlfObject>& objects, Scene& work_scene, std::vector<std::string>& warnings) {
    std::vector<int> atlas(objects.size());
    for (size_t i = 0; i < objects.size(); ++i) {
        SlfObject& o = objects[i];
        if (o.needs_atlas) {
            const int side = generate_object_atlas(scene, i, o, preset.texel_density, preset.max_atlas, work_scene);
            if (o.atlas_size == 0) o.atlas_size = side;
            const float got = atlas_texel_density(o.surface.mesh, side);
            if (got < preset.texel_density * 0.999f)
                warnings.push_back(
                    fmt::format("object '{}': generated atlas of {} texels a side at {:.4g} texels per metre instead of {:.4g}",
                                o.surface.name, side, got, preset.texel_density));
            if (!work_scene.objects.empty()) work_scene.objects[i] = o;
        }
        atlas[i] = o.atlas_size > 0 ? o.atlas_size
                                    : atlas_side_for(o.surface.mesh, preset.texel_density, preset.min_atlas, preset.max_atlas);
        if (!o.btf.empty()) {
            const BtfFileInfo info = read_btf_info(o.btf);
            (void)info;
        }
    }
    auto texels = [&] {
        std::int64_t total = 0;
        for (int side : atlas) total += std::int64_t(side) * side;
        return total;
    };
    const std::int64_t requested = texels();
    if (texel_budget <= 0 || requested <= texel_budget) return atlas;
    // The budget: one factor for every side. An object keeps its uvs while its side is at least
    // half the side it had (a generated atlas's gutters stay a texel wide or more) and they have
    // no overlap at the new side; otherwise its atlas is generated again at the new side.
    const std::vector<int> before = atlas;
    double factor = 1;
    for (int round = 0; round < 4 && texels() > texel_budget; ++round) {
        const double s = std::sqrt(double(texel_budget) / double(texels())) * (round >= 2 ? 0.95 : 1.0);
        factor *= s;
        for (size_t i = 0; i < objects.size(); ++i) {
            if (atlas[i] <= kBudgetMinAtlas) continue;
            SlfObject& o = objects[i];
            const int side = std::max(kBudgetMinAtlas, static_cast<int>(std::floor(atlas[i] * s)));
            const float density = atlas_texel_density(o.surface.mesh, atlas[i]) * float(side) / float(atlas[i]);
            if (!(density > 0) || (2 * side >= before[i] && atlas_is_usable(o.surface.mesh, side, side))) {
                atlas[i] = side;
            } else {  // gutters gone or charts overlapping at the lower resolution: packed again at it
                o.surface.mesh.uvs.clear();
                o.surface.mesh.tangents.clear();
                atlas[i] = generate_object_atlas(scene, i, o, density, side, work_scene);
            }
            o.atlas_size = atlas[i];
            if (!work_scene.objects.empty()) work_scene.objects[i].atlas_size = atlas[i];
        }
    }
    warnings.push_back(fmt::format("texel budget {}: atlas sides scaled by {:.3g}, {} texels instead of {}{}", texel_budget, factor,
                                   texels(), requested, texels() > texel_budget ? " (every atlas at least 16 texels a side)" : ""));
    return atlas;
}

// The manifest of the package being written in `partial`: lights, cameras and the environment
// (its map copied into the package by the root).
PackageManifest start_manifest(const Scene& scene, const fs::path& partial, const PrecomputeOptions& options, bool root) {
    std::error_code ec;
    PackageManifest manifest;
    manifest.folder = fs::absolute(partial);
    manifest.source = scene.name;
    manifest.quality = to_string(options.quality);
    manifest.lights = scene.lights;
    manifest.cameras = scene.cameras;
    manifest.environment = scene.environment.map.empty() ? scene.environment.radiance : Vec3f::Zero();
    if (!scene.environment.map.empty()) {
        manifest.environment_map = manifest.folder / ("environment" + scene.environment.map.extension().string());
        if (root) fs::copy_file(scene.environment.map, manifest.environment_map, fs::copy_options::overwrite_existing, ec);
        if (ec) throw Error(manifest.environment_map.string(), "a copy of the environment map", ec.message());
        manifest.environment_scale = scene.environment.scale;
        manifest.environment_rotate_deg = scene.environment.rotate_deg;
    }
    return manifest;
}

// One object's SLF, baked (outgoing; or incoming, then generated with its BTF) and compressed
// into `slfc_path`, each stage resuming from its checkpoint in the package's cache.
void precompute_object(const Scene& one, const SlfObject& o, int atlas_side, const ScenePreset& preset, const PrecomputeOptions& options,
                       const PackageManifest& manifest, const std::string& stem, const fs::path& slfc_path, const fs::path& li_path,
                       bool root, std::optional<std::chrono::steady_clock::time_point> deadline, const std::optional<AlbedoAtlas>& albedo,
                       const fs::path& share_path, const std::vector<Vec3f>* indirect, PrecomputeObjectReport& r) {
    BakeOptions b;
    b.indirect_irradiance = indirect;
    b.leave_out_mirror = !r.mirror.empty();
    b.width = b.height = atlas_side;
    b.seed = options.seed;
    SurfaceLightField lo;
    double t0 = steady_seconds();
    BakeStats stats;
    if (o.btf.empty()) {
        b.directions = preset.views;
        b.spp = preset.spp_outgoing;
        b.shared_directions = options.shared_directions;
        b.albedo_max_side = options.albedo_max_side;
        b.target_error = options.target_error;
        b.max_spp = options.max_spp;
        b.deadline = deadline;
        b.checkpoint = manifest.folder / "cache" / (stem + ".lo.ckpt");
        lo = bake_outgoing(one, o.surface.material, b, &stats);
        r.mean_spp = stats.mean_spp, r.rms_relative_error = stats.rms_relative_error;
        r.texels_at_max_spp = stats.texels_at_max, r.deadline_reached = stats.deadline_reached;
        broadcast_slf(lo, atlas_side, b.directions);
        // A textured object: the Lambertian term's share of its SLF (the root's bake holds it).
        if (root && albedo && !stats.diffuse_share.empty()) write_diffuse_share(share_path, stats.diffuse_share, lo);
        r.seconds_bake = steady_seconds() - t0;
    } else {
        b.directions = preset.incoming;
        b.spp = preset.spp_incoming;
        b.checkpoint = manifest.folder / "cache" / (stem + ".li.ckpt");
        SurfaceLightField li = bake_incoming(one, b, &stats);
        broadcast_slf(li, atlas_side, b.directions);
        if (root) write_slf_exr(li_path, li);
        r.seconds_bake = steady_seconds() - t0;
        t0 = steady_seconds();
        const Btf btf = read_btf_exr(o.btf);
        GenerateOptions g;
        g.uv_scale = o.uv_scale;
        // The BTF's own light directions: naive quadrature's result at L instead of D coefficients.
        // mpirun: texel shards over the ranks, gathered to the root, then on every rank for the fit.
        lo = generate_distributed(li, btf, BasisSpec::btf_lights(btf.lights()), preset.views, g, nullptr, o.btf.string());
        broadcast_slf(lo, atlas_side, preset.views);
        lo.set_provenance(outgoing_provenance(li.provenance(), li.directions().name(), o.btf.string(), o.uv_scale, "slf precompute"));
        r.seconds_generate = steady_seconds() - t0;
    }
    if (root) remove_checkpoint(b.checkpoint);
    r.covered_texels = stats.covered_texels;
    if (options.denoise) {
        t0 = steady_seconds();
        // Deterministic: every rank gets the same result from the same SLF.
        DenoiseStats ds;
        DenoiseGuides guides = denoise_guides(sample_atlas(one.object.mesh, atlas_side, atlas_side, one.name));
        // A textured object: its texel albedo (as the bake's, texel_albedo) guides the filter, which
        // stops at the texture's edges (a checker's squares are not blurred into each other).
        if (albedo && o.btf.empty())
            for (const Vec3f& a : albedo_at_atlas(*albedo, atlas_side, atlas_side)) guides.albedo.push_back(luminance(a));
        // An adaptive bake measured each texel's noise: the filter's edge-stopping uses it. Sent
        // with the SLF under mpirun (only the root's bake holds it).
        if (options.target_error > 0 && o.btf.empty()) {
            guides.variance = stats.variance;
            dist::broadcast(guides.variance);
        }
        lo = denoise(lo, guides, DenoiseOptions{}, &ds);
        r.seconds_denoise = steady_seconds() - t0;
        r.relative_noise = ds.relative_noise, r.relative_noise_after = ds.relative_noise_after;
    }
    if (options.stitch_seams) {
        const double t_seams = steady_seconds();
        const SeamStats ss = stitch_seams(lo, one.object.mesh);  // deterministic: the same on every rank
        r.seam_edges = ss.seam_edges, r.seam_mismatch_before = ss.mismatch_before, r.seam_mismatch_after = ss.mismatch_after;
        r.seconds_denoise += steady_seconds() - t_seams;
    }
    t0 = steady_seconds();
    // The fit resumes from its checkpoint after a kill (bit-identical .slfc).
    CompressOptions co = compress_options_for(lo, preset, options.seed);
    co.fit.checkpoint = manifest.folder / "cache" / (stem + ".slfc.ckpt");
    CompressResult c = compress(lo, co);
    SlfcWriteOptions wo;
    wo.zstd_level = options.zstd_level;
    if (root) write_slfc(slfc_path, c.compressed, wo);
    if (root) remove_fit_checkpoint(co.fit.checkpoint);
    r.seconds_compress = steady_seconds() - t0;
}

// The finished package at `partial` moved to `out`: an existing package is replaced only now,
// by renames. Adds the package's bytes to the report.
void place_package(const fs::path& partial, const fs::path& out, PrecomputeReport& report) {
    std::error_code ec;
    // Into place: an existing package is replaced only now, by renames.
    const fs::path old = out.parent_path() / ("." + out.filename().string() + ".old");
    fs::remove_all(old, ec);
    if (fs::exists(out, ec)) {
        fs::rename(out, old, ec);
        if (ec) throw Error(out.string(), "a package folder that can be replaced", ec.message());
    }
    fs::rename(partial, out, ec);
    if (ec) throw Error(out.string(), "a package folder that can be written", ec.message());
    fs::remove_all(old, ec);
    for (const auto& entry : fs::recursive_directory_iterator(out, ec))
        if (entry.is_regular_file(ec)) report.package_bytes += entry.file_size(ec);
}

}  // namespace

PrecomputeReport precompute_scene(const Scene& scene, const fs::path& output, const PrecomputeOptions& options) {
    const double t_start = steady_seconds();
    const bool root = dist::world().is_root();
    const ScenePreset preset = preset_of(options);
    std::vector<SlfObject> objects = scene.objects;
    if (objects.empty()) objects.push_back(SlfObject{scene.object, {}, 1, 0});

    if (options.target_error > 0 && options.max_spp > 0 && options.max_spp < preset.spp_outgoing)
        throw Error("--max-spp", fmt::format("at least the minimum samples per direction ({})", preset.spp_outgoing),
                    std::to_string(options.max_spp));
    // Everything that can be refused is checked before any work or any file. Objects without a
    // usable atlas get a generated one (src/atlas) at the texel density, in this copy of the scene.
    Scene work_scene = scene;
    std::vector<std::string> warnings;
    const std::vector<int> atlas = prepare_atlases(scene, preset, options.texel_budget, objects, work_scene, warnings);
    for (const auto& w : warnings) progress_message("precompute: warning: " + w);
    fs::path out = output;
    if (out.filename().empty()) out = out.parent_path();
    const fs::path partial = out.parent_path() / ("." + out.filename().string() + ".partial");
    std::error_code ec;
    if (root) fs::create_directories(partial / "meshes", ec);
    if (root) fs::create_directories(partial / "objects", ec);
    if (root) fs::create_directories(partial / "cache", ec);
    if (ec) throw Error(partial.string(), "a writable folder for the package", ec.message());

    PackageManifest manifest = start_manifest(scene, partial, options, root);

    // Work per object for the ETA: valid-texel estimate (atlas area) x directions x spp.
    std::vector<double> work(objects.size());
    double total_work = 0, done_work = 0;
    for (size_t i = 0; i < objects.size(); ++i) {
        const bool btf = !objects[i].btf.empty();
        work[i] = double(atlas[i]) * atlas[i] *
                  (btf ? double(preset.incoming.size()) * preset.spp_incoming : double(preset.views.size()) * preset.spp_outgoing);
        total_work += work[i];
    }

    PrecomputeReport report;
    report.warnings = warnings;
    for (int side : atlas) report.texels += std::int64_t(side) * side;
    const std::uint64_t scene_digest = work_scene.digest();
    const double t_work = steady_seconds();

    // Light tracing for the objects whose diffuse term takes it: one pass for the whole scene
    // (every rank traces all the photons: deterministic, the same on each).
    auto takes_photons = [&](const SlfObject& o) { return options.light_tracing && options.shared_directions && o.btf.empty(); };
    std::int64_t photon_texels = 0;
    for (size_t i = 0; i < objects.size(); ++i)
        if (takes_photons(objects[i])) photon_texels += std::int64_t(atlas[i]) * atlas[i];
    PhotonIrradiance photons;
    if (photon_texels > 0) {
        if (!(options.photons_per_sample > 0) || !std::isfinite(options.photons_per_sample))
            throw Error("--photons", "a positive number of photons per sample", fmt::format("{}", options.photons_per_sample));
        PhotonOptions po;
        po.photons = static_cast<std::uint64_t>(
            std::ceil(double(options.photons_per_sample) * preset.spp_outgoing * double(photon_texels)));
        po.seed = options.seed;
        progress_message(fmt::format("precompute: light tracing, {} photons", po.photons));
        photons = trace_photon_irradiance(work_scene, atlas, po);  // a scene without `objects`: its `object` alone
        report.photons = photons.photons, report.photon_deposits = photons.deposits, report.seconds_photons = photons.seconds;
    }

    for (size_t i = 0; i < objects.size(); ++i) {
        const SlfObject& o = objects[i];
        const Scene one = work_scene.objects.empty() ? work_scene : work_scene.for_object(i);
        const std::string stem = file_stem(o.surface.name);
        const fs::path mesh_path = manifest.folder / "meshes" / (stem + ".obj");
        const fs::path slfc_path = manifest.folder / "objects" / (stem + ".slfc");
        const fs::path stamp_path = manifest.folder / "objects" / (stem + ".done");
        const fs::path li_path = manifest.folder / "cache" / (stem + ".li.exr");
        const fs::path share_path = manifest.folder / "objects" / (stem + ".share.exr");
        const std::optional<AlbedoAtlas> albedo = albedo_detail_of(one, o, atlas[i], options.albedo_max_side);
        // A mirror part the renderers draw (PrecomputeOptions::mirrors_at_render): planar or a probe.
        std::optional<Vec4f> mirror_plane;
        std::string mirror;
        if (options.mirrors_at_render && options.shared_directions && o.btf.empty() && o.surface.material.mirror > 0) {
            mirror_plane = fit_mirror_plane(o.surface.mesh);
            mirror = mirror_plane ? "planar" : "probe";
        }
        const std::uint64_t identity = object_identity(scene_digest, i, o, preset, options.seed, atlas[i], options.shared_directions,
                                                       options.denoise, options.stitch_seams, options.target_error, options.max_spp,
                                                       albedo.has_value(), options.albedo_max_side, mirror);
        const std::vector<Vec3f>* indirect = takes_photons(o) && !photons.objects.empty() ? &photons.objects[i] : nullptr;
        const std::string stamp = fmt::format("{:016x}\n",
                                              indirect ? fnv1a(identity, indirect->data(), indirect->size() * sizeof(Vec3f)) : identity);

        PrecomputeObjectReport r;
        r.name = o.surface.name;
        r.atlas_size = atlas[i];
        r.texel_density = atlas_texel_density(o.surface.mesh, atlas[i]);
        r.route = o.btf.empty() ? "reference" : "btf";
        r.mirror = mirror;
        const double elapsed = steady_seconds() - t_work;
        const std::string eta = done_work > 0 ? fmt::format(", ETA {:.0f} s", elapsed / done_work * (total_work - done_work)) : "";
        progress_message(fmt::format("precompute: object {}/{} '{}' ({}, atlas {}x{}{})", i + 1, objects.size(), o.surface.name, r.route,
                                     atlas[i], atlas[i], eta));

        if (root) write_obj(mesh_path, triangle_mesh_of(o.surface.mesh));
        std::uint8_t finished = root && fs::is_regular_file(slfc_path, ec) && fs::is_regular_file(stamp_path, ec) &&
                                read_text_file(stamp_path) == stamp;
        dist::broadcast(&finished, 1);
        if (finished) {
            r.resumed = true;
        } else {
            std::optional<std::chrono::steady_clock::time_point> deadline;
            if (options.time_limit > 0) {
                // This object's share of the time left, in proportion to its work.
                const double left = std::max(0.0, options.time_limit - (steady_seconds() - t_start));
                const double share = total_work > done_work ? work[i] / (total_work - done_work) : 1.0;
                deadline = steady_deadline(left * share);
            }
            if (root) fs::remove(share_path, ec);
            precompute_object(one, o, atlas[i], preset, options, manifest, stem, slfc_path, li_path, root, deadline, albedo, share_path,
                              indirect, r);
            if (root) write_file_atomic(stamp_path, stamp);
        }
        r.slfc_bytes = fs::file_size(slfc_path, ec);
        done_work += work[i];

        PackageObject po;
        po.name = o.surface.name;
        po.mesh = mesh_path;
        po.slfc = slfc_path;
        if (!o.btf.empty()) po.incoming = li_path, po.btf = o.btf, po.uv_scale = o.uv_scale;
        const SurfaceMaterial& mat = o.surface.material;
        po.material = mat;
        po.atlas_size = atlas[i];
        po.slfc_bytes = r.slfc_bytes;
        if (!mirror.empty()) {
            const Vec3f mean = mean_reflected_radiance(one, o.surface.mesh, options.seed);
            if (mirror_plane) {
                po.planar_mirror = PackageObject::Mirror{*mirror_plane, mean};
            } else {
                Vec3f lo = o.surface.mesh.positions.at(0), hi = lo;
                for (const Vec3f& p : o.surface.mesh.positions) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
                po.mirror_probe = PackageObject::Probe{0.5f * (lo + hi), mean};
            }
        }
        if (albedo) {
            po.albedo_detail = manifest.folder / "objects" / (stem + ".albedo.png");
            po.albedo_side = albedo->side;
            if (fs::is_regular_file(share_path, ec)) po.diffuse_share = share_path;
            po.albedo_gpu_bytes = albedo_chain_gpu_bytes(albedo_mip_chain(*albedo));
            if (root) write_albedo_png(po.albedo_detail, *albedo);
            r.albedo_side = albedo->side;
            r.albedo_gpu_bytes = po.albedo_gpu_bytes;
        }
        manifest.objects.push_back(po);
        report.objects.push_back(r);
    }
    for (const auto& s : scene.surfaces) {
        PackageSurface ps;
        ps.name = s.name;
        ps.mesh = manifest.folder / "meshes" / ("surface-" + file_stem(s.name) + ".obj");
        ps.emission = s.material.emission;
        if (root) write_obj(ps.mesh, triangle_mesh_of(s.mesh));
        manifest.surfaces.push_back(ps);
    }
    if (!root) {  // mpirun: the root puts the package into place
        dist::barrier();
        report.seconds = steady_seconds() - t_start;
        return report;
    }
    write_manifest(manifest);

    place_package(partial, out, report);
    report.seconds = steady_seconds() - t_start;
    dist::barrier();
    return report;
}

Vec3f mean_reflected_radiance(const Scene& scene, const Mesh& mesh, std::uint64_t seed, int samples) {
    SLF_CHECK(samples > 0 && !mesh.triangles.empty());
    std::vector<double> cdf;
    double area = 0;
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        const auto& tri = mesh.triangles[t];
        area += 0.5 * (mesh.positions[tri[1]] - mesh.positions[tri[0]]).cross(mesh.positions[tri[2]] - mesh.positions[tri[0]]).norm();
        cdf.push_back(area);
    }
    if (!(area > 0)) return Vec3f::Zero();
    const PathTracer tracer(scene);
    RayCount count;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int k = 0; k < samples; ++k) {
        Pcg32 rng(stream_key(seed, 0x6d6972726f72ull, static_cast<std::uint64_t>(k)));  // "mirror"
        const double pick = rng.next() * area;
        const std::size_t t = std::min<std::size_t>(std::lower_bound(cdf.begin(), cdf.end(), pick) - cdf.begin(), cdf.size() - 1);
        const auto& tri = mesh.triangles[t];
        Vec2f u = rng.next2();
        if (u.x() + u.y() > 1) u = Vec2f(1 - u.x(), 1 - u.y());
        const Vec3f p = mesh.positions[tri[0]] + u.x() * (mesh.positions[tri[1]] - mesh.positions[tri[0]]) +
                        u.y() * (mesh.positions[tri[2]] - mesh.positions[tri[0]]);
        // A viewer's direction, cosine-distributed about the face's normal; the ray it sees reflected.
        const Vec3f n = mesh.face_normal(t);
        if (!n.allFinite()) continue;  // a degenerate triangle (no area: hardly ever picked)
        const Vec2f v = rng.next2();
        const float r = std::sqrt(v.x()), phi = 2 * kPi * v.y();
        const Vec3f wo = Frame::from_normal(n).to_world(
            Vec3f(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1 - v.x()))));
        const Vec3f wi = 2 * n.dot(wo) * n - wo;
        const float offset = 1e-4f * std::max(1.0f, p.cwiseAbs().maxCoeff());
        const Vec3f li = tracer.camera(p + offset * n, wi, rng, count);
        if (li.allFinite()) sum += li.cast<double>();
    }
    return (sum / samples).cast<float>();
}

double swap_package_object(const fs::path& package, const std::string& object, const fs::path& btf_path, float uv_scale,
                           const PrecomputeOptions& options) {
    const double t0 = steady_seconds();
    PackageManifest m = read_package(package);
    PackageObject& o = m.objects[m.object_index(object)];
    if (o.incoming.empty())
        throw Error(package.string(), fmt::format("object '{}' precomputed with a BTF (it has a cached incoming SLF)", object),
                    "an object with an analytic material (re-run slf precompute with \"btf\" in its scene entry)");
    const ScenePreset preset = preset_of(options);
    const Btf btf = read_btf_exr(btf_path);
    const SurfaceLightField li = read_slf_exr(o.incoming);
    GenerateOptions g;
    g.uv_scale = uv_scale;
    check_incoming_input(li.provenance(), o.incoming.string());
    SurfaceLightField lo = generate(li, btf, BasisSpec::btf_lights(btf.lights()), preset.views, g, nullptr, btf_path.string());
    lo.set_provenance(outgoing_provenance(li.provenance(), li.directions().name(), btf_path.string(), uv_scale, "slf swap"));
    CompressResult c = compress(lo, compress_options_for(lo, preset, options.seed));
    SlfcWriteOptions wo;  // a zstd object stays one
    wo.zstd_level = options.zstd_level > 0 ? options.zstd_level : fs::exists(o.slfc) && slfc_is_zstd(o.slfc) ? kDefaultZstdLevel : 0;
    write_slfc(o.slfc, c.compressed, wo);
    std::error_code ec;
    o.btf = fs::absolute(btf_path);
    o.uv_scale = uv_scale;
    o.slfc_bytes = fs::file_size(o.slfc, ec);
    m.folder = fs::absolute(package);
    write_manifest(m);
    // The object's stamp no longer describes its .slfc: a precompute rerun would keep it.
    fs::remove(m.folder / "objects" / (file_stem(object) + ".done"), ec);
    return steady_seconds() - t0;
}

}  // namespace slf
