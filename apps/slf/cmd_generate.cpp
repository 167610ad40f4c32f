// slf generate Li.exr --btf M.btf.exr [--uv-scale S] [--basis naive|lights|sh:ORDER|wavelet:K]
//   [--view-directions parabolic:8] -o Lo.exr
#include "command.h"

#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/dist/dist.h"
#include "slf/dist/shared_read.h"
#include "slf/generate/generate_distributed.h"
#include "slf/material/btf_io.h"
#include "slf/slf/exr_io.h"

#include <nlohmann/json.hpp>

namespace slf::app {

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
    sub.add_option("--basis", o->basis,
                   "naive, lights (the BTF's own light directions: naive's result at L instead of D coefficients), sh:ORDER (1..20) or "
                   "wavelet:K (K or all)");
    sub.add_option("--view-directions", o->views, "Output view directions (default parabolic:8, ready for slf compress)");
    sub.add_option("--uv-scale", o->uv_scale, "BTF tile repetitions across the atlas")->check(CLI::PositiveNumber);
    sub.add_option("--threads", o->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
    sub.add_flag("--float", o->as_float, "Write FLOAT instead of HALF");
    sub.add_flag("--json", o->json, "Per-stage timings on stdout");
    return [o] {
        ThreadLimit limit(o->threads);
        const BasisSpec basis = BasisSpec::parse(o->basis, "--basis");
        const DirectionSet views = DirectionSet::parse(o->views, "--view-directions");
        // mpirun: each rank decodes a share of the rows, and the shares are exchanged.
        SurfaceLightField li = read_slf_exr_shared(o->input);
        check_incoming_input(li.provenance(), o->input);  // not an outgoing or reference SLF
        Btf btf = read_btf_exr(o->btf);
        GenerateStats st;
        // mpirun: the fixed texel shards split over the ranks, each sent to the root (which writes).
        SurfaceLightField lo = generate_distributed(li, btf, basis, views, {o->uv_scale}, &st, o->btf);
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
