// vservo/vision/corner_extractor.hpp - the planning target's four corners tracked in grey images
// (vision/corner_tracker.hpp) as a FeatureExtractor (vision/feature_extractor.hpp).
//
// Output: the four corners' pixels (pixel frame p, order 1-4 of the target), their statuses (Ok,
// OutOfView, NotFound: a lost corner has NaN pixels and is never replaced by its prediction),
// their normalised coordinates through the controller's intrinsics `model`, and the per-point
// depth the frame carries (Frame::point_depth_m: a simulated camera gives the truth; a point with a
// depth <= 0 is BehindCamera). The first frame, and the first after reinitialise(), searches
// around the given pixel predictions; the others track from frame to frame.
#pragma once

#include <opencv2/core.hpp>

#include "vservo/geometry/camera.hpp"
#include "vservo/vision/corner_tracker.hpp"
#include "vservo/vision/feature_extractor.hpp"

namespace vservo {

class CornerExtractor final : public FeatureExtractor {
 public:
  /// Throws InvalidArgument on bad settings or model intrinsics.
  CornerExtractor(const CornerTrackerSettings& settings, const CameraIntrinsics& model);

  std::string_view name() const override { return "corners"; }
  int pointCount() const override { return 4; }
  int lineCount() const override { return 0; }
  /// Per corner (see the header comment): Ok, OutOfView or NotFound as the tracker reports it, or
  /// BehindCamera when the frame's depth of that corner is <= 0; a frame without a grey image
  /// gives NotFound for all four. Throws InvalidArgument (checkFrameImage,
  /// vision/opencv_image.hpp) when the frame's image is inconsistent (a pixel buffer shorter than
  /// its size) or not the size of the model's camera.
  void extract(const Frame& frame, Measurements& out) override;
  /// The next extract() initialises around these pixels (2 x 4).
  void reinitialise(const Eigen::Matrix2Xd& predicted_uv) override;

  /// Frames where a corner was not Ok, and initialisations, since construction.
  long lostFrames() const { return lost_frames_; }
  long initialisations() const { return initialisations_; }
  const CornerMeasurement& last() const { return tracker_.last(); }
  /// The last frame with the found corners marked (BGR).
  cv::Mat overlay(const cv::Mat& grey, const cv::Scalar& colour = cv::Scalar(60, 220, 60)) const;

 private:
  CornerTracker tracker_;
  CameraIntrinsics model_;
  bool initialise_next_ = true;
  std::array<Vector2d, 4> guess_{};
  long lost_frames_ = 0;
  long initialisations_ = 0;
};

}  // namespace vservo
