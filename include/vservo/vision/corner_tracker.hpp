// vservo/vision/corner_tracker.hpp - the planning target's four corners: rendering, Harris
// detection with sub-pixel refinement, ordered matching and frame-to-frame tracking.
//
// Frames: target frame o (the square face in its z = 0 plane, centred at the origin, metres),
// camera frame c (cMo), pixel frame (OpenCV convention, see render.hpp).
//
// The target: a light square face of side `side_m` on a darker background, with a dark square
// mark of side `mark_m` outside each corner, diagonally opposite the face, so that each corner
// is a saddle point (as on a checkerboard): Harris responds strongly there and OpenCV's
// cornerSubPix localises it without the bias an L-corner has under blur.
// Corner order: 1 (-s/2, -s/2), 2 (+s/2, -s/2), 3 (+s/2, +s/2), 4 (-s/2, +s/2) in the target
// frame - the order of the planning tests' points.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "vservo/core/types.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/vision/image_lens.hpp"
#include "vservo/vision/render.hpp"

namespace vservo {

struct CornerTargetLook {
  double face_level = 200.0;  ///< grey level of the face
  double mark_level = 20.0;   ///< grey level of the corner marks
  double mark_fraction = 0.3; ///< mark side as a fraction of the face side
};

/// The face and its four marks as image polygons, for SceneRenderer::renderPolygons. Polygons
/// with a vertex behind the camera are left out.
std::vector<FlatPolygon> cornerTargetPolygons(const CameraIntrinsics& cam, const Pose& cMo, double side_m,
                                              const CornerTargetLook& look = {});

struct CornerTrackerSettings {
  int harris_block = 5;          ///< Harris neighbourhood (px)
  int harris_aperture = 3;       ///< Sobel aperture
  double harris_k = 0.04;
  double search_radius_px = 10.0;   ///< around the prediction when tracking
  double init_radius_px = 20.0;     ///< around the prediction at initialisation
  int subpix_half_window = 4;       ///< cornerSubPix window half-size (px)
  double min_response_ratio = 0.05; ///< of the strongest corner response at initialisation
  double min_separation_px = 4.0;   ///< two targets may not share a corner
  /// Refine the four corners by intersecting the fitted face edges (when all four are found);
  /// otherwise cornerSubPix alone.
  bool refine_by_edges = true;
  double edge_corner_margin_px = 3.0;  ///< edge samples keep this far from the corners
  /// A corner closer to the border than the Harris and cornerSubPix windows allow (but at
  /// least this far inside) is measured only as the intersection of its two fitted face edges,
  /// when the other three are found; closer than this it is OutOfView.
  double edge_border_margin_px = 2.0;
  std::string validate() const;
};

enum class CornerStatus { Ok, OutOfView, NotFound };

constexpr std::string_view toString(CornerStatus v) {
  switch (v) {
    case CornerStatus::Ok: return "ok";
    case CornerStatus::OutOfView: return "out_of_view";
    case CornerStatus::NotFound: return "not_found";
  }
  return "not_found";
}

struct CornerMeasurement {
  std::array<Vector2d, 4> uv;          ///< sub-pixel corner positions (px)
  std::array<CornerStatus, 4> status;  ///< per corner
  bool allOk() const;
};

/// Tracks the four ordered corners from frame to frame (constant-velocity prediction, Harris
/// maximum in a window, cornerSubPix). A corner outside the image or not found is reported,
/// never replaced by its prediction.
class CornerTracker {
 public:
  explicit CornerTracker(const CornerTrackerSettings& settings);
  /// The camera's lens: with distortion, the edge refinement fits the face edges in ideal
  /// pixels (where they are straight) and maps the intersections back to the image. Corners are
  /// always reported in image pixels. Throws InvalidArgument on an invalid camera.
  void setLens(const CameraIntrinsics& camera);

  /// First frame (or after a loss): search around predicted pixel positions. Per corner:
  ///   Ok         found (Harris maximum, sub-pixel refinement; near the border: the intersection
  ///              of its two fitted face edges)
  ///   OutOfView  the prediction is not finite, outside the image or within edge_border_margin_px
  ///              of its border
  ///   NotFound   no corner near the prediction, a response below min_response_ratio, two
  ///              corners on one spot, or near the border without the other three to fit edges
  const CornerMeasurement& initialise(const cv::Mat& image, const std::array<Vector2d, 4>& predicted);
  /// Next frame: search around the constant-velocity prediction of each corner found in the
  /// previous frame, with the statuses of initialise() (Ok, OutOfView, NotFound); a lost corner
  /// stays lost (OutOfView / NotFound) until initialise().
  const CornerMeasurement& track(const cv::Mat& image);

  const CornerMeasurement& last() const { return last_; }
  /// Whether the last measurement was refined by edge intersection.
  bool refinedByEdges() const { return refined_by_edges_; }

 private:
  const CornerMeasurement& search(const cv::Mat& image, const std::array<Vector2d, 4>& predicted, double radius,
                                  bool set_threshold);
  void refineByEdges(const cv::Mat& gray);
  CornerTrackerSettings s_;
  ImageLens lens_;
  bool refined_by_edges_ = false;
  CornerMeasurement last_;
  std::array<Vector2d, 4> previous_;
  bool has_previous_ = false;
  std::array<bool, 4> previous_ok_{};
  std::array<bool, 4> near_border_{};
  double response_threshold_ = 0.0;
};

}  // namespace vservo
