// dist: the process group, run as one process (ctest label dist) and under mpirun -np 2 and 3
// (label mpi). Every test is collective: all ranks run the same tests in the same order.
#include "slf/compress/local_pca.h"
#include "slf/dist/dist.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <numeric>

namespace slf {
namespace {

// A deterministic value per (shard, j) with magnitudes from 1e-3 to 1e15, so that the sum's
// bits depend on the order of the additions.
double partial_value(std::size_t shard, std::size_t j) {
    std::uint64_t z = shard * 0x9e3779b97f4a7c15ull + j * 0xbf58476d1ce4e5b9ull + 12345;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    const double u = static_cast<double>(z >> 11) * 0x1.0p-53;
    const double scale = std::pow(10.0, static_cast<double>((shard * 7 + j * 3) % 19) - 3.0);
    return (u - 0.3) * scale;
}

TEST(Dist, SplitCoversEveryUnitOnceInRankOrder) {
    for (std::size_t count : {0u, 1u, 2u, 7u, 64u, 1001u})
        for (int size = 1; size <= 6; ++size) {
            std::size_t next = 0, smallest = count, largest = 0;
            for (int r = 0; r < size; ++r) {
                const dist::Range range = dist::split(count, r, size);
                EXPECT_EQ(range.begin, next) << count << " units, rank " << r << " of " << size;
                next = range.end;
                smallest = std::min(smallest, range.size());
                largest = std::max(largest, range.size());
            }
            EXPECT_EQ(next, count);
            EXPECT_LE(largest - std::min(smallest, largest), 1u) << "uneven split";
        }
}

TEST(Dist, OrderedSumHasTheBitsOfTheSequentialSumAtAnyRankCount) {
    const std::size_t shards = 37, width = 5;
    const dist::Range mine = dist::my_range(shards);
    std::vector<double> partials;
    std::vector<float> partials_f;
    for (std::size_t s = mine.begin; s < mine.end; ++s)
        for (std::size_t j = 0; j < width; ++j) {
            partials.push_back(partial_value(s, j));
            partials_f.push_back(static_cast<float>(partial_value(s, j)));
        }
    const std::vector<double> got = dist::ordered_sum(partials, shards, width);
    const std::vector<float> got_f = dist::ordered_sum(partials_f, shards, width);
    // The one-process definition: p_0 + p_1 + ... left to right.
    std::vector<double> want(width);
    std::vector<float> want_f(width);
    for (std::size_t j = 0; j < width; ++j) {
        want[j] = partial_value(0, j);
        want_f[j] = static_cast<float>(partial_value(0, j));
        for (std::size_t s = 1; s < shards; ++s) {
            want[j] += partial_value(s, j);
            want_f[j] += static_cast<float>(partial_value(s, j));
        }
    }
    ASSERT_EQ(got.size(), width);
    EXPECT_EQ(std::memcmp(got.data(), want.data(), width * sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(got_f.data(), want_f.data(), width * sizeof(float)), 0);
    // The data is order-sensitive: summed back to front, some bits differ (so the check above
    // would catch an order that depended on the rank count).
    bool differs = false;
    for (std::size_t j = 0; j < width; ++j) {
        double rev = partial_value(shards - 1, j);
        for (std::size_t s = shards - 1; s-- > 0;) rev += partial_value(s, j);
        differs |= rev != want[j];
    }
    EXPECT_TRUE(differs);
}

// Integer sums and maxima are exact: every rank gets the same values whatever the rank count
// (here the values of rank r are functions of r, so the expected sums are known).
TEST(Dist, IntegerSumsAndMaximaAreExactOnEveryRank) {
    const auto& w = dist::world();
    std::vector<std::uint64_t> v(1000);
    for (std::size_t i = 0; i < v.size(); ++i)
        v[i] = static_cast<std::uint64_t>(static_cast<std::int64_t>(i) * (w.rank + 1) - 7);  // negatives wrap
    dist::sum_in_place(v);
    const std::int64_t ranks = w.size, rank_sum = ranks * (ranks + 1) / 2;
    for (std::size_t i = 0; i < v.size(); ++i)
        EXPECT_EQ(static_cast<std::int64_t>(v[i]), static_cast<std::int64_t>(i) * rank_sum - 7 * ranks) << i;
    std::vector<double> m = {double(w.rank), -double(w.rank), 0.5};
    dist::max_in_place(m);
    EXPECT_EQ(m[0], double(w.size - 1));
    EXPECT_EQ(m[1], 0.0);
    EXPECT_EQ(m[2], 0.5);
    EXPECT_EQ(dist::max(double(w.rank) * 2), double(w.size - 1) * 2);
}

TEST(Dist, WorkQueueHandsOutEveryIndexExactlyOnce) {
    const std::uint64_t count = 97;
    std::vector<std::uint64_t> got;
    {
        dist::WorkQueue queue(count);
        while (auto i = queue.next()) got.push_back(*i);
    }
    std::vector<std::uint64_t> all = dist::allgather<std::uint64_t>(got);
    std::sort(all.begin(), all.end());
    std::vector<std::uint64_t> want(count);
    std::iota(want.begin(), want.end(), 0u);
    EXPECT_EQ(all, want);
}

TEST(Dist, BroadcastAndAllgatherCarryTheRootsAndEveryRanksBytes) {
    const auto& w = dist::world();
    std::string s = w.is_root() ? std::string("from the root") : std::string();
    dist::broadcast(s);
    EXPECT_EQ(s, "from the root");
    std::vector<int> v = w.is_root() ? std::vector<int>{4, 5, 6} : std::vector<int>{};
    dist::broadcast(v);
    EXPECT_EQ(v, (std::vector<int>{4, 5, 6}));
    // Rank r contributes r + 1 copies of r.
    std::vector<int> mine(static_cast<std::size_t>(w.rank) + 1, w.rank);
    std::vector<int> all = dist::allgather<int>(mine);
    std::vector<int> want;
    for (int r = 0; r < w.size; ++r) want.insert(want.end(), static_cast<std::size_t>(r) + 1, r);
    EXPECT_EQ(all, want);
    EXPECT_EQ(dist::sum(static_cast<std::uint64_t>(w.rank) + 1), static_cast<std::uint64_t>(w.size) * (w.size + 1) / 2);
}

TEST(Dist, AllgatherInPlaceFillsEveryRanksPartOfOneBuffer) {
    const auto& w = dist::world();
    // Rank r holds [offsets[r], offsets[r + 1]) of 1000 bytes, parts of uneven sizes (one empty
    // at three ranks), the rest of its buffer garbage until the gather.
    const std::size_t n = 1000;
    std::vector<std::size_t> offsets(static_cast<std::size_t>(w.size) + 1);
    for (int r = 0; r <= w.size; ++r) offsets[static_cast<std::size_t>(r)] = n * static_cast<std::size_t>(r * r) / (w.size * w.size);
    if (w.size == 3) offsets[2] = offsets[1];
    auto value = [](std::size_t i) { return static_cast<std::uint8_t>(i * 7 + 3); };
    std::vector<std::uint8_t> buffer(n, 0xee);
    for (std::size_t i = offsets[static_cast<std::size_t>(w.rank)]; i < offsets[static_cast<std::size_t>(w.rank) + 1]; ++i)
        buffer[i] = value(i);
    const std::uint64_t before = dist::traffic().allgather_bytes;
    dist::allgather_in_place(buffer.data(), offsets);
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < n; ++i) wrong += buffer[i] != value(i);
    EXPECT_EQ(wrong, 0u) << "bytes not gathered";
    EXPECT_EQ(dist::traffic().allgather_bytes - before, w.distributed() ? n : 0u);
}

TEST(Dist, ExchangeDeliversEveryRanksPartForEachRank) {
    const int me = dist::world().rank, n = dist::world().size;
    // Rank r sends rank q (3 r + q) % 5 bytes (some empty), byte i = 16 r + q + i.
    auto part = [](int r, int q) {
        std::vector<std::uint8_t> v;
        for (int i = 0; i < (3 * r + q) % 5; ++i) v.push_back(static_cast<std::uint8_t>(16 * r + q + i));
        return v;
    };
    std::vector<std::vector<std::uint8_t>> out(static_cast<std::size_t>(n));
    for (int q = 0; q < n; ++q) out[static_cast<std::size_t>(q)] = part(me, q);
    const std::uint64_t before = dist::traffic().exchange_bytes;
    const auto in = dist::exchange(out);
    ASSERT_EQ(in.size(), static_cast<std::size_t>(n));
    std::uint64_t sent = 0;
    for (int q = 0; q < n; ++q) {
        EXPECT_EQ(in[static_cast<std::size_t>(q)], part(q, me)) << "from rank " << q;
        if (q != me) sent += part(me, q).size();
    }
    EXPECT_EQ(dist::traffic().exchange_bytes - before, n > 1 ? sent : 0u);
}

TEST(Dist, ResultsSentToTheRootArriveWithTheirSource) {
    const auto& w = dist::world();
    if (!w.distributed()) {
        EXPECT_FALSE(dist::poll_root().has_value());
        return;
    }
    constexpr int kPerRank = 3;
    if (!w.is_root()) {
        for (int k = 0; k < kPerRank; ++k) {
            std::vector<std::uint8_t> bytes(1000 + static_cast<std::size_t>(k) * 100000, static_cast<std::uint8_t>(w.rank * 10 + k));
            dist::send_to_root(std::move(bytes));
        }
        dist::complete_sends();
    } else {
        std::vector<int> seen(static_cast<std::size_t>(w.size), 0);
        for (int m = 0; m < kPerRank * (w.size - 1); ++m) {
            dist::Message msg = dist::receive_root();
            ASSERT_GT(msg.source, 0);
            ASSERT_LT(msg.source, w.size);
            const int k = seen[static_cast<std::size_t>(msg.source)]++;  // in order per source (MPI non-overtaking)
            EXPECT_EQ(msg.bytes.size(), 1000 + static_cast<std::size_t>(k) * 100000);
            EXPECT_EQ(msg.bytes.front(), static_cast<std::uint8_t>(msg.source * 10 + k));
        }
    }
    dist::barrier();
}

// --- the fit over sharded data (FitData::held_begin/held_end) -----------------------------

// Rows of `stride` floats (the fit's columns every other one of the first 2 * dims), every
// seventh texel invalid: points around `centres` centres in a 6-dimensional subspace plus a little
// noise, so that the reduced warm start has a span to find.
struct ShardedProblem {
    std::size_t texels = 0, stride = 0;
    std::vector<float> values;
    FitData full;  // every row held

    ShardedProblem(std::size_t n_texels, std::size_t dims, int centres) : texels(n_texels), stride(2 * dims + 1) {
        values.resize(texels * stride);
        std::uint64_t z = 77;
        auto next = [&z] {
            z = z * 6364136223846793005ull + 1442695040888963407ull;
            return static_cast<double>(z >> 11) * 0x1.0p-53;
        };
        std::vector<double> axes(6 * dims), centre(static_cast<std::size_t>(centres) * 6);
        for (double& a : axes) a = next() - 0.5;
        for (double& c : centre) c = 4.0 * (next() - 0.5);
        for (std::size_t t = 0; t < texels; ++t) {
            const std::size_t c = t % static_cast<std::size_t>(centres);
            double coef[6];
            for (std::size_t a = 0; a < 6; ++a) coef[a] = centre[c * 6 + a] + 0.3 * (next() - 0.5);
            for (std::size_t j = 0; j < dims; ++j) {
                double v = 1e-4 * (next() - 0.5);
                for (std::size_t a = 0; a < 6; ++a) v += coef[a] * axes[a * dims + j];
                values[t * stride + 2 * j] = static_cast<float>(v);
                values[t * stride + 2 * j + 1] = -1e30f;  // never a column of the fit
            }
        }
        full.data = values.data();
        full.stride = stride;
        for (std::size_t j = 0; j < dims; ++j) full.columns.push_back(static_cast<std::uint32_t>(2 * j));
        for (std::size_t t = 0; t < texels; ++t)
            if (t % 7 != 3) full.rows.push_back(static_cast<std::uint32_t>(t));
    }

    // This process's rows of the fit only, copied into `band` (the texels they span): the
    // data as a process holding only its shard of the SLF has it.
    FitData sharded(std::size_t shard_rows, std::vector<float>& band) const {
        FitData d = full;
        const RowRange own = local_rows_of_fit(full.rows.size(), shard_rows);
        d.held_begin = own.begin, d.held_end = own.end;
        band.clear();
        d.data = nullptr;
        d.base = 0;
        if (own.size() > 0) {
            const std::size_t t0 = full.rows[own.begin], t1 = full.rows[own.end - 1] + 1;
            band.assign(values.begin() + static_cast<std::ptrdiff_t>(t0 * stride),
                        values.begin() + static_cast<std::ptrdiff_t>(t1 * stride));
            d.data = band.data();
            d.base = t0;
        }
        return d;
    }
};

// 8 clusters x 2 components, a 1000-row k-means++ sample, 256-row shards, a 512-row warm start.
FitOptions small_fit(int max_iterations) {
    FitOptions o;
    o.clusters = 8;
    o.components = 2;
    o.max_iterations = max_iterations;
    o.seed_rows = 1000;
    o.shard_rows = 256;
    o.warm_start_rows = 512;
    return o;
}

void expect_same_fit(const FitResult& a, const FitResult& b, const char* what) {
    SCOPED_TRACE(what);
    ASSERT_EQ(a.model.mean.size(), b.model.mean.size());
    ASSERT_EQ(a.model.basis.size(), b.model.basis.size());
    EXPECT_EQ(0, std::memcmp(a.model.mean.data(), b.model.mean.data(), a.model.mean.size() * sizeof(float)));
    EXPECT_EQ(0, std::memcmp(a.model.basis.data(), b.model.basis.data(), a.model.basis.size() * sizeof(float)));
    EXPECT_EQ(a.assignment.cluster, b.assignment.cluster);
    EXPECT_EQ(a.assignment.weights, b.assignment.weights);
    EXPECT_EQ(a.assignment.error, b.assignment.error);
    EXPECT_EQ(a.assignment.total_error, b.assignment.total_error);
    ASSERT_EQ(a.iterations.size(), b.iterations.size());
    ASSERT_EQ(a.warm_start_iterations.size(), b.warm_start_iterations.size());
    for (std::size_t i = 0; i < a.iterations.size(); ++i) EXPECT_EQ(a.iterations[i].error, b.iterations[i].error) << i;
    EXPECT_EQ(a.warm_start_dims, b.warm_start_dims);
}

TEST(DistFit, AProcessHoldingOnlyItsShardFitsTheBitsOfOneHoldingEveryRow) {
    const ShardedProblem p(3500, 24, 9);
    const std::size_t n = p.full.rows.size();  // 3000
    struct Case {
        const char* name;
        std::size_t shard_rows, warm_start_rows;
        double residual;
        bool initial;
    };
    const Case cases[] = {
        {"subsample stage, reduced", 256, 512, FitOptions::kWarmStartResidual, false},
        {"subsample stage, all dimensions", 256, 512, 0.0, false},
        {"seeded on all rows", 256, 0, 0.0, false},
        {"initial assignment with an empty cluster (re-seeded)", 256, 0, 0.0, true},
        {"two shards (a rank without rows at 3 ranks)", 2048, 512, FitOptions::kWarmStartResidual, false},
    };
    for (const Case& c : cases) {
        FitOptions o = small_fit(6);
        o.seed = 5;
        o.tolerance = 0;
        o.shard_rows = c.shard_rows;
        o.warm_start_rows = c.warm_start_rows;
        o.warm_start_residual = c.residual;
        if (c.initial) {
            o.initial_assignment.resize(n);
            for (std::size_t r = 0; r < n; ++r) o.initial_assignment[r] = static_cast<std::uint32_t>(r % 7);  // cluster 7 empty
        }
        std::vector<float> band;
        const FitData mine = p.sharded(c.shard_rows, band);
        const FitResult held = fit_local_pca(p.full, o);
        const FitResult sharded = fit_local_pca(mine, o);
        expect_same_fit(held, sharded, c.name);
        if (c.warm_start_rows > 0) {
            EXPECT_FALSE(sharded.warm_start_iterations.empty()) << c.name;
        }
        if (c.residual > 0 && c.warm_start_rows > 0) {
            EXPECT_GT(sharded.warm_start_dims, 0) << c.name;
        }
        if (c.initial) {
            ASSERT_FALSE(sharded.iterations.empty());
            EXPECT_GT(sharded.iterations.front().reseeded, 0u) << c.name;
        }
    }
}

TEST(DistFit, ACheckpointOfShardedDataIsTheCheckpointOfTheSameDataHeldWhole) {
    const ShardedProblem p(3500, 24, 9);
    // One path for every rank: the root's process id.
    std::int64_t pid = static_cast<std::int64_t>(::getpid());
    dist::broadcast(&pid, sizeof pid, 0);
    const std::filesystem::path ckpt = std::filesystem::temp_directory_path() / ("slf-test-dist-fit-" + std::to_string(pid) + ".ckpt");
    FitOptions o = small_fit(4);
    o.checkpoint = ckpt;
    std::vector<float> band;
    const FitResult sharded = fit_local_pca(p.sharded(o.shard_rows, band), o);
    dist::barrier();
    const FitResult resumed = fit_local_pca(p.full, o);  // finds the sharded fit's checkpoint: its identity
    EXPECT_GT(resumed.resumed_iterations, 0u);
    expect_same_fit(sharded, resumed, "resumed");
    dist::barrier();
    if (dist::world().is_root()) remove_fit_checkpoint(ckpt);
}

}  // namespace
}  // namespace slf

int main(int argc, char** argv) {
    slf::dist::Session session(&argc, &argv);
    ::testing::InitGoogleTest(&argc, argv);
    // Under mpirun only the root prints results (every rank still checks, and fails the job).
    if (!slf::dist::world().is_root()) {
        auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
        delete listeners.Release(listeners.default_result_printer());
    }
    const int status = RUN_ALL_TESTS();
    // Every rank's verdict: the job fails if any rank failed.
    const std::uint64_t failed = slf::dist::sum(status != 0 ? 1u : 0u);
    return failed ? 1 : 0;
}
