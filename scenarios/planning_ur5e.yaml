# Keshmiri & Xie, Table II, Test 1 with the planned method (the DENSO's planning_test1.yaml) on a
# UR5e read from scenarios/arms/ur5e.urdf; the same target placement, reachable by the UR5e
# (`vservo check`); the default workspace from the arm's reach bound (docs/arms.md).
kind: planning
name: planning_ur5e
description: "Table II Test 1's images on a UR5e loaded from its URDF: the planned method"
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
initial:  # Table II; solved by PnP, then the numerical IK solution with the most clearance
  pixels: [[248, 163], [283, 185], [262, 219], [227, 195]]
  max_pnp_rms_px: 1
desired:  # Table II; solved by PnP
  pixels: [[138, 99], [179, 99], [179, 136], [138, 137]]
  max_pnp_rms_px: 1
simulation:
  joint_rate_hz: 1000
  camera_fps: 30
depth_estimate:  # stage 1: lateral motion along x_c
  baseline_m: 0.100
  duration_s: 1.0
planner:  # stage 2 (eqs 13, 21-25)
  mode: decoupled
  model: exact
  profile:
    shape: half_sine
    t_f_s: 10
  max_twist: [0.1, 0.1, 0.1, 0.1, 0.1, 0.3]  # eq 23, m/s and rad/s
  samples_per_stage: 40
  joint_margin_deg: 2  # room for the open-loop execution's drift
  constraints:
    joint_limits: true
    workspace: true
aibvs:  # stage 4
  kp: 1.0
  depth: estimated
  max_time_s: 30
stop:
  pixel_error_px: 1.0
  max_time_s: 120
