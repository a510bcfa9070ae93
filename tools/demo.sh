#!/usr/bin/env bash
# The main demo: installs the dependencies when missing, builds, and runs the SLAM system on the
# bundled TUM fr1_rpy stretch (data/tum_fr1_rpy_180_330, a hand-held camera turning over a desk);
# prints a summary (frames, keyframes, submaps, merged share, ATE with its collapse ratio and the
# orientation error, fps) and writes the trajectory, its plot and the 3D map viewer page.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j2 --target subslam_run
mkdir -p build/demo
# --synchronous: every frame is processed before the next one is read, so the run is the same
# on every machine (the threaded default overlaps optimization with tracking).
build/bin/subslam_run --dataset tum data/tum_fr1_rpy_180_330 --synchronous \
  --output build/demo/trajectory.txt --output-keyframes build/demo/keyframes.txt \
  --plot build/demo/trajectory.png --viewer build/demo/map.html --progress 50
echo "trajectory: build/demo/trajectory.txt, plot: build/demo/trajectory.png, map viewer: build/demo/map.html"
