// vservo/vision/calibration.hpp - camera intrinsics and lens distortion from images of a planar
// pattern (chessboard, symmetric or asymmetric circle grid), with OpenCV's detectors, sub-pixel
// refinement and calibrateCamera.
//
// Frames: pattern frame o (the pattern's plane z = 0, x along its columns, y along its rows,
// metres; point (i, j) at (i s, j s) for a chessboard or a symmetric grid, ((2 i + j mod 2) s, j s)
// for an asymmetric grid, s = spacing_m), camera frame c (cMo of each view), pixel frame of
// geometry/camera.hpp (image pixels, distorted). The result is a CameraIntrinsics with OpenCV's
// radial-tangential distortion (geometry/camera.hpp), the RMS and per-view reprojection errors
// (pixels), and the 1-sigma standard deviation of each estimated parameter (OpenCV's
// stdDeviationsIntrinsics: from the Jacobian at the solution and the residual variance).
//
// Refusals (InvalidArgument, the message naming the image): an unreadable image, images of
// different sizes, an image without the pattern (unless skip_unusable: the view is listed as
// unused with the reason), the same view twice, fewer than min_views usable views, and views
// that cannot determine the focal length (every view of the pattern parallel to the image: the
// focal length's standard deviation above max_focal_std_fraction of it).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "vservo/core/types.hpp"
#include "vservo/geometry/camera.hpp"

namespace vservo {

enum class CalibrationPattern { Chessboard, SymmetricCircles, AsymmetricCircles };

constexpr std::string_view toString(CalibrationPattern p) {
  switch (p) {
    case CalibrationPattern::Chessboard: return "chessboard";
    case CalibrationPattern::SymmetricCircles: return "circles";
    case CalibrationPattern::AsymmetricCircles: return "asymmetric_circles";
  }
  return "chessboard";
}

struct CalibrationSettings {
  CalibrationPattern pattern = CalibrationPattern::Chessboard;
  int columns = 9;           ///< inner corners (chessboard) or circles per row
  int rows = 6;              ///< inner corners or circles per column
  double spacing_m = 0.025;  ///< square side, or circle spacing (centre to centre), metres
  /// Distortion terms estimated: 1 (k1), 2 (+ k2), 3 (+ k3), with or without the tangential p1, p2.
  int radial_terms = 3;
  bool tangential = true;
  bool fix_aspect_ratio = false;  ///< fx = fy
  int min_views = 3;
  bool skip_unusable = false;  ///< list images without the pattern instead of refusing them
  double max_focal_std_fraction = 0.05;
  int subpix_half_window = 5;  ///< chessboard corners: cornerSubPix window half-size (px)
  std::string validate() const;
};

struct CalibrationView {
  std::string file;
  bool used = false;
  std::string reason;        ///< why it was not used
  std::vector<Vector2d> uv;  ///< the detected points (image pixels), in the pattern's order
  Pose cMo = Pose::Identity();
  double rms_px = 0.0;       ///< this view's reprojection RMS
  double max_px = 0.0;
};

struct CalibrationResult {
  CameraIntrinsics camera;     ///< with distortion
  double rms_px = 0.0;         ///< over every point of every used view
  std::vector<CalibrationView> views;
  int used_views = 0;
  /// 1-sigma of fx, fy, u0, v0 (px), k1, k2, p1, p2, k3 (0 for a fixed parameter).
  std::array<double, 9> std_dev{};
  static constexpr std::array<const char*, 9> kParameterNames = {"fx_px", "fy_px", "u0_px", "v0_px", "k1",
                                                                 "k2",    "p1",    "p2",    "k3"};
};

/// Detects the pattern in one grey image (OpenCV: findChessboardCorners + cornerSubPix, else
/// findChessboardCornersSB; findCirclesGrid with the blob detector). True when
/// every point was found; uv in the pattern's order.
bool detectPattern(const cv::Mat& grey, const CalibrationSettings& settings, std::vector<Vector2d>& uv);

/// The pattern's points in its own frame (metres), in detection order.
std::vector<Vector3d> patternPoints(const CalibrationSettings& settings);

/// Calibrates from image files (read as grey). Throws InvalidArgument as the header says.
CalibrationResult calibrateFromImages(const std::vector<std::string>& files, const CalibrationSettings& settings);

/// Calibrates from detected points (the views' uv already set, file a name for the messages).
CalibrationResult calibrateFromPoints(std::vector<CalibrationView> views, int width, int height,
                                      const CalibrationSettings& settings);

}  // namespace vservo
