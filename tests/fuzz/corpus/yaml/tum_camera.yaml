%YAML:1.0
# TUM RGB-D freiburg3 RGB camera (the images are already undistorted); same values as
# examples/config/tum_fr3.yaml but without Camera.fps: this subset runs at ≈ 1.5 Hz, which
# Sequence::fps() takes from the timestamps. Sequence::open reads this file when no config is given.
Camera.fx: 535.4
Camera.fy: 539.2
Camera.cx: 320.1
Camera.cy: 247.6
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.k3: 0.0
Camera.width: 640
Camera.height: 480
