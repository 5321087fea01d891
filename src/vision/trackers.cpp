#include "vservo/vision/trackers.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"
#include "vservo/vision/edge_set_tracker.hpp"

namespace vservo {

void checkTrackerImage(std::string_view tracker, const cv::Mat& grey, const CameraIntrinsics& camera) {
  if (grey.empty()) return;
  if (grey.type() != CV_8UC1)
    throw InvalidArgument(std::string(tracker) + ": the image must be 8-bit grey (CV_8UC1), got " +
                          std::to_string(grey.channels()) + " channel(s) of depth " + std::to_string(grey.depth()) +
                          " (convert a colour image with cv::cvtColor first)");
  if (camera.width > 0 && camera.height > 0 && (grey.cols != camera.width || grey.rows != camera.height))
    throw InvalidArgument(std::string(tracker) + ": the image is " + std::to_string(grey.cols) + " x " +
                          std::to_string(grey.rows) + " pixels, the camera model " + std::to_string(camera.width) +
                          " x " + std::to_string(camera.height) + " (a calibration of another resolution)");
}

// ------------------------------------------------------------------ line

std::string LineTrackerSettings::validate() const {
  if (std::string why = edge.validate(); !why.empty()) return why;
  if (!(wide_search_factor >= 1.0 && wide_search_factor <= 10.0)) return "wide_search_factor: in [1, 10]";
  if (!(reinit_distance_px > 0.0)) return "reinit_distance_px: must be > 0";
  if (!(reinit_angle_deg > 0.0 && reinit_angle_deg < 90.0)) return "reinit_angle_deg: in (0, 90)";
  if (!(min_inlier_fraction >= 0.0 && min_inlier_fraction < 1.0)) return "min_inlier_fraction: in [0, 1)";
  if (edge.search_range_px * wide_search_factor > 30.0) return "search_range_px * wide_search_factor: at most 30 px";
  return {};
}

LineTracker::LineTracker(const LineTrackerSettings& s, const CameraIntrinsics& camera)
    : s_(s), camera_(camera), lens_(camera) {
  if (const std::string why = s.validate(); !why.empty()) throw InvalidArgument("line tracker: " + why);
  if (const std::string why = camera.validate(); !why.empty()) throw InvalidArgument("line tracker: camera." + why);
}

TrackedEdge LineTracker::edge() const {
  TrackedEdge e = edge_;
  if (status_ != FeatureStatus::Ok) {
    e.line.setConstant(kNaN);
    e.p0.setConstant(kNaN);
    e.p1.setConstant(kNaN);
  }
  return e;
}

Vector2d LineTracker::endImage(int k) const {
  checkedIndex("LineTracker::endImage", "k", k, 2);
  if (status_ != FeatureStatus::Ok) return Vector2d::Constant(kNaN);
  const Vector2d d = (edge_.p1 - edge_.p0).normalized();
  const Vector2d p = k == 0 ? Vector2d(edge_.p0 + s_.edge.end_margin_px * d) : Vector2d(edge_.p1 - s_.edge.end_margin_px * d);
  return lens_.toImage(p);
}

bool LineTracker::refine(const EdgeImage& img, TrackedEdge seed, double range_factor) {
  // The search of the edge-set trackers (vision/edge_set_tracker.hpp): trackEdge at the range
  // times range_factor, enough inliers, then a second pass at the normal range after a wide one.
  TrackedEdge out;
  if (searchEdge(img, seed, s_.edge, range_factor, s_.min_inlier_fraction, out) != EdgeStatus::Ok) return false;
  edge_ = out;
  return true;
}

bool LineTracker::coarseToFine(const cv::Mat& grey, const EdgeImage& img, const TrackedEdge& predicted) {
  // Pyramid levels 1 and 2 (half and quarter resolution): a motion of 4 times the wide search
  // range is within the wide search at level 2. The coarse levels work in image pixels (the
  // lens is applied at full resolution only).
  const Vector2d a = lens_.toImage(predicted.p0), b = lens_.toImage(predicted.p1);
  if (!a.allFinite() || !b.allFinite()) return false;
  cv::Mat level = grey;
  for (int l = 1; l <= 2; ++l) {
    cv::Mat down;
    cv::pyrDown(level, down);
    level = down;
    const double scale = std::pow(2.0, l);
    const Vector2d as = a / scale, bs = b / scale;
    const Vector2d d = (bs - as).normalized();
    Vector2d n(-d.y(), d.x());
    if (n.dot(predicted.line.head<2>()) < 0.0) n = -n;
    TrackedEdge seed;
    seed.line = Vector3d(n.x(), n.y(), -n.dot(as));
    seed.p0 = as;
    seed.p1 = bs;
    seed.polarity = predicted.polarity;
    MovingEdgeSettings m = s_.edge;
    m.search_range_px = s_.edge.search_range_px * s_.wide_search_factor;
    m.end_margin_px = s_.edge.end_margin_px / scale;
    m.sample_step_px = std::max(1.0, s_.edge.sample_step_px / scale);
    m.min_points = std::max(5, s_.edge.min_points / 2);
    m.profile_fit = false;
    TrackedEdge out;
    if (trackEdge(EdgeImage(level), seed, m, out) != EdgeStatus::Ok) continue;
    // Back to full resolution (ideal pixels) and refined there.
    const Vector2d on = -out.line.z() * out.line.head<2>(), dd(-out.line.y(), out.line.x());
    const Vector2d pa = lens_.toIdeal(scale * (on + dd.dot(as) * dd)), pb = lens_.toIdeal(scale * (on + dd.dot(bs) * dd));
    if (!pa.allFinite() || !pb.allFinite()) continue;
    const Vector2d df = (pb - pa).normalized();
    Vector2d nf(-df.y(), df.x());
    if (nf.dot(predicted.line.head<2>()) < 0.0) nf = -nf;
    TrackedEdge fine = predicted;
    fine.line = Vector3d(nf.x(), nf.y(), -nf.dot(pa));
    fine.p0 = pa;
    fine.p1 = pb;
    if (refine(img, fine, s_.wide_search_factor)) return true;
  }
  return false;
}

bool LineTracker::initialise(const cv::Mat& grey, const Vector2d& a_img, const Vector2d& b_img) {
  checkTrackerImage("LineTracker", grey, camera_);
  const Vector2d a = lens_.toIdeal(a_img), b = lens_.toIdeal(b_img);
  has_previous_ = false;
  if (!a.allFinite() || !b.allFinite() || (b - a).norm() < 2.0 * s_.edge.end_margin_px + 10.0) {
    status_ = FeatureStatus::NotFound;
    return false;
  }
  const Vector2d d = (b - a).normalized(), n(-d.y(), d.x());
  TrackedEdge seed;
  seed.line = Vector3d(n.x(), n.y(), -n.dot(a));
  seed.p0 = a;
  seed.p1 = b;
  seed.polarity = 0.0;
  const EdgeImage img(grey, &lens_);
  bool ok = refine(img, seed, s_.wide_search_factor);
  if (ok) {
    // Orient: the brighter side negative (the tracker then keeps this orientation).
    const Vector2d mid = 0.5 * (edge_.p0 + edge_.p1), nn = edge_.line.head<2>();
    auto at = [&](const Vector2d& p) {
      const Vector2d q = lens_.toImage(p);
      if (!q.allFinite() || q.x() < 0 || q.y() < 0 || q.x() > grey.cols - 1 || q.y() > grey.rows - 1) return kNaN;
      return static_cast<double>(grey.at<unsigned char>(cvRound(q.y()), cvRound(q.x())));
    };
    const double neg = at(mid - 4.0 * nn), pos = at(mid + 4.0 * nn);
    if (std::isfinite(neg) && std::isfinite(pos) && pos > neg) {
      edge_.line = -edge_.line;
      edge_.polarity = -edge_.polarity;
    }
    // Keep the operator's extent (the tracker would grow it along the whole visible edge).
    const Vector2d dd(-edge_.line.y(), edge_.line.x());
    const Vector2d on = -edge_.line.z() * edge_.line.head<2>();
    edge_.p0 = on + dd.dot(a) * dd;
    edge_.p1 = on + dd.dot(b) * dd;
  }
  status_ = ok ? FeatureStatus::Ok : FeatureStatus::NotFound;
  return ok;
}

bool LineTracker::track(const cv::Mat& grey) {
  checkTrackerImage("LineTracker", grey, camera_);
  const EdgeImage img(grey, &lens_);
  TrackedEdge predicted = edge_;
  // Constant velocity of the line (normal angle and offset) and of the extent.
  if (has_previous_ && status_ == FeatureStatus::Ok) predicted = predictEdge(previous_, edge_);
  const bool was_ok = status_ == FeatureStatus::Ok;
  const TrackedEdge last = edge_;
  bool ok = was_ok && (refine(img, predicted, 1.0) || refine(img, predicted, s_.wide_search_factor) ||
                       coarseToFine(grey, img, predicted));
  if (!ok) {
    // The detector path: LSD segments near the last line.
    std::vector<cv::Vec4f> segs = detectSegments(grey);
    toIdealSegments(lens_, segs);
    MovingEdgeSettings m = s_.edge;
    m.lsd_max_distance_px = s_.reinit_distance_px;
    m.lsd_max_angle_deg = s_.reinit_angle_deg;
    TrackedEdge out;
    TrackedEdge coarse = last;
    if (initialiseEdge(img, segs, coarse, m, out) == EdgeStatus::Ok) {
      if (out.line.head<2>().dot(last.line.head<2>()) < 0.0) out.line = -out.line, out.polarity = -out.polarity;
      const Vector2d dd(-out.line.y(), out.line.x());
      const Vector2d on = -out.line.z() * out.line.head<2>();
      out.p0 = on + dd.dot(last.p0) * dd;
      out.p1 = on + dd.dot(last.p1) * dd;
      edge_ = out;
      ok = true;
      ++reinit_;
      has_previous_ = false;
      status_ = FeatureStatus::Ok;
      return true;
    }
  }
  if (!ok) {
    edge_ = last;
    status_ = FeatureStatus::NotFound;
    ++lost_;
    has_previous_ = false;
    return false;
  }
  // Keep the extent's along-line range (the operator's extent, moving with the line; trackEdge
  // clips it to the image, and its own end search would shrink it on a weak stretch).
  const Vector2d dd(-edge_.line.y(), edge_.line.x());
  const Vector2d on = -edge_.line.z() * edge_.line.head<2>();
  const double t0 = dd.dot(predicted.p0), t1 = dd.dot(predicted.p1);
  edge_.p0 = on + t0 * dd;
  edge_.p1 = on + t1 * dd;
  if (edge_.line.head<2>().dot(last.line.head<2>()) < 0.0) edge_.line = -edge_.line;
  previous_ = last;
  has_previous_ = true;
  status_ = FeatureStatus::Ok;
  return true;
}

// ------------------------------------------------------------------ dot

std::string DotTrackerSettings::validate() const {
  if (!(init_window_px >= 9.0 && init_window_px <= 2000.0)) return "init_window_px: in [9, 2000]";
  if (!(min_area_px >= 1.0) || !(max_area_px > min_area_px)) return "min_area_px, max_area_px: 1 <= min < max";
  if (!(size_precision > 0.0 && size_precision <= 1.0)) return "size_precision: in (0, 1]";
  if (!(reinit_window_factor >= 1.0 && reinit_window_factor <= 50.0)) return "reinit_window_factor: in [1, 50]";
  if (!(min_contrast_grey > 0.0 && min_contrast_grey < 255.0)) return "min_contrast_grey: in (0, 255)";
  return {};
}

DotTracker::DotTracker(const DotTrackerSettings& s, const CameraIntrinsics& camera) : s_(s), camera_(camera) {
  if (const std::string why = s.validate(); !why.empty()) throw InvalidArgument("dot tracker: " + why);
  if (const std::string why = camera.validate(); !why.empty()) throw InvalidArgument("dot tracker: camera." + why);
}

bool DotTracker::segment(const cv::Mat& grey, const cv::Rect& window_in, const Vector2d& near, double threshold,
                         bool use_otsu, bool check_area) {
  const cv::Rect window = window_in & cv::Rect(0, 0, grey.cols, grey.rows);
  if (window.width < 3 || window.height < 3) return false;
  const cv::Mat roi = grey(window);
  cv::Mat bin;
  if (use_otsu) {
    threshold = cv::threshold(roi, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
    // The seed's level decides the polarity.
    const int sx = std::clamp(static_cast<int>(std::lround(near.x())) - window.x, 0, roi.cols - 1);
    const int sy = std::clamp(static_cast<int>(std::lround(near.y())) - window.y, 0, roi.rows - 1);
    const cv::Rect seed_box = cv::Rect(sx - 1, sy - 1, 3, 3) & cv::Rect(0, 0, roi.cols, roi.rows);
    bright_ = cv::mean(roi(seed_box))[0] > threshold;
  }
  cv::threshold(roi, bin, threshold, 255, bright_ ? cv::THRESH_BINARY : cv::THRESH_BINARY_INV);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(bin, labels, stats, centroids, 8, CV_32S);
  // The component under the prediction, else the nearest one of a plausible size.
  const int px = static_cast<int>(std::lround(near.x())) - window.x, py = static_cast<int>(std::lround(near.y())) - window.y;
  int best = -1;
  if (px >= 0 && py >= 0 && px < labels.cols && py < labels.rows) best = labels.at<int>(py, px);
  auto plausible = [&](int k) {
    const double a = stats.at<int>(k, cv::CC_STAT_AREA);
    if (a < s_.min_area_px || a > s_.max_area_px) return false;
    if (check_area && ref_area_ > 0.0 && (a < s_.size_precision * ref_area_ || a * s_.size_precision > ref_area_)) return false;
    // Not cut by the window (the blob must be whole).
    const int x = stats.at<int>(k, cv::CC_STAT_LEFT), y = stats.at<int>(k, cv::CC_STAT_TOP);
    const int w = stats.at<int>(k, cv::CC_STAT_WIDTH), h = stats.at<int>(k, cv::CC_STAT_HEIGHT);
    const bool at_image_border = window.x + x == 0 || window.y + y == 0 || window.x + x + w == grey.cols ||
                                 window.y + y + h == grey.rows;
    if (at_image_border) return false;
    return x > 0 && y > 0 && x + w < bin.cols && y + h < bin.rows;
  };
  if (best <= 0 || !plausible(best)) {
    best = -1;
    double bd = 1e300;
    for (int k = 1; k < n; ++k) {
      if (!plausible(k)) continue;
      const double d = std::hypot(centroids.at<double>(k, 0) - px, centroids.at<double>(k, 1) - py);
      if (d < bd) bd = d, best = k;
    }
  }
  if (best <= 0) return false;
  const cv::Mat mask = labels == best;
  const cv::Moments m = cv::moments(mask, true);
  if (!(m.m00 > 0.0)) return false;
  m00_ = m.m00;
  c_ = Vector2d(window.x + m.m10 / m.m00, window.y + m.m01 / m.m00);
  mu20_ = m.mu20 / m.m00;
  mu11_ = m.mu11 / m.m00;
  mu02_ = m.mu02 / m.m00;
  box_ = cv::Rect(window.x + stats.at<int>(best, cv::CC_STAT_LEFT), window.y + stats.at<int>(best, cv::CC_STAT_TOP),
                  stats.at<int>(best, cv::CC_STAT_WIDTH), stats.at<int>(best, cv::CC_STAT_HEIGHT));
  // Perimeter: boundary pixels of the mask.
  cv::Mat eroded;
  cv::erode(mask, eroded, cv::Mat());
  const double perimeter = std::max(1.0, static_cast<double>(cv::countNonZero(mask) - cv::countNonZero(eroded)));
  const double r = std::sqrt(m00_ / kPi);
  sigma_ = std::sqrt(perimeter / 24.0) * r / m00_;
  // The threshold follows the contrast: midpoint of the inside and of a ring around the blob.
  const cv::Rect ring_box = cv::Rect(box_.x - 3, box_.y - 3, box_.width + 6, box_.height + 6) & cv::Rect(0, 0, grey.cols, grey.rows);
  cv::Mat full_mask = cv::Mat::zeros(grey.size(), CV_8U);
  mask.copyTo(full_mask(window));
  cv::Mat dil;
  cv::dilate(full_mask(ring_box), dil, cv::Mat(), cv::Point(-1, -1), 2);
  const cv::Mat ring = dil & ~full_mask(ring_box);
  const double inside = cv::mean(grey(ring_box), full_mask(ring_box))[0];
  const double outside = cv::countNonZero(ring) > 0 ? cv::mean(grey(ring_box), ring)[0] : threshold;
  // A blob is a dot only with contrast against its surroundings (a flat region's noise makes
  // tiny components at any threshold).
  if (std::abs(inside - outside) < s_.min_contrast_grey) return false;
  threshold_ = 0.5 * (inside + outside);
  return true;
}

bool DotTracker::initialise(const cv::Mat& grey, const Vector2d& seed) {
  checkTrackerImage("DotTracker", grey, camera_);
  if (!seed.allFinite()) {  // no pixel to look at
    has_previous_ = false;
    status_ = FeatureStatus::NotFound;
    return false;
  }
  const int h = static_cast<int>(s_.init_window_px / 2);
  const cv::Rect win(static_cast<int>(std::lround(seed.x())) - h, static_cast<int>(std::lround(seed.y())) - h, 2 * h + 1, 2 * h + 1);
  ref_area_ = 0.0;
  has_previous_ = false;
  bool ok = segment(grey, win, seed, 0.0, true, false);
  // The dot is the one under the seed, or next to it (the operator's pixel may miss a small dot).
  if (ok && (c_ - seed).norm() > std::max(8.0, 2.0 * std::sqrt(m00_ / kPi))) ok = false;
  if (ok) ref_area_ = m00_;
  status_ = ok ? FeatureStatus::Ok : FeatureStatus::NotFound;
  return ok;
}

bool DotTracker::track(const cv::Mat& grey) {
  checkTrackerImage("DotTracker", grey, camera_);
  const Vector2d last = c_;
  const Vector2d velocity = has_previous_ ? Vector2d(c_ - previous_) : Vector2d::Zero();
  const Vector2d predicted = c_ + velocity;
  const double size = std::max(box_.width, box_.height);
  bool ok = false;
  if (status_ == FeatureStatus::Ok) {
    const double half = 1.5 * size + velocity.norm() + 5.0;
    const cv::Rect win(static_cast<int>(predicted.x() - half), static_cast<int>(predicted.y() - half),
                       static_cast<int>(2 * half + 1), static_cast<int>(2 * half + 1));
    ok = segment(grey, win, predicted, threshold_, false, true);
  }
  if (!ok) {
    // The detector path: Otsu in a larger window, the nearest blob of the reference size.
    const double half = s_.reinit_window_factor * std::max(size, 5.0) + velocity.norm();
    const cv::Rect win(static_cast<int>(predicted.x() - half), static_cast<int>(predicted.y() - half),
                       static_cast<int>(2 * half + 1), static_cast<int>(2 * half + 1));
    const bool polarity = bright_;
    const cv::Rect wc = win & cv::Rect(0, 0, grey.cols, grey.rows);
    if (wc.width > 3 && wc.height > 3) {
      cv::Mat bin;
      const double t = cv::threshold(grey(wc), bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
      ok = segment(grey, win, predicted, t, false, true);
    }
    bright_ = polarity;
    if (ok) {
      ++reinit_;
      has_previous_ = false;
      status_ = FeatureStatus::Ok;
      return true;
    }
    status_ = FeatureStatus::NotFound;
    ++lost_;
    has_previous_ = false;
    return false;
  }
  previous_ = last;
  has_previous_ = true;
  ref_area_ = 0.8 * ref_area_ + 0.2 * m00_;  // the size may change slowly (scale)
  status_ = FeatureStatus::Ok;
  return true;
}

// ------------------------------------------------------------------ corner

std::string CornerPointTrackerSettings::validate() const {
  if (subpix_half_window < 2 || subpix_half_window > 30) return "subpix_half_window: in [2, 30] px";
  if (flow_window < 5 || flow_window > 101) return "flow_window: in [5, 101] px";
  if (pyramid_levels < 0 || pyramid_levels > 6) return "pyramid_levels: in [0, 6]";
  if (!(max_flow_error > 0.0)) return "max_flow_error: must be > 0";
  if (!(init_radius_px > 0.0) || !(reinit_radius_px > 0.0)) return "init_radius_px, reinit_radius_px: must be > 0";
  if (!(min_quality > 0.0 && min_quality < 1.0)) return "min_quality: in (0, 1)";
  return {};
}

CornerPointTracker::CornerPointTracker(const CornerPointTrackerSettings& s, const CameraIntrinsics& camera)
    : s_(s), camera_(camera) {
  if (const std::string why = s.validate(); !why.empty()) throw InvalidArgument("corner tracker: " + why);
  if (const std::string why = camera.validate(); !why.empty()) throw InvalidArgument("corner tracker: camera." + why);
}

bool CornerPointTracker::detectNear(const cv::Mat& grey, const Vector2d& near, double radius) {
  const int r = static_cast<int>(std::ceil(radius)) + s_.subpix_half_window + 2;
  const cv::Rect win = cv::Rect(static_cast<int>(std::lround(near.x())) - r, static_cast<int>(std::lround(near.y())) - r,
                                2 * r + 1, 2 * r + 1) &
                       cv::Rect(0, 0, grey.cols, grey.rows);
  if (win.width < 7 || win.height < 7) return false;
  std::vector<cv::Point2f> pts;
  cv::goodFeaturesToTrack(grey(win), pts, 20, s_.min_quality, 2.0, cv::noArray(), 5, false);
  double best = 1e300;
  cv::Point2f chosen(-1, -1);
  for (const auto& p : pts) {
    const double d = std::hypot(p.x + win.x - near.x(), p.y + win.y - near.y());
    if (d <= radius && d < best) best = d, chosen = cv::Point2f(p.x + win.x, p.y + win.y);
  }
  if (chosen.x < 0) return false;
  std::vector<cv::Point2f> c = {chosen};
  const int hw = s_.subpix_half_window;
  if (chosen.x < hw + 1 || chosen.y < hw + 1 || chosen.x > grey.cols - hw - 2 || chosen.y > grey.rows - hw - 2) return false;
  cv::cornerSubPix(grey, c, cv::Size(hw, hw), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 1e-3));
  p_ = Vector2d(c[0].x, c[0].y);
  sigma_ = 0.05;  // the floor: no flow step to compare with at a detection
  return p_.allFinite();
}

bool CornerPointTracker::initialise(const cv::Mat& grey, const Vector2d& near) {
  checkTrackerImage("CornerPointTracker", grey, camera_);
  has_previous_ = false;
  if (!near.allFinite()) {  // no pixel to look at
    status_ = FeatureStatus::NotFound;
    return false;
  }
  const bool ok = detectNear(grey, near, s_.init_radius_px);
  status_ = ok ? FeatureStatus::Ok : FeatureStatus::NotFound;
  grey.copyTo(prev_grey_);
  return ok;
}

bool CornerPointTracker::track(const cv::Mat& grey) {
  checkTrackerImage("CornerPointTracker", grey, camera_);
  const Vector2d last = p_;
  const Vector2d predicted = has_previous_ ? Vector2d(2.0 * p_ - previous_) : p_;
  bool ok = false;
  if (status_ == FeatureStatus::Ok && !prev_grey_.empty()) {
    std::vector<cv::Point2f> from = {cv::Point2f(static_cast<float>(p_.x()), static_cast<float>(p_.y()))};
    std::vector<cv::Point2f> to = {cv::Point2f(static_cast<float>(predicted.x()), static_cast<float>(predicted.y()))};
    std::vector<unsigned char> st;
    std::vector<float> err;
    try {
      cv::calcOpticalFlowPyrLK(prev_grey_, grey, from, to, st, err, cv::Size(s_.flow_window, s_.flow_window),
                               s_.pyramid_levels,
                               cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01),
                               cv::OPTFLOW_USE_INITIAL_FLOW);
    } catch (const cv::Exception&) {
      st.assign(1, 0);
    }
    const int hw = s_.subpix_half_window;
    if (!st.empty() && st[0] && err[0] < s_.max_flow_error && to[0].x > hw + 1 && to[0].y > hw + 1 &&
        to[0].x < grey.cols - hw - 2 && to[0].y < grey.rows - hw - 2) {
      std::vector<cv::Point2f> c = to;
      cv::cornerSubPix(grey, c, cv::Size(hw, hw), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 1e-3));
      const double moved = std::hypot(c[0].x - to[0].x, c[0].y - to[0].y);
      if (moved < hw) {
        p_ = Vector2d(c[0].x, c[0].y);
        sigma_ = std::max(0.05, moved);
        ok = true;
      }
    }
  }
  if (!ok) {
    if (detectNear(grey, predicted, s_.reinit_radius_px)) {
      ++reinit_;
      has_previous_ = false;
      status_ = FeatureStatus::Ok;
      grey.copyTo(prev_grey_);
      return true;
    }
    status_ = FeatureStatus::NotFound;
    p_ = last;
    ++lost_;
    has_previous_ = false;
    grey.copyTo(prev_grey_);
    return false;
  }
  previous_ = last;
  has_previous_ = true;
  status_ = FeatureStatus::Ok;
  grey.copyTo(prev_grey_);
  return true;
}

}  // namespace vservo
