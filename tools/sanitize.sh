#!/usr/bin/env bash
# Sanitizer runs (docs/reliability.md):
#   tools/sanitize.sh asan   AddressSanitizer + UndefinedBehaviorSanitizer build of every test
#                            binary and example in build-asan, then all of CTest except the
#                            entries that run no subslam code: build plumbing (single_header/,
#                            consumer/), compile-failure checks (policies/must_fail_*) and the
#                            browser loading a page (label browser)
#   tools/sanitize.sh tsan   ThreadSanitizer build in build-tsan of subslam_run and the system
#                            tests; runs the threaded System (free-time optimization on) over
#                            the bundled TUM cabinet subset, and the system tests
#   tools/sanitize.sh tsan-run   the threaded System run alone (the CI step: one file to build)
#   tools/sanitize.sh        both
# Any sanitizer report fails the run (halt_on_error). SUBSLAM_JOBS sets the build parallelism
# (default 2); SUBSLAM_SHARED_DATA_DIR the shared data (tests that need it skip without).
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/step.sh
# One BLAS thread per process unless chosen, as in tools/test.sh.
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
mode=${1:-all}
jobs=${SUBSLAM_JOBS:-2}
shared=${SUBSLAM_SHARED_DATA_DIR:-$(pwd)/../shared/data}
# The Python module stays out (SUBSLAM_PYTHON=OFF): an instrumented extension needs the sanitizer
# runtime preloaded into the interpreter; the library code it calls is what the sanitizer runs cover.
# -O1 -g1: the usual sanitizer setting; compiles in about half the time of -O2 -g and keeps
# line numbers in reports.
common=(-DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG"
        -DSUBSLAM_WARNINGS_AS_ERRORS=ON
        -DSUBSLAM_BUILD_BENCHMARKS=OFF -DSUBSLAM_FUZZ_TESTS=OFF -DSUBSLAM_UNITY_TESTS=OFF
        -DSUBSLAM_PYTHON=OFF
        "-DSUBSLAM_SHARED_DATA_DIR=$shared")
# OpenCV's own worker threads are not instrumented; one thread keeps its internals out of the
# reports (subslam's threads are what is under test).
export OPENCV_FOR_THREADS_NUM=1
# Ninja builds the listed targets in parallel; CMake's Makefiles build several --target goals
# one after the other (.NOTPARALLEL), which serializes the single-file examples.
generator=()
if command -v ninja > /dev/null; then generator=(-G Ninja); fi

run_asan() {
  local flags="-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer"
  cmake -S . -B build-asan "${generator[@]}" "${common[@]}" "-DCMAKE_CXX_FLAGS=$flags" \
    "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined"
  # The test binaries and examples (what CTest runs), not the header self-containment check,
  # which a normal build covers.
  local targets
  targets=$(cmake --build build-asan --target help | sed -n 's/^\(\.\.\. \)\{0,1\}\(subslam_[a-z0-9_]*\).*/\2/p' |
            grep -v -e '^subslam_header_check$' -e '^subslam_doctest_main$' | sort -u)
  # shellcheck disable=SC2086
  step "asan build" cmake --build build-asan -j"$jobs" --target $targets
  ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=0:strict_string_checks=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  LSAN_OPTIONS=suppressions=$(pwd)/tools/lsan.supp:print_suppressions=0 \
    step "asan tests" ctest --test-dir build-asan --output-on-failure -j"$jobs" \
      -E '^(single_header|consumer)/|^policies/must_fail_' -LE browser
}

# $1 = with_tests: also build and run the system tests (slow to build); without it only the
# threaded System over the bundled sequence (the short CI step).
run_tsan() {
  local targets=(subslam_run)
  if [ "${1:-}" = with_tests ]; then targets+=(subslam_tests_system); fi
  cmake -S . -B build-tsan "${generator[@]}" "${common[@]}" "-DCMAKE_CXX_FLAGS=-fsanitize=thread -fno-omit-frame-pointer" \
    "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=thread"
  step "tsan build" cmake --build build-tsan -j"$jobs" --target "${targets[@]}"
  export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$(pwd)/tools/tsan.supp"
  # CHOLMOD runs some loops in OpenMP regions with a fixed num_threads clause (OMP_NUM_THREADS
  # does not lower it); libgomp is not instrumented, so TSan misses the region's fork and
  # barrier and reports CHOLMOD's workspace writes as races (a false positive, shown in
  # docs/reliability.md). One OpenMP thread keeps CHOLMOD on the calling thread.
  export OMP_THREAD_LIMIT=1
  # The threaded System: asynchronous worker, free-time optimization between frames.
  step "tsan run" build-tsan/bin/subslam_run --dataset tum data/tum_fr3_cabinet_sub58 --json --quiet \
    --output build-tsan/tsan_trajectory.txt
  if [ "${1:-}" = with_tests ]; then
    ctest --test-dir build-tsan --output-on-failure -R '^system/'
  fi
}

case "$mode" in
  asan) run_asan ;;
  tsan) run_tsan with_tests ;;
  tsan-run) run_tsan ;;
  all) run_asan; run_tsan with_tests ;;
  *) echo "usage: tools/sanitize.sh [asan|tsan|tsan-run|all]" >&2; exit 2 ;;
esac
