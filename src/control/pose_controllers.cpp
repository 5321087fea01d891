#include "vservo/control/pose_controllers.hpp"

#include "vservo/core/error.hpp"

namespace vservo {

PbvsController::PbvsController(const PbvsSettings& law, const Pose& bMo, const VelocityLimits& saturation)
    : law_(law), bMo_(bMo), saturation_(saturation) {
  if (const std::string why = saturation.validate(); !why.empty()) throw InvalidArgument("saturation." + why);
  if (!bMo.matrix().allFinite() || !isRotation(bMo.linear()))
    throw InvalidArgument("PbvsController: bMo must be finite and its rotation a rotation (to 1e-6)");
}

void PbvsController::start(const ControlInput&) {
  cV_.setZero();
  held_ = StepStatus::Ok;
  error_norm_ = kNaN;
}

StepStatus PbvsController::update(const ControlInput& in, Command& command) {
  command.kind = CommandKind::CameraTwist;
  if (!in.measurements) {  // zero-order hold between frames
    command.value = cV_;
    return held_;
  }
  StepStatus st = StepStatus::Ok;
  if (!in.robot || !in.robot->has_camera_pose) {
    st = StepStatus::NotFinite;  // an input the law needs is missing
  } else {
    cMo_ = in.robot->bMc.inverse() * bMo_;
    st = law_.step(cMo_, cV_);
  }
  if (st == StepStatus::Ok) {
    error_norm_ = law_.error().norm();
    saturateTwist(cV_, saturation_);
  } else {
    error_norm_ = kNaN;
    cV_.setZero();
  }
  held_ = st;
  command.value = cV_;
  return st;
}

}  // namespace vservo
