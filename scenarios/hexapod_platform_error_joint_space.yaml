# The joint-space baseline of hexapod_platform_error: the same task and the same wrong model of
# the platform joints; q_dot = -lambda (q - q*), q* the MODEL's leg lengths at the goal pose.
kind: hexapod
name: hexapod_platform_error_joint_space
description: "Joint-space baseline, 30 deg turn, the model's platform joints off by up to 2 mm."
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
  type: joint_space
  lambda: 1.0
calibration_error:          # the controller's model of the platform joints is off by up to 2 mm per coordinate
  platform_points_mm: [[-0.7, -1.4, 0.6], [-1.71, 0.14, -0.54], [-1.77, 0.03, -1.85], [-0.27, -1.72, -1.64], [-0.3, 1.31, -1.5], [-1.11, 0.51, 1.79]]
stop:
  feature_error: 1.0e-9
  max_time_s: 30
