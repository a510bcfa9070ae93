#!/usr/bin/env bash
# Installs the dependencies, builds everything warning-free (warnings are errors) and runs the
# test suite, then the sanitizer steps of tools/sanitize.sh (docs/reliability.md, "Sanitizers"
# and "CI time"): every unit test binary and example under ASan + UBSan with all of CTest, and
# the threaded System under TSan. This is the README's test command and what CI runs;
# SUBSLAM_SANITIZERS=0 leaves the sanitizer steps out and runs the unit tests in the Release
# build instead (a quick local run).
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/step.sh
# One BLAS thread per process unless the caller chose otherwise: CTest runs two tests at once on
# two cores, and OpenBLAS's threaded build would start a thread per core in each of them
# (subslam/solver/blas_threads.hpp; the tools set the same count themselves).
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
step dependencies tools/install-deps.sh
# The unit tests run once: under ASan + UBSan when the sanitizer steps run (the normal build
# then compiles everything else: header checks, examples, benchmarks, fuzzers, and runs their
# CTest entries), else in this Release build.
unit_tests=ON
if [ "${SUBSLAM_SANITIZERS:-1}" = 1 ]; then unit_tests=OFF; fi
# The Python module is built and tested for the interpreter whose packages install-deps.sh
# installs (Debian's), also where another python3 comes first on PATH (pyenv); ON makes a
# missing piece fail here rather than leave the module out.
python=(-DSUBSLAM_PYTHON=ON)
if [ -x /usr/bin/python3 ]; then python+=(-DPython3_EXECUTABLE=/usr/bin/python3); fi
step configure cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSUBSLAM_WARNINGS_AS_ERRORS=ON \
  -DSUBSLAM_UNIT_TESTS=$unit_tests "${python[@]}"
step build cmake --build build -j2
step tests ctest --test-dir build --output-on-failure -j2
if [ "${SUBSLAM_SANITIZERS:-1}" = 1 ]; then
  bash tools/sanitize.sh asan
  bash tools/sanitize.sh tsan-run
fi
echo "== all steps: $SECONDS s"
