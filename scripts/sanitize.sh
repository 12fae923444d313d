#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer: configures build/asan (or
# $GOMBF_ASAN_BUILD_DIR) with -DGOMBF_SANITIZE=ON (every library, test binary and the CLI instrumented,
# every UB finding fatal), builds it niced and runs ctest. Any ASan or UBSan report fails its test.
#
#   scripts/sanitize.sh [ctest arguments...]     e.g. -R 'TrainingSet|ReadableFile' or -L io
#
# GOMBF_SANITIZE_TARGETS="gombf_core_test gombf_io_test" builds only those targets (default: all); run the
# matching tests with -L core -L io (ctest labels are the layers, "cli" for the command tests).
#
# Left out by default (GOMBF_SANITIZE_EXCLUDE, a ctest -E regex; empty runs everything): the ~5x slower
# instrumented code makes the heaviest end-to-end tests (the demo, the experiments, the paper-scale
# benchmarks, the SIMD re-runs of whole binaries and the install test) take tens of minutes each; their
# code paths are the ones the unit tests cover.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
ASAN_DIR="${GOMBF_ASAN_BUILD_DIR:-$GOMBF_ROOT/build/asan}"
exclude="${GOMBF_SANITIZE_EXCLUDE-Demo|Experiment|_tests_simd_|install_find_package|LoadsFast|IctModelRoundTrips}"
if [[ ! -f "$ASAN_DIR/CMakeCache.txt" ]]; then
  cmake -S "$GOMBF_ROOT" -B "$ASAN_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGOMBF_SANITIZE=ON \
    -DGOMBF_BUILD_BENCHMARKS=OFF -DGOMBF_BUILD_PYTHON=OFF >/dev/null
fi
log "building the test suite with ASan + UBSan in $ASAN_DIR"
if [[ -n "${GOMBF_SANITIZE_TARGETS:-}" ]]; then
  # shellcheck disable=SC2086
  nice cmake --build "$ASAN_DIR" -j "$GOMBF_JOBS" --target $GOMBF_SANITIZE_TARGETS
else
  nice cmake --build "$ASAN_DIR" -j "$GOMBF_JOBS"
fi
export GOMBF_MODEL="${GOMBF_MODEL:-$(face_model_file)}"
# Leaks are reported (detect_leaks=1); OpenMP's and dlib's process-lifetime allocations are not leaks.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:allocator_may_return_null=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$GOMBF_ROOT/scripts/lsan.supp:print_suppressions=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
cd "$ASAN_DIR"
args=(--output-on-failure -j "$GOMBF_JOBS" --timeout 1800)
[[ -n "$exclude" ]] && args+=(-E "$exclude")
nice ctest "${args[@]}" "$@"
