# scenarios/predictive_test4.yaml on rendered images: the 320x240 images and corner extraction of
# scenarios/arm_ibvs_test4_images.yaml (docs/vision.md), with the visual predictive controller
# (docs/predictive.md, "On rendered images"), with a wider corner search (below).
kind: arm_ibvs
name: predictive_test4_images
vision: images  # rendered 320x240 images, corners extracted (docs/vision.md)
seed: 1
extraction:
  # The corner tracker's search radius around each corner's last position, 15 px instead of the
  # default 10: at its twist bound the predictive controller moves a point up to 9 px in one
  # frame (Test 4's first frame: 8.9 px), which the default radius does not find
  # (docs/predictive.md, "On rendered images").
  search_radius_px: 15
rendering:
  blur_sigma_px: 0.8
  noise_std_grey: 1.0
description: "Table II Test 4: visual predictive control on the arm (receding horizon, the target kept in view)"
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
    translation_m: [0.238, -0.001, 0.163]
    rpy_deg: [180, 0, 176.3]
initial:  # Table II; solved by PnP, then the IK branch nearest to ik_reference_deg
  pixels: [[107, 210], [16, 206], [26, 133], [114, 137]]
  max_pnp_rms_px: 3
  ik_reference_deg: [-36.2, -6.7, 56.3, 30.9, 61.8, -54.9]
desired:  # Table II; solved by PnP
  pixels: [[291, 212], [203, 229], [187, 154], [276, 136]]
  max_pnp_rms_px: 3
workspace:  # eq 18 around the base origin; radius from the arm's reach
  centre_m: [0, 0, 0]
  radius_max_m: 1.061
  elevation_deg: [0, 90]
  azimuth_deg: [-180, 180]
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
