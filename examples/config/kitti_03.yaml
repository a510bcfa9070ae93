%YAML:1.0
# KITTI odometry sequence 03, left gray camera image_0
# Source: KITTI odometry (Geiger et al., CVPR 2012), P0 of sequences/XX/calib.txt (rectified images, no distortion).
Camera.fx: 721.5377
Camera.fy: 721.5377
Camera.cx: 609.5593
Camera.cy: 172.854
Camera.k1: 0.0
Camera.k2: 0.0
Camera.p1: 0.0
Camera.p2: 0.0
Camera.k3: 0.0
Camera.width: 1242
Camera.height: 375
Camera.fps: 10.0
