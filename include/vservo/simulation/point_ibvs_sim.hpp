// vservo/simulation/point_ibvs_sim.hpp - classic point IBVS of a free-flying camera.
//
// Frames: object frame o (the world of this simulation; the target points oP are fixed in it),
// camera frame c. cMo is the object pose in the camera frame; the camera pose in the world is
// oMc = cMo^-1. The camera is velocity controlled (twist cV in its own frame) and stepped at a
// fixed dt with exact SE(3) integration.
#pragma once

#include <atomic>
#include <string>

#include <nlohmann/json.hpp>

#include "vservo/control/ibvs.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/control/stop_rule.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/io/trajectory_log.hpp"
#include "vservo/simulation/run_control.hpp"

namespace vservo {

/// Which depth the interaction matrix uses at the current features.
enum class DepthSource {
  True,      ///< the simulated true depth of each point (exact interaction matrix)
  Desired,   ///< the desired depth Z* of each point
  Constant,  ///< one constant depth for every point
};

/// Immutable description of a point-IBVS experiment.
struct PointIbvsTask {
  std::string name;
  CameraIntrinsics camera;
  Eigen::Matrix3Xd oP;       ///< target points, object frame, metres (3 x n)
  Pose cMo;                  ///< initial object pose in the camera frame
  Pose cdMo;                 ///< desired object pose in the camera frame
  PointIbvsSettings controller;
  VelocityLimits saturation;  ///< applied after the control law (0 = off)
  DepthSource depth = DepthSource::True;
  double constant_depth_m = 1.0;
  double dt_s = 0.01;
  StopRule stop;
  double pixel_noise_px = 0.0;  ///< std of Gaussian noise added to measured pixels
  unsigned long seed = 0;

  /// Empty when valid, otherwise "field: reason" (e.g. a point behind the camera at the start).
  std::string validate() const;
};

/// Runs the task to its stop rule. Never throws for in-loop faults (they end the run with a
/// status); throws InvalidArgument if the task does not validate.
RunResult runPointIbvs(const PointIbvsTask& task, const RunControl& control = {});

}  // namespace vservo
