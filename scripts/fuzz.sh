#!/usr/bin/env bash
# Builds every libFuzzer target (fuzz/*_fuzz.cc) with clang + AddressSanitizer in build/fuzz and runs
# each for a bounded time, printing the executions and whether a crash was found.
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     default 60 s, every target
#
# Environment: GOMBF_FUZZ_RUNS=N stops each target after N executions (whichever of time and runs comes
# first; e.g. 10000000 with a generous time), GOMBF_FUZZ_NO_BUILD=1 uses the binaries as built, and
# GOMBF_FUZZ_MAX_LEN overrides each target's input size limit (default: per target, a little above its
# largest seed, so mutations stay fast). Everything runs under nice.
#
# Seeds: a target may write its own with `<target> --make-corpus=DIR` (every target here does, e.g. model_file_fuzz: a tiny
# valid .gfm and damaged variants), run when its corpus is empty; files under fuzz/seeds/<target>/ and
# $GOMBF_FUZZ_SEEDS_<target> (a folder) are added too. tracker_file_fuzz's own seed training is slow under the
# sanitizers (minutes); the tiny trackers of the CLI tests (build/release/test-scratch/**/*.gmbf) serve too. The corpus
# grows in build/fuzz/corpus/<target>; crash reproducers land in build/fuzz/crashes/<target>/.
# Exit status: 0 when no target crashed, 1 otherwise.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
seconds="${1:-60}"
shift || true
FUZZ_DIR="${GOMBF_FUZZ_BUILD_DIR:-$GOMBF_ROOT/build/fuzz}"
command -v clang++ >/dev/null || { log "clang++ is not installed (apt-get install clang libclang-rt-dev)"; exit 1; }

targets=("$@")
if ((${#targets[@]} == 0)); then
  for src in "$GOMBF_ROOT"/fuzz/*_fuzz.cc; do targets+=("$(basename "$src" .cc)"); done
fi
((${#targets[@]})) || { log "no fuzz/*_fuzz.cc targets"; exit 1; }

if [[ -n "${GOMBF_FUZZ_NO_BUILD:-}" ]]; then
  :
elif [[ ! -f "$FUZZ_DIR/CMakeCache.txt" ]]; then
  cmake -S "$GOMBF_ROOT" -B "$FUZZ_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
    -DGOMBF_BUILD_FUZZERS=ON -DGOMBF_BUILD_TESTS=OFF -DGOMBF_BUILD_BENCHMARKS=OFF -DGOMBF_BUILD_PYTHON=OFF >/dev/null
else
  cmake "$FUZZ_DIR" >/dev/null  # picks up fuzz targets added since the last run
fi
if [[ -z "${GOMBF_FUZZ_NO_BUILD:-}" ]]; then
  log "building ${targets[*]} in $FUZZ_DIR"
  nice cmake --build "$FUZZ_DIR" -j "$GOMBF_JOBS" --target "${targets[@]}"
fi

# Input size limit per target: above its seeds (the tiny trackers the CLI tests train are ~48 KB), small
# enough to stay fast.
max_len_of() {
  case "$1" in
    tracker_file_fuzz) echo 65536 ;;
    training_set_fuzz) echo 8192 ;;
    aflw_mat_fuzz) echo 8192 ;;
    calibration_fuzz) echo 2048 ;;
    pts_fuzz) echo 4096 ;;
    *) echo 65536 ;;
  esac
}
runs_flag=()
[[ -n "${GOMBF_FUZZ_RUNS:-}" ]] && runs_flag=(-runs="$GOMBF_FUZZ_RUNS")

status=0
summary=()
for target in "${targets[@]}"; do
  corpus="$FUZZ_DIR/corpus/$target"
  crashes="$FUZZ_DIR/crashes/$target"
  mkdir -p "$corpus" "$crashes"
  # A target without --make-corpus ignores the flag (libFuzzer skips "--" flags) and runs nothing.
  # One OpenMP thread: tracker_file_fuzz trains a tiny tracker for its seeds, and libOMP's spinning workers
  # under ASan on a busy machine made that take tens of minutes instead of seconds.
  # Only for an empty corpus: the seeds are still there from an earlier run otherwise.
  if [[ -z "$(ls -A "$corpus")" ]]; then
    OMP_NUM_THREADS=1 timeout 600 "$FUZZ_DIR/$target" --make-corpus="$corpus" -runs=0 >/dev/null 2>&1 || true
  fi
  if [[ -d "$GOMBF_ROOT/fuzz/seeds/$target" ]]; then cp -n "$GOMBF_ROOT/fuzz/seeds/$target"/* "$corpus"/ 2>/dev/null || true; fi
  extra_seeds="GOMBF_FUZZ_SEEDS_$target"
  if [[ -n "${!extra_seeds:-}" && -d "${!extra_seeds}" ]]; then cp -n "${!extra_seeds}"/* "$corpus"/ 2>/dev/null || true; fi
  log "fuzzing $target for ${seconds}s ($(ls "$corpus" | wc -l) seed files)"
  fuzz_log="$FUZZ_DIR/$target.log"
  set +e
  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 UBSAN_OPTIONS=print_stacktrace=1 OMP_NUM_THREADS=1 \
    nice -n 10 "$FUZZ_DIR/$target" -max_total_time="$seconds" "${runs_flag[@]}" -rss_limit_mb=2048 -timeout=10 \
    -max_len="${GOMBF_FUZZ_MAX_LEN:-$(max_len_of "$target")}" -artifact_prefix="$crashes/" -print_final_stats=1 \
    "$corpus" >"$fuzz_log" 2>&1
  rc=$?
  set -e
  execs=$(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "$fuzz_log" | grep -Eo '[0-9]+$' || echo "?")
  speed=$(grep -Eo 'stat::average_exec_per_sec: *[0-9]+' "$fuzz_log" | grep -Eo '[0-9]+$' || echo "?")
  coverage=$(grep -Eo 'cov: [0-9]+' "$fuzz_log" | tail -1 | grep -Eo '[0-9]+' || echo "?")
  if ((rc == 0)); then
    result="no crash"
  else
    result="CRASH (exit $rc): see $fuzz_log and $(ls -t "$crashes" | head -1 | sed "s|^|$crashes/|")"
    status=1
  fi
  summary+=("$(printf '%-22s %10s executions  %6s exec/s  cov %5s  %s' "$target" "$execs" "$speed" "$coverage" "$result")")
done
printf '%s\n' "${summary[@]}"
exit "$status"
