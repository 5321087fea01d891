#include "vservo/geometry/se3.hpp"

#include <algorithm>
#include <cmath>

namespace vservo {

Matrix3d skew(const Vector3d& w) {
  Matrix3d S;
  S << 0.0, -w.z(), w.y(),  //
      w.z(), 0.0, -w.x(),   //
      -w.y(), w.x(), 0.0;
  return S;
}

Matrix3d expSO3(const Vector3d& phi) {
  const double theta2 = phi.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Matrix3d W = skew(phi);
  double a, b;  // R = I + a W + b W^2
  if (theta < 1e-4) {
    a = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0;
    b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  return Matrix3d::Identity() + a * W + b * W * W;
}

Vector3d logSO3(const Matrix3d& R) {
  // Eigen's AngleAxis handles the angle-near-pi case robustly.
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Pose expSE3(const Vector6d& xi) {
  const Vector3d rho = xi.head<3>();
  const Vector3d phi = xi.tail<3>();
  const double theta2 = phi.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Matrix3d W = skew(phi);
  double a, b, c;  // R = I + a W + b W^2 ; V = I + b W + c W^2
  if (theta < 1e-4) {
    a = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0;
    b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0;
    c = 1.0 / 6.0 - theta2 / 120.0 + theta2 * theta2 / 5040.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
    c = (theta - std::sin(theta)) / (theta2 * theta);
  }
  const Matrix3d W2 = W * W;
  Pose M = Pose::Identity();
  M.linear() = Matrix3d::Identity() + a * W + b * W2;
  M.translation() = (Matrix3d::Identity() + b * W + c * W2) * rho;
  return M;
}

Vector6d logSE3(const Pose& M) {
  const Vector3d phi = logSO3(M.linear());
  const double theta2 = phi.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Matrix3d W = skew(phi);
  // V^-1 = I - W/2 + k W^2, k = (1 - (theta/2) cot(theta/2)) / theta^2
  double k;
  if (theta < 1e-4) {
    k = 1.0 / 12.0 + theta2 / 720.0;
  } else {
    const double half = 0.5 * theta;
    k = (1.0 - half * std::cos(half) / std::sin(half)) / theta2;
  }
  const Matrix3d Vinv = Matrix3d::Identity() - 0.5 * W + k * W * W;
  Vector6d xi;
  xi.head<3>() = Vinv * M.translation();
  xi.tail<3>() = phi;
  return xi;
}

Matrix6d twistTransform(const Pose& aMb) {
  const Matrix3d R = aMb.linear();
  Matrix6d V;
  V.topLeftCorner<3, 3>() = R;
  V.topRightCorner<3, 3>() = skew(aMb.translation()) * R;
  V.bottomLeftCorner<3, 3>().setZero();
  V.bottomRightCorner<3, 3>() = R;
  return V;
}

Pose integrateBodyTwist(const Pose& wMc, const Twist& cV, double dt) {
  Pose out = wMc * expSE3(cV * dt);
  // Re-orthonormalise to stop rounding drift over very long runs.
  const Eigen::Quaterniond q(out.linear());
  out.linear() = q.normalized().toRotationMatrix();
  return out;
}

double rotationAngle(const Matrix3d& R) {
  const double c = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  const double s = 0.5 * Vector3d(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1)).norm();
  return std::atan2(s, c);
}

Matrix3d rotationFromRpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Vector3d::UnitX()))
      .toRotationMatrix();
}

Pose poseFromTranslationRotationVector(const Vector3d& t, const Vector3d& thetau) {
  Pose M = Pose::Identity();
  M.linear() = expSO3(thetau);
  M.translation() = t;
  return M;
}

// SO(3) left Jacobian J(phi) = I + (1 - cos t)/t^2 W + (t - sin t)/t^3 W^2.
Matrix3d leftJacobianSO3(const Vector3d& phi) {
  const double t2 = phi.squaredNorm(), t = std::sqrt(t2);
  double a, b;
  if (t < 0.05) {
    a = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
    b = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0;
  } else {
    a = (1.0 - std::cos(t)) / t2;
    b = (t - std::sin(t)) / (t2 * t);
  }
  const Matrix3d W = skew(phi);
  return Matrix3d::Identity() + a * W + b * W * W;
}

// Barfoot's Q(rho, phi): the upper-right block of the SE(3) left Jacobian.
Matrix3d se3LeftJacobianQ(const Vector3d& rho, const Vector3d& phi) {
  const double t2 = phi.squaredNorm(), t = std::sqrt(t2);
  double c2, c3, c4;
  if (t < 0.05) {
    c2 = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0;
    c3 = 1.0 / 24.0 - t2 / 720.0 + t2 * t2 / 40320.0;
    c4 = 1.0 / 120.0 - t2 / 2520.0 + t2 * t2 / 120960.0;
  } else {
    const double s = std::sin(t), c = std::cos(t);
    c2 = (t - s) / (t2 * t);
    c3 = (t2 + 2.0 * c - 2.0) / (2.0 * t2 * t2);
    c4 = (2.0 * t - 3.0 * s + t * c) / (2.0 * t2 * t2 * t);
  }
  const Matrix3d P = skew(rho), W = skew(phi);
  const Matrix3d WP = W * P, PW = P * W, WPW = WP * W;
  return 0.5 * P + c2 * (WP + PW + WPW) + c3 * (W * WP + PW * W - 3.0 * WPW) +
         c4 * (WPW * W + W * WPW);
}

Matrix6d rightJacobianSE3(const Vector6d& xi) {
  // J_r(xi) = J_l(-xi), J_l = [J(phi) Q(rho, phi); 0 J(phi)] (Barfoot, ordering (rho, phi)).
  const Vector3d rho = -xi.head<3>(), phi = -xi.tail<3>();
  const Matrix3d J = leftJacobianSO3(phi);
  Matrix6d Jr;
  Jr.topLeftCorner<3, 3>() = J;
  Jr.topRightCorner<3, 3>() = se3LeftJacobianQ(rho, phi);
  Jr.bottomLeftCorner<3, 3>().setZero();
  Jr.bottomRightCorner<3, 3>() = J;
  return Jr;
}

}  // namespace vservo
