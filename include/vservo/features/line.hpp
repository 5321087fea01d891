// vservo/features/line.hpp - the image line feature (rho, theta) of ViSP's vpFeatureLine and its
// interaction matrix.
//
// Frames and units: camera frame c (z along the optical axis), metres; the image line in
// normalised coordinates (x = X/Z, y = Y/Z):
//   x cos(theta) + y sin(theta) - rho = 0          (rho: normalised units, theta: rad)
// The 3D line is the intersection of two planes A X + B Y + C Z + D = 0 (camera frame, (A, B, C)
// unitless, D in metres). The interaction matrix needs one plane that contains the line and does
// not pass through the camera centre (D != 0); with the plane (A, B, C, D) and
//   l_rho   = (C + rho (A cos(theta) + B sin(theta))) / D
//   l_theta = (A sin(theta) - B cos(theta)) / D
// s_dot = L cV for the camera twist cV = (v, w) (camera frame, m/s and rad/s), with
//   L_rho   = [ cos l_rho    sin l_rho    -rho l_rho    sin (1 + rho^2)  -cos (1 + rho^2)   0 ]
//   L_theta = [ cos l_theta  sin l_theta  -rho l_theta  -rho cos          -rho sin          -1 ]
// (Chaumette & Hutchinson 2006; ViSP's vpFeatureLine::interaction, the same signs).
//
// projectLine() is ViSP's vpLine: from the two planes in the camera frame it builds ViSP's
// unique representation (the plane P1 through the camera centre, the plane P2 orthogonal to it
// with D2 < 0) and returns (rho, theta) and P2, the plane vpFeatureBuilder gives the feature.
// A line through the camera centre has no image line: projectLine() then returns false.
#pragma once

#include <cmath>

#include "vservo/core/types.hpp"

namespace vservo {

/// An image line (rho, theta) and a plane (A, B, C, D) of the camera frame that contains its 3D
/// line (D != 0), the data vpFeatureLine holds.
struct LineFeature {
  double rho = 0.0;    ///< normalised units
  double theta = 0.0;  ///< rad
  Vector4d plane = Vector4d(0.0, 0.0, 1.0, -1.0);  ///< A X + B Y + C Z + D = 0, camera frame, D in m
};

/// Writes the 2x6 interaction matrix of the line (rows rho, theta) into L (a two-row block).
template <typename Derived>
inline void lineInteraction(double rho, double theta, const Vector4d& plane,
                            const Eigen::MatrixBase<Derived>& L_out) {
  auto& L = const_cast<Eigen::MatrixBase<Derived>&>(L_out);
  const double co = std::cos(theta), si = std::sin(theta);
  const double A = plane(0), B = plane(1), C = plane(2), D = plane(3);
  const double l_theta = (A * si - B * co) / D;
  const double l_rho = (C + rho * A * co + rho * B * si) / D;
  const double r2 = 1.0 + rho * rho;
  L(0, 0) = co * l_rho;   L(0, 1) = si * l_rho;   L(0, 2) = -rho * l_rho;   L(0, 3) = si * r2;
  L(0, 4) = -co * r2;     L(0, 5) = 0.0;
  L(1, 0) = co * l_theta; L(1, 1) = si * l_theta; L(1, 2) = -rho * l_theta; L(1, 3) = -rho * co;
  L(1, 4) = -rho * si;    L(1, 5) = -1.0;
}

/// The plane a X + b Y + c Z + d = 0 of frame o expressed in frame c (cMo maps o to c).
inline Vector4d transformPlane(const Pose& cMo, const Vector4d& oPlane) {
  const Vector3d n = cMo.linear() * oPlane.head<3>();
  Vector4d cPlane;
  cPlane.head<3>() = n;
  cPlane(3) = oPlane(3) - n.dot(cMo.translation());
  return cPlane;
}

/// ViSP's vpLine::changeFrame + projection + vpFeatureBuilder on the 3D line P1 ^ P2 (both planes
/// in the camera frame): writes rho, theta and the plane of the line used by its interaction.
/// Returns false (and leaves `out` unchanged) when the planes are parallel or the line passes
/// through the camera centre (its image is a point).
inline bool projectLine(const Vector4d& cP1, const Vector4d& cP2, LineFeature& out) {
  const Vector3d n1 = cP1.head<3>(), n2 = cP2.head<3>();
  const double D1 = cP1(3), D2 = cP2(3);
  const Vector3d dir = n1.cross(n2);          // direction of the line
  Vector3d m = D1 * n2 - D2 * n1;             // normal of the plane through the centre
  const double nm = m.norm();
  if (!(nm > 0.0) || !(dir.norm() > 0.0)) return false;
  m /= nm;
  // P2: the plane that contains the line, orthogonal to m, through the point of the larger |D|
  Vector3d q = (std::abs(D2) < std::abs(D1)) ? n1 : n2;
  double Dq = (std::abs(D2) < std::abs(D1)) ? D1 : D2;
  Vector3d p2 = dir.cross(m);
  const double np2 = p2.norm();
  if (!(np2 > 0.0)) return false;
  p2 /= np2;
  const double proj = q.dot(p2);
  if (proj == 0.0) return false;
  Dq /= proj;
  if (Dq > 0.0) {
    p2 = -p2;
    Dq = -Dq;
  }
  const double s2 = m(0) * m(0) + m(1) * m(1);
  // the image line is (a, b, c) = -D2 m with D2 < 0 (vpLine::projection); a point when a, b ~ 0
  const double a = -m(0) * Dq, b = -m(1) * Dq, c = -m(2) * Dq;
  if (a * a + b * b <= 1e-8 || !(s2 > 0.0)) return false;
  out.theta = std::atan2(b, a);
  out.rho = -c / std::sqrt(a * a + b * b);
  out.plane << p2(0), p2(1), p2(2), Dq;
  return true;
}

}  // namespace vservo
