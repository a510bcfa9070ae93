#!/usr/bin/env bash
# Installs subslam's build and test dependencies from Debian's archive, skipping what is present.
set -euo pipefail
# clang and its runtime libraries build the fuzz targets of tests/fuzz (short CTest runs);
# ninja builds the sanitizer targets of tools/sanitize.sh in parallel (make serializes them).
# libatlas3-base is not a dependency of the library: it is an optimized BLAS that Debian's
# alternatives hand to CHOLMOD at run time in place of the reference libblas3, which makes
# supernodal factorizations of large graphs ~3x slower (docs/benchmarks.md).
# pybind11-dev, python3-dev, python3-numpy and python3-pytest build and test the Python module
# (python/, docs/python.md).
# chromium loads the map viewer's page in a real browser for its CTest entry (headless, WebGL on
# SwiftShader: docs/viewer.md); without it that test is skipped.
packages=(build-essential cmake python3 libeigen3-dev libopencv-dev libsuitesparse-dev doctest-dev
          clang libclang-rt-14-dev ninja-build libatlas3-base chromium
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
