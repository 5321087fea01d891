// vservo/vision/edge_set_tracker.hpp - straight image edges followed from frame to frame with a
// prediction from their last motion and a wider search on a miss: the tracking loop shared by the
// I4R's rod edges (vision/rod_edge_extractor.hpp), the hexapod's leg edges
// (vision/hexapod_edge_extractor.hpp) and, for its prediction and wide search, the line tracker of
// `vservo track` (vision/trackers.hpp).
//
// Frames and units: those of vision/edge_tracker.hpp. Pixel frame (OpenCV convention), units
// pixels; lines (a, b, c) with a u + b v + c = 0, (a, b) unit, in ideal (undistorted) pixels when
// the EdgeImage has a lens, the tracked object on the negative side.
//
// Per frame, for an edge being tracked:
//  1. the prediction: constant velocity of the line parameters (the normal's angle and the
//     offset c) from the last two frames where it was found, the extent's ends kept
//     (predictEdge, ExtentPrediction::KeepEnds); the last position when there is only one;
//  2. the moving-edge search (trackEdge) at the normal range from the prediction;
//  3. on a miss, the same search at wide_search_factor times the range, accepted only with
//     inliers at min_inlier_fraction of the sample positions inside the image (a wide search in a
//     textured region collects noise maxima), then refined at the normal range from the line
//     found (searchEdge);
//  4. on a miss again, the detector path: LSD segments near the prediction (initialiseEdge),
//     counted as a re-initialisation; the motion is forgotten.
// With the default settings (range 4 px, factor 4) an edge whose motion changes by up to 16 px
// between frames is found by the search itself, and a steady motion of any speed by the
// prediction.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vservo/vision/edge_tracker.hpp"
#include "vservo/vision/image_lens.hpp"

namespace vservo {

/// What a prediction does with the extent: moves its midpoint by its last motion (the line
/// tracker's extent, fixed by the operator), or keeps last's ends, projected on the predicted line
/// (the rod trackers, whose ends are found again at every frame: their jitter along the line is
/// not a motion, and extrapolating it shrinks a rod's extent frame after frame).
enum class ExtentPrediction { MoveMidpoint, KeepEnds };

/// The constant-velocity prediction of an edge found at `previous` and then at `last` (one frame
/// apart): the normal's angle and the offset c advance by their last change; the extent as
/// `extent` says, its length and the polarity are last's.
TrackedEdge predictEdge(const TrackedEdge& previous, const TrackedEdge& last,
                        ExtentPrediction extent = ExtentPrediction::MoveMidpoint);

/// One moving-edge search from `seed` at search_range_px * range_factor: trackEdge, accepted when
/// its inliers are at least min_inlier_fraction of the sample positions of seed's extent inside
/// the image (end_margin_px from its border; 0 accepts any Ok result), and, for a range_factor
/// above 1, refined by a second trackEdge at the normal range from the line found. Returns Ok (out
/// the edge) or Lost (trackEdge's Lost, too few inliers, or the refinement Lost).
EdgeStatus searchEdge(const EdgeImage& image, const TrackedEdge& seed, const MovingEdgeSettings& s,
                      double range_factor, double min_inlier_fraction, TrackedEdge& out);

struct FastMotionSettings {
  bool predict = true;              ///< constant-velocity prediction (else the last position)
  /// The search range of the second try, in normal ranges (1: no second try); the wide range is
  /// capped at 30 px (the longest normal search of trackEdge).
  double wide_search_factor = 4.0;
  double min_inlier_fraction = 0.5; ///< of the wide search (see searchEdge)
  /// "" when valid, else "<field>: <rule>".
  std::string validate() const;
};

/// Up to kMaxEdges edges tracked in pairs (pair k: edges 2k and 2k + 1, the two edges of one rod
/// or leg). Holds each edge's last two positions; no allocation per frame once the LSD segment
/// list of a re-detection has grown (tracking alone allocates nothing after the first frames).
class EdgeSetTracker {
 public:
  static constexpr int kMaxEdges = 16;
  /// Throws InvalidArgument ("extraction.<field>: ...") on bad settings or an edge count outside
  /// 2..kMaxEdges or odd.
  EdgeSetTracker(int edges, const MovingEdgeSettings& settings, const FastMotionSettings& fast = {});

  /// Starts a frame. `image`: grey, 8-bit or float (not copied: it must outlive this frame's
  /// calls below); `lens`: the camera's (identity: image pixels), kept by pointer until the next
  /// beginFrame. Before the first beginFrame every edge is Lost.
  void beginFrame(const cv::Mat& image, const ImageLens& lens);
  /// Edge idx from a coarse prediction (the model's), by LSD and moving-edge refinement; the
  /// edge's motion is forgotten. Returns Ok, or Lost (initialiseEdge's reasons; the edge keeps its
  /// last line for a later re-detection). Throws IndexError for an idx outside 0..edges-1.
  EdgeStatus initialise(int idx, const TrackedEdge& coarse);
  /// Marks edge idx not found in this frame without a search (a rod the model says is not
  /// visible); its last line is kept. Throws IndexError for an idx outside 0..edges-1.
  void miss(int idx);
  /// Edge idx in this frame from its own history (steps 1-4 of the header comment; an edge lost
  /// in the last frame goes to step 4 from its last line; an edge never found stays Lost).
  /// Returns Ok or Lost. Throws IndexError for an idx outside 0..edges-1.
  EdgeStatus track(int idx);
  /// The two edges of a pair found on one image edge (the second's line within 2 px of the
  /// first's midpoint) are both dropped (tracking false). Throws IndexError for a pair outside
  /// 0..edges/2-1.
  void separatePair(int pair);

  int edges() const { return n_; }
  /// Whether edge idx was found in the current frame. Throws IndexError for another idx.
  bool tracking(int idx) const;
  /// The last position of edge idx (the current frame's when tracking(idx)). Throws IndexError.
  const TrackedEdge& edge(int idx) const;
  /// Re-detections by LSD after a loss (step 4), and wide searches that found the edge (step 3),
  /// since construction.
  long reinitialisations() const { return reinit_; }
  long wideSearches() const { return wide_; }

 private:
  const std::vector<cv::Vec4f>& segments();
  void found(int idx, const TrackedEdge& e, bool keep_motion);

  int n_;
  MovingEdgeSettings s_;
  FastMotionSettings fast_;
  std::array<TrackedEdge, kMaxEdges> edges_{}, previous_{};
  std::array<bool, kMaxEdges> tracking_{}, has_previous_{};
  const ImageLens* lens_ = nullptr;
  EdgeImage frame_{cv::Mat()};
  std::vector<cv::Vec4f> segments_;
  bool have_segments_ = false;
  long reinit_ = 0, wide_ = 0;
};

}  // namespace vservo
