#include "vservo/planning/arm_constraints.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/LU>

#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {
constexpr double kAngleTol = 1e-12;
}  // namespace

// ------------------------------------------------------------------ workspace

WorkspaceConstraint::WorkspaceConstraint(const WorkspaceBounds& bounds) : w_(bounds) {
  if (const std::string why = w_.validate(); !why.empty())
    throw InvalidArgument("WorkspaceBounds: " + why);
}

std::string WorkspaceConstraint::name(int i) const {
  switch (i) {
    case 0: return "workspace_radius";
    case 1: return "workspace_elevation";
    case 2: return "workspace_azimuth";
  }
  std::string n = "workspace_";
  n += std::to_string(i);
  return n;
}

void WorkspaceConstraint::bounds(Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const {
  lower << 0.0, w_.elevation_min, w_.azimuth_min;
  upper << w_.radius_max, w_.elevation_max, w_.azimuth_max;
  if (w_.fullAzimuth()) {  // every direction: no azimuth bound, no seam at +-180 deg
    lower(2) = -kInf;
    upper(2) = kInf;
  }
}

bool WorkspaceConstraint::evaluate(const Pose& bMc, Eigen::Ref<Eigen::VectorXd> g) {
  const Vector3d p = bMc.translation();
  has_last_ = false;
  if (!p.allFinite()) return false;
  g = workspaceCoordinates(w_, p);
  last_ = bMc;
  has_last_ = true;
  return true;
}

bool WorkspaceConstraint::derivative(Eigen::Ref<Eigen::Matrix<double, Eigen::Dynamic, 6>> D) {
  if (!has_last_ || D.rows() != 3) return false;
  const Vector3d d = last_.translation() - w_.centre;
  const double rho2 = d.x() * d.x() + d.y() * d.y(), rho = std::sqrt(rho2), R2 = rho2 + d.z() * d.z();
  if (!(rho > 1e-12)) return false;  // on the vertical axis: azimuth undefined
  const double R = std::sqrt(R2);
  // d(R, elevation, azimuth)/dp, elevation = atan2(z, rho), azimuth = atan2(y, x).
  Eigen::Matrix3d G;
  G.row(0) = d.transpose() / R;
  G.row(1) << -d.z() * d.x() / (rho * R2), -d.z() * d.y() / (rho * R2), rho / R2;
  G.row(2) << -d.y() / rho2, d.x() / rho2, 0.0;
  D.leftCols<3>() = G * last_.linear();  // dp = bRc v
  D.rightCols<3>().setZero();            // rotating about the camera origin does not move it
  return true;
}

// ------------------------------------------------------------------ joint limits

ArmJointLimitConstraint::ArmJointLimitConstraint(SerialArm arm, const Pose& eMc,
                                                 const JointVector& q_start, double margin_rad)
    : arm_(std::move(arm)), eMc_(eMc), cMe_(eMc.inverse()), margin_(margin_rad) {
  if (!arm_.hasIk())
    throw InvalidArgument("ArmJointLimitConstraint: arm '" + arm_.name() + "': " + arm_.ikSupportReason());
  if (!eMc.matrix().allFinite()) throw InvalidArgument("ArmJointLimitConstraint: eMc: must be finite");
  if (!std::isfinite(margin_rad) || margin_rad < 0.0)
    throw InvalidArgument("ArmJointLimitConstraint: margin_rad: must be a finite number >= 0");
  for (int i = 0; i < arm_.dof(); ++i)
    if (2.0 * margin_rad >= arm_.upperLimits()(i) - arm_.lowerLimits()(i))
      throw InvalidArgument("ArmJointLimitConstraint: margin_rad: leaves no range for joint " +
                            std::to_string(i + 1));
  setStart(q_start);
  eVc_ = twistTransform(eMc);
  reset();
}

void ArmJointLimitConstraint::setStart(const JointVector& q_start) {
  if (q_start.size() != arm_.dof() || !q_start.allFinite())
    throw InvalidArgument("ArmJointLimitConstraint: q_start: expected " + std::to_string(arm_.dof()) +
                          " finite joint angles");
  q_start_ = q_start;
}

std::string ArmJointLimitConstraint::name(int i) const {
  std::string n = "q";  // (built in place: GCC 12 warns falsely on "q" + std::string)
  n += std::to_string(i + 1);
  return n;
}

void ArmJointLimitConstraint::bounds(Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const {
  lower = arm_.lowerLimits().array() + margin_;
  upper = arm_.upperLimits().array() - margin_;
}

void ArmJointLimitConstraint::reset() {
  q_prev_ = q_start_;
  last_status_ = IkStatus::Ok;
}

bool ArmJointLimitConstraint::evaluate(const Pose& bMc, Eigen::Ref<Eigen::VectorXd> g) {
  const Pose bMe = bMc * cMe_;
  JointVector q;
  derivative_ok_ = false;
  last_status_ = arm_.ikNearest(bMe, q_prev_, q, IkLimits::Ignore);
  if (last_status_ != IkStatus::Ok) return false;
  q_prev_ = q;
  g = q;
  derivative_ok_ = true;
  return true;
}

bool ArmJointLimitConstraint::derivative(Eigen::Ref<Eigen::Matrix<double, Eigen::Dynamic, 6>> D) {
  if (!derivative_ok_ || arm_.dof() != 6 || D.rows() != 6) return false;
  // The camera's body twist xi moves the flange by eV = eVc xi; eJe q_dot = eV.
  ArmJacobian J;
  arm_.jacobianFlange(q_prev_, J);
  const Matrix6d Je = J.leftCols<6>();
  const Eigen::PartialPivLU<Matrix6d> lu(Je);
  const double det = std::abs(lu.determinant());
  if (!(det > 1e-10)) return false;  // at or near a singularity: let the planner differentiate
  D = lu.solve(eVc_);
  return D.allFinite();
}

}  // namespace vservo
