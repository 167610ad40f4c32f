// A small model of distributed compression: time per fit iteration and speed-up at P
// ranks from the measured compute per row and the measured bytes exchanged per iteration
// (bench/dist.cpp fills it in; the assumptions are written into dist.json by assumptions_json).
//
//   T_compute(P) = rows x core_seconds_per_row / P      (one core per rank; perfect balance)
//   built: an allreduce of S bytes of fixed-point cluster statistics (Rabenseifner's
//   reduce-scatter + allgather), the allgathers (MPI_Allgatherv) of the bases (M bytes) and of the
//   per-block errors (E bytes):
//     T_comm(P)  = 2 S (P - 1) / P / B + (M + E) (P - 1) / P / B + (3 + 2) log2(P) alpha
//   before (the replaced scheme, modelled for comparison): an allgather of every row's assignment
//   (A bytes) as P broadcasts:
//     T_comm(P)  = 2 A (P - 1) / P / B + P log2(P) alpha
//   speed-up(P) = T_compute(1) / (T_compute(P) + T_comm(P))  (no overlap of compute and messages)
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace slf::bench {

struct Network {
    std::string name;
    double bytes_per_second;  // sustained point-to-point bandwidth
    double latency_seconds;   // per message (alpha)
};

inline std::vector<Network> cluster_networks() {
    // 10 GbE: 1.25 GB/s line rate, ~1.1 GB/s sustained with TCP, ~50 us MPI latency.
    // 100 Gb/s InfiniBand (EDR): 12.5 GB/s line rate, ~11 GB/s sustained, ~2 us latency.
    return {{"10GbE", 1.1e9, 50e-6}, {"InfiniBand-100Gb", 11e9, 2e-6}};
}

struct IterationModel {
    double rows = 0;                  // valid texels
    double core_seconds_per_row = 0;  // one fit iteration, per row, one core
    double statistics_bytes = 0;      // S: allreduced per iteration (built)
    double bases_bytes = 0;           // M: bases allgathered per iteration (built)
    double error_bytes = 0;           // E: per-block errors allgathered per iteration (built)
    double before_bytes = 0;          // A: the scheme before, assignments allgathered per iteration

    double compute(double p) const { return rows * core_seconds_per_row / p; }
    double comm_built(double p, const Network& n) const {
        if (p <= 1) return 0;
        return (2 * statistics_bytes + bases_bytes + error_bytes) * (p - 1) / p / n.bytes_per_second +
               5 * std::log2(p) * n.latency_seconds;
    }
    double comm_before(double p, const Network& n) const {
        if (p <= 1) return 0;
        return 2 * before_bytes * (p - 1) / p / n.bytes_per_second + p * std::log2(p) * n.latency_seconds;
    }
    nlohmann::json predict(double p, const Network& n) const {
        const double t1 = compute(1), tc = compute(p), tb = comm_built(p, n), ta = comm_before(p, n);
        return {{"ranks", p},
                {"network", n.name},
                {"seconds_compute", tc},
                {"built_allreduce", {{"seconds_comm", tb}, {"seconds_per_iteration", tc + tb}, {"speedup", t1 / (tc + tb)}}},
                {"before_allgather", {{"seconds_comm", ta}, {"seconds_per_iteration", tc + ta}, {"speedup", t1 / (tc + ta)}}}};
    }
};

inline nlohmann::json assumptions_json() {
    return nlohmann::json::array(
        {"one rank per core, each as fast as one core of this machine (compute per row is the one-process "
         "two-thread fit iteration time x 2 / rows, measured in the same run)",
         "rows of the target = its atlas texels x the valid fraction of the synthetic paper-scale SLF; 64 directions "
         "x RGB = 192 dimensions, as at paper scale, 128 clusters x 4 components",
         "compute scales as 1/P (perfect balance: the rows are split in whole shards of 65536), no overlap of "
         "compute and communication",
         "built scheme: per iteration an allreduce of the per-cluster fixed-point statistics, C (2 + D + D (D + 1) / 2) "
         "x 8 bytes (count, bound, sums, upper scatter), costing 2 S (P - 1) / P / B + 3 log2(P) latencies; the bases "
         "(C K D x 4 bytes) and the per-256-row-block errors (the measured bytes per row) allgathered (MPI_Allgatherv), "
         "m (P - 1) / P / B + log2(P) latencies each",
         "the scheme before (2026-12-16 to 12-20): an allgather of every row's assignment, 4 + 4 K + 8 = 28 bytes per "
         "row (measured 28.03 on 2026-12-16), plus the means and bases",
         "10GbE: 1.1 GB/s sustained, 50 us latency; InfiniBand 100 Gb/s: 11 GB/s sustained, 2 us latency",
         "the SLF itself is still read by every rank and not counted; memory per rank is not modelled"});
}

}  // namespace slf::bench
