// The local PCA fit over the rows of every process of an MPI job, private to the compress module:
// slices of the fit's rows, the fetch of rows from the processes that hold them, the
// reassignment of this process's rows with the stage's total error, and the rows of largest
// error over all processes.
//
// The rows of a stage are cut into fixed shards of FitOptions::shard_rows rows, and each process
// of dist::world() works on a contiguous run of whole shards (dist::split over the shards; one
// process: all of them). A process assigns only its rows. The fit's statistics are per-cluster
// counts, sums and scatter matrices, accumulated in fixed point (local_pca_stats.h) so that their
// sum over the processes is exact, and the result is the same bits for any process and thread
// count. The eigen-solves are split over the processes by cluster.
#pragma once

#include "slf/compress/local_pca.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace slf::local_pca {

// d's rows [r.begin, r.end) (the same data, columns and stride; the held rows among them).
FitData slice_rows(const FitData& d, RowRange r);

// The values of rows idx (ascending indices into d.rows) restricted to the columns, contiguous
// (idx.size() x dims floats), on every process. shard_rows 0: d holds every row on every process,
// copied here. Otherwise (collective, on every process alike: the data is sharded on some
// process) each process copies those in its rows of the fit, local_rows_of_fit(n, shard_rows),
// which are consecutive in idx and follow those of the lower ranks.
std::vector<float> fetch_rows(const FitData& d, std::span<const std::uint32_t> idx, std::size_t shard_rows);

// Assigns this process's rows (`mine`, the stage's rows from `first` on) and sets the total
// error to the stage's, the block errors added in block order over all processes, as
// assign_rows adds them on one process.
// With `find`: also each row's `candidates` clusters of least error (assign_rows_finding); with
// `among`: only among those (assign_rows_among).
void assign_local(const FitData& mine, const LocalPcaModel& model, Assignment& a, std::size_t candidates = 0,
                  std::uint32_t* find = nullptr, const std::uint32_t* among = nullptr);

// The stage rows of the `take` largest errors over all processes (ties: the lower row), largest
// first; `error` holds this process's rows, the stage's rows from `first` on.
std::vector<std::uint64_t> rows_of_largest_error(const std::vector<double>& error, std::size_t first, std::size_t take);

}  // namespace slf::local_pca
