# expect: camera_pose: no rod is visible from this camera at the start (the camera is at (0, 0, 0) mm in the base frame, looking along (0, 0, 1); camera_pose is cMb, the base in the camera frame, unless it says frame: bMc)
# expect-line: 13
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
  rpy_deg: [0, 0, 0]
start:
  E_mm: [0, 0, -950]
  theta_deg: 0
goal:
  E_mm: [0, 0, -950]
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
