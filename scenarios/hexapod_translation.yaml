# The Gough-Stewart hexapod servoed from its legs' image edges (leg-direction law, Andreff,
# Marchadier, Martinet 2005): an 87 mm translation of the platform, no rotation. The shipped 6-6
# geometry of docs/hexapod.md (base joints on a 0.5 m circle, platform joints on a 0.3 m circle,
# home 0.9 m up); the camera of docs/hexapod.md's placement search sees all twelve leg edges.
# Noise-free: converges to machine precision.
kind: hexapod
name: hexapod_translation
description: "Leg-direction servoing, 87 mm translation, noise-free."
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
start:                      # the platform pose bMp
  translation_mm: [60, -40, 950]
  rpy_deg: [0, 0, 0]
goal:
  translation_mm: [0, 0, 900]
  rpy_deg: [0, 0, 0]
controller:
  type: leg_direction       # e_i = u_i x u_i*, tau = -lambda N^+ e, q_dot = J tau
  lambda: 1.0               # 1/s
  min_sigma: 0.01           # stop near a singularity of the hidden robot
simulation:
  joint_rate_hz: 1000
  camera_rate_hz: 100
stop:
  feature_error: 1.0e-9
  max_time_s: 30
