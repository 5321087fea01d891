# The tutorials' classic comparison (docs/tasks.md, "The classic comparisons"), one run of four:
# tilt60, 2_5d. A large rotation about an axis parallel to the image plane: the target seen tilted
# 60 deg about the camera's y axis, to the right of the image 1.2 m away; the goal faces it,
# centred, at 0.75 m. The law: 2 1/2 D from the homography of the measured points (no model of the
# target), reference point 1.
# Do not edit by hand without re-recording tests/data/shipped_results.json.
kind: ibvs
name: classic_tilt60_2_5d
description: A large rotation about an axis parallel to the image plane, 2_5d.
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
  translation_m: [0.35, 0.0, 1.2]
  rpy_deg: [0, -60, 0]
desired_pose:
  translation_m: [0.0, 0.0, 0.75]
  rpy_deg: [0, 0, 0]
controller:
  type: 2.5d
  rotation: homography
  reference_point: 1
  lambda: 1.0
simulation:
  dt_s: 0.01
stop:
  feature_error: 1.0e-8
  max_iterations: 3000
  max_depth_m: 10.0          # diverged once the target is 10 m away
