// vservo/vision/feature_extractor.hpp - a frame in, measurements out.
//
// An extractor turns one Frame (vision/camera_source.hpp) into Measurements (core/measurement.hpp):
// pixel positions of points and pixel-frame lines, with a status per feature. A feature it cannot
// measure is reported (the statuses are listed at extract() below), never replaced by a guess. Extractors that track from
// frame to frame keep their state between calls; reinitialise() makes the next call search again
// from the given pixel predictions (after a loss, or after an open-loop motion).
//
// extract() never throws; after setup it should allocate nothing (the trackers of vision/ reuse
// their buffers from frame to frame, OpenCV's detectors excepted: docs/architecture.md).
#pragma once

#include <string_view>

#include "vservo/core/measurement.hpp"
#include "vservo/vision/camera_source.hpp"

namespace vservo {

class FeatureExtractor {
 public:
  virtual ~FeatureExtractor() = default;
  virtual std::string_view name() const = 0;
  /// Sizes of the measurements this extractor writes (points, lines).
  virtual int pointCount() const = 0;
  virtual int lineCount() const = 0;
  /// Measures `frame` into `out`, which the shipped image extractors first fit to pointCount() x
  /// lineCount() (Measurements::fitTo: no allocation when the caller sized it, as the servo loop
  /// does; a Measurements of other sizes is resized, never written past; PassThroughExtractor
  /// copies the frame's features whatever their sizes); out.frame and out.time_s are
  /// the frame's index and capture time. Per feature (Measurements::point_status, line_status),
  /// what an implementation may report:
  ///   Ok            measured
  ///   OutOfView     outside the image, or too close to its border to be measured
  ///   BehindCamera  behind the camera (only where the frame carries depths: simulated sources)
  ///   NotFound      in view, or not known to be out of it, but not found (occlusion, contrast,
  ///                 clutter), and every feature of a frame without a usable image
  /// The values of a feature that is not Ok are not measurements (NaN, or the last ones): read
  /// them only when Ok. The servo loop passes the statuses to the controller, which returns
  /// FeatureLost when a feature it uses is not Ok; the stop rule's pixel tolerance is then not met.
  virtual void extract(const Frame& frame, Measurements& out) = 0;
  /// The next extract() starts again from these predicted point pixels (2 x pointCount()).
  /// Extractors without a notion of prediction ignore it.
  virtual void reinitialise(const Eigen::Matrix2Xd& /*predicted_uv*/) {}
};

/// For sources that deliver features directly (Frame::has_features): copies them.
class PassThroughExtractor final : public FeatureExtractor {
 public:
  PassThroughExtractor(int points, int lines) : points_(points), lines_(lines) {}
  std::string_view name() const override { return "pass_through"; }
  int pointCount() const override { return points_; }
  int lineCount() const override { return lines_; }
  /// Copies the frame's features, their statuses included.
  void extract(const Frame& frame, Measurements& out) override {
    out = frame.features;  // same sizes: no allocation (the servo loop refuses other sizes by name)
    out.frame = frame.index;
    out.time_s = frame.capture_time_s;
  }

 private:
  int points_, lines_;
};

}  // namespace vservo
