# The tutorials' classic comparison (docs/tasks.md, "The classic comparisons"), one run of four:
# rot180, 2_5d. A 180 deg turn about the optical axis (Chaumette 1998; Chaumette & Hutchinson,
# IEEE RAM 2006): the desired pose is the initial pose turned 180 deg about the optical axis, 0.75
# m in front of the square. The law: 2 1/2 D from the homography of the measured points (no model
# of the target), reference point 1.
# Do not edit by hand without re-recording tests/data/shipped_results.json.
kind: ibvs
name: classic_rot180_2_5d
description: A 180 deg turn about the optical axis (Chaumette 1998; Chaumette & Hutchinson, IEEE RAM 2006), 2_5d.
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
  translation_m: [0.0, 0.0, 0.75]
  rpy_deg: [0, 0, 0]
desired_pose:
  translation_m: [0.0, 0.0, 0.75]
  rpy_deg: [0, 0, 180]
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
