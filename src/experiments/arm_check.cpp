#include "vservo/experiments/arm_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "vservo/core/format.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {

std::string px(double v) { return formatNumber(v, 6); }

/// The smallest clearance of a configuration: its joint margins and the wrist's distance from
/// its singularity (radians).
double clearance(const SerialArm& arm, const JointVector& q) {
  const double wrist = arm.wristSingularityDistance(q);
  const double joints = arm.limitMargins(q).minCoeff();
  return std::isnan(wrist) ? joints : std::min(joints, wrist);
}

/// The solution of bMe inside the limits on `branch`, nearest to q_ref; false when none.
bool onBranch(const SerialArm& arm, const Pose& bMe, const JointVector& q_ref, const IkBranch& branch, JointVector& q) {
  const IkSolutions all = arm.ikAll(bMe, q_ref, IkLimits::Enforce);
  double best = kInf;
  bool found = false;
  for (int i = 0; i < all.count; ++i) {
    const IkSolution& s = all.solution[static_cast<std::size_t>(i)];
    if (!(s.branch == branch) || !s.within_limits) continue;
    const double d = (s.q - q_ref).norm();
    if (d < best) {
      best = d;
      q = s.q;
      found = true;
    }
  }
  return found;
}

void fillPose(const SerialArm& arm, const ArmSetup& setup, const JointVector& q, IkStatus ik, const IkBranch& branch,
              const Pose& bMc, ArmPoseCheck& c) {
  c.bMc = bMc;
  c.cMo = bMc.inverse() * setup.target.bMo;
  c.ik = ik;
  c.branch = branch;
  c.view = viewTarget(setup.camera, bMc, setup.target.pointsInBase());
  c.workspace = workspacePosition(setup.workspace, bMc.translation());
  const Pose bMe = bMc * setup.eMc.inverse();
  const IkSolutions all = arm.ikAll(bMe, q.size() == arm.dof() ? q : JointVector::Zero(arm.dof()), IkLimits::Enforce);
  c.branches_within_limits = 0;
  for (int i = 0; i < all.count; ++i)
    if (all.solution[static_cast<std::size_t>(i)].within_limits && !all.solution[static_cast<std::size_t>(i)].coincident)
      ++c.branches_within_limits;
  if (ik != IkStatus::Ok) {
    c.q.resize(0);
    c.joint_margin_rad.resize(0);
    c.wrist_singularity_rad = kNaN;
    return;
  }
  c.q = q;
  c.joint_margin_rad = arm.limitMargins(q);
  int j = 0;
  c.joint_margin_rad.minCoeff(&j);
  c.tightest_joint = j;
  c.tightest_at_max = arm.upperLimits()(j) - q(j) < q(j) - arm.lowerLimits()(j);
  c.wrist_singularity_rad = arm.wristSingularityDistance(q);
}
}  // namespace

TargetPointView viewPoint(const CameraIntrinsics& camera, const Vector3d& cP) {
  TargetPointView v;
  const Projection p = project(camera, cP);
  v.Z = p.Z;
  if (p.visibility == Visibility::BehindCamera || !(p.Z > 0.0)) {
    v.uv.setConstant(kNaN);
    v.border_margin_px = -kInf;
    v.border = "behind";
    return v;
  }
  v.uv = p.uv;
  const std::array<std::pair<double, const char*>, 4> d = {{{p.uv.x(), "left"},
                                                            {camera.width - p.uv.x(), "right"},
                                                            {p.uv.y(), "top"},
                                                            {camera.height - p.uv.y(), "bottom"}}};
  const auto m = std::min_element(d.begin(), d.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  v.border_margin_px = m->first;
  v.border = m->second;
  return v;
}

std::array<TargetPointView, 4> viewTarget(const CameraIntrinsics& camera, const Pose& bMc, const Points3x4& bP) {
  std::array<TargetPointView, 4> out;
  const Pose cMb = bMc.inverse();
  for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(i)] = viewPoint(camera, cMb * Vector3d(bP.col(i)));
  return out;
}

std::string describeViewProblem(const CameraIntrinsics& camera, const std::array<TargetPointView, 4>& view) {
  for (int i = 0; i < 4; ++i) {
    const TargetPointView& v = view[static_cast<std::size_t>(i)];
    const std::string name = "target point " + std::to_string(i + 1);
    if (!v.inFront()) return name + " is behind the camera (Z = " + formatNumber(v.Z, "m", 4) + ")";
    if (!v.inImage())
      return name + " projects to (" + px(v.uv.x()) + ", " + px(v.uv.y()) + ") px, " +
             formatNumber(-v.border_margin_px, "px", 4) + " beyond the " + v.border + " border of the " +
             std::to_string(camera.width) + " x " + std::to_string(camera.height) + " image";
  }
  return {};
}

std::string describeJointMargin(const SerialArm& arm, const ArmPoseCheck& c) {
  if (c.q.size() != arm.dof()) return "no configuration (" + std::string(toString(c.ik)) + ")";
  const int j = c.tightest_joint;
  const double lim = c.tightest_at_max ? arm.upperLimits()(j) : arm.lowerLimits()(j);
  const double m = c.joint_margin_rad(j);
  return "joint " + std::to_string(j + 1) + " has " + formatNumber(m * kDegPerRad, "deg", 3) + " to its " +
         (c.tightest_at_max ? "maximum " : "minimum ") + formatNumber(lim * kDegPerRad, "deg", 4) +
         " (q = " + formatNumber(c.q(j) * kDegPerRad, "deg", 4) + ")";
}

ArmSetupCheck checkArmSetup(const ArmSetup& setup) {
  const SerialArm arm(setup.arm);
  ArmSetupCheck r;
  // The start: q0 as given.
  IkBranch b0;
  {
    JointVector q;
    const Pose bMe0 = arm.fk(setup.q0);
    IkStatus st = arm.ikNearest(bMe0, setup.q0, q, IkLimits::Enforce, &b0);
    const bool inside = arm.withinLimits(setup.q0);
    fillPose(arm, setup, setup.q0, inside ? IkStatus::Ok : IkStatus::OutsideJointLimits, b0,
             bMe0 * setup.eMc, r.initial);
    if (st != IkStatus::Ok) r.initial.branch = b0;
  }
  // The goal: on the start's branch if possible.
  const Pose bMcd = setup.bMcd();
  const Pose bMed = bMcd * setup.eMc.inverse();
  JointVector qd;
  if (r.initial.ik == IkStatus::Ok && onBranch(arm, bMed, setup.q0, b0, qd)) {
    r.desired_on_initial_branch = true;
    fillPose(arm, setup, qd, IkStatus::Ok, b0, bMcd, r.desired);
  } else {
    IkBranch bd;
    const IkStatus st = arm.ikNearest(bMed, setup.q0.size() == arm.dof() ? setup.q0 : JointVector::Zero(arm.dof()), qd,
                                      IkLimits::Enforce, &bd);
    fillPose(arm, setup, qd, st, bd, bMcd, r.desired);
  }
  return r;
}

std::string describeArmStop(RunStatus status, const ArmSetup& setup, const JointVector& q, const Pose& bMc,
                            double t_s) {
  const std::string at = " at t = " + formatNumber(t_s, "s", 4);
  switch (status) {
    case RunStatus::WorkspaceLimit:
      return "the camera left the workspace" + at + ": " + describeWorkspacePosition(setup.workspace, bMc.translation());
    case RunStatus::JointLimit: {
      const SerialArm arm(setup.arm);
      if (q.size() != arm.dof()) return {};
      ArmPoseCheck c;
      c.q = q;
      c.ik = IkStatus::Ok;
      c.joint_margin_rad = arm.limitMargins(q);
      int j = 0;
      c.joint_margin_rad.minCoeff(&j);
      c.tightest_joint = j;
      c.tightest_at_max = arm.upperLimits()(j) - q(j) < q(j) - arm.lowerLimits()(j);
      return "a joint limit stopped the arm" + at + ": " + describeJointMargin(arm, c);
    }
    case RunStatus::FeatureLost: {
      const std::string why = describeViewProblem(setup.camera, viewTarget(setup.camera, bMc, setup.target.pointsInBase()));
      return why.empty() ? std::string() : "a target point was lost" + at + ": " + why;
    }
    default: return {};
  }
}

IkStatus chooseStartConfiguration(const SerialArm& arm, const Pose& bMe0, const Pose& bMed, JointVector& q,
                                  IkBranch* branch) {
  const IkSolutions all = arm.ikAll(bMe0, JointVector::Zero(arm.dof()), IkLimits::Enforce);
  if (all.status != IkStatus::Ok) return all.status;
  int best = -1;
  bool best_reaches = false;
  double best_score = -kInf;
  for (int i = 0; i < all.count; ++i) {
    const IkSolution& s = all.solution[static_cast<std::size_t>(i)];
    if (!s.within_limits) continue;
    JointVector qd;
    const bool reaches = onBranch(arm, bMed, s.q, s.branch, qd);
    const double score = reaches ? std::min(clearance(arm, s.q), clearance(arm, qd)) : clearance(arm, s.q);
    if (best < 0 || (reaches && !best_reaches) || (reaches == best_reaches && score > best_score)) {
      best = i;
      best_reaches = reaches;
      best_score = score;
    }
  }
  if (best < 0) return IkStatus::OutsideJointLimits;
  q = all.solution[static_cast<std::size_t>(best)].q;
  if (branch) *branch = all.solution[static_cast<std::size_t>(best)].branch;
  return IkStatus::Ok;
}

}  // namespace vservo
