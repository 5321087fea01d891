# expect: camera: expected a mapping of fields, got 'pinhole'
# expect-line: 5
kind: ibvs
name: bad_ibvs
camera: pinhole
target:
  points_m:
    - [-0.1, -0.1, 0.0]
    - [ 0.1, -0.1, 0.0]
    - [ 0.1,  0.1, 0.0]
    - [-0.1,  0.1, 0.0]
initial_pose:
  translation_m: [0.05, -0.05, 1.0]
  rpy_deg: [10, -10, 30]
desired_pose:
  translation_m: [0.0, 0.0, 0.75]
controller:
  lambda: 1.0
  interaction: current
simulation:
  dt_s: 0.01
stop:
  max_iterations: 3000
