// slf fidelity SCENE --btf M.btf.exr --camera NAME -o report/: the trust report -- how far the
// real-time image of the compressed SLF is from a converged path-traced picture of the same
// camera, and which stage of the pipeline the difference comes from (the fidelity module,
// slf/fidelity/report.h: the stages, the budget by successive substitution and the files).
// slf fidelity ROOM.slfscene --camera NAME -o report/: the whole frame of a scene package
// against the path tracer (slf/fidelity/frame_report.h).
#include "command.h"

#include "slf/core/error.h"
#include "slf/fidelity/frame_report.h"
#include "slf/fidelity/report.h"
#include "slf/package_format/manifest.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>

namespace slf::app {

std::function<int()> setup_fidelity(CLI::App& sub) {
    struct Options {
        FidelityOptions fidelity;
        int msaa = 4, supersample = 4;
        std::string reference_cache;
        bool json = false;
    };
    auto opt = std::make_shared<Options>();
    FidelityOptions& o = opt->fidelity;
    sub.add_option("SCENE", o.scene,
                   "A scene package (ROOM.slfscene: the whole frame of --camera), or with --btf a scene file (.json) or built-in: "
                   "cushion-box, sphere-box, ...")
        ->required();
    sub.add_option("--btf", o.btf, "One-object report: the object's material (.btf.exr); not with a scene package");
    sub.add_option("--uv-scale", o.uv_scale, "BTF tile repetitions across the atlas")
        ->check(CLI::Range(1e-3f, 1e4f))
        ->capture_default_str();
    sub.add_option("--camera", o.camera, "Scene camera (default: the first; a scene package: required)");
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
    sub.add_option("--msaa", opt->msaa, "Scene package: samples per pixel of the real-time frame (slf render's)")
        ->check(CLI::Range(1, 32))
        ->capture_default_str();
    sub.add_option("--supersample", opt->supersample,
                   "Scene package: the rendering stage's anti-aliasing figure draws the frame at K x the size and filters it down "
                   "(1: off; lowered to keep 4096 pixels a side)")
        ->check(CLI::Range(1, 16));
    sub.add_option("--reference-cache", opt->reference_cache,
                   "Scene package: a folder keeping the path-traced reference pictures, reused by later runs with the same source "
                   "scene, camera, size, samples and seed (comparisons of several packages)");
    sub.add_flag("--json", opt->json, "Print report.json to stdout");
    return [opt]() -> int {
#ifdef SLF_HAVE_RENDER
        const FidelityOptions& f = opt->fidelity;
        if (is_scene_package(f.scene) || f.btf.empty()) {
            // The whole frame of a package (a scene without --btf: run_frame_fidelity says a package is needed).
            if (!f.btf.empty()) throw Error("--btf", "no --btf with a scene package (its objects carry their materials)", f.btf);
            FrameFidelityOptions fo;
            fo.package = f.scene, fo.camera = f.camera, fo.output = f.output, fo.spp_image = f.spp_image;
            fo.width = f.width, fo.height = f.height, fo.msaa = opt->msaa, fo.supersample = opt->supersample, fo.threads = f.threads,
            fo.seed = f.seed;
            fo.reference_cache = opt->reference_cache;
            const nlohmann::json report = run_frame_fidelity(fo);
            if (opt->json) {
                print(report.dump(2) + "\n");
            } else if (!global_options().quiet) {
                const nlohmann::json& fr = report["frame"];
                print(fmt::format(
                    "{}: whole frame vs path tracer (noise removed): relative RMSE {:.2f} % (1x1) / {:.2f} % (5x5) / "
                    "{:.2f} % (15x15), mean ratio {:.3f}, {:.1f} % of pixels > 10 % off (5x5), firefly p99.9 {:.2f}\n",
                    (std::filesystem::path(f.output) / "report.md").string(), 100 * fr["relative_rmse"][0]["relative_rmse"].get<double>(),
                    100 * fr["relative_rmse"][1]["relative_rmse"].get<double>(),
                    100 * fr["relative_rmse"][2]["relative_rmse"].get<double>(), fr["mean_ratio"].get<double>(),
                    100 * fr["fraction_off_10pct_5x5"].get<double>(), fr["firefly_p999"].get<double>()));
            }
            return 0;
        }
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
