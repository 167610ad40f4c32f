// generate() over the processes of dist::world() (generate_distributed.h).
#include "slf/generate/generate_distributed.h"

#include "slf/core/error.h"
#include "slf/dist/dist.h"

#include <algorithm>
#include <cstring>
#include <utility>

namespace slf {

namespace {

// The job's progress: every rank runs a stage's rounds together; the counts are summed (the
// root reports them: its sink is the only one).
class JobProgress final : public GenerateProgressRelay {
public:
    std::size_t rounds(std::size_t my_shards) override { return static_cast<std::size_t>(dist::max(static_cast<double>(my_shards))); }
    std::uint64_t job_total(std::uint64_t mine) override { return dist::sum(mine); }
    std::uint64_t job_done(std::uint64_t mine) override { return dist::sum(mine); }
};

}  // namespace

SurfaceLightField generate_distributed(const SurfaceLightField& li, const Btf& btf, const BasisSpec& basis, const DirectionSet& views,
                                       const GenerateOptions& options, GenerateStats* stats, const std::string& where) {
    const dist::Context& w = dist::world();
    if (!w.distributed()) return generate(li, btf, basis, views, options, stats, where);
    const std::size_t n = li.texel_count(), shards = generate_shard_count(n);
    const dist::Range mine = dist::my_range(shards);
    GenerateOptions go = options;
    go.first_shard = mine.begin, go.last_shard = mine.end;
    JobProgress progress;
    go.relay = &progress;
    SurfaceLightField lo = generate(li, btf, basis, views, go, stats, where);
    const std::size_t stride = lo.texel_stride();
    auto texels = [&](std::size_t s) { return std::pair{s * kGenerateShardTexels, std::min(n, (s + 1) * kGenerateShardTexels)}; };
    if (!w.is_root()) {
        for (std::size_t s = mine.begin; s < mine.end; ++s) {
            const auto [t0, t1] = texels(s);
            std::vector<std::uint8_t> bytes(8 + (t1 - t0) * stride * sizeof(float));
            const std::uint64_t index = s;
            std::memcpy(bytes.data(), &index, 8);
            std::memcpy(bytes.data() + 8, lo.texel(t0), (t1 - t0) * stride * sizeof(float));
            dist::send_to_root(std::move(bytes));
        }
        dist::complete_sends();
        return lo;
    }
    for (std::size_t left = shards - mine.size(); left > 0; --left) {
        const dist::Message m = dist::receive_root();
        std::uint64_t index = 0;
        SLF_CHECK(m.bytes.size() >= 8, "shard message of {} bytes", m.bytes.size());
        std::memcpy(&index, m.bytes.data(), 8);
        SLF_CHECK(index < shards, "shard {} of {}", index, shards);
        const auto [t0, t1] = texels(index);
        SLF_CHECK(m.bytes.size() == 8 + (t1 - t0) * stride * sizeof(float), "shard {}: {} bytes", index, m.bytes.size());
        std::memcpy(lo.texel(t0), m.bytes.data() + 8, (t1 - t0) * stride * sizeof(float));
    }
    return lo;
}

}  // namespace slf
