// vservo/robots/i4r.hpp - the I4R parallel robot (Krut et al.; Dallej, Andreff, Martinet 2007).
//
// Four identical chains. Motor i at P_i turns arm i about the fixed axis z_pi by q_i; the arm of
// length l ends at A_i = P_i + l x_pi. The forearm is a parallelogram of two rods of length L,
// [A_i1 B_i1] and [A_i2 B_i2], offset by -H/2 and +H/2 along z_pi from the fictive leg [A_i B_i].
// The travelling plate carries the end effector E and turns it about the fixed axis z_e (parallel
// to z_b) by theta through a rack and pinion: the plate parts translate relatively by
// T = K theta along x_b, and B_i = E + EB_i - eps_i K theta x_b (eps_1 = eps_2 = 1,
// eps_3 = eps_4 = 0).
//
// Frames and units: everything in this header is in the robot base frame b (origin at the centre
// of the motor plane, z_b up), metres and radians. The arm direction is
//   x_pi(q) = cos(q) e1_i + sin(q) (z_pi x e1_i),  y_pi = z_pi x x_pi,
// with e1_i the arm direction at q = 0 (q > 0 lowers the arm for the default geometry).
// Reduced end-effector velocity V = (v_E, w_z): translation of E (m/s) and rotation rate about
// z_e (rad/s).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "vservo/core/status.hpp"
#include "vservo/core/types.hpp"

namespace vservo {

struct I4rLeg {
  Vector3d P = Vector3d::Zero();    ///< motor point P_i (m)
  Vector3d z_p = Vector3d::UnitY();  ///< motor axis z_pi (unit)
  Vector3d e1 = Vector3d::UnitX();   ///< arm direction at q = 0 (unit, orthogonal to z_p)
  Vector3d EB = Vector3d::Zero();    ///< E -> B_i at theta = 0 (m)
  double eps = 0.0;                  ///< 1 if B_i moves with the rack (legs 1, 2), else 0
};

/// The four legs of the simulated geometry of docs/i4r.md (base frame, metres).
std::array<I4rLeg, 4> defaultI4rLegs();

/// Immutable geometric description of an I4R. Validate once with validate(). A default-
/// constructed model is the simulated geometry of docs/i4r.md ("The model": the prototype's
/// numbers are unpublished): it validates.
struct I4rModel {
  std::array<I4rLeg, 4> legs = defaultI4rLegs();
  double l = 0.4;       ///< arm length (m)
  double L = 1.0;       ///< forearm rod length (m)
  double H = 0.1;       ///< parallelogram width: distance between the two rods (m)
  double R = 0.01;      ///< rod radius (m)
  double K = 0.02;      ///< rack-and-pinion ratio: T = K theta (m/rad)
  double gamma = 0.2;   ///< B_1 - B_2 = B_3 - B_4 = gamma x_b (m)
  double q_min = -0.5235987755982988;  ///< joint range (rad), default [-30, 90] deg
  double q_max = 1.5707963267948966;

  /// The default geometry (the same as I4rModel{}).
  static I4rModel defaultGeometry() { return I4rModel{}; }

  /// Empty when valid, otherwise "field: reason" (lengths > 0, unit orthogonal axes, gamma
  /// consistent with the plate offsets, q_min < q_max, ...).
  std::string validate() const;
};

/// End-effector pose: position of E in the base frame (m) and rotation theta about z_e (rad).
struct I4rPose {
  Vector3d E = Vector3d::Zero();
  double theta = 0.0;
};

using JointVector4 = Eigen::Vector4d;

// Legs are indexed i = 0..3 and rods j = 0..1: another index (a programming error) gives NaN
// vectors, never another leg's values.

/// Arm direction x_pi(q) (base frame).
Vector3d armDirection(const I4rModel& m, int i, double q);

/// The fictive leg's end points A_i (arm tip) and B_i (plate attachment), base frame.
Vector3d armTip(const I4rModel& m, int i, double q);
Vector3d plateAttachment(const I4rModel& m, int i, const I4rPose& pose);

/// Rod j (0 or 1) of forearm i: A_i(j+1) = A_i -/+ (H/2) z_pi, B likewise.
struct Rod {
  Vector3d A;
  Vector3d B;
};
Rod rod(const I4rModel& m, int i, int j, double q, const I4rPose& pose);

/// Inverse kinematics (E, theta) -> q with the consistent "elbow out" branch
/// q_i = phi_i - acos(c_i / r_i) (the one inside the joint range for the default geometry).
/// Returns
///   Ok                  q written, inside [q_min, q_max]
///   OutOfReach          a leg cannot close (|B_i - P_i| out of the arm + forearm range); the
///                       legs before it are written
///   OutsideJointLimits  a solution that leaves [q_min, q_max] (q is still written)
///   InvalidInput        a model that does not validate or a non-finite pose (q untouched)
IkStatus inverseKinematics(const I4rModel& m, const I4rPose& pose, JointVector4& q);

/// The two assembly modes of the closed chains: for joint angles q, the plate solves
/// |B_i - A_i| = L either below the arm tips (the working mode of the geometry, z_b up: the
/// forearms hang down) or mirrored above them (the plate above the motors). Which one: the sign of
/// the mean over the legs of (B_i - A_i) . z_b.
enum class I4rAssembly { Below, Above };

constexpr std::string_view toString(I4rAssembly a) {
  switch (a) {
    case I4rAssembly::Below: return "below";
    case I4rAssembly::Above: return "above";
  }
  return "below";
}

struct FkResult {
  bool converged = false;
  int iterations = 0;
  double residual = 0.0;  ///< max_i | |B_i - A_i| - L | (m)
  I4rPose pose;
  I4rAssembly assembly = I4rAssembly::Below;  ///< the mode the solution is in (when converged)
  /// Converged in the working mode (Below). A solution Above is the mirrored assembly: a real I4R
  /// cannot reach it from its working mode; treat it as a failure.
  bool working() const { return converged && assembly == I4rAssembly::Below; }
};

/// Forward kinematics q -> (E, theta) by Newton's method on the four closure equations
/// |B_i(E, theta) - A_i(q_i)|^2 = L^2, started from `guess`. Fails (converged = false) when the
/// closure Jacobian is singular or the residual does not drop below `tolerance` in max_iter
/// steps. Newton converges to the assembly mode nearest to the guess: give the last known pose
/// (warm start, as the simulation does at every joint step) or workingModeGuess(); a guess above
/// the arm tips (I4rPose{}: E at the motor plane's centre is between the two modes) may converge
/// to the mirrored assembly, which FkResult::assembly reports: Below (the working mode) or Above
/// (mirrored: treat it as a failure, FkResult::working()); not meaningful unless converged. A NaN
/// or Inf in q or in the guess, or a residual that becomes non-finite, is a failure (converged =
/// false). The model must validate (not checked here: this runs at every joint step).
FkResult forwardKinematics(const I4rModel& m, const JointVector4& q, const I4rPose& guess,
                           double tolerance = 1e-12, int max_iter = 50);

/// A guess in the working mode for joint angles q: E one forearm length below the mean of the
/// arm tips (less the plate offsets), theta = 0.
I4rPose workingModeGuess(const I4rModel& m, const JointVector4& q);

/// Forward kinematics from workingModeGuess(m, q): converged solutions are normally Below;
/// FkResult::assembly still says Above if Newton lands in the mirrored mode.
FkResult forwardKinematics(const I4rModel& m, const JointVector4& q);

/// G_i = [I_3, -eps_i K x] (3x4): d/dt B_i = G_i V, with x the x_b axis in the frame of V.
Eigen::Matrix<double, 3, 4> plateInteraction(double eps, double K, const Vector3d& x_b);

/// Row i of the inverse differential model (eq 13): q_dot_i = D_i V with
/// D_i = [u^T, -eps K u^T x_b] / (l y_p^T u). All vectors in the frame of V.
Eigen::Matrix<double, 1, 4> inverseDifferentialRow(double eps, double K, double l, const Vector3d& u,
                                                   const Vector3d& y_p, const Vector3d& x_b);

/// M_i (eq 18): u_dot = M_i V with M_i = (1/L) (I - y_p u^T / (y_p^T u)) G_i.
Eigen::Matrix<double, 3, 4> legDirectionInteraction(double eps, double K, double L, const Vector3d& u,
                                                    const Vector3d& y_p, const Vector3d& x_b);

/// D_inv (4x4) of the true robot at (q, pose), base frame: q_dot = D_inv V.
Eigen::Matrix4d inverseDifferentialModel(const I4rModel& m, const JointVector4& q, const I4rPose& pose);

}  // namespace vservo
