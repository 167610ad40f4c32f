// Distributed work over processes (MPI; OpenMPI on Debian): the process group, a dynamic work
// queue, gathers, broadcasts, sums in a fixed order and abort-all. In the style of pbrt-v4's
// parallel.h, which hides threads: bake, generate and compress call these, never MPI directly.
//
// Built with MPI (CMake option SLF_MPI) and started by an MPI launcher (mpirun, srun), every
// call is collective over MPI_COMM_WORLD unless it says otherwise. Built without MPI, or run
// without a launcher, the group is one process and every call is a local no-op or copy: the
// binaries behave exactly as a single process.
//
// Determinism (docs/conventions.md): results must not depend on the process count. Work is
// decomposed by fixed units (tiles, blocks of rows) whose results do not depend on which rank
// computes them, and sums are taken in a fixed order over those units (ordered_sum), never with
// MPI_Allreduce, whose order depends on the process count.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace slf::dist {

// This process within the group.
struct Context {
    int rank = 0;
    int size = 1;
    bool is_root() const { return rank == 0; }
    bool distributed() const { return size > 1; }
};

// The group (size 1 before init() and in single-process runs).
const Context& world();

// True when slfkit was built with MPI (SLF_MPI).
bool built_with_mpi();

// Owned by main(): init() before anything else runs (MPI is initialised only when an MPI
// launcher started the process), finalize() before exit. Session does both (RAII).
void init(int* argc, char*** argv);
void finalize();
struct Session {
    Session(int* argc, char*** argv) { init(argc, argv); }
    ~Session() { finalize(); }
    Session(const Session&) = delete;
    Session& operator=(const Session&) = delete;
};

// Prints `line` (e.g. "error: ...") to stderr. Single process: returns `code`. Distributed: ends
// every rank with exit status `code` (MPI_Abort) and does not return. An error every rank meets
// is reported once, by the root: the root notifies the others before printing, and a rank other
// than the root prints its own line only when no notice came within a few seconds (its error is
// then its own: the root is waiting for it, or working).
int error_exit(const std::string& line, int code);

void barrier();

// The root's bytes into every rank's buffer (same size everywhere).
void broadcast(void* data, std::size_t bytes, int root = 0);
// The root's string / vector, resized on the other ranks.
void broadcast(std::string& s, int root = 0);
template <class T>
void broadcast(std::vector<T>& v, int root = 0) {
    std::uint64_t n = v.size();
    broadcast(&n, sizeof n, root);
    v.resize(static_cast<std::size_t>(n));
    if (n) broadcast(v.data(), static_cast<std::size_t>(n) * sizeof(T), root);
}

// Every rank's bytes, concatenated in rank order, on every rank; counts[r]: rank r's size.
std::vector<std::uint8_t> allgather(std::span<const std::uint8_t> mine, std::vector<std::size_t>* counts = nullptr);
template <class T>
std::vector<T> allgather(std::span<const T> mine) {
    const auto bytes = allgather(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(mine.data()), mine.size_bytes()));
    std::vector<T> out(bytes.size() / sizeof(T));
    if (!out.empty()) std::copy_n(bytes.data(), out.size() * sizeof(T), reinterpret_cast<std::uint8_t*>(out.data()));
    return out;
}

// The parts of one buffer that every rank holds, gathered in place: rank r holds bytes
// [offsets[r], offsets[r + 1]) of `data` (offsets: size + 1 ascending values) and receives every
// other rank's part at its place. One broadcast per rank, so no part is limited to int counts.
// Counted as an allgather of offsets[size] - offsets[0] bytes.
void allgather_in_place(void* data, std::span<const std::size_t> offsets);

// Every rank sends to_rank[q] to rank q (to_rank: one entry per rank, its own included) and
// receives what every rank sent it: result[q] from rank q (MPI_Alltoallv; every part below 2 GB).
// Collective. One process: its own part back.
std::vector<std::vector<std::uint8_t>> exchange(const std::vector<std::vector<std::uint8_t>>& to_rank);

// Integer sums are exact, so their order does not matter.
std::uint64_t sum(std::uint64_t mine);
// Every rank's vectors summed element by element, in place on every rank (same size
// everywhere): exact modulo 2^64, so the result does not depend on the process count or the
// reduction order (MPI_Allreduce). The fit's fixed-point statistics are summed this way.
void sum_in_place(std::span<std::uint64_t> values);
// The largest of every rank's values (exact): element by element in place, or one value.
void max_in_place(std::span<double> values);
double max(double mine);

// A fixed decomposition of `count` units into contiguous ranges, one per rank, as even as
// possible: rank r gets [begin, end).
struct Range {
    std::size_t begin = 0, end = 0;
    std::size_t size() const { return end - begin; }
};
Range split(std::size_t count, int rank, int size);
inline Range my_range(std::size_t count) { return split(count, world().rank, world().size); }

// The sum, in a fixed order, of `shards` partial accumulators of `width` values each: every rank
// passes the partials of a run of consecutive shards (shard-major), the runs in rank order
// covering every shard once (e.g. split(shards)'s ranges). Every rank gets
//   result[j] = (...((p_0[j] + p_1[j]) + p_2[j]) + ...) + p_{shards-1}[j]
// (p_0 first, then left to right): the same bits for any process count, as long as each shard's
// partial is computed the same way whichever rank owns it. Gathered to the root, summed, and
// broadcast.
std::vector<double> ordered_sum(std::span<const double> mine, std::size_t shards, std::size_t width);
std::vector<float> ordered_sum(std::span<const float> mine, std::size_t shards, std::size_t width);

// A dynamic work queue over [0, count): next() hands out the next unclaimed index to whichever
// rank asks (an atomic fetch-and-add on the root, MPI one-sided), nothing once all are out. The
// constructor and destructor are collective. Single process: 0, 1, 2, ...
class WorkQueue {
public:
    explicit WorkQueue(std::uint64_t count);
    ~WorkQueue();
    WorkQueue(const WorkQueue&) = delete;
    WorkQueue& operator=(const WorkQueue&) = delete;
    std::optional<std::uint64_t> next();

private:
    std::uint64_t m_count = 0, m_local = 0;
    void* m_window = nullptr;  // MPI_Win when distributed
    std::uint64_t* m_counter = nullptr;
};

// Results sent to the root as they are finished (the bake's tiles): not collective.
// send() posts a non-blocking send of a copy of the bytes; complete_sends() waits for all posted
// sends of this rank. receive() (root) blocks until a message from any rank arrives and returns it;
// poll() returns one only if one has arrived.
struct Message {
    int source = 0;
    std::vector<std::uint8_t> bytes;
};
void send_to_root(std::vector<std::uint8_t> bytes);
void complete_sends();
std::optional<Message> poll_root();
Message receive_root();

// What this process has moved through the calls above since init(), payload bytes only (MPI's
// own headers and the collectives' internal copies are not counted). Single process: zeros.
//   broadcast:  each broadcast's payload (std::string / vector sizes included);
//   allgather:  each allgather's result (every rank's part; ordered_sum is an allgather of the
//               partials); the counts exchanged first are not counted;
//   sum:        the integer sums (sum and sum_in_place: their payload, once per call) and max;
//   to_root:    messages of send_to_root, sent (ranks > 0) or received (the root);
//   exchange:   the parts this rank sent to other ranks.
// With the environment variable SLF_DIST_TRAFFIC=FILE, finalize() on the root writes its counts
// there as JSON (benchmarks read it: bench/dist.cpp).
struct Traffic {
    std::uint64_t broadcast_calls = 0, broadcast_bytes = 0;
    std::uint64_t allgather_calls = 0, allgather_bytes = 0;
    std::uint64_t sum_calls = 0, sum_bytes = 0;
    std::uint64_t to_root_messages = 0, to_root_bytes = 0;
    std::uint64_t exchange_calls = 0, exchange_bytes = 0;  // exchange: the bytes this rank sent to others
};
const Traffic& traffic();

}  // namespace slf::dist
