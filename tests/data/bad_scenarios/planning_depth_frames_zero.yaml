# expect: depth_estimate.frames: must be between 1 and 1000, got 0
# expect-line: 38
kind: planning
name: planning_test3
description: "Table II Test 3: depth estimate, decoupled IPOPT plan (rotation, translation), execution, AIBVS"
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
    translation_m: [0.306, -0.114, 0.016]
    rpy_deg: [180, 0, -150.0]
initial:  # Table II; solved by PnP, then the IK branch nearest to ik_reference_deg
  pixels: [[137, 99], [178, 99], [179, 136], [138, 137]]
  max_pnp_rms_px: 1
  ik_reference_deg: [19.5, -32.4, 57.3, -17.4, 62.1, 177.5]
desired:  # Table II; solved by PnP
  pixels: [[190, 154], [129, 154], [128, 98], [190, 98]]
  max_pnp_rms_px: 2
workspace:  # eq 18 around the base origin; radius from the arm's reach
  centre_m: [0, 0, 0]
  radius_max_m: 1.061
  elevation_deg: [0, 90]
  azimuth_deg: [-180, 180]
simulation:
  joint_rate_hz: 1000
  camera_fps: 30
depth_estimate:  # stage 1: lateral motion along x_c
  frames: 0
  baseline_m: 0.050
  duration_s: 1.0
planner:  # stage 2 (eqs 13, 21-25)
  mode: decoupled
  model: exact
  profile:
    shape: half_sine
    t_f_s: 21  # 10 s cannot turn theta_z by 179 deg at 0.3 rad/s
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
