// vservo/simulation/i4r_sim.hpp - the I4R seen by a camera fixed to its base, servoed from its
// leg edges.
//
// Frames: base frame b (robot), camera frame c (cMb: base expressed in the camera frame), pixel
// frame p. Units: SI (m, rad, s) in the API; the scenario file uses mm and deg where the paper
// does (see docs/scenarios.md).
//
// The TRUE robot (I4rTask::robot, camera, cMb) is driven by joint velocities integrated at the
// joint rate (1 kHz by default); its pose follows from the forward kinematics (Newton, warm
// started). The camera is sampled at its own rate; at each sample the edges of the rods are
// computed in closed form from the true geometry, perturbed by the paper's noise model (each
// edge normal rotated about a uniformly random axis by an angle uniform in [0, max]), converted
// to pixel lines with the true intrinsics and handed to the controller, which only has its own
// (possibly miscalibrated) model. The desired edges are those of the true robot at the goal
// (teach by showing), without noise.
#pragma once

#include <random>
#include <string>

#include "vservo/control/leg_edge_ibvs.hpp"
#include "vservo/simulation/run_control.hpp"
#include "vservo/vision/edge_tracker.hpp"
#include "vservo/vision/render.hpp"

namespace vservo {

/// The image of one rod: its two edges and the part of it that lies in the image.
struct RodImage {
  bool exists = false;            ///< false when the optical centre is within R of the axis
  Vector3d n[2];                  ///< camera-frame edge normals (convention of cylinder_edge.hpp)
  Vector3d p[2];                  ///< pixel-frame lines
  Vector2d a_px = Vector2d::Zero();  ///< visible part of the projected axis, A end (px)
  Vector2d b_px = Vector2d::Zero();  ///< visible part of the projected axis, B end (px)
  double visible_px = 0.0;        ///< length of the visible part (px)
  double visible_fraction = 0.0;  ///< visible length / projected length
};

/// Closed-form image of rod j of leg i of the robot at (q, pose) seen with (camera, cMb).
RodImage imageRod(const I4rModel& robot, const CameraIntrinsics& camera, const Pose& cMb, int leg,
                  int rodj, double q, const I4rPose& pose);

/// The paper's edge noise: rotates n about a random axis by an angle uniform in [0, max_rad].
Vector3d perturbEdgeNormal(const Vector3d& n, double max_rad, std::mt19937_64& rng);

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

struct I4rStopRule {
  double feature_error = 1e-9;  ///< |e| below this ...
  double hold_s = 0.0;          ///< ... continuously for this long: converged
  double max_time_s = 30.0;     ///< max_iterations after this simulated time
  bool run_full_time = false;   ///< keep running to max_time_s after convergence (tail statistics)
};

/// Immutable description of an I4R leg-edge servoing experiment.
struct I4rTask {
  std::string name;
  I4rModel robot;              ///< the true robot
  CameraIntrinsics camera;     ///< the true camera
  Pose cMb = Pose::Identity(); ///< the true camera pose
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
  I4rStopRule stop;
  double tail_s = 2.0;  ///< the convergence tail: the last tail_s seconds of the run
  unsigned long seed = 0;
  std::string validate() const;
};

RunResult runI4r(const I4rTask& task, const RunControl& control = {});

}  // namespace vservo
