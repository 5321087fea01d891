#include "vservo/geometry/camera.hpp"
#include "vservo/core/units.hpp"

#include <cmath>
#include <limits>

namespace vservo {

std::string LensDistortion::validate() const {
  const double v[5] = {k1, k2, p1, p2, k3};
  const char* names[5] = {"k1", "k2", "p1", "p2", "k3"};
  for (int i = 0; i < 5; ++i) {
    if (!std::isfinite(v[i])) return std::string(names[i]) + ": must be finite";
    // Beyond these the model is a typo, not a lens (OpenCV's calibrations of fisheye-like
    // lenses stay within a few units).
    if (std::abs(v[i]) > 100.0) return std::string(names[i]) + ": must be within [-100, 100]";
  }
  if (!(maxRadius() > 0.2)) return "k1, k2, k3: the radial distortion folds back within 0.2 of the axis (normalised)";
  return {};
}

Vector2d LensDistortion::distort(const Vector2d& p) const {
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Matrix2d LensDistortion::jacobian(const Vector2d& p) const {
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double D = 2.0 * k1 + r2 * (4.0 * k2 + 6.0 * k3 * r2);  // d radial / d(x, y) = D (x, y)
  Eigen::Matrix2d J;
  J(0, 0) = radial + D * x * x + 2.0 * p1 * y + 6.0 * p2 * x;
  J(0, 1) = D * x * y + 2.0 * p1 * x + 2.0 * p2 * y;
  J(1, 0) = D * x * y + 2.0 * p1 * x + 2.0 * p2 * y;
  J(1, 1) = radial + D * y * y + 6.0 * p1 * y + 2.0 * p2 * x;
  return J;
}

bool LensDistortion::undistort(const Vector2d& xd, Vector2d& xy) const {
  xy = xd;
  if (!xd.allFinite()) return false;
  bool converged = false;
  for (int it = 0; it < 30; ++it) {
    const Vector2d f = distort(xy) - xd;
    const Eigen::Matrix2d J = jacobian(xy);
    const double det = J.determinant();
    if (!(std::abs(det) > 1e-12)) break;
    const Vector2d step = J.inverse() * f;
    xy -= step;
    if (!xy.allFinite() || xy.squaredNorm() > 1e6) break;
    if (step.norm() <= 1e-14 * (1.0 + xy.norm())) {
      converged = true;
      break;
    }
  }
  if (converged) {
    const double r2 = xy.squaredNorm();
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    converged = radial > 0.0 && jacobian(xy).determinant() > 0.0 && (distort(xy) - xd).norm() <= 1e-12 * (1.0 + xd.norm());
  }
  if (!converged) xy.setConstant(kNaN);
  return converged;
}

double LensDistortion::maxRadius(double min_slope) const {
  // First positive root of d/dr [r (1 + k1 r^2 + k2 r^4 + k3 r^6)] = 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6.
  auto slope = [&](double r) {
    const double r2 = r * r;
    return 1.0 + r2 * (3.0 * k1 + r2 * (5.0 * k2 + r2 * 7.0 * k3));
  };
  if (k1 == 0.0 && k2 == 0.0 && k3 == 0.0) return kInf;
  constexpr double kStep = 1e-3, kFar = 20.0;  // no lens looks 87 deg off axis through this model
  double lo = 0.0;
  for (double r = kStep; r <= kFar; r += kStep) {
    if (!(slope(r) > min_slope)) {
      double a = lo, b = r;
      for (int i = 0; i < 60; ++i) {
        const double m = 0.5 * (a + b);
        (slope(m) > min_slope ? a : b) = m;
      }
      return a;
    }
    lo = r;
  }
  return kInf;
}

CameraIntrinsics CameraIntrinsics::fromMetric(double focal_m, double px_per_m_x, double px_per_m_y,
                                              double u0, double v0, int width, int height) {
  CameraIntrinsics c;
  c.fx = focal_m * px_per_m_x;
  c.fy = focal_m * px_per_m_y;
  c.u0 = u0;
  c.v0 = v0;
  c.width = width;
  c.height = height;
  return c;
}

std::string CameraIntrinsics::validate() const {
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(fx) || fx <= 0.0) return "fx: must be a finite number > 0 (pixels)";
  if (!finite(fy) || fy <= 0.0) return "fy: must be a finite number > 0 (pixels)";
  if (!finite(u0)) return "u0: must be finite (pixels)";
  if (!finite(v0)) return "v0: must be finite (pixels)";
  if (width <= 0) return "width: must be > 0 (pixels)";
  if (height <= 0) return "height: must be > 0 (pixels)";
  if (const std::string why = distortion.validate(); !why.empty()) return "distortion." + why;
  return {};
}

Matrix3d CameraIntrinsics::K() const {
  Matrix3d K;
  K << fx, 0.0, u0, 0.0, fy, v0, 0.0, 0.0, 1.0;
  return K;
}

Matrix3d CameraIntrinsics::Kinv() const {
  Matrix3d Ki;
  Ki << 1.0 / fx, 0.0, -u0 / fx, 0.0, 1.0 / fy, -v0 / fy, 0.0, 0.0, 1.0;
  return Ki;
}

Projection project(const CameraIntrinsics& cam, const Vector3d& cP, double min_depth) {
  Projection p;
  p.Z = cP.z();
  if (!(cam.fx > 0.0) || !(cam.fy > 0.0) || !std::isfinite(cam.fx) || !std::isfinite(cam.fy) ||
      !std::isfinite(cam.u0) || !std::isfinite(cam.v0) || cam.width <= 0 || cam.height <= 0) {
    p.xy.setConstant(kNaN);
    p.uv.setConstant(kNaN);
    p.visibility = Visibility::InvalidCamera;
    return p;
  }
  if (!cP.allFinite()) {
    p.Z = kNaN;
    p.visibility = Visibility::NotFinite;
    return p;
  }
  if (!(cP.z() > min_depth)) {
    p.visibility = Visibility::BehindCamera;
    return p;
  }
  p.xy = cP.head<2>() / cP.z();
  if (!cam.hasDistortion()) {
    p.uv = cam.toPixel(p.xy);
    p.visibility = cam.contains(p.uv) ? Visibility::InView : Visibility::OutsideImage;
    return p;
  }
  p.uv = cam.imagePixel(p.xy);
  // Beyond the fold of the radial polynomial the model maps the point onto the image, but no
  // lens shows it there: outside.
  const LensDistortion& d = cam.distortion;
  const double r2 = p.xy.squaredNorm();
  const bool folded = !(1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3)) > 0.0) || !(d.jacobian(p.xy).determinant() > 0.0);
  p.visibility = !folded && cam.contains(p.uv) ? Visibility::InView : Visibility::OutsideImage;
  return p;
}

}  // namespace vservo
