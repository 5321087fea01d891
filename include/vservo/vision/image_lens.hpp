// vservo/vision/image_lens.hpp - the mapping between image pixels (distorted, where a detector
// measures) and ideal pixels (undistorted, u = u0 + fx x) of one camera, for the trackers.
//
// Frames: see geometry/camera.hpp (image, ideal and normalised coordinates). The moving-edge
// tracker (vision/edge_tracker.hpp) works in IDEAL pixels when given a lens: it samples the
// predicted straight ideal line, reads the image at the distorted positions of its samples, so
// each edge point is found directly in ideal (undistorted) pixels and the line fit is that of a
// straight edge. Without distortion every mapping is the identity (and the trackers take the
// plain code path).
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "vservo/core/types.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

class ImageLens {
 public:
  /// The identity (no distortion; bounds unset: the image's own).
  ImageLens() = default;
  /// Precomputes the fold radius and the ideal bounds of the image. Throws InvalidArgument on an
  /// invalid camera.
  explicit ImageLens(const CameraIntrinsics& camera);

  bool identity() const { return identity_; }
  const CameraIntrinsics& camera() const { return camera_; }
  /// Ideal pixel -> image pixel; NaN where the lens compresses the image more than 3 times
  /// radially (the radial slope of the distortion below 1/3: near the fold of a strongly negative
  /// k1 an image pixel spans many ideal pixels and an edge position there is worth little).
  Vector2d toImage(const Vector2d& ideal) const {
    if (identity_) return ideal;
    const Vector2d xy = camera_.toNormalized(ideal);
    if (!(xy.squaredNorm() < max_r2_)) return Vector2d::Constant(kNaN);
    return camera_.imagePixel(xy);
  }
  /// Image pixel -> ideal pixel; NaN where the model has no inverse or beyond toImage's radius.
  Vector2d toIdeal(const Vector2d& image) const {
    if (identity_) return image;
    const Vector2d p = camera_.idealFromImage(image);
    if (!(camera_.toNormalized(p).squaredNorm() < max_r2_)) return Vector2d::Constant(kNaN);
    return p;
  }
  /// The undistorted radius (normalised) beyond which toImage() and toIdeal() give NaN.
  double trustedRadius() const { return std::sqrt(max_r2_); }
  /// The bounding box of the ideal positions of the image's pixel centres (distortion only).
  const Eigen::AlignedBox2d& idealBounds() const { return bounds_; }

 private:
  CameraIntrinsics camera_;
  bool identity_ = true;
  double max_r2_ = 0.0;
  Eigen::AlignedBox2d bounds_;
};

}  // namespace vservo
