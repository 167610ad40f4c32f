// Shared by the benchmark executables: argument parsing (--out FILE --work DIR), timing, peak
// memory and JSON output.
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <sys/resource.h>
#include <sys/utsname.h>

namespace slf::bench {

struct Args {
    std::filesystem::path out = "bench.json";
    std::filesystem::path work = "bench-work";
};

inline Args parse_args(int argc, char** argv) {
    Args a;
    for (int i = 1; i + 1 < argc; i += 2) {
        std::string k = argv[i];
        if (k == "--out") a.out = argv[i + 1];
        else if (k == "--work") a.work = argv[i + 1];
    }
    std::filesystem::create_directories(a.work);
    if (a.out.has_parent_path()) std::filesystem::create_directories(a.out.parent_path());
    return a;
}

inline double now_seconds() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// The median of repeated timings (the mean of the middle two for an even count; 0 when empty).
inline double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

template <class F>
double time_seconds(F&& f) {
    double t0 = now_seconds();
    f();
    return now_seconds() - t0;
}

// Peak resident set size of this process so far, in bytes.
inline double peak_rss_bytes() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_maxrss) * 1024.0;
}

// Current resident set size in bytes (from /proc/self/statm).
inline double current_rss_bytes() {
    std::ifstream in("/proc/self/statm");
    long pages = 0, resident = 0;
    in >> pages >> resident;
    return static_cast<double>(resident) * 4096.0;
}

inline nlohmann::json machine_json() {
    utsname u{};
    uname(&u);
    std::string cpu;
    std::ifstream in("/proc/cpuinfo");
    for (std::string line; std::getline(in, line);)
        if (line.rfind("model name", 0) == 0) {
            cpu = line.substr(line.find(':') + 2);
            break;
        }
    return {{"cpu", cpu}, {"threads", std::thread::hardware_concurrency()}, {"kernel", u.release}};
}

inline void write_json(const Args& a, const nlohmann::json& j) {
    std::ofstream out(a.out);
    out << j.dump(2) << "\n";
    std::printf("%s\n", j.dump(2).c_str());
}

}  // namespace slf::bench
