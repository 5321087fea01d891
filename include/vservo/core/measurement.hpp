// vservo/core/measurement.hpp - what a feature extractor measures in one camera frame.
//
// Pixel frame p: origin at the top-left corner of the image, u right, v down, pixels (the
// convention of geometry/camera.hpp). Normalised coordinates: x = X/Z, y = Y/Z in the camera
// frame c, undistorted.
//   points  pixel coordinates (u, v) of n points as the camera saw them, their normalised
//           coordinates (x, y) computed by the extractor with the camera model it was given (the
//           controller's model: with lens distortion, undistorted), a status each, a 1-sigma
//           position uncertainty (px, NaN when unknown) and, when the sensor gives one, a depth
//           along the optical axis (m, NaN when unknown: a camera measures none, a simulated or
//           RGB-D one may).
//   lines   m image lines p_n = (a, b, c), unit 3-vectors with p_n . (u, v, 1) = 0, oriented and
//           labelled by the convention of features/cylinder_edge.hpp, with a status each and a
//           1-sigma direction uncertainty (rad, NaN when unknown).
// The sizes are fixed at setup (resize()); copying measurements of the same size does not
// allocate, so the servo loop can pass them around in its step.
#pragma once

#include <cmath>
#include <limits>
#include <string_view>
#include <vector>

#include "vservo/core/types.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

/// The state of one measured feature in one frame.
enum class FeatureStatus {
  Ok,            ///< measured
  OutOfView,     ///< outside the image (or too close to its border to be measured)
  BehindCamera,  ///< behind the camera (simulated sources only)
  NotFound,      ///< in view, but the extractor could not find it (occlusion, contrast, clutter)
};

constexpr std::string_view toString(FeatureStatus s) {
  switch (s) {
    case FeatureStatus::Ok: return "ok";
    case FeatureStatus::OutOfView: return "out_of_view";
    case FeatureStatus::BehindCamera: return "behind_camera";
    case FeatureStatus::NotFound: return "not_found";
  }
  return "not_found";
}

struct Measurements {
  long frame = -1;  ///< index of the frame they come from (-1: none yet)
  double time_s = kNaN;  ///< capture time of that frame (s)

  Eigen::Matrix2Xd uv;                    ///< point pixels (2 x n)
  Eigen::Matrix2Xd xy;                    ///< the same points, normalised and undistorted (2 x n)
  std::vector<FeatureStatus> point_status;  ///< n
  Eigen::VectorXd point_sigma_px;         ///< n, 1-sigma (px); NaN: unknown
  Eigen::VectorXd depth_m;                ///< n, depth along the optical axis (m); NaN: not measured

  Eigen::Matrix3Xd lines;                 ///< pixel-frame lines (3 x m, unit)
  std::vector<FeatureStatus> line_status;   ///< m
  Eigen::VectorXd line_sigma_rad;         ///< m, 1-sigma direction (rad); NaN: unknown

  Measurements() = default;
  Measurements(int points, int lines) { resize(points, lines); }

  /// Sizes the buffers (setup only: allocates). Every feature starts NotFound with NaN values.
  void resize(int points, int lines) {
    uv.setConstant(2, points, kNaN);
    xy.setConstant(2, points, kNaN);
    point_status.assign(static_cast<std::size_t>(points), FeatureStatus::NotFound);
    point_sigma_px.setConstant(points, kNaN);
    depth_m.setConstant(points, kNaN);
    this->lines.setConstant(3, lines, kNaN);
    line_status.assign(static_cast<std::size_t>(lines), FeatureStatus::NotFound);
    line_sigma_rad.setConstant(lines, kNaN);
  }
  /// Every per-point and per-line member holds `points` and `lines` entries (uv and xy 2 x points,
  /// lines 3 x lines, the statuses, sigmas and depths).
  bool hasSize(int points, int lines) const {
    const auto n = static_cast<Eigen::Index>(points), m = static_cast<Eigen::Index>(lines);
    return uv.rows() == 2 && uv.cols() == n && xy.rows() == 2 && xy.cols() == n &&
           point_status.size() == static_cast<std::size_t>(points) && point_sigma_px.size() == n &&
           depth_m.size() == n && this->lines.rows() == 3 && this->lines.cols() == m &&
           line_status.size() == static_cast<std::size_t>(lines) && line_sigma_rad.size() == m;
  }
  /// resize(points, lines) unless hasSize(points, lines): allocates only when the sizes differ.
  void fitTo(int points, int lines) {
    if (!hasSize(points, lines)) resize(points, lines);
  }
  int pointCount() const { return static_cast<int>(uv.cols()); }
  int lineCount() const { return static_cast<int>(lines.cols()); }

  /// True when every point is Ok.
  bool allPointsOk() const {
    for (FeatureStatus s : point_status)
      if (s != FeatureStatus::Ok) return false;
    return true;
  }
  /// The first point that is not Ok, or -1.
  int firstLostPoint() const {
    for (std::size_t i = 0; i < point_status.size(); ++i)
      if (point_status[i] != FeatureStatus::Ok) return static_cast<int>(i);
    return -1;
  }
  /// Largest measured depth over the points with a finite depth (0 when none).
  double maxDepth() const {
    double m = 0.0;
    for (Eigen::Index i = 0; i < depth_m.size(); ++i)
      if (std::isfinite(depth_m(i))) m = std::max(m, depth_m(i));
    return m;
  }
};

}  // namespace vservo
