// The benchmark tasks, shared by vservo's and ViSP's timings so both do the same work.
// Frames: object o (square in its z = 0 plane), camera c; SI units.
#pragma once

#include <cmath>
#include <numbers>

#include "vservo/geometry/camera.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

namespace vservo::bench {

/// n points on a circle of radius 0.1 m (n = 4: a 14 cm square), seen from a general pose and
/// brought to a fronto-parallel view at 0.75 m; the state used for the control law is the start.
struct SquareTask {
  int n = 4;
  CameraIntrinsics camera{800, 800, 320, 240, 640, 480};
  Eigen::Matrix3Xd oP;
  Pose cMo, cdMo;
  Eigen::Matrix2Xd s, s_star;  // normalised
  Eigen::VectorXd Z, Z_star;
  double lambda = 0.5;
  double dt = 0.01;

  static SquareTask make(int n) {
    SquareTask t;
    t.n = n;
    t.oP.resize(3, n);
    for (int i = 0; i < n; ++i) {
      const double a = kTwoPi * (i + 0.5) / n;
      t.oP.col(i) << 0.1 * std::cos(a), 0.1 * std::sin(a), 0.0;
    }
    t.cMo = poseFromTranslationRotationVector({0.05, -0.05, 1.0}, {0.15, -0.15, 0.5});
    t.cdMo = poseFromTranslationRotationVector({0.0, 0.0, 0.75}, Vector3d::Zero());
    t.s.resize(2, n);
    t.s_star.resize(2, n);
    t.Z.resize(n);
    t.Z_star.resize(n);
    t.setState(t.cMo);
    for (int i = 0; i < n; ++i) {
      const Vector3d q = t.cdMo * Vector3d(t.oP.col(i));
      t.s_star.col(i) = q.head<2>() / q.z();
      t.Z_star(i) = q.z();
    }
    return t;
  }
  /// Current features at the object pose cMo.
  void setState(const Pose& pose) {
    for (int i = 0; i < n; ++i) {
      const Vector3d q = pose * Vector3d(oP.col(i));
      s.col(i) = q.head<2>() / q.z();
      Z(i) = q.z();
    }
  }
};

}  // namespace vservo::bench
