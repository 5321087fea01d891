// vservo/experiments/point_ibvs.hpp - classic point IBVS of a free-flying camera (scenario kind
// ibvs) on the servo loop.
//
// Frames: object frame o (the world of this experiment; the target points oP are fixed in it),
// camera frame c. cMo is the object pose in the camera frame; the camera pose in the world is
// oMc = cMo^-1. The parts (loop/servo_loop.hpp): FreeCameraRobot (simulation/free_camera.hpp)
// stepped at dt_s with exact SE(3) integration, a PointCamera (simulation/point_camera.hpp) taking
// a frame every step (true projection, optional pixel noise, true depths), PointIbvsController
// (control/point_controllers.hpp: cV = -lambda L^+ (s - s*), then saturation), the stop rule
// (control/stop_rule.hpp: stop.feature_error on |s - s*| of the normalised points).
// Units: SI (m, rad, s); pixels where named _px.
#pragma once

#include <string>

#include "vservo/control/ibvs.hpp"
#include "vservo/control/pbvs.hpp"
#include "vservo/control/task_controller.hpp"
#include "vservo/control/two_half_d.hpp"
#include "vservo/control/point_depth.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/control/stop_rule.hpp"
#include "vservo/experiments/run_result.hpp"
#include "vservo/geometry/camera.hpp"

namespace vservo {

/// The law that drives the free camera (controller.type).
enum class FreeCameraLaw { Ibvs, Pbvs, TwoHalfD, Task };

constexpr std::string_view toString(FreeCameraLaw l) {
  switch (l) {
    case FreeCameraLaw::Ibvs: return "ibvs";
    case FreeCameraLaw::Pbvs: return "pbvs";
    case FreeCameraLaw::TwoHalfD: return "2.5d";
    case FreeCameraLaw::Task: return "task";
  }
  return "ibvs";
}

/// Immutable description of a point-IBVS experiment.
struct PointIbvsTask {
  std::string name;
  CameraIntrinsics camera;
  Eigen::Matrix3Xd oP;       ///< target points, object frame, metres (3 x n)
  Pose cMo;                  ///< initial object pose in the camera frame
  Pose cdMo;                 ///< desired object pose in the camera frame
  FreeCameraLaw law = FreeCameraLaw::Ibvs;
  PointIbvsSettings controller;  ///< law Ibvs
  PbvsSettings pbvs;             ///< law Pbvs (error, gain, interaction, inverse)
  TwoHalfDSettings two_half_d;   ///< law TwoHalfD (gain, interaction, inverse)
  TwoHalfDSource two_half_d_source = TwoHalfDSource::Homography;
  int reference_point = 0;       ///< law TwoHalfD: the reference point, 0-based index into oP
  /// law Task: the gain, interaction and inverse (its features are task_features' kinds) and the
  /// features with the points they read (control/task_controller.hpp).
  TaskSettings task;
  std::vector<TaskControllerFeature> task_features;
  /// The continuous variant of the gain (controller.mu; control/gain.hpp): every law.
  SmoothStart smooth_start;
  VelocityLimits saturation;  ///< applied after the control law (0 = off)
  DepthSource depth = DepthSource::Measured;  ///< Measured: the simulated true depth
  double constant_depth_m = 1.0;
  double dt_s = 0.01;
  /// feature_error (default 1e-8), max_iterations (10000), divergence_error (1e3), max_depth_m (1e3).
  StopRule stop = [] {
    StopRule r;
    r.feature_error = 1e-8;
    r.max_iterations = 10000;
    r.divergence_error = 1e3;
    r.max_depth_m = 1e3;
    return r;
  }();
  double pixel_noise_px = 0.0;  ///< std of Gaussian noise added to measured pixels
  unsigned long seed = 0;

  /// The largest gain of the law (1/s): lambda, or lambda_0 of an adaptive gain.
  double largestGain() const;

  /// Empty when valid, otherwise "field: reason" (e.g. a point behind the camera at the start;
  /// for 2 1/2 D from the homography, fewer than 4 points or points that are not coplanar).
  std::string validate() const;
};

/// Runs the task to its stop rule. Never throws for in-loop faults (they end the run with a
/// status); throws InvalidArgument if the task does not validate.
RunResult runPointIbvs(const PointIbvsTask& task, const RunControl& control = {});

}  // namespace vservo
