// A small model of distributed compression (issue 14): time per fit iteration and speed-up at P
// ranks from the measured compute per row and the measured bytes exchanged per iteration
// (bench/dist.cpp fills it in; the assumptions are written into dist.json by assumptions_json).
//
//   T_compute(P) = rows x core_seconds_per_row / P      (one core per rank; perfect balance)
//   allgather of A bytes (today's scheme: each rank's rows' assignments, one broadcast per rank;
//   a large MPI_Bcast is scatter + allgather, about 2 m / B):
//     T_comm(P)  = 2 A (P - 1) / P / B + P log2(P) alpha
//   allreduce of S bytes of cluster statistics (issue 14's plan; Rabenseifner's reduce-scatter +
//   allgather) plus the broadcast of the bases (M bytes):
//     T_comm(P)  = 2 S (P - 1) / P / B + 2 M / B + 3 log2(P) alpha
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
    double allgather_bytes = 0;       // A: today's scheme, per iteration
    double statistics_bytes = 0;      // S: planned allreduce, per iteration
    double bases_bytes = 0;           // M: means + bases broadcast, per iteration

    double compute(double p) const { return rows * core_seconds_per_row / p; }
    double comm_allgather(double p, const Network& n) const {
        if (p <= 1) return 0;
        return 2 * allgather_bytes * (p - 1) / p / n.bytes_per_second + p * std::log2(p) * n.latency_seconds;
    }
    double comm_allreduce(double p, const Network& n) const {
        if (p <= 1) return 0;
        return 2 * statistics_bytes * (p - 1) / p / n.bytes_per_second + 2 * bases_bytes / n.bytes_per_second +
               3 * std::log2(p) * n.latency_seconds;
    }
    nlohmann::json predict(double p, const Network& n) const {
        const double t1 = compute(1), tc = compute(p), ta = comm_allgather(p, n), tr = comm_allreduce(p, n);
        return {{"ranks", p},
                {"network", n.name},
                {"seconds_compute", tc},
                {"today_allgather", {{"seconds_comm", ta}, {"seconds_per_iteration", tc + ta}, {"speedup", t1 / (tc + ta)}}},
                {"planned_allreduce", {{"seconds_comm", tr}, {"seconds_per_iteration", tc + tr}, {"speedup", t1 / (tc + tr)}}}};
    }
};

inline nlohmann::json assumptions_json() {
    return nlohmann::json::array(
        {"one rank per core, each as fast as one core of this machine (measured under load: compute per row is the "
         "one-process two-thread fit iteration time x 2 / rows)",
         "rows of the target = its atlas texels x the valid fraction of the synthetic paper-scale SLF; 64 directions "
         "x RGB = 192 dimensions, as at paper scale, 128 clusters x 4 components",
         "compute scales as 1/P (perfect balance), no overlap of compute and communication",
         "today's scheme: per iteration an allgather of every row's assignment (the measured bytes per row) and of "
         "the clusters' means and bases; a large broadcast costs 2 m / B (scatter + allgather), P broadcasts add "
         "P log2(P) latencies",
         "planned scheme (not built): an allreduce of per-cluster count, sum and upper covariance in doubles, "
         "C (1 + D + D (D + 1) / 2) x 8 bytes, costing 2 S (P - 1) / P / B, plus the bases' broadcast",
         "10GbE: 1.1 GB/s sustained, 50 us latency; InfiniBand 100 Gb/s: 11 GB/s sustained, 2 us latency",
         "the SLF itself is read by every rank (today) and not counted; memory per rank is not modelled"});
}

}  // namespace slf::bench
