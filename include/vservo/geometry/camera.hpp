// vservo/geometry/camera.hpp - pinhole camera intrinsics and projection.
//
// Frames: camera frame c with z along the optical axis, x to the right, y down (image
// convention). Pixel frame p: origin at the top-left corner of the image, u right, v down.
// Normalised coordinates: x = X/Z, y = Y/Z; pixels: u = u0 + fx x, v = v0 + fy y.
// Units: fx, fy, u0, v0 in pixels; 3D points in metres.
#pragma once

#include <string>
#include <string_view>

#include "vservo/core/types.hpp"

namespace vservo {

/// Camera intrinsic parameters. Immutable description: validate once with validate().
struct CameraIntrinsics {
  double fx = 0.0;  ///< focal length along u, pixels
  double fy = 0.0;  ///< focal length along v, pixels
  double u0 = 0.0;  ///< principal point, pixels
  double v0 = 0.0;
  int width = 0;    ///< image size, pixels
  int height = 0;

  /// From a focal length in metres and the sensor's pixels per metre (Table I style):
  /// fx = focal_m * px_per_m_x, fy = focal_m * px_per_m_y.
  static CameraIntrinsics fromMetric(double focal_m, double px_per_m_x, double px_per_m_y,
                                     double u0, double v0, int width, int height);

  /// Empty string when valid; otherwise the name of the bad parameter and the reason.
  std::string validate() const;

  Matrix3d K() const;
  Matrix3d Kinv() const;

  /// Pixel (u, v) -> normalised (x, y).
  Vector2d toNormalized(const Vector2d& uv) const {
    return {(uv.x() - u0) / fx, (uv.y() - v0) / fy};
  }
  /// Normalised (x, y) -> pixel (u, v).
  Vector2d toPixel(const Vector2d& xy) const { return {u0 + fx * xy.x(), v0 + fy * xy.y()}; }

  /// True when the pixel lies inside [0, width] x [0, height] shrunk by `margin` pixels.
  bool contains(const Vector2d& uv, double margin = 0.0) const {
    return uv.x() >= margin && uv.y() >= margin && uv.x() <= width - margin &&
           uv.y() <= height - margin;
  }
};

/// InvalidCamera: the intrinsics do not validate (fx or fy not > 0, a size not > 0, a NaN): no
/// projection is computed (xy and uv are NaN).
enum class Visibility { InView, OutsideImage, BehindCamera, InvalidCamera };

constexpr std::string_view toString(Visibility v) {
  switch (v) {
    case Visibility::InView: return "in_view";
    case Visibility::OutsideImage: return "outside_image";
    case Visibility::BehindCamera: return "behind_camera";
    case Visibility::InvalidCamera: return "invalid_camera";
  }
  return "behind_camera";
}

/// Projection of one 3D point.
struct Projection {
  Vector2d xy = Vector2d::Zero();  ///< normalised coordinates (undefined when behind the camera)
  Vector2d uv = Vector2d::Zero();  ///< pixel coordinates (undefined when behind the camera)
  double Z = 0.0;                  ///< depth along the optical axis, metres
  Visibility visibility = Visibility::BehindCamera;
};

/// Projects cP (metres, camera frame). Projection::visibility:
///   InView         in front of the camera (Z > min_depth), its pixel inside the image
///   OutsideImage   in front of the camera, its pixel outside the image (also a NaN X or Y: the
///                  pixel is then NaN)
///   BehindCamera   Z <= min_depth, or a NaN Z (xy and uv are not computed)
///   InvalidCamera  the intrinsics do not validate (checked at every call: a few comparisons);
///                  xy and uv are NaN
Projection project(const CameraIntrinsics& cam, const Vector3d& cP, double min_depth = 1e-6);

}  // namespace vservo
