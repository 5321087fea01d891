# expect: controller.error: must be one of cdMc, cMo; got 'cdRc'
# expect-line: 39
kind: arm_ibvs
name: bad_arm_ibvs
description: "Table II Test 1: classic point IBVS on the arm (the baseline)"
camera:  # Table I: f = 0.004 m x 110000 px/m = 440 px
  focal_length_m: 0.004
  pixels_per_m: [110000, 110000]
  u0_px: 120.0
  v0_px: 187.0
  width_px: 320
  height_px: 240
arm:
  model: denso_vs6556g
hand_eye:  # eMc: camera on the tool axis, in front of the flange (a choice; the paper gives none)
  translation_m: [0.000, 0.000, 0.060]
target:
  side_m: 0.0373
  pose_in_base:  # bMo = Trans(x, y, z) Rz(yaw) Rx(180 deg), found by the placement search
    translation_m: [0.400, 0.112, 0.000]
    rpy_deg: [180, 0, -49.7]
initial:  # Table II; solved by PnP, then the IK branch nearest to ik_reference_deg
  pixels: [[248, 163], [283, 185], [262, 219], [227, 195]]
  max_pnp_rms_px: 1
  ik_reference_deg: [8.9, -29.8, 54.8, 12.6, 59.6, 17.9]
desired:  # Table II; solved by PnP
  pixels: [[138, 99], [179, 99], [179, 136], [138, 137]]
  max_pnp_rms_px: 1
workspace:  # eq 18 around the base origin; radius from the arm's reach
  centre_m: [0, 0, 0]
  radius_max_m: 1.061
  elevation_deg: [0, 90]
  azimuth_deg: [-180, 180]
simulation:
  joint_rate_hz: 1000
  camera_fps: 30
controller:
  type: pbvs
  error: cdRc
  lambda: 0.5
stop:
  pixel_error_px: 1.0
  max_time_s: 60
