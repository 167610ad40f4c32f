// Foundation benchmark: an SLF of 1024 x 1024 texels x 64 directions (parabolic 8 x 8) round
// trips through OpenEXR in HALF and FLOAT; time, file size and peak memory of each step.
// Peak memory of reading and of synthesising + writing is measured in child `slf` processes,
// so that each figure is that of one operation alone.
#include "bench_util.h"
#include "slf/core/error.h"
#include "slf/slf/exr_io.h"
#include "slf/slf/synth.h"

#include <Imath/half.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

using namespace slf;

namespace {

// Runs a command under /usr/bin/time; returns (seconds, peak RSS bytes of the command). A
// forked child's own rusage would count the pages it shares with this (large) process.
std::pair<double, double> run_child(const std::string& cmd, const std::filesystem::path& work) {
    const auto report = work / "time.txt";
    double t0 = bench::now_seconds();
    std::string full = "/usr/bin/time -f %M -o '" + report.string() + "' " + cmd;
    if (std::system(full.c_str()) != 0) throw std::runtime_error("command failed: " + cmd);
    double t = bench::now_seconds() - t0;
    std::ifstream in(report);
    double kib = 0;
    in >> kib;
    return {t, kib * 1024.0};
}

}  // namespace

int main(int argc, char** argv) {
    auto args = bench::parse_args(argc, argv);
    constexpr int kSize = 1024;
    nlohmann::json j;
    j["machine"] = bench::machine_json();
    j["texels"] = kSize * kSize;
    j["directions"] = "parabolic:8";

    SynthObject object;
    SurfaceLightField slf;
    double t_synth = bench::time_seconds([&] { slf = object.make_slf(kSize, kSize, DirectionSet::parabolic(8)); });
    const double raw = static_cast<double>(slf.raw_float_bytes());
    j["raw_float_bytes"] = raw;
    j["synth_seconds"] = t_synth;
    j["rss_after_allocation_bytes"] = bench::current_rss_bytes();

    for (auto type : {ExrPixelType::Half, ExrPixelType::Float}) {
        const std::string name = to_string(type);
        const auto path = args.work / ("io_" + name + ".exr");
        SlfWriteOptions o;
        o.pixel_type = type;
        double tw = bench::time_seconds([&] { write_slf_exr(path, slf, o); });
        SurfaceLightField back;
        double tr = bench::time_seconds([&] { back = read_slf_exr(path); });
        double max_rel = 0;
        bool exact = true;
        for (size_t i = 0; i < slf.value_count(); ++i) {
            float a = slf.data()[i], b = back.data()[i];
            float expected = type == ExrPixelType::Half ? float(Imath::half(a)) : a;
            exact &= (b == expected);
            if (a != 0) max_rel = std::max(max_rel, double(std::abs(a - b) / std::abs(a)));
        }
        auto [t_child, rss_child] = run_child(std::string(SLF_BINARY) + " --quiet info '" + path.string() + "' >/dev/null", args.work);
        j[name] = {{"write_seconds", tw},
                   {"read_seconds", tr},
                   {"file_bytes", std::filesystem::file_size(path)},
                   {"round_trip_exact", exact},  // FLOAT: bit-exact; HALF: equal to HALF rounding
                   {"max_relative_error", max_rel},
                   {"info_process_seconds", t_child},
                   {"read_peak_rss_bytes", rss_child},
                   {"read_peak_rss_over_raw_float", rss_child / raw}};
        std::filesystem::remove(path);
    }
    auto [t_sw, rss_sw] = run_child(
        std::string(SLF_BINARY) + " --quiet synth --size 1024 -o '" + (args.work / "synth.exr").string() + "'", args.work);
    j["synth_write_half_process"] = {{"seconds", t_sw}, {"peak_rss_bytes", rss_sw}, {"peak_rss_over_raw_float", rss_sw / raw}};
    std::filesystem::remove(args.work / "synth.exr");
    j["bench_process_peak_rss_bytes"] = bench::peak_rss_bytes();  // holds the original and a copy
    bench::write_json(args, j);
    return 0;
}
