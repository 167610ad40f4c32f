#!/usr/bin/env bash
# Runs the render benchmark through the EGL device platform (NVIDIA's EGL on a machine with a
# GPU, no X server). Usage: bench/gpu_device.sh [BUILD_DIR] [OUT_JSON]
# Builds the benchmark if needed. The binary picks EGL device by itself when an NVIDIA device is
# enumerated; SLF_EGL_PLATFORM=device makes that explicit here (SLF_EGL_DEVICE=N picks a device).
set -euo pipefail
BUILD=${1:-build}
OUT=${2:-$BUILD/bench/render_gpu.json}
if [ ! -x "$BUILD/bench-bin/bench_render" ]; then
  cmake -S "$(dirname "$0")/.." -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release
  cmake --build "$BUILD" --target bench_render
fi
mkdir -p "$(dirname "$OUT")" "$BUILD/bench-work"
command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi --query-gpu=name,driver_version --format=csv,noheader || true
SLF_EGL_PLATFORM=device "$BUILD/bench-bin/bench_render" --out "$OUT" --work "$BUILD/bench-work"
echo "gpu_device: results in $OUT"
