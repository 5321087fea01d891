#include "vservo/vision/rod_edge_extractor.hpp"

#include <cmath>
#include <cstring>

#include <opencv2/imgproc.hpp>

#include "vservo/core/error.hpp"
#include "vservo/robots/i4r_rod_image.hpp"

namespace vservo {

RodEdgeExtractor::RodEdgeExtractor(const LegEdgeModel& model, const MovingEdgeSettings& settings, int rods)
    : model_(model), settings_(settings), rods_(rods), lens_(model.camera), tracker_(16, settings) {
  if (rods != 1 && rods != 2) throw InvalidArgument("RodEdgeExtractor: rods must be 1 or 2");
}

void RodEdgeExtractor::initialiseAt(const I4rPose& coarse_pose) {
  initialise_ = true;
  coarse_ = coarse_pose;
}

void RodEdgeExtractor::extract(const Frame& frame, Measurements& m) {
  m.fitTo(pointCount(), lineCount());
  m.frame = frame.index;
  m.time_s = frame.capture_time_s;
  for (auto& s : m.line_status) s = FeatureStatus::NotFound;
  lost_ = 0;
  if (frame.has_image) checkFrameImage("RodEdgeExtractor", frame.image, model_.camera.width, model_.camera.height);
  if (!frame.has_image || frame.image.empty() || frame.image.channels != 1) {
    lost_ = 2 * 4 * rods_;
    return;
  }
  const cv::Mat image = toMat(frame.image);
  tracker_.beginFrame(image, lens_);
  const bool coarse = initialise_;
  initialise_ = false;
  JointVector4 q_model = JointVector4::Zero();
  if (coarse) inverseKinematics(model_.kinematics, coarse_, q_model);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < rods_; ++j) {
      RodImage predicted;
      if (coarse) predicted = imageRod(model_.kinematics, model_.camera, model_.cMb, i, j, q_model(i), coarse_);
      for (int e = 0; e < 2; ++e) {
        const int idx = LegEdgeMeasurement::index(i, j, e);
        if (!coarse) {
          tracker_.track(idx);
        } else if (predicted.exists && predicted.visible_px > 0.0) {
          TrackedEdge guess;
          const Vector3d& p = predicted.p[e];
          guess.line = p / p.head<2>().norm();
          guess.p0 = predicted.a_px;
          guess.p1 = predicted.b_px;
          tracker_.initialise(idx, guess);
        } else {
          tracker_.miss(idx);
        }
      }
      // Both trackers of a rod must not sit on the same image edge.
      tracker_.separatePair(LegEdgeMeasurement::index(i, j, 0) / 2);
      for (int e = 0; e < 2; ++e) {
        const int idx = LegEdgeMeasurement::index(i, j, e);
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

cv::Mat RodEdgeExtractor::overlay(const cv::Mat& grey) const {
  cv::Mat out;
  cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  for (int idx = 0; idx < 16; ++idx) {
    if (!tracking_[idx]) continue;
    const TrackedEdge& e = edges_[idx];
    const cv::Scalar colour = idx % 2 == 0 ? cv::Scalar(60, 220, 60) : cv::Scalar(40, 80, 240);
    // Sub-pixel drawing (4 fractional bits), between the ends of the edge itself (the tracked
    // extent minus the search margin).
    const Vector2d d = (e.p1 - e.p0).normalized();
    const Vector2d a = e.p0 + settings_.end_margin_px * d, b = e.p1 - settings_.end_margin_px * d;
    if (lens_.identity()) {
      cv::line(out, cv::Point(cvRound(a.x() * 16), cvRound(a.y() * 16)), cv::Point(cvRound(b.x() * 16), cvRound(b.y() * 16)),
               colour, 1, cv::LINE_AA, 4);
      continue;
    }
    // The straight ideal edge is a curve in the distorted image: a polyline through its image.
    std::vector<cv::Point> curve;
    const int steps = std::max(2, static_cast<int>((b - a).norm() / 8.0));
    for (int k = 0; k <= steps; ++k) {
      const Vector2d p = lens_.toImage(a + (b - a) * (static_cast<double>(k) / steps));
      if (p.allFinite()) curve.emplace_back(cvRound(p.x() * 16), cvRound(p.y() * 16));
    }
    if (curve.size() >= 2) cv::polylines(out, curve, false, colour, 1, cv::LINE_AA, 4);
  }
  return out;
}

}  // namespace vservo
