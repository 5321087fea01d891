# expect: controller.rotation: homography needs at least 4 target points, got 3
# expect-line: 23
kind: ibvs
name: bad_ibvs
camera:
  fx_px: 800
  fy_px: 800
  u0_px: 320
  v0_px: 240
  width_px: 640
  height_px: 480
target:
  points_m:
    - [-0.1, -0.1, 0.0]
    - [ 0.1, -0.1, 0.0]
    - [ 0.1,  0.1, 0.0]
initial_pose:
  translation_m: [0.05, -0.05, 1.0]
  rpy_deg: [10, -10, 30]
desired_pose:
  translation_m: [0.0, 0.0, 0.75]
controller:
  type: 2.5d
  lambda: 1.0
simulation:
  dt_s: 0.01
stop:
  max_iterations: 3000
