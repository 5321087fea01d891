# The I4R servoed from its leg edges without joint sensors (Dallej, Andreff, Martinet 2007,
# Section VI-B): start E = (0, 0, -950) mm, theta = 0; goal E = (150, 50, -1000) mm,
# theta = 20 deg. The simulated geometry of docs/i4r.md (the prototype's is unpublished).
# Edge noise up to 0.2 deg; both rods per leg; camera-frame error.
kind: i4r
name: i4r_paper_noise02
description: "Edge noise up to 0.2 deg; both rods per leg; camera-frame error."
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
  rods: both               # both (the default) or one (the paper)
simulation:
  joint_rate_hz: 1000
  camera_rate_hz: 100
  edge_noise_deg: 0.2    # each edge normal rotated by up to this angle, fresh every image
stop:                       # with noise |e| settles on a noise floor (about 0.007 per 0.2 deg, both rods)
  feature_error: 0.02      # converged once |e| stays below this ...
  hold_s: 2.0               # ... for 2 s
  max_time_s: 15            # the run always lasts 15 s (tail statistics)
  run_full_time: true
report:
  tail_s: 5.0               # the convergence tail of Table II: the last 5 s
