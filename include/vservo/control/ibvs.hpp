// vservo/control/ibvs.hpp - classic image-based visual servoing with point features.
//
//   e = s - s*                        (s: stacked normalised point coordinates, 2n)
//   cV = -lambda L^+ e                (cV: camera twist in the camera frame, m/s and rad/s)
// with L the stacked point interaction matrix (features/point.hpp) taken at the current
// features (L(s, Z)), at the desired ones (L(s*, Z*)) or at their mean ((L + L*)/2), and lambda
// the constant `lambda` or, when `adaptive` is set, lambda(|L^+ e|_inf) of that adaptive gain
// (control/gain.hpp, ViSP's vpAdaptiveGain). The stacked task (control/task.hpp) gives the same
// twist on points; this is its fast path.
//
// Model/data split: PointIbvsSettings is the immutable description, PointIbvs owns the
// preallocated workspace for n points. step() allocates nothing and never throws;
// on bad input (NaN, non-positive depth) or a singular L it returns a status and a zero twist.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "vservo/control/gain.hpp"
#include "vservo/control/least_squares.hpp"
#include "vservo/core/status.hpp"
#include "vservo/core/types.hpp"

namespace vservo {

enum class InteractionAt { Current, Desired, Mean };

constexpr std::string_view toString(InteractionAt v) {
  switch (v) {
    case InteractionAt::Current: return "current";
    case InteractionAt::Desired: return "desired";
    case InteractionAt::Mean: return "mean";
  }
  return "current";
}

struct PointIbvsSettings {
  double lambda = 0.5;  ///< gain, 1/s (when `adaptive` is not set)
  /// An adaptive gain instead of `lambda` (control/gain.hpp).
  std::optional<AdaptiveGain> adaptive;
  InteractionAt interaction = InteractionAt::Current;
  InverseSettings inverse;
  std::string validate() const;
};

class PointIbvs {
 public:
  using StackedL = Eigen::Matrix<double, Eigen::Dynamic, 6>;

  /// Preallocates for n_points >= 1 points. Throws InvalidArgument on bad settings.
  PointIbvs(const PointIbvsSettings& settings, Eigen::Index n_points);

  /// Desired features: normalised points (2 x n) and their depths Z* (metres, used by the
  /// Desired and Mean interaction choices). Throws InvalidArgument on a size mismatch or a
  /// non-finite / non-positive value (setup, not loop).
  void setDesired(const Eigen::Matrix2Xd& xy_star, const Eigen::VectorXd& Z_star);

  /// One control-law evaluation from the current normalised points (2 x n) and the depth
  /// estimates Z (n, metres). Writes cV (camera frame). Returns
  ///   Ok
  ///   NotFinite     a NaN or Inf in xy or Z, or in the result
  ///   FeatureLost   a depth Z_i <= 0 (the point is behind the camera)
  ///   Singular      L has rank < min(2n, 6), or a condition number above inverse.max_condition
  ///                 (not with DampedLeastSquares)
  ///   InvalidInput  setDesired() was never called, or xy or Z does not have n columns /
  ///                 entries (a programming error)
  /// and a zero cV whenever it is not Ok.
  StepStatus step(const Eigen::Matrix2Xd& xy, const Eigen::VectorXd& Z, Twist& cV);
  /// Whether setDesired() was called (step() refuses to run before: there is no goal).
  bool hasDesired() const { return has_desired_; }

  const PointIbvsSettings& settings() const { return settings_; }
  Eigen::Index size() const { return n_; }
  StepStatus lastStatus() const { return status_; }             ///< of the last step()
  const Eigen::VectorXd& error() const { return e_; }            ///< e = s - s*
  const StackedL& interactionMatrix() const { return L_; }      ///< L used at the last step
  const InverseReport& inverseReport() const { return solver_.report(); }
  const Eigen::Matrix2Xd& desired() const { return xy_star_; }
  /// The gain of the last step (1/s): lambda, or the adaptive gain's value.
  double gainUsed() const { return lambda_; }

 private:
  StepStatus stepImpl(const Eigen::Matrix2Xd& xy, const Eigen::VectorXd& Z, Twist& cV);
  PointIbvsSettings settings_;
  Eigen::Index n_;
  StepStatus status_ = StepStatus::Ok;
  bool has_desired_ = false;
  Eigen::Matrix2Xd xy_star_;
  Eigen::VectorXd Z_star_;
  StackedL L_;
  StackedL L_star_;  // cached L(s*, Z*)
  Eigen::VectorXd e_;
  Eigen::VectorXd rhs_;
  LeastSquares<6> solver_;
  Vector6d x_;
  double lambda_ = kNaN;
};

/// Stacks the point interaction matrices of the n points (xy 2 x n, Z n) into L (2n x 6,
/// preallocated). Other sizes are a programming error: L is set to NaN.
void stackPointInteraction(const Eigen::Matrix2Xd& xy, const Eigen::VectorXd& Z,
                           Eigen::Matrix<double, Eigen::Dynamic, 6>& L);

}  // namespace vservo
