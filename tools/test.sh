#!/usr/bin/env bash
# Installs the dependencies, builds everything warning-free (warnings are errors) and runs the
# whole test suite, then the sanitizer steps of tools/sanitize.sh (docs/reliability.md,
# "Sanitizers"): every test binary and example under ASan + UBSan with all of CTest, and the
# threaded System under TSan. This is the README's test command and what CI runs;
# SUBSLAM_SANITIZERS=0 leaves the sanitizer steps out (a quick local run).
set -euo pipefail
cd "$(dirname "$0")/.."
source tools/step.sh
step dependencies tools/install-deps.sh
step configure cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSUBSLAM_WARNINGS_AS_ERRORS=ON
step build cmake --build build -j2
step tests ctest --test-dir build --output-on-failure -j2
if [ "${SUBSLAM_SANITIZERS:-1}" = 1 ]; then
  bash tools/sanitize.sh asan
  bash tools/sanitize.sh tsan-run
fi
echo "== all steps: $SECONDS s"
