// Fault injection for the kill/resume tests (README "Hardening"): a long job calls
// fault_point("NAME") at the places where a kill must be survivable; when the environment holds
// SLF_KILL_AT=NAME:N, the N-th call with that name (counted per process, from 1) ends the process
// with SIGKILL -- exactly as `kill -9` from outside would, but at a chosen point instead of a
// racing poll. Without the variable a fault point costs one relaxed atomic load.
//
// Points: "compress-iteration" (after each fit iteration's checkpoint is written).
#pragma once

#include <string_view>

namespace slf {

void fault_point(std::string_view name);

}  // namespace slf
