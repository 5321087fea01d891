// vservo/experiments/i4r.hpp - the I4R seen by a camera fixed to its base, servoed from its leg
// edges (scenario kind i4r), on the servo loop.
//
// Frames: base frame b (robot), camera frame c (cMb: base expressed in the camera frame), pixel
// frame p. Units: SI (m, rad, s) in the API; the scenario file uses mm and deg where the paper
// does (docs/scenarios.md).
//
// The parts (loop/servo_loop.hpp): the TRUE robot is a KinematicI4r (simulation/i4r_robot.hpp)
// driven by joint velocities at the joint rate (1 kHz by default), its pose from the forward
// kinematics. The camera, sampled at camera_rate_hz, is either a RodEdgeCamera (closed-form edges
// from the true geometry, perturbed by the paper's noise: each edge normal rotated about a
// uniformly random axis by an angle uniform in [0, max]; converted to pixel lines with the true
// intrinsics) or, with vision: images, a RenderedRodCamera whose images a RodEdgeExtractor tracks.
// The controller, LegEdgeController (control/leg_edge_controller.hpp), only has its own (possibly
// miscalibrated) model. The desired edges are those of the true robot at the goal (teach by
// showing), without noise.
#pragma once

#include <array>
#include <string>

#include "vservo/control/leg_edge_ibvs.hpp"
#include "vservo/control/stop_rule.hpp"
#include "vservo/experiments/run_result.hpp"
#include "vservo/experiments/vision_mode.hpp"
#include "vservo/vision/edge_tracker.hpp"
#include "vservo/vision/render.hpp"

namespace vservo {

/// Calibration errors: the controller's model is the true one plus these offsets.
struct I4rCalibrationError {
  double l = 0, L = 0, H = 0, R = 0, K = 0, gamma = 0;  ///< m (K: m/rad)
  std::array<Vector3d, 4> motor_points{Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero()};
  /// Motor-axis errors (rotation vectors, rad): pair 0 turns z_p and x0 of legs 1 and 2, pair 1
  /// those of legs 3 and 4 (one rotation per pair: their axes are opposite by design, eq 24).
  std::array<Vector3d, 2> motor_axis_rotation{Vector3d::Zero(), Vector3d::Zero()};
  double fx = 0, fy = 0, u0 = 0, v0 = 0;  ///< px
  Pose camera_pose = Pose::Identity();    ///< model cMb = true cMb * camera_pose
  LegEdgeModel apply(const I4rModel& robot, const CameraIntrinsics& camera, const Pose& cMb) const;
};

/// Immutable description of an I4R leg-edge servoing experiment.
struct I4rTask {
  std::string name;
  I4rModel robot;              ///< the true robot
  CameraIntrinsics camera;     ///< the true camera
  Pose cMb = Pose::Identity(); ///< the true camera pose
  /// How the scenario file gave it (`camera_pose.frame`: "cMb", "bMc"; "default" when absent):
  /// for messages only, cMb above is always the base in the camera frame.
  std::string camera_pose_frame = "default";
  I4rCalibrationError calibration_error;
  LegEdgeSettings controller;
  double max_joint_speed = 0.0;  ///< rad/s, largest |q_dot_i| sent; 0 = none
  SpeedLimitAction speed_limit = SpeedLimitAction::Scale;  ///< above it: scale q_dot, or stop
  I4rPose start, goal;
  double joint_rate_hz = 1000.0;
  double camera_rate_hz = 100.0;
  double edge_noise_max_rad = 0.0;  ///< geometric mode only
  VisionMode vision = VisionMode::Geometric;
  RenderSettings render;            ///< images mode: resolution is the camera's
  MovingEdgeSettings extraction;    ///< images mode
  double min_visible_px = 20.0;  ///< an edge with a shorter visible part is missing
  /// feature_error (default 1e-9) held for hold_s, max_time_s (30), run_full_time.
  StopRule stop = [] {
    StopRule r;
    r.feature_error = 1e-9;
    r.max_time_s = 30.0;
    return r;
  }();
  double tail_s = 2.0;  ///< the convergence tail: the last tail_s seconds of the run
  unsigned long seed = 0;
  std::string validate() const;
  /// Joint steps per camera frame: max(1, round(joint_rate_hz / camera_rate_hz)).
  long cyclesPerFrame() const;
};

RunResult runI4r(const I4rTask& task, const RunControl& control = {});
/// With vision: images, renders the goal image and extracts the edges the controller uses, as
/// runI4r's teach step does: "" when every one is found, else "goal: edge 1 of rod 2 of leg 2
/// could not be found in the goal image ..." (the scenario loader refuses such a file, so that
/// `vservo check` does too). "" for geometric vision.
std::string checkI4rGoalImage(const I4rTask& task);

}  // namespace vservo
