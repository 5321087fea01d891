#include "vservo/vision/hexapod_edge_extractor.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "vservo/core/error.hpp"
#include "vservo/vision/opencv_image.hpp"

namespace vservo {

HexapodEdgeExtractor::HexapodEdgeExtractor(const HexapodModel& robot, const CameraIntrinsics& camera, const Pose& cMb,
                                           const MovingEdgeSettings& settings)
    : robot_(robot), camera_(camera), cMb_(cMb), settings_(settings), lens_(camera),
      tracker_(kHexapodEdges, settings) {
  if (const std::string why = robot.validate(); !why.empty()) throw InvalidArgument("HexapodEdgeExtractor: robot." + why);
  if (!cMb.matrix().allFinite()) throw InvalidArgument("HexapodEdgeExtractor: camera_pose: must be finite");
}

void HexapodEdgeExtractor::initialiseAt(const Pose& coarse_bMp) {
  initialise_ = true;
  coarse_ = coarse_bMp;
}

void HexapodEdgeExtractor::extract(const Frame& frame, Measurements& m) {
  m.fitTo(pointCount(), lineCount());
  m.frame = frame.index;
  m.time_s = frame.capture_time_s;
  for (auto& s : m.line_status) s = FeatureStatus::NotFound;
  lost_ = 0;
  if (frame.has_image) checkFrameImage("HexapodEdgeExtractor", frame.image, camera_.width, camera_.height);
  if (!frame.has_image || frame.image.empty() || frame.image.channels != 1) {
    lost_ = kHexapodEdges;
    return;
  }
  const cv::Mat image = toMat(frame.image);
  tracker_.beginFrame(image, lens_);
  const bool coarse = initialise_;
  initialise_ = false;
  std::array<RodImage, 6> predicted;
  if (coarse) predicted = hexapodLegImages(robot_, camera_, cMb_, coarse_);
  for (int i = 0; i < 6; ++i) {
    for (int e = 0; e < 2; ++e) {
      const int idx = hexapodEdgeIndex(i, e);
      const RodImage& p = predicted[static_cast<std::size_t>(i)];
      if (!coarse) {
        tracker_.track(idx);
      } else if (p.exists && p.visible_px > 0.0) {
        TrackedEdge guess;
        guess.line = p.p[e] / p.p[e].head<2>().norm();
        guess.p0 = p.a_px;
        guess.p1 = p.b_px;
        tracker_.initialise(idx, guess);
      } else {
        tracker_.miss(idx);
      }
    }
    // The two trackers of a leg must not sit on the same image edge.
    tracker_.separatePair(i);
    for (int e = 0; e < 2; ++e) {
      const int idx = hexapodEdgeIndex(i, e);
      const auto k = static_cast<std::size_t>(idx);
      tracking_[k] = tracker_.tracking(idx);
      edges_[k] = tracker_.edge(idx);
      if (!tracking_[k]) {
        ++lost_;
        continue;
      }
      m.line_status[k] = FeatureStatus::Ok;
      m.lines.col(idx) = edges_[k].line.normalized();
      m.line_sigma_rad(idx) = edges_[k].angle_std_rad;
    }
  }
}

cv::Mat HexapodEdgeExtractor::overlay(const cv::Mat& grey) const {
  cv::Mat out;
  cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  for (std::size_t idx = 0; idx < static_cast<std::size_t>(kHexapodEdges); ++idx) {
    if (!tracking_[idx]) continue;
    const TrackedEdge& e = edges_[idx];
    const cv::Scalar colour = idx % 2 == 0 ? cv::Scalar(60, 220, 60) : cv::Scalar(40, 80, 240);
    const Vector2d d = (e.p1 - e.p0).normalized();
    const Vector2d a = e.p0 + settings_.end_margin_px * d, b = e.p1 - settings_.end_margin_px * d;
    std::vector<cv::Point> curve;
    const int steps = lens_.identity() ? 1 : std::max(2, static_cast<int>((b - a).norm() / 8.0));
    for (int k = 0; k <= steps; ++k) {
      const Vector2d q = a + (b - a) * (static_cast<double>(k) / steps);
      const Vector2d p = lens_.identity() ? q : lens_.toImage(q);
      if (p.allFinite()) curve.emplace_back(cvRound(p.x() * 16), cvRound(p.y() * 16));
    }
    if (curve.size() >= 2) cv::polylines(out, curve, false, colour, 1, cv::LINE_AA, 4);
    const Vector2d mid = 0.5 * (a + b);
    if (idx % 2 == 0 && mid.allFinite())
      cv::putText(out, std::to_string(idx / 2 + 1), cv::Point(cvRound(mid.x()) + 6, cvRound(mid.y())),
                  cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
  }
  return out;
}

}  // namespace vservo
