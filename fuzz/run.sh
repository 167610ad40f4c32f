#!/usr/bin/env bash
# Runs every fuzz target (or those named in FUZZ_ONLY) for SECONDS each:
#   fuzz/run.sh SLF_BINARY FUZZ_BUILD_DIR SECONDS
# First each target replays its regression inputs (tests/data/fuzz/<target>/, findings fixed
# before), then fuzzes from build-fuzz/corpus/<target> (seeded by fuzz/make_corpus.sh on the
# first run; it grows across runs). Limits: -rss_limit_mb=2048 -malloc_limit_mb=2048, 10 s per
# input. A finding leaves its input in FUZZ_BUILD_DIR/artifacts/ and fails the run. FUZZ_JOBS=N
# runs N targets at a time. Per target the last line of libFuzzer's report (runs, cov, ft) goes
# to FUZZ_BUILD_DIR/fuzz-summary.txt.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
slf=$1; build=$(realpath "$2"); seconds=$3
targets=${FUZZ_ONLY:-"slf_exr slfc btf_exr projection_cache checkpoint fit_checkpoint scene_json directions_json obj gltf ubo_names env_map slfscene"}
jobs=${FUZZ_JOBS:-1}
corpus=$build/corpus
if [ ! -d "$corpus" ]; then bash "$root/fuzz/make_corpus.sh" "$slf" "$build/fuzz" "$corpus"; fi
mkdir -p "$build/artifacts" "$build/logs" "$build/tmp"
export TMPDIR=$build/tmp
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:allocator_may_return_null=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

run_one() {
  local t=$1 dict=()
  case $t in slf_exr|slfc|btf_exr|env_map) dict=(-dict="$root/fuzz/exr.dict") ;; esac
  local log=$build/logs/$t.log
  local regress=$root/tests/data/fuzz/$t
  if [ -d "$regress" ] && [ -n "$(ls -A "$regress")" ]; then
    if ! "$build/fuzz/fuzz_$t" -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 "$regress"/* > "$log.regress" 2>&1; then
      echo "fuzz: $t: a regression input fails again (see $log.regress)"; return 1
    fi
  fi
  mkdir -p "$corpus/$t"
  local rc=0
  "$build/fuzz/fuzz_$t" "$corpus/$t" "${dict[@]}" -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=2048 \
    -timeout=10 -max_len=65536 -print_final_stats=1 -artifact_prefix="$build/artifacts/$t-" > "$log" 2>&1 || rc=$?
  local last; last=$(grep -E '^#[0-9]+' "$log" | tail -1 || true)
  local runs; runs=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}' || true)
  echo "$t: rc=$rc runs=${runs:-?} seconds=$seconds last: $last" | tee -a "$build/fuzz-summary.txt"
  return $rc
}
export -f run_one
export build corpus root seconds
echo "# $(date -u +%FT%TZ) $seconds s per target" >> "$build/fuzz-summary.txt"
# shellcheck disable=SC2086
printf '%s\n' $targets | xargs -P "$jobs" -I{} bash -c 'run_one {}'
