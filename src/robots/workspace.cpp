#include "vservo/robots/workspace.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {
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
  if (!std::isfinite(azimuth_min) || azimuth_min < -kPi - kAngleTol || azimuth_min > kPi + kAngleTol)
    return "azimuth_min: must be in [-180, 180] deg";
  if (!std::isfinite(azimuth_max)) return "azimuth_max: must be finite";
  if (!(azimuth_min < azimuth_max)) return "azimuth_min: must be below azimuth_max";
  if (azimuth_max - azimuth_min > 2 * kPi + kAngleTol)
    return "azimuth_max: at most 360 deg above azimuth_min (a range may cross 180 deg, e.g. [90, 270])";
  return {};
}

WorkspaceBounds defaultWorkspace(const SerialArm& arm, const Pose& eMc) {
  WorkspaceBounds w;
  w.radius_max = arm.reachBound(eMc.translation());
  return w;
}

bool WorkspaceBounds::fullAzimuth() const { return azimuth_max - azimuth_min >= 2 * kPi - 1e-9; }

Vector3d workspaceCoordinates(const WorkspaceBounds& w, const Vector3d& p) {
  Vector3d g = polarCoordinates(p, w.centre);
  if (g(0) == 0.0) return g;
  const double mid = 0.5 * (w.azimuth_min + w.azimuth_max);
  double a = g(2) - mid;  // in (-3 pi, 3 pi): into (-pi, pi]
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  g(2) = mid + a;
  return g;
}

Vector3d polarCoordinates(const Vector3d& p, const Vector3d& centre) {
  const Vector3d d = p - centre;
  const double R = d.norm();
  if (R == 0.0) return Vector3d::Zero();
  return {R, std::atan2(d.z(), std::hypot(d.x(), d.y())), std::atan2(d.y(), d.x())};
}

double workspaceMargin(const WorkspaceBounds& w, const Vector3d& p) { return workspacePosition(w, p).nearestMargin(); }

WorkspacePosition workspacePosition(const WorkspaceBounds& w, const Vector3d& p) {
  WorkspacePosition r;
  r.polar = workspaceCoordinates(w, p);
  const Vector3d& g = r.polar;
  r.margin = {w.radius_max - g(0), g(1) - w.elevation_min, w.elevation_max - g(1), g(2) - w.azimuth_min,
              w.azimuth_max - g(2)};
  if (w.fullAzimuth()) {
    r.margin[static_cast<std::size_t>(WorkspaceBound::AzimuthMin)] = kInf;
    r.margin[static_cast<std::size_t>(WorkspaceBound::AzimuthMax)] = kInf;
  }
  std::size_t k = 0;
  for (std::size_t i = 1; i < r.margin.size(); ++i)
    if (r.margin[i] < r.margin[k]) k = i;
  r.nearest = static_cast<WorkspaceBound>(k);
  return r;
}

std::string describeWorkspacePosition(const WorkspaceBounds& w, const Vector3d& p) {
  const WorkspacePosition r = workspacePosition(w, p);
  const double m = r.nearestMargin();
  const bool out = m < 0.0;
  auto f = [](double v, const char* unit) { return formatNumber(v, unit, 3); };
  std::string quantity, value, bound, field, side;
  switch (r.nearest) {
    case WorkspaceBound::RadiusMax:
      quantity = "distance from the centre";
      value = f(r.polar(0), "m");
      bound = "the maximum " + f(w.radius_max, "m");
      field = "workspace.radius_max_m";
      side = out ? f(-m, "m") + " beyond" : f(m, "m") + " inside";
      break;
    case WorkspaceBound::ElevationMin:
    case WorkspaceBound::ElevationMax: {
      const bool lo = r.nearest == WorkspaceBound::ElevationMin;
      quantity = "elevation";
      value = f(r.polar(1) * kDegPerRad, "deg");
      bound = std::string(lo ? "the minimum " : "the maximum ") + f((lo ? w.elevation_min : w.elevation_max) * kDegPerRad, "deg");
      field = "workspace.elevation_deg";
      side = f(std::abs(m) * kDegPerRad, "deg") + (out ? (lo ? " below" : " above") : (lo ? " above" : " below"));
      break;
    }
    case WorkspaceBound::AzimuthMin:
    case WorkspaceBound::AzimuthMax: {
      const bool lo = r.nearest == WorkspaceBound::AzimuthMin;
      quantity = "azimuth";
      value = f(r.polar(2) * kDegPerRad, "deg");
      bound = std::string(lo ? "the minimum " : "the maximum ") + f((lo ? w.azimuth_min : w.azimuth_max) * kDegPerRad, "deg");
      field = "workspace.azimuth_deg";
      side = f(std::abs(m) * kDegPerRad, "deg") + (out ? (lo ? " below" : " above") : (lo ? " above" : " below"));
      break;
    }
  }
  return (out ? "" : "nearest bound: ") + quantity + " " + value + ", " + side + " " + bound + " (" + field + ")";
}

}  // namespace vservo
