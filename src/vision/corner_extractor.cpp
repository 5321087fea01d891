#include "vservo/vision/corner_extractor.hpp"

#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "vservo/core/error.hpp"
#include "vservo/vision/opencv_image.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

CornerExtractor::CornerExtractor(const CornerTrackerSettings& settings, const CameraIntrinsics& model)
    : tracker_(settings), model_(model) {
  if (const std::string why = settings.validate(); !why.empty()) throw InvalidArgument("extraction." + why);
  if (const std::string why = model.validate(); !why.empty()) throw InvalidArgument("CornerExtractor: model." + why);
  tracker_.setLens(model);
  for (auto& g : guess_) g.setZero();
}

void CornerExtractor::reinitialise(const Eigen::Matrix2Xd& uv) {
  for (int i = 0; i < 4 && i < uv.cols(); ++i) guess_[i] = uv.col(i);
  initialise_next_ = true;
}

void CornerExtractor::extract(const Frame& frame, Measurements& out) {
  out.fitTo(pointCount(), lineCount());
  out.frame = frame.index;
  out.time_s = frame.capture_time_s;
  const bool has_depth = frame.features.depth_m.size() == 4;
  if (frame.has_image) checkFrameImage("CornerExtractor", frame.image, model_.width, model_.height);
  if (!frame.has_image || frame.image.empty() || frame.image.channels != 1) {
    for (int i = 0; i < 4; ++i) {
      out.point_status[static_cast<std::size_t>(i)] = FeatureStatus::NotFound;
      out.uv.col(i).setConstant(kNaN);
      out.xy.col(i).setConstant(kNaN);
    }
    ++lost_frames_;
    return;
  }
  const cv::Mat img = toMat(frame.image);
  const CornerMeasurement* m;
  if (initialise_next_) {
    m = &tracker_.initialise(img, guess_);
    initialise_next_ = false;
    ++initialisations_;
  } else {
    m = &tracker_.track(img);
  }
  bool all = true;
  for (int i = 0; i < 4; ++i) {
    auto& st = out.point_status[static_cast<std::size_t>(i)];
    out.depth_m(i) = has_depth ? frame.features.depth_m(i) : kNaN;
    const bool behind = has_depth && !(frame.features.depth_m(i) > 0.0);
    if (m->status[i] == CornerStatus::Ok && !behind) {
      st = FeatureStatus::Ok;
      out.uv.col(i) = m->uv[i];
      out.xy.col(i) = model_.normalizedFromImage(m->uv[i]);
    } else {
      st = behind ? FeatureStatus::BehindCamera
                  : (m->status[i] == CornerStatus::OutOfView ? FeatureStatus::OutOfView : FeatureStatus::NotFound);
      out.uv.col(i).setConstant(kNaN);
      out.xy.col(i).setConstant(kNaN);
      all = false;
    }
  }
  if (!all) ++lost_frames_;
}

cv::Mat CornerExtractor::overlay(const cv::Mat& grey, const cv::Scalar& colour) const {
  cv::Mat out;
  cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  const CornerMeasurement& m = tracker_.last();
  for (int i = 0; i < 4; ++i)
    if (m.status[i] == CornerStatus::Ok)
      cv::drawMarker(out, cv::Point(cvRound(m.uv[i].x()), cvRound(m.uv[i].y())), colour, cv::MARKER_CROSS, 9, 1,
                     cv::LINE_AA);
  return out;
}

}  // namespace vservo
