// vservo/vision/hexapod_edge_extractor.hpp - the hexapod's 12 leg edges tracked in grey images: a
// FeatureExtractor (vision/feature_extractor.hpp) producing the lines of the leg-observation law
// (line hexapodEdgeIndex(leg, edge) = 2 leg + edge, control/hexapod_leg_ibvs.hpp).
//
// Frames: pixel frame p (geometry/camera.hpp); lines are unit 3-vectors p_n with
// p_n . (u, v, 1) = 0, oriented and labelled by features/cylinder_edge.hpp (edge 1 such that
// n1 x n2 points from the base joint to the platform joint). The extractor is initialised near a
// coarse prediction made with the CONTROLLER's model (the hexapod's joints, leg radius,
// intrinsics, camera pose cMb) at a pose the operator knows (initialiseAt: the home pose after
// homing, the goal pose for the taught image), with OpenCV's LSD detector and moving-edge
// refinement (vision/edge_tracker.hpp), as the I4R's rods (vision/rod_edge_extractor.hpp); then
// each edge is tracked from frame to frame by the same loop (vision/edge_set_tracker.hpp: a
// constant-velocity prediction, a wider search on a miss) and re-detected near its prediction
// after a loss.
// The model's platform joints serve only this prediction, never the control law. An edge that
// cannot be found is NotFound (never replaced by a guess); the two trackers of one leg landing on
// the same image edge are both dropped. Each found line carries its 1-sigma direction uncertainty.
#pragma once

#include <array>
#include <vector>

#include <opencv2/core.hpp>

#include "vservo/control/hexapod_leg_ibvs.hpp"
#include "vservo/robots/hexapod.hpp"
#include "vservo/vision/edge_set_tracker.hpp"
#include "vservo/vision/edge_tracker.hpp"
#include "vservo/vision/feature_extractor.hpp"
#include "vservo/vision/image_lens.hpp"

namespace vservo {

class HexapodEdgeExtractor final : public FeatureExtractor {
 public:
  /// `robot`, `camera`, `cMb`: the controller's model (for the coarse prediction). Throws
  /// InvalidArgument on bad settings or a model that does not validate.
  HexapodEdgeExtractor(const HexapodModel& robot, const CameraIntrinsics& camera, const Pose& cMb,
                       const MovingEdgeSettings& settings);
  std::string_view name() const override { return "hexapod_leg_edges"; }
  int pointCount() const override { return 0; }
  int lineCount() const override { return kHexapodEdges; }
  /// Per edge: Ok (tracked, with its 1-sigma direction) or NotFound (not found near its prediction
  /// or its last position, one of two trackers of a leg on the same image edge, or a frame without
  /// a grey image). Throws InvalidArgument (checkFrameImage) for an image inconsistent with its
  /// buffer or not of the model camera's size.
  void extract(const Frame& frame, Measurements& out) override;
  /// The next extract() re-initialises every edge from the model's prediction at bMp.
  void initialiseAt(const Pose& coarse_bMp);
  int lostEdges() const { return lost_; }
  int reinitialisations() const { return static_cast<int>(tracker_.reinitialisations()); }
  /// Edges found by the wide search after a miss of the normal one, since the start.
  long wideSearches() const { return tracker_.wideSearches(); }
  /// The last frame with the tracked edges drawn (BGR).
  cv::Mat overlay(const cv::Mat& grey) const;

 private:
  HexapodModel robot_;
  CameraIntrinsics camera_;
  Pose cMb_;
  MovingEdgeSettings settings_;
  ImageLens lens_;
  std::array<TrackedEdge, kHexapodEdges> edges_;
  std::array<bool, kHexapodEdges> tracking_{};
  bool initialise_ = false;
  Pose coarse_ = Pose::Identity();
  EdgeSetTracker tracker_;
  int lost_ = 0;
};

}  // namespace vservo
