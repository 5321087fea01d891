// vservo/robots/hexapod.hpp - the Gough-Stewart platform (6-UPS hexapod): its description, its
// kinematics, and the vision-based models of its legs (Andreff, Marchadier, Martinet 2005;
// Andreff, Dallej, Martinet 2007; the equations re-derived in docs/hexapod.md).
//
// The robot. Six legs; leg i is a cylinder of radius R whose axis runs from the base joint centre
// b_i (fixed to the base) to the platform joint centre p_i (fixed to the platform); its actuated
// length is q_i = |p_i - b_i| and its direction u_i = (p_i - b_i) / q_i, so p_i = b_i + q_i u_i.
// The base joints are universal joints, the platform joints spherical (6-UPS): the leg is free to
// turn about its own axis, which the image of a cylinder does not see.
//
// Frames and units: base frame b (origin and z_b as the designer chose: for the shipped geometry
// the centre of the base joints, z_b up), platform frame p (the platform joints in it), camera
// frame c when a function says so. bMp is the platform pose. Metres, radians, seconds.
//
// Twists. A platform twist tau = (V, W) is expressed in one frame a and taken at a's origin: V is
// the velocity of the platform point that coincides with a's origin, W the angular velocity, so
// that a platform point x (frame a) moves with x_dot = V + W x x. Every function below that takes
// points in a frame works in that frame (the base frame for the simulator, the camera frame for
// the controller: the equations are the same).
//   inverse differential model   q_dot_i = u_i^T V + (b_i x u_i)^T W   (only base-side b_i)
//   leg direction                u_dot_i = (1/q_i) (I - u_i u_i^T) [I, -[p_i]x] tau
//   edge normal (cylinder_edge)  n_dot_ik = Rm(n_ik, u_i, b_i) u_dot_i   (b_i is fixed on the axis)
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "vservo/core/status.hpp"
#include "vservo/core/types.hpp"
#include "vservo/core/units.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/robots/i4r_rod_image.hpp"

namespace vservo {

using LegVector = Vector6d;  ///< one value per leg (leg lengths in m, leg speeds in m/s)
using Matrix36d = Eigen::Matrix<double, 3, 6>;

/// Immutable description of a hexapod, validated once (validate()). A default-constructed model
/// is the shipped geometry of docs/hexapod.md ("The shipped geometry"); it validates.
struct HexapodModel {
  std::array<Vector3d, 6> base_points;      ///< b_i, base frame (m)
  std::array<Vector3d, 6> platform_points;  ///< p_i, platform frame (m)
  double leg_radius = 0.025;                ///< R (m)
  double q_min = 0.75;                      ///< shortest leg (m)
  double q_max = 1.15;                      ///< longest leg (m)
  /// Largest angle between a leg and the base normal z_b at its universal joint (rad), and between
  /// a leg and the platform normal z_p at its spherical joint.
  double base_joint_max = 0.8726646259971648;      // 50 deg
  double platform_joint_max = 0.8726646259971648;  // 50 deg
  double qdot_max = 0.2;  ///< actuator speed limit (m/s)
  Pose home = homePose();  ///< bMp of the home (mid-stroke) pose

  HexapodModel();
  /// The shipped home pose: the platform 0.9 m above the base, parallel to it.
  static Pose homePose();

  /// Empty when valid, otherwise "field: reason": finite numbers, no two base (or platform)
  /// points closer than 1 mm, R > 0, 0 < q_min < q_max, 0 < joint limits <= 90 deg, qdot_max > 0,
  /// and at the home pose: every leg within its stroke and its joint limits, no two legs closer
  /// than 2 R (they would collide), and the inverse differential model not singular.
  std::string validate() const;
};

/// The legs at one platform pose, in the frame of the points given (inverse kinematics).
struct HexapodLegs {
  std::array<Vector3d, 6> b;  ///< base joint centres
  std::array<Vector3d, 6> p;  ///< platform joint centres
  std::array<Vector3d, 6> u;  ///< unit leg directions b_i -> p_i
  LegVector q = LegVector::Zero();  ///< leg lengths (m)
};

/// Inverse kinematics at bMp, base frame: p_i = bMp p_i^p, q_i = |p_i - b_i|, u_i. A leg of zero
/// length gets u_i = NaN.
HexapodLegs hexapodLegs(const HexapodModel& model, const Pose& bMp);

/// Why a pose cannot be reached.
enum class HexapodReach {
  Ok,
  StrokeLimit,      ///< a leg length outside [q_min, q_max]
  BaseJointLimit,   ///< a leg at more than base_joint_max from z_b
  PlatformJointLimit,  ///< a leg at more than platform_joint_max from z_p
  LegCollision,     ///< two legs closer than 2 R
  NotFinite,        ///< a non-finite pose
};
constexpr std::string_view toString(HexapodReach r) {
  switch (r) {
    case HexapodReach::Ok: return "ok";
    case HexapodReach::StrokeLimit: return "stroke_limit";
    case HexapodReach::BaseJointLimit: return "base_joint_limit";
    case HexapodReach::PlatformJointLimit: return "platform_joint_limit";
    case HexapodReach::LegCollision: return "leg_collision";
    case HexapodReach::NotFinite: return "not_finite";
  }
  return "not_finite";
}

/// Whether the pose bMp is reachable: Ok, or the first limit it violates (checked in this order):
/// NotFinite, StrokeLimit, BaseJointLimit, PlatformJointLimit (per leg), LegCollision. On failure
/// `leg` (0-based; the first leg of a colliding pair) and `detail` (a sentence with the numbers, for
/// messages) say why. Allocates only for `detail`.
HexapodReach hexapodReach(const HexapodModel& model, const Pose& bMp, int* leg = nullptr,
                          std::string* detail = nullptr);

/// Smallest distance between the axes (segments b_i p_i) of two different legs (m).
double hexapodMinLegDistance(const HexapodLegs& legs);

/// The inverse differential model J (6x6): q_dot = J tau, row i = [u_i^T, (b_i x u_i)^T], with the
/// b_i, u_i and the twist tau in one frame (see the header comment).
Matrix6d hexapodInverseJacobian(const std::array<Vector3d, 6>& b, const std::array<Vector3d, 6>& u);

/// Forward kinematics from the leg lengths.
enum class HexapodFkStatus {
  Converged,     ///< |q(bMp) - q| <= tolerance
  NotConverged,  ///< the iteration budget ran out
  Singular,      ///< the inverse differential model became singular on the way
  NotFinite,     ///< a non-finite input or iterate
};
constexpr std::string_view toString(HexapodFkStatus s) {
  switch (s) {
    case HexapodFkStatus::Converged: return "converged";
    case HexapodFkStatus::NotConverged: return "not_converged";
    case HexapodFkStatus::Singular: return "singular";
    case HexapodFkStatus::NotFinite: return "not_finite";
  }
  return "not_finite";
}

struct HexapodFkSettings {
  int max_iterations = 30;
  double tolerance_m = 1e-12;  ///< largest |q_i(bMp) - q_i| accepted (m)
};

/// The result of the forward kinematics, with the assembly mode it landed in. Assembly modes are
/// told apart by the sign of det J (J: hexapodInverseJacobian in the base frame), which changes
/// only through a parallel (type-2) singularity, and by the side of the base plane the platform
/// is on (the mirror mode, reflected through the plane of the base joints, has the same leg
/// lengths when those joints are coplanar).
struct HexapodFkResult {
  HexapodFkStatus status = HexapodFkStatus::NotFinite;
  Pose bMp = Pose::Identity();
  int iterations = 0;
  double residual_m = kInf;  ///< max_i |q_i(bMp) - q_i|
  int det_sign = 0;         ///< sign of det J at the solution
  int guess_det_sign = 0;   ///< sign of det J at the guess
  bool platform_above_base = true;  ///< the platform origin on the +z_b side of the base plane
  /// True when the solution is not in the guess's assembly mode (another det J sign, or the other
  /// side of the base plane): never a silent mirror.
  bool assembly_mode_changed = false;
};

/// Newton's method on q(bMp) = q from `guess` (status Converged, NotConverged, Singular or
/// NotFinite: see HexapodFkStatus) (steps bMp <- exp([tau]) bMp with J tau = q - q(bMp),
/// twists in the base frame at its origin). Never throws, never allocates.
HexapodFkResult hexapodForwardKinematics(const HexapodModel& model, const LegVector& q, const Pose& guess,
                                         const HexapodFkSettings& settings = {});

// ---------------------------------------------------------------- vision-based models

/// The closed-form images of the six legs of `robot` at bMp seen with (camera, cMb): each leg's
/// segment [b_i, p_i] as a cylinder of radius leg_radius (robots/i4r_rod_image.hpp imageCylinder:
/// its two edges, edge 1 labelled so that n1 x n2 points from b_i to p_i, and its visible part).
std::array<RodImage, 6> hexapodLegImages(const HexapodModel& robot, const CameraIntrinsics& camera, const Pose& cMb,
                                         const Pose& bMp);

/// A leg's axis seen by the camera (camera frame): its unit direction u (b -> p) and its point B0
/// nearest the optical centre; the Pluecker line is (u, B0 x u).
struct LegLine {
  Vector3d u = Vector3d::Zero();
  Vector3d B0 = Vector3d::Zero();
  Vector3d moment() const { return B0.cross(u); }
};

/// The leg's line from its two edge normals (camera frame, features/cylinder_edge.hpp convention):
/// u = n1 x n2 / |n1 x n2|, and B0 from n1.B0 = -R, n2.B0 = -R, u.B0 = 0. Returns Ok, Singular
/// when |n1 x n2| < min_separation (the two planes coincide: the camera on the cylinder's
/// surface, or a leg seen end-on), NotFinite for a non-finite input or result.
StepStatus legLineFromEdges(const Vector3d& n1, const Vector3d& n2, double R, double min_separation,
                            LegLine& line);

/// M (3x6) with u_dot = M tau: (1/q) (I - u u^T) [I, -[b + q u]x] (b, u, tau in one frame; q > 0).
Matrix36d legDirectionInteraction(const Vector3d& b, const Vector3d& u, double q);

/// L (3x6) with n_dot = L tau for an edge normal n of the leg (b, u, q) of radius R seen by a
/// camera at the origin of the frame: Rm(n, u, b) M (features/cylinder_edge.hpp, eq 33 with the
/// point b fixed on the axis).
Matrix36d edgeNormalInteraction(const Vector3d& n, const Vector3d& b, const Vector3d& u, double q);

/// The platform pose rebuilt from observed leg lines (vision-based forward kinematics): the bMp
/// that puts every used platform joint p_i = bMp p_i^p on its leg's line, by Gauss-Newton on
/// sum_i |(I - u_i u_i^T)(p_i - B0_i)|^2 from `guess` (lines in the base frame). At least 3 legs.
struct HexapodPoseFromLines {
  StepStatus status = StepStatus::NotFinite;  ///< Ok; Singular (rank < 6); KinematicsFailed (no
  ///< convergence in max_iterations); NotFinite; InvalidInput (fewer than 3 legs)
  Pose bMp = Pose::Identity();
  int iterations = 0;
  double rms_distance_m = 0.0;  ///< of the platform joints from their lines
};
/// Its status: Ok, Singular (the legs' lines do not fix the pose: rank < 6), KinematicsFailed (no
/// convergence within max_iterations), NotFinite (a non-finite line or guess), InvalidInput (fewer
/// than 3 legs used).
HexapodPoseFromLines hexapodPoseFromLines(const HexapodModel& model, const std::array<LegLine, 6>& b_lines,
                                          const std::array<bool, 6>& used, const Pose& guess,
                                          int max_iterations = 30, double tolerance_m = 1e-12);

/// Calibration of the base joints from leg observation (Renaud, Andreff, Martinet 2005; Andreff &
/// Martinet 2006): the camera is fixed to the base, so every observed line of leg i, at every
/// pose, passes through the same base joint centre c_b_i (camera frame). Linear least squares over
/// K poses: (sum_k P_k) c_b_i = sum_k P_k B0_k with P_k = I - u_k u_k^T (the point nearest to all
/// the lines). That is all the leg-observation law needs of the robot (with cMb = identity and
/// base_points = c_b_i, HexapodLawModel). No joint value, no platform parameter.
struct BaseJointCalibration {
  StepStatus status = StepStatus::InvalidInput;  ///< Ok; Singular (a leg's lines are (nearly) parallel
                                                 ///< over the poses); NotFinite; InvalidInput (< 2 poses)
  std::array<Vector3d, 6> c_b;      ///< camera frame (m)
  std::array<double, 6> rms_m{};    ///< rms distance of each leg's lines from its point
  std::array<double, 6> condition{};  ///< of each leg's 3x3 system
};
/// `lines[k][i]`: the line of leg i at pose k (camera frame, legLineFromEdges). Returns the
/// struct above: status Ok, Singular, NotFinite or InvalidInput.
BaseJointCalibration calibrateBaseJoints(const std::vector<std::array<LegLine, 6>>& lines,
                                         double max_condition = 1e8);

}  // namespace vservo
