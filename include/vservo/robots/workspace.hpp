// vservo/robots/workspace.hpp - the eye-in-hand arm's workspace as a part of a sphere in polar
// coordinates (Keshmiri & Xie eq 18).
//
// Frames: base frame b of the arm; the point p is the camera origin in b. Units: metres, radians.
//   p - p0 = R (cos(theta) cos(alpha), cos(theta) sin(alpha), sin(theta)),
//   R in [0, R_max], theta (elevation above the base x-y plane) in [theta_min, theta_max],
//   alpha (azimuth about z_b from x_b) in [alpha_min, alpha_max].
// Azimuth: the range may cross the back of the base (alpha_min >= -pi, alpha_min < alpha_max <=
// alpha_min + 2 pi, e.g. [90, 270] deg: 90 .. 180 .. -90 deg); the azimuth of a point is taken in
// the turn centred on the middle of the range (workspaceCoordinates), so that it is continuous
// across +-180 deg inside the range, the seam being opposite the range's middle. A full circle
// (alpha_max - alpha_min = 2 pi, the default [-180, 180] deg) bounds no direction: no seam, no
// azimuth margin (+infinity).
#pragma once

#include <array>
#include <string>
#include <string_view>

#include "vservo/robots/serial_arm.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

/// Bounds of eq 18. Immutable description; validate() once.
struct WorkspaceBounds {
  Vector3d centre = Vector3d::Zero();  ///< p0 in the base frame, m
  double radius_max = 1.0;             ///< R_max, m (> 0)
  double elevation_min = 0.0;          ///< theta_min, rad, >= -pi/2
  double elevation_max = 1.5707963267948966;   ///< theta_max, rad, <= pi/2
  double azimuth_min = -kPi;     ///< alpha_min, rad, in [-pi, pi]
  double azimuth_max = kPi;      ///< alpha_max, rad, in (alpha_min, alpha_min + 2 pi]
  /// The azimuth range is the full circle (every direction).
  bool fullAzimuth() const;
  /// Empty when valid, otherwise "field: reason".
  std::string validate() const;
};

/// Defaults from the arm's reach: centre at the base origin, R_max = the farthest the camera
/// origin can be from it (SerialArm::reachBound(etc): for a closed-form arm wristCentreReach() +
/// |etc - wrist centre|, for a general chain the conservative sum of its link lengths), elevation
/// [0, 90] deg (the half sphere above the mounting plane drawn in the paper's figures), azimuth
/// [-180, 180] deg.
WorkspaceBounds defaultWorkspace(const SerialArm& arm, const Pose& eMc);

/// (R, theta, alpha) of point p about centre (eq 18). At R = 0 the angles are 0.
Vector3d polarCoordinates(const Vector3d& p, const Vector3d& centre);

/// (R, theta, alpha) of p as the bounds of w compare them: polarCoordinates about w.centre with
/// alpha in the turn (mid - pi, mid + pi] around the middle mid of the azimuth range (continuous
/// across +-180 deg inside a range that crosses the back of the base). At R = 0 the angles are 0.
Vector3d workspaceCoordinates(const WorkspaceBounds& w, const Vector3d& p);

/// The five bounds of eq 18, named as in scenario files (workspace.radius_max_m, elevation_deg
/// [min, max], azimuth_deg [min, max]).
enum class WorkspaceBound { RadiusMax, ElevationMin, ElevationMax, AzimuthMin, AzimuthMax };

constexpr std::string_view toString(WorkspaceBound b) {
  switch (b) {
    case WorkspaceBound::RadiusMax: return "radius_max";
    case WorkspaceBound::ElevationMin: return "elevation_min";
    case WorkspaceBound::ElevationMax: return "elevation_max";
    case WorkspaceBound::AzimuthMin: return "azimuth_min";
    case WorkspaceBound::AzimuthMax: return "azimuth_max";
  }
  return "radius_max";
}

/// Where a point is in the workspace: its polar coordinates (workspaceCoordinates) and its margin
/// to each bound (metres for the radius, radians for the angles; negative outside that bound;
/// +infinity for the azimuth bounds of a full circle).
struct WorkspacePosition {
  Vector3d polar = Vector3d::Zero();  ///< R (m), elevation theta (rad), azimuth alpha (rad)
  std::array<double, 5> margin{};     ///< indexed by WorkspaceBound
  WorkspaceBound nearest = WorkspaceBound::RadiusMax;  ///< smallest margin (the violated one outside)
  double nearestMargin() const { return margin[static_cast<std::size_t>(nearest)]; }
  bool inside() const { return nearestMargin() >= 0.0; }
};

WorkspacePosition workspacePosition(const WorkspaceBounds& w, const Vector3d& p);

/// For messages: the nearest bound of p (by margin: metres for the radius, radians for the
/// angles, as workspaceMargin compares them), e.g. "elevation -5.2 deg, 5.2 deg below the minimum 0 deg
/// (workspace.elevation_deg)" outside, or "nearest bound: radius 0.84 m, 0.22 m inside the
/// maximum 1.06 m (workspace.radius_max_m)" inside. Degrees and metres, 3 significant digits.
std::string describeWorkspacePosition(const WorkspaceBounds& w, const Vector3d& p);

/// Signed distance of p to the nearest bound, in the units of each bound (the minimum of
/// R_max - R, theta - theta_min, theta_max - theta, alpha - alpha_min, alpha_max - alpha, the
/// azimuth terms left out for a full circle); negative outside.
double workspaceMargin(const WorkspaceBounds& w, const Vector3d& p);

}  // namespace vservo
