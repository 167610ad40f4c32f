// The checkpoint of the local PCA fit (fit_checkpoint.h).
#include "fit_checkpoint.h"

#include "local_pca_kernels.h"
#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/hash.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"
#include "slf/dist/dist.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>

namespace slf {

namespace local_pca {

namespace {

// Rows per block of the identity digest (fit_identity), digested in parallel and combined in
// block order.
constexpr std::size_t kFitChunkRows = 8192;

constexpr char kFitCheckpointMagic[8] = {'S', 'L', 'F', 'F', 'I', 'T', 'C', '1'};
constexpr std::size_t kMaxCheckpointReports = 1 << 20;

// Combines v into the digest h (hash_combine's step, then a multiply-xorshift finaliser).
std::uint64_t mix64(std::uint64_t h, std::uint64_t v) {
    h ^= v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    h ^= h >> 31;
    h *= 0xbf58476d1ce4e5b9ull;
    return h ^ (h >> 29);
}

// Combines the bits of v (at most 8 bytes) into h.
template <class T>
std::uint64_t mix_bits(std::uint64_t h, const T& v) {
    static_assert(sizeof(T) <= 8);
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof(T));
    return mix64(h, bits);
}

// Appends the bytes of v.
template <class T>
void put(std::string& out, const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

constexpr std::size_t kReportBytes = 4 + 4 + 8 + 8 + 8 + 8 + 8 + 8 + 8 + 8 + 1;
constexpr std::size_t kCheckpointHeaderBytes = 8 + 8 + 4 + 4 + 4 + 4 + 4 + 4;

}  // namespace

std::uint64_t fit_identity(const FitData& d, const FitOptions& o) {
    const std::size_t n = d.rows.size(), dims = d.dims();
    // The blocks' first rows, all processes' (the grid of kFitChunkRows and of shard_rows), and
    // this process's blocks [mine_begin, mine_end).
    std::vector<std::size_t> starts;
    for (std::size_t s0 = 0; s0 < n; s0 += o.shard_rows)
        for (std::size_t r = s0; r < std::min(n, s0 + o.shard_rows); r = (r / kFitChunkRows + 1) * kFitChunkRows) starts.push_back(r);
    const std::size_t blocks = starts.size();
    starts.push_back(n);
    const RowRange own = local_rows_of_fit(n, o.shard_rows);
    const std::size_t mine_begin = static_cast<std::size_t>(std::lower_bound(starts.begin(), starts.end() - 1, own.begin) -
                                                            starts.begin());
    const std::size_t mine_end = static_cast<std::size_t>(std::lower_bound(starts.begin(), starts.end() - 1, own.end) - starts.begin());
    std::vector<std::uint64_t> part(mine_end - mine_begin, 0);
    parallel_for(part.size(), 1, [&](std::size_t b0, std::size_t b1) {
        std::vector<float> row(dims);
        for (std::size_t b = mine_begin + b0; b < mine_begin + b1; ++b) {
            std::uint64_t h = 0x6a09e667f3bcc909ull ^ b;
            for (std::size_t r = starts[b]; r < std::min(n, starts[b + 1]); ++r) {
                gather_row(d, r, nullptr, row.data());
                std::uint64_t acc = d.rows[r];
                for (std::size_t j = 0; j + 1 < dims; j += 2) {
                    std::uint32_t a, c;
                    std::memcpy(&a, &row[j], 4);
                    std::memcpy(&c, &row[j + 1], 4);
                    acc = (acc ^ ((std::uint64_t(a) << 32) | c)) * 0x100000001b3ull + 0x9e3779b97f4a7c15ull;
                }
                if (dims % 2) acc = mix_bits(acc, row[dims - 1]);
                h = mix64(h, acc);
            }
            part[b - mine_begin] = h;
        }
    });
    if (dist::world().distributed()) part = dist::allgather<std::uint64_t>(part);
    SLF_CHECK(part.size() == blocks, "fit identity: {} of {} blocks", part.size(), blocks);
    std::uint64_t h = mix64(0x243f6a8885a308d3ull, n);
    for (auto p : part) h = mix64(h, p);
    for (auto c : d.columns) h = mix64(h, c);
    h = mix64(h, static_cast<std::uint64_t>(o.clusters));
    h = mix64(h, static_cast<std::uint64_t>(o.components));
    h = mix64(h, o.seed);
    h = mix64(h, static_cast<std::uint64_t>(o.max_iterations));
    h = mix_bits(h, o.tolerance);
    h = mix64(h, o.seed_rows);
    h = mix64(h, o.warm_start_rows);
    h = mix64(h, static_cast<std::uint64_t>(o.warm_start_max_iterations));
    h = mix64(h, static_cast<std::uint64_t>(o.warm_start_growth));
    h = mix64(h, static_cast<std::uint64_t>(o.final_max_iterations));
    h = mix64(h, static_cast<std::uint64_t>(o.reduced_max_iterations));
    h = mix64(h, static_cast<std::uint64_t>(o.candidates));
    h = mix_bits(h, o.stable_fraction);
    h = mix_bits(h, o.warm_start_residual);
    h = mix64(h, o.shard_rows);
    h = mix64(h, o.initial_assignment.size());
    for (auto c : o.initial_assignment) h = mix64(h, c);
    return h;
}

void write_fit_checkpoint(const std::filesystem::path& path, const FitCheckpoint& c) {
    std::string out;
    out.reserve(kCheckpointHeaderBytes + (c.model.mean.size() + c.model.basis.size()) * 4 + c.reports.size() * kReportBytes + 8);
    out.append(kFitCheckpointMagic, 8);
    put(out, c.identity);
    put(out, c.stage);
    put(out, c.iteration);
    put(out, static_cast<std::int32_t>(c.model.clusters));
    put(out, static_cast<std::int32_t>(c.model.components));
    put(out, static_cast<std::int32_t>(c.model.dims));
    put(out, static_cast<std::uint32_t>(c.reports.size()));
    out.append(reinterpret_cast<const char*>(c.model.mean.data()), c.model.mean.size() * 4);
    out.append(reinterpret_cast<const char*>(c.model.basis.data()), c.model.basis.size() * 4);
    if (c.stage_model) {
        out.append(reinterpret_cast<const char*>(c.stage_model->mean.data()), c.stage_model->mean.size() * 4);
        out.append(reinterpret_cast<const char*>(c.stage_model->basis.data()), c.stage_model->basis.size() * 4);
    }
    for (const auto& r : c.reports) {
        put(out, static_cast<std::int32_t>(r.iteration));
        put(out, static_cast<std::int32_t>(r.stage));
        put(out, r.error);
        put(out, r.relative_rms);
        put(out, static_cast<std::uint64_t>(r.moved));
        put(out, static_cast<std::uint64_t>(r.reseeded));
        put(out, r.seconds);
        put(out, r.seconds_fit);
        put(out, r.seconds_assign);
        put(out, static_cast<std::uint64_t>(r.rows));
        put(out, static_cast<std::uint8_t>(r.accepted ? 1 : 0));
    }
    put(out, fnv1a(kFnv1aOffset, out.data(), out.size()));
    ensure_parent_directory(path);
    write_file_atomic(path, out);
}

std::optional<FitCheckpoint> read_fit_checkpoint(const std::filesystem::path& path, std::uint64_t identity, int clusters, int components,
                                                 const std::vector<Stage>& stages, const std::vector<std::size_t>& stage_dims) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return std::nullopt;
    auto discard = [&](const char* why) -> std::optional<FitCheckpoint> {
        progress_message(fmt::format("{}: checkpoint {}; starting over", path.string(), why));
        return std::nullopt;
    };
    const std::size_t stage_count = stage_dims.size() - 1;
    auto model_bytes = [&](std::size_t dims) {
        return static_cast<std::size_t>(clusters) * dims * (1 + static_cast<std::size_t>(components)) * 4;
    };
    auto fixed_bytes = [&](std::size_t dims) { return kCheckpointHeaderBytes + model_bytes(dims) + 8; };
    const std::size_t smallest = fixed_bytes(*std::min_element(stage_dims.begin(), stage_dims.end()));
    const std::size_t largest = fixed_bytes(*std::max_element(stage_dims.begin(), stage_dims.end())) +
                                model_bytes(*std::max_element(stage_dims.begin(), stage_dims.end()));
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (ec || size < smallest || size > largest + kMaxCheckpointReports * kReportBytes) return discard("of another size");
    std::ifstream in(path, std::ios::binary);
    std::string bytes(static_cast<std::size_t>(size), '\0');
    if (!in.read(bytes.data(), static_cast<std::streamsize>(size))) return discard("unreadable");
    std::uint64_t sum = 0;
    std::memcpy(&sum, bytes.data() + size - 8, 8);
    if (std::memcmp(bytes.data(), kFitCheckpointMagic, 8) != 0 || sum != fnv1a(kFnv1aOffset, bytes.data(), bytes.size() - 8))
        return discard("damaged");
    std::size_t at = 8;
    auto get = [&](auto& v) {
        std::memcpy(&v, bytes.data() + at, sizeof v);
        at += sizeof v;
    };
    FitCheckpoint c;
    std::int32_t cl = 0, co = 0, di = 0;
    std::uint32_t count = 0;
    get(c.identity);
    get(c.stage);
    get(c.iteration);
    get(cl);
    get(co);
    get(di);
    get(count);
    if (c.identity != identity || cl != clusters || co != components) return discard("is for other data or settings");
    if (c.stage > stage_count) return discard("damaged");
    // Iterations done within the stage to continue: below its limit, none once the fit is finished
    // (a stage resumed at its limit would hand the next stage a model it never lifted: fuzz_fit_checkpoint).
    if (c.stage < stage_count ? c.iteration > 0 && static_cast<std::int64_t>(c.iteration) >= stages[c.stage].max_iterations
                              : c.iteration != 0)
        return discard("damaged");
    const std::size_t dims = stage_dims[c.stage];
    if (di != static_cast<std::int32_t>(dims)) return discard("is for other data or settings");
    const bool with_stage_model = c.stage < stage_count &&
                                  ((stages[c.stage].among && c.iteration > 0) || (stages[c.stage].among_carried && c.stage > 0));
    const std::size_t stage_model_dims = with_stage_model && stages[c.stage].among_carried ? stage_dims[c.stage - 1] : dims;
    if (size != fixed_bytes(dims) + (with_stage_model ? model_bytes(stage_model_dims) : 0) + std::uintmax_t(count) * kReportBytes)
        return discard("damaged");
    auto get_model = [&](LocalPcaModel& m, std::size_t model_dims) {
        m.clusters = clusters, m.components = components, m.dims = static_cast<int>(model_dims);
        m.mean.resize(static_cast<std::size_t>(clusters) * model_dims);
        m.basis.resize(static_cast<std::size_t>(clusters) * components * model_dims);
        std::memcpy(m.mean.data(), bytes.data() + at, m.mean.size() * 4);
        at += m.mean.size() * 4;
        std::memcpy(m.basis.data(), bytes.data() + at, m.basis.size() * 4);
        at += m.basis.size() * 4;
        for (float v : m.mean)
            if (!std::isfinite(v)) return false;
        for (float v : m.basis)
            if (!std::isfinite(v)) return false;
        return true;
    };
    if (!get_model(c.model, dims)) return discard("damaged");
    if (with_stage_model && !get_model(c.stage_model.emplace(), stage_model_dims)) return discard("damaged");
    c.reports.resize(count);
    for (auto& r : c.reports) {
        std::int32_t it = 0, st = 0;
        std::uint64_t moved = 0, reseeded = 0, rows = 0;
        std::uint8_t accepted = 0;
        get(it), get(st), get(r.error), get(r.relative_rms), get(moved), get(reseeded), get(r.seconds), get(r.seconds_fit),
            get(r.seconds_assign), get(rows), get(accepted);
        if (st < 0 || static_cast<std::size_t>(st) >= stage_count) return discard("damaged");
        r.iteration = it, r.stage = st, r.moved = moved, r.reseeded = reseeded, r.rows = rows, r.accepted = accepted != 0;
    }
    return c;
}

}  // namespace local_pca

void remove_fit_checkpoint(const std::filesystem::path& checkpoint) {
    if (checkpoint.empty()) return;
    std::error_code ec;
    std::filesystem::remove(checkpoint, ec);
}

}  // namespace slf
