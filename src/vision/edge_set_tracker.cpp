#include "vservo/vision/edge_set_tracker.hpp"

#include <algorithm>
#include <cmath>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

TrackedEdge predictEdge(const TrackedEdge& previous, const TrackedEdge& last, ExtentPrediction extent) {
  TrackedEdge predicted = last;
  // Constant velocity of the line (normal angle and offset) and of the extent.
  const double a0 = std::atan2(previous.line.y(), previous.line.x()), a1 = std::atan2(last.line.y(), last.line.x());
  double da = a1 - a0;
  while (da > kPi) da -= kTwoPi;
  while (da < -kPi) da += kTwoPi;
  const double ang = a1 + da;
  const Vector2d n(std::cos(ang), std::sin(ang));
  const Vector2d mid1 = 0.5 * (last.p0 + last.p1), mid0 = 0.5 * (previous.p0 + previous.p1);
  const Vector2d mid = extent == ExtentPrediction::MoveMidpoint ? Vector2d(mid1 + (mid1 - mid0)) : mid1;
  const double half = 0.5 * (last.p1 - last.p0).norm();
  const Vector2d dd(-n.y(), n.x());
  const double sgn = dd.dot(last.p1 - last.p0) >= 0.0 ? 1.0 : -1.0;
  const double c1 = last.line.z(), c0 = previous.line.z();
  predicted.line = Vector3d(n.x(), n.y(), c1 + (c1 - c0));
  if (extent == ExtentPrediction::KeepEnds) {
    predicted.p0 = last.p0 - (n.dot(last.p0) + predicted.line.z()) * n;
    predicted.p1 = last.p1 - (n.dot(last.p1) + predicted.line.z()) * n;
    return predicted;
  }
  // The offset moves with the edge along its normal (the midpoint's normal motion).
  const double off = n.dot(mid) + predicted.line.z();
  const Vector2d mid_on = mid - off * n;
  predicted.p0 = mid_on - sgn * half * dd;
  predicted.p1 = mid_on + sgn * half * dd;
  return predicted;
}

EdgeStatus searchEdge(const EdgeImage& image, const TrackedEdge& seed, const MovingEdgeSettings& s,
                      double range_factor, double min_inlier_fraction, TrackedEdge& out) {
  MovingEdgeSettings m = s;
  m.search_range_px *= range_factor;
  if (trackEdge(image, seed, m, out) != EdgeStatus::Ok) return EdgeStatus::Lost;
  // Enough of the extent must be edge: at least min_inlier_fraction of the sample positions
  // inside the image (a partial occlusion costs edge points; a few noise maxima in a flat
  // region, which a wide search can collect, are not an edge).
  if (min_inlier_fraction > 0.0) {
    const Vector2d d = seed.p1 - seed.p0;
    const double len = d.norm();
    int inside = 0;
    const int n = std::max(1, static_cast<int>(len / s.sample_step_px));
    for (int k = 0; k <= n; ++k) {
      const Vector2d p = seed.p0 + d * (static_cast<double>(k) / n);
      const Vector2d q = image.lens ? image.lens->toImage(p) : p;
      const double mgn = s.end_margin_px;
      if (q.allFinite() && q.x() >= mgn && q.y() >= mgn && q.x() <= image.gray.cols - 1 - mgn &&
          q.y() <= image.gray.rows - 1 - mgn)
        ++inside;
    }
    if (out.inliers < min_inlier_fraction * inside) {
      out.status = EdgeStatus::Lost;
      return EdgeStatus::Lost;
    }
  }
  // A second pass at the normal range from the found line (the wide search's points are
  // coarser: the profile fit works within +-1.5 px of the gradient peak either way).
  if (range_factor > 1.0) {
    const TrackedEdge wide = out;
    if (trackEdge(image, wide, s, out) != EdgeStatus::Ok) return EdgeStatus::Lost;
  }
  return EdgeStatus::Ok;
}

std::string FastMotionSettings::validate() const {
  if (!(wide_search_factor >= 1.0 && wide_search_factor <= 10.0)) return "wide_search_factor: in [1, 10]";
  if (!(min_inlier_fraction >= 0.0 && min_inlier_fraction < 1.0)) return "min_inlier_fraction: in [0, 1)";
  return {};
}

EdgeSetTracker::EdgeSetTracker(int edges, const MovingEdgeSettings& settings, const FastMotionSettings& fast)
    : n_(edges), s_(settings), fast_(fast) {
  if (const std::string why = settings.validate(); !why.empty()) throw InvalidArgument("extraction." + why);
  if (const std::string why = fast.validate(); !why.empty()) throw InvalidArgument("extraction." + why);
  if (edges < 2 || edges > kMaxEdges || edges % 2 != 0)
    throw InvalidArgument("EdgeSetTracker: edges must be even, in 2.." + std::to_string(kMaxEdges) + ", got " +
                          std::to_string(edges));
}

void EdgeSetTracker::beginFrame(const cv::Mat& image, const ImageLens& lens) {
  lens_ = &lens;
  frame_ = EdgeImage(image, &lens);
  have_segments_ = false;
}

const std::vector<cv::Vec4f>& EdgeSetTracker::segments() {
  if (!have_segments_) {
    // No frame yet (beginFrame not called): no segments, so every initialisation is Lost.
    if (frame_.gray.empty() || !lens_) segments_.clear();
    else segments_ = detectSegments(frame_.gray);
    if (lens_) toIdealSegments(*lens_, segments_);
    have_segments_ = true;
  }
  return segments_;
}

void EdgeSetTracker::found(int idx, const TrackedEdge& e, bool keep_motion) {
  const auto i = static_cast<std::size_t>(idx);
  if (keep_motion) previous_[i] = edges_[i];
  has_previous_[i] = keep_motion;
  edges_[i] = e;
  tracking_[i] = true;
}

EdgeStatus EdgeSetTracker::initialise(int idx, const TrackedEdge& coarse) {
  const auto i = static_cast<std::size_t>(checkedIndex("EdgeSetTracker::initialise", "idx", idx, n_));
  TrackedEdge out;
  tracking_[i] = false;
  has_previous_[i] = false;
  if (initialiseEdge(frame_, segments(), coarse, s_, out) != EdgeStatus::Ok) return EdgeStatus::Lost;
  found(idx, out, false);
  return EdgeStatus::Ok;
}

void EdgeSetTracker::miss(int idx) {
  const auto i = static_cast<std::size_t>(checkedIndex("EdgeSetTracker::miss", "idx", idx, n_));
  tracking_[i] = false;
  has_previous_[i] = false;
}

EdgeStatus EdgeSetTracker::track(int idx) {
  const auto i = static_cast<std::size_t>(checkedIndex("EdgeSetTracker::track", "idx", idx, n_));
  const bool was_tracking = tracking_[i];
  tracking_[i] = false;
  if (!(edges_[i].line.head<2>().norm() > 0.0)) return EdgeStatus::Lost;  // never found
  TrackedEdge out;
  if (was_tracking) {
    const TrackedEdge predicted =
        fast_.predict && has_previous_[i] ? predictEdge(previous_[i], edges_[i], ExtentPrediction::KeepEnds) : edges_[i];
    if (trackEdge(frame_, predicted, s_, out) == EdgeStatus::Ok) {
      found(idx, out, true);
      return EdgeStatus::Ok;
    }
    // The wide range is capped at 30 px (the longest normal search of trackEdge).
    const double factor = std::min(fast_.wide_search_factor, std::max(1.0, 30.0 / s_.search_range_px));
    if (factor > 1.0 && searchEdge(frame_, predicted, s_, factor, fast_.min_inlier_fraction, out) == EdgeStatus::Ok) {
      ++wide_;
      found(idx, out, true);
      return EdgeStatus::Ok;
    }
    // The detector path near the prediction.
    ++reinit_;
    has_previous_[i] = false;
    if (initialiseEdge(frame_, segments(), predicted, s_, out) != EdgeStatus::Ok) return EdgeStatus::Lost;
    found(idx, out, false);
    return EdgeStatus::Ok;
  }
  // Lost in the last frame: the detector path near the last line.
  ++reinit_;
  has_previous_[i] = false;
  if (initialiseEdge(frame_, segments(), edges_[i], s_, out) != EdgeStatus::Ok) return EdgeStatus::Lost;
  found(idx, out, false);
  return EdgeStatus::Ok;
}

void EdgeSetTracker::separatePair(int pair) {
  checkedIndex("EdgeSetTracker::separatePair", "pair", pair, n_ / 2);
  const auto i0 = static_cast<std::size_t>(2 * pair), i1 = i0 + 1;
  if (!tracking_[i0] || !tracking_[i1]) return;
  const Vector2d mid = 0.5 * (edges_[i0].p0 + edges_[i0].p1);
  const double gap = std::abs(edges_[i1].line.head<2>().dot(mid) + edges_[i1].line.z());
  if (gap < 2.0) {
    tracking_[i0] = tracking_[i1] = false;
    has_previous_[i0] = has_previous_[i1] = false;
  }
}

bool EdgeSetTracker::tracking(int idx) const {
  return tracking_[static_cast<std::size_t>(checkedIndex("EdgeSetTracker::tracking", "idx", idx, n_))];
}

const TrackedEdge& EdgeSetTracker::edge(int idx) const {
  return edges_[static_cast<std::size_t>(checkedIndex("EdgeSetTracker::edge", "idx", idx, n_))];
}

}  // namespace vservo
