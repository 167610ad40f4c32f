// The schedule of the local PCA fit and fit_local_pca (local_pca_schedule.h).
#include "local_pca_schedule.h"

#include "fit_checkpoint.h"
#include "kmeans_seeding.h"
#include "local_pca_distributed.h"
#include "local_pca_kernels.h"
#include "local_pca_stats.h"
#include "slf/core/clock.h"
#include "slf/core/error.h"
#include "slf/core/hash.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"
#include "slf/dist/dist.h"
#include "warm_start_reduction.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <string>

namespace slf {

namespace local_pca {

std::unique_ptr<StageData> picked_data(const FitData& d, const std::vector<std::uint32_t>& pick, std::size_t shard_rows) {
    auto sub = std::make_unique<StageData>();
    sub->resize(pick.size(), d.dims());
    sub->values = fetch_rows(d, pick, shard_rows);
    sub->fit.data = sub->values.data();
    return sub;
}

}  // namespace local_pca

namespace {

using local_pca::assign_local;
using local_pca::fetch_rows;
using local_pca::FitCheckpoint;
using local_pca::gather_row;
using local_pca::picked_data;
using local_pca::reduced_rows;
using local_pca::Reduction;
using local_pca::SeedRows;
using local_pca::slice_rows;
using local_pca::Stage;
using local_pca::stage_moments;
using local_pca::StageData;
using local_pca::StageMoments;

// The iteration state between two iterations of a stage. After an accepted iteration (and at
// the start of a stage with a model) `current` is exactly assign_rows(stage rows, model) and
// prev_error its total error: a checkpoint needs only the model.
struct FitState {
    LocalPcaModel model;
    bool have_model = false;
    Assignment current;
    double prev_error = std::numeric_limits<double>::infinity();
};

// Throws slf::Error for options that do not fit the data (fit_local_pca's contract).
void check_fit_options(const FitData& d, const FitOptions& options) {
    const std::size_t n = d.rows.size(), dims = d.dims();
    const int C = options.clusters, K = options.components;
    if (C < 1) throw Error("local PCA", "at least 1 cluster", std::to_string(C));
    if (K < 0) throw Error("local PCA", "0 or more components", std::to_string(K));
    if (dims == 0) throw Error("local PCA", "at least one dimension with weight", "none");
    if (static_cast<std::size_t>(C) > n)
        throw Error("local PCA", fmt::format("at most as many clusters as valid texels ({})", n), fmt::format("{} clusters", C));
    if (static_cast<std::size_t>(K) > dims)
        throw Error("local PCA", fmt::format("at most as many components as dimensions D = {}", dims), fmt::format("{} components", K));
    if (options.max_iterations < 1) throw Error("local PCA", "at least 1 iteration", std::to_string(options.max_iterations));
    if (options.candidates < 0 || static_cast<std::size_t>(options.candidates) > FitOptions::kMaxCandidates)
        throw Error("local PCA", fmt::format("0 to {} candidate clusters per row", FitOptions::kMaxCandidates),
                    std::to_string(options.candidates));
    if (options.shard_rows == 0 || options.shard_rows % kAssignBlockRows != 0)
        throw Error("local PCA", fmt::format("rows per shard a positive multiple of {}", kAssignBlockRows),
                    std::to_string(options.shard_rows));
    if (!options.initial_assignment.empty()) {
        if (options.initial_assignment.size() != n)
            throw Error("local PCA", fmt::format("an initial assignment of {} rows", n),
                        fmt::format("{} rows", options.initial_assignment.size()));
        for (auto c : options.initial_assignment)
            if (c >= static_cast<std::uint32_t>(C))
                throw Error("local PCA", fmt::format("initial cluster indices below {}", C), fmt::format("index {}", c));
    }
}

// Everything the stages of one fit share: the data, the schedule, the checkpoint, the iteration
// state and the result so far.
struct Fit {
    const FitData& d;
    const FitOptions& options;
    const IterationCallback& on_iteration;
    std::size_t n = 0, dims = 0;
    int C = 0, K = 0;
    // This process's rows of the last stage (all rows), and their moments over all processes.
    RowRange all_local;
    FitData d_local;
    StageMoments all_moments;
    std::size_t sample_rows = 0;  // rows k-means++ looks at
    std::vector<Stage> stages;
    std::vector<std::size_t> stage_dims;  // per stage, and the finished fit's (the last entry)
    // Rows of d beyond this process's are fetched from their holders (fetch_rows) with
    // d_shards > 0.
    std::size_t d_shards = 0;
    std::unique_ptr<StageData> first_picked;  // the first subsample's rows (kept for its stage)
    Reduction reduction;
    std::uint64_t identity = 0;
    std::optional<FitCheckpoint> resume;
    std::vector<IterationReport> reports;  // every finished iteration, all stages
    FitState state;
    std::vector<std::uint32_t> carried_top;  // a stage among candidates' candidates, for the last stage (among_carried)
    std::size_t first_stage = 0;
    int first_iteration = 0;
    FitResult result;

    Fit(const FitData& data, const FitOptions& o, const IterationCallback& callback)
        : d(data), options(o), on_iteration(callback), n(data.rows.size()), dims(data.dims()), C(o.clusters), K(o.components) {
        all_local = local_rows_of_fit(n, options.shard_rows);
        SLF_CHECK(all_local.size() == 0 || (d.held_begin <= all_local.begin && all_local.end <= d.held_end),
                  "local PCA: rows {} to {} of the fit, {} to {} held", all_local.begin, all_local.end, d.held_begin, d.held_end);
        d_local = slice_rows(d, all_local);
        all_moments = stage_moments(d_local);
        result.data_energy = all_moments.energy;
        sample_rows = options.seed_rows > 0
                          ? options.seed_rows
                          : std::max(FitOptions::kSeedRowsPerCluster * static_cast<std::size_t>(C), FitOptions::kMinSeedRows);
    }
};

// The schedule: warm-start stages on nested random subsamples (drawn without replacement,
// deterministic for the seed; not strided, which could alias with periodic structure), then
// all rows: in the reduced span (kept by settle_stages only with a reduction), then in all
// dimensions.
std::vector<Stage> plan_stages(std::size_t n, const FitOptions& options) {
    const int C = options.clusters;
    std::vector<Stage> stages;
    const std::size_t warm = options.warm_start_rows;
    const int sub_iterations = options.warm_start_max_iterations > 0 ? options.warm_start_max_iterations : options.max_iterations;
    if (options.initial_assignment.empty() && warm > 0 && n > 2 * warm && static_cast<std::size_t>(C) <= warm) {
        SplitMix64 rng{options.seed ^ 0x5bd1e995u};
        std::vector<std::uint32_t> perm(n);
        std::iota(perm.begin(), perm.end(), 0u);
        std::size_t drawn = 0;
        for (std::size_t size = warm; 2 * size < n;) {
            for (; drawn < size; ++drawn) std::swap(perm[drawn], perm[drawn + rng.below(n - drawn)]);
            Stage s;
            s.pick.assign(perm.begin(), perm.begin() + static_cast<std::ptrdiff_t>(size));
            std::sort(s.pick.begin(), s.pick.end());
            s.max_iterations = sub_iterations;
            stages.push_back(std::move(s));
            if (options.warm_start_growth < 2) break;
            size *= static_cast<std::size_t>(options.warm_start_growth);
        }
    }
    const bool warm_started = !stages.empty();
    if (warm_started && options.reduced_max_iterations > 0 && options.warm_start_residual > 0) {
        Stage all;  // in the reduced span: dropped below when there is no reduction
        all.all = true;
        all.reduced = true;
        all.among = options.candidates > 0;
        all.max_iterations = options.reduced_max_iterations;
        stages.push_back(std::move(all));
    }
    {
        Stage all;
        all.all = true;
        all.max_iterations = !warm_started                      ? options.max_iterations
                             : options.final_max_iterations > 0 ? options.final_max_iterations
                             : options.final_max_iterations < 0 ? 0  // none: the stages before give the model
                                                                : options.max_iterations;
        stages.push_back(std::move(all));
    }
    return stages;
}

// The reduced warm start's span from the first subsample's rows (fetched here, kept for its
// stage), and the stages with it: without a reduction the reduced stage on all rows is dropped,
// with one every stage before the last is reduced. Collective.
void settle_stages(Fit& f) {
    const FitOptions& options = f.options;
    std::vector<Stage>& stages = f.stages;
    // Rows of d beyond this process's are fetched from their holders when any process holds only
    // its shards (fetch_rows): decided alike on every process.
    const bool sharded = dist::world().distributed() && dist::max(f.d.holds_all() ? 0.0 : 1.0) > 0;
    f.d_shards = sharded ? options.shard_rows : 0;
    if (stages.size() > 1) f.first_picked = picked_data(f.d, stages[0].pick, f.d_shards);
    Reduction& reduction = f.reduction;
    if (f.first_picked && options.warm_start_residual > 0)
        reduction = local_pca::warm_start_reduction(f.first_picked->fit, options.warm_start_residual, f.K + 1);
    f.result.warm_start_dims = reduction.dims;
    if (reduction.dims == 0)
        stages.erase(std::remove_if(stages.begin(), stages.end(), [](const Stage& s) { return s.all && s.reduced; }), stages.end());
    for (std::size_t s = 0; s + 1 < stages.size(); ++s) stages[s].reduced = reduction.dims > 0;
    if (stages.size() >= 2 && stages[stages.size() - 2].among && stages.back().max_iterations == 0) stages.back().among_carried = true;
    f.result.stages.resize(stages.size());
    f.stage_dims.assign(stages.size() + 1, f.dims);
    for (std::size_t s = 0; s < stages.size(); ++s)
        if (stages[s].reduced) f.stage_dims[s] = static_cast<std::size_t>(reduction.dims);
}

// Resumes from a checkpoint, if there is one for this fit: its reports, its model and where to
// go on. Collective (the identity digest).
void open_checkpoint(Fit& f) {
    const FitOptions& options = f.options;
    if (!options.checkpoint.empty()) {
        const auto t0 = std::chrono::steady_clock::now();
        f.identity = local_pca::fit_identity(f.d, options);
        f.resume = local_pca::read_fit_checkpoint(options.checkpoint, f.identity, f.C, f.K, f.stages, f.stage_dims);
        f.result.seconds_checkpoint += seconds_since(t0);
    }
    if (f.resume) {
        f.reports = f.resume->reports;
        f.result.resumed_iterations = f.reports.size();
        for (const auto& r : f.reports) ++f.result.stages[static_cast<std::size_t>(r.stage)].iterations;
        f.state.model = std::move(f.resume->model);
        f.state.have_model = true;
        f.first_stage = f.resume->stage;
        f.first_iteration = static_cast<int>(f.resume->iteration);
        progress_message(fmt::format("{}: resuming the fit after {} iterations", options.checkpoint.string(), f.reports.size()));
    }
}

// Writes the checkpoint (if any; mpirun: the root writes it): the fit continues with stage
// `stage` after `iteration` of its iterations, from `model`.
void save_checkpoint(Fit& f, std::uint32_t stage, std::uint32_t iteration, const LocalPcaModel& model,
                     const std::optional<LocalPcaModel>& stage_model) {
    if (f.options.checkpoint.empty() || !dist::world().is_root()) return;
    const std::vector<Stage>& stages = f.stages;
    const auto t0 = std::chrono::steady_clock::now();
    FitCheckpoint c;
    c.identity = f.identity;
    c.stage = stage;
    c.iteration = iteration;
    c.model = model;
    if (stage < stages.size() && ((stages[stage].among && iteration > 0) || stages[stage].among_carried)) c.stage_model = stage_model;
    c.reports = f.reports;
    local_pca::write_fit_checkpoint(f.options.checkpoint, c);
    f.result.seconds_checkpoint += seconds_since(t0);
}

// The rows of one stage: `view` holds all of them (seeding and re-seeding read it; sharded
// data: through fetch_rows), `mine` this process's share (a subsample: every row of it copied
// out contiguous, or in the reduced coordinates, on every process). Built in place (the
// members point at each other).
struct StageRows {
    std::unique_ptr<StageData> picked_owned;
    const FitData* picked = nullptr;
    std::size_t sn = 0;  // the stage's rows over all processes
    RowRange lr;         // this process's
    std::unique_ptr<StageData> reduced_view;
    const FitData* view = nullptr;
    std::size_t view_shards = 0;  // fetch_rows's shard_rows for `view`
    FitData picked_mine;
    const FitData* mine = nullptr;
    std::size_t stage_dims_now = 0;
    StageMoments subsample_moments;
    const StageMoments* moments = nullptr;
    // Reported errors are those of the model in all dimensions: in a reduced stage, the fit's
    // error plus the rows' energy outside the span (`outside`).
    double outside = 0;
    double energy = 0;  // of the stage's rows in all dimensions (at least the least double)

    StageRows(Fit& f, std::size_t s) {
        const Stage& stage = f.stages[s];
        const FitData& d = f.d;
        const bool reduced = stage.reduced;
        if (!stage.all) picked_owned = s == 0 && f.first_picked ? std::move(f.first_picked) : picked_data(d, stage.pick, f.d_shards);
        picked = stage.all ? &d : &picked_owned->fit;
        sn = stage.all ? f.n : picked->rows.size();
        lr = stage.all ? f.all_local : local_rows_of_fit(sn, f.options.shard_rows);
        // A reduced stage on all rows holds only this process's rows in the reduced coordinates
        // (`mine`); its `view` stays the data in all dimensions (re-seeding projects the rows).
        if (reduced) reduced_view = reduced_rows(stage.all ? f.d_local : *picked, f.reduction);
        view = reduced && !stage.all ? &reduced_view->fit : picked;
        view_shards = stage.all ? f.d_shards : 0;  // subsample views are whole on every process
        if (!stage.all) picked_mine = slice_rows(*view, lr);
        mine = stage.all ? (reduced ? &reduced_view->fit : &f.d_local) : &picked_mine;
        stage_dims_now = reduced ? static_cast<std::size_t>(f.reduction.dims) : f.dims;
        if (!stage.all || reduced) subsample_moments = stage_moments(*mine);
        moments = stage.all && !reduced ? &f.all_moments : &subsample_moments;
        const double full_energy = !reduced    ? moments->energy
                                   : stage.all ? f.all_moments.energy
                                               : stage_moments(slice_rows(*picked, lr)).energy;
        outside = reduced ? std::max(0.0, full_energy - moments->energy) : 0.0;
        energy = std::max(full_energy, std::numeric_limits<double>::min());
    }
    StageRows(const StageRows&) = delete;
    StageRows& operator=(const StageRows&) = delete;
};

// A stage's candidate clusters per row (FitOptions::candidates): a reduced stage on all rows
// reassigns each row among its `candidates` clusters of least error under the stage's first
// model, found by the exhaustive reassignment that starts the stage; the last stage after it
// (of no iterations) reassigns among the same candidates. candidates 0: exhaustive.
struct StageCandidates {
    std::size_t candidates = 0;
    std::optional<LocalPcaModel> stage_model;  // the model the candidates follow from (checkpoints)
    std::vector<std::uint32_t> top;
    std::uint32_t* find = nullptr;
    const std::uint32_t* among = nullptr;

    StageCandidates(Fit& f, std::size_t s, const StageRows& rows) {
        const Stage& stage = f.stages[s];
        candidates = stage.among || stage.among_carried
                         ? std::min<std::size_t>(static_cast<std::size_t>(f.options.candidates), static_cast<std::size_t>(f.C))
                         : 0;
        if (stage.among_carried && !(s == f.first_stage && f.resume)) top.swap(f.carried_top);
        top.resize(candidates * rows.mine->rows.size());
        find = candidates > 0 ? top.data() : nullptr;
        among = candidates > 0 ? top.data() : nullptr;
    }
};

// The start of a stage from a known clustering (FitOptions::initial_assignment): its errors only
// serve to re-seed empty clusters (rows of largest error first): the distance to the origin,
// computed only when some cluster starts empty.
void start_from_initial_assignment(Fit& f, const StageRows& rows) {
    const FitData& mine = *rows.mine;
    const RowRange lr = rows.lr;
    FitState& state = f.state;
    state.current = Assignment{};
    state.current.cluster.assign(f.options.initial_assignment.begin() + static_cast<std::ptrdiff_t>(lr.begin),
                                 f.options.initial_assignment.begin() + static_cast<std::ptrdiff_t>(lr.end));
    const std::size_t ln = lr.size();
    state.current.error.assign(ln, 0.0);
    std::vector<std::uint64_t> count(static_cast<std::size_t>(f.C), 0);
    for (auto c : state.current.cluster) ++count[c];
    dist::sum_in_place(count);
    if (std::find(count.begin(), count.end(), std::uint64_t(0)) != count.end())
        parallel_for(ln, local_pca::kSeedBlockRows, [&](std::size_t b, std::size_t e) {
            std::vector<float> row(f.dims);
            for (std::size_t r = b; r < e; ++r) {
                gather_row(mine, r, nullptr, row.data());
                double acc = 0;
                for (float v : row) acc += double(v) * v;
                state.current.error[r] = acc;
            }
        });
}

// The start of the first stage without a model: k-means++ seeds and the rows' assignment to them.
void start_from_seeds(Fit& f, const StageRows& rows) {
    const FitData& view = *rows.view;
    const std::size_t stage_dims_now = rows.stage_dims_now;
    const int C = f.C;
    SLF_CHECK(view.dims() == stage_dims_now, "local PCA: seeding a stage of {} dimensions from {}", stage_dims_now, view.dims());
    const auto t0 = std::chrono::steady_clock::now();
    SeedRows seeds = local_pca::kmeans_pp(view, C, f.sample_rows, f.options.seed, rows.view_shards);
    LocalPcaModel seed_model;
    seed_model.clusters = C;
    seed_model.components = 0;
    seed_model.dims = static_cast<int>(stage_dims_now);
    seed_model.mean = std::move(seeds.values);
    SLF_CHECK(seed_model.mean.size() == static_cast<std::size_t>(C) * stage_dims_now);
    assign_local(*rows.mine, seed_model, f.state.current);
    f.result.seconds_seeding = seconds_since(t0);
}

// The stage's first assignment (and its candidates): from the model before (the previous
// stage's, or the checkpoint's), a known clustering or seeds. Returns the iterations of the
// stage already done (a resumed stage: the checkpoint's).
int start_stage(Fit& f, std::size_t s, const StageRows& rows, StageCandidates& sc) {
    const Stage& stage = f.stages[s];
    const FitData& mine = *rows.mine;
    FitState& state = f.state;
    const std::size_t candidates = sc.candidates;
    std::uint32_t* const find = sc.find;
    const std::uint32_t* const among = sc.among;
    const bool resumed = s == f.first_stage && f.resume;
    int iteration0 = 0;
    if (stage.among_carried) {
        if (resumed) {  // the candidates again, from the stage before's first model on its rows
            SLF_CHECK(f.resume->stage_model.has_value(), "local PCA: a checkpoint without the previous stage's first model");
            sc.stage_model = f.resume->stage_model;
            const std::unique_ptr<StageData> reduced = reduced_rows(f.d_local, f.reduction);
            Assignment found;
            assign_local(reduced->fit, *sc.stage_model, found, candidates, find);
        }
        assign_local(mine, state.model, state.current, candidates, nullptr, among);
        state.prev_error = state.current.total_error;
    } else if (resumed) {
        iteration0 = f.first_iteration;
        if (candidates > 0 && iteration0 > 0) {  // the candidates of the stage's first model, then the model's assignment among them
            SLF_CHECK(f.resume->stage_model.has_value(), "local PCA: a checkpoint without the stage's first model");
            sc.stage_model = f.resume->stage_model;
            assign_local(mine, *sc.stage_model, state.current, candidates, find);
            assign_local(mine, state.model, state.current, candidates, nullptr, among);
        } else {
            assign_local(mine, state.model, state.current, candidates, find);
            if (candidates > 0) sc.stage_model = state.model;
        }
        state.prev_error = state.current.total_error;
    } else if (state.have_model) {
        assign_local(mine, state.model, state.current, candidates, find);  // the previous stage's model on these rows
        if (candidates > 0) sc.stage_model = state.model;
        state.prev_error = state.current.total_error;
    } else if (!f.options.initial_assignment.empty()) {
        start_from_initial_assignment(f, rows);
    } else {
        start_from_seeds(f, rows);
    }
    return iteration0;
}

// Empty clusters of `next` (`count`: the rows per cluster): re-seeds each at a distinct row of
// largest current error. Not among candidates (no row would have the new seed among its own):
// such a cluster keeps its model, unused unless a later stage's iterations in all dimensions
// re-seed it. Returns the clusters re-seeded. Collective.
std::size_t reseed_empty_clusters(Fit& f, const StageRows& rows, std::size_t candidates, const std::vector<std::uint64_t>& count,
                                  LocalPcaModel& next) {
    const int C = f.C, K = f.K;
    const FitData& view = *rows.view;
    const std::size_t stage_dims_now = rows.stage_dims_now, view_shards = rows.view_shards;
    std::vector<int> empty;
    for (int c = 0; c < C && candidates == 0; ++c)
        if (count[static_cast<std::size_t>(c)] == 0) empty.push_back(c);
    if (!empty.empty()) {
        const std::vector<std::uint64_t> by_error = local_pca::rows_of_largest_error(f.state.current.error, rows.lr.begin,
                                                                                     std::min(empty.size(), rows.sn));
        // Their values, fetched in row order (sharded data: from the processes holding them).
        std::vector<std::uint32_t> ascending(by_error.begin(), by_error.end());
        std::sort(ascending.begin(), ascending.end());
        // (A reduced stage on all rows: its view is in all dimensions, the rows projected as its own.)
        const std::vector<float> values = view.dims() == stage_dims_now
                                              ? fetch_rows(view, ascending, view_shards)
                                              : reduced_rows(picked_data(view, ascending, view_shards)->fit, f.reduction)->values;
        const std::size_t sd = stage_dims_now;
        for (std::size_t i = 0; i < by_error.size(); ++i) {
            const int c = empty[i];
            const std::size_t at = static_cast<std::size_t>(
                std::lower_bound(ascending.begin(), ascending.end(), static_cast<std::uint32_t>(by_error[i])) - ascending.begin());
            std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(at * sd), sd,
                        next.mean.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(c) * sd));
            for (int k = 0; k < K; ++k)
                for (std::size_t j = 0; j < sd; ++j)
                    next.basis[(static_cast<std::size_t>(c) * K + k) * sd + j] = j == static_cast<std::size_t>(k) ? 1.0f : 0.0f;
        }
    }
    return empty.size();
}

// Iteration `it` of stage s: the clusters fitted to the current assignment, the rows reassigned
// to them (into `spare`, whose buffers are reused from iteration to iteration), kept when the
// error did not rise; the report, the checkpoint and the callback. True when the stage is done.
bool run_iteration(Fit& f, std::size_t s, const StageRows& rows, const StageCandidates& sc, int it, Assignment& spare) {
    const Stage& stage = f.stages[s];
    const FitOptions& options = f.options;
    const FitData& mine = *rows.mine;
    const RowRange lr = rows.lr;
    const std::size_t sn = rows.sn;
    const double outside = rows.outside, energy = rows.energy;
    FitState& state = f.state;
    bool stage_done = false;
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::uint64_t> count;
    LocalPcaModel next = local_pca::fit_local(mine, lr.begin, options.shard_rows, sn, *rows.moments, state.current.cluster, f.C, f.K,
                                              state.have_model ? &state.model : nullptr, options.scatter_bytes, &count);
    IterationReport rep;
    rep.seconds_fit = seconds_since(t0);
    const std::size_t reseeded = reseed_empty_clusters(f, rows, sc.candidates, count, next);
    const auto t1 = std::chrono::steady_clock::now();
    Assignment& assigned = spare;
    assign_local(mine, next, assigned, sc.candidates, nullptr, sc.among);
    rep.seconds_assign = seconds_since(t1);
    rep.iteration = it;
    rep.stage = static_cast<int>(s);
    rep.rows = sn;
    rep.error = assigned.total_error + outside;
    rep.relative_rms = std::sqrt(rep.error / energy);
    rep.reseeded = reseeded;
    std::uint64_t moved = 0;
    for (std::size_t r = 0; r < lr.size(); ++r) moved += assigned.cluster[r] != state.current.cluster[r];
    rep.moved = dist::sum(moved);
    rep.seconds = seconds_since(t0);
    if (state.have_model && assigned.total_error > state.prev_error) {
        rep.accepted = false;
        stage_done = true;
    } else {
        state.model = std::move(next);
        state.have_model = true;
        std::swap(state.current, assigned);
        const double before = state.prev_error + outside;
        const bool converged = rep.moved == 0 || rep.error <= 0 ||
                               (std::isfinite(before) && before - rep.error <= options.tolerance * before) ||
                               (options.stable_fraction > 0 && double(rep.moved) <= options.stable_fraction * double(sn));
        state.prev_error = state.current.total_error;
        stage_done = converged || it == stage.max_iterations;
    }
    f.reports.push_back(rep);
    ++f.result.stages[s].iterations;
    // The reduced stages' model, in all dimensions for the stage on all rows.
    if (stage_done && stage.reduced && f.stage_dims[s + 1] != rows.stage_dims_now)
        state.model = local_pca::lifted(state.model, f.reduction, f.dims);
    if (stage_done) save_checkpoint(f, static_cast<std::uint32_t>(s + 1), 0, state.model, sc.stage_model);
    else save_checkpoint(f, static_cast<std::uint32_t>(s), static_cast<std::uint32_t>(it), state.model, sc.stage_model);
    if (f.on_iteration) {
        IterationReport tagged = rep;
        if (!stage.all) tagged.iteration = -rep.iteration;  // negative: warm-start iterations on a subsample
        f.on_iteration(tagged);
    }
    return stage_done;
}

// Stage s: its rows, its first assignment, then its iterations until it converges, the error
// rises or its iteration limit.
void run_stage(Fit& f, std::size_t s) {
    const auto t_stage = std::chrono::steady_clock::now();
    const Stage& stage = f.stages[s];
    const StageRows rows(f, s);
    StageCandidates sc(f, s, rows);
    const int iteration0 = start_stage(f, s, rows, sc);
    bool stage_done = false;
    Assignment spare;
    for (int it = iteration0 + 1; it <= stage.max_iterations && !stage_done; ++it) stage_done = run_iteration(f, s, rows, sc, it, spare);
    if (stage.among) f.carried_top = std::move(sc.top);
    f.result.stages[s].rows = rows.sn;
    f.result.stages[s].seconds += seconds_since(t_stage);
}

// The result: the last model and every row's assignment on every process, the reports split
// into the warm-start stages' and those on all rows. Collective.
FitResult finish(Fit& f) {
    FitState& state = f.state;
    if (f.first_stage == f.stages.size()) {  // resumed a finished fit: its assignment again
        assign_local(f.d_local, state.model, state.current);
        f.result.stages.back().rows = f.n;
    }
    if (dist::world().distributed()) {  // every process's rows, in row order
        state.current.cluster = dist::allgather<std::uint32_t>(state.current.cluster);
        state.current.weights = dist::allgather<float>(state.current.weights);
        state.current.error = dist::allgather<double>(state.current.error);
        SLF_CHECK(state.current.cluster.size() == f.n && state.current.error.size() == f.n);
    }
    FitResult& result = f.result;
    for (const auto& r : f.reports)
        (f.stages[static_cast<std::size_t>(r.stage)].all ? result.iterations : result.warm_start_iterations).push_back(r);
    result.model = std::move(state.model);
    result.assignment = std::move(state.current);
    return std::move(result);
}

}  // namespace

FitResult fit_local_pca(const FitData& d, const FitOptions& options, const IterationCallback& on_iteration) {
    check_fit_options(d, options);
    Fit f(d, options, on_iteration);
    f.stages = plan_stages(f.n, options);
    settle_stages(f);
    open_checkpoint(f);
    for (std::size_t s = f.first_stage; s < f.stages.size(); ++s) run_stage(f, s);
    return finish(f);
}

}  // namespace slf
