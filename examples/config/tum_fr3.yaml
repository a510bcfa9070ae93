%YAML:1.0
# TUM RGB-D freiburg3 (the RGB images are already undistorted)
# Source: TUM RGB-D benchmark, "Intrinsic Camera Calibration of the Kinect" (Sturm et al., IROS 2012): the ROS default calibration of the RGB camera; fr1/fr2 images are recorded distorted.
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
Camera.fps: 30.0
