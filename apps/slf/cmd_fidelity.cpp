// slf fidelity SCENE --btf M.btf.exr --camera NAME -o report/: the trust report -- how far the
// real-time image of the compressed SLF is from a converged path-traced picture of the same
// camera, and which stage of the pipeline the difference comes from (the fidelity module,
// slf/fidelity/report.h: the stages, the budget by successive substitution and the files).
#include "command.h"

#include "slf/core/error.h"
#include "slf/fidelity/report.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>

namespace slf::app {

std::function<int()> setup_fidelity(CLI::App& sub) {
    struct Options {
        FidelityOptions fidelity;
        bool json = false;
    };
    auto opt = std::make_shared<Options>();
    FidelityOptions& o = opt->fidelity;
    sub.add_option("SCENE", o.scene, "Scene file (.json) or built-in: cushion-box, sphere-box, ...")->required();
    sub.add_option("--btf", o.btf, "The object's material (.btf.exr)")->required();
    sub.add_option("--uv-scale", o.uv_scale, "BTF tile repetitions across the atlas")
        ->check(CLI::Range(1e-3f, 1e4f))
        ->capture_default_str();
    sub.add_option("--camera", o.camera, "Scene camera (default: the first)");
    sub.add_option("--object", o.object, "Whole scenes: the object (default: the first)");
    sub.add_option("-o,--output", o.output, "Report folder (report.md, report.json, images)")->required();
    sub.add_option("--atlas", o.atlas, "Atlas side of the SLFs in texels")->check(CLI::Range(8, 2048))->capture_default_str();
    sub.add_option("--spp-image", o.spp_image, "Samples per pixel of the path-traced reference picture")
        ->check(CLI::Range(1, 1 << 20))
        ->capture_default_str();
    sub.add_option("--spp", o.spp_bake, "Samples per texel and direction of the SLF bakes")
        ->check(CLI::Range(1, 1 << 20))
        ->capture_default_str();
    sub.add_option("--incoming-directions", o.incoming, "Direction set of the incoming SLF")->capture_default_str();
    sub.add_option("--basis", o.basis, "Generation basis of the real-time SLF (sh:N, wavelet:K, naive)")->capture_default_str();
    sub.add_option("--clusters", o.clusters, "Local PCA clusters of the real-time .slfc")
        ->check(CLI::Range(1, 1 << 16))
        ->capture_default_str();
    sub.add_option("--components", o.components, "Local PCA components")->check(CLI::Range(0, 16))->capture_default_str();
    sub.add_option("--width", o.width, "Image width (default: the camera's)")->check(CLI::Range(8, 16384));
    sub.add_option("--height", o.height, "Image height (default: the camera's)")->check(CLI::Range(8, 16384));
    sub.add_option("--seed", o.seed, "Random seed (the noise estimate uses seed + 1)");
    sub.add_option("--threads", o.threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 4096));
    sub.add_flag("--json", opt->json, "Print report.json to stdout");
    return [opt]() -> int {
#ifdef SLF_HAVE_RENDER
        const nlohmann::json report = run_fidelity(opt->fidelity);
        if (opt->json) {
            print(report.dump(2) + "\n");
        } else if (!global_options().quiet) {
            const nlohmann::json& final_m = report["realtime_vs_reference"];
            print(
                fmt::format("{}: real-time vs reference relative RMSE {:.2f} % (noise removed; {:.2f} % against the noisy "
                            "reference) over {} pixels\n",
                            (std::filesystem::path(opt->fidelity.output) / "report.md").string(),
                            100 * final_m["relative_rmse_noise_removed"].get<double>(), 100 * final_m["relative_rmse"].get<double>(),
                            final_m["pixels"].get<std::size_t>()));
        }
        return 0;
#else
        throw Error("slf fidelity", "a build with the render module", "none");
#endif
    };
}

}  // namespace slf::app
