// slf generate Li.exr --btf M.btf.exr [--uv-scale S] [--basis naive|lights|sh:ORDER|wavelet:K]
//   [--view-directions parabolic:8] -o Lo.exr
#include "command.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/dist/dist.h"
#include "slf/generate/generator.h"
#include "slf/material/btf_io.h"
#include "slf/slf/exr_io.h"

#include <nlohmann/json.hpp>

#include <cstring>

namespace slf::app {

namespace {

// Every rank's shards of `lo` (kGenerateShardTexels texels each, dist::split over the ranks)
// into the root's `lo`: one message per shard, its index then its values.
void gather_shards(SurfaceLightField& lo, std::size_t shards) {
    const dist::Context& w = dist::world();
    if (!w.distributed()) return;
    const std::size_t n = lo.texel_count(), stride = lo.texel_stride();
    auto texels = [&](std::size_t s) {
        return std::pair{s * kGenerateShardTexels, std::min(n, (s + 1) * kGenerateShardTexels)};
    };
    if (!w.is_root()) {
        const dist::Range mine = dist::my_range(shards);
        for (std::size_t s = mine.begin; s < mine.end; ++s) {
            const auto [t0, t1] = texels(s);
            std::vector<std::uint8_t> bytes(8 + (t1 - t0) * stride * sizeof(float));
            const std::uint64_t index = s;
            std::memcpy(bytes.data(), &index, 8);
            std::memcpy(bytes.data() + 8, lo.texel(t0), (t1 - t0) * stride * sizeof(float));
            dist::send_to_root(std::move(bytes));
        }
        dist::complete_sends();
        return;
    }
    for (std::size_t left = shards - dist::my_range(shards).size(); left > 0; --left) {
        const dist::Message m = dist::receive_root();
        std::uint64_t index = 0;
        SLF_CHECK(m.bytes.size() >= 8, "shard message of {} bytes", m.bytes.size());
        std::memcpy(&index, m.bytes.data(), 8);
        SLF_CHECK(index < shards, "shard {} of {}", index, shards);
        const auto [t0, t1] = texels(index);
        SLF_CHECK(m.bytes.size() == 8 + (t1 - t0) * stride * sizeof(float), "shard {}: {} bytes", index, m.bytes.size());
        std::memcpy(lo.texel(t0), m.bytes.data() + 8, (t1 - t0) * stride * sizeof(float));
    }
}

}  // namespace

std::function<int()> setup_generate(CLI::App& sub) {
    struct Options {
        std::string input, btf, output, basis = "sh:6", views = "parabolic:8";
        float uv_scale = 1;
        int threads = 0;
        bool json = false, as_float = false;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("INCOMING", o->input, "Incoming SLF (Li.exr, local incident directions)")->required();
    sub.add_option("--btf", o->btf, "Material (.btf.exr)")->required();
    sub.add_option("-o,--output", o->output, "Outgoing SLF (.exr)")->required();
    sub.add_option("--basis", o->basis, "naive, lights (the BTF's own light directions: naive's result at L instead of D coefficients), sh:ORDER (1..20) or wavelet:K (K or all)");
    sub.add_option("--view-directions", o->views, "Output view directions (default parabolic:8, ready for slf compress)");
    sub.add_option("--uv-scale", o->uv_scale, "BTF tile repetitions across the atlas")->check(CLI::PositiveNumber);
    sub.add_option("--threads", o->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
    sub.add_flag("--float", o->as_float, "Write FLOAT instead of HALF");
    sub.add_flag("--json", o->json, "Per-stage timings on stdout");
    return [o] {
        ThreadLimit limit(o->threads);
        const BasisSpec basis = BasisSpec::parse(o->basis, "--basis");
        const DirectionSet views = DirectionSet::parse(o->views, "--view-directions");
        SurfaceLightField li = read_slf_exr(o->input);
        check_incoming_input(li.provenance(), o->input);  // not an outgoing or reference SLF
        Btf btf = read_btf_exr(o->btf);
        GenerateStats st;
        GenerateOptions go{o->uv_scale};
        // mpirun: the fixed texel shards split over the ranks, each sent to the root (which writes).
        const std::size_t shards = generate_shard_count(li.texel_count());
        const dist::Range mine = dist::my_range(shards);
        go.first_shard = mine.begin, go.last_shard = mine.end;
        SurfaceLightField lo = generate(li, btf, basis, views, go, &st, o->btf);
        gather_shards(lo, shards);
        st.texels = dist::sum(st.texels);
        if (!dist::world().is_root()) return 0;
        SlfWriteOptions wo;
        wo.pixel_type = o->as_float ? ExrPixelType::Float : ExrPixelType::Half;
        lo.set_provenance(outgoing_provenance(li.provenance(), li.directions().name(), o->btf, o->uv_scale, "slf generate"));
        write_slf_exr(o->output, lo, wo);
        if (o->json)
            print(nlohmann::json{{"basis", basis.name()},
                                 {"texels", st.texels},
                                 {"seconds_project_incoming", st.seconds_project_incoming},
                                 {"seconds_project_btf", st.seconds_project_btf},
                                 {"seconds_convolve", st.seconds_convolve}}
                      .dump(2) +
                  "\n");
        return 0;
    };
}

}  // namespace slf::app
