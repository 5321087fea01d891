// vservo/control/pose_controllers.hpp - PBVS (control/pbvs.hpp) and 2 1/2 D servoing from the
// homography of the target's points (control/two_half_d.hpp, geometry/homography.hpp) behind the
// Controller interface (control/controller.hpp), commanding the camera twist of a free camera (or
// of any robot that takes camera twists).
//
// PbvsController. The pose: cMo = bMc^-1 bMo, from the camera pose bMc the robot reports (RobotState::bMc, its
// kinematics; the free camera's simulated pose) and a known pose bMo of the target in the robot's
// base frame b (the simulator's, a calibrated fixture). Frames as in control/pbvs.hpp; metres,
// radians; the output cV = (v, w) in the camera frame, m/s and rad/s. The law runs at each new
// frame (the loop's camera clock) and its twist is held in between (zero-order hold), as the
// point laws. Velocity saturation (control/saturation.hpp) is an explicit step after the law,
// applied when its limits are set. errorNorm() is |e| of the PBVS error (m and rad together, as
// ViSP's |e|).
//
// TwoHalfDPoseController: 2 1/2 D from the same pose (cMo = bMc^-1 bMo) and the target's model
// (its reference point); TwoHalfDController: 2 1/2 D from the homography of the measured points.
#pragma once

#include "vservo/control/controller.hpp"
#include "vservo/control/pbvs.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/control/two_half_d.hpp"
#include "vservo/geometry/homography.hpp"

namespace vservo {

class PbvsController final : public Controller {
 public:
  /// Throws InvalidArgument on bad settings or saturation, or a bMo that is not finite or whose
  /// rotation is not one.
  PbvsController(const PbvsSettings& law, const Pose& bMo, const VelocityLimits& saturation = {});
  /// The goal cdMo (control/pbvs.hpp). Throws InvalidArgument.
  void setDesired(const Pose& cdMo) { law_.setDesired(cdMo); }

  /// The continuous variant of the gain (control/gain.hpp), applied at each frame before the
  /// saturation, its t the loop's clock. Throws InvalidArgument for a bad mu.
  void setSmoothStart(const SmoothStart& s) {
    if (const std::string why = s.validate(); !why.empty()) throw InvalidArgument("smooth start: " + why);
    smooth_ = s;
  }

  std::string_view name() const override { return "pbvs"; }
  CommandKinds produces() const override { return {CommandKind::CameraTwist}; }
  void start(const ControlInput& in) override;
  /// At a frame, the camera twist cV. Returns
  ///   Ok
  ///   InvalidInput  setDesired() was never called, or the robot's camera pose has a rotation
  ///                 that is not one (Pbvs::step)
  ///   NotFinite     no robot state or no camera pose in it (RobotState::has_camera_pose), a NaN
  ///                 or Inf in the pose or in the result
  ///   Singular      the PBVS matrix too ill-conditioned (Pbvs::step)
  ///   FeatureLost   never (Pbvs::step has no image features)
  /// and a zero twist whenever it is not Ok. Between frames: the last frame's twist and status.
  StepStatus update(const ControlInput& in, Command& command) override;
  double errorNorm() const override { return error_norm_; }
  const InverseReport* inverseReport() const override { return &law_.inverseReport(); }

  const Pbvs& law() const { return law_; }
  /// The pose cMo used at the last frame.
  const Pose& cMo() const { return cMo_; }
  const Twist& twist() const { return cV_; }

 private:
  Pbvs law_;
  Pose bMo_;
  VelocityLimits saturation_;
  Pose cMo_ = Pose::Identity();
  Twist cV_ = Twist::Zero();
  StepStatus held_ = StepStatus::Ok;
  double error_norm_ = kNaN;
  SmoothStart smooth_;
  SmoothStartState smooth_state_;
};

/// 2 1/2 D servoing from a pose, as PbvsController: cMo = bMc^-1 bMo from the camera pose the robot
/// reports and the known target pose bMo (base frame b), then TwoHalfD::stepFromPose with the goal
/// cdMo and the reference point oP (target frame, m: the target's model). Output cV (camera frame,
/// m/s and rad/s), held between frames, saturated after the law when limits are set. errorNorm()
/// is |e| of the 2 1/2 D error (x, y, log(Z/Z*), theta u).
class TwoHalfDPoseController final : public Controller {
 public:
  /// Throws InvalidArgument on bad settings or saturation, a bMo, cdMo or oP that is not finite,
  /// a rotation that is not one, or a reference point not in front of the desired camera.
  TwoHalfDPoseController(const TwoHalfDSettings& law, const Pose& bMo, const Pose& cdMo, const Vector3d& oP,
                         const VelocityLimits& saturation = {});

  /// The continuous variant of the gain (control/gain.hpp), applied at each frame before the
  /// saturation, its t the loop's clock. Throws InvalidArgument for a bad mu.
  void setSmoothStart(const SmoothStart& s) {
    if (const std::string why = s.validate(); !why.empty()) throw InvalidArgument("smooth start: " + why);
    smooth_ = s;
  }

  std::string_view name() const override { return "two_half_d_pose"; }
  CommandKinds produces() const override { return {CommandKind::CameraTwist}; }
  void start(const ControlInput& in) override;
  /// At a frame, the camera twist cV. Returns
  ///   Ok
  ///   InvalidInput  the robot's camera pose has a rotation that is not one (TwoHalfD::step)
  ///   NotFinite     no robot state or no camera pose in it, a NaN or Inf in the pose or the result
  ///   FeatureLost   the reference point behind the camera
  ///   Singular      the 2 1/2 D matrix too ill-conditioned
  /// and a zero twist whenever it is not Ok. Between frames: the last frame's twist and status.
  StepStatus update(const ControlInput& in, Command& command) override;
  double errorNorm() const override { return error_norm_; }
  const InverseReport* inverseReport() const override { return &law_.inverseReport(); }

  const TwoHalfD& law() const { return law_; }
  const Pose& cMo() const { return cMo_; }
  const Twist& twist() const { return cV_; }

 private:
  TwoHalfD law_;
  Pose bMo_;
  Pose cdMo_;
  Vector3d oP_;
  VelocityLimits saturation_;
  Pose cMo_ = Pose::Identity();
  Twist cV_ = Twist::Zero();
  StepStatus held_ = StepStatus::Ok;
  double error_norm_ = kNaN;
  SmoothStart smooth_;
  SmoothStartState smooth_state_;
};

/// 2 1/2 D servoing with no model of the target: at each frame the homography of its n >= 4
/// coplanar points (Measurements::xy, normalised) against their desired image, then
/// TwoHalfD::stepFromHomography with the plane's normal n* in the desired camera frame and the
/// reference point `reference` (one of the n). Output cV (camera frame, m/s and rad/s), held
/// between frames, saturated after the law when limits are set. errorNorm() is |e| of the 2 1/2 D
/// error (x, y, log(Z/Z*), theta u).
class TwoHalfDController final : public Controller {
 public:
  /// Throws InvalidArgument on bad settings or saturation, n < 4, a reference not in 0..n-1, or
  /// an n* that is not finite or zero.
  TwoHalfDController(const TwoHalfDSettings& law, Eigen::Index n_points, int reference, const Vector3d& n_star,
                     const VelocityLimits& saturation = {});
  /// The desired image of the n points (2 x n, normalised) and the reference point's desired
  /// depth Z* (m, an estimate). Throws InvalidArgument on a size mismatch, a non-finite value, a
  /// Z* <= 0, or points whose homography cannot be estimated (three collinear).
  void setDesired(const Eigen::Matrix2Xd& xy_star, double Z_star);

  /// The continuous variant of the gain (control/gain.hpp), applied at each frame before the
  /// saturation, its t the loop's clock. Throws InvalidArgument for a bad mu.
  void setSmoothStart(const SmoothStart& s) {
    if (const std::string why = s.validate(); !why.empty()) throw InvalidArgument("smooth start: " + why);
    smooth_ = s;
  }

  std::string_view name() const override { return "two_half_d"; }
  CommandKinds produces() const override { return {CommandKind::CameraTwist}; }
  int pointCount() const override { return static_cast<int>(estimator_.size()); }
  void start(const ControlInput& in) override;
  /// At a frame, the camera twist cV. Returns
  ///   Ok
  ///   InvalidInput  setDesired() was never called, or measurements without n points (a
  ///                 programming error)
  ///   FeatureLost   a point is not Ok, or the depth ratio (H x*)_z <= 0
  ///   NotFinite     a NaN or Inf in the points or in the result
  ///   Singular      no homography (degenerate points) or no rotation from it, or the 2 1/2 D
  ///                 matrix too ill-conditioned
  /// and a zero twist whenever it is not Ok. Between frames: the last frame's twist and status.
  StepStatus update(const ControlInput& in, Command& command) override;
  double errorNorm() const override { return error_norm_; }
  const InverseReport* inverseReport() const override { return &law_.inverseReport(); }

  const TwoHalfD& law() const { return law_; }
  /// The homography of the last frame (x ~ H x*).
  const Matrix3d& homography() const { return H_; }
  const Twist& twist() const { return cV_; }

 private:
  TwoHalfD law_;
  HomographyEstimator estimator_;
  int reference_;
  Vector3d n_star_;
  VelocityLimits saturation_;
  Eigen::Matrix2Xd xy_star_;
  bool has_desired_ = false;
  Matrix3d H_ = Matrix3d::Identity();
  Twist cV_ = Twist::Zero();
  StepStatus held_ = StepStatus::Ok;
  double error_norm_ = kNaN;
  SmoothStart smooth_;
  SmoothStartState smooth_state_;
};

}  // namespace vservo
