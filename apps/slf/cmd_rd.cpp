#include "command.h"

#include "slf/compress/rd_study.h"
#include "slf/core/atomic_file.h"
#include "slf/core/parallel.h"
#include "slf/slf/exr_io.h"

#include <filesystem>

namespace slf::app {

std::function<int()> setup_rd(CLI::App& sub) {
    struct Options {
        std::string input, output;
        RdOptions rd;
        int bits = 0, threads = 0;
    };
    auto o = std::make_shared<Options>();
    sub.add_option("INPUT", o->input, "Raw SLF (.exr)")->required();
    sub.add_option("-o,--output", o->output, "Folder for rd.md, rd.json and rd.png")->required();
    sub.add_option("--clusters", o->rd.local_pca_clusters, "Local PCA cluster counts")->delimiter(',');
    sub.add_option("--components", o->rd.local_pca_components, "Local PCA component counts")->delimiter(',');
    sub.add_option("--pca-components", o->rd.pca_components, "Global PCA component counts")->delimiter(',');
    sub.add_option("--vq-clusters", o->rd.vq_clusters, "VQ cluster counts")->delimiter(',');
    sub.add_option("--bits", o->bits, "Quantise weights to 16 or 8 bits (default: HALF)")->check(CLI::IsMember({16, 8}));
    sub.add_option("--seed", o->rd.seed, "Seed of the k-means++ seeding");
    sub.add_option("--iterations", o->rd.max_iterations, "Most iterations per run")->check(CLI::Range(1, 10000));
    sub.add_option("--threads", o->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
    return [o] {
        o->rd.encoding = o->bits == 16 ? WeightEncoding::Unorm16 : o->bits == 8 ? WeightEncoding::Unorm8 : WeightEncoding::Half;
        ThreadLimit limit(o->threads);
        SurfaceLightField slf = read_slf_exr(o->input);
        RdStudy study = run_rd_study(slf, o->rd);
        const std::filesystem::path dir(o->output);
        std::error_code ec;
        std::filesystem::create_directories(dir, ec);
        const std::string md = rd_markdown(study);
        write_file_atomic(dir / "rd.md", md);
        write_file_atomic(dir / "rd.json", rd_json(study).dump(2) + "\n");
        write_png(dir / "rd.png", rd_plot(study));
        print(md);
        print(
            fmt::format("\nrd: wrote {}, {} and {}\n", (dir / "rd.md").string(), (dir / "rd.json").string(), (dir / "rd.png").string()));
        return 0;
    };
}

}  // namespace slf::app
