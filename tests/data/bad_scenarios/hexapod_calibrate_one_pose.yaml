# expect: controller.calibrate_base_poses: must be between 2 and 10000, got 1
# expect-line: 28
kind: hexapod
name: bad_hexapod
description: "Leg-direction servoing, 90 mm translation, noise-free."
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
  min_sigma: 0.01
  calibrate_base_poses: 1           # stop near a singularity of the hidden robot
simulation:
  joint_rate_hz: 1000
  camera_rate_hz: 100
stop:
  feature_error: 1.0e-9
  max_time_s: 30
