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

// ---- Jacobians of the exponential (Barfoot, State Estimation for Robotics, 2017, Sec. 7.1.5) ----

/// SO(3) left Jacobian J_l(phi): expSO3(phi + d) = expSO3(J_l(phi) d) expSO3(phi) + O(|d|^2);
/// J_l = I + (1 - cos t)/t^2 [phi]x + (t - sin t)/t^3 [phi]x^2, t = |phi| (series below 0.05 rad).
Matrix3d leftJacobianSO3(const Vector3d& phi);

/// Barfoot's Q(rho, phi): the upper-right block of the SE(3) left Jacobian
/// J_l(rho, phi) = [J_l(phi) Q(rho, phi); 0 J_l(phi)] (twist order (rho, phi): translation first).
Matrix3d se3LeftJacobianQ(const Vector3d& rho, const Vector3d& phi);

/// SE(3) right Jacobian: expSE3(xi + d) = expSE3(xi) expSE3(J_r(xi) d + O(|d|^2)),
/// xi = (rho, phi); J_r(xi) = J_l(-xi). Closed form, series near phi = 0.
Matrix6d rightJacobianSE3(const Vector6d& xi);

}  // namespace vservo
