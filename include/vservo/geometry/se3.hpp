// vservo/geometry/se3.hpp - rigid motions on Eigen: SO(3)/SE(3) exponential and logarithm,
// twist transforms and exact integration of a constant twist.
//
// Conventions
//   aMb      Pose (Eigen::Isometry3d) mapping frame-b coordinates to frame a: p_a = aMb * p_b.
//   aVb      6x6 twist transform: a twist expressed in b, re-expressed in a (ViSP's cVe style),
//            aVb = [ aRb  [atb]x aRb ; 0  aRb ] for twists ordered (v, w).
//   xi       twist (v, w) in m/s and rad/s, or a displacement (rho, phi) = twist * dt.
// Units: metres, radians.
#pragma once

#include "vservo/core/types.hpp"

namespace vservo {

/// Skew-symmetric matrix [w]x with [w]x p = w x p.
Matrix3d skew(const Vector3d& w);

/// Rotation exp([phi]x) (Rodrigues, with a Taylor expansion near phi = 0).
Matrix3d expSO3(const Vector3d& phi);

/// Rotation vector theta*u of R, theta in [0, pi].
Vector3d logSO3(const Matrix3d& R);

/// exp of the se(3) element (rho, phi): the rigid motion obtained by moving along a constant
/// body twist for unit time. Exact (closed form), not a first-order approximation.
Pose expSE3(const Vector6d& xi);

/// Inverse of expSE3: the (rho, phi) with expSE3(logSE3(M)) == M, for rotation angles < pi.
Vector6d logSE3(const Pose& M);

/// Twist transform aVb (6x6).
Matrix6d twistTransform(const Pose& aMb);

/// Pose after moving for dt seconds with the constant twist cV expressed in the moving frame c:
/// wMc(t + dt) = wMc(t) * exp(cV * dt). Exact for any dt.
Pose integrateBodyTwist(const Pose& wMc, const Twist& cV, double dt);

/// Rotation angle of R in radians, in [0, pi].
double rotationAngle(const Matrix3d& R);

/// Rotation from roll-pitch-yaw angles (radians): R = Rz(yaw) * Ry(pitch) * Rx(roll).
Matrix3d rotationFromRpy(double roll, double pitch, double yaw);

/// Pose from a translation (m) and a rotation vector theta*u (rad).
Pose poseFromTranslationRotationVector(const Vector3d& t, const Vector3d& thetau);

}  // namespace vservo
