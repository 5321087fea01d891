# The hexapod servoed from its legs' image edges (leg-direction law): a 30 deg turn of the
# platform about its axis with a 54 mm translation and a small tilt. Noise-free.
kind: hexapod
name: hexapod_rotation30
description: "Leg-direction servoing, 30 deg turn about z with tilt and 54 mm translation, noise-free."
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
stop:
  feature_error: 1.0e-9
  max_time_s: 30
