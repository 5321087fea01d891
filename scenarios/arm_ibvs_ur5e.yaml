# Keshmiri & Xie, Table II, Test 1's pixels (the DENSO's arm_ibvs_test1.yaml) with the arm a UR5e
# read from scenarios/arms/ur5e.urdf: the camera poses in the target frame are Test 1's, the
# target is placed where the UR5e reaches both camera poses (checked with `vservo check`). The
# workspace is the default one from the arm's reach bound (docs/arms.md).
kind: arm_ibvs
name: arm_ibvs_ur5e
description: "Table II Test 1's images on a UR5e loaded from its URDF: classic point IBVS"
camera:  # Table I: f = 0.004 m x 110000 px/m = 440 px
  focal_length_m: 0.004
  pixels_per_m: [110000, 110000]
  u0_px: 120.0
  v0_px: 187.0
  width_px: 320
  height_px: 240
arm:  # the UR5e from its URDF (paths relative to this file; docs/arms.md)
  urdf: arms/ur5e.urdf
  base_link: base_link
  tip_link: flange
hand_eye:  # eMc: camera on the tool axis, in front of the flange (a choice; the paper gives none)
  translation_m: [0.000, 0.000, 0.060]
target:
  side_m: 0.0373
  pose_in_base:  # bMo = Trans(x, y, z) Rz(yaw) Rx(180 deg): the DENSO test 1 placement, reachable by the UR5e too
    translation_m: [0.400, 0.112, 0.000]
    rpy_deg: [180, 0, -49.7]
initial:  # Table II; solved by PnP, then the numerical IK's solution with the most clearance
  pixels: [[248, 163], [283, 185], [262, 219], [227, 195]]
  max_pnp_rms_px: 1
desired:  # Table II; solved by PnP
  pixels: [[138, 99], [179, 99], [179, 136], [138, 137]]
  max_pnp_rms_px: 1
simulation:
  joint_rate_hz: 1000
  camera_fps: 30
controller:
  type: ibvs
  lambda: 0.5
  interaction: current
  depth: true
  saturation:  # the planner's bounds (eq 23), the whole twist scaled
    linear_m_s: 0.1
    angular_rad_s: 0.3
stop:
  pixel_error_px: 1.0
  max_time_s: 60
