%YAML:1.0
# TUM RGB-D freiburg2 (Kinect RGB camera)
# Source: TUM RGB-D benchmark, "Intrinsic Camera Calibration of the Kinect" (Sturm et al., IROS 2012): the ROS default calibration of the RGB camera; fr1/fr2 images are recorded distorted.
Camera.fx: 520.9
Camera.fy: 521.0
Camera.cx: 325.1
Camera.cy: 249.7
Camera.k1: 0.2312
Camera.k2: -0.7849
Camera.p1: -0.0033
Camera.p2: -0.0001
Camera.k3: 0.9172
Camera.width: 640
Camera.height: 480
Camera.fps: 30.0
