# The method's claim (Andreff & Martinet 2006): servoing the legs' directions uses no parameter
# of the platform side, so errors of the platform joints' positions in the controller's model
# leave the final pose exact. The 30 deg task of hexapod_rotation30 with the model's six platform
# joints off by up to 2 mm per coordinate; hexapod_platform_error_joint_space is the same task and
# the same model under a joint-space controller (leg lengths to the model's inverse kinematics at
# the goal), which lands off by about the model error.
kind: hexapod
name: hexapod_platform_error
description: "Leg-direction servoing, 30 deg turn, the model's platform joints off by up to 2 mm."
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
calibration_error:          # the controller's model of the platform joints is off by up to 2 mm per coordinate
  platform_points_mm: [[-0.7, -1.4, 0.6], [-1.71, 0.14, -0.54], [-1.77, 0.03, -1.85], [-0.27, -1.72, -1.64], [-0.3, 1.31, -1.5], [-1.11, 0.51, 1.79]]
stop:
  feature_error: 1.0e-9
  max_time_s: 30
