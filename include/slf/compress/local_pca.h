// Local PCA: vector clustering in which every cluster is a mean plus a K-dimensional principal
// subspace, and every vector belongs to the cluster that reconstructs it best.
//
// N. Kambhatla and T. K. Leen, 1997, "Dimension Reduction by Local Principal Component Analysis",
// Neural Computation 9(7).
// G. Mueller, J. Meseth and R. Klein, 2003, "Compression and Real-Time Rendering of Measured BTFs
// Using Local PCA", Vision, Modeling and Visualization.
// D. Arthur and S. Vassilvitskii, 2007, "k-means++: The Advantages of Careful Seeding", SODA.
// W.-C. Chen et al., 2002, "Light Field Mapping: Efficient Representation and Hardware Rendering
// of Surface Light Fields", SIGGRAPH (global PCA, the C = 1 baseline).
//
// The same code gives the baselines: C = 1 is global PCA, K = 0 is vector quantisation (k-means,
// with k-means++ seeding).
//
// Algorithm: k-means++ seeds on a subsample; every row goes to its nearest seed (for large data:
// a coarse-to-fine schedule fits the model on nested random subsamples first, see FitOptions);
// then alternate
//  (a) per cluster: mean and top-K eigenvectors of the covariance (LAPACK SSYEVR),
//  (b) every row to the cluster of least reconstruction error
//        e(x, c) = ||x - mu_c||^2 - ||B_c^T (x - mu_c)||^2   (B_c orthonormal),
//      computed for a block of rows against all clusters as one SGEMM X_block * [mu | B]
//      (OpenBLAS, single-threaded per call), blocks in parallel,
// until the total error stops improving by more than `tolerance` (relative) or no row moves.
// The total error never increases: an iteration that would increase it is discarded.
//
// Determinism: blocks are fixed (independent of the thread count), every block writes its own
// outputs, error sums add per-block partials in block order, and the fit's per-cluster counts,
// sums and scatter matrices are accumulated in fixed point (int64), whose sums are exact in any
// order; the result depends only on the data, the seed and the shard size, not on the thread or
// process count (docs/architecture.md, "Many processes").
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <vector>

namespace slf {

// Rows of a row-major float matrix, restricted to some columns. Row r of the problem is
// data[(rows[r] - base) * stride + columns[j]], j = 0..columns.size()-1.
//
// Sharded data (an MPI job whose processes each hold a part of the matrix): a process holds the
// values of rows [held_begin, held_end) only; `data` and `base` address those (base: the matrix
// row of data's first row). fit_local_pca then needs held to contain this process's rows of the
// fit, local_rows_of_fit(rows.size(), shard_rows), and reads the others' rows (seeds, subsamples)
// from the processes that hold them. Default: every row is held.
struct FitData {
    const float* data = nullptr;
    std::size_t stride = 0;
    std::uint64_t base = 0;
    std::vector<std::uint32_t> columns;  // the dimensions that carry weight
    std::vector<std::uint32_t> rows;     // the rows that carry weight (valid texels)
    std::size_t held_begin = 0, held_end = SIZE_MAX;
    std::size_t dims() const { return columns.size(); }
    bool holds_all() const { return held_begin == 0 && held_end >= rows.size(); }
};

// The rows [begin, end) of n rows that process `rank` of `size` fits: whole shards of shard_rows
// rows (the last one may be short), balanced by rows: rank r's run starts at the shard boundary
// nearest to r n / size. local_rows_of_fit: this process's under dist::world() (one process: all).
struct RowRange {
    std::size_t begin = 0, end = 0;
    std::size_t size() const { return end - begin; }
};
RowRange fit_rows_of(std::size_t n, std::size_t shard_rows, int rank, int size);
RowRange local_rows_of_fit(std::size_t n, std::size_t shard_rows);

// Means and orthonormal bases over the FitData dimensions.
struct LocalPcaModel {
    int clusters = 0, components = 0, dims = 0;
    std::vector<float> mean;   // clusters x dims
    std::vector<float> basis;  // clusters x components x dims (row k of cluster c: a unit vector)
    const float* mean_of(int c) const { return mean.data() + static_cast<std::size_t>(c) * dims; }
    const float* basis_of(int c, int k) const { return basis.data() + (static_cast<std::size_t>(c) * components + k) * dims; }
};

struct FitOptions {
    int clusters = 128;
    int components = 4;
    std::uint64_t seed = 1;
    int max_iterations = 30;
    // Stop when the total error improves by less than this fraction in one iteration.
    double tolerance = 1e-3;
    // Rows k-means++ looks at: max(kSeedRowsPerCluster * clusters, kMinSeedRows), at most all.
    std::size_t seed_rows = 0;  // 0: that default
    static constexpr std::size_t kSeedRowsPerCluster = 64;
    static constexpr std::size_t kMinSeedRows = 4096;
    // Warm start: with more than 2 x warm_start_rows rows, the model is first fitted (seeding
    // and iterations) on warm_start_rows rows drawn at random (deterministic for the seed), and
    // the full data starts from that model. Most iterations then run on the subsample. 0: off.
    std::size_t warm_start_rows = kWarmStartRows;
    static constexpr std::size_t kWarmStartRows = 131072;
    // Most iterations of each subsample stage (0: max_iterations). With a small
    // max_iterations for the full data (e.g. a material swap), the cheap subsample iterations
    // can still run to convergence.
    int warm_start_max_iterations = 0;
    // Most iterations on all rows in all dimensions after warm-start stages (0: max_iterations;
    // negative: none, the model of the stages before is only reassigned in all dimensions). The
    // subsample stages converge cheaply; on all rows the error then improves by a fraction of a
    // percent per iteration.
    int final_max_iterations = 0;
    // Most iterations on all rows in the reduced span (see warm_start_residual) between the
    // subsample stages and the last stage in all dimensions (0: none; also none without a
    // reduction). Exact in the span as the subsample stages are, and cheaper than an iteration in
    // all dimensions by about the ratio of the dimensions (the reassignment) and its square (the
    // scatter): the slow tail of the convergence on all rows runs there, and the last stage then
    // needs only an iteration or two to fit the bases outside the span.
    int reduced_max_iterations = 0;
    // In that stage, each row is reassigned only among its `candidates` clusters of least error
    // under the stage's first model (found by the exhaustive reassignment that starts the stage):
    // rows move between neighbouring clusters, and the per-candidate products cost C / candidates
    // times less than the SGEMM over all clusters. The last stage reassigns exhaustively.
    // 0: exhaustive there too. At most kMaxCandidates.
    int candidates = kCandidates;
    static constexpr int kCandidates = 8;
    static constexpr std::size_t kMaxCandidates = 32;
    // Coarse-to-fine schedule: after the first warm-start stage, further stages of
    // warm_start_growth times as many rows each (nested: every stage holds the rows of the one
    // before, drawn by continuing the same shuffle), while a stage holds less than half the rows;
    // each iterates to `tolerance`, the next starts from its model. 0 or 1: one warm-start stage.
    int warm_start_growth = 0;
    // Reduced warm start: the subsample stages fit in the span of the top eigenvectors of the
    // first subsample's second moment (uncentred), as few as leave a relative RMS residual of at
    // most warm_start_residual (sqrt of the dropped eigenvalues' share of the energy; at least
    // components + 1 of them); the last stage, on all rows, fits in all dimensions from the
    // lifted model. Exact in the span: a model there reconstructs a row with the same weights
    // and an error larger by the row's energy outside it, which the reports include. No
    // reduction when it would keep more than 3/4 of the dimensions. 0: the subsample stages fit
    // in all dimensions.
    double warm_start_residual = kWarmStartResidual;
    static constexpr double kWarmStartResidual = 5e-4;
    // Most dimensions reduced (the D x D eigen-solve, in double, is O(D^3)): the default map has
    // 156, --map-side 16 about 600.
    static constexpr std::size_t kMaxReducedDims = 1024;
    // Also stop a stage when at most this fraction of its rows changed cluster in an iteration
    // (the assignment is stable). 0: only the error tolerance (and "no row moved").
    double stable_fraction = 0;
    // Rows per shard: the fixed unit in which every stage's rows are split over the processes of
    // an MPI job (a positive multiple of kAssignBlockRows, 256). The result depends on it, but not
    // on the process or thread count.
    std::size_t shard_rows = kShardRows;
    static constexpr std::size_t kShardRows = 65536;
    // Most bytes of fixed-point scatter matrices held (and summed over the processes) at once:
    // the clusters are fitted in groups of as many (all 128 at the default map, one at a time
    // from about 8000 values per row). The result does not depend on it.
    std::size_t scatter_bytes = kScatterBytes;
    static constexpr std::size_t kScatterBytes = std::size_t(256) << 20;
    // Checkpoint file (docs/file-formats.md, "Compression checkpoints"), empty: none. Written
    // atomically after every iteration (the model and the reports so far); a fit started with
    // the same data and options resumes after the last finished iteration and gives a
    // bit-identical result. A checkpoint for other data or options, or a damaged one, is ignored
    // (and replaced). The caller removes it once its output is written (remove_fit_checkpoint).
    std::filesystem::path checkpoint;
    // Warm start from a known clustering (e.g. the previous material's, for a material swap):
    // one cluster index (< clusters) per row of FitData::rows. When given, k-means++ seeding and
    // the subsample warm start are skipped and iteration 1 fits the clusters to this assignment.
    // Empty: seed as usual.
    std::vector<std::uint32_t> initial_assignment;
};

struct IterationReport {
    int iteration = 0;
    double error = 0;           // sum of squared reconstruction errors over all rows
    double relative_rms = 0;    // sqrt(error / sum ||x||^2)
    std::size_t moved = 0;      // rows that changed cluster
    std::size_t reseeded = 0;   // empty clusters given a new seed
    double seconds = 0;         // wall time of this iteration
    double seconds_fit = 0;     // of which fitting means and bases (fit_clusters)
    double seconds_assign = 0;  // of which the reassignment (assign_rows)
    bool accepted = true;       // false: it increased the error and was discarded
    int stage = 0;              // schedule stage (0: the first; the last stage has all rows)
    std::size_t rows = 0;       // rows of that stage
};

// One stage of the schedule: its rows, iterations and wall time (iterations plus the
// reassignment that carries the previous stage's model over to these rows).
struct StageReport {
    std::size_t rows = 0;
    int iterations = 0;
    double seconds = 0;
};

// Per-row result of assigning rows to a model.
struct Assignment {
    std::vector<std::uint32_t> cluster;  // per row
    std::vector<float> weights;          // per row, `components` floats: B_c^T (x - mu_c)
    std::vector<double> error;           // per row, squared error ||x - mu_c - B_c w||^2
    double total_error = 0;              // sum of `error`, added in block order
};

struct FitResult {
    LocalPcaModel model;
    Assignment assignment;
    std::vector<IterationReport> iterations;             // on all rows (the reduced stage's, then the last stage's)
    std::vector<IterationReport> warm_start_iterations;  // on the warm-start subsamples (if any), all stages
    std::vector<StageReport> stages;                     // the schedule, the last stage on all rows
    int warm_start_dims = 0;                             // dimensions of the reduced warm start (0: none, see FitOptions)
    double data_energy = 0;                              // sum ||x||^2 over the rows
    std::size_t resumed_iterations = 0;                  // iterations read back from the checkpoint (not rerun)
    double seconds_seeding = 0;                          // k-means++ seeding and the first assignment
    double seconds_checkpoint = 0;                       // identity digest, checkpoint reads and writes
};

// Called after every iteration (e.g. to report progress); may be empty.
using IterationCallback = std::function<void(const IterationReport&)>;

// Throws slf::Error when clusters > rows, components > dims, clusters < 1 or components < 0, or
// an initial assignment has the wrong size or a cluster index >= clusters.
FitResult fit_local_pca(const FitData& data, const FitOptions& options, const IterationCallback& on_iteration = {});

// Assigns every row of `data` to the cluster of least reconstruction error (ties: the lower
// cluster index) and computes its weights and error. One SGEMM per block of rows against all
// means and bases (component-major columns) gives every cluster's error up to the common
// ||x||^2 and the chosen cluster's weights (float products of the centred row); the stored
// error is that of the reconstruction with exactly those weights, from the float residual
// summed in double.
Assignment assign_rows(const FitData& data, const LocalPcaModel& model);
// The same into `out`, reusing its buffers.
void assign_rows(const FitData& data, const LocalPcaModel& model, Assignment& out);
// assign_rows, and with `top` (candidates >= 1) also each
// row's `candidates` clusters of least error, least first: top[r * candidates + i], i <
// candidates (the first is the row's cluster; with fewer clusters than candidates, or NaN
// errors, the last slots repeat it). top holds rows x candidates entries.
void assign_rows_finding(const FitData& data, const LocalPcaModel& model, Assignment& out, std::size_t candidates, std::uint32_t* top);

// assign_rows restricted to each row's `candidates` clusters top[r * candidates + i] (as
// assign_rows_finding gives them, for this or another model): the cluster of least error among
// those (ties: the lower index), its weights and its error as assign_rows computes them. The
// errors are per-candidate dot products instead of one SGEMM over every cluster: C / candidates
// times fewer products. The same bits for any thread count.
void assign_rows_among(const FitData& data, const LocalPcaModel& model, std::size_t candidates, const std::uint32_t* top,
                       Assignment& out);

// assign_rows with the work shared by the processes of dist::world() (collective; one process:
// assign_rows): each assigns a run of whole kAssignBlockRows blocks, and every process gets all
// rows' results, the bits of assign_rows.
Assignment assign_rows_shared(const FitData& data, const LocalPcaModel& model);

// Per-cluster mean and top-K principal components of the rows assigned to it. Clusters without
// rows keep the mean and basis of `previous` (if given) or get a zero mean and unit basis.
LocalPcaModel fit_clusters(const FitData& data, const std::vector<std::uint32_t>& cluster, int clusters, int components,
                           const LocalPcaModel* previous = nullptr);

// k-means++ seeds: `clusters` distinct rows of a deterministic subsample of `sample_rows` rows.
// Returns indices into data.rows. `data` must hold every row (FitData::holds_all).
std::vector<std::uint32_t> kmeans_pp_seeds(const FitData& data, int clusters, std::size_t sample_rows, std::uint64_t seed);

// Removes a fit checkpoint (after the output it led to is written). Missing files are fine.
void remove_fit_checkpoint(const std::filesystem::path& checkpoint);

// Rows per SGEMM block in the reassignment (fixed: results do not depend on the thread count).
inline constexpr std::size_t kAssignBlockRows = 256;

}  // namespace slf
