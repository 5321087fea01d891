#include "vservo/simulation/i4r_robot.hpp"

#include <cmath>

#include "vservo/core/error.hpp"

namespace vservo {

KinematicI4r::KinematicI4r(const I4rModel& robot, const I4rPose& start, double joint_rate_hz)
    : robot_(robot), dt_(1.0 / joint_rate_hz), pose_(start) {
  if (const std::string why = robot.validate(); !why.empty()) throw InvalidArgument("KinematicI4r: robot." + why);
  if (!(joint_rate_hz > 0.0) || !std::isfinite(joint_rate_hz))
    throw InvalidArgument("KinematicI4r: joint_rate_hz must be a finite number > 0");
  const IkStatus ik = inverseKinematics(robot_, start, q_);
  if (ik != IkStatus::Ok)
    throw InvalidArgument("KinematicI4r: start: " + std::string(toString(ik)));
}

StepStatus KinematicI4r::send(const Command& command) {
  if (command.kind != CommandKind::JointVelocity || command.value.size() != 4) return StepStatus::InvalidInput;
  if (!command.allFinite()) {
    q_dot_.setZero();
    return StepStatus::NotFinite;
  }
  const JointVector4 q_dot = command.value.head<4>();
  const JointVector4 q_next = q_ + q_dot * dt_;
  if ((q_next.array() < robot_.q_min).any() || (q_next.array() > robot_.q_max).any()) {
    q_dot_.setZero();
    return StepStatus::JointLimit;
  }
  const FkResult fk = forwardKinematics(robot_, q_next, pose_);
  if (!fk.working() || !fk.pose.E.allFinite() || !std::isfinite(fk.pose.theta)) {
    q_dot_.setZero();
    return StepStatus::KinematicsFailed;
  }
  q_ = q_next;
  q_dot_ = q_dot;
  pose_ = fk.pose;
  ++steps_;
  return StepStatus::Ok;
}

StepStatus KinematicI4r::state(RobotState& s) {
  s.time_s = static_cast<double>(steps_) * dt_;
  s.q = q_;
  s.q_dot = q_dot_;
  return StepStatus::Ok;
}

RobotLimits KinematicI4r::limits() const {
  RobotLimits l;
  l.q_min = JointVector::Constant(4, robot_.q_min);
  l.q_max = JointVector::Constant(4, robot_.q_max);
  return l;
}

}  // namespace vservo
