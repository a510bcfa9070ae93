%YAML:1.0
# KITTI odometry sequences 00-02, left gray camera image_0
# Source: KITTI odometry (Geiger et al., CVPR 2012), P0 of sequences/XX/calib.txt (rectified images, no distortion).
Camera.fx: 718.856
Camera.fy: 718.856
Camera.cx: 607.1928
Camera.cy: 185.2157
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.k3: 0.0
Camera.width: 1241
Camera.height: 376
Camera.fps: 10.0
