#include "vservo/simulation/free_camera.hpp"

#include <cmath>

#include "vservo/core/error.hpp"

namespace vservo {

FreeCameraRobot::FreeCameraRobot(const Pose& bMc, double dt_s) : camera_(bMc), dt_(dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) throw InvalidArgument("FreeCameraRobot: dt_s must be a finite number > 0");
  if (!bMc.matrix().allFinite()) throw InvalidArgument("FreeCameraRobot: bMc must be finite");
}

StepStatus FreeCameraRobot::send(const Command& command) {
  if (command.kind != CommandKind::CameraTwist || command.value.size() != 6) return StepStatus::InvalidInput;
  if (!command.allFinite()) {
    cV_.setZero();
    return StepStatus::NotFinite;
  }
  cV_ = command.twist();
  camera_.step(cV_, dt_);
  ++steps_;
  return StepStatus::Ok;
}

StepStatus FreeCameraRobot::state(RobotState& s) {
  s.time_s = static_cast<double>(steps_) * dt_;
  s.has_camera_pose = true;
  s.bMc = camera_.bMc();
  s.has_camera_twist = true;
  s.cV = cV_;
  return StepStatus::Ok;
}

}  // namespace vservo
