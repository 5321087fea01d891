# expect: YAML syntax error: unexpected ',' where a value should start
# expect-line: 3
,
kind: ibvs
name: ibvs_4pts
description: Four-point square, general start pose, interaction matrix at the current features.
seed: 1
camera:            # pinhole, pixels
  fx_px: 800
  fy_px: 800
  u0_px: 320
  v0_px: 240
  width_px: 640
  height_px: 480
target:
  points_m:        # object frame o, metres
    - [-0.1, -0.1, 0.0]
    - [ 0.1, -0.1, 0.0]
    - [ 0.1,  0.1, 0.0]
    - [-0.1,  0.1, 0.0]
initial_pose:      # cMo: the object pose in the camera frame
  translation_m: [0.05, -0.05, 1.0]
  rpy_deg: [10, -10, 30]
desired_pose:      # cdMo
  translation_m: [0.0, 0.0, 0.75]
  rpy_deg: [0, 0, 0]
controller:
  type: ibvs
  lambda: 1.0                # 1/s
  interaction: current       # L(s, Z) at the current features
  depth: true                # exact depths (simulation)
  inverse:
    method: svd
simulation:
  dt_s: 0.01
stop:
  feature_error: 1.0e-8      # |s - s*| in normalised units
  max_iterations: 3000
