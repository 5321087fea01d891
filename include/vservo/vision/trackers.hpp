// vservo/vision/trackers.hpp - trackers of single features in real grey images: a straight edge
// (moving edges), a dot (blob: centroid and moments, the classic 4-dot target's feature, as ViSP's
// vpDot2), an image corner (sub-pixel corner, pyramidal optical flow) and AprilTags (libapriltag:
// each tag's four corners and its pose).
//
// Frames: image pixels (distorted, where the camera sees them) for every point; lines in ideal
// pixels (undistorted, geometry/camera.hpp) a u + b v + c = 0 with (a, b) unit, the edge points
// undistorted before the fit (vision/image_lens.hpp); normalised coordinates through the lens of
// the camera each tracker is given. Poses cMo in metres (the tag frame: see AprilTagDetector).
//
// Every tracker: initialise() from the operator's hint (two points, a pixel, a tag id), track()
// at each following frame. A frame where the feature cannot be measured makes it NotFound (never
// a guess: its coordinates are NaN, centroid(), position(), edge().line; lastCentroid(),
// lastPosition(), lastEdge() say where it was last measured); the next frames try to
// re-initialise it through the detector path (LSD segments near
// the last line, blobs near the last dot, corners near the last corner, the tag detector), and
// each success is counted (reinitialisations()). Fast motion: each tracker predicts the feature
// from its last two positions (constant velocity) and, when the normal search fails there, widens
// it (the line: 3 times the search range, then coarse to fine on pyramid levels 1 and 2; the
// dot: a window growing with the speed; the corner: 3 pyramid levels of optical flow) so that
// 10 px and more between frames are followed.
// Every measurement carries its 1-sigma uncertainty (see each tracker).
// Every tracker's constructor throws InvalidArgument on bad settings or an invalid camera (the
// message names the tracker and the field).
// What throws at a frame (checkTrackerImage, InvalidArgument naming the tracker): an image that is
// not 8-bit grey (CV_8UC1: a colour image must be converted first), or one whose size is not the
// camera model's (CameraIntrinsics::width x height: a calibration of another resolution would use
// the wrong principal point). These are setup errors of the caller; in a ServoLoop the robot is
// stopped before the exception leaves run() (loop/servo_loop.hpp). An empty image throws nothing
// (the feature is NotFound). A seed or hint that is not finite finds nothing (false, NotFound).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "vservo/core/measurement.hpp"
#include "vservo/core/types.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/vision/edge_tracker.hpp"
#include "vservo/vision/image_lens.hpp"

namespace vservo {

/// The check every tracker makes of its image (see the header comment): throws InvalidArgument,
/// "<tracker>: ...", when a non-empty `grey` is not CV_8UC1 or not camera.width x camera.height.
void checkTrackerImage(std::string_view tracker, const cv::Mat& grey, const CameraIntrinsics& camera);

// ------------------------------------------------------------------ line

struct LineTrackerSettings {
  MovingEdgeSettings edge;            ///< the moving-edge search and fit
  double wide_search_factor = 3.0;    ///< the search range of the second try (after a miss)
  double reinit_distance_px = 20.0;   ///< LSD segments this close to the last line re-initialise it
  double reinit_angle_deg = 8.0;
  /// A found line needs inliers at this fraction of its sample positions inside the image.
  double min_inlier_fraction = 0.5;
  std::string validate() const;
};

/// A straight edge between two points given in the first frame. The measured line is in ideal
/// pixels (object side unknown: oriented so that the brighter side is negative); uncertainty:
/// the fit's 1-sigma direction (rad) and offset (px).
class LineTracker {
 public:
  LineTracker(const LineTrackerSettings& settings, const CameraIntrinsics& camera);
  /// a, b: two image pixels on the edge (the extent to track). False when no edge is found (or
  /// a or b is not finite). Throws InvalidArgument for an image that is not CV_8UC1
  /// of the camera's size (checkTrackerImage).
  bool initialise(const cv::Mat& grey, const Vector2d& a, const Vector2d& b);
  /// The next frame. False when the edge is lost in this frame (status NotFound). Throws InvalidArgument for an image that is not CV_8UC1
  /// of the camera's size (checkTrackerImage).
  bool track(const cv::Mat& grey);
  FeatureStatus status() const { return status_; }
  /// The measured edge, ideal pixels. A lost edge (status() not Ok) has NaN line, p0 and p1
  /// (never the last frame's values); lastEdge() is where it was last measured.
  TrackedEdge edge() const;
  const TrackedEdge& lastEdge() const { return edge_; }  ///< ideal pixels, the last measured edge
  /// The extent's two ends in image pixels: k = 0 or 1 (IndexError, core/error.hpp, otherwise);
  /// NaN when the edge is lost.
  Vector2d endImage(int k) const;
  long reinitialisations() const { return reinit_; }
  long lostFrames() const { return lost_; }
  const ImageLens& lens() const { return lens_; }

 private:
  bool refine(const EdgeImage& img, TrackedEdge seed, double range_factor);
  bool coarseToFine(const cv::Mat& grey, const EdgeImage& img, const TrackedEdge& predicted);
  LineTrackerSettings s_;
  CameraIntrinsics camera_;
  ImageLens lens_;
  TrackedEdge edge_, previous_;
  bool has_previous_ = false;
  FeatureStatus status_ = FeatureStatus::NotFound;
  long reinit_ = 0, lost_ = 0;
};

// ------------------------------------------------------------------ dot

struct DotTrackerSettings {
  double init_window_px = 81.0;  ///< the window searched at initialisation
  double min_area_px = 6.0;      ///< smaller blobs are noise
  double max_area_px = 1e5;
  double size_precision = 0.5;   ///< area ratio to the last frame within [p, 1/p] (vpDot2's idea)
  double reinit_window_factor = 4.0;  ///< the re-initialisation window, in dot sizes
  double min_contrast_grey = 15.0;    ///< mean inside vs the surrounding ring, grey levels
  std::string validate() const;
};

/// One dot: a connected region darker or brighter than its surroundings (the polarity and the
/// threshold are learned at initialisation, Otsu in the window, and the threshold follows the
/// contrast: the midpoint of the inside and the surrounding ring's mean levels, each frame).
/// Outputs the centroid (image pixels) and the second-order central moments (px^2, m00 = area).
/// Uncertainty of the centroid: each boundary pixel's classification +-0.5 px (uniform):
/// sigma = sqrt(P / 24) r / A for a blob of area A, perimeter P and radius r = sqrt(A / pi).
class DotTracker {
 public:
  DotTracker(const DotTrackerSettings& settings, const CameraIntrinsics& camera);
  /// The dot under (or next to) the seed pixel; false (NotFound) when there is none or the seed
  /// is not finite. Throws InvalidArgument for an image that is not CV_8UC1
  /// of the camera's size (checkTrackerImage).
  bool initialise(const cv::Mat& grey, const Vector2d& seed);
  /// The next frame; false when the dot is lost in it (NotFound). Throws InvalidArgument for an image that is not CV_8UC1
  /// of the camera's size (checkTrackerImage).
  bool track(const cv::Mat& grey);
  FeatureStatus status() const { return status_; }
  /// Image pixels; NaN when the dot is lost (status() not Ok: never the last frame's centroid).
  Vector2d centroid() const { return status_ == FeatureStatus::Ok ? c_ : Vector2d(Vector2d::Constant(kNaN)); }
  /// Where the dot was last measured (image pixels), also while it is lost: for overlays.
  const Vector2d& lastCentroid() const { return c_; }
  /// Undistorted normalised coordinates of centroid() (NaN when lost).
  Vector2d normalized() const { return camera_.normalizedFromImage(centroid()); }
  double area() const { return m00_; }
  double mu20() const { return mu20_; }
  double mu11() const { return mu11_; }
  double mu02() const { return mu02_; }
  double sigmaPx() const { return sigma_; }
  bool bright() const { return bright_; }
  cv::Rect box() const { return box_; }
  long reinitialisations() const { return reinit_; }
  long lostFrames() const { return lost_; }

 private:
  bool segment(const cv::Mat& grey, const cv::Rect& window, const Vector2d& near, double threshold, bool use_otsu,
               bool check_area);
  DotTrackerSettings s_;
  CameraIntrinsics camera_;
  Vector2d c_ = Vector2d::Zero(), previous_ = Vector2d::Zero();
  bool has_previous_ = false;
  double m00_ = 0, mu20_ = 0, mu11_ = 0, mu02_ = 0, sigma_ = 0, threshold_ = 128, ref_area_ = 0;
  bool bright_ = true;
  cv::Rect box_;
  FeatureStatus status_ = FeatureStatus::NotFound;
  long reinit_ = 0, lost_ = 0;
};

// ------------------------------------------------------------------ corner

struct CornerPointTrackerSettings {
  int subpix_half_window = 5;   ///< cornerSubPix (px)
  int flow_window = 21;         ///< optical-flow window (px)
  int pyramid_levels = 3;       ///< coarse to fine: motions of tens of pixels
  double max_flow_error = 30.0; ///< calcOpticalFlowPyrLK's error (mean abs difference, grey)
  double init_radius_px = 6.0;  ///< the strongest corner this close to the given pixel
  double reinit_radius_px = 15.0;
  double min_quality = 0.01;    ///< goodFeaturesToTrack's quality level
  std::string validate() const;
};

/// One image corner: the strongest Shi-Tomasi corner near the given pixel, cornerSubPix; then
/// pyramidal Lucas-Kanade flow from frame to frame (from the constant-velocity prediction),
/// re-refined by cornerSubPix. Lost when the flow fails or its error is too large; re-initialised
/// by the corner detector near the prediction. Uncertainty: the cornerSubPix residual is not
/// exposed by OpenCV, so sigma is the change of the refined position between the flow's estimate
/// and the refinement, floored at 0.05 px (a measure of the corner's sharpness, not a noise model).
class CornerPointTracker {
 public:
  CornerPointTracker(const CornerPointTrackerSettings& settings, const CameraIntrinsics& camera);
  /// The strongest corner near the pixel; false (NotFound) when there is none or the pixel is
  /// not finite. Throws InvalidArgument for an image that is not CV_8UC1
  /// of the camera's size (checkTrackerImage).
  bool initialise(const cv::Mat& grey, const Vector2d& near);
  /// The next frame; false when the corner is lost in it (NotFound). Throws InvalidArgument for an image that is not CV_8UC1
  /// of the camera's size (checkTrackerImage).
  bool track(const cv::Mat& grey);
  FeatureStatus status() const { return status_; }
  /// Image pixels; NaN when the corner is lost (status() not Ok: never the last frame's position).
  Vector2d position() const { return status_ == FeatureStatus::Ok ? p_ : Vector2d(Vector2d::Constant(kNaN)); }
  /// Where the corner was last measured (image pixels), also while it is lost: for overlays.
  const Vector2d& lastPosition() const { return p_; }
  double sigmaPx() const { return sigma_; }
  long reinitialisations() const { return reinit_; }
  long lostFrames() const { return lost_; }

 private:
  bool detectNear(const cv::Mat& grey, const Vector2d& near, double radius);
  CornerPointTrackerSettings s_;
  CameraIntrinsics camera_;
  cv::Mat prev_grey_;
  Vector2d p_ = Vector2d::Zero(), previous_ = Vector2d::Zero();
  bool has_previous_ = false;
  double sigma_ = 0.0;
  FeatureStatus status_ = FeatureStatus::NotFound;
  long reinit_ = 0, lost_ = 0;
};

// ------------------------------------------------------------------ AprilTag

struct AprilTagDetection {
  int id = -1;
  std::array<Vector2d, 4> corners;  ///< image pixels, libapriltag's order (counter-clockwise
                                    ///< in the image from the tag's bottom-left)
  Vector2d centre = Vector2d::Zero();
  double decision_margin = 0.0;
  int hamming = 0;
  bool has_pose = false;
  Pose cMo = Pose::Identity();      ///< with a tag size
  double pose_rms_px = 0.0;         ///< reprojection RMS of the pose
};

struct AprilTagSettings {
  std::string family = "36h11";  ///< 16h5, 25h9, 36h10, 36h11, Circle21h7, Circle49h12, Standard41h12, Standard52h13, Custom48h12
  float decimate = 1.0f;         ///< quad_decimate (1: full resolution, best corners)
  float blur = 0.0f;
  int threads = 1;
  bool refine_edges = true;
  int max_hamming = 0;           ///< detections with more corrected bits are dropped
  std::string validate() const;
};

/// libapriltag's detector. Tag frame o (that of the ground-truth poses of visp-images-data's
/// AprilTag/, made with ViSP; tested): origin at the
/// tag's centre, z into the tag (away from a camera that sees it), corner k at (-s/2, -s/2),
/// (s/2, -s/2), (s/2, s/2), (-s/2, s/2) for k = 0..3; the pose by PnP (IPPE + refinement,
/// vision/pnp.hpp) through the camera's lens.
class AprilTagDetector {
 public:
  /// Throws InvalidArgument on an unknown family or bad settings.
  AprilTagDetector(const AprilTagSettings& settings, const CameraIntrinsics& camera);
  ~AprilTagDetector();
  AprilTagDetector(const AprilTagDetector&) = delete;
  AprilTagDetector& operator=(const AprilTagDetector&) = delete;
  /// Every tag in the image; with tag_size_m > 0 their poses. Throws InvalidArgument for an image that is not CV_8UC1
  /// of the camera's size (checkTrackerImage).
  std::vector<AprilTagDetection> detect(const cv::Mat& grey, double tag_size_m = 0.0);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  CameraIntrinsics camera_;
  AprilTagSettings s_;
};

}  // namespace vservo
