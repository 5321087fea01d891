# The textbook failure of classic IBVS (Chaumette 1998): the desired pose is the initial pose
# turned 180 deg about the optical axis. With the interaction matrix at the current features the
# commanded twist is a pure translation backwards along the optical axis: the camera retreats
# without turning and the run diverges.
kind: ibvs
name: ibvs_rot180
description: Desired pose = initial pose rotated 180 deg about the optical axis.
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
  type: ibvs
  lambda: 1.0
  interaction: current
  depth: true
simulation:
  dt_s: 0.01
stop:
  feature_error: 1.0e-8
  max_iterations: 3000
  max_depth_m: 10.0          # diverged once the target is 10 m away
