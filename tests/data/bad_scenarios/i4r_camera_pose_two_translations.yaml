# expect: camera_pose.translation_mm: give the translation as translation_m or translation_mm, not both
# expect-line: 14
kind: i4r
name: bad_i4r
camera:
  fx_px: 600
  fy_px: 600
  u0_px: 512
  v0_px: 384
  width_px: 1024
  height_px: 768
camera_pose:
  translation_m: [0, 0, 0]
  translation_mm: [0, 0, 0]
  rpy_deg: [180, 0, 0]
start:
  E_mm: [0, 0, -950]
  theta_deg: 0
goal:
  E_mm: [150, 50, -3000]
  theta_deg: 20
controller:
  lambda: 1.0
  error_frame: camera
  rods: both
simulation:
  joint_rate_hz: 1000
  camera_rate_hz: 100
stop:
  feature_error: 1.0e-9
  max_time_s: 30
