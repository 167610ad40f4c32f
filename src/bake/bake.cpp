#include "slf/bake/bake.h"
#include "slf/core/hash.h"
#include "slf/scene/albedo_atlas.h"

#include "slf/bake/checkpoint.h"
#include "slf/bake/direction_cells.h"
#include "slf/core/atomic_file.h"
#include "slf/core/colour.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"
#include "slf/dist/dist.h"
#include "slf/scene/atlas.h"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <mutex>

#include <unistd.h>

namespace slf {

namespace fs = std::filesystem;

namespace {

// A grid of items (texels or pixels) computed tile by tile, in parallel, with a checkpoint.
struct TiledJob {
    std::string stage;
    int width = 0, height = 0, tile = 16;
    std::size_t floats_per_item = 0;
    std::uint64_t identity = 0;
    std::uint64_t work_per_item = 1;  // progress units per active item
    std::string unit = "primary rays";
    std::function<bool(int, int)> active;
    std::function<void(int, int, float*, RayCount&)> compute;
    std::function<std::string()> note;  // optional: a running figure for the progress bar
};

std::vector<float> run_tiled_distributed(const TiledJob& job, const fs::path& checkpoint_path, BakeStats& stats);

std::vector<float> run_tiled(const TiledJob& job, const fs::path& checkpoint_path, BakeStats& stats) {
    if (dist::world().distributed()) return run_tiled_distributed(job, checkpoint_path, stats);
    const int tx = (job.width + job.tile - 1) / job.tile, ty = (job.height + job.tile - 1) / job.tile;
    const size_t tiles = static_cast<size_t>(tx) * ty;
    std::vector<std::vector<std::uint32_t>> items(tiles);
    std::uint64_t total_work = 0;
    for (int t = 0; t < static_cast<int>(tiles); ++t) {
        int x0 = (t % tx) * job.tile, y0 = (t / tx) * job.tile;
        for (int y = y0; y < std::min(y0 + job.tile, job.height); ++y)
            for (int x = x0; x < std::min(x0 + job.tile, job.width); ++x)
                if (job.active(x, y)) items[static_cast<size_t>(t)].push_back(static_cast<std::uint32_t>(y * job.width + x));
        total_work += items[static_cast<size_t>(t)].size() * job.work_per_item;
    }
    std::vector<float> data(static_cast<size_t>(job.width) * job.height * job.floats_per_item, 0.0f);
    std::vector<std::uint8_t> done(tiles, 0);
    std::unique_ptr<Checkpoint> ckpt;
    stats.tiles = tiles;
    if (!checkpoint_path.empty()) {
        ckpt = std::make_unique<Checkpoint>(checkpoint_path, job.identity, job.width, job.height, job.tile, job.floats_per_item);
        stats.tiles_resumed = ckpt->resume(data, done, items);
        if (stats.tiles_resumed)
            progress_message(
                fmt::format("{}: resuming, {} of {} tiles from {}", job.stage, stats.tiles_resumed, tiles, checkpoint_path.string()));
    }
    std::vector<std::uint32_t> todo;
    std::uint64_t todo_work = 0;
    for (size_t t = 0; t < tiles; ++t)
        if (!done[t] && !items[t].empty())
            todo.push_back(static_cast<std::uint32_t>(t)), todo_work += items[t].size() * job.work_per_item;
        else if (!done[t] && ckpt) ckpt->append(static_cast<std::uint32_t>(t), {});
    (void)total_work;
    Progress progress(job.stage, todo_work, job.unit);
    std::mutex mutex;
    std::atomic<std::uint64_t> rays{0}, paths{0}, shadow_rays{0};
    auto t0 = std::chrono::steady_clock::now();
    parallel_for(todo.size(), 1, [&](size_t b, size_t e) {
        for (size_t i = b; i < e; ++i) {
            const std::uint32_t t = todo[i];
            const auto& its = items[t];
            std::vector<float> values(its.size() * job.floats_per_item);
            RayCount rc;
            for (size_t k = 0; k < its.size(); ++k) {
                int x = static_cast<int>(its[k] % static_cast<std::uint32_t>(job.width));
                int y = static_cast<int>(its[k] / static_cast<std::uint32_t>(job.width));
                job.compute(x, y, &values[k * job.floats_per_item], rc);
            }
            {
                std::lock_guard lock(mutex);
                for (size_t k = 0; k < its.size(); ++k)
                    std::memcpy(&data[static_cast<size_t>(its[k]) * job.floats_per_item], &values[k * job.floats_per_item],
                                job.floats_per_item * sizeof(float));
                if (ckpt) ckpt->append(t, values);
            }
            rays += rc.rays;
            shadow_rays += rc.shadow_rays;
            paths += rc.paths;
            progress.add(its.size() * job.work_per_item);
            if (job.note) progress.note(job.note());
        }
    });
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stats.rays = rays.load();
    stats.shadow_rays = shadow_rays.load();
    stats.paths = paths.load();
    progress.finish(fmt::format("{:.4g} rays in all ({:.3g} rays/s incl. bounces and shadow rays)", static_cast<double>(stats.rays),
                                stats.rays_per_second()));
    return data;
}

// run_tiled over the processes of dist::world(): tiles are handed out dynamically (a rank asks
// the work queue for the next one), every finished tile is sent to the root, which keeps the
// checkpoint (records from every rank; a rerun with any process count resumes from it) and the
// result. Every texel draws from its own random streams, so which rank computes a tile does not
// change its values: the root's result has the bits of a one-process run. Other ranks return
// an empty vector.
std::vector<float> run_tiled_distributed(const TiledJob& job, const fs::path& checkpoint_path, BakeStats& stats) {
    const bool root = dist::world().is_root();
    const int tx = (job.width + job.tile - 1) / job.tile, ty = (job.height + job.tile - 1) / job.tile;
    const size_t tiles = static_cast<size_t>(tx) * ty;
    std::vector<std::vector<std::uint32_t>> items(tiles);
    for (int t = 0; t < static_cast<int>(tiles); ++t) {
        int x0 = (t % tx) * job.tile, y0 = (t / tx) * job.tile;
        for (int y = y0; y < std::min(y0 + job.tile, job.height); ++y)
            for (int x = x0; x < std::min(x0 + job.tile, job.width); ++x)
                if (job.active(x, y)) items[static_cast<size_t>(t)].push_back(static_cast<std::uint32_t>(y * job.width + x));
    }
    std::vector<float> data;
    std::unique_ptr<Checkpoint> ckpt;
    std::vector<std::uint32_t> todo;
    std::uint64_t todo_work = 0, resumed = 0;
    stats.tiles = tiles;
    if (root) {
        data.assign(static_cast<size_t>(job.width) * job.height * job.floats_per_item, 0.0f);
        std::vector<std::uint8_t> done(tiles, 0);
        if (!checkpoint_path.empty()) {
            ckpt = std::make_unique<Checkpoint>(checkpoint_path, job.identity, job.width, job.height, job.tile, job.floats_per_item);
            resumed = ckpt->resume(data, done, items);
            if (resumed)
                progress_message(
                    fmt::format("{}: resuming, {} of {} tiles from {}", job.stage, resumed, tiles, checkpoint_path.string()));
        }
        for (size_t t = 0; t < tiles; ++t)
            if (!done[t] && !items[t].empty())
                todo.push_back(static_cast<std::uint32_t>(t)), todo_work += items[t].size() * job.work_per_item;
            else if (!done[t] && ckpt) ckpt->append(static_cast<std::uint32_t>(t), {});
    }
    dist::broadcast(todo);
    dist::broadcast(&resumed, sizeof resumed);
    stats.tiles_resumed = resumed;
    Progress progress(fmt::format("{} ({} processes)", job.stage, dist::world().size), todo_work, job.unit);
    // The root files a finished tile: its values into the result, a record into the checkpoint.
    auto file_tile = [&](std::uint32_t t, const std::vector<float>& values) {
        const auto& its = items[t];
        SLF_CHECK(values.size() == its.size() * job.floats_per_item, "tile {}: {} values", t, values.size());
        for (size_t k = 0; k < its.size(); ++k)
            std::memcpy(&data[static_cast<size_t>(its[k]) * job.floats_per_item], &values[k * job.floats_per_item],
                        job.floats_per_item * sizeof(float));
        if (ckpt) ckpt->append(t, values);
        progress.add(its.size() * job.work_per_item);
    };
    auto file_message = [&](const dist::Message& m) {
        std::uint32_t t = 0;
        SLF_CHECK(m.bytes.size() >= sizeof t);
        std::memcpy(&t, m.bytes.data(), sizeof t);
        SLF_CHECK(t < tiles, "tile {} from rank {}", t, m.source);
        std::vector<float> values((m.bytes.size() - sizeof t) / sizeof(float));
        std::memcpy(values.data(), m.bytes.data() + sizeof t, values.size() * sizeof(float));
        file_tile(t, values);
    };
    RayCount total;
    auto t0 = std::chrono::steady_clock::now();
    std::size_t mine = 0, received = 0;
    {
        dist::WorkQueue queue(todo.size());
        while (auto next = queue.next()) {
            const std::uint32_t t = todo[static_cast<size_t>(*next)];
            const auto& its = items[t];
            std::vector<float> values(its.size() * job.floats_per_item);
            std::vector<RayCount> counts(its.size());
            // The threads of this rank share the tile, one texel each.
            parallel_for(its.size(), 1, [&](size_t b, size_t e) {
                for (size_t k = b; k < e; ++k) {
                    int x = static_cast<int>(its[k] % static_cast<std::uint32_t>(job.width));
                    int y = static_cast<int>(its[k] / static_cast<std::uint32_t>(job.width));
                    job.compute(x, y, &values[k * job.floats_per_item], counts[k]);
                }
            });
            for (const auto& rc : counts) total.rays += rc.rays, total.shadow_rays += rc.shadow_rays, total.paths += rc.paths;
            if (root && job.note) progress.note(job.note());  // this rank's texels
            ++mine;
            if (root) {
                file_tile(t, values);
                while (auto m = dist::poll_root()) file_message(*m), ++received;
            } else {
                std::vector<std::uint8_t> bytes(sizeof t + values.size() * sizeof(float));
                std::memcpy(bytes.data(), &t, sizeof t);
                std::memcpy(bytes.data() + sizeof t, values.data(), values.size() * sizeof(float));
                dist::send_to_root(std::move(bytes));
            }
        }
        if (root) {
            // Every tile the root did not compute comes from another rank.
            const std::uint64_t others = todo.size() - mine;
            for (; received < others; ++received) file_message(dist::receive_root());
        } else {
            dist::complete_sends();
        }
    }
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stats.rays = dist::sum(total.rays);
    stats.shadow_rays = dist::sum(total.shadow_rays);
    stats.paths = dist::sum(total.paths);
    progress.finish(fmt::format("{:.4g} rays in all ({:.3g} rays/s incl. bounces and shadow rays)", static_cast<double>(stats.rays),
                                stats.rays_per_second()));
    return data;
}

// The stream of a texel's coverage rays: past every direction index and the shared stream.
constexpr std::uint64_t kCoverageStream = (std::uint64_t(1) << 32) + 1;

// A second, collective stage of an atlas job (the adaptive bake's refinement): called on every
// rank with the root's values (empty elsewhere) and the root's covered-texel mask, before the
// covered texels are filled; updates the values in place and adds its work to the stats.
using RefineStage = std::function<void(std::vector<float>& data, const std::vector<std::uint8_t>& covered, BakeStats& stats)>;

// Texels of the atlas covered by other geometry (BakeOptions::hide_covered), 1 where covered.
std::vector<std::uint8_t> covered_texels(const AtlasSampling& atlas, const PathTracer& tracer, const BakeOptions& o) {
    std::vector<std::uint8_t> covered(atlas.valid.size(), 0);
    const float near = 0.5f * median_texel_spacing(atlas);
    if (near > 0)
        parallel_for(covered.size(), 64, [&](std::size_t b, std::size_t e) {
            for (std::size_t t = b; t < e; ++t) {
                if (!atlas.valid[t]) continue;
                Pcg32 rng(stream_key(o.seed, t, kCoverageStream));
                covered[t] = tracer.covered_fraction(atlas.texels[t], kCoverageRays, near, rng) >= kCoveredFraction;
            }
        });
    return covered;
}

// Runs a per-texel job over the atlas and collects its values into an SLF with the atlas's mask;
// covered texels (o.hide_covered) filled from their visible neighbours. A job whose items hold
// `extra` floats after the SLF's 3 x directions returns them in *extras (W x H x extra), filled
// alike. `refine`, when given, runs between the job and the fill (RefineStage).
SurfaceLightField run_atlas_job(const TiledJob& job, const AtlasSampling& atlas, const PathTracer& tracer, const BakeOptions& o,
                                BakeStats* stats_out, std::size_t extra = 0, std::vector<float>* extras = nullptr,
                                const RefineStage* refine = nullptr) {
    BakeStats stats;
    std::vector<float> data = run_tiled(job, o.checkpoint, stats);
    std::vector<std::uint8_t> covered;
    if (!data.empty() && o.hide_covered) covered = covered_texels(atlas, tracer, o);
    if (refine) (*refine)(data, covered, stats);
    if (stats_out) *stats_out = stats;
    if (data.empty()) return {};  // a rank other than the root of a distributed bake
    SurfaceLightField slf(o.width, o.height, o.directions);
    const std::size_t own = job.floats_per_item - extra;
    SLF_CHECK(own == slf.texel_stride());
    if (extra == 0) {
        std::memcpy(slf.data(), data.data(), data.size() * sizeof(float));
    } else {
        extras->assign(slf.texel_count() * extra, 0.0f);
        for (std::size_t t = 0; t < slf.texel_count(); ++t) {
            const float* item = &data[t * job.floats_per_item];
            std::copy(item, item + own, slf.data() + t * own);
            std::copy(item + own, item + job.floats_per_item, extras->data() + t * extra);
        }
    }
    for (size_t t = 0; t < slf.texel_count(); ++t) slf.set_valid(t, atlas.valid[t] != 0);
    // An object covered everywhere (a face hidden under another) keeps its texels: no visible
    // neighbour could fill them.
    const std::size_t n_covered = static_cast<std::size_t>(std::count(covered.begin(), covered.end(), std::uint8_t(1)));
    if (n_covered > 0 && n_covered < slf.valid_count()) {
        // Covered texels take their visible atlas neighbours' mean, ring by ring inwards, and
        // stay valid: the hidden part continues its visible surroundings.
        std::vector<std::uint8_t> visible = slf.mask();
        for (std::size_t t = 0; t < covered.size(); ++t) visible[t] &= covered[t] ? 0 : 1;
        const int rings = std::max(slf.width(), slf.height());
        dilate_gutter(slf.data(), slf.texel_stride(), slf.width(), slf.height(), visible, rings, &covered);
        if (extra) dilate_gutter(extras->data(), extra, slf.width(), slf.height(), visible, rings, &covered);
        stats.covered_texels = n_covered;
    }
    if (stats_out) *stats_out = stats;
    return slf;
}

}  // namespace

namespace {

std::uint64_t options_identity(const std::string& mode, const Scene& scene, const BakeOptions& o) {
    std::uint64_t h = fnv1a(kFnv1aOffset, mode);
    std::uint64_t d = scene.digest();
    h = fnv1a(h, &d, sizeof d);
    h = fnv1a(h, o.directions.name());
    std::int64_t v[6] = {o.width, o.height, o.spp, static_cast<std::int64_t>(o.seed), o.max_depth, o.tile};
    h = fnv1a(h, v, sizeof v);
    for (const auto& dir : o.directions.directions()) h = fnv1a(h, dir.data(), sizeof(Vec3f));
    if (o.target_error > 0) {  // adaptive: other values in the checkpoint's texels
        const float a[2] = {o.target_error, static_cast<float>(o.max_spp)};
        h = fnv1a(h, a, sizeof a);
    }
    if (o.leave_out_mirror) h = fnv1a(h, "leave out mirror");
    return h;
}

std::uint64_t material_identity(std::uint64_t h, const SurfaceMaterial& m) {
    float v[9] = {m.diffuse.x(), m.diffuse.y(),  m.diffuse.z(),  m.mirror,      m.specular,
                  m.roughness,   m.emission.x(), m.emission.y(), m.emission.z()};
    return fnv1a(h, v, sizeof v);
}

void check_options(const BakeOptions& o) {
    SLF_CHECK(!o.burley_diffuse, "Burley's diffuse is for pictures of an analytic material only (bake_image)");
    SLF_CHECK(o.width > 0 && o.height > 0 && o.spp > 0 && o.tile > 0 && o.max_depth > 0);
    SLF_CHECK(!o.directions.empty());
    SLF_CHECK(o.target_error >= 0 && o.max_spp >= 0);
    SLF_CHECK(!o.leave_out_mirror || o.shared_directions, "leave_out_mirror needs shared directions");
}

// A direction in the texel's upper hemisphere (rim directions lifted off the horizon).
Vec3f above_horizon(Vec3f d) {
    if (d.z() >= DirectionCells::kHorizonLift) return d;
    d.z() = DirectionCells::kHorizonLift;
    float xy = std::hypot(d.x(), d.y()), target = std::sqrt(1 - d.z() * d.z());
    if (xy > 0) d.x() *= target / xy, d.y() *= target / xy;
    return d;
}

}  // namespace

namespace {

// What bake_incoming / bake_outgoing write into their SLF (docs/file-formats.md, "Provenance").
Provenance bake_provenance(const Scene& scene, SlfKind kind) {
    Provenance p;
    p.kind = kind;
    p.scene = scene.name;
    p.scene_hash = format_digest(scene.digest());
    p.mesh_hash = mesh_hash(scene.object.mesh.positions, scene.object.mesh.uvs, scene.object.mesh.triangles);
    return p;
}

// PathTracerOptions::fast_build for a bake of `samples` per valid texel of `atlas` in `scene`.
bool fast_build_for(const Scene& scene, const AtlasSampling& atlas, double samples) {
    double triangles = static_cast<double>(scene.object.mesh.triangles.size());
    for (const auto& s : scene.surfaces) triangles += static_cast<double>(s.mesh.triangles.size());
    return fast_build_pays(static_cast<double>(atlas.valid_count()) * samples, triangles);
}

}  // namespace

SurfaceLightField bake_incoming(const Scene& scene, const BakeOptions& o, BakeStats* stats_out) {
    check_options(o);
    AtlasSampling atlas = sample_atlas(scene.object.mesh, o.width, o.height, scene.name + ": object");
    PathTracerOptions po;
    po.max_depth = o.max_depth;
    po.object_material = scene.object.material;  // the object as the rest of the scene sees it
    po.fast_build = fast_build_for(scene, atlas, static_cast<double>(o.directions.size()) * o.spp);
    PathTracer tracer(scene, po);
    DirectionCells cells(o.directions);
    const size_t dcount = o.directions.size();
    TiledJob job;
    job.stage = "bake incoming";
    job.width = o.width, job.height = o.height, job.tile = o.tile;
    job.floats_per_item = dcount * 3;
    job.identity = options_identity("incoming", scene, o);
    job.work_per_item = dcount * static_cast<std::uint64_t>(o.spp);
    job.active = [&](int x, int y) { return atlas.valid[static_cast<size_t>(y) * o.width + x] != 0; };
    job.compute = [&](int x, int y, float* out, RayCount& rc) {
        const size_t t = static_cast<size_t>(y) * o.width + x;
        const AtlasTexel& texel = atlas.texels[t];
        for (size_t d = 0; d < dcount; ++d) {
            Pcg32 rng(stream_key(o.seed, t, d));
            Vec2f shift = rng.next2();
            Vec3f sum = Vec3f::Zero();
            for (int s = 0; s < o.spp; ++s) {
                CellSample cs = cells.sample(d, r2_point(static_cast<std::uint32_t>(s), shift));
                if (cs.weight <= 0) continue;
                sum += cs.weight * tracer.incident(texel, texel.frame.to_world(cs.dir_local), rng, rc);
            }
            sum /= static_cast<float>(o.spp);
            out[3 * d] = sum.x(), out[3 * d + 1] = sum.y(), out[3 * d + 2] = sum.z();
        }
    };
    SurfaceLightField slf = run_atlas_job(job, atlas, tracer, o, stats_out);
    slf.set_provenance(bake_provenance(scene, SlfKind::Incoming));
    return slf;
}

namespace {

// The random stream of a texel's shared samples: past every direction index.
constexpr std::uint64_t kSharedStream = std::uint64_t(1) << 32;

// Texel t's indirect irradiance from light tracing (BakeOptions::indirect_irradiance), or null.
const Vec3f* indirect_at(const BakeOptions& o, std::size_t t) {
    return o.indirect_irradiance && !o.indirect_irradiance->empty() ? &(*o.indirect_irradiance)[t] : nullptr;
}

// The shared estimator's work for the rays of `spp` per direction over `directions` directions:
// the non-mirror fraction of them as shared samples, the mirror fraction per direction.
struct SharedBudget {
    int samples = 0, mirror_samples = 0;
};
SharedBudget shared_budget(const SurfaceMaterial& m, std::size_t directions, int spp, bool leave_out_mirror) {
    const double total = static_cast<double>(directions) * spp;
    SharedBudget b;
    if (m.mirror < 1) b.samples = static_cast<int>(std::max(1.0, std::round(total * (1 - m.mirror))));
    if (m.mirror > 0 && !leave_out_mirror) b.mirror_samples = std::max(1, static_cast<int>(std::lround(spp * m.mirror)));
    return b;
}

// One texel's batches of shared samples: radiance sums and the luminance moments of the error
// estimate.
struct TexelBatches {
    std::vector<double> sum, lum, lum_sq;  // 3 x directions; per direction
    std::vector<double> lambert;           // 3 (the Lambertian term's sum; textured objects) or none
    double view_mean = 0, view_mean_sq = 0;
    int n = 0;
    TexelBatches(std::size_t directions, bool with_lambert)
        : sum(3 * directions, 0.0), lum(directions, 0.0), lum_sq(directions, 0.0), lambert(with_lambert ? 3 : 0, 0.0) {}
    // A batch's radiance (3 x directions) and, with_lambert, its Lambertian term after it.
    void add(const float* batch) {
        const std::size_t dcount = lum.size();
        double m = 0;
        for (std::size_t d = 0; d < dcount; ++d) {
            const Vec3f c(batch[3 * d], batch[3 * d + 1], batch[3 * d + 2]);
            for (int k = 0; k < 3; ++k) sum[3 * d + k] += c[k];
            const double y = luminance(c);
            lum[d] += y, lum_sq[d] += y * y, m += y;
        }
        m /= static_cast<double>(dcount);
        view_mean += m, view_mean_sq += m * m;
        for (std::size_t k = 0; k < lambert.size(); ++k) lambert[k] += batch[3 * dcount + k];
        ++n;
    }
    // Sample variance between batches of each direction's luminance, averaged over the directions.
    double direction_variance() const {
        if (n < 2) return 0;
        double v = 0;
        for (std::size_t d = 0; d < lum.size(); ++d) v += std::max(0.0, lum_sq[d] - lum[d] * lum[d] / n) / (n - 1);
        return v / static_cast<double>(lum.size());
    }
    // Sample variance between batches of the view-mean luminance.
    double view_mean_variance() const { return n < 2 ? 0 : std::max(0.0, view_mean_sq - view_mean * view_mean / n) / (n - 1); }
    double mean() const { return n > 0 ? view_mean / n : 0; }
    // Writes the mean radiance and, after it, {view-mean variance, direction variance, mean
    // luminance, batches} (kBatchExtras floats), then the mean Lambertian term (with_lambert).
    void write(float* out) const {
        for (std::size_t i = 0; i < sum.size(); ++i) out[i] = n > 0 ? static_cast<float>(sum[i] / n) : 0.0f;
        float* e = out + sum.size();
        e[0] = static_cast<float>(view_mean_variance()), e[1] = static_cast<float>(direction_variance());
        e[2] = static_cast<float>(mean()), e[3] = static_cast<float>(n);
        for (std::size_t k = 0; k < lambert.size(); ++k) e[4 + k] = n > 0 ? static_cast<float>(lambert[k] / n) : 0.0f;
    }
};
constexpr std::size_t kBatchExtras = 4;
constexpr std::size_t kLambertFloats = 3;  // a textured object's texel items: its Lambertian term (RGB)

// The Lambertian term's share of each valid texel's view-mean radiance, per channel (BakeStats::
// diffuse_share): `lambert` holds the term at `offset` of every `stride` floats, texel-major.
std::vector<Vec3f> lambert_share(const SurfaceLightField& slf, const std::vector<float>& lambert, std::size_t stride,
                                 std::size_t offset) {
    std::vector<Vec3f> share(slf.texel_count(), Vec3f::Zero());
    const std::size_t dcount = slf.direction_count();
    for (std::size_t t = 0; t < slf.texel_count(); ++t) {
        if (!slf.valid(t)) continue;
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (std::size_t d = 0; d < dcount; ++d) mean += slf.radiance(t, d).cast<double>();
        mean /= static_cast<double>(dcount);
        for (int c = 0; c < 3; ++c) {
            const double l = lambert[t * stride + offset + static_cast<std::size_t>(c)];
            share[t][c] = mean[c] > 0 ? static_cast<float>(std::clamp(l / mean[c], 0.0, 1.0)) : 1.0f;
        }
    }
    return share;
}

// The random stream of a texel's adaptive batches after the first pass: past the coverage stream.
constexpr std::uint64_t kAdaptiveStream = (std::uint64_t(1) << 32) + 2;

// The adaptive outgoing bake (BakeOptions::target_error), in two passes. The first gives every
// texel the minimum, min_batches batches. Each texel's batch count is then chosen from its
// neighbours' first pass only -- the pooled relative variance of the valid, uncovered texels in
// the 5 x 5 atlas window around it, the texel itself left out -- so the choice does not depend on
// its own samples and the mean of all its batches stays unbiased (stopping on a texel's own running
// error would not: a texel that has not met its rare bright paths yet looks converged and stops
// low). The second pass draws the extra batches from another stream, until the deadline.
SurfaceLightField bake_adaptive(TiledJob& job, const AtlasSampling& atlas, const PathTracer& tracer, const SurfaceMaterial& material,
                                const std::vector<Vec3f>& wo_local, const std::vector<Vec3f>& albedo, const BakeOptions& o,
                                BakeStats* stats_out) {
    const bool with_lambert = !albedo.empty();  // textured: the Lambertian term too (BakeStats::diffuse_share)
    const std::size_t dcount = wo_local.size(), extras_per_texel = kBatchExtras + (with_lambert ? kLambertFloats : 0);
    const std::size_t stride = 3 * dcount + extras_per_texel;
    const int batch_spp = adaptive_batch_spp(o.spp);
    const int min_batches = std::max(kMinAdaptiveBatches, (o.spp + batch_spp - 1) / batch_spp);
    const int max_spp = o.max_spp > 0 ? o.max_spp : kDefaultMaxSppFactor * o.spp;
    const int max_batches = std::max(min_batches, max_spp / batch_spp);
    const SharedBudget shared = shared_budget(material, dcount, batch_spp, o.leave_out_mirror);
    const DirectionCells cells(o.directions);
    const double target2 = static_cast<double>(o.target_error) * o.target_error;
    auto run_batches = [&](std::size_t t, std::uint64_t stream, int count, bool stop_at_deadline, RayCount& rc) {
        Pcg32 rng(stream_key(o.seed, t, stream));
        std::vector<float> batch(3 * dcount + (with_lambert ? kLambertFloats : 0));
        TexelBatches tb(dcount, with_lambert);
        Vec3f lambert = Vec3f::Zero();
        for (int k = 0; k < count; ++k) {
            if (stop_at_deadline && o.deadline && std::chrono::steady_clock::now() >= *o.deadline) break;
            tracer.outgoing_shared(atlas.texels[t], wo_local, &cells, shared.samples, shared.mirror_samples, rng, rc, batch.data(),
                                   albedo.empty() ? nullptr : &albedo[t], with_lambert ? &lambert : nullptr, indirect_at(o, t));
            if (with_lambert) std::copy(lambert.data(), lambert.data() + 3, batch.data() + 3 * dcount);
            tb.add(batch.data());
        }
        return tb;
    };
    // Running figures for the progress line: the texels' own estimated relative errors.
    std::atomic<std::uint64_t> texels_done{0}, batches_done{0};
    std::atomic<double> error_squares{0};
    auto note = [&](const TexelBatches& tb, int total_batches) {
        const double m = tb.mean();
        const double e2 = m > 0 ? tb.direction_variance() / (total_batches * m * m) : 0.0;
        texels_done += 1, batches_done += static_cast<std::uint64_t>(total_batches), error_squares += e2;
    };
    auto note_text = [&] {
        const double k = static_cast<double>(texels_done.load());
        if (k == 0) return std::string();
        return fmt::format("error {:.2g} (target {:.2g}), {:.3g} spp", std::sqrt(error_squares.load() / k), o.target_error,
                           static_cast<double>(batches_done.load()) * batch_spp / k);
    };

    job.floats_per_item = stride;
    if (with_lambert) job.identity = fnv1a(job.identity, "lambert term");
    job.work_per_item = dcount * static_cast<std::uint64_t>(min_batches) * batch_spp;
    job.compute = [&](int x, int y, float* out, RayCount& rc) {
        const std::size_t t = static_cast<std::size_t>(y) * o.width + x;
        const TexelBatches tb = run_batches(t, kSharedStream, min_batches, false, rc);
        tb.write(out);
        note(tb, min_batches);
    };
    job.note = note_text;

    bool cut_short = false;
    std::vector<int> batches;  // per texel after both passes (root)
    const RefineStage refine = [&](std::vector<float>& data, const std::vector<std::uint8_t>& covered, BakeStats& stats) {
        const int w = o.width, h = o.height;
        const std::size_t texels = static_cast<std::size_t>(w) * h;
        // Extra batches per texel, chosen on the root from the neighbours' first pass.
        std::vector<std::int32_t> extra(texels, 0);
        if (!data.empty()) {
            auto usable = [&](std::size_t q) { return atlas.valid[q] && (covered.empty() || !covered[q]); };
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    const std::size_t t = static_cast<std::size_t>(y) * w + x;
                    if (!usable(t)) continue;
                    double var = 0, mean2 = 0;
                    for (int dy = -2; dy <= 2; ++dy)
                        for (int dx = -2; dx <= 2; ++dx) {
                            const int qx = x + dx, qy = y + dy;
                            if ((dx == 0 && dy == 0) || qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
                            const std::size_t q = static_cast<std::size_t>(qy) * w + qx;
                            if (!usable(q)) continue;
                            const float* e = &data[q * stride + 3 * dcount];
                            var += e[1], mean2 += static_cast<double>(e[2]) * e[2];
                        }
                    if (!(mean2 > 0)) continue;
                    // Relative variance of the mean of n batches: var / (n mean^2) <= target^2.
                    const double needed = std::ceil(var / (mean2 * target2));
                    const int n = static_cast<int>(
                        std::clamp(needed, static_cast<double>(min_batches), static_cast<double>(max_batches)));
                    extra[t] = n - min_batches;
                }
        }
        dist::broadcast(extra);
        TiledJob second = job;
        second.stage = "bake outgoing, adaptive";
        second.identity = fnv1a(job.identity, "adaptive second pass");
        second.work_per_item = 1;  // the texels' extra batches vary
        second.unit = "texels";
        second.active = [&](int x, int y) { return extra[static_cast<std::size_t>(y) * w + x] > 0; };
        std::atomic<bool> late{false};
        second.compute = [&](int x, int y, float* out, RayCount& rc) {
            const std::size_t t = static_cast<std::size_t>(y) * w + x;
            const TexelBatches tb = run_batches(t, kAdaptiveStream, extra[t], true, rc);
            if (tb.n < extra[t]) late = true;
            tb.write(out);
            note(tb, min_batches + tb.n);
        };
        texels_done = 0, batches_done = 0, error_squares = 0;
        BakeStats second_stats;
        // Removed with the first pass's by remove_checkpoint().
        const fs::path checkpoint = o.checkpoint.empty() ? fs::path() : fs::path(o.checkpoint.string() + ".adaptive");
        const std::vector<float> more = run_tiled(second, checkpoint, second_stats);
        stats.rays += second_stats.rays, stats.shadow_rays += second_stats.shadow_rays, stats.paths += second_stats.paths;
        stats.seconds += second_stats.seconds;
        cut_short = dist::sum(late.load() ? 1 : 0) > 0;
        if (data.empty()) return;
        // Both passes' batches pooled, per texel.
        batches.assign(texels, 0);
        for (std::size_t t = 0; t < texels; ++t) {
            if (!atlas.valid[t]) continue;
            float* a = &data[t * stride];
            const float* b = &more[t * stride];
            float* ea = a + 3 * dcount;
            const float* eb = b + 3 * dcount;
            const double n1 = ea[3], n2 = extra[t] > 0 ? eb[3] : 0.0, n = n1 + n2;
            batches[t] = static_cast<int>(n);
            if (n2 == 0) continue;
            for (std::size_t i = 0; i < 3 * dcount; ++i) a[i] = static_cast<float>((n1 * a[i] + n2 * b[i]) / n);
            for (std::size_t i = 3 * dcount + kBatchExtras; i < stride; ++i) a[i] = static_cast<float>((n1 * a[i] + n2 * b[i]) / n);
            // Pooled variances (the passes estimate the same mean) and the mean luminance.
            const double dof = (n1 - 1) + std::max(0.0, n2 - 1);
            ea[0] = static_cast<float>(((n1 - 1) * ea[0] + std::max(0.0, n2 - 1) * eb[0]) / dof);
            ea[1] = static_cast<float>(((n1 - 1) * ea[1] + std::max(0.0, n2 - 1) * eb[1]) / dof);
            ea[2] = static_cast<float>((n1 * ea[2] + n2 * eb[2]) / n);
            ea[3] = static_cast<float>(n);
        }
    };

    std::vector<float> extras;
    BakeStats stats;
    SurfaceLightField slf = run_atlas_job(job, atlas, tracer, o, &stats, extras_per_texel, &extras, &refine);
    if (!extras.empty()) {
        stats.variance.assign(slf.texel_count(), 0.0f);
        stats.relative_error.assign(slf.texel_count(), 0.0f);
        stats.spp.assign(slf.texel_count(), 0.0f);
        double spp_sum = 0, e2_sum = 0;
        std::size_t valid = 0;
        for (std::size_t t = 0; t < slf.texel_count(); ++t) {
            if (!slf.valid(t)) continue;
            const float* e = &extras[t * extras_per_texel];
            const double n = std::max(1.0f, e[3]);
            // Of the estimate (the mean of n batches): the view mean's variance and the relative
            // standard error of the directions' radiance.
            stats.variance[t] = static_cast<float>(e[0] / n);
            const double rel = e[2] > 0 ? std::sqrt(e[1] / n) / e[2] : 0.0;
            stats.relative_error[t] = static_cast<float>(rel);
            stats.spp[t] = static_cast<float>(n * batch_spp);
            ++valid, spp_sum += n * batch_spp, e2_sum += rel * rel;
            if (e[3] >= static_cast<float>(max_batches)) ++stats.texels_at_max;
        }
        stats.mean_spp = valid ? spp_sum / static_cast<double>(valid) : 0;
        stats.rms_relative_error = valid ? std::sqrt(e2_sum / static_cast<double>(valid)) : 0;
    }
    stats.deadline_reached = cut_short;
    if (with_lambert && !extras.empty()) stats.diffuse_share = lambert_share(slf, extras, extras_per_texel, kBatchExtras);
    if (stats_out) *stats_out = stats;
    return slf;
}

// The outgoing bake for an analytic material or (btf set) a BTF.
SurfaceLightField bake_outgoing_impl(const Scene& scene, const SurfaceMaterial& material, const Btf* btf, float uv_scale,
                                     std::uint64_t identity, const BakeOptions& o, BakeStats* stats_out) {
    check_options(o);
    if (o.indirect_irradiance && !o.indirect_irradiance->empty()) {
        if (btf || !o.shared_directions)
            throw Error(scene.name, "indirect light from light tracing: an analytic material with shared view directions",
                        btf ? "a BTF" : "independent view directions");
        SLF_CHECK(o.indirect_irradiance->size() == static_cast<std::size_t>(o.width) * o.height,
                  "{} texels of indirect irradiance for {} x {}", o.indirect_irradiance->size(), o.width, o.height);
    }
    if (o.target_error > 0 && (btf || !o.shared_directions))
        throw Error(scene.name, "adaptive sampling (a target error): an analytic material with shared view directions",
                    btf ? "a BTF" : "independent view directions");
    AtlasSampling atlas = sample_atlas(scene.object.mesh, o.width, o.height, scene.name + ": object");
    PathTracerOptions po;
    po.max_depth = o.max_depth;
    po.object_material = material;
    po.object_btf = btf;
    po.btf_uv_scale = uv_scale;
    po.fast_build = fast_build_for(scene, atlas, static_cast<double>(o.directions.size()) * o.spp);
    PathTracer tracer(scene, po);
    const size_t dcount = o.directions.size();
    TiledJob job;
    job.stage = "bake outgoing";
    job.width = o.width, job.height = o.height, job.tile = o.tile;
    job.floats_per_item = dcount * 3;
    job.identity = identity;
    job.work_per_item = dcount * static_cast<std::uint64_t>(o.spp);
    job.active = [&](int x, int y) { return atlas.valid[static_cast<size_t>(y) * o.width + x] != 0; };
    std::vector<Vec3f> wo_local(dcount);
    for (size_t d = 0; d < dcount; ++d) wo_local[d] = above_horizon(o.directions.direction(d));
    // A diffuse texture: each texel's albedo is the mean over its footprint (the albedo detail
    // atlas box-filtered to the SLF's texels), which the renderers' detail ratio divides by.
    const std::vector<Vec3f> albedo = btf ? std::vector<Vec3f>()
                                          : texel_albedo(scene.object.mesh, material, o.width, o.height, o.albedo_max_side);
    if (!albedo.empty() && o.albedo_max_side != kMaxAlbedoAtlasSide) job.identity = fnv1a(job.identity, &o.albedo_max_side, sizeof(int));
    if (indirect_at(o, 0))
        job.identity = fnv1a(job.identity, o.indirect_irradiance->data(), o.indirect_irradiance->size() * sizeof(Vec3f));
    auto texel_diffuse = [&](size_t t) { return albedo.empty() ? nullptr : &albedo[t]; };
    if (!btf && o.shared_directions && o.target_error > 0) {
        SurfaceLightField slf = bake_adaptive(job, atlas, tracer, material, wo_local, albedo, o, stats_out);
        slf.set_provenance(bake_provenance(scene, SlfKind::Reference));
        return slf;
    }
    if (!btf && o.shared_directions) {
        const SharedBudget shared = shared_budget(material, dcount, o.spp, o.leave_out_mirror);
        const DirectionCells cells(o.directions);
        // A textured object's items carry its Lambertian term after the radiance (diffuse_share).
        const bool with_lambert = !albedo.empty();
        if (with_lambert) job.floats_per_item += kLambertFloats, job.identity = fnv1a(job.identity, "lambert term");
        job.compute = [&](int x, int y, float* out, RayCount& rc) {
            const size_t t = static_cast<size_t>(y) * o.width + x;
            Pcg32 rng(stream_key(o.seed, t, kSharedStream));
            Vec3f lambert = Vec3f::Zero();
            tracer.outgoing_shared(atlas.texels[t], wo_local, &cells, shared.samples, shared.mirror_samples, rng, rc, out,
                                   texel_diffuse(t), with_lambert ? &lambert : nullptr, indirect_at(o, t));
            if (with_lambert) std::copy(lambert.data(), lambert.data() + 3, out + 3 * dcount);
        };
        std::vector<float> extras;
        SurfaceLightField slf = run_atlas_job(job, atlas, tracer, o, stats_out, with_lambert ? kLambertFloats : 0,
                                              with_lambert ? &extras : nullptr);
        if (stats_out && with_lambert && !extras.empty()) stats_out->diffuse_share = lambert_share(slf, extras, kLambertFloats, 0);
        slf.set_provenance(bake_provenance(scene, SlfKind::Reference));
        return slf;
    }
    job.compute = [&](int x, int y, float* out, RayCount& rc) {
        const size_t t = static_cast<size_t>(y) * o.width + x;
        const AtlasTexel& texel = atlas.texels[t];
        // As generate(): the tile at the texel centre's atlas coordinates times the uv scale,
        // reconstructed bilinearly -- here by stochastic filtering, one spatial texel per sample.
        const float u = uv_scale * (static_cast<float>(x) + 0.5f) / static_cast<float>(o.width);
        const float v = uv_scale * (static_cast<float>(y) + 0.5f) / static_cast<float>(o.height);
        for (size_t d = 0; d < dcount; ++d) {
            Pcg32 rng(stream_key(o.seed, t, d));
            Vec3f wo = texel.frame.to_world(wo_local[d]);
            Vec3f sum = Vec3f::Zero();
            for (int s = 0; s < o.spp; ++s) {
                if (!btf) {
                    sum += tracer.outgoing(texel, wo, rng, rc, texel_diffuse(t));
                    continue;
                }
                const float xi_u = rng.next(), xi_v = rng.next();
                sum += tracer.outgoing(texel, btf->texel_at_stochastic(u, v, xi_u, xi_v), wo, rng, rc);
            }
            sum /= static_cast<float>(o.spp);
            out[3 * d] = sum.x(), out[3 * d + 1] = sum.y(), out[3 * d + 2] = sum.z();
        }
    };
    SurfaceLightField slf = run_atlas_job(job, atlas, tracer, o, stats_out);
    Provenance p = bake_provenance(scene, SlfKind::Reference);
    if (btf) p.btf = btf->name(), p.uv_scale = uv_scale;
    slf.set_provenance(std::move(p));
    return slf;
}

std::uint64_t btf_identity(std::uint64_t h, const Btf& btf, float uv_scale) {
    std::int64_t dims[2] = {btf.width(), btf.height()};
    h = fnv1a(h, dims, sizeof dims);
    h = fnv1a(h, btf.lights().name());
    h = fnv1a(h, btf.views().name());
    h = fnv1a(h, &uv_scale, sizeof uv_scale);
    return fnv1a(h, btf.data(), btf.value_count() * sizeof(float));
}

}  // namespace

std::vector<Vec3f> texel_albedo(const Mesh& mesh, const SurfaceMaterial& material, int width, int height, int albedo_max_side) {
    if (!material.diffuse_texture || !mesh.has_material_uvs() || !mesh.has_uvs() || width != height) return {};
    const int side = albedo_atlas_side(mesh, *material.diffuse_texture, width, albedo_max_side);
    return albedo_at_atlas(rasterise_albedo_atlas(mesh, *material.diffuse_texture, side), width, height);
}

SurfaceLightField bake_outgoing(const Scene& scene, const SurfaceMaterial& material, const BakeOptions& o, BakeStats* stats_out) {
    const char* mode = o.shared_directions ? "outgoing-shared" : "outgoing";
    return bake_outgoing_impl(scene, material, nullptr, 1, material_identity(options_identity(mode, scene, o), material), o, stats_out);
}

SurfaceLightField bake_outgoing(const Scene& scene, const Btf& btf, float uv_scale, const BakeOptions& o, BakeStats* stats_out) {
    SLF_CHECK(uv_scale > 0, "uv scale {}", uv_scale);
    SLF_CHECK(btf.texel_count() > 0 && btf.data() != nullptr, "empty BTF");
    SurfaceMaterial carrier = scene.object.material;  // emission and mirror off: the BTF is all the reflection
    carrier.emission = Vec3f::Zero();
    carrier.mirror = 0;
    return bake_outgoing_impl(scene, carrier, &btf, uv_scale, btf_identity(options_identity("outgoing-btf", scene, o), btf, uv_scale), o,
                              stats_out);
}

namespace {

RgbaImage bake_image_impl(const Scene& scene, const SceneCamera& cam, const PathTracerOptions& po, std::uint64_t identity,
                          const BakeOptions& o, BakeStats* stats_out, std::vector<std::uint8_t>* mask) {
    BakeOptions checked = o;  // Burley's diffuse: pictures of an analytic material (bake_image's first form)
    checked.burley_diffuse = false;
    check_options(checked);
    PathTracer tracer(scene, po);
    const Vec3f forward = (cam.look_at - cam.position).normalized();
    const Vec3f right = forward.cross(cam.up).normalized();
    const Vec3f up = right.cross(forward);
    const float tan_half = std::tan(radians(cam.fov_deg) / 2);
    const float aspect = static_cast<float>(o.width) / static_cast<float>(o.height);
    TiledJob job;
    job.stage = "bake image";
    job.width = o.width, job.height = o.height, job.tile = o.tile;
    job.floats_per_item = 3;
    float camv[11] = {cam.position.x(),
                      cam.position.y(),
                      cam.position.z(),
                      cam.look_at.x(),
                      cam.look_at.y(),
                      cam.look_at.z(),
                      cam.up.x(),
                      cam.up.y(),
                      cam.up.z(),
                      cam.fov_deg,
                      0};
    job.identity = fnv1a(identity, camv, sizeof camv);
    job.work_per_item = static_cast<std::uint64_t>(o.spp);
    job.active = [](int, int) { return true; };
    auto ray_dir = [&](float px, float py) {
        const float sx = (2 * px / o.width - 1) * tan_half * aspect;
        const float sy = (1 - 2 * py / o.height) * tan_half;
        return Vec3f((forward + sx * right + sy * up).normalized());
    };
    job.compute = [&](int x, int y, float* out, RayCount& rc) {
        const size_t t = static_cast<size_t>(y) * o.width + x;
        Pcg32 rng(stream_key(o.seed, t));
        Vec2f shift = rng.next2();
        Vec3f sum = Vec3f::Zero();
        for (int s = 0; s < o.spp; ++s) {
            Vec2f j = r2_point(static_cast<std::uint32_t>(s), shift);
            sum += tracer.camera(cam.position, ray_dir(x + j.x(), y + j.y()), rng, rc);
        }
        sum /= static_cast<float>(o.spp);
        out[0] = sum.x(), out[1] = sum.y(), out[2] = sum.z();
    };
    BakeStats stats;
    std::vector<float> data = run_tiled(job, o.checkpoint, stats);
    if (stats_out) *stats_out = stats;
    if (data.empty()) return {};  // a rank other than the root of a distributed bake
    RgbaImage img;
    img.width = o.width, img.height = o.height, img.has_alpha = true;
    img.rgba.resize(static_cast<size_t>(o.width) * o.height * 4);
    for (int y = 0; y < o.height; ++y)
        for (int x = 0; x < o.width; ++x) {
            const size_t i = static_cast<size_t>(y) * o.width + x;
            img.rgba[4 * i] = data[3 * i], img.rgba[4 * i + 1] = data[3 * i + 1], img.rgba[4 * i + 2] = data[3 * i + 2];
            img.rgba[4 * i + 3] = 1;
        }
    if (mask) {
        mask->assign(static_cast<size_t>(o.width) * o.height, 0);
        for (int y = 0; y < o.height; ++y)
            for (int x = 0; x < o.width; ++x)
                (*mask)[static_cast<size_t>(y) * o.width + x] = tracer.first_hit_is_object(cam.position, ray_dir(x + 0.5f, y + 0.5f)) ? 1
                                                                                                                                      : 0;
    }
    if (stats_out) *stats_out = stats;
    return img;
}

}  // namespace

RgbaImage bake_image(const Scene& scene, const SceneCamera& cam, const SurfaceMaterial& material, const BakeOptions& o,
                     BakeStats* stats_out, std::vector<std::uint8_t>* object_mask) {
    PathTracerOptions po;
    po.max_depth = o.max_depth;
    po.object_material = material;
    po.burley_diffuse = o.burley_diffuse;
    std::uint64_t identity = material_identity(options_identity("image", scene, o), material);
    if (o.burley_diffuse) identity = fnv1a(identity, "burley diffuse");
    return bake_image_impl(scene, cam, po, identity, o, stats_out, object_mask);
}

RgbaImage bake_image(const Scene& scene, const SceneCamera& cam, const Btf& btf, float uv_scale, const BakeOptions& o,
                     BakeStats* stats_out, std::vector<std::uint8_t>* object_mask) {
    SLF_CHECK(uv_scale > 0 && std::isfinite(uv_scale), "uv scale {}", uv_scale);
    SLF_CHECK(!o.burley_diffuse, "Burley's diffuse with a BTF");
    PathTracerOptions po;
    po.max_depth = o.max_depth;
    po.object_material = scene.object.material;  // emission and mirror off: the BTF is all the reflection
    po.object_material.mirror = 0;
    po.object_material.emission = Vec3f::Zero();
    po.object_btf = &btf;
    po.btf_uv_scale = uv_scale;
    return bake_image_impl(scene, cam, po, btf_identity(options_identity("image-btf", scene, o), btf, uv_scale), o, stats_out,
                           object_mask);
}

void remove_checkpoint(const fs::path& checkpoint) {
    if (checkpoint.empty()) return;
    std::error_code ec;
    fs::remove(checkpoint, ec);
    fs::remove(checkpoint.string() + ".adaptive", ec);  // an adaptive bake's second pass
}

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> parts;
    size_t start = 0;
    for (;;) {
        size_t p = s.find(sep, start);
        parts.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
        if (p == std::string::npos) break;
        start = p + 1;
    }
    return parts;
}

float parse_number(const std::string& s, const std::string& where, const std::string& spec, float lo, float hi) {
    float v = 0;
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || ptr != s.data() + s.size() || !(v >= lo && v <= hi))
        throw Error(where,
                    fmt::format("a number in [{}, {}] in a material like lambert:0.8, plastic:0.5,0.4,0.3:0.2 or mirror:0.5:0.8", lo, hi),
                    fmt::format("'{}' in '{}'", s, spec));
    return v;
}

Vec3f parse_albedo(const std::string& s, const std::string& where, const std::string& spec) {
    auto parts = split(s, ',');
    if (parts.size() == 1) return Vec3f::Constant(parse_number(parts[0], where, spec, 0, 1));
    if (parts.size() == 3)
        return {parse_number(parts[0], where, spec, 0, 1), parse_number(parts[1], where, spec, 0, 1),
                parse_number(parts[2], where, spec, 0, 1)};
    throw Error(where, "an albedo A or R,G,B", fmt::format("'{}' in '{}'", s, spec));
}

}  // namespace

SurfaceMaterial parse_material_spec(const std::string& spec, const SurfaceMaterial& scene_material, const std::string& where) {
    if (spec == "scene") return scene_material;
    auto parts = split(spec, ':');
    SurfaceMaterial m;
    if (parts[0] == "lambert" && parts.size() == 2) {
        m.diffuse = parse_albedo(parts[1], where, spec);
        return m;
    }
    if (parts[0] == "plastic" && parts.size() == 3) {
        m.diffuse = parse_albedo(parts[1], where, spec);
        m.specular = 0.04f;
        m.roughness = parse_number(parts[2], where, spec, 1e-3f, 1);
        return m;
    }
    if (parts[0] == "mirror" && parts.size() == 3) {
        m.mirror = parse_number(parts[1], where, spec, 0, 1);
        m.diffuse = parse_albedo(parts[2], where, spec);
        return m;
    }
    throw Error(where, "a material: scene, lambert:A|R,G,B, plastic:A|R,G,B:ROUGHNESS or mirror:F:A|R,G,B", fmt::format("'{}'", spec));
}

}  // namespace slf
