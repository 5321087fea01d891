# A constructed case of the hidden robot's trap (Briot, Martinet, Rosenzveig 2015): with legs 1, 3
# and 5 observed, the goal's three leg directions are also those of a second platform pose, 31 deg
# of tilt away and reachable (found by rebuilding the pose from the goal's three lines from many
# guesses, docs/hexapod.md). Started near that pose the law drives the leg errors to zero there:
# the image error converges, the platform does not. The run detects it: the actuators report
# leg lengths up to 145 mm from those taught at the goal (hidden_robot.wrong_pose_detected, and
# the message says so).
kind: hexapod
name: hexapod_three_legs_wrong_mode
description: "Three observed legs; the leg errors vanish at a wrong platform pose, detected from the actuators."
seed: 1
camera:
  fx_px: 500
  fy_px: 500
  u0_px: 512
  v0_px: 384
  width_px: 1024
  height_px: 768
camera_pose:                # the placement chosen by vservo check --camera-placement (docs/hexapod.md)
  frame: bMc
  translation_mm: [-200, 200, 100]
  thetau_deg: [13.5646, 13.9698, -1.6699]   # looking at the platform's home position (0, 0, 900) mm
start:
  translation_mm: [-40, -30, 950]
  thetau_deg: [-13, -18, 19]
goal:
  translation_mm: [-34.1961, -17.8766, 937.136]
  thetau_deg: [-13.3817, 10.6646, 19.9923]
controller:
  type: leg_direction
  lambda: 1.0
  legs: [1, 3, 5]
stop:
  feature_error: 1.0e-9
  max_time_s: 30
