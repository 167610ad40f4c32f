// The local PCA fit over the rows of every process (local_pca_distributed.h).
#include "local_pca_distributed.h"

#include "local_pca_kernels.h"
#include "local_pca_stats.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/dist/dist.h"

#include <algorithm>
#include <numeric>

namespace slf {

namespace local_pca {

FitData slice_rows(const FitData& d, RowRange r) {
    FitData out;
    out.data = d.data;
    out.stride = d.stride;
    out.base = d.base;
    out.columns = d.columns;
    out.rows.assign(d.rows.begin() + static_cast<std::ptrdiff_t>(r.begin), d.rows.begin() + static_cast<std::ptrdiff_t>(r.end));
    out.held_begin = std::clamp(d.held_begin, r.begin, r.end) - r.begin;
    out.held_end = std::clamp(d.held_end, r.begin, r.end) - r.begin;
    if (d.holds_all()) out.held_begin = 0, out.held_end = SIZE_MAX;
    return out;
}

std::vector<float> fetch_rows(const FitData& d, std::span<const std::uint32_t> idx, std::size_t shard_rows) {
    const std::size_t dims = d.dims();
    SLF_CHECK(std::is_sorted(idx.begin(), idx.end()), "fetch_rows: rows not ascending");
    SLF_CHECK(shard_rows > 0 || d.holds_all(), "fetch_rows: sharded data without its shards");
    std::span<const std::uint32_t> mine = idx;
    if (shard_rows > 0) {
        const RowRange own = local_rows_of_fit(d.rows.size(), shard_rows);
        SLF_CHECK(own.size() == 0 || (d.held_begin <= own.begin && own.end <= d.held_end), "rows {} to {} of the fit, {} to {} held",
                  own.begin, own.end, d.held_begin, d.held_end);
        const auto lo = std::lower_bound(idx.begin(), idx.end(), own.begin);
        const auto hi = std::lower_bound(lo, idx.end(), own.end);
        mine = idx.subspan(static_cast<std::size_t>(lo - idx.begin()), static_cast<std::size_t>(hi - lo));
    }
    std::vector<float> out(mine.size() * dims);
    parallel_for(mine.size(), kSeedBlockRows, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) gather_row(d, mine[i], nullptr, out.data() + i * dims);
    });
    if (shard_rows == 0) return out;
    out = dist::allgather<float>(out);
    SLF_CHECK(out.size() == idx.size() * dims, "fetch_rows: {} values for {} rows", out.size(), idx.size());
    return out;
}

void assign_local(const FitData& mine, const LocalPcaModel& model, Assignment& a, std::size_t candidates, std::uint32_t* find,
                  const std::uint32_t* among) {
    if (mine.rows.empty()) {
        a.cluster.clear(), a.weights.clear(), a.error.clear();
    } else if (among) {
        assign_rows_among(mine, model, candidates, among, a);
    } else {
        assign_rows_finding(mine, model, a, find ? candidates : 0, find);
    }
    if (!dist::world().distributed()) return;
    const std::size_t n = mine.rows.size();
    std::vector<double> block_error((n + kAssignBlockRows - 1) / kAssignBlockRows, 0.0);
    for (std::size_t b = 0; b < block_error.size(); ++b) {
        double sum = 0;
        for (std::size_t r = b * kAssignBlockRows; r < std::min(n, (b + 1) * kAssignBlockRows); ++r) sum += a.error[r];
        block_error[b] = sum;
    }
    a.total_error = ordered_total(block_error);
}

std::vector<std::uint64_t> rows_of_largest_error(const std::vector<double>& error, std::size_t first, std::size_t take) {
    auto before = [](double ea, std::uint64_t a, double eb, std::uint64_t b) { return ea != eb ? ea > eb : a < b; };
    std::vector<std::uint32_t> local(error.size());
    std::iota(local.begin(), local.end(), 0u);
    const std::size_t mine = std::min(take, local.size());
    std::partial_sort(local.begin(), local.begin() + static_cast<std::ptrdiff_t>(mine), local.end(),
                      [&](std::uint32_t a, std::uint32_t b) { return before(error[a], a, error[b], b); });
    std::vector<double> errors(mine);
    std::vector<std::uint64_t> rows(mine);
    for (std::size_t i = 0; i < mine; ++i) errors[i] = error[local[i]], rows[i] = first + local[i];
    if (!dist::world().distributed()) return rows;
    errors = dist::allgather<double>(errors);
    rows = dist::allgather<std::uint64_t>(rows);
    std::vector<std::size_t> at(rows.size());
    std::iota(at.begin(), at.end(), std::size_t(0));
    const std::size_t keep = std::min(take, at.size());
    std::partial_sort(at.begin(), at.begin() + static_cast<std::ptrdiff_t>(keep), at.end(),
                      [&](std::size_t a, std::size_t b) { return before(errors[a], rows[a], errors[b], rows[b]); });
    std::vector<std::uint64_t> out(keep);
    for (std::size_t i = 0; i < keep; ++i) out[i] = rows[at[i]];
    return out;
}

}  // namespace local_pca

RowRange fit_rows_of(std::size_t n, std::size_t shard_rows, int rank, int size) {
    SLF_CHECK(shard_rows > 0 && size > 0 && rank >= 0 && rank < size);
    const std::size_t shards = (n + shard_rows - 1) / shard_rows;
    // The shard boundary nearest to r n / size (r = size: the end), in integers.
    auto boundary = [&](int r) {
        if (r >= size) return shards;
        const std::uint64_t unit = static_cast<std::uint64_t>(size) * shard_rows;
        return std::min<std::size_t>(shards, static_cast<std::size_t>((static_cast<std::uint64_t>(r) * n + unit / 2) / unit));
    };
    return {std::min(n, boundary(rank) * shard_rows), std::min(n, boundary(rank + 1) * shard_rows)};
}

RowRange local_rows_of_fit(std::size_t n, std::size_t shard_rows) {
    return fit_rows_of(n, shard_rows, dist::world().rank, dist::world().size);
}

Assignment assign_rows_shared(const FitData& d, const LocalPcaModel& model) {
    SLF_CHECK(d.holds_all(), "assign_rows_shared: data holding every row");
    Assignment a;
    if (!dist::world().distributed()) {
        assign_rows(d, model, a);
        return a;
    }
    const std::size_t n = d.rows.size();
    const dist::Range blocks = dist::my_range((n + kAssignBlockRows - 1) / kAssignBlockRows);
    local_pca::assign_local(
        local_pca::slice_rows(d, {std::min(n, blocks.begin * kAssignBlockRows), std::min(n, blocks.end * kAssignBlockRows)}), model, a);
    a.cluster = dist::allgather<std::uint32_t>(a.cluster);
    a.weights = dist::allgather<float>(a.weights);
    a.error = dist::allgather<double>(a.error);
    SLF_CHECK(a.cluster.size() == n && a.error.size() == n);
    return a;
}

}  // namespace slf
