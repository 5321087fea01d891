// vservo/geometry/camera.hpp - pinhole camera intrinsics, lens distortion and projection.
//
// Frames: camera frame c with z along the optical axis, x to the right, y down (image
// convention). Pixel frame p: origin at the top-left corner of the image, u right, v down.
// Normalised coordinates: x = X/Z, y = Y/Z (undistorted); pixels: u = u0 + fx x, v = v0 + fy y.
// Units: fx, fy, u0, v0 in pixels; 3D points in metres; distortion coefficients unitless.
//
// Lens distortion: OpenCV's radial-tangential ("plumb bob") model. A point at undistorted
// normalised (x, y), r^2 = x^2 + y^2, is seen at the distorted normalised point
//   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
//   y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y
// and at the image pixel u = u0 + fx x_d, v = v0 + fy y_d. Three pixel frames follow:
//   image pixels  where the camera sees a point (distorted): what a detector measures;
//   ideal pixels  u0 + fx x, v0 + fy y (undistorted, "ideal pinhole"): the frame of the pixel
//                 lines of features/cylinder_edge.hpp and of toPixel()/toNormalized()/K();
//   normalised    (x, y), undistorted: what the controllers use.
// With zero distortion (the default) image and ideal pixels coincide and every function below
// takes the plain pinhole path (bit-identical results to the model without distortion).
#pragma once

#include <string>
#include <string_view>

#include "vservo/core/types.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

/// OpenCV's radial-tangential distortion coefficients (k1, k2, p1, p2, k3), unitless, zero by
/// default (no distortion).
struct LensDistortion {
  double k1 = 0.0, k2 = 0.0;  ///< radial, r^2 and r^4
  double p1 = 0.0, p2 = 0.0;  ///< tangential
  double k3 = 0.0;            ///< radial, r^6
  bool isZero() const { return k1 == 0.0 && k2 == 0.0 && p1 == 0.0 && p2 == 0.0 && k3 == 0.0; }
  /// Empty when every coefficient is finite; else "k1: ..." naming the first bad one.
  std::string validate() const;
  /// Undistorted normalised -> distorted normalised (the formula above).
  Vector2d distort(const Vector2d& xy) const;
  /// d(distort)/d(xy), 2 x 2.
  Eigen::Matrix2d jacobian(const Vector2d& xy) const;
  /// Distorted normalised -> undistorted normalised: Newton's method on distort(xy) = xd from
  /// xy = xd, to 1e-14. Returns false (xy NaN) when it does not converge or converges where the
  /// model is not one-to-one (det of the Jacobian <= 0 or the radial factor <= 0: beyond the
  /// fold of a strongly negative k1).
  bool undistort(const Vector2d& xd, Vector2d& xy) const;
  /// The largest undistorted radius r up to which r (1 + k1 r^2 + k2 r^4 + k3 r^6) increases
  /// with a slope above min_slope (infinity when it always does). With min_slope = 0 (the fold):
  /// points farther from the axis fold back into the image.
  double maxRadius(double min_slope = 0.0) const;
};

/// Camera intrinsic parameters. Immutable description: validate once with validate().
struct CameraIntrinsics {
  double fx = 0.0;  ///< focal length along u, pixels
  double fy = 0.0;  ///< focal length along v, pixels
  double u0 = 0.0;  ///< principal point, pixels
  double v0 = 0.0;
  int width = 0;    ///< image size, pixels
  int height = 0;
  LensDistortion distortion;  ///< zero: an ideal pinhole

  /// From a focal length in metres and the sensor's pixels per metre (Table I style):
  /// fx = focal_m * px_per_m_x, fy = focal_m * px_per_m_y.
  static CameraIntrinsics fromMetric(double focal_m, double px_per_m_x, double px_per_m_y,
                                     double u0, double v0, int width, int height);

  /// Empty string when valid; otherwise the name of the bad parameter and the reason.
  std::string validate() const;

  Matrix3d K() const;
  Matrix3d Kinv() const;

  /// Ideal pixel (u, v) -> normalised (x, y): the pinhole only, no distortion.
  Vector2d toNormalized(const Vector2d& uv) const {
    return {(uv.x() - u0) / fx, (uv.y() - v0) / fy};
  }
  /// Normalised (x, y) -> ideal pixel (u, v): the pinhole only, no distortion.
  Vector2d toPixel(const Vector2d& xy) const { return {u0 + fx * xy.x(), v0 + fy * xy.y()}; }

  bool hasDistortion() const { return !distortion.isZero(); }
  /// Normalised undistorted (x, y) -> image pixel (where the camera sees it, distorted).
  Vector2d imagePixel(const Vector2d& xy) const {
    if (!hasDistortion()) return toPixel(xy);
    return toPixel(distortion.distort(xy));
  }
  /// Measured image pixel -> normalised undistorted (x, y); NaN where the model has no inverse.
  Vector2d normalizedFromImage(const Vector2d& uv) const {
    if (!hasDistortion()) return toNormalized(uv);
    Vector2d xy;
    distortion.undistort(toNormalized(uv), xy);
    return xy;
  }
  /// Image pixel -> ideal pixel (NaN where the model has no inverse), and back.
  Vector2d idealFromImage(const Vector2d& uv) const {
    if (!hasDistortion()) return uv;
    return toPixel(normalizedFromImage(uv));
  }
  Vector2d imageFromIdeal(const Vector2d& uv_ideal) const {
    if (!hasDistortion()) return uv_ideal;
    return imagePixel(toNormalized(uv_ideal));
  }

  /// True when the pixel lies inside [0, width] x [0, height] shrunk by `margin` pixels.
  bool contains(const Vector2d& uv, double margin = 0.0) const {
    return uv.x() >= margin && uv.y() >= margin && uv.x() <= width - margin &&
           uv.y() <= height - margin;
  }
};

/// InvalidCamera: the intrinsics do not validate (fx or fy not > 0, a size not > 0, a NaN): no
/// projection is computed (xy and uv are NaN). NotFinite: the point has a NaN or Inf coordinate
/// (xy, uv and Z are NaN).
enum class Visibility { InView, OutsideImage, BehindCamera, InvalidCamera, NotFinite };

constexpr std::string_view toString(Visibility v) {
  switch (v) {
    case Visibility::InView: return "in_view";
    case Visibility::OutsideImage: return "outside_image";
    case Visibility::BehindCamera: return "behind_camera";
    case Visibility::InvalidCamera: return "invalid_camera";
    case Visibility::NotFinite: return "not_finite";
  }
  return "behind_camera";
}

/// Projection of one 3D point.
struct Projection {
  Vector2d xy = Vector2d::Constant(kNaN);  ///< normalised, undistorted (NaN unless projected)
  Vector2d uv = Vector2d::Constant(kNaN);  ///< image pixel, distorted (NaN unless projected)
  double Z = kNaN;                         ///< depth along the optical axis, metres (NaN: not finite)
  Visibility visibility = Visibility::BehindCamera;
};

/// Projects cP (metres, camera frame) through the lens. Projection::visibility:
///   InView         in front of the camera (Z > min_depth), its pixel inside the image
///   OutsideImage   in front of the camera, its pixel outside the image, or beyond the
///                  distortion's fold (LensDistortion::maxRadius)
///   BehindCamera   Z <= min_depth (xy and uv are NaN: not computed)
///   InvalidCamera  the intrinsics do not validate (checked at every call: a few comparisons);
///                  xy and uv are NaN
///   NotFinite      a NaN or Inf coordinate in cP (checked first after the camera): xy, uv and
///                  Z are NaN - never a number made from a NaN
Projection project(const CameraIntrinsics& cam, const Vector3d& cP, double min_depth = 1e-6);

}  // namespace vservo
