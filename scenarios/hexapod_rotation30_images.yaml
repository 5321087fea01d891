# The hexapod servoed from rendered images only: the 30 deg task of hexapod_rotation30, the camera
# rendering the six legs (shaded cylinders) and the plate at 100 Hz with the renderer's blur and
# area sampling only (no sensor noise), the 12 leg edges tracked by the moving-edge tracker
# (initialised where the model's forward kinematics puts the platform for the reported leg
# lengths). The target was 0.3 mm and 0.05 deg; measured: the run settles 0.8 mm and 0.2 deg from
# the goal and |e| stays at 2e-3 (the status is max_iterations): the tracked lines carry a
# sub-pixel direction bias that the leg-direction reconstruction amplifies (docs/hexapod.md,
# "From rendered images").
kind: hexapod
name: hexapod_rotation30_images
description: "Leg-direction servoing from rendered images: the 30 deg task of hexapod_rotation30."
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
vision: images              # the legs and the plate rendered; the 12 edges tracked
rendering:
  noise_std_grey: 0.0
stop:
  feature_error: 1.0e-5
  max_time_s: 15            # the pose is still from t = 7 s
