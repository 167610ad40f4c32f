// Compression of a surface light field into a CompressedSlf: resampling to the parabolic map,
// local PCA over the weighted values (valid texels, in-disk directions), rim fill of the bases,
// spatial mip levels, gutter dilation and weight quantisation.
//
// Spatial mip levels are "computed manually" (the paper): level l + 1 averages the raw data of
// the valid level-0 texels under each of its texels (box filter over 2 x 2 children, weighted by
// their valid counts), then every coarse texel is projected on the level-0 bases of the cluster
// that reconstructs it best. Gutter dilation then copies cluster and weights of covered texels
// into `gutter_rings` rings of uncovered neighbours (8-neighbourhood, one ring at a time), so
// that bilinear filtering at chart borders never reads an unfitted texel.
#pragma once

#include "slf/compress/compressed_slf.h"
#include "slf/compress/local_pca.h"
#include "slf/slf/exr_io.h"

#include <string>
#include <utility>
#include <vector>

namespace slf {

struct CompressOptions {
    CompressionMethod method = CompressionMethod::LocalPca;
    WeightEncoding encoding = WeightEncoding::Half;
    int map_side = 8;      // the data is resampled to parabolic:map_side if needed
    int levels = 0;        // spatial mip levels; 0: down to 1 x 1
    int gutter_rings = 2;  // rings of dilation per level (0: none)
    // One cluster per cluster_block x cluster_block texel block of every level (1: per texel;
    // 4: per 4 x 4 block, CompressedSlf::cluster_block; block_clusters.h). With 4, the fit's
    // model is then refitted up to block_refits times to its block-coherent assignment (each
    // refit: the means and bases of the blocks' texels, every texel's least-error cluster under
    // them, the blocks' choice again; kept while the error falls by more than fit.tolerance).
    // Needs one process (not an MPI job).
    int cluster_block = 1;
    int block_refits = 12;
    // Bases rounded to HALF (CompressedSlf::half_bases: half their GPU bytes).
    bool half_bases = false;
    // The fit (see FitOptions): clusters (forced to 1 for Pca), components (forced to 0 for Vq),
    // seed, iterations, tolerance, the schedule, the MPI shard size and the checkpoint. Its
    // initial_assignment stays empty: compress sets it from initial_cluster.
    //
    // The schedule, with the defaults of default_fit(): above 2 x warm_start_rows valid texels,
    // seeding and up to warm_start_max_iterations iterations on a warm_start_rows subsample in the
    // reduced span (warm_start_residual), up to reduced_max_iterations on all texels in that span,
    // each texel reassigned among its `candidates` nearest clusters (to `tolerance`), then
    // final_max_iterations in all dimensions (negative: none, only the reassignment in all
    // dimensions, among the same candidates, that gives the clusters and weights); smaller
    // inputs: up to max_iterations on all texels. The checkpoint (see FitOptions::checkpoint),
    // empty: none; the caller removes it after the output is written (remove_fit_checkpoint).
    FitOptions fit = default_fit();
    static constexpr int kWarmStartMaxIterations = 20;
    static constexpr int kFinalMaxIterations = -1;
    static constexpr int kReducedMaxIterations = 32;
    // FitOptions' defaults but for the schedule's iteration limits: kWarmStartMaxIterations,
    // kFinalMaxIterations and kReducedMaxIterations (FitOptions: 0, 0 and 0).
    static FitOptions default_fit() {
        FitOptions f;
        f.warm_start_max_iterations = kWarmStartMaxIterations;
        f.final_max_iterations = kFinalMaxIterations;
        f.reduced_max_iterations = kReducedMaxIterations;
        return f;
    }
    // Warm start (material swap): a level-0 cluster index per atlas texel (width x height), e.g.
    // CompressedSlf::levels[0].cluster of the previous material's .slfc with the same atlas and
    // cluster count; see FitOptions::initial_assignment. Empty: seed as usual.
    std::vector<std::uint32_t> initial_cluster;
};

struct CompressStats {
    double seconds_total = 0, seconds_resample = 0, seconds_fit = 0, seconds_levels = 0, seconds_quantise = 0;
    double seconds_prepare = 0;                          // validity/finiteness checks and the fit's row list
    double seconds_rim = 0;                              // least-squares rim fill of the bases
    double seconds_block_fit = 0;                        // cluster blocks (part of seconds_fit)
    std::vector<IterationReport> iterations;             // on all valid texels
    std::vector<IterationReport> warm_start_iterations;  // on the warm-start subsamples
    std::vector<StageReport> stages;                     // the fit's schedule (FitResult::stages)
    double seconds_seeding = 0, seconds_checkpoint = 0;  // parts of seconds_fit
    std::size_t resumed_iterations = 0;                  // read back from the checkpoint
    std::size_t valid_texels = 0;
    std::size_t weighted_dims = 0;  // D used in the fit: in-disk directions x 3
    int warm_start_dims = 0;        // of which the reduced warm start kept (0: none; FitResult)
};

struct CompressResult {
    CompressedSlf compressed;
    CompressStats stats;
};

// Throws slf::Error for bad options against the data (clusters > valid texels, components > D,
// non-finite values, no valid texel). Reports each iteration with progress_message().
CompressResult compress(const SurfaceLightField& slf, const CompressOptions& options, const IterationCallback& on_iteration = {});

// compress() for the processes of an mpirun job (dist::world()) that each hold only a band of
// the SLF's rows: compress_band_rows gives a process the rows [first, last) to read (from the
// atlas's validity; read_slf_exr_band), compress_band compresses with them. Collective: every
// process gets the whole result, the bits of compress() on the whole SLF with the same options
// at any process count (one process: the band is every row). Non-finite values are refused with
// `where` naming the input (check_finite's message).
std::pair<int, int> compress_band_rows(const std::vector<std::uint8_t>& atlas_mask, int width, int height,
                                       const CompressOptions& options);
CompressResult compress_band(const SlfBand& band, const std::string& where, const CompressOptions& options,
                             const IterationCallback& on_iteration = {});

// Level l + 1 of raw data from level l: values averaged over valid level-0 texels, `count` the
// number of valid level-0 texels under each texel (updated to the coarse level's counts).
SurfaceLightField downsample_level(const SurfaceLightField& fine, const std::vector<std::uint32_t>& fine_count,
                                   std::vector<std::uint32_t>& coarse_count);

// Gutter dilation of one level in place (see above). Texels with valid == 1 are the sources.
// `filled` (if given): 1 for the sources and the texels the rings reached.
void dilate_level(CompressedLevel& level, int components, int rings, std::vector<std::uint8_t>* filled = nullptr);

}  // namespace slf
