// The process group (slf/dist/dist.h): MPI when built with it and started by a launcher,
// otherwise one process.
#include "slf/dist/dist.h"

#include "slf/core/error.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <list>
#include <thread>

#ifdef SLF_HAVE_MPI
#include <mpi.h>
#endif

namespace slf::dist {

namespace {

Context g_world;
bool g_mpi = false;  // MPI initialised by init()
Traffic g_traffic;

// Writes the root's counts to $SLF_DIST_TRAFFIC (JSON).
void write_traffic() {
    const char* path = std::getenv("SLF_DIST_TRAFFIC");
    if (!path || !*path || !g_world.is_root()) return;
    if (std::FILE* f = std::fopen(path, "w")) {
        const Traffic& t = g_traffic;
        std::fprintf(f,
                     "{\"ranks\": %d, \"broadcast_calls\": %llu, \"broadcast_bytes\": %llu, \"allgather_calls\": %llu, "
                     "\"allgather_bytes\": %llu, \"sum_calls\": %llu, \"sum_bytes\": %llu, \"to_root_messages\": %llu, "
                     "\"to_root_bytes\": %llu, \"exchange_calls\": %llu, \"exchange_bytes\": %llu}\n",
                     g_world.size, (unsigned long long)t.broadcast_calls, (unsigned long long)t.broadcast_bytes,
                     (unsigned long long)t.allgather_calls, (unsigned long long)t.allgather_bytes, (unsigned long long)t.sum_calls,
                     (unsigned long long)t.sum_bytes, (unsigned long long)t.to_root_messages, (unsigned long long)t.to_root_bytes,
                     (unsigned long long)t.exchange_calls, (unsigned long long)t.exchange_bytes);
        std::fclose(f);
    }
}

// Tag of the messages of send_to_root.
constexpr int kResultTag = 7;
// Tag of the root's notice to the other ranks that it is ending the job (error_exit).
constexpr int kErrorTag = 9;
// How long a rank other than the root waits for that notice before reporting its own error: longer
// than ranks that meet the same error drift apart on a loaded machine.
constexpr std::chrono::seconds kErrorNoticeWait{5};

bool started_by_launcher() {
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
        if (std::getenv(v)) return true;
    return false;
}

template <class T>
std::vector<T> ordered_sum_impl(std::span<const T> mine, std::size_t shards, std::size_t width) {
    SLF_CHECK(width > 0 && mine.size() % width == 0, "ordered_sum: {} values in partials of {}", mine.size(), width);
    std::vector<T> all = world().distributed() ? allgather(mine) : std::vector<T>(mine.begin(), mine.end());
    SLF_CHECK(all.size() == shards * width);
    std::vector<T> out(width, T(0));
    if (shards == 0) return out;
    std::copy_n(all.begin(), width, out.begin());
    for (std::size_t s = 1; s < shards; ++s)
        for (std::size_t j = 0; j < width; ++j) out[j] += all[s * width + j];
    return out;
}

#ifdef SLF_HAVE_MPI
struct PendingSend {
    MPI_Request request = MPI_REQUEST_NULL;
    std::vector<std::uint8_t> bytes;
};
std::list<PendingSend> g_sends;

// Sends complete as they can; finished ones are dropped.
void reap_sends() {
    for (auto it = g_sends.begin(); it != g_sends.end();) {
        int done = 0;
        MPI_Test(&it->request, &done, MPI_STATUS_IGNORE);
        it = done ? g_sends.erase(it) : std::next(it);
    }
}

Message receive_probed(const MPI_Status& st) {
    int count = 0;
    MPI_Get_count(&st, MPI_BYTE, &count);
    Message m;
    m.source = st.MPI_SOURCE;
    m.bytes.resize(static_cast<std::size_t>(count));
    ++g_traffic.to_root_messages;
    g_traffic.to_root_bytes += m.bytes.size();
    MPI_Recv(m.bytes.data(), count, MPI_BYTE, st.MPI_SOURCE, kResultTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return m;
}
#endif

}  // namespace

const Context& world() { return g_world; }

bool built_with_mpi() {
#ifdef SLF_HAVE_MPI
    return true;
#else
    return false;
#endif
}

void init(int* argc, char*** argv) {
#ifdef SLF_HAVE_MPI
    if (g_mpi || !started_by_launcher()) return;
    int provided = 0;
    // Only the main thread calls MPI (outside parallel loops).
    MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
    g_mpi = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &g_world.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_world.size);
    // Errors are ours to report (error_exit); MPI's own end the job.
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_ARE_FATAL);
#else
    (void)argc, (void)argv;
#endif
}

void finalize() {
#ifdef SLF_HAVE_MPI
    if (!g_mpi) return;
    complete_sends();
    write_traffic();
    MPI_Finalize();
    g_mpi = false;
    g_world = Context{};
#endif
}

int error_exit(const std::string& line, int code) {
#ifdef SLF_HAVE_MPI
    if (g_mpi && g_world.size > 1) {
        // An error every rank meets (an argument, an unreadable input) is reported once, by the root;
        // an error of one rank's own work by that rank. The root tells every other rank that it is
        // ending the job (a one-byte message, sent before its line is printed); a rank that gets
        // the notice stays silent and waits for MPI_Abort to end it. A rank that has no notice
        // within kErrorNoticeWait reports its own error: the root is then busy elsewhere (e.g. waiting
        // for this rank in a collective) and would not report it.
        if (g_world.is_root()) {
            static const char notice = 1;
            std::vector<MPI_Request> sent(static_cast<std::size_t>(g_world.size - 1), MPI_REQUEST_NULL);
            for (int r = 1; r < g_world.size; ++r)
                MPI_Isend(&notice, 1, MPI_BYTE, r, kErrorTag, MPI_COMM_WORLD, &sent[static_cast<std::size_t>(r - 1)]);
            std::fprintf(stderr, "%s\n", line.c_str());
            std::fflush(stderr);
            // Let the notices leave (small messages complete at once) before the job is ended.
            const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
            int done = 0;
            while (!done && std::chrono::steady_clock::now() < deadline) {
                MPI_Testall(static_cast<int>(sent.size()), sent.data(), &done, MPI_STATUSES_IGNORE);
                if (!done) std::this_thread::sleep_for(std::chrono::milliseconds(5));
            }
        } else {
            char notice = 0;
            MPI_Request pending = MPI_REQUEST_NULL;
            MPI_Irecv(&notice, 1, MPI_BYTE, 0, kErrorTag, MPI_COMM_WORLD, &pending);
            const auto deadline = std::chrono::steady_clock::now() + kErrorNoticeWait;
            int noticed = 0;
            while (!noticed && std::chrono::steady_clock::now() < deadline) {
                MPI_Test(&pending, &noticed, MPI_STATUS_IGNORE);
                if (!noticed) std::this_thread::sleep_for(std::chrono::milliseconds(10));
            }
            if (noticed) {
                // The root reports and ends the job; should its MPI_Abort not reach this rank, end
                // it quietly after a while.
                std::this_thread::sleep_for(std::chrono::seconds(60));
            } else {
                std::fprintf(stderr, "%s\n", line.c_str());
                std::fflush(stderr);
            }
        }
        MPI_Abort(MPI_COMM_WORLD, code);
        std::_Exit(code);
    }
#endif
    std::fprintf(stderr, "%s\n", line.c_str());
    return code;
}

void barrier() {
#ifdef SLF_HAVE_MPI
    if (g_mpi) MPI_Barrier(MPI_COMM_WORLD);
#endif
}

namespace {
void broadcast_raw(void* data, std::size_t bytes, int root) {
#ifdef SLF_HAVE_MPI
    if (!g_mpi || g_world.size == 1) return;
    auto* p = static_cast<char*>(data);
    constexpr std::size_t kChunk = std::size_t(1) << 30;  // MPI counts are int
    for (std::size_t at = 0; at < bytes; at += kChunk)
        MPI_Bcast(p + at, static_cast<int>(std::min(kChunk, bytes - at)), MPI_BYTE, root, MPI_COMM_WORLD);
#else
    (void)data, (void)bytes, (void)root;
#endif
}
}  // namespace

const Traffic& traffic() { return g_traffic; }

void broadcast(void* data, std::size_t bytes, int root) {
    if (!g_world.distributed()) return;
    ++g_traffic.broadcast_calls;
    g_traffic.broadcast_bytes += bytes;
    broadcast_raw(data, bytes, root);
}

void broadcast(std::string& s, int root) {
    std::uint64_t n = s.size();
    broadcast(&n, sizeof n, root);
    s.resize(static_cast<std::size_t>(n));
    if (n) broadcast(s.data(), s.size(), root);
}

std::vector<std::uint8_t> allgather(std::span<const std::uint8_t> mine, std::vector<std::size_t>* counts) {
#ifdef SLF_HAVE_MPI
    if (g_mpi && g_world.size > 1) {
        const int n = g_world.size;
        std::uint64_t size = mine.size();
        std::vector<std::uint64_t> sizes(static_cast<std::size_t>(n));
        MPI_Allgather(&size, 1, MPI_UINT64_T, sizes.data(), 1, MPI_UINT64_T, MPI_COMM_WORLD);
        std::uint64_t total = 0;
        for (auto s : sizes) total += s;
        std::vector<std::uint8_t> out(static_cast<std::size_t>(total));
        if (total <= static_cast<std::uint64_t>(std::numeric_limits<int>::max())) {
            // MPI_Allgatherv (its counts and displacements are ints).
            std::vector<int> lengths(static_cast<std::size_t>(n)), displs(static_cast<std::size_t>(n));
            int at = 0;
            for (int r = 0; r < n; ++r) {
                lengths[static_cast<std::size_t>(r)] = static_cast<int>(sizes[static_cast<std::size_t>(r)]);
                displs[static_cast<std::size_t>(r)] = at;
                at += lengths[static_cast<std::size_t>(r)];
            }
            MPI_Allgatherv(mine.data(), static_cast<int>(mine.size()), MPI_BYTE, out.data(), lengths.data(), displs.data(), MPI_BYTE,
                           MPI_COMM_WORLD);
        } else {
            // One broadcast per rank (the counts pass MPI_Allgatherv's int limit).
            std::uint64_t at = 0;
            for (int r = 0; r < n; ++r) {
                const std::size_t s = static_cast<std::size_t>(sizes[static_cast<std::size_t>(r)]);
                if (r == g_world.rank && s) std::memcpy(out.data() + at, mine.data(), s);
                broadcast_raw(out.data() + at, s, r);
                at += s;
            }
        }
        if (counts) counts->assign(sizes.begin(), sizes.end());
        ++g_traffic.allgather_calls;
        g_traffic.allgather_bytes += total;
        return out;
    }
#endif
    if (counts) counts->assign(1, mine.size());
    return {mine.begin(), mine.end()};
}

void allgather_in_place(void* data, std::span<const std::size_t> offsets) {
    if (!g_world.distributed()) return;
    SLF_CHECK(offsets.size() == static_cast<std::size_t>(g_world.size) + 1, "{} offsets for {} ranks", offsets.size(), g_world.size);
    for (std::size_t r = 0; r < static_cast<std::size_t>(g_world.size); ++r) {
        SLF_CHECK(offsets[r] <= offsets[r + 1], "offsets {} > {} (rank {})", offsets[r], offsets[r + 1], r);
        broadcast_raw(static_cast<char*>(data) + offsets[r], offsets[r + 1] - offsets[r], static_cast<int>(r));
    }
    ++g_traffic.allgather_calls;
    g_traffic.allgather_bytes += offsets.back() - offsets.front();
}

std::uint64_t sum(std::uint64_t mine) {
#ifdef SLF_HAVE_MPI
    if (g_mpi && g_world.size > 1) {
        std::uint64_t out = 0;
        MPI_Allreduce(&mine, &out, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
        ++g_traffic.sum_calls;
        g_traffic.sum_bytes += sizeof out;
        return out;
    }
#endif
    return mine;
}

std::vector<std::vector<std::uint8_t>> exchange(const std::vector<std::vector<std::uint8_t>>& to_rank) {
    const std::size_t n = static_cast<std::size_t>(g_world.size);
    SLF_CHECK(to_rank.size() == n, "exchange: {} parts for {} ranks", to_rank.size(), n);
    if (!g_world.distributed()) return to_rank;
#ifdef SLF_HAVE_MPI
    constexpr std::uint64_t kMaxPart = static_cast<std::uint64_t>(std::numeric_limits<int>::max());
    std::vector<std::uint64_t> send_sizes(n), recv_sizes(n);
    for (std::size_t q = 0; q < n; ++q) send_sizes[q] = to_rank[q].size();
    MPI_Alltoall(send_sizes.data(), 1, MPI_UINT64_T, recv_sizes.data(), 1, MPI_UINT64_T, MPI_COMM_WORLD);
    std::vector<int> send_counts(n), send_displs(n), recv_counts(n), recv_displs(n);
    std::uint64_t send_total = 0, recv_total = 0;
    for (std::size_t q = 0; q < n; ++q) {
        SLF_CHECK(send_total + send_sizes[q] <= kMaxPart && recv_total + recv_sizes[q] <= kMaxPart,
                  "exchange: parts of {} and {} bytes beyond MPI's int counts", send_sizes[q], recv_sizes[q]);
        send_counts[q] = static_cast<int>(send_sizes[q]), send_displs[q] = static_cast<int>(send_total);
        recv_counts[q] = static_cast<int>(recv_sizes[q]), recv_displs[q] = static_cast<int>(recv_total);
        send_total += send_sizes[q], recv_total += recv_sizes[q];
    }
    std::vector<std::uint8_t> send(static_cast<std::size_t>(send_total)), recv(static_cast<std::size_t>(recv_total));
    for (std::size_t q = 0; q < n; ++q)
        if (!to_rank[q].empty()) std::memcpy(send.data() + send_displs[q], to_rank[q].data(), to_rank[q].size());
    MPI_Alltoallv(send.data(), send_counts.data(), send_displs.data(), MPI_BYTE, recv.data(), recv_counts.data(), recv_displs.data(),
                  MPI_BYTE, MPI_COMM_WORLD);
    std::vector<std::vector<std::uint8_t>> out(n);
    for (std::size_t q = 0; q < n; ++q) out[q].assign(recv.begin() + recv_displs[q], recv.begin() + recv_displs[q] + recv_counts[q]);
    ++g_traffic.exchange_calls;
    g_traffic.exchange_bytes += send_total - send_sizes[static_cast<std::size_t>(g_world.rank)];
    return out;
#else
    return to_rank;
#endif
}

void sum_in_place(std::span<std::uint64_t> values) {
#ifdef SLF_HAVE_MPI
    if (g_mpi && g_world.size > 1) {
        // In pieces whose count fits MPI's int.
        constexpr std::size_t kPiece = std::size_t(1) << 28;
        for (std::size_t at = 0; at < values.size(); at += kPiece) {
            const int count = static_cast<int>(std::min(kPiece, values.size() - at));
            MPI_Allreduce(MPI_IN_PLACE, values.data() + at, count, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
        }
        ++g_traffic.sum_calls;
        g_traffic.sum_bytes += values.size_bytes();
    }
#endif
    (void)values;
}

void max_in_place(std::span<double> values) {
#ifdef SLF_HAVE_MPI
    if (g_mpi && g_world.size > 1 && !values.empty()) {
        MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
        ++g_traffic.sum_calls;
        g_traffic.sum_bytes += values.size_bytes();
    }
#endif
    (void)values;
}

double max(double mine) {
    max_in_place(std::span<double>(&mine, 1));
    return mine;
}

Range split(std::size_t count, int rank, int size) {
    SLF_CHECK(size >= 1 && rank >= 0 && rank < size);
    const std::size_t s = static_cast<std::size_t>(size), r = static_cast<std::size_t>(rank);
    const std::size_t base = count / s, extra = count % s;
    Range out;
    out.begin = r * base + std::min(r, extra);
    out.end = out.begin + base + (r < extra ? 1 : 0);
    return out;
}

std::vector<double> ordered_sum(std::span<const double> mine, std::size_t shards, std::size_t width) {
    return ordered_sum_impl(mine, shards, width);
}
std::vector<float> ordered_sum(std::span<const float> mine, std::size_t shards, std::size_t width) {
    return ordered_sum_impl(mine, shards, width);
}

WorkQueue::WorkQueue(std::uint64_t count) : m_count(count) {
#ifdef SLF_HAVE_MPI
    if (g_mpi && g_world.size > 1) {
        auto* win = new MPI_Win;
        const MPI_Aint bytes = g_world.is_root() ? static_cast<MPI_Aint>(sizeof(std::uint64_t)) : 0;
        MPI_Win_allocate(bytes, sizeof(std::uint64_t), MPI_INFO_NULL, MPI_COMM_WORLD, &m_counter, win);
        if (g_world.is_root()) *m_counter = 0;
        MPI_Barrier(MPI_COMM_WORLD);  // the counter is zero before anyone adds to it
        MPI_Win_lock_all(0, *win);
        m_window = win;
    }
#endif
}

WorkQueue::~WorkQueue() {
#ifdef SLF_HAVE_MPI
    if (m_window) {
        auto* win = static_cast<MPI_Win*>(m_window);
        MPI_Win_unlock_all(*win);
        MPI_Win_free(win);
        delete win;
    }
#endif
}

std::optional<std::uint64_t> WorkQueue::next() {
#ifdef SLF_HAVE_MPI
    if (m_window) {
        auto* win = static_cast<MPI_Win*>(m_window);
        const std::uint64_t one = 1;
        std::uint64_t got = 0;
        MPI_Fetch_and_op(&one, &got, MPI_UINT64_T, 0, 0, MPI_SUM, *win);
        MPI_Win_flush(0, *win);
        if (got >= m_count) return std::nullopt;
        return got;
    }
#endif
    if (m_local >= m_count) return std::nullopt;
    return m_local++;
}

void send_to_root(std::vector<std::uint8_t> bytes) {
#ifdef SLF_HAVE_MPI
    if (g_mpi && g_world.size > 1) {
        SLF_CHECK(!g_world.is_root() && bytes.size() < (std::size_t(1) << 31));
        reap_sends();
        g_sends.emplace_back();
        PendingSend& p = g_sends.back();
        p.bytes = std::move(bytes);
        ++g_traffic.to_root_messages;
        g_traffic.to_root_bytes += p.bytes.size();
        MPI_Isend(p.bytes.data(), static_cast<int>(p.bytes.size()), MPI_BYTE, 0, kResultTag, MPI_COMM_WORLD, &p.request);
        return;
    }
#endif
    (void)bytes;
    SLF_CHECK(false, "send_to_root in a single process");
}

void complete_sends() {
#ifdef SLF_HAVE_MPI
    for (auto& p : g_sends) MPI_Wait(&p.request, MPI_STATUS_IGNORE);
    g_sends.clear();
#endif
}

std::optional<Message> poll_root() {
#ifdef SLF_HAVE_MPI
    if (g_mpi && g_world.size > 1) {
        int flag = 0;
        MPI_Status st;
        MPI_Iprobe(MPI_ANY_SOURCE, kResultTag, MPI_COMM_WORLD, &flag, &st);
        if (!flag) return std::nullopt;
        return receive_probed(st);
    }
#endif
    return std::nullopt;
}

Message receive_root() {
#ifdef SLF_HAVE_MPI
    if (g_mpi && g_world.size > 1) {
        MPI_Status st;
        MPI_Probe(MPI_ANY_SOURCE, kResultTag, MPI_COMM_WORLD, &st);
        return receive_probed(st);
    }
#endif
    SLF_CHECK(false, "receive_root in a single process");
    return {};
}

}  // namespace slf::dist
