// The wall-clock seconds the jobs report (their --json timings), from the steady clock.
#pragma once

#include <chrono>

namespace slf {

// Seconds of the steady clock since t0.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The steady clock in seconds (from an arbitrary origin): differences are durations.
inline double steady_seconds() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// The steady-clock time `seconds` from now (a deadline).
inline std::chrono::steady_clock::time_point steady_deadline(double seconds) {
    return std::chrono::steady_clock::now() +
           std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds));
}

}  // namespace slf
