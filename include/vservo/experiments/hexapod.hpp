// vservo/experiments/hexapod.hpp - the Gough-Stewart hexapod seen by a camera fixed to its base,
// servoed from its legs' image edges or, as the baseline, in joint space (scenario kind hexapod),
// on the servo loop.
//
// Frames: base frame b, platform frame p (robots/hexapod.hpp), camera frame c (cMb: the base in the
// camera frame), pixel frame p. Units: SI (m, rad, s) in the API; the scenario file uses mm and deg
// (docs/scenarios.md).
//
// The parts (loop/servo_loop.hpp): the TRUE robot is a KinematicHexapod driven by leg velocities at
// the actuator rate, its platform pose from the forward kinematics; it reports only its leg
// lengths. The camera (HexapodEdgeCamera, sampled at camera_rate_hz) gives the 12 leg edges from
// the true geometry, perturbed by the edge noise model. The controller has only its own model
// (the true one plus calibration_error) and sees only the edges and the reported leg lengths:
//   leg_direction / edge_normal  HexapodController (control/hexapod_leg_ibvs.hpp); the desired
//                                edges are those of the true robot at the goal, noise-free (teach
//                                by showing); its model holds no platform geometry
//   joint_space                  HexapodJointController: q* from the MODEL's inverse kinematics at
//                                the goal pose (the model's platform points included)
// With vision: images the edges come from rendered images through the edge tracker instead.
// The plant's truth (the platform pose) is read only for the reported errors.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "vservo/control/hexapod_leg_ibvs.hpp"
#include "vservo/control/stop_rule.hpp"
#include "vservo/experiments/run_result.hpp"
#include "vservo/experiments/vision_mode.hpp"
#include "vservo/robots/hexapod.hpp"
#include "vservo/vision/edge_tracker.hpp"
#include "vservo/vision/render.hpp"

namespace vservo {

/// Calibration errors: the controller's model is the true one plus these offsets.
struct HexapodCalibrationError {
  std::array<Vector3d, 6> base_points{Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(),
                                      Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero()};  ///< m
  std::array<Vector3d, 6> platform_points{Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(),
                                          Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero()};  ///< m
  double leg_radius = 0.0;                ///< m
  double fx = 0, fy = 0, u0 = 0, v0 = 0;  ///< px
  Pose camera_pose = Pose::Identity();    ///< model cMb = true cMb * camera_pose
  /// The controller's full model of the robot (its platform points are used by joint_space only).
  HexapodModel robotModel(const HexapodModel& robot) const;
  HexapodLawModel lawModel(const HexapodModel& robot, const CameraIntrinsics& camera, const Pose& cMb) const;
};

enum class HexapodControl { LegIbvs, JointSpace };

/// Immutable description of a hexapod servoing experiment.
struct HexapodTask {
  std::string name;
  HexapodModel robot;           ///< the true robot
  CameraIntrinsics camera;      ///< the true camera
  Pose cMb = Pose::Identity();  ///< the true camera pose
  HexapodCalibrationError calibration_error;
  HexapodControl control = HexapodControl::LegIbvs;
  HexapodLawSettings controller;  ///< leg_direction / edge_normal (lambda also for joint_space)
  double max_leg_speed = 0.0;     ///< m/s, largest |q_dot_i| sent; 0: the robot's qdot_max
  SpeedLimitAction speed_limit = SpeedLimitAction::Scale;
  /// > 0: before the run the base joints are calibrated from images of the legs at this many random
  /// reachable poses (robots/hexapod.hpp calibrateBaseJoints; the camera's edge noise applies), and
  /// the law uses the calibrated joints (camera frame) instead of its model's base joints and cMb.
  long calibrate_base_poses = 0;
  /// check warns when sigma_min of the stacked matrix at the start or goal is below this.
  double warn_sigma = 0.0;
  Pose start = HexapodModel::homePose(), goal = HexapodModel::homePose();  ///< bMp
  double joint_rate_hz = 1000.0;
  double camera_rate_hz = 100.0;
  double edge_noise_max_rad = 0.0;  ///< geometric mode only
  double min_visible_px = 20.0;
  /// images: the camera renders the legs and the plate (simulation/hexapod_images.hpp) and a
  /// HexapodEdgeExtractor tracks the 12 edges (vision/hexapod_edge_extractor.hpp), initialised at
  /// the pose the model's forward kinematics gives for the reported leg lengths.
  VisionMode vision = VisionMode::Geometric;
  RenderSettings render;          ///< images: resolution is the camera's
  MovingEdgeSettings extraction;  ///< images
  StopRule stop = [] {
    StopRule r;
    r.feature_error = 1e-9;
    r.max_time_s = 30.0;
    return r;
  }();
  double tail_s = 2.0;  ///< the convergence tail: the last tail_s seconds of the run
  unsigned long seed = 0;
  std::string validate() const;
  long cyclesPerFrame() const;
  /// max_leg_speed, or the robot's qdot_max when 0.
  double legSpeedLimit() const { return max_leg_speed > 0.0 ? max_leg_speed : robot.qdot_max; }
};

/// The hidden robot's measure at one pose: sigma_min and condition of the stacked matrix N of the
/// law in `settings` with exact edges and exact leg lengths (the truth: for check and the
/// singularity search). status: Ok (sigma_min and condition measured, also below min_sigma),
/// FeatureLost (an edge is not visible there), or the law's InvalidInput, NotFinite, Singular
/// (a leg's two edges coincide).
struct HexapodConditioning {
  StepStatus status = StepStatus::Ok;
  double sigma_min = kNaN, condition = kNaN;
};
/// Returns the struct above; its status is Ok, FeatureLost, InvalidInput, NotFinite or Singular.
HexapodConditioning hexapodConditioning(const HexapodModel& robot, const CameraIntrinsics& camera, const Pose& cMb,
                                        const HexapodLawSettings& settings, const Pose& bMp, double min_visible_px);

/// The search for the hidden robot's singularities over the workspace: for every choice of 3 to 6
/// observed legs (42 choices), the smallest sigma_min of the stacked matrix (the law of
/// task.controller with those legs, at convergence: e = 0) over `samples` random reachable poses
/// with every edge visible (translation within translation_m of the robot's home on each axis,
/// rotation vector within rotation_rad per axis), then refined by a pattern search from the best
/// sample. A refined sigma_min of 0 (to rounding) is a singular configuration inside the
/// workspace. Deterministic for a seed.
struct HiddenRobotSearchSettings {
  long samples = 3000;
  unsigned long seed = 1;
  Vector3d translation_m = Vector3d(0.15, 0.15, 0.15);
  Vector3d rotation_rad = Vector3d(0.4, 0.4, 0.6);
  int refine_iterations = 400;
};
struct HiddenRobotSearchResult {
  std::array<bool, 6> legs{};
  double sampled_min_sigma = kNaN;  ///< over the samples
  double min_sigma = kNaN;          ///< after refinement
  Pose bMp = Pose::Identity();      ///< where min_sigma is
  double condition = kNaN;          ///< there
};
/// Throws InvalidArgument when the task does not validate or settings are out of range.
std::vector<HiddenRobotSearchResult> searchHiddenRobotSingularities(const HexapodTask& task,
                                                                     const HiddenRobotSearchSettings& settings = {});

/// Camera placement by control-based design: for every candidate camera position (base frame, a
/// grid inside the base joints' circle and below the platform: x, y in {-0.2, 0, 0.2} m, z from
/// -0.4 to 0.3 m by 0.1 m) looking at the platform's home position, the smallest sigma_min of the
/// task's law (all its observed legs) over `samples` random reachable poses around home (the box
/// of HiddenRobotSearchSettings), and whether every leg stayed visible over 3 min_visible_px at
/// every sample (a margin for image trackers; a candidate below it is not eligible). Sorted: eligible first, largest
/// workspace sigma_min first. Legs hiding each other are not modelled: inside the legs' cone the
/// camera sees them side by side.
struct CameraPlacement {
  Pose cMb = Pose::Identity();
  Vector3d position_b_m = Vector3d::Zero();
  bool every_edge_visible = true;
  double min_sigma = kNaN;     ///< over the samples (NaN when not eligible)
  double min_visible_px = kNaN;  ///< the least visible leg over the samples
};
std::vector<CameraPlacement> searchCameraPlacement(const HexapodTask& task, long samples = 300,
                                                   unsigned long seed = 1);

RunResult runHexapod(const HexapodTask& task, const RunControl& control = {});

}  // namespace vservo
