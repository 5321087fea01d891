// vservo/simulation/i4r_robot.hpp - the kinematic I4R as a Robot (robots/robot.hpp): joint
// velocities in, joint positions integrated at the joint rate, the platform pose from the forward
// kinematics.
//
// Frames and units: base frame b, metres, radians (robots/i4r.hpp). One send() is one joint
// period dt = 1 / joint_rate_hz with q_dot held: q' = q + q_dot dt (explicit Euler, exact for a
// constant q_dot), then the forward kinematics (Newton, warm started at the current pose). A step
// that would leave [q_min, q_max] is refused (JointLimit), as is one whose forward kinematics fails
// or lands in the mirrored assembly mode (KinematicsFailed): the robot stays where it is, at rest. state() reports q and the last q_dot
// (the leg-edge controller never reads them: it sees only the camera).
#pragma once

#include "vservo/robots/i4r.hpp"
#include "vservo/robots/robot.hpp"

namespace vservo {

class KinematicI4r final : public Robot {
 public:
  /// Throws InvalidArgument if the model does not validate, joint_rate_hz is not > 0, or the start
  /// pose is out of reach or outside the joint range.
  KinematicI4r(const I4rModel& robot, const I4rPose& start, double joint_rate_hz);

  std::string_view name() const override { return "kinematic_i4r"; }
  CommandKinds accepts() const override { return {CommandKind::JointVelocity}; }
  double period_s() const override { return dt_; }
  StepStatus send(const Command& command) override;
  StepStatus state(RobotState& state) override;
  RobotLimits limits() const override;
  void stop() override { q_dot_.setZero(); }

  const I4rModel& model() const { return robot_; }
  const JointVector4& q() const { return q_; }
  const I4rPose& pose() const { return pose_; }
  long steps() const { return steps_; }
  double dt() const { return dt_; }

 private:
  I4rModel robot_;
  double dt_;
  JointVector4 q_;
  JointVector4 q_dot_ = JointVector4::Zero();
  I4rPose pose_;
  long steps_ = 0;
};

}  // namespace vservo
