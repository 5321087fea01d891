// vservo/robots/serial_arm.hpp - serial arms (one chain of revolute, continuous and prismatic
// joints) described either by standard Denavit-Hartenberg parameters or by a general chain (a
// fixed origin transform, an axis and a type per joint, as a URDF gives them): forward
// kinematics, geometric Jacobian and its time derivative; a closed-form inverse kinematics for
// 6-joint DH arms with a spherical wrist and a numerical one (damped least squares) for a general
// chain. Frames and conventions in words: docs/arms.md.
//
// Frames
//   b      the arm's base frame (the mounting face; for a URDF chain the base link's frame).
//   0..N   frames of the chain: frame i = frame (i-1) * Motion_i(q_i) * F_i, where joint i moves
//          about (or along) its unit axis u_i expressed in frame i-1, and F_i is fixed.
//          DH description (standard, distal): frame 0 = b, u_i = z, Motion_i = Rz(q_i +
//          theta_offset_i), F_i = Tz(d_i) Tx(a_i) Rx(alpha_i), so
//          (i-1)M(i) = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), theta_i = q_i + theta_offset_i,
//          and joint i turns about z_(i-1).
//          Chain description (ChainJoint): frame 0 = bM(joint 1 frame) = chain[0].origin, F_i =
//          chain[i].origin for i < N (the next joint's frame) and F_N = tip, so frame i - 1 is
//          the URDF joint frame of joint i and frame N is the tip link's frame (the flange).
//          Motion_i = Rot(u_i, q_i) for a revolute or continuous joint, Trans(u_i q_i) for a
//          prismatic one.
//   e      the flange (tool mounting plate) = frame N.
// Twists are (v, w), linear first.
//   bJ(q)  geometric Jacobian (6 x N): (v, w) = bJ q_dot, v the velocity of the flange origin and w
//          the angular velocity of the flange, both expressed in b.
//   eJe(q) the same twist expressed in the flange frame: eJe = blockdiag(bRe^T, bRe^T) bJ.
// Units: metres, radians, seconds (joint speeds rad/s; a prismatic joint's q in m, its speed in
// m/s, its effort in N; a revolute joint's effort in N m).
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

/// How a joint of a general chain moves.
enum class JointType : std::uint8_t {
  Revolute,    ///< turns about its axis within [q_min, q_max] (rad)
  Continuous,  ///< turns about its axis without position limits (q_min = -inf, q_max = +inf)
  Prismatic,   ///< slides along its axis within [q_min, q_max] (m)
};

constexpr std::string_view toString(JointType t) {
  switch (t) {
    case JointType::Revolute: return "revolute";
    case JointType::Continuous: return "continuous";
    case JointType::Prismatic: return "prismatic";
  }
  return "revolute";
}

/// One joint of a general chain, as a URDF gives it (fixed joints already folded into the next
/// origin or into the tip transform).
struct ChainJoint {
  std::string name;                     ///< for messages (the URDF joint name)
  JointType type = JointType::Revolute;
  Pose origin = Pose::Identity();       ///< this joint's frame in the previous joint's frame (for
                                        ///< the first joint: in the base frame b); m
  Vector3d axis = Vector3d::UnitZ();    ///< unit axis in this joint's frame
  double q_min = -kPi;                  ///< rad or m (ignored for Continuous: -inf)
  double q_max = kPi;                   ///< rad or m (ignored for Continuous: +inf)
  double qdot_max = 1.0;                ///< rad/s or m/s, > 0
  double effort_max = kInf;             ///< N m or N, > 0 (informative: the kinematics ignore it)
};

/// Plain description of an arm; validated by SerialArm's constructor. Exactly one of `joints`
/// (the DH description) and `chain` (the general one, with `tip`) is non-empty.
struct SerialArmParameters {
  std::string name;
  std::vector<DhJoint> joints;     ///< DH description: closed-form IK when it applies
  std::vector<ChainJoint> chain;   ///< general description: numerical IK
  Pose tip = Pose::Identity();     ///< chain only: the flange in the last joint's frame, m
  std::string source;              ///< where the description came from (a URDF path and its
                                   ///< links), for messages and results; may be empty
};

/// The general-chain form of a DH table (the same kinematics to rounding; it uses the numerical
/// IK instead of the closed form). Throws InvalidArgument when `dh` has no DH joints.
SerialArmParameters chainFromDh(const SerialArmParameters& dh);

/// Settings of the numerical inverse kinematics (general chains).
struct NumericalIkOptions {
  int max_iterations = 100;       ///< per start
  int starts = 8;                 ///< the reference, then starts-1 spread inside the limits
  double tolerance = 1e-12;       ///< converged when the residual is below this
  double accept = 1e-10;          ///< a start counts as a solution when its residual is below this
  double initial_damping = 1e-3;  ///< Levenberg-Marquardt damping lambda^2 at each start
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
  /// Numerical IK only: the pose residual of the best start, sqrt(|dp|^2 + |dtheta|^2) (m and rad
  /// mixed, dtheta the rotation vector of bRe_target bRe^T); 0 for the closed form.
  double residual = 0.0;
};

class SerialArm {
 public:
  /// Validates the parameters: 1..kMaxArmJoints joints, finite values, q_min < q_max,
  /// qdot_max > 0. Throws InvalidArgument naming the joint and the field.
  /// A chain (parameters.chain) is checked the same way: finite origins, unit axes (normalised
  /// when within 1e-6 of unit length, refused otherwise), q_min < q_max except for Continuous
  /// joints, qdot_max > 0, effort_max > 0.
  explicit SerialArm(SerialArmParameters parameters);

  const std::string& name() const { return p_.name; }
  int dof() const { return n_; }
  /// True when the arm was described by a DH table (parameters().joints), false for a chain.
  bool isDh() const { return !p_.joints.empty(); }
  /// Joint i = 0 .. dof() - 1 (the first joint is 0) of a DH arm. Throws IndexError (core/error.hpp)
  /// for another i, InvalidArgument for a chain arm (isDh() false).
  const DhJoint& joint(int i) const {
    if (!isDh()) throw InvalidArgument("SerialArm '" + p_.name + "': joint(): not a DH arm");
    return p_.joints[static_cast<std::size_t>(checkedIndex("SerialArm::joint", "i", i, n_))];
  }
  /// How joint i moves (Revolute for every joint of a DH arm).
  JointType jointType(int i) const {
    return type_[static_cast<std::size_t>(checkedIndex("SerialArm::jointType", "i", i, n_))];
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

  /// True when the closed-form IK applies: a DH arm of 6 joints, a spherical wrist (a_4 = a_5 =
  /// d_5 = 0), alpha_1, alpha_3, alpha_4, alpha_5 = +-pi/2, alpha_2 = 0, a_2 > 0 and a_3, d_4 not
  /// both 0.
  bool ikSupported() const { return ik_reason_.empty(); }
  /// Empty when ikSupported(), otherwise why not.
  const std::string& ikSupportReason() const { return ik_reason_; }
  /// True for a chain arm (isDh() false): ikAll and ikNearest use the numerical IK.
  bool ikNumerical() const { return !isDh(); }
  /// An inverse kinematics is available: ikSupported() or ikNumerical().
  bool hasIk() const { return ikSupported() || ikNumerical(); }
  /// Settings of the numerical IK (chain arms).
  const NumericalIkOptions& numericalIkOptions() const { return ik_options_; }
  /// Throws InvalidArgument naming the field when a setting is out of range (iterations and
  /// starts in 1..1000, tolerances and damping finite and > 0).
  void setNumericalIkOptions(const NumericalIkOptions& o);

  /// DH arms with ikSupported(): every closed-form solution of bMe (up to 2 shoulder x 2 elbow x
  /// 2 wrist). Chain arms (ikNumerical()): the distinct solutions (max |dq| > 1e-6) found by the
  /// damped least squares from the reference and numericalIkOptions().starts - 1 further starts
  /// spread inside the limits (deterministic), up to 8, nearest to q_ref first; not necessarily
  /// every solution there is. Their branch is the default {+1, +1, +1} (no branch signs for a
  /// general chain), `residual` the best start's. Joint angles are
  /// chosen among their 2 pi multiples as `limits` says, nearest to q_ref (size dof()). At a
  /// singularity (wrist centre on the z_0 axis, theta_5 = 0 or pi) the free angle is taken from
  /// q_ref. IkSolutions::status:
  ///   Ok                  at least one solution is listed
  ///   OutOfReach          no branch reaches the wrist centre (too far, too close, or behind the
  ///                       shoulder offset); numerical: no start converged below
  ///                       numericalIkOptions().accept, with or without the limits
  ///   OutsideJointLimits  reachable, but with Enforce no branch has all its angles in the limits;
  ///                       numerical: some start converged only when the limits were ignored
  ///   NotSupported        a DH arm without closed-form IK (ikSupportReason())
  ///   InvalidInput        q_ref not of size dof() or not finite, or a non-finite pose
  IkSolutions ikAll(const Pose& bMe, const JointVector& q_ref, IkLimits limits = IkLimits::Enforce) const;

  /// The solution nearest to q_ref (Euclidean distance in joint space), written to q.
  /// Returns Ok, OutOfReach, OutsideJointLimits (Enforce only), NotSupported or InvalidInput;
  /// q is left unchanged unless Ok. `branch` (optional) receives the branch chosen. For a chain
  /// arm the solve starts at q_ref and, when that start converges, returns it (the continuation
  /// of a trajectory, a few microseconds); otherwise the nearest of ikAll's. `residual`
  /// (optional) receives the pose residual (0 for the closed form).
  IkStatus ikNearest(const Pose& bMe, const JointVector& q_ref, JointVector& q,
                        IkLimits limits = IkLimits::Enforce, IkBranch* branch = nullptr,
                        double* residual = nullptr) const;

  /// An upper bound of the distance from the base origin to any point p fixed in the flange:
  /// the closed-form arms' wristCentreReach() + |p - wristCentreInFlange()|; for a chain the sum
  /// of its fixed translations' lengths, its prismatic strokes and |p| (conservative).
  double reachBound(const Vector3d& p_flange) const;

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
  /// Checks parameters().chain and fills the general form from it (constructor).
  void initChain();
  /// One pass of the chain: T[0] = frame 0 ... T[n] = bMe.
  void frames(const JointVector& q, std::array<Pose, kMaxArmJoints + 1>& T) const;
  /// frame (i-1) -> frame i at the joint value q_i.
  Pose motion(int i, double qi) const;
  /// Damped least squares from q (in place); returns the final residual.
  double solveFrom(const Pose& bMe, JointVector& q, bool enforce) const;
  /// Each revolute angle to its theta + 2 pi k nearest q_ref (inside the limits with `enforce`);
  /// false when a joint has no such value.
  bool unwrapSolution(JointVector& q, const JointVector& q_ref, bool enforce) const;
  IkSolutions ikAllNumerical(const Pose& bMe, const JointVector& q_ref, IkLimits limits) const;

  SerialArmParameters p_;
  int n_ = 0;
  JointVector q_min_, q_max_, qdot_max_;
  std::string ik_reason_;
  // The general form both descriptions are turned into (fixed capacity).
  Pose base_ = Pose::Identity();                 ///< frame 0 in b
  std::array<Pose, kMaxArmJoints> fixed_{};      ///< F_i
  std::array<Vector3d, kMaxArmJoints> axis_{};   ///< u_i in frame i-1
  std::array<double, kMaxArmJoints> offset_{};   ///< theta_offset (DH), 0 for a chain
  std::array<JointType, kMaxArmJoints> type_{};
  std::array<bool, kMaxArmJoints> z_axis_{};     ///< u_i = +z exactly (the DH form)
  NumericalIkOptions ik_options_;
};

/// The joint vector of a std::initializer of values in degrees (convenience for tests and
/// scenario files).
JointVector jointsFromDegrees(std::initializer_list<double> deg);

}  // namespace vservo
