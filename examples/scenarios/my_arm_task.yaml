# docs/scenarios.md, "Worked example: your own arm task from a camera pose" (the block there is
# checked against this file by CTest docs_excerpts; tests/test_cli.cpp checks and runs it).
kind: arm_ibvs
name: my_arm_task
camera: {fx_px: 800, fy_px: 800, u0_px: 320, v0_px: 240, width_px: 640, height_px: 480}
hand_eye:                       # eMc: the camera 0.1 m along the flange's z axis
  translation_m: [0, 0, 0.1]
target:
  side_m: 0.04
  pose_in_base:                 # bMo: on the table, its z axis pointing down into it
    translation_m: [0.45, 0, 0]
    rpy_deg: [180, 0, 0]
initial:
  pose:                         # cMo: the target 0.4 m ahead, turned 30 deg in the image
    translation_m: [0.02, -0.01, 0.4]
    rpy_deg: [5, -5, 30]
desired:
  pose:                         # cdMo: centred, 0.3 m ahead, square to the image
    translation_m: [0, 0, 0.3]
controller:
  lambda: 0.5
