%YAML:1.0
# EuRoC MAV cam0 (MT9M034, left camera of the VI-sensor)
# Source: EuRoC MAV dataset (Burri et al., IJRR 2016), mav0/cam0/sensor.yaml (the same for every sequence).
Camera.fx: 458.654
Camera.fy: 457.296
Camera.cx: 367.215
Camera.cy: 248.375
Camera.k1: -0.28340811
Camera.k2: 0.07395907
Camera.p1: 0.00019359
Camera.p2: 1.76187114e-05
Camera.k3: 0.0
Camera.width: 752
Camera.height: 480
Camera.fps: 20.0
