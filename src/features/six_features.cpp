#include "vservo/features/six_features.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "vservo/features/point.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {

// Adds g (gradient w.r.t. the edge vector d = p_j - p_i) to row r of J: +g at p_j, -g at p_i.
inline void addEdgeGradient(Matrix68d& J, int r, int i, int j, double gx, double gy, double w) {
  J(r, 2 * j) += w * gx;
  J(r, 2 * j + 1) += w * gy;
  J(r, 2 * i) -= w * gx;
  J(r, 2 * i + 1) -= w * gy;
}
}  // namespace

double wrapToPi(double angle) {
  if (angle > -kPi && angle <= kPi) return angle;
  return angle - kTwoPi * std::ceil((angle - kPi) / kTwoPi);
}

Vector6d sixFeatures(const Points4& s) {
  Vector6d sn;
  sn(kXc) = 0.25 * s.row(0).sum();
  sn(kYc) = 0.25 * s.row(1).sum();
  double perimeter = 0.0;
  for (int i = 0; i < 4; ++i) perimeter += (s.col((i + 1) % 4) - s.col(i)).norm();
  sn(kPz) = perimeter;

  const Vector2d d12 = s.col(1) - s.col(0);  // P1 -> P2
  const Vector2d d43 = s.col(2) - s.col(3);  // P4 -> P3
  const Vector2d d14 = s.col(3) - s.col(0);  // P1 -> P4
  const Vector2d d23 = s.col(2) - s.col(1);  // P2 -> P3
  const double a12 = std::atan2(d12.y(), d12.x());
  const double a43 = std::atan2(d43.y(), d43.x());
  const double b14 = std::atan2(d14.x(), d14.y());
  const double b23 = std::atan2(d23.x(), d23.y());
  sn(kThetaX) = 0.5 * wrapToPi(a12 - a43);
  sn(kThetaY) = 0.5 * wrapToPi(b14 - b23);
  // Angle (from the y axis) of the sum of the unit edge vectors 1->4 and 2->3.
  const Vector2d u = d14 / d14.norm() + d23 / d23.norm();
  sn(kThetaZ) = std::atan2(u.x(), u.y());
  return sn;
}

Vector6d sixFeatureError(const Vector6d& sn, const Vector6d& sn_star) {
  Vector6d e = sn - sn_star;
  e(kThetaX) = wrapToPi(e(kThetaX));
  e(kThetaY) = wrapToPi(e(kThetaY));
  e(kThetaZ) = wrapToPi(e(kThetaZ));
  return e;
}

void sixFeatureJacobian(const Points4& s, Matrix68d& J) {
  J.setZero();
  for (int k = 0; k < 4; ++k) {
    J(kXc, 2 * k) = 0.25;
    J(kYc, 2 * k + 1) = 0.25;
  }
  // Perimeter: d|d|/dd = d / |d|.
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    const Vector2d d = s.col(j) - s.col(i);
    const double len = d.norm();
    addEdgeGradient(J, kPz, i, j, d.x() / len, d.y() / len, 1.0);
  }
  // a = atan2(dy, dx): da/dd = (-dy, dx) / |d|^2.  b = atan2(dx, dy): db/dd = (dy, -dx) / |d|^2.
  const auto angleA = [&](int row, int i, int j, double w) {
    const Vector2d d = s.col(j) - s.col(i);
    const double il2 = 1.0 / d.squaredNorm();
    addEdgeGradient(J, row, i, j, -d.y() * il2, d.x() * il2, w);
  };
  const auto angleB = [&](int row, int i, int j, double w) {
    const Vector2d d = s.col(j) - s.col(i);
    const double il2 = 1.0 / d.squaredNorm();
    addEdgeGradient(J, row, i, j, d.y() * il2, -d.x() * il2, w);
  };
  angleA(kThetaX, 0, 1, 0.5);   // + a12 / 2
  angleA(kThetaX, 3, 2, -0.5);  // - a43 / 2
  angleB(kThetaY, 0, 3, 0.5);   // + b14 / 2
  angleB(kThetaY, 1, 2, -0.5);  // - b23 / 2
  angleB(kThetaZ, 0, 3, 0.5);   // + b14 / 2
  angleB(kThetaZ, 1, 2, 0.5);   // + b23 / 2
}

void stackedInteraction4(const Points4& s, const Vector4d& Z, Matrix86d& Ls) {
  for (int i = 0; i < 4; ++i) pointInteraction(s(0, i), s(1, i), Z(i), Ls.middleRows<2>(2 * i));
}

void sixFeatureInteraction(const Points4& s, const Vector4d& Z, Matrix6d& A) {
  Matrix68d J;
  Matrix86d Ls;
  sixFeatureJacobian(s, J);
  stackedInteraction4(s, Z, Ls);
  A.noalias() = J * Ls;
}

double minEdgeLength(const Points4& s) {
  double m = (s.col(1) - s.col(0)).norm();
  for (int i = 1; i < 4; ++i) m = std::min(m, (s.col((i + 1) % 4) - s.col(i)).norm());
  return m;
}

Points4 projectPoints(const Points3x4& cP) {
  Points4 s;
  for (int i = 0; i < 4; ++i) {
    const double iZ = 1.0 / cP(2, i);
    s(0, i) = cP(0, i) * iZ;
    s(1, i) = cP(1, i) * iZ;
  }
  return s;
}

Points3x4 backProject(const Points4& s, const Vector4d& Z) {
  Points3x4 cP;
  for (int i = 0; i < 4; ++i) cP.col(i) << Z(i) * s(0, i), Z(i) * s(1, i), Z(i);
  return cP;
}

}  // namespace vservo
