// vservo/control/saturation.hpp - velocity saturation, an explicit step after the control law.
//
// Twists are (v, w) in m/s and rad/s. Saturation scales the whole twist by one factor so that
// no component group exceeds its limit: the direction of motion is kept (a per-axis clip would
// bend the trajectory).
#pragma once

#include <string>

#include "vservo/core/types.hpp"

namespace vservo {

struct VelocityLimits {
  double linear = 0.0;   ///< max |v| (m/s); 0 disables
  double angular = 0.0;  ///< max |w| (rad/s); 0 disables
  std::string validate() const;
  bool enabled() const { return linear > 0.0 || angular > 0.0; }
};

/// Scales cV in place so that |v| <= limits.linear and |w| <= limits.angular (Euclidean norms).
/// Returns the scale factor applied (1 when nothing was saturated).
double saturateTwist(Twist& cV, const VelocityLimits& limits);

/// Per-component version for vectors of any size: scales x uniformly so that |x_i| <= max_abs_i
/// for every i with max_abs_i > 0. Returns the scale factor.
template <typename Derived, typename DerivedLimits>
double saturateUniform(Eigen::MatrixBase<Derived>& x, const Eigen::MatrixBase<DerivedLimits>& max_abs) {
  double scale = 1.0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double m = max_abs(i);
    if (m > 0.0 && std::abs(x(i)) * scale > m) scale = m / std::abs(x(i));
  }
  if (scale < 1.0) x *= scale;
  return scale;
}

}  // namespace vservo
