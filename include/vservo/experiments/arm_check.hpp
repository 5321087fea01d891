// vservo/experiments/arm_check.hpp - an eye-in-hand arm setup examined before it is run: for the
// start and the goal, reachability and the IK branch, joint margins, the workspace margin, the
// wrist's distance from its singularity, and every target point's place in the image, each with
// the nearest bound named (`vservo check`, docs/cli.md); and the choice of the start's IK branch
// when a setup gives the start as a camera pose without a reference configuration.
//
// Frames: b the arm's base, c the camera, cd the camera at the goal, o the target (bMo), e the
// flange (bMe = bMc eMc^-1). Units: SI inside (rad, m); the describe*() strings say degrees,
// metres and pixels.
#pragma once

#include <array>
#include <string>

#include "vservo/experiments/arm.hpp"

namespace vservo {

/// One target point in one camera pose: its pixel, depth, and the nearest image border.
struct TargetPointView {
  Vector2d uv = Vector2d::Zero();  ///< pixel (NaN behind the camera)
  double Z = 0.0;                  ///< depth along the optical axis, m (<= 0: behind)
  /// Signed distance to the nearest border, px (negative outside the image), and which one:
  /// "left" (u = 0), "right" (u = width), "top" (v = 0), "bottom" (v = height).
  double border_margin_px = 0.0;
  const char* border = "left";
  bool inFront() const { return Z > 0.0; }
  bool inImage() const { return inFront() && border_margin_px >= 0.0; }
};

/// One point given in the camera frame (metres).
TargetPointView viewPoint(const CameraIntrinsics& camera, const Vector3d& cP);

/// The four target points seen from bMc.
std::array<TargetPointView, 4> viewTarget(const CameraIntrinsics& camera, const Pose& bMc, const Points3x4& bP);

/// Empty when every point is in front of the camera and inside the image; otherwise the first
/// point that is not, e.g. "target point 2 projects to (654.85, 120.3) px, 14.85 px right of the
/// 640 x 480 image" or "target point 3 is behind the camera (Z = -0.12 m)".
std::string describeViewProblem(const CameraIntrinsics& camera, const std::array<TargetPointView, 4>& view);

/// The start or the goal of an arm setup.
struct ArmPoseCheck {
  Pose bMc = Pose::Identity();
  Pose cMo = Pose::Identity();
  IkStatus ik = IkStatus::InvalidInput;  ///< Ok: reachable within the joint limits
  IkBranch branch;                       ///< the configuration's branch (when ik is Ok)
  JointVector q;                         ///< the configuration (size 0 when unreachable)
  int branches_within_limits = 0;        ///< closed-form solutions of this pose inside the limits
  JointVector joint_margin_rad;          ///< per joint min(q - q_min, q_max - q)
  int tightest_joint = 0;                ///< 0-based joint with the smallest margin
  bool tightest_at_max = false;          ///< the tightest joint is nearer q_max than q_min
  double wrist_singularity_rad = 0.0;    ///< SerialArm::wristSingularityDistance
  WorkspacePosition workspace;           ///< the camera origin in eq 18's bounds
  std::array<TargetPointView, 4> view;
};

struct ArmSetupCheck {
  ArmPoseCheck initial;  ///< at setup.q0
  /// At the goal, on the start's branch when it is reachable there (IBVS moves the arm
  /// continuously and cannot change branch without crossing a singularity), else the nearest.
  ArmPoseCheck desired;
  bool desired_on_initial_branch = false;
};

/// Examines a setup whose q0, cdMo, target, camera, arm and workspace are set. Never throws for
/// an unreachable or invisible goal (that is what it reports); throws InvalidArgument for an
/// invalid arm.
ArmSetupCheck checkArmSetup(const ArmSetup& setup);

/// One line each for messages and `vservo check`:
///   "joint 5 has 12.3 deg to its maximum 120 deg (q = 107.7 deg)"
std::string describeJointMargin(const SerialArm& arm, const ArmPoseCheck& c);

/// Why an arm run stopped, for RunSummary::message, from the arm's state where it stopped (q, its
/// camera pose bMc) at time t_s: for workspace_limit the bound crossed ("the camera left the
/// workspace at t = 1.52 s: elevation -0.4 deg, 0.4 deg below the minimum 0 deg
/// (workspace.elevation_deg)"), for joint_limit the joint and its limit, for feature_lost the
/// point and its pixel. Empty for the other statuses.
std::string describeArmStop(RunStatus status, const ArmSetup& setup, const JointVector& q, const Pose& bMc,
                            double t_s);

/// The start's configuration when the start is given as a camera pose (initial.pose or
/// initial.pixels) without ik_reference_deg: among the closed-form solutions of the start's
/// flange pose inside the joint limits, the one whose smallest clearance - the joint margins and
/// the wrist's distance from its singularity, at the start and at the goal reached on the same
/// branch - is largest. Solutions whose branch cannot reach the goal within the limits come
/// after all that can. Returns Ok, or OutOfReach / OutsideJointLimits / InvalidInput when no solution
/// is inside the limits, NotSupported for an arm without closed-form inverse kinematics
/// (SerialArm::ikSupported()); q and branch are written only on Ok.
IkStatus chooseStartConfiguration(const SerialArm& arm, const Pose& bMe0, const Pose& bMed, JointVector& q,
                                  IkBranch* branch = nullptr);

}  // namespace vservo
