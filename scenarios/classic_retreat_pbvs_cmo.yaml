# The tutorials' classic comparison (docs/tasks.md, "The classic comparisons"), one run of four:
# retreat, pbvs_cmo. A large retreat along the optical axis: from 0.4 m in front of the square to
# 2 m, no rotation. The law: PBVS with the cMo error (a straight target path in the image), the
# pose from the camera pose the robot reports and the known target pose.
# Do not edit by hand without re-recording tests/data/shipped_results.json.
kind: ibvs
name: classic_retreat_pbvs_cmo
description: A large retreat along the optical axis, pbvs_cmo.
seed: 1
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
    - [-0.1,  0.1, 0.0]
initial_pose:
  translation_m: [0.0, 0.0, 0.4]
  rpy_deg: [0, 0, 0]
desired_pose:
  translation_m: [0.0, 0.0, 2.0]
  rpy_deg: [0, 0, 0]
controller:
  type: pbvs
  error: cMo
  lambda: 1.0
simulation:
  dt_s: 0.01
stop:
  feature_error: 1.0e-8
  max_iterations: 3000
  max_depth_m: 10.0          # diverged once the target is 10 m away
