#!/usr/bin/env bash
# The main demo: installs the dependencies when missing, builds, and runs the SLAM system on the
# bundled TUM fr3 cabinet subset; writes the trajectory, a plot and prints the ATE.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j2 --target subslam_run
mkdir -p build/demo
build/bin/subslam_run --dataset tum data/tum_fr3_cabinet_sub58 \
  --output build/demo/trajectory.txt --output-keyframes build/demo/keyframes.txt \
  --plot build/demo/trajectory.png --progress 10
echo "trajectory: build/demo/trajectory.txt, plot: build/demo/trajectory.png"
