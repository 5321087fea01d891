#include "vservo/simulation/arm_sim.hpp"

#include <cmath>
#include <limits>

#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

std::string ArmSimSettings::validate() const {
  if (!std::isfinite(joint_rate_hz) || joint_rate_hz <= 0.0) return "joint_rate_hz: must be a finite number > 0";
  if (!std::isfinite(camera_fps) || camera_fps <= 0.0) return "camera_fps: must be a finite number > 0";
  if (camera_fps > joint_rate_hz) return "camera_fps: must not exceed joint_rate_hz";
  if (std::string why = inverse.validate(); !why.empty()) return "inverse." + why;
  return {};
}

EyeInHandArm::EyeInHandArm(SerialArm arm, const Pose& eMc, const JointVector& q0,
                           const ArmSimSettings& settings)
    : arm_(std::move(arm)),
      eMc_(eMc),
      eVc_(twistTransform(eMc)),
      cVe_(twistTransform(eMc.inverse())),
      settings_(settings),
      dt_(1.0 / settings.joint_rate_hz),
      A_(6, 6),
      rhs_(6),
      solver_(6, settings.inverse) {
  if (const std::string why = settings.validate(); !why.empty())
    throw InvalidArgument("arm simulation settings: " + why);
  if (arm_.dof() != 6)
    throw InvalidArgument("EyeInHandArm: arm '" + arm_.name() + "' has " + std::to_string(arm_.dof()) +
                          " joints; 6 are needed to move the camera in 6 DOF");
  if (!eMc.matrix().allFinite()) throw InvalidArgument("EyeInHandArm: eMc: must be finite");
  if (q0.size() != 6 || !q0.allFinite())
    throw InvalidArgument("EyeInHandArm: q0: expected 6 finite joint angles");
  if (!arm_.withinLimits(q0)) throw InvalidArgument("EyeInHandArm: q0: outside the joint limits");
  q_ = q0;
  q_dot_ = JointVector::Zero(6);
  J_.resize(6, 6);
  J_dot_.resize(6, 6);
}

Twist EyeInHandArm::cameraTwist() const {
  ArmJacobian J;
  arm_.jacobianFlange(q_, J);
  return cVe_ * (J * q_dot_);
}

StepStatus EyeInHandArm::solve(const Vector6d& rhs, Vector6d& x) {
  A_ = J_;
  rhs_ = rhs;
  const InverseReport& rep = solver_.solve(A_, rhs_, x);
  if (settings_.inverse.method != InverseMethod::DampedLeastSquares &&
      (rep.rank < 6 || !(rep.condition <= settings_.inverse.max_condition)))
    return StepStatus::Singular;
  if (!x.allFinite()) return StepStatus::NotFinite;
  return StepStatus::Ok;
}

StepStatus EyeInHandArm::limitSpeed(JointVector& q_dot_next) {
  speed_scale_ = 1.0;
  for (int i = 0; i < 6; ++i) {
    const double m = arm_.speedLimits()(i);
    if (std::abs(q_dot_next(i)) * speed_scale_ > m) speed_scale_ = m / std::abs(q_dot_next(i));
  }
  if (speed_scale_ < 1.0 && settings_.speed_limit == SpeedLimitAction::Stop) {
    q_dot_.setZero();
    return StepStatus::JointSpeedLimit;
  }
  q_dot_next *= speed_scale_;
  return StepStatus::Ok;
}

StepStatus EyeInHandArm::commit(const JointVector& q_next, const JointVector& q_dot_next) {
  if (!arm_.withinLimits(q_next)) {
    q_dot_.setZero();
    return StepStatus::JointLimit;
  }
  q_ = q_next;
  q_dot_ = q_dot_next;
  time_ += dt_;
  ++steps_;
  return StepStatus::Ok;
}

StepStatus EyeInHandArm::stepVelocity(const Twist& cV) {
  speed_scale_ = 1.0;
  if (!cV.allFinite()) {
    q_dot_.setZero();
    return StepStatus::NotFinite;
  }
  arm_.jacobianFlange(q_, J_);
  Vector6d qd;
  if (const StepStatus st = solve(eVc_ * cV, qd); st != StepStatus::Ok) {
    q_dot_.setZero();
    return st;
  }
  JointVector q_dot_next = qd;
  if (const StepStatus st = limitSpeed(q_dot_next); st != StepStatus::Ok) return st;
  const JointVector q_next = q_ + q_dot_next * dt_;
  return commit(q_next, q_dot_next);
}

StepStatus EyeInHandArm::stepAcceleration(const Twist& cA) {
  speed_scale_ = 1.0;
  if (!cA.allFinite()) {
    q_dot_.setZero();
    return StepStatus::NotFinite;
  }
  arm_.jacobianFlange(q_, J_);
  arm_.jacobianFlangeDerivative(q_, q_dot_, J_dot_);
  Vector6d qdd;
  const Vector6d rhs = eVc_ * cA - J_dot_ * q_dot_;
  if (const StepStatus st = solve(rhs, qdd); st != StepStatus::Ok) {
    q_dot_.setZero();
    return st;
  }
  JointVector q_dot_next = q_dot_ + qdd * dt_;
  if (const StepStatus st = limitSpeed(q_dot_next); st != StepStatus::Ok) return st;
  const JointVector q_next = q_ + 0.5 * (q_dot_ + q_dot_next) * dt_;
  return commit(q_next, q_dot_next);
}

StepStatus EyeInHandArm::stepJointVelocity(const JointVector& q_dot) {
  speed_scale_ = 1.0;
  if (q_dot.size() != 6) {
    q_dot_.setZero();  // refused: at rest
    return StepStatus::InvalidInput;
  }
  if (!q_dot.allFinite()) {
    q_dot_.setZero();
    return StepStatus::NotFinite;
  }
  JointVector q_dot_next = q_dot;
  if (const StepStatus st = limitSpeed(q_dot_next); st != StepStatus::Ok) return st;
  const JointVector q_next = q_ + q_dot_next * dt_;
  return commit(q_next, q_dot_next);
}

void EyeInHandArm::setHandEyeModel(const Pose& eMc_model) {
  if (!eMc_model.matrix().allFinite()) throw InvalidArgument("EyeInHandArm: hand-eye model: must be finite");
  has_model_ = true;
  eMc_model_ = eMc_model;
  eVc_ = twistTransform(eMc_model);
  cVe_model_ = twistTransform(eMc_model.inverse());
}

void EyeInHandArm::setWorkspace(const WorkspaceBounds& bounds) {
  if (const std::string why = bounds.validate(); !why.empty()) throw InvalidArgument("EyeInHandArm: workspace." + why);
  workspace_ = bounds;
  has_workspace_ = true;
}

StepStatus EyeInHandArm::send(const Command& command) {
  StepStatus st = StepStatus::InvalidInput;
  switch (command.kind) {
    case CommandKind::CameraTwist:
      if (command.value.size() == 6) st = stepVelocity(command.twist());
      break;
    case CommandKind::CameraAcceleration:
      if (command.value.size() == 6) st = stepAcceleration(command.twist());
      break;
    case CommandKind::JointVelocity:
      st = stepJointVelocity(command.value);
      break;
    case CommandKind::JointAcceleration:
      break;
  }
  if (st == StepStatus::InvalidInput) q_dot_.setZero();  // refused: at rest (the steps zero it otherwise)
  if (st == StepStatus::Ok && has_workspace_ && workspaceMargin(workspace_, bMc().translation()) < 0.0) {
    q_dot_.setZero();
    return StepStatus::WorkspaceLimit;
  }
  return st;
}

StepStatus EyeInHandArm::state(RobotState& s) {
  s.time_s = time_;
  s.q = q_;
  s.q_dot = q_dot_;
  s.has_camera_pose = true;
  s.has_camera_twist = true;
  if (has_model_) {
    // What the controller's model believes: its hand-eye transform on the true joints.
    s.bMc = arm_.fk(q_) * eMc_model_;
    ArmJacobian J;
    arm_.jacobianFlange(q_, J);
    s.cV = cVe_model_ * (J * q_dot_);
    return StepStatus::Ok;
  }
  s.bMc = bMc();
  s.cV = cameraTwist();
  return StepStatus::Ok;
}

RobotLimits EyeInHandArm::limits() const {
  return {arm_.lowerLimits(), arm_.upperLimits(), arm_.speedLimits()};
}

FrameClock::FrameClock(double joint_rate_hz, double camera_fps) : rate_(joint_rate_hz), fps_(camera_fps) {
  if (!(joint_rate_hz > 0.0) || !std::isfinite(joint_rate_hz) || !(camera_fps > 0.0) || !std::isfinite(camera_fps) ||
      camera_fps > joint_rate_hz)
    throw InvalidArgument("FrameClock: need 0 < camera_fps <= joint_rate_hz (finite)");
}

Points3x4 PlanarSquareTarget::pointsInObject() const {
  const double h = 0.5 * side_m;
  Points3x4 P;
  P << -h, h, h, -h,  //
      -h, -h, h, h,   //
      0, 0, 0, 0;
  return P;
}

std::string PlanarSquareTarget::validate() const {
  if (!std::isfinite(side_m) || side_m <= 0.0) return "side_m: must be a finite number > 0";
  if (!bMo.matrix().allFinite()) return "pose: must be finite";
  return {};
}

PointObservation observePoints(const CameraIntrinsics& camera, const Pose& bMc, const Points3x4& bP) {
  PointObservation o;
  o.all_in_front = true;
  o.all_in_image = true;
  const Pose cMb = bMc.inverse();
  for (int i = 0; i < 4; ++i) {
    const Projection p = project(camera, cMb * Vector3d(bP.col(i)));
    o.Z(i) = p.Z;
    if (p.visibility == Visibility::BehindCamera || p.visibility == Visibility::InvalidCamera ||
        p.visibility == Visibility::NotFinite) {
      o.all_in_front = false;
      o.all_in_image = false;
      o.xy.col(i).setConstant(kNaN);
      o.uv.col(i).setConstant(kNaN);
      continue;
    }
    if (p.visibility == Visibility::OutsideImage) o.all_in_image = false;
    o.xy.col(i) = p.xy;
    o.uv.col(i) = p.uv;
  }
  return o;
}

}  // namespace vservo
