#include "vservo/vision/calibration.hpp"

#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "vservo/core/error.hpp"
#include "vservo/core/files.hpp"
#include "vservo/vision/image_files.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/format.hpp"

namespace vservo {

std::string CalibrationSettings::validate() const {
  if (columns < 2 || rows < 2 || columns > 200 || rows > 200) return "pattern size: columns and rows must be in [2, 200]";
  if (pattern == CalibrationPattern::Chessboard && columns == rows)
    ;  // allowed: a square chessboard's orientation is ambiguous, which intrinsics do not mind
  if (!(spacing_m > 0.0) || !std::isfinite(spacing_m) || spacing_m > 10.0) return "spacing_m: must be in (0, 10] m";
  if (radial_terms < 1 || radial_terms > 3) return "radial_terms: 1 (k1), 2 (k1, k2) or 3 (k1, k2, k3)";
  if (min_views < 3) return "min_views: at least 3";
  if (!(max_focal_std_fraction > 0.0)) return "max_focal_std_fraction: must be > 0";
  if (subpix_half_window < 2 || subpix_half_window > 30) return "subpix_half_window: in [2, 30] px";
  return {};
}

std::vector<Vector3d> patternPoints(const CalibrationSettings& s) {
  std::vector<Vector3d> p;
  p.reserve(static_cast<std::size_t>(s.columns * s.rows));
  for (int j = 0; j < s.rows; ++j)
    for (int i = 0; i < s.columns; ++i) {
      const double x = s.pattern == CalibrationPattern::AsymmetricCircles ? (2 * i + j % 2) * s.spacing_m : i * s.spacing_m;
      p.emplace_back(x, j * s.spacing_m, 0.0);
    }
  return p;
}

bool detectPattern(const cv::Mat& grey, const CalibrationSettings& s, std::vector<Vector2d>& uv) {
  uv.clear();
  const cv::Size size(s.columns, s.rows);
  std::vector<cv::Point2f> pts;
  bool found = false;
  try {
    if (s.pattern == CalibrationPattern::Chessboard) {
      // The classic detector with cornerSubPix (15 ms a view), else the sector-based one
      // (findChessboardCornersSB: finds harder views, 25 times slower).
      found = cv::findChessboardCorners(grey, size, pts, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
      if (found)
        cv::cornerSubPix(grey, pts, cv::Size(s.subpix_half_window, s.subpix_half_window), cv::Size(-1, -1),
                         cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 60, 1e-3));
      else
        found = cv::findChessboardCornersSB(grey, size, pts, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE |
                                                                 cv::CALIB_CB_ACCURACY);
    } else {
      const int flags = s.pattern == CalibrationPattern::SymmetricCircles ? cv::CALIB_CB_SYMMETRIC_GRID
                                                                          : cv::CALIB_CB_ASYMMETRIC_GRID;
      found = cv::findCirclesGrid(grey, size, pts, flags);
      if (!found) found = cv::findCirclesGrid(grey, size, pts, flags | cv::CALIB_CB_CLUSTERING);
    }
  } catch (const cv::Exception&) {
    found = false;
  }
  if (!found || pts.size() != static_cast<std::size_t>(s.columns * s.rows)) return false;
  for (const auto& p : pts) uv.emplace_back(p.x, p.y);
  return true;
}

CalibrationResult calibrateFromImages(const std::vector<std::string>& files, const CalibrationSettings& s) {
  if (const std::string why = s.validate(); !why.empty()) throw InvalidArgument("calibration." + why);
  if (files.empty()) throw InvalidArgument("calibration: no image given");
  std::vector<CalibrationView> views;
  int width = 0, height = 0;
  std::string size_from;
  // Every file is examined before any is read: a FIFO would block the reader forever, a device
  // never end, and a folder or a symbolic link loop is not "unreadable" but a mistake to name.
  for (const std::string& f : files)
    if (const std::string why = whyNotARegularFile(f); !why.empty()) throw InvalidArgument(f + ": " + why);
  for (const std::string& f : files) {
    const cv::Mat grey = readImageFile(f, true);
    if (grey.empty()) throw InvalidArgument(f + ": cannot be read as an image (missing, unreadable or corrupt)");
    if (width == 0) {
      width = grey.cols, height = grey.rows, size_from = f;
    } else if (grey.cols != width || grey.rows != height) {
      throw InvalidArgument(f + ": is " + std::to_string(grey.cols) + " x " + std::to_string(grey.rows) + " px, " +
                            size_from + " is " + std::to_string(width) + " x " + std::to_string(height) +
                            ": one camera, one image size");
    }
    CalibrationView v;
    v.file = f;
    if (!detectPattern(grey, s, v.uv)) {
      const std::string what = s.pattern == CalibrationPattern::Chessboard
                                   ? "a chessboard of " + std::to_string(s.columns) + " x " + std::to_string(s.rows) + " inner corners"
                                   : std::string(toString(s.pattern)) + " grid of " + std::to_string(s.columns) + " x " +
                                         std::to_string(s.rows) + " circles";
      if (!s.skip_unusable)
        throw InvalidArgument(f + ": pattern not found (" + what +
                              "; check --pattern and --size, or pass --skip-unusable to leave such images out)");
      v.reason = "pattern not found";
    }
    views.push_back(std::move(v));
  }
  return calibrateFromPoints(std::move(views), width, height, s);
}

CalibrationResult calibrateFromPoints(std::vector<CalibrationView> views, int width, int height,
                                      const CalibrationSettings& s) {
  if (const std::string why = s.validate(); !why.empty()) throw InvalidArgument("calibration." + why);
  if (width <= 0 || height <= 0) throw InvalidArgument("calibration: the image size must be > 0");
  const std::vector<Vector3d> model = patternPoints(s);
  // The same view twice adds nothing but weight: refuse it by name.
  for (std::size_t a = 0; a < views.size(); ++a) {
    if (views[a].uv.size() != model.size()) continue;
    for (std::size_t b = a + 1; b < views.size(); ++b) {
      if (views[b].uv.size() != model.size()) continue;
      double d = 0.0;
      for (std::size_t k = 0; k < model.size(); ++k) d = std::max(d, (views[a].uv[k] - views[b].uv[k]).norm());
      if (d < 0.5)
        throw InvalidArgument(views[b].file + ": degenerate view: the same view as " + views[a].file +
                              " (every point within 0.5 px); move the pattern between views");
    }
  }
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  std::vector<std::size_t> used;
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (views[i].uv.size() != model.size()) continue;
    std::vector<cv::Point3f> o;
    std::vector<cv::Point2f> p;
    for (std::size_t k = 0; k < model.size(); ++k) {
      o.emplace_back(static_cast<float>(model[k].x()), static_cast<float>(model[k].y()), 0.0f);
      p.emplace_back(static_cast<float>(views[i].uv[k].x()), static_cast<float>(views[i].uv[k].y()));
    }
    obj.push_back(std::move(o));
    img.push_back(std::move(p));
    used.push_back(i);
  }
  if (static_cast<int>(used.size()) < s.min_views) {
    std::string names;
    for (const auto& v : views)
      if (!v.reason.empty()) names += (names.empty() ? "" : ", ") + v.file + " (" + v.reason + ")";
    throw InvalidArgument("calibration: " + std::to_string(used.size()) + " usable view(s), at least " +
                          std::to_string(s.min_views) + " needed" + (names.empty() ? "" : "; not usable: " + names));
  }
  int flags = 0;
  if (s.radial_terms <= 2) flags |= cv::CALIB_FIX_K3;
  if (s.radial_terms == 1) flags |= cv::CALIB_FIX_K2;  // one term: the model of ViSP's vpCalibration
  if (!s.tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F), D = cv::Mat::zeros(1, 5, CV_64F);
  if (s.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_int, std_ext, per_view;
  double rms = 0.0;
  try {
    rms = cv::calibrateCamera(obj, img, cv::Size(width, height), K, D, rvecs, tvecs, std_int, std_ext, per_view, flags,
                              cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  } catch (const cv::Exception& e) {
    throw InvalidArgument(std::string("calibration: degenerate views: OpenCV's calibrateCamera failed (") + e.err +
                          "); tilt the pattern differently between views");
  }
  CalibrationResult r;
  r.rms_px = rms;
  CameraIntrinsics& c = r.camera;
  c.fx = K.at<double>(0, 0);
  c.fy = K.at<double>(1, 1);
  c.u0 = K.at<double>(0, 2);
  c.v0 = K.at<double>(1, 2);
  c.width = width;
  c.height = height;
  c.distortion = {D.at<double>(0), D.at<double>(1), D.at<double>(2), D.at<double>(3), D.at<double>(4)};
  for (int k = 0; k < 9 && k < std_int.rows; ++k) r.std_dev[static_cast<std::size_t>(k)] = std_int.at<double>(k);
  const std::string names = views[used.front()].file + " ... " + views[used.back()].file;
  if (!(std::isfinite(rms)) || !K.isContinuous() || !std::isfinite(c.fx) || !std::isfinite(c.fy))
    throw InvalidArgument("calibration: degenerate views (" + names + "): no finite solution");
  const double side = std::max(width, height);
  if (!(c.fx > 0.05 * side && c.fx < 50.0 * side && c.fy > 0.05 * side && c.fy < 50.0 * side))
    throw InvalidArgument("calibration: degenerate views (" + names + "): the focal length found (" + formatNumber(c.fx) +
                          " px) is not that of a camera for a " + std::to_string(width) + " x " + std::to_string(height) +
                          " image: tilt the pattern in different directions between views");
  if (!(r.std_dev[0] <= s.max_focal_std_fraction * c.fx) || !(r.std_dev[1] <= s.max_focal_std_fraction * c.fy))
    throw InvalidArgument("calibration: degenerate views (" + names + "): the focal length is not determined (fx = " +
                          formatNumber(c.fx) + " +- " + formatNumber(r.std_dev[0]) +
                          " px): tilt the pattern in different directions between views");
  if (const std::string why = c.validate(); !why.empty())
    throw InvalidArgument("calibration: the solution is not a valid camera (" + why + "): degenerate views (" + names + ")");
  r.views = std::move(views);
  r.used_views = static_cast<int>(used.size());
  for (std::size_t u = 0; u < used.size(); ++u) {
    CalibrationView& v = r.views[used[u]];
    v.used = true;
    Vector3d rv, tv;
    for (int k = 0; k < 3; ++k) rv(k) = rvecs[u].at<double>(k), tv(k) = tvecs[u].at<double>(k);
    v.cMo = poseFromTranslationRotationVector(tv, rv);
    double ss = 0.0, mx = 0.0;
    for (std::size_t k = 0; k < model.size(); ++k) {
      const double e = (project(c, v.cMo * model[k]).uv - v.uv[k]).norm();
      ss += e * e;
      mx = std::max(mx, e);
    }
    v.rms_px = std::sqrt(ss / static_cast<double>(model.size()));
    v.max_px = mx;
  }
  return r;
}

}  // namespace vservo
