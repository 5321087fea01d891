// ViSP 3.5's classic IBVS (vpServo + vpFeaturePoint) on n points, behind a plain interface:
// ViSP's headers do not compile as C++20, so visp_servo.cpp is built as C++17 in its own small
// library and nothing ViSP leaks out. Used by the side-by-side benchmark and the equivalence
// test; only built when ViSP is found.
#pragma once

#include <memory>

namespace vservo::bench {

class VispPointServo {
 public:
  /// Desired normalised points (x*_i, y*_i) and depths Z*_i, gain lambda (1/s); interaction
  /// matrix at the current features, pseudo-inverse (vpServo::CURRENT, PSEUDO_INVERSE).
  VispPointServo(int n, const double* x_star, const double* y_star, const double* Z_star, double lambda);
  ~VispPointServo();
  VispPointServo(const VispPointServo&) = delete;
  VispPointServo& operator=(const VispPointServo&) = delete;

  /// Updates the current features (vpFeaturePoint::buildFrom), as a tracker would each frame.
  void setCurrent(const double* x, const double* y, const double* Z);
  /// vpServo::computeControlLaw(); writes the camera twist (vx, vy, vz, wx, wy, wz).
  void computeControlLaw(double* v6);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vservo::bench
