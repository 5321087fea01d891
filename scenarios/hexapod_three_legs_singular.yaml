# The hexapod servoed from three of its legs only (1, 3 and 5): each leg gives rank 2, so three
# are the fewest for the platform's 6 DOF, and the hidden robot of three observed legs has
# singular configurations inside the workspace (vservo check --hidden-robot lists them). On this
# path the smallest singular value of the stacked matrix falls below controller.min_sigma and the
# run stops there, robot at rest, with status failed [singular] and the value in the message.
# With all six legs observed the same task converges (min sigma 0.09 over the workspace).
kind: hexapod
name: hexapod_three_legs_singular
description: "Three observed legs; the path passes near a hidden-robot singularity: stops with status singular."
seed: 1
camera:
  fx_px: 500
  fy_px: 500
  u0_px: 512
  v0_px: 384
  width_px: 1024
  height_px: 768
camera_pose:                # the placement chosen by vservo check --camera-placement (docs/hexapod.md)
  frame: bMc
  translation_mm: [-200, 200, 100]
  thetau_deg: [13.5646, 13.9698, -1.6699]   # looking at the platform's home position (0, 0, 900) mm
start:
  translation_mm: [-118.784, -73.110, 833.499]
  thetau_deg: [5.52231, 13.0963, 25.212]
goal:
  translation_mm: [0, 0, 900]
  rpy_deg: [0, 0, 0]
controller:
  type: leg_direction
  lambda: 1.0
  legs: [1, 3, 5]
  min_sigma: 0.002          # refuse a step below this sigma_min of the stacked matrix
  warn_sigma: 0.01          # vservo check marks a start or goal below this
stop:
  feature_error: 1.0e-9
  max_time_s: 30
