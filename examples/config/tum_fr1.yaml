%YAML:1.0
# TUM RGB-D freiburg1 (Kinect RGB camera)
# Source: TUM RGB-D benchmark, "Intrinsic Camera Calibration of the Kinect" (Sturm et al., IROS 2012): the ROS default calibration of the RGB camera; fr1/fr2 images are recorded distorted.
Camera.fx: 517.3
Camera.fy: 516.5
Camera.cx: 318.6
Camera.cy: 255.3
Camera.k1: 0.2624
Camera.k2: -0.9531
Camera.p1: -0.0054
Camera.p2: 0.0026
Camera.k3: 1.1633
Camera.width: 640
Camera.height: 480
Camera.fps: 30.0
