#include "vservo/vision/image_lens.hpp"

#include <cmath>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

ImageLens::ImageLens(const CameraIntrinsics& camera) : camera_(camera) {
  if (const std::string why = camera.validate(); !why.empty()) throw InvalidArgument("camera." + why);
  identity_ = !camera.hasDistortion();
  if (identity_) return;
  const double rmax = camera.distortion.maxRadius(1.0 / 3.0);
  max_r2_ = std::isfinite(rmax) ? rmax * rmax : kInf;
  // The box of the ideal positions of the image's pixels: the border, and a 4 px grid inside
  // (with a strongly negative k1 part of the border may have no preimage, and the valid region's
  // edge is then the fold circle inside the image), grown by the grid step.
  auto add = [&](double u, double v) {
    const Vector2d p = camera.idealFromImage(Vector2d(u, v));
    if (p.allFinite()) bounds_.extend(p);
  };
  for (int c = 0; c < camera.width; ++c) add(c, 0), add(c, camera.height - 1);
  for (int r = 0; r < camera.height; ++r) add(0, r), add(camera.width - 1, r);
  for (int r = 0; r < camera.height; r += 4)
    for (int c = 0; c < camera.width; c += 4) add(c, r);
  if (!bounds_.isEmpty()) {
    const Vector2d grow = Vector2d::Constant(4.0 * std::max(1.0, bounds_.sizes().maxCoeff() / std::max(camera.width, camera.height)));
    bounds_.extend(bounds_.min() - grow);
    bounds_.extend(bounds_.max() + grow);
  }
  if (bounds_.isEmpty()) throw InvalidArgument("camera.distortion: no image pixel has an undistorted position");
}

}  // namespace vservo
