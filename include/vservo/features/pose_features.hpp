// vservo/features/pose_features.hpp - the 3D features of position-based and 2 1/2 D servoing and
// their interaction matrices: translation, theta-u of a rotation, and log(Z/Z*) of a point.
//
// Frames: c the current camera frame, c* (written cd) the desired camera frame, o the target.
// aMb maps frame-b coordinates to frame a (core/types.hpp). Units: metres, radians; the camera
// twist cV = (v, w) is in the current camera frame (m/s, rad/s) and s_dot = L cV for a target at
// rest. The matrices are ViSP's (vpFeatureTranslation, vpFeatureThetaU, vpFeatureDepth):
//
//   translation of cdMc   s = c*t_c          L = [ c*Rc   0      ]   (s* = 0)
//   translation of cMo    s = c t_o          L = [ -I     [c t_o]x ]   (s* = c*t_o)
//   theta-u of c*Rc       s = theta u        L = [ 0      L_w    ]   (s* = 0)
//   theta-u of cRc*       s = theta u        L = [ 0      L_w'   ]   (s* = 0)
//   log depth             s = log(Z / Z*)    L = [ 0  0  -1/Z  -y  x  0 ]   (s* = 0)
// with, for theta u (theta in [0, pi], u the unit axis; sinc(t) = sin(t)/t),
//   L_w  =  I + theta/2 [u]x + (1 - sinc(theta) / sinc(theta/2)^2) [u]x^2
//   L_w' = -I + theta/2 [u]x - (1 - sinc(theta) / sinc(theta/2)^2) [u]x^2
// L_w is the inverse right Jacobian of SO(3): L_w (theta u) = theta u, so a rotation error
// e = theta u driven by w = -lambda L_w^-1 e turns about the fixed axis u.
#pragma once

#include <cmath>

#include "vservo/core/types.hpp"

namespace vservo {

/// 3x3 block L_w of the theta-u feature of c*Rc (cd_R_c = true) or of cRc* (false), at the
/// feature value tu = theta u (rad). Below theta = 1e-6 the quadratic term is dropped (ViSP).
inline Matrix3d thetaUInteractionBlock(const Vector3d& tu, bool cd_R_c) {
  Matrix3d Lw;
  Lw << 0.0, -0.5 * tu.z(), 0.5 * tu.y(),  //
      0.5 * tu.z(), 0.0, -0.5 * tu.x(),    //
      -0.5 * tu.y(), 0.5 * tu.x(), 0.0;    // [theta/2 u]x
  Matrix3d U2 = Matrix3d::Identity();
  const double theta = tu.norm();
  if (theta >= 1e-6) {
    const Vector3d u = tu / theta;
    Matrix3d su;
    su << 0.0, -u.z(), u.y(), u.z(), 0.0, -u.x(), -u.y(), u.x(), 0.0;
    const double half = 0.5 * theta;
    const double sinc = std::sin(theta) / theta;
    const double sinc_half = std::sin(half) / half;
    U2 += (1.0 - sinc / (sinc_half * sinc_half)) * (su * su);
  }
  if (cd_R_c)
    Lw += U2;
  else
    Lw -= U2;
  return Lw;
}

/// The 3x6 interaction matrix of theta-u (see the header) into a three-row block.
template <typename Derived>
inline void thetaUInteraction(const Vector3d& tu, bool cd_R_c, const Eigen::MatrixBase<Derived>& L_out) {
  auto& L = const_cast<Eigen::MatrixBase<Derived>&>(L_out);
  L.template leftCols<3>().setZero();
  L.template rightCols<3>() = thetaUInteractionBlock(tu, cd_R_c);
}

/// The 3x6 interaction matrix of the translation c*t_c of cdMc: [c*Rc 0].
template <typename Derived>
inline void translationCdMcInteraction(const Matrix3d& cdRc, const Eigen::MatrixBase<Derived>& L_out) {
  auto& L = const_cast<Eigen::MatrixBase<Derived>&>(L_out);
  L.template leftCols<3>() = cdRc;
  L.template rightCols<3>().setZero();
}

/// The 3x6 interaction matrix of the translation c t_o of cMo (m): [-I [c t_o]x].
template <typename Derived>
inline void translationCMoInteraction(const Vector3d& cto, const Eigen::MatrixBase<Derived>& L_out) {
  auto& L = const_cast<Eigen::MatrixBase<Derived>&>(L_out);
  L.template leftCols<3>() = -Matrix3d::Identity();
  L(0, 3) = 0.0;      L(0, 4) = -cto.z(); L(0, 5) = cto.y();
  L(1, 3) = cto.z();  L(1, 4) = 0.0;      L(1, 5) = -cto.x();
  L(2, 3) = -cto.y(); L(2, 4) = cto.x();  L(2, 5) = 0.0;
}

/// The 1x6 interaction matrix of log(Z/Z*) of the point (x, y) at depth Z (m) into a row block.
template <typename Derived>
inline void logDepthInteraction(double x, double y, double Z, const Eigen::MatrixBase<Derived>& L_out) {
  auto& L = const_cast<Eigen::MatrixBase<Derived>&>(L_out);
  L(0, 0) = 0.0; L(0, 1) = 0.0; L(0, 2) = -1.0 / Z; L(0, 3) = -y; L(0, 4) = x; L(0, 5) = 0.0;
}

}  // namespace vservo
