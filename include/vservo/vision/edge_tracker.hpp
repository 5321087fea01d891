// vservo/vision/edge_tracker.hpp - moving-edge tracking of straight image edges (the rods' edges).
//
// Pixel frame (OpenCV convention, see render.hpp), units pixels. A line is (a, b, c) with
// a u + b v + c = 0, (a, b) unit, oriented so that the tracked object (the rod's band) lies on the
// negative side: the orientation of features/cylinder_edge.hpp's pixel lines.
//
// Tracking (ViSP's moving-edge idea, written for vservo): sample points every sample_step_px
// along the predicted edge (inside its known extent), search along the normal of the predicted
// line for the gradient extremum of the expected polarity, refine it to sub-pixel accuracy (a
// parabola through the sampled gradient), then fit the line to the edge points with a robust
// M-estimator (Tukey's biweight, iteratively reweighted total least squares, scale from the
// median absolute deviation). The fit reports its uncertainty (1-sigma direction and offset).
// A global detector (OpenCV's LSD) initialises an edge near a coarse prediction, on the first
// frame and after a loss.
//
// Lens distortion: an EdgeImage built with an ImageLens (vision/image_lens.hpp) makes every
// function below work in IDEAL pixels (undistorted): lines, extents and edge points are ideal,
// the samples read the image at their distorted positions, so the edge points are undistorted
// before the line fit and a straight 3D edge gives a straight line. LSD segments are detected in
// the image: map their ends with toIdealSegments() before initialiseEdge().
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "vservo/core/types.hpp"
#include "vservo/vision/image_lens.hpp"

namespace vservo {

struct MovingEdgeSettings {
  double sample_step_px = 3.0;    ///< spacing of the search points along the edge
  double search_range_px = 4.0;   ///< half-length of the search along the normal
  double end_margin_px = 8.0;     ///< distance kept from the ends of the known extent
  double min_gradient = 6.0;      ///< grey levels per pixel: weaker extrema are not edges
  int min_points = 10;            ///< fewer inliers: the edge is lost
  double tukey_c = 4.685;         ///< Tukey constant, in units of the robust residual scale
  int irls_iterations = 8;
  /// Refine each edge point by fitting a blurred step plus an inside intensity ramp to the
  /// profile (removes the inward bias of the gradient maximum on shaded rods); else the
  /// parabola through the gradient maximum.
  bool profile_fit = true;
  double lsd_max_angle_deg = 4.0;     ///< LSD segment vs prediction: direction tolerance
  double lsd_max_distance_px = 5.0;   ///< LSD segment vs prediction: distance tolerance
  std::string validate() const;
};

enum class EdgeStatus { Ok, Lost };

constexpr std::string_view toString(EdgeStatus v) {
  switch (v) {
    case EdgeStatus::Ok: return "ok";
    case EdgeStatus::Lost: return "lost";
  }
  return "lost";
}

struct TrackedEdge {
  Vector3d line = Vector3d::Zero();  ///< (a, b, c), (a, b) unit, object on the negative side
  Vector2d p0 = Vector2d::Zero();    ///< extent of the edge along the line (pixels)
  Vector2d p1 = Vector2d::Zero();
  double polarity = -1.0;            ///< sign of dI/dt along +normal at the edge
  int inliers = 0;
  double rms_px = 0.0;               ///< RMS distance of the inliers to the line
  double angle_std_rad = 0.0;        ///< 1-sigma uncertainty of the direction
  double offset_std_px = 0.0;        ///< 1-sigma uncertainty of the position at the centre
  EdgeStatus status = EdgeStatus::Lost;
};

/// A grey image prepared once per frame for the trackers, and the lens of its camera (nullptr, or
/// an identity lens: the trackers work in image pixels). An 8-bit or float image is read in place
/// (not copied: it must outlive the EdgeImage's use); other depths are converted to CV_32F.
struct EdgeImage {
  cv::Mat gray;  ///< CV_8U or CV_32F
  const ImageLens* lens = nullptr;  ///< not owned; outlives the EdgeImage
  explicit EdgeImage(const cv::Mat& image, const ImageLens* lens = nullptr);
};

/// Robust total-least-squares line through weighted points (IRLS with Tukey weights).
/// Returns false when fewer than `min_points` points keep a non-zero weight.
bool fitLineRobust(const std::vector<Vector2d>& points, const MovingEdgeSettings& s, Vector3d& line,
                   std::vector<double>& weights, double& rms, double& angle_std, double& offset_std);

/// Tracks one edge from its prediction (line, extent, polarity) into `out`. Returns Ok (and
/// out.status Ok), or Lost: a degenerate or non-finite prediction, a predicted extent outside the
/// image, or fewer than min_points edge points left by the robust fit.
EdgeStatus trackEdge(const EdgeImage& image, const TrackedEdge& predicted, const MovingEdgeSettings& s,
                     TrackedEdge& out);

/// Line segments of the whole image from OpenCV's LSD detector (u0, v0, u1, v1 per segment).
std::vector<cv::Vec4f> detectSegments(const cv::Mat& image);
/// The segments' ends in ideal pixels (segments with an end beyond the lens' fold are dropped).
void toIdealSegments(const ImageLens& lens, std::vector<cv::Vec4f>& segments);

/// Initialises an edge near a coarse prediction: the LSD segments parallel to and near the
/// predicted line, then moving-edge refinement (polarity measured from the image). Returns Ok (and
/// out.status Ok), or Lost when the prediction is degenerate, no segment agrees, or too few edge
/// points do (trackEdge).
EdgeStatus initialiseEdge(const EdgeImage& image, const std::vector<cv::Vec4f>& segments,
                          const TrackedEdge& coarse, const MovingEdgeSettings& s, TrackedEdge& out);

}  // namespace vservo
