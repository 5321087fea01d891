# Calibration from leg observation (Renaud, Andreff, Martinet 2005): the camera is fixed to the
# base, so every line of a leg passes through its base joint; the joints (in the camera frame, all
# the law needs) are the points nearest to each leg's lines over 200 images of random poses,
# linear least squares, with 0.05 deg of edge noise. The model's own base joints (5 mm off) and
# camera pose (4 mm, 0.5 deg off) are then not used. summary.json's base_calibration says how far
# the calibrated joints are from the truth.
kind: hexapod
name: hexapod_calibrated_base
description: "Base joints calibrated from 200 noisy leg images (0.05 deg), the model 5 mm and 0.5 deg off; then the 30 deg task."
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
  calibrate_base_poses: 200 # the base joints from images of the legs at 200 random poses
simulation:
  edge_noise_deg: 0.05
calibration_error:          # what the law would use without the calibration
  base_points_mm: [[5, -3, 2], [-4, 4, 1], [3, 3, -5], [-2, -5, 4], [4, 1, 3], [-5, 2, -2]]
  camera_pose: {translation_mm: [3, -2, 4], rpy_deg: [0.5, -0.3, 0.4]}
stop:
  feature_error: 1.0e-9     # never met under noise: the run goes to max_time_s
  max_time_s: 15
report:
  tail_s: 5
