// vservo/simulation/free_camera.hpp - a velocity-controlled, free-flying camera.
//
// State: wMc, the camera pose in the world frame w (for the point-IBVS experiments the world is
// the object frame o). Command: cV, the camera twist in its own frame (m/s, rad/s), held constant
// over each step of dt seconds and integrated exactly (wMc <- wMc exp(cV dt)).
#pragma once

#include "vservo/core/types.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/robots/robot.hpp"

namespace vservo {

class FreeFlyingCamera {
 public:
  explicit FreeFlyingCamera(const Pose& wMc) : wMc_(wMc) {}
  const Pose& wMc() const { return wMc_; }
  void step(const Twist& cV, double dt) { wMc_ = integrateBodyTwist(wMc_, cV, dt); }

 private:
  Pose wMc_;
};

/// The free-flying camera as a Robot (robots/robot.hpp): accepts camera twists, one step of dt_s
/// per send(); its state is the camera pose (RobotState::bMc = wMc, base = world) and the twist
/// last sent. A non-finite twist is refused (NotFinite, the camera does not move).
class FreeCameraRobot final : public Robot {
 public:
  /// Throws InvalidArgument if dt_s is not a finite number > 0 or wMc is not finite.
  FreeCameraRobot(const Pose& wMc, double dt_s);
  std::string_view name() const override { return "free_camera"; }
  CommandKinds accepts() const override { return {CommandKind::CameraTwist}; }
  double period_s() const override { return dt_; }
  StepStatus send(const Command& command) override;
  StepStatus state(RobotState& state) override;
  void stop() override { cV_.setZero(); }

  const Pose& wMc() const { return camera_.wMc(); }
  long steps() const { return steps_; }

 private:
  FreeFlyingCamera camera_;
  double dt_;
  Twist cV_ = Twist::Zero();
  long steps_ = 0;
};

}  // namespace vservo
