#include "vservo/geometry/camera.hpp"

#include <cmath>
#include <limits>

namespace vservo {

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
    p.xy.setConstant(std::numeric_limits<double>::quiet_NaN());
    p.uv.setConstant(std::numeric_limits<double>::quiet_NaN());
    p.visibility = Visibility::InvalidCamera;
    return p;
  }
  if (!(cP.z() > min_depth)) {
    p.visibility = Visibility::BehindCamera;
    return p;
  }
  p.xy = cP.head<2>() / cP.z();
  p.uv = cam.toPixel(p.xy);
  p.visibility = cam.contains(p.uv) ? Visibility::InView : Visibility::OutsideImage;
  return p;
}

}  // namespace vservo
