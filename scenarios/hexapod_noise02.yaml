# The hexapod servoed from its legs' image edges with the I4R paper's edge noise model: every edge
# normal turned about a random axis by up to 0.2 deg, fresh at every image (Dallej et al.'s
# 0.2 deg level). The 30 deg task of hexapod_rotation30; run to the end for the tail table.
kind: hexapod
name: hexapod_noise02
description: "Leg-direction servoing, 30 deg turn, 0.2 deg edge noise."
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
  translation_mm: [30, 40, 880]
  rpy_deg: [4, -3, 30]
goal:
  translation_mm: [0, 0, 900]
  rpy_deg: [0, 0, 0]
controller:
  type: leg_direction
  lambda: 1.0
  min_sigma: 0.01
simulation:
  edge_noise_deg: 0.2
stop:
  feature_error: 1.0e-9     # never met under noise: the run goes to max_time_s
  max_time_s: 15
report:
  tail_s: 5
