# expect: missing required field 'tip_link'
# expect-line: 13
kind: arm_ibvs
name: bad_arm_ibvs
camera:
  focal_length_m: 0.004
  pixels_per_m: [110000, 110000]
  u0_px: 120.0
  v0_px: 187.0
  width_px: 320
  height_px: 240
arm:
  urdf: ../../../scenarios/arms/ur5e.urdf
  base_link: base_link
hand_eye:
  translation_m: [0.000, 0.000, 0.060]
target:
  side_m: 0.0373
  pose_in_base:
    translation_m: [0.400, 0.112, 0.000]
    rpy_deg: [180, 0, -49.7]
initial:
  joints_deg: [0, -90, 90, -90, -90, 0]
desired:
  pixels: [[138, 99], [179, 99], [179, 136], [138, 137]]
  max_pnp_rms_px: 1
workspace:
  centre_m: [0, 0, 0]
  radius_max_m: 1.061
  elevation_deg: [0, 90]
  azimuth_deg: [-180, 180]
simulation:
  joint_rate_hz: 1000
  camera_fps: 30
controller:
  lambda: 0.5
  interaction: current
  saturation:
    linear_m_s: 0.1
    angular_rad_s: 0.3
stop:
  pixel_error_px: 1.0
  max_time_s: 60
