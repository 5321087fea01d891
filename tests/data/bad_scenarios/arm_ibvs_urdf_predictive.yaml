# expect: controller.type: predictive: the predictive controller needs a DH arm with its closed-form IK
# expect-line: 34
kind: arm_ibvs
name: predictive_test1
description: "Table II Test 1: visual predictive control on the arm (receding horizon, the target kept in view)"
camera:  # Table I: f = 0.004 m x 110000 px/m = 440 px
  focal_length_m: 0.004
  pixels_per_m: [110000, 110000]
  u0_px: 120.0
  v0_px: 187.0
  width_px: 320
  height_px: 240
arm:
  urdf: ../../../scenarios/arms/ur5e.urdf
  base_link: base_link
  tip_link: flange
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
desired:  # Table II; solved by PnP
  pixels: [[138, 99], [179, 99], [179, 136], [138, 137]]
  max_pnp_rms_px: 1
simulation:
  joint_rate_hz: 1000
  camera_fps: 30
controller:  # docs/predictive.md
  type: predictive
  depth: true           # the simulated true depths (estimated: the planned method's stage 1)
  horizon_s: 2.0
  samples: 20
  blocks: 1
  point_weight: 10      # the normalised point error besides the six features (docs/predictive.md: Test 3)
  max_twist: [0.1, 0.1, 0.1, 0.1, 0.1, 0.3]  # the planner's bounds (eq 23)
  constraints:
    visibility: {mode: hard, margin_px: 10}
    joint_limits: {mode: hard, margin_deg: 2}
    joint_speeds: {mode: soft, fraction: 1.0, penalty: 100}
    workspace: {mode: hard, margin_m: 0.01}
stop:
  pixel_error_px: 1.0
  max_time_s: 60
