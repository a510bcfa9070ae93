%YAML:1.0
# KITTI odometry sequences 04-12, left gray camera image_0
# Source: KITTI odometry (Geiger et al., CVPR 2012), P0 of sequences/XX/calib.txt (rectified images, no distortion).
Camera.fx: 707.0912
Camera.fy: 707.0912
Camera.cx: 601.8873
Camera.cy: 183.1104
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.k3: 0.0
Camera.width: 1226
Camera.height: 370
Camera.fps: 10.0
