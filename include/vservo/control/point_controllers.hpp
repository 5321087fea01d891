// vservo/control/point_controllers.hpp - the point-feature laws behind the Controller interface
// (control/controller.hpp): classic IBVS (control/ibvs.hpp) commanding the camera twist, and
// acceleration IBVS (control/aibvs.hpp) commanding the camera acceleration.
//
// Input: the normalised, undistorted points Measurements::xy (camera frame c; the extractor
// normalised them with the controller's camera model) and their statuses; the depths from a
// PointDepth rule (control/point_depth.hpp); for AIBVS also the camera twist cV the robot reports
// (RobotState::cV). Output: cV (m/s, rad/s) or cA (m/s^2, rad/s^2) in the camera frame.
// At a frame: a point that is not Ok gives FeatureLost, a NaN gives NotFinite, then the law's own
// statuses; the command is zero whenever the status is not Ok. Between frames the last command is
// held (zero-order hold). Velocity saturation (control/saturation.hpp) is an explicit step after
// classic IBVS, applied when its limits are set. errorNorm() is |s - s*| over the normalised
// points, summed point by point.
#pragma once

#include <optional>

#include "vservo/control/aibvs.hpp"
#include "vservo/control/controller.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/control/point_depth.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

class PointIbvsController final : public Controller {
 public:
  /// Preallocates for n points. Throws InvalidArgument on bad settings.
  PointIbvsController(const PointIbvsSettings& law, Eigen::Index n_points, const PointDepthSettings& depth = {},
                      const VelocityLimits& saturation = {});
  /// Desired normalised points (2 x n) and their depths Z* (n, m). Throws InvalidArgument.
  void setDesired(const Eigen::Matrix2Xd& xy_star, const Eigen::VectorXd& Z_star);
  /// Replaces the depth rule (not owned; null: back to the settings' rule).
  void setDepth(PointDepth* depth) { depth_ = depth ? depth : &standard_depth_; }
  /// The continuous variant of the gain (control/gain.hpp), applied at each frame before the
  /// saturation, its t the loop's clock. Throws InvalidArgument for a bad mu.
  void setSmoothStart(const SmoothStart& s) {
    if (const std::string why = s.validate(); !why.empty()) throw InvalidArgument("smooth start: " + why);
    smooth_ = s;
  }

  std::string_view name() const override { return "point_ibvs"; }
  CommandKinds produces() const override { return {CommandKind::CameraTwist}; }
  int pointCount() const override { return static_cast<int>(law_.size()); }
  void start(const ControlInput& in) override;
  /// At a frame, the camera twist cV. Returns
  ///   Ok
  ///   InvalidInput  setDesired() was never called, or measurements without n points (a
  ///                 programming error)
  ///   FeatureLost   a point is not Ok, or its depth is <= 0 (behind the camera)
  ///   NotFinite     a NaN or Inf in the points, the depths or the result, or no depth (the
  ///                 BasePoints rule without the robot's camera pose)
  ///   Singular      L rank deficient or too ill-conditioned (PointIbvs::step)
  /// and a zero twist whenever it is not Ok. Between frames: the last frame's twist and status.
  StepStatus update(const ControlInput& in, Command& command) override;
  double errorNorm() const override { return error_norm_; }
  const InverseReport* inverseReport() const override { return &law_.inverseReport(); }

  const PointIbvs& law() const { return law_; }
  /// Depths used at the last frame (m).
  const Eigen::VectorXd& depths() const { return Z_; }
  /// Saturation scale applied at the last frame (1: none).
  double saturationScale() const { return saturation_scale_; }
  /// The twist computed at the last frame (after saturation; zero when the step failed), before
  /// any stop decision of the loop.
  const Twist& twist() const { return cV_; }

 private:
  PointIbvs law_;
  VelocityLimits saturation_;
  StandardPointDepth standard_depth_;
  PointDepth* depth_;
  Eigen::Matrix2Xd xy_;
  Eigen::VectorXd Z_;
  Twist cV_ = Twist::Zero();
  StepStatus held_ = StepStatus::Ok;
  double error_norm_ = kNaN;
  double saturation_scale_ = 1.0;
  SmoothStart smooth_;
  SmoothStartState smooth_state_;
};

class AibvsController final : public Controller {
 public:
  AibvsController(const AibvsSettings& law, Eigen::Index n_points, const PointDepthSettings& depth = {});
  /// Desired normalised points (2 x n). Throws InvalidArgument.
  void setDesired(const Eigen::Matrix2Xd& xy_star);
  void setDepth(PointDepth* depth) { depth_ = depth ? depth : &standard_depth_; }

  std::string_view name() const override { return "aibvs"; }
  CommandKinds produces() const override { return {CommandKind::CameraAcceleration}; }
  int pointCount() const override { return static_cast<int>(law_.size()); }
  void start(const ControlInput& in) override;
  /// At a frame, the camera acceleration cA; needs the robot's camera twist
  /// (RobotState::has_camera_twist). Returns
  ///   Ok
  ///   InvalidInput  setDesired() was never called, or measurements without n points (a
  ///                 programming error)
  ///   FeatureLost   a point is not Ok, or its depth is <= 0 (behind the camera)
  ///   NotFinite     no camera twist from the robot, no depth (the BasePoints rule without the
  ///                 robot's camera pose), or a NaN or Inf in the points, depths, twist or result
  ///   Singular      L rank deficient or too ill-conditioned (PointAibvs::step)
  /// and a zero acceleration whenever it is not Ok. Between frames: Ok and the last frame's cA.
  StepStatus update(const ControlInput& in, Command& command) override;
  double errorNorm() const override { return error_norm_; }
  const InverseReport* inverseReport() const override { return &law_.inverseReport(); }

  const PointAibvs& law() const { return law_; }
  const Eigen::VectorXd& depths() const { return Z_; }
  /// The camera twist the last frame's law used (from the robot's state).
  const Twist& twistUsed() const { return cV_; }

 private:
  PointAibvs law_;
  StandardPointDepth standard_depth_;
  PointDepth* depth_;
  Eigen::Matrix2Xd xy_;
  Eigen::VectorXd Z_;
  Twist cV_ = Twist::Zero();
  Twist cA_ = Twist::Zero();
  double error_norm_ = kNaN;
};

}  // namespace vservo
