// vservo/robots/serial_arm.hpp - serial arms of revolute joints described by standard
// Denavit-Hartenberg parameters: forward kinematics, geometric Jacobian and its time derivative,
// and a closed-form inverse kinematics for 6-joint arms with a spherical wrist.
//
// Frames
//   b      the arm's base frame (the mounting face).
//   0..N   link frames by the standard (distal) DH convention; frame 0 = b, frame N = the flange e.
//          (i-1)M(i) = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i),  theta_i = q_i + theta_offset_i,
//          so joint i turns about z_(i-1).
//   e      the flange (tool mounting plate) = frame N.
// Twists are (v, w), linear first.
//   bJ(q)  geometric Jacobian (6 x N): (v, w) = bJ q_dot, v the velocity of the flange origin and w
//          the angular velocity of the flange, both expressed in b.
//   eJe(q) the same twist expressed in the flange frame: eJe = blockdiag(bRe^T, bRe^T) bJ.
// Units: metres, radians, seconds (joint speeds rad/s).
//
// Model/data split: SerialArmParameters is the plain description; SerialArm validates it once
// (throws InvalidArgument naming the bad parameter) and is immutable afterwards. Every kinematic
// call below works on fixed-capacity Eigen types (at most kMaxArmJoints joints, no heap), never
// allocates, never throws and reports failures as an IkStatus. A joint vector of the wrong size
// (not dof() entries: a programming error) gives NaN results (an all-NaN pose, Jacobian or margin
// vector), never a number computed from stale or missing entries; the inverse kinematics returns
// InvalidInput. vservo's consumers (the plants, the controllers) turn a NaN into NotFinite.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "vservo/core/error.hpp"
#include "vservo/core/status.hpp"
#include "vservo/core/types.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

// kMaxArmJoints and JointVector (a joint-space vector with inline storage) are in core/types.hpp.
/// 6 x N Jacobian with inline storage.
using ArmJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxArmJoints>;

/// One revolute joint: standard DH parameters, position limits and speed limit.
struct DhJoint {
  double theta_offset = 0.0;  ///< rad, theta_i = q_i + theta_offset
  double d = 0.0;             ///< m, along z_(i-1)
  double a = 0.0;             ///< m, along x_i
  double alpha = 0.0;         ///< rad, about x_i
  double q_min = -kPi;  ///< rad
  double q_max = kPi;   ///< rad
  double qdot_max = 1.0;      ///< rad/s, > 0
};

/// Plain description of an arm; validated by SerialArm's constructor.
struct SerialArmParameters {
  std::string name;
  std::vector<DhJoint> joints;
};

/// Which of the (up to) 8 closed-form solutions. Each sign is +1 or -1.
///   shoulder +1: joint 1 faces the wrist centre (its horizontal offset from the z_0 axis is
///                reached in front of the shoulder); -1: the arm reaches over its back.
///   elbow    +1: sin(beta) > 0, beta = theta_3 + atan2(e, a_3) the planar elbow angle of the
///                (a_2, sqrt(a_3^2 + e^2)) two-link arm, e = -sin(alpha_3) d_4; -1 otherwise.
///                (q = 0 of the DENSO VS-6556G is elbow +1.)
///   wrist    +1: sin(theta_5) >= 0; -1: the flipped wrist.
struct IkBranch {
  std::int8_t shoulder = 1;
  std::int8_t elbow = 1;
  std::int8_t wrist = 1;
  int index() const { return (shoulder < 0 ? 4 : 0) + (elbow < 0 ? 2 : 0) + (wrist < 0 ? 1 : 0); }
  bool operator==(const IkBranch&) const = default;
};

/// Joint-limit handling of the inverse kinematics.
enum class IkLimits : std::uint8_t {
  Enforce,  ///< joint angles are chosen among theta + 2 pi k inside [q_min, q_max]; branches with
            ///< no such value for some joint are dropped
  Ignore,   ///< every reachable branch is returned; each angle is the theta + 2 pi k nearest to
            ///< the reference (the continuation of a trajectory), whether or not inside limits
};

constexpr std::string_view toString(IkLimits v) {
  switch (v) {
    case IkLimits::Enforce: return "enforce";
    case IkLimits::Ignore: return "ignore";
  }
  return "enforce";
}

struct IkSolution {
  JointVector q;
  IkBranch branch;
  bool within_limits = false;  ///< q_min <= q <= q_max for every joint
  /// Another listed solution has the same joint angles (within 1e-9 rad): at a singularity two
  /// branches meet (the wrist at theta_5 = 0 or pi, e.g. the DENSO's home q = 0; the wrist
  /// centre on the z_0 axis). The first of a coincident set is not marked.
  bool coincident = false;
};

/// All closed-form solutions of one pose (fixed capacity, no heap).
struct IkSolutions {
  std::array<IkSolution, 8> solution;
  int count = 0;
  IkStatus status = IkStatus::InvalidInput;
};

class SerialArm {
 public:
  /// Validates the parameters: 1..kMaxArmJoints joints, finite values, q_min < q_max,
  /// qdot_max > 0. Throws InvalidArgument naming the joint and the field.
  explicit SerialArm(SerialArmParameters parameters);

  const std::string& name() const { return p_.name; }
  int dof() const { return n_; }
  /// Joint i = 0 .. dof() - 1 (the first joint is 0). Throws IndexError (core/error.hpp) for
  /// another i.
  const DhJoint& joint(int i) const {
    return p_.joints[static_cast<std::size_t>(checkedIndex("SerialArm::joint", "i", i, n_))];
  }
  const SerialArmParameters& parameters() const { return p_; }

  const JointVector& lowerLimits() const { return q_min_; }
  const JointVector& upperLimits() const { return q_max_; }
  const JointVector& speedLimits() const { return qdot_max_; }

  /// q_min - tol <= q <= q_max + tol for every joint.
  bool withinLimits(const JointVector& q, double tol = 0.0) const;
  /// Per joint min(q - q_min, q_max - q) (negative when violated), radians.
  JointVector limitMargins(const JointVector& q) const;

  /// Forward kinematics: the flange pose bMe(q).
  Pose fk(const JointVector& q) const;
  /// Pose of link frame k (0 = base, N = flange) in the base frame.
  Pose linkPose(const JointVector& q, int k) const;

  /// Geometric Jacobian in the base frame (6 x N).
  void jacobian(const JointVector& q, ArmJacobian& bJ) const;
  /// The same in the flange frame: eJe.
  void jacobianFlange(const JointVector& q, ArmJacobian& eJe) const;
  /// Analytic time derivative of bJ along the joint velocity q_dot: d/dt bJ(q(t)).
  void jacobianDerivative(const JointVector& q, const JointVector& q_dot, ArmJacobian& bJ_dot) const;
  /// Analytic time derivative of eJe along q_dot:
  /// eJe_dot = blockdiag(R^T, R^T) (bJ_dot - blockdiag([w]x, [w]x) bJ), R = bRe, w = bJ_w q_dot.
  void jacobianFlangeDerivative(const JointVector& q, const JointVector& q_dot,
                                ArmJacobian& eJe_dot) const;

  /// True when the closed-form IK applies: 6 joints, a spherical wrist (a_4 = a_5 = d_5 = 0),
  /// alpha_1, alpha_3, alpha_4, alpha_5 = +-pi/2, alpha_2 = 0, a_2 > 0 and a_3, d_4 not both 0.
  bool ikSupported() const { return ik_reason_.empty(); }
  /// Empty when ikSupported(), otherwise why not.
  const std::string& ikSupportReason() const { return ik_reason_; }

  /// Every closed-form solution of bMe (up to 2 shoulder x 2 elbow x 2 wrist). Joint angles are
  /// chosen among their 2 pi multiples as `limits` says, nearest to q_ref (size dof()). At a
  /// singularity (wrist centre on the z_0 axis, theta_5 = 0 or pi) the free angle is taken from
  /// q_ref. IkSolutions::status:
  ///   Ok                  at least one solution is listed
  ///   OutOfReach          no branch reaches the wrist centre (too far, too close, or behind the
  ///                       shoulder offset)
  ///   OutsideJointLimits  reachable, but with Enforce no branch has all its angles in the limits
  ///   NotSupported        the arm has no closed-form IK (ikSupportReason())
  ///   InvalidInput        q_ref not of size dof() or not finite, or a non-finite pose
  IkSolutions ikAll(const Pose& bMe, const JointVector& q_ref, IkLimits limits = IkLimits::Enforce) const;

  /// The solution nearest to q_ref (Euclidean distance in joint space), written to q.
  /// Returns Ok, OutOfReach, OutsideJointLimits (Enforce only), NotSupported or InvalidInput;
  /// q is left unchanged unless Ok. `branch` (optional) receives the branch chosen.
  IkStatus ikNearest(const Pose& bMe, const JointVector& q_ref, JointVector& q,
                        IkLimits limits = IkLimits::Enforce, IkBranch* branch = nullptr) const;

  /// How far the spherical wrist is from its singularity: the angle from theta_5 = q_5 +
  /// theta_offset_5 to the nearest of 0 and pi (rad, in [0, pi/2]; at 0 joints 4 and 6 turn about
  /// one axis). NaN for an arm without ikSupported() or a q of the wrong size.
  double wristSingularityDistance(const JointVector& q) const;

  /// Largest distance from the base origin to the wrist centre over the (q_2, q_3) joint ranges
  /// (it does not depend on q_1; a 1 deg scan refined by a shrinking pattern search). Only
  /// for arms with ikSupported(); 0 otherwise. A point p fixed in the flange frame is never
  /// farther from the base origin than wristCentreReach() + |p - wristCentreInFlange()|.
  /// Computed at each call (tens of thousands of forward kinematics of the wrist: about 20 ms),
  /// not at construction, so that building a SerialArm stays cheap.
  double wristCentreReach() const;
  /// The wrist centre in the flange frame: (-a_6, -d_6 sin(alpha_6), -d_6 cos(alpha_6)).
  Vector3d wristCentreInFlange() const;

 private:
  SerialArmParameters p_;
  int n_ = 0;
  JointVector q_min_, q_max_, qdot_max_;
  std::string ik_reason_;
};

/// The joint vector of a std::initializer of values in degrees (convenience for tests and
/// scenario files).
JointVector jointsFromDegrees(std::initializer_list<double> deg);

}  // namespace vservo
