#include "vservo/control/saturation.hpp"

#include <cmath>

namespace vservo {

std::string VelocityLimits::validate() const {
  if (!std::isfinite(linear) || linear < 0.0) return "linear: must be a finite number >= 0 (m/s)";
  if (!std::isfinite(angular) || angular < 0.0)
    return "angular: must be a finite number >= 0 (rad/s)";
  return {};
}

double saturateTwist(Twist& cV, const VelocityLimits& limits) {
  double scale = 1.0;
  const double nv = cV.head<3>().norm();
  const double nw = cV.tail<3>().norm();
  if (limits.linear > 0.0 && nv > limits.linear) scale = std::min(scale, limits.linear / nv);
  if (limits.angular > 0.0 && nw > limits.angular) scale = std::min(scale, limits.angular / nw);
  if (scale < 1.0) cV *= scale;
  return scale;
}

}  // namespace vservo
