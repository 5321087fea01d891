// vservo/vision/rod_edge_extractor.hpp - the I4R's rod edges tracked in grey images: a
// FeatureExtractor (vision/feature_extractor.hpp) producing the 16 edge lines of
// LegEdgeMeasurement's layout (line LegEdgeMeasurement::index(leg, rod, edge)).
//
// Frames: pixel frame p (geometry/camera.hpp); lines are unit 3-vectors p_n with
// p_n . (u, v, 1) = 0, oriented and labelled by features/cylinder_edge.hpp. The extractor is
// initialised near a coarse prediction made with the CONTROLLER's model (kinematic parameters,
// intrinsics, camera pose cMb) at a pose the operator knows (initialiseAt: the start pose after
// homing, the goal pose for the desired image), with OpenCV's LSD detector and moving-edge
// refinement (vision/edge_tracker.hpp); afterwards each edge is tracked from frame to frame by
// vision/edge_set_tracker.hpp (a constant-velocity prediction of each line, a wider search on a
// miss: real edges moving 15 px between frames are kept, tests/test_real_trackers.cpp) and
// re-detected near its prediction after a loss. An edge that cannot be found is NotFound
// (never replaced by a guess); two trackers of one rod that land on the same image edge are both
// dropped. Each found line carries its 1-sigma direction uncertainty from the fit.
// With lens distortion in the model's camera the lines are in ideal (undistorted) pixels: the
// tracker samples the image through the lens (vision/image_lens.hpp), so the edge points are
// undistorted before the line fit.
#pragma once

#include <array>

#include <opencv2/core.hpp>

#include "vservo/control/leg_edge_ibvs.hpp"
#include "vservo/vision/edge_set_tracker.hpp"
#include "vservo/vision/edge_tracker.hpp"
#include "vservo/vision/feature_extractor.hpp"
#include "vservo/vision/opencv_image.hpp"

namespace vservo {

class RodEdgeExtractor final : public FeatureExtractor {
 public:
  /// rods: 1 (rod 1 of each leg) or 2. Throws InvalidArgument on bad settings.
  RodEdgeExtractor(const LegEdgeModel& model, const MovingEdgeSettings& settings, int rods);

  std::string_view name() const override { return "rod_edges"; }
  int pointCount() const override { return 0; }
  int lineCount() const override { return LegEdgeMeasurement::kEdges; }
  /// Per edge: Ok (tracked, with its 1-sigma direction), or NotFound (not found near its
  /// prediction or its last position, one of two trackers of a rod on the same image edge, a rod
  /// that is not tracked (rods = 1), or a frame without a grey image). Never OutOfView: the
  /// extractor does not know where the image bounds cut a rod. Throws InvalidArgument
  /// (checkFrameImage, vision/opencv_image.hpp) when the frame's image is inconsistent (a pixel
  /// buffer shorter than its size) or not the size of the model's camera.
  void extract(const Frame& frame, Measurements& out) override;

  /// The next extract() re-initialises every edge from the model's prediction at `coarse_pose`.
  void initialiseAt(const I4rPose& coarse_pose);

  /// Edges not found at the last frame, re-detections since the start, and edges found by the
  /// wide search after a miss of the normal one since the start.
  int lostEdges() const { return lost_; }
  int reinitialisations() const { return static_cast<int>(tracker_.reinitialisations()); }
  long wideSearches() const { return tracker_.wideSearches(); }
  const std::array<TrackedEdge, 16>& edges() const { return edges_; }
  /// Whether edge idx (LegEdgeMeasurement::index, 0..15) is being tracked. Throws IndexError
  /// (core/error.hpp) for another idx.
  bool tracking(int idx) const {
    return tracking_[static_cast<std::size_t>(checkedIndex("RodEdgeExtractor::tracking", "idx", idx, 16))];
  }
  /// The last frame with the tracked edges drawn (BGR).
  cv::Mat overlay(const cv::Mat& grey) const;

 private:
  LegEdgeModel model_;
  MovingEdgeSettings settings_;
  int rods_;
  std::array<TrackedEdge, 16> edges_;
  std::array<bool, 16> tracking_{};
  bool initialise_ = false;
  I4rPose coarse_;
  ImageLens lens_;
  EdgeSetTracker tracker_;
  int lost_ = 0;
};

}  // namespace vservo
