// vservo/features/point.hpp - image point feature and its interaction matrix.
//
// Feature s = (x, y), normalised coordinates of a 3D point P = (X, Y, Z) in the camera frame
// (x = X/Z, y = Y/Z). Camera twist cV = (v, w) in the camera frame, SI units. The point is fixed
// in the world, so s_dot = L(x, y, Z) cV with (Chaumette & Hutchinson; Keshmiri & Xie eq. 2)
//   L = [ -1/Z   0   x/Z   x y   -(1 + x^2)   y ]
//       [  0   -1/Z  y/Z  1+y^2    -x y      -x ]
#pragma once

#include "vservo/core/types.hpp"

namespace vservo {

/// Writes the 2x6 interaction matrix of the point (x, y) at depth Z (metres) into L, which is
/// typically a two-row block of a preallocated (2n x 6) stacked matrix: L.middleRows<2>(2 * i).
template <typename Derived>
inline void pointInteraction(double x, double y, double Z, const Eigen::MatrixBase<Derived>& L_out) {
  static_assert(Derived::RowsAtCompileTime == 2 || Derived::RowsAtCompileTime == Eigen::Dynamic);
  auto& L = const_cast<Eigen::MatrixBase<Derived>&>(L_out);
  const double iZ = 1.0 / Z;
  L(0, 0) = -iZ;  L(0, 1) = 0.0;  L(0, 2) = x * iZ;  L(0, 3) = x * y;       L(0, 4) = -(1.0 + x * x); L(0, 5) = y;
  L(1, 0) = 0.0;  L(1, 1) = -iZ;  L(1, 2) = y * iZ;  L(1, 3) = 1.0 + y * y; L(1, 4) = -x * y;         L(1, 5) = -x;
}

/// Returns the 2x6 interaction matrix of one point (convenience form of pointInteraction).
inline Matrix26d pointInteractionMatrix(double x, double y, double Z) {
  Matrix26d L;
  pointInteraction(x, y, Z, L);
  return L;
}

/// Time derivative of the point interaction matrix given the feature velocity (x_dot, y_dot)
/// and the depth rate Z_dot (used by acceleration-level IBVS).
template <typename Derived>
inline void pointInteractionRate(double x, double y, double Z, double x_dot, double y_dot,
                                 double Z_dot, const Eigen::MatrixBase<Derived>& Ld_out) {
  auto& Ld = const_cast<Eigen::MatrixBase<Derived>&>(Ld_out);
  const double iZ2 = 1.0 / (Z * Z);
  Ld(0, 0) = Z_dot * iZ2; Ld(0, 1) = 0.0;          Ld(0, 2) = (x_dot * Z - x * Z_dot) * iZ2;
  Ld(0, 3) = x_dot * y + x * y_dot;               Ld(0, 4) = -2.0 * x * x_dot;  Ld(0, 5) = y_dot;
  Ld(1, 0) = 0.0;         Ld(1, 1) = Z_dot * iZ2; Ld(1, 2) = (y_dot * Z - y * Z_dot) * iZ2;
  Ld(1, 3) = 2.0 * y * y_dot;                     Ld(1, 4) = -(x_dot * y + x * y_dot); Ld(1, 5) = -x_dot;
}

}  // namespace vservo
