// vservo/control/aibvs.hpp - acceleration-command IBVS (AIBVS, Keshmiri, Xie & Mohebbi 2014, the
// stage-4 controller of Keshmiri & Xie) for point features.
//
//   e = s - s*                      s: stacked normalised point coordinates (2n), s* constant
//   e_dot = L cV                    L = L(s, Z), the stacked point interaction (features/point.hpp)
//   s_ddot = L cA + L_dot cV        cA = d(cV)/dt, the rate of the twist components in the
//                                   (moving) camera frame; L_dot from pointInteractionRate with
//                                   (x_dot, y_dot) = L_i cV and Z_dot = -v_z + Z (x w_y - y w_x)
// Imposing e_ddot + K_v e_dot + K_p e = 0 gives the command
//   cA = L^+ (-K_p e - K_v L cV - L_dot cV),       K_v = 2 sqrt(K_p) by default (critical damping)
// With 2n > 6 the second-order error dynamics hold exactly for the component of the right-hand
// side in the range of L (as e_dot = -lambda e does for classic IBVS).
//
// Frames and units: camera frame c; cV in m/s and rad/s, cA in m/s^2 and rad/s^2; K_p in 1/s^2,
// K_v in 1/s; depths in metres. At joint level the caller maps cA to q_ddot = J^+ (A_e - J_dot q_dot).
//
// Model/data split as PointIbvs (control/ibvs.hpp): AibvsSettings is the immutable description,
// PointAibvs owns the preallocated workspace for n points. step() allocates nothing
// and never throws; on bad input (NaN, non-positive depth) or a singular L it returns a status and
// a zero acceleration.
#pragma once

#include <optional>
#include <string>

#include "vservo/control/least_squares.hpp"
#include "vservo/core/status.hpp"
#include "vservo/core/types.hpp"

namespace vservo {

struct AibvsSettings {
  double kp = 1.0;                ///< K_p, 1/s^2 (> 0)
  std::optional<double> kv;       ///< K_v, 1/s (>= 0); unset: 2 sqrt(K_p), critically damped
  InverseSettings inverse;
  /// Empty when valid, otherwise "field: reason".
  std::string validate() const;
  double dampingGain() const;     ///< the K_v in use
};

class PointAibvs {
 public:
  using StackedL = Eigen::Matrix<double, Eigen::Dynamic, 6>;

  /// Preallocates for n_points >= 1 points. Throws InvalidArgument on bad settings.
  PointAibvs(const AibvsSettings& settings, Eigen::Index n_points);

  /// Desired normalised points (2 x n). Throws InvalidArgument on a size mismatch or a
  /// non-finite value (setup, not loop).
  void setDesired(const Eigen::Matrix2Xd& xy_star);

  /// One evaluation from the current normalised points (2 x n), their depths Z (n, metres) and
  /// the current camera twist cV (camera frame). Writes cA (camera frame). Returns
  ///   Ok
  ///   NotFinite     a NaN or Inf in xy, Z or cV, or in the result
  ///   FeatureLost   a depth Z_i <= 0 (the point is behind the camera)
  ///   Singular      L has rank < min(2n, 6), or a condition number above inverse.max_condition
  ///   InvalidInput  setDesired() was never called, or xy or Z does not have n columns /
  ///                 entries (a programming error)
  /// and a zero cA whenever it is not Ok.
  StepStatus step(const Eigen::Matrix2Xd& xy, const Eigen::VectorXd& Z,
                               const Twist& cV, Twist& cA);
  /// Whether setDesired() was called (step() refuses to run before: there is no goal).
  bool hasDesired() const { return has_desired_; }

  const AibvsSettings& settings() const { return settings_; }
  Eigen::Index size() const { return n_; }
  StepStatus lastStatus() const { return status_; }             ///< of the last step()
  const Eigen::VectorXd& error() const { return e_; }          ///< e = s - s*
  const Eigen::VectorXd& errorRate() const { return e_dot_; }  ///< e_dot = L cV
  const StackedL& interactionMatrix() const { return L_; }     ///< L at the last step
  const StackedL& interactionRate() const { return L_dot_; }   ///< L_dot at the last step
  const InverseReport& inverseReport() const { return solver_.report(); }
  const Eigen::Matrix2Xd& desired() const { return xy_star_; }

 private:
  StepStatus stepImpl(const Eigen::Matrix2Xd& xy, const Eigen::VectorXd& Z, const Twist& cV, Twist& cA);
  AibvsSettings settings_;
  StepStatus status_ = StepStatus::Ok;
  bool has_desired_ = false;
  double kv_;
  Eigen::Index n_;
  Eigen::Matrix2Xd xy_star_;
  StackedL L_;
  StackedL L_dot_;
  Eigen::VectorXd e_;
  Eigen::VectorXd e_dot_;
  Eigen::VectorXd rhs_;
  LeastSquares<6> solver_;
  Vector6d x_;
};

}  // namespace vservo
