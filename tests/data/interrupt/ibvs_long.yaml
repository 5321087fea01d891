# A run that lasts minutes unless interrupted (tests/test_cli_robustness.cpp sends SIGINT or SIGTERM).
# Made from scenarios/ibvs_4pts.yaml: pixel noise, a tolerance below the noise floor, 2e6 steps.
# Classic point IBVS of a free-flying camera: a 20 cm square seen from a general pose, brought to
# a fronto-parallel view at 0.75 m. The nominal task: it converges.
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
  pixel_noise_px: 0.5
stop:
  feature_error: 1.0e-12
  max_iterations: 2000000
