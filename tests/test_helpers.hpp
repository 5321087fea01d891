// Shared helpers for the tests: finite differences and random poses (core only: the tests of
// vservo::core use them and link nothing else).
#pragma once

#include <random>

#include <gtest/gtest.h>

#include "vservo/core/types.hpp"
#include "vservo/geometry/se3.hpp"

namespace vservo::testing {

/// Central finite-difference Jacobian of f: R^m -> R^k at x (k x m), step h.
template <typename F, typename Vec>
Eigen::MatrixXd numericJacobian(F&& f, const Vec& x, double h = 1e-6) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd J(f0.size(), x.size());
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    Vec xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    J.col(j) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

/// Largest element-wise error relative to the largest entry of the reference.
inline double relativeError(const Eigen::MatrixXd& A, const Eigen::MatrixXd& reference) {
  const double scale = std::max(reference.cwiseAbs().maxCoeff(), 1e-300);
  return (A - reference).cwiseAbs().maxCoeff() / scale;
}

inline Pose randomPose(std::mt19937_64& rng, double max_t, double max_angle) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vector3d axis(u(rng), u(rng), u(rng));
  axis.normalize();
  return poseFromTranslationRotationVector(Vector3d(u(rng), u(rng), u(rng)) * max_t,
                                           axis * (max_angle * std::abs(u(rng))));
}

}  // namespace vservo::testing
