# The I4R servoed from its leg edges without joint sensors (Dallej, Andreff, Martinet 2007,
# Section VI-B): start E = (0, 0, -950) mm, theta = 0; goal E = (150, 50, -1000) mm,
# theta = 20 deg. The simulated geometry of docs/i4r.md (the prototype's is unpublished).
# Noise-free; one rod per leg as in the paper; camera-frame error.
kind: i4r
name: i4r_paper_one_rod
description: "Noise-free; one rod per leg as in the paper; camera-frame error."
seed: 1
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
  rods: one               # both (the default) or one (the paper)
simulation:
  joint_rate_hz: 1000
  camera_rate_hz: 100
  edge_noise_deg: 0    # each edge normal rotated by up to this angle, fresh every image
stop:
  feature_error: 1.0e-9     # |e| (unit-less); noise-free runs converge to machine precision
  max_time_s: 30
