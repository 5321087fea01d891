# expect: goal: edge 1 of rod 1 of leg 1 could not be found in the goal image
# expect-line: 26
kind: i4r
name: bad_i4r_images
description: "The paper task servoed from rendered images: rods rendered, edges tracked, both rods, camera-frame error."
seed: 1
vision: images              # rendered 1024x768 images, edges tracked (docs/vision.md)
rendering:
  blur_sigma_px: 0.8
  noise_std_grey: 2.0
  background_texture_grey: 12
camera:
  fx_px: 600
  fy_px: 600
  u0_px: 512
  v0_px: 384
  width_px: 1024
  height_px: 768
camera_pose:                # cMb: camera at the base origin looking down, c_R_b = diag(1,-1,-1)
  translation_m: [0, 0, 0]
  rpy_deg: [180, 0, 0]
start:
  E_mm: [0, 0, -950]
  theta_deg: 0
goal:
  E_mm: [150, 50, -1000]
  theta_deg: 20
controller:
  type: leg_edge_ibvs
  lambda: 1.0               # 1/s
  error_frame: camera       # camera (normalised, the default) or pixel (the paper's)
  rods: both               # both (the default) or one (the paper)
simulation:
  joint_rate_hz: 1000
  camera_rate_hz: 50

stop:
  feature_error: 2.0e-3     # |e| settles on the image-noise floor (about 5e-4)
  hold_s: 1.0
  max_time_s: 12
  run_full_time: true
report:
  tail_s: 3.0
extraction:
  min_gradient_grey_per_px: 1000
