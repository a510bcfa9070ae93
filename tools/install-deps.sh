#!/usr/bin/env bash
# Installs subslam's build and test dependencies from Debian's archive, skipping what is present.
set -euo pipefail
# clang and its runtime libraries build the fuzz targets of tests/fuzz (short CTest runs);
# ninja builds the sanitizer targets of tools/sanitize.sh in parallel (make serializes them).
# libopenblas0-pthread is not a dependency of the library: it is an optimized BLAS that Debian's
# alternatives hand to CHOLMOD at run time in place of the reference libblas3 (~3x slower on the
# supernodal factorizations of large graphs) and of ATLAS (~1.4x slower). Its threaded build,
# because the serial one is not safe for concurrent callers; the tools run it on one thread
# (subslam/solver/blas_threads.hpp, docs/benchmarks.md "OpenBLAS's threaded build with one thread").
# pybind11-dev, python3-dev, python3-numpy and python3-pytest build and test the Python module
# (python/, docs/python.md).
# chromium loads the map viewer's page in a real browser for its CTest entry (headless, WebGL on
# SwiftShader: docs/viewer.md); without it that test is skipped.
packages=(build-essential cmake python3 libeigen3-dev libopencv-dev libsuitesparse-dev doctest-dev
          clang libclang-rt-14-dev ninja-build libopenblas0-pthread chromium
          pybind11-dev python3-dev python3-numpy python3-pytest)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
fi
