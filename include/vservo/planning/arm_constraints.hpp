// vservo/planning/arm_constraints.hpp - the arm's constraints on a planned camera trajectory
// (Keshmiri & Xie Section IV): joint limits through the inverse kinematics (eqs 19-20) and the
// workspace as a part of a sphere in polar coordinates (eq 18).
//
// Frames: base frame b of the arm, flange frame e, camera frame c rigidly mounted on the flange
// (hand-eye transform eMc). A trajectory sample is a camera pose bMc; the flange pose is
// bMe = bMc eMc^-1.
// Units: metres and radians.
//
// Joint limits (ArmJointLimitConstraint): values g = q, the six joint angles of the IK solution
// that continues the motion: after reset() the first sample is solved nearest to the start
// configuration q_start, each later sample nearest to the previous sample's solution (branch
// following, angles unwrapped across 2 pi; SerialArm::ikNearest with IkLimits::Ignore). The
// bounds are [q_min + margin, q_max - margin]; a continuation that leaves the joint range is
// reported as a value beyond its bound (a smooth measure of the violation for the planner). A
// pose out of reach makes evaluate() return false.
//
// Workspace (WorkspaceConstraint): eq 18 (robots/workspace.hpp) around a centre point p0 in b.
// Values g = (R, theta, alpha) of the camera position p_c (workspaceCoordinates: alpha continuous
// across +-180 deg inside a range that crosses the back of the base); a full circle of azimuth
// has no azimuth bound (-inf, +inf).
#pragma once

#include <string>

#include "vservo/planning/constraints.hpp"
#include "vservo/robots/serial_arm.hpp"
#include "vservo/robots/workspace.hpp"

namespace vservo {

class WorkspaceConstraint final : public TrajectoryConstraint {
 public:
  /// Throws InvalidArgument if the bounds do not validate.
  explicit WorkspaceConstraint(const WorkspaceBounds& bounds);
  int size() const override { return 3; }
  std::string name(int i) const override;  ///< "workspace_radius", "workspace_elevation", "workspace_azimuth"
  void bounds(Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const override;
  bool evaluate(const Pose& bMc, Eigen::Ref<Eigen::VectorXd> g) override;
  /// Analytic: the camera origin moves by bRc v for a body twist (v, w).
  bool derivative(Eigen::Ref<Eigen::Matrix<double, Eigen::Dynamic, 6>> D) override;
  const WorkspaceBounds& workspace() const { return w_; }

 private:
  WorkspaceBounds w_;
  Pose last_ = Pose::Identity();
  bool has_last_ = false;
};

class ArmJointLimitConstraint final : public TrajectoryConstraint {
 public:
  /// arm: must have an IK (closed form or numerical: SerialArm::hasIk()). q_start: the configuration at the start of every
  /// trajectory (size dof(), finite). margin_rad >= 0 shrinks every joint range on both sides.
  /// Throws InvalidArgument otherwise.
  ArmJointLimitConstraint(SerialArm arm, const Pose& eMc, const JointVector& q_start,
                          double margin_rad = 0.0);

  int size() const override { return arm_.dof(); }
  std::string name(int i) const override;  ///< "q1" ... "q6"
  void bounds(Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const override;
  void reset() override;
  bool evaluate(const Pose& bMc, Eigen::Ref<Eigen::VectorXd> g) override;
  /// dq = eJe(q)^-1 eVc xi at the last solved configuration (false near a singularity).
  bool derivative(Eigen::Ref<Eigen::Matrix<double, Eigen::Dynamic, 6>> D) override;

  /// A new start configuration for the trajectories evaluated after the next reset().
  void setStart(const JointVector& q_start);
  const JointVector& start() const { return q_start_; }
  /// The configuration solved at the last successful evaluate() (q_start after reset()).
  const JointVector& last() const { return q_prev_; }
  /// Status of the last evaluate() (Ok, OutOfReach or InvalidInput).
  IkStatus lastStatus() const { return last_status_; }
  const SerialArm& arm() const { return arm_; }
  const Pose& eMc() const { return eMc_; }

 private:
  SerialArm arm_;
  Pose eMc_;
  Pose cMe_;
  JointVector q_start_;
  JointVector q_prev_;
  Matrix6d eVc_ = Matrix6d::Identity();
  bool derivative_ok_ = false;
  double margin_;
  IkStatus last_status_ = IkStatus::Ok;
};

}  // namespace vservo
