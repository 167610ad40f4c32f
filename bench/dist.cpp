// MPI benchmark, written to BUILD/bench/dist.json by `make bench`:
//   * strong scaling on this machine's 2 cores: `mpirun -np 2 slf ... --threads 1` against
//     `slf ... --threads 2` (one process), on the same incoming bake and on the paper-scale
//     compression (the 1024^2 synthetic SLF of bench_compress: `slf synth --size 1024
//     --directions parabolic:8`, 128 clusters x 4 components); target: ratio >= 0.9;
//   * weak scaling of the bake to 3 ranks (one thread each; atlas grown with the rank count so
//     that the tiles per rank stay about constant);
//   * bytes exchanged per compression iteration, counted by the dist layer (dist::traffic(),
//     SLF_DIST_TRAFFIC), as the difference of two runs with 2 and 4 iterations at two sizes;
//   * the model of dist_model.h: time per iteration and speed-up at 8, 64 and 512 ranks for a
//     4096^2 x 64-direction SLF on 10 GbE and 100 Gb InfiniBand.
// Every run is a child process (std::system); times include mpirun's start-up. The machine is
// shared: the JSON records the load average; times are "under load".
// Options: --size N (paper-scale atlas side, default 1024; SLF_BENCH_SIZE too), --repeats N
// (strong-scaling bake repeats, default 3; weak scaling uses max(1, N - 2)), --compress-repeats N
// (default 1: a paper-scale compression is about a minute here), --quick (side 384, 1 repeat).
#include "bench_util.h"
#include "dist_model.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kSlf = SLF_BENCH_SLF;
const std::string kMpirun = SLF_BENCH_MPIEXEC;

std::string load_average() {
    std::ifstream in("/proc/loadavg");
    std::string line;
    std::getline(in, line);
    return line;
}

struct Run {
    double seconds = 0;
    json out;      // the command's --json (or null)
    json traffic;  // the root's dist::traffic() (mpirun only)
};

// `slf --quiet ARGS` as one process (np 0) or under `mpirun -np NP`.
Run run(const fs::path& work, int np, const std::string& args, bool parse_json) {
    const fs::path out = work / "stdout.json", traffic = work / "traffic.json";
    fs::remove(out), fs::remove(traffic);
    std::string cmd;
    if (np > 0)
        cmd = "SLF_DIST_TRAFFIC='" + traffic.string() + "' '" + kMpirun + "' --oversubscribe --allow-run-as-root -np " +
              std::to_string(np) + " ";
    cmd += "'" + kSlf + "' --quiet " + args + " > '" + out.string() + "'";
    Run r;
    int status = 0;
    r.seconds = slf::bench::time_seconds([&] { status = std::system(cmd.c_str()); });
    if (status != 0) throw std::runtime_error("failed (" + std::to_string(status) + "): " + cmd);
    if (parse_json) {
        std::ifstream in(out);
        r.out = json::parse(in);
    }
    if (np > 0 && fs::exists(traffic)) {
        std::ifstream in(traffic);
        r.traffic = json::parse(in);
    }
    return r;
}

double exchanged(const json& t) {
    return t.value("broadcast_bytes", 0.0) + t.value("allgather_bytes", 0.0) + t.value("sum_bytes", 0.0) + t.value("exchange_bytes", 0.0);
}

// Median seconds of `repeats` runs of one-process-two-threads and two-ranks-one-thread.
json strong(const fs::path& work, const std::string& args, int repeats, Run* one_last, Run* many_last) {
    std::vector<double> one, many;
    for (int i = 0; i < repeats; ++i) {
        *one_last = run(work, 0, args + " --threads 2", args.find("--json") != std::string::npos);
        one.push_back(one_last->seconds);
        *many_last = run(work, 2, args + " --threads 1", args.find("--json") != std::string::npos);
        many.push_back(many_last->seconds);
    }
    const double a = slf::bench::median(one), b = slf::bench::median(many);
    return {{"command", "slf " + args},
            {"repeats", repeats},
            {"one_process_2_threads_seconds", one},
            {"two_ranks_1_thread_seconds", many},
            {"median_one_process_2_threads", a},
            {"median_two_ranks_1_thread", b},
            {"ratio_of_threaded_speed", a / b},
            {"target_ratio", 0.9},
            {"meets_target", a / b >= 0.9}};
}

// Fit iterations on all rows (after the subsample stage when there is one): their median seconds.
double full_iteration_seconds(const json& c) {
    const auto& its = c.at("iterations");
    const std::size_t warm = c.value("warm_start_iterations", std::size_t(0));
    std::vector<double> s;
    for (std::size_t i = warm; i < its.size(); ++i) s.push_back(its[i].at("seconds").get<double>());
    if (s.empty())
        for (const auto& it : its) s.push_back(it.at("seconds").get<double>());
    return slf::bench::median(s);
}

}  // namespace

int main(int argc, char** argv) {
    slf::bench::Args args = slf::bench::parse_args(argc, argv);
    int side = std::getenv("SLF_BENCH_SIZE") ? std::atoi(std::getenv("SLF_BENCH_SIZE")) : 1024;
    int repeats = 3, compress_repeats = 1;
    for (int i = 1; i < argc; ++i) {
        const std::string k = argv[i];
        if (k == "--quick") side = 384, repeats = 1;
        else if (i + 1 < argc && k == "--size") side = std::atoi(argv[++i]);
        else if (i + 1 < argc && k == "--repeats") repeats = std::atoi(argv[++i]);
        else if (i + 1 < argc && k == "--compress-repeats") compress_repeats = std::atoi(argv[++i]);
    }
    const fs::path work = args.work / "dist";
    fs::create_directories(work);
    json out = {{"machine", slf::bench::machine_json()},
                {"bench", "dist"},
                {"load_average_start", load_average()},
                {"note", "times under load: a shared 2-core machine; each time includes mpirun's start-up"}};
    if (kMpirun.empty()) {
        out["skipped"] = "built without MPI (SLF_MPI off or no mpirun found)";
        slf::bench::write_json(args, out);
        return 0;
    }
    const double t_start = slf::bench::now_seconds();
    try {
        const std::string w = "'" + work.string() + "/";
        // --- bake: strong scaling --------------------------------------------------------------
        const std::string bake = "bake incoming cushion-box --size 48 --directions hemicube:8 --spp 8 --tile 8 --no-checkpoint -o " + w +
                                 "li.exr'";
        Run a, b;
        out["bake_strong"] = strong(work, bake, repeats, &a, &b);
        out["bake_strong"]["tiles"] = 36;
        // The same bake at 4 x the texels (144 tiles, about 7 s): mpirun's start-up (below), a
        // fixed cost, weighs a quarter as much.
        const std::string bake_longer =
            "bake incoming cushion-box --size 96 --directions hemicube:8 --spp 8 --tile 8 --no-checkpoint -o " + w + "li96.exr'";
        out["bake_strong_longer"] = strong(work, bake_longer, repeats, &a, &b);
        out["bake_strong_longer"]["tiles"] = 144;
        // mpirun's start-up and shut-down: `mpirun -np 2 slf --version`, median of 5.
        {
            std::vector<double> t;
            for (int i = 0; i < 5; ++i) t.push_back(run(work, 2, "--version", false).seconds);
            out["mpirun_np2_version_seconds"] = slf::bench::median(t);
        }

        // --- bake: weak scaling, one thread per rank, tiles per rank about constant -------------
        const int weak_repeats = std::max(1, repeats - 2);
        json weak = json::array();
        double t1 = 0;
        for (int np : {1, 2, 3}) {
            const int tiles_side = np == 1 ? 5 : np == 2 ? 7 : 9;  // 25, 49 (24.5 per rank), 81 (27 per rank) tiles
            const int size = 8 * tiles_side;
            const std::string cmd = "bake incoming cushion-box --size " + std::to_string(size) +
                                    " --directions hemicube:8 --spp 8 --tile 8 --no-checkpoint --threads 1 -o " + w + "weak.exr'";
            std::vector<double> s;
            for (int i = 0; i < weak_repeats; ++i) s.push_back(run(work, np == 1 ? 0 : np, cmd, false).seconds);
            const double m = slf::bench::median(s);
            const double tiles_per_rank = double(tiles_side * tiles_side) / np;
            if (np == 1) t1 = m / tiles_per_rank;
            weak.push_back({{"ranks", np},
                            {"atlas_side", size},
                            {"tiles", tiles_side * tiles_side},
                            {"tiles_per_rank", tiles_per_rank},
                            {"seconds", s},
                            {"median_seconds", m},
                            {"efficiency_per_tile", t1 / (m / tiles_per_rank)}});
        }
        out["bake_weak"] = {{"runs", weak},
                            {"repeats", weak_repeats},
                            {"note",
                             "one thread per rank on 2 shared cores: 3 ranks oversubscribe the machine, so "
                             "efficiency at 3 ranks is at most 2/3 here, and any other load lowers it further"}};

        // --- compression: bytes per iteration, by difference ------------------------------------
        json traffic = json::array();
        std::vector<double> rows_at, bytes_at;
        for (int s : {192, 256}) {
            run(work, 0, "synth --size " + std::to_string(s) + " --directions parabolic:8 -o " + w + "small.exr'", false);
            double bytes[2] = {0, 0};
            std::size_t valid = 0;
            for (int k = 0; k < 2; ++k) {
                const int its = k == 0 ? 2 : 4;
                const Run r = run(work, 2,
                                  "compress " + w + "small.exr' --clusters 128 --components 4 --tolerance 0 --iterations " +
                                      std::to_string(its) + " --no-checkpoint --threads 1 --json -o " + w + "small.slfc'",
                                  true);
                bytes[k] = exchanged(r.traffic);
                valid = r.out.at("valid_texels").get<std::size_t>();
                if (r.out.at("iterations").size() != std::size_t(its)) throw std::runtime_error("iterations stopped early");
            }
            const double per_iteration = (bytes[1] - bytes[0]) / 2;
            rows_at.push_back(double(valid));
            bytes_at.push_back(per_iteration);
            traffic.push_back({{"atlas_side", s},
                               {"valid_rows", valid},
                               {"bytes_2_iterations", bytes[0]},
                               {"bytes_4_iterations", bytes[1]},
                               {"bytes_per_iteration", per_iteration}});
        }
        const double per_row = (bytes_at[1] - bytes_at[0]) / (rows_at[1] - rows_at[0]);
        const double per_job = bytes_at[0] - per_row * rows_at[0];
        out["compress_traffic"] = {{"runs", traffic},
                                   {"what",
                                    "dist layer payload (broadcast + allgather + sums and maxima), 2 ranks, "
                                    "difference of 4 and 2 iterations / 2"},
                                   {"bytes_per_row_per_iteration", per_row},
                                   {"bytes_per_iteration_fixed", per_job},
                                   {"expected_per_row", "8 / 256 = 0.03125 (one double per 256-row block: its error)"},
                                   {"expected_fixed",
                                    "C (2 + D + D (D + 1) / 2) x 8 statistics + C K D x 4 bases + 8 "
                                    "(moved rows): 13.02 MB at C = 128, K = 4 and the D = 156 fitted "
                                    "values of parabolic:8 (52 in-disk directions) measured here; 19.56 MB "
                                    "at D = 192 (64 directions, the model's target)"}};

        // --- compression: strong scaling at paper scale ------------------------------------------
        run(work, 0, "synth --size " + std::to_string(side) + " --directions parabolic:8 -o " + w + "paper.exr'", false);
        const std::string cmp = "compress " + w + "paper.exr' --clusters 128 --components 4 --no-checkpoint --json -o " + w +
                                "paper.slfc'";
        Run c1, c2;
        out["compress_strong"] = strong(work, cmp, compress_repeats, &c1, &c2);
        out["compress_strong"]["atlas_side"] = side;
        const double valid = c1.out.at("valid_texels").get<double>();
        const double t_iter = full_iteration_seconds(c1.out);
        out["compress_strong"]["valid_rows"] = valid;
        out["compress_strong"]["iterations"] = c1.out.at("iterations").size();
        out["compress_strong"]["full_iteration_seconds_one_process"] = t_iter;
        out["compress_strong"]["full_iteration_seconds_two_ranks"] = full_iteration_seconds(c2.out);
        // Where the time goes: the whole run (its read of the EXR included) against the fit and
        // the levels, and what is left (reading, resampling, seeding, writing: replicated on every
        // rank under mpirun, at one thread per rank).
        for (const auto& [name, r] : {std::pair<const char*, const Run*>{"one_process", &c1}, {"two_ranks", &c2}}) {
            const double fit = r->out.value("seconds_fit", 0.0), levels = r->out.value("seconds_levels", 0.0);
            out["compress_strong"]["stages_" + std::string(name)] = {
                {"seconds_process", r->seconds},
                {"seconds_compress", r->out.value("seconds", 0.0)},
                {"seconds_fit", fit},
                {"seconds_levels", levels},
                {"seconds_outside_fit_and_levels", r->seconds - fit - levels},
                {"subsample_iterations", r->out.value("warm_start_iterations", 0)},
                {"peak_rss_bytes_root", r->out.value("peak_rss_bytes", 0.0)},
                {"peak_rss_bytes_largest_rank", r->out.value("peak_rss_bytes_largest_rank", 0.0)},
                {"final_iterations", r->out.at("iterations").size()}};
        }
        out["compress_strong"]["exchanged_bytes_two_ranks"] = exchanged(c2.traffic);
        out["compress_strong"]["traffic_two_ranks"] = c2.traffic;

        // --- model -------------------------------------------------------------------------------
        slf::bench::IterationModel m;
        const double target_texels = 4096.0 * 4096.0, valid_fraction = valid / (double(side) * side);
        const double d = 64 * 3, clusters = 128, k = 4;
        m.rows = target_texels * valid_fraction;
        m.core_seconds_per_row = t_iter * 2 / valid;
        m.statistics_bytes = clusters * (2 + d + d * (d + 1) / 2) * 8;
        m.bases_bytes = clusters * d * k * 4;
        m.error_bytes = per_row * m.rows;
        m.before_bytes = (4 + 4 * k + 8) * m.rows + clusters * d * (1 + k) * 4;
        json pred = json::array();
        for (const auto& n : slf::bench::cluster_networks())
            for (double p : {8.0, 64.0, 512.0}) pred.push_back(m.predict(p, n));
        out["model"] = {{"target", "4096^2 texels x 64 directions (parabolic 8x8), RGB, 128 clusters x 4 components"},
                        {"rows", m.rows},
                        {"core_seconds_per_row_per_iteration", m.core_seconds_per_row},
                        {"seconds_per_iteration_one_core", m.compute(1)},
                        {"statistics_bytes_per_iteration", m.statistics_bytes},
                        {"bases_bytes_per_iteration", m.bases_bytes},
                        {"error_bytes_per_iteration", m.error_bytes},
                        {"before_allgather_bytes_per_iteration", m.before_bytes},
                        {"measured_fixed_bytes_per_iteration", per_job},
                        {"assumptions", slf::bench::assumptions_json()},
                        {"predictions", pred}};
    } catch (const std::exception& e) {
        out["error"] = e.what();
        slf::bench::write_json(args, out);
        return 1;
    }
    out["load_average_end"] = load_average();
    out["total_seconds"] = slf::bench::now_seconds() - t_start;
    slf::bench::write_json(args, out);
    return 0;
}
