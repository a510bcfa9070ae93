Camera.fx: 1
Camera.fy: [1, 2]
T_BS:
  rows: 4
  data: [1, 0]
