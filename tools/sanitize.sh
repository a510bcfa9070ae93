#!/usr/bin/env bash
# Sanitizer runs (docs/reliability.md):
#   tools/sanitize.sh asan   AddressSanitizer + UndefinedBehaviorSanitizer build of the whole
#                            suite (tests and examples) in build-asan, then all of CTest
#   tools/sanitize.sh tsan   ThreadSanitizer build in build-tsan of subslam_run and the system
#                            tests; runs the threaded System (free-time optimization on) over
#                            the bundled TUM cabinet subset, and the system tests
#   tools/sanitize.sh        both
# Any sanitizer report fails the run (halt_on_error). SUBSLAM_JOBS sets the build parallelism
# (default 2); SUBSLAM_SHARED_DATA_DIR the shared data (tests that need it skip without).
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-all}
jobs=${SUBSLAM_JOBS:-2}
shared=${SUBSLAM_SHARED_DATA_DIR:-$(pwd)/../shared/data}
common=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DSUBSLAM_WARNINGS_AS_ERRORS=ON
        -DSUBSLAM_BUILD_BENCHMARKS=OFF -DSUBSLAM_FUZZ_TESTS=OFF
        "-DSUBSLAM_SHARED_DATA_DIR=$shared")
# OpenCV's own worker threads are not instrumented; one thread keeps its internals out of the
# reports (subslam's threads are what is under test).
export OPENCV_FOR_THREADS_NUM=1

run_asan() {
  local flags="-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer"
  cmake -S . -B build-asan "${common[@]}" "-DCMAKE_CXX_FLAGS=$flags" \
    "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined"
  cmake --build build-asan -j"$jobs"
  ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=0:strict_string_checks=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  LSAN_OPTIONS=suppressions=$(pwd)/tools/lsan.supp:print_suppressions=0 \
    ctest --test-dir build-asan --output-on-failure -j"$jobs"
}

run_tsan() {
  cmake -S . -B build-tsan "${common[@]}" "-DCMAKE_CXX_FLAGS=-fsanitize=thread -fno-omit-frame-pointer" \
    "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=thread"
  cmake --build build-tsan -j"$jobs" --target subslam_run subslam_tests_system
  export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$(pwd)/tools/tsan.supp"
  # The threaded System: asynchronous worker, free-time optimization between frames.
  build-tsan/bin/subslam_run --dataset tum data/tum_fr3_cabinet_sub58 --json --quiet \
    --output build-tsan/tsan_trajectory.txt
  ctest --test-dir build-tsan --output-on-failure -R '^system/'
}

case "$mode" in
  asan) run_asan ;;
  tsan) run_tsan ;;
  all) run_asan; run_tsan ;;
  *) echo "usage: tools/sanitize.sh [asan|tsan|all]" >&2; exit 2 ;;
esac
