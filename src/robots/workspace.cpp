#include "vservo/robots/workspace.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "vservo/core/error.hpp"

namespace vservo {

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kAngleTol = 1e-12;
}  // namespace

std::string WorkspaceBounds::validate() const {
  if (!centre.allFinite()) return "centre: must be finite";
  if (!std::isfinite(radius_max) || radius_max <= 0.0) return "radius_max: must be a finite number > 0 (m)";
  if (!std::isfinite(elevation_min) || elevation_min < -kPi / 2 - kAngleTol)
    return "elevation_min: must be >= -90 deg";
  if (!std::isfinite(elevation_max) || elevation_max > kPi / 2 + kAngleTol)
    return "elevation_max: must be <= 90 deg";
  if (!(elevation_min < elevation_max)) return "elevation_min: must be below elevation_max";
  if (!std::isfinite(azimuth_min) || azimuth_min < -kPi - kAngleTol) return "azimuth_min: must be >= -180 deg";
  if (!std::isfinite(azimuth_max) || azimuth_max > kPi + kAngleTol) return "azimuth_max: must be <= 180 deg";
  if (!(azimuth_min < azimuth_max)) return "azimuth_min: must be below azimuth_max";
  return {};
}

WorkspaceBounds defaultWorkspace(const SerialArm& arm, const Pose& eMc) {
  if (!arm.ikSupported())
    throw InvalidArgument("defaultWorkspace: arm '" + arm.name() + "' has no wrist centre (" +
                          arm.ikSupportReason() + ")");
  WorkspaceBounds w;
  w.radius_max = arm.wristCentreReach() + (eMc.translation() - arm.wristCentreInFlange()).norm();
  return w;
}

Vector3d polarCoordinates(const Vector3d& p, const Vector3d& centre) {
  const Vector3d d = p - centre;
  const double R = d.norm();
  if (R == 0.0) return Vector3d::Zero();
  return {R, std::atan2(d.z(), std::hypot(d.x(), d.y())), std::atan2(d.y(), d.x())};
}

double workspaceMargin(const WorkspaceBounds& w, const Vector3d& p) {
  const Vector3d g = polarCoordinates(p, w.centre);
  return std::min({w.radius_max - g(0), g(1) - w.elevation_min, w.elevation_max - g(1),
                   g(2) - w.azimuth_min, w.azimuth_max - g(2)});
}

}  // namespace vservo
