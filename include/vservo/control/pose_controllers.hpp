// vservo/control/pose_controllers.hpp - PBVS (control/pbvs.hpp) behind the Controller interface
// (control/controller.hpp), commanding the camera twist of a free camera (or of any robot that
// takes camera twists).
//
// The pose: cMo = bMc^-1 bMo, from the camera pose bMc the robot reports (RobotState::bMc, its
// kinematics; the free camera's simulated pose) and a known pose bMo of the target in the robot's
// base frame b (the simulator's, a calibrated fixture). Frames as in control/pbvs.hpp; metres,
// radians; the output cV = (v, w) in the camera frame, m/s and rad/s. The law runs at each new
// frame (the loop's camera clock) and its twist is held in between (zero-order hold), as the
// point laws. Velocity saturation (control/saturation.hpp) is an explicit step after the law,
// applied when its limits are set. errorNorm() is |e| of the PBVS error (m and rad together, as
// ViSP's |e|).
#pragma once

#include "vservo/control/controller.hpp"
#include "vservo/control/pbvs.hpp"
#include "vservo/control/saturation.hpp"

namespace vservo {

class PbvsController final : public Controller {
 public:
  /// Throws InvalidArgument on bad settings or saturation, or a bMo that is not finite or whose
  /// rotation is not one.
  PbvsController(const PbvsSettings& law, const Pose& bMo, const VelocityLimits& saturation = {});
  /// The goal cdMo (control/pbvs.hpp). Throws InvalidArgument.
  void setDesired(const Pose& cdMo) { law_.setDesired(cdMo); }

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
};

}  // namespace vservo
