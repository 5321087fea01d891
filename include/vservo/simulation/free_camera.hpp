// vservo/simulation/free_camera.hpp - a velocity-controlled, free-flying camera.
//
// State: bMc, the camera pose in the robot's base frame b, which for a free camera is the world
// (for the point-IBVS experiments the world is the object frame o, so bMc = oMc = cMo^-1). The
// name is the one every Robot reports (RobotState::bMc), so a free camera and an arm read alike.
// Command: cV, the camera twist in its own frame (m/s, rad/s), held constant over each step of dt
// seconds and integrated exactly (bMc <- bMc exp(cV dt)).
#pragma once

#include "vservo/core/types.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/robots/robot.hpp"

namespace vservo {

class FreeFlyingCamera {
 public:
  explicit FreeFlyingCamera(const Pose& bMc) : bMc_(bMc) {}
  const Pose& bMc() const { return bMc_; }
  void step(const Twist& cV, double dt) { bMc_ = integrateBodyTwist(bMc_, cV, dt); }

 private:
  Pose bMc_;
};

/// The free-flying camera as a Robot (robots/robot.hpp): accepts camera twists, one step of dt_s
/// per send(); its state is the camera pose (RobotState::bMc, base = world) and the twist
/// last sent. A non-finite twist is refused (NotFinite, the camera does not move).
class FreeCameraRobot final : public Robot {
 public:
  /// Throws InvalidArgument if dt_s is not a finite number > 0 or bMc is not finite.
  FreeCameraRobot(const Pose& bMc, double dt_s);
  std::string_view name() const override { return "free_camera"; }
  CommandKinds accepts() const override { return {CommandKind::CameraTwist}; }
  double period_s() const override { return dt_; }
  StepStatus send(const Command& command) override;
  StepStatus state(RobotState& state) override;
  void stop() override { cV_.setZero(); }

  const Pose& bMc() const { return camera_.bMc(); }
  long steps() const { return steps_; }

 private:
  FreeFlyingCamera camera_;
  double dt_;
  Twist cV_ = Twist::Zero();
  long steps_ = 0;
};

}  // namespace vservo
