#include "vservo/vision/corner_tracker.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "vservo/vision/edge_tracker.hpp"

namespace vservo {

std::vector<FlatPolygon> cornerTargetPolygons(const CameraIntrinsics& cam, const Pose& cMo, double side_m,
                                              const CornerTargetLook& look) {
  std::vector<FlatPolygon> out;
  const double h = 0.5 * side_m, m = look.mark_fraction * side_m;
  auto project = [&](const std::vector<Vector2d>& planar, double level, double bias) {
    FlatPolygon poly;
    poly.level = level;
    double zsum = 0.0;
    for (const Vector2d& p : planar) {
      const Vector3d c = cMo * Vector3d(p.x(), p.y(), 0.0);
      if (c.z() <= 1e-4) return;
      poly.vertices.push_back(cam.toPixel(c.head<2>() / c.z()));
      zsum += c.z();
    }
    poly.depth = zsum / planar.size() + bias;
    out.push_back(std::move(poly));
  };
  project({{-h, -h}, {h, -h}, {h, h}, {-h, h}}, look.face_level, 0.0);
  const double sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
  for (int i = 0; i < 4; ++i) {
    const Vector2d c(sx[i] * h, sy[i] * h);
    const Vector2d d(sx[i] * m, sy[i] * m);
    project({c, {c.x() + d.x(), c.y()}, c + d, {c.x(), c.y() + d.y()}}, look.mark_level, 0.0);
  }
  return out;
}

std::string CornerTrackerSettings::validate() const {
  if (harris_block < 2) return "harris_block: must be >= 2";
  if (harris_aperture != 3 && harris_aperture != 5 && harris_aperture != 7) return "harris_aperture: 3, 5 or 7";
  if (!(harris_k > 0.0 && harris_k < 0.25)) return "harris_k: must be in (0, 0.25)";
  if (!(search_radius_px > 0.0)) return "search_radius_px: must be > 0";
  if (!(init_radius_px > 0.0)) return "init_radius_px: must be > 0";
  if (subpix_half_window < 2) return "subpix_half_window: must be >= 2";
  if (!(min_response_ratio > 0.0 && min_response_ratio < 1.0)) return "min_response_ratio: must be in (0, 1)";
  if (!(min_separation_px >= 0.0)) return "min_separation_px: must be >= 0";
  return {};
}

bool CornerMeasurement::allOk() const {
  return std::all_of(status.begin(), status.end(), [](CornerStatus s) { return s == CornerStatus::Ok; });
}

void CornerTracker::setLens(const CameraIntrinsics& camera) { lens_ = ImageLens(camera); }

CornerTracker::CornerTracker(const CornerTrackerSettings& settings) : s_(settings) {
  last_.status.fill(CornerStatus::NotFound);
  for (auto& p : last_.uv) p.setZero();
}

const CornerMeasurement& CornerTracker::search(const cv::Mat& image, const std::array<Vector2d, 4>& predicted,
                                                double radius, bool set_threshold) {
  cv::Mat gray;
  if (image.type() == CV_32F) gray = image;
  else image.convertTo(gray, CV_32F);
  const int margin = s_.subpix_half_window + s_.harris_block + 2;
  std::array<double, 4> responses{};
  near_border_.fill(false);
  const double edge_margin = s_.edge_border_margin_px;
  for (int i = 0; i < 4; ++i) {
    const Vector2d& p = predicted[i];
    last_.status[i] = CornerStatus::NotFound;
    const bool inside = p.allFinite() && p.x() >= edge_margin && p.y() >= edge_margin &&
                        p.x() <= image.cols - 1 - edge_margin && p.y() <= image.rows - 1 - edge_margin;
    if (!inside) {
      last_.status[i] = CornerStatus::OutOfView;
      continue;
    }
    if (p.x() < margin || p.y() < margin || p.x() > image.cols - 1 - margin || p.y() > image.rows - 1 - margin) {
      // Too close to the border for the Harris and cornerSubPix windows: only the intersection
      // of its two face edges (fitted inside the image) can measure it, below.
      near_border_[i] = true;
      last_.uv[i] = p;
      continue;
    }
    // Harris response in a window around the prediction.
    const int r = static_cast<int>(std::ceil(radius));
    const int pad = s_.harris_block + s_.harris_aperture;
    cv::Rect roi(static_cast<int>(std::lround(p.x())) - r - pad, static_cast<int>(std::lround(p.y())) - r - pad,
                 2 * (r + pad) + 1, 2 * (r + pad) + 1);
    roi &= cv::Rect(0, 0, image.cols, image.rows);
    cv::Mat resp;
    cv::cornerHarris(gray(roi), resp, s_.harris_block, s_.harris_aperture, s_.harris_k);
    // The strongest response in the window sets the scale; the chosen corner is the local
    // maximum nearest to the prediction among those above half of it (a target's own marks
    // make other, weaker corners nearby).
    double strongest = 0.0;
    for (int y = pad; y < resp.rows - pad; ++y)
      for (int x = pad; x < resp.cols - pad; ++x)
        if ((Vector2d(roi.x + x, roi.y + y) - p).norm() <= radius) strongest = std::max(strongest, double(resp.at<float>(y, x)));
    double best = -1e300, best_dist = 1e300;
    cv::Point best_at(-1, -1);
    for (int y = pad; y < resp.rows - pad; ++y)
      for (int x = pad; x < resp.cols - pad; ++x) {
        const double dist = (Vector2d(roi.x + x, roi.y + y) - p).norm();
        if (dist > radius) continue;
        const float val = resp.at<float>(y, x);
        if (!(val > 0.5 * strongest)) continue;
        bool is_max = true;
        for (int dy = -1; dy <= 1 && is_max; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if ((dx || dy) && resp.at<float>(y + dy, x + dx) > val) {
              is_max = false;
              break;
            }
        if (is_max && dist < best_dist) best_dist = dist, best = val, best_at = {roi.x + x, roi.y + y};
      }
    if (best_at.x < 0) continue;
    responses[i] = best;
    std::vector<cv::Point2f> corner{cv::Point2f(static_cast<float>(best_at.x), static_cast<float>(best_at.y))};
    cv::cornerSubPix(gray, corner, cv::Size(s_.subpix_half_window, s_.subpix_half_window), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 1e-4));
    const Vector2d found(corner[0].x, corner[0].y);
    if (!found.allFinite() || (found - p).norm() > radius + 1.0) continue;
    last_.uv[i] = found;
    last_.status[i] = CornerStatus::Ok;
  }
  if (set_threshold) {
    double strongest = 0.0;
    for (int i = 0; i < 4; ++i)
      if (last_.status[i] == CornerStatus::Ok) strongest = std::max(strongest, responses[i]);
    response_threshold_ = s_.min_response_ratio * strongest;
  }
  for (int i = 0; i < 4; ++i)
    if (last_.status[i] == CornerStatus::Ok && !(responses[i] > response_threshold_))
      last_.status[i] = CornerStatus::NotFound;
  refineByEdges(gray);
  // Two targets on one corner: neither can be trusted.
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      if (last_.status[i] == CornerStatus::Ok && last_.status[j] == CornerStatus::Ok &&
          (last_.uv[i] - last_.uv[j]).norm() < s_.min_separation_px)
        last_.status[i] = last_.status[j] = CornerStatus::NotFound;
  return last_;
}

void CornerTracker::refineByEdges(const cv::Mat& gray) {
  // With the four corners found, fit each face edge between two corners (moving-edge search,
  // robust line fit) and intersect consecutive edges: the corner is where its two straight edges
  // meet, which blur does not bias (cornerSubPix is biased by about 0.1 px on blurred L-corners
  // and asymmetric saddles; see docs/vision.md).
  refined_by_edges_ = false;
  if (!s_.refine_by_edges) return;
  for (int i = 0; i < 4; ++i)
    if (last_.status[i] != CornerStatus::Ok && !near_border_[i]) return;
  // With a lens the face edges are fitted in ideal pixels (straight there) and the
  // intersections mapped back to the image.
  const EdgeImage ei(gray, &lens_);
  std::array<Vector2d, 4> corner;
  for (int k = 0; k < 4; ++k) {
    corner[k] = lens_.toIdeal(last_.uv[k]);
    if (!corner[k].allFinite()) return;
  }
  MovingEdgeSettings ms;
  ms.sample_step_px = 1.0;
  ms.search_range_px = 3.0;
  ms.end_margin_px = 0.0;
  ms.min_points = 6;
  std::array<Vector3d, 4> lines;  // edge k joins corners k and k+1
  for (int k = 0; k < 4; ++k) {
    const Vector2d a = corner[k], b = corner[(k + 1) % 4];
    const double len = (b - a).norm();
    const double margin = s_.edge_corner_margin_px;
    if (len < 2.0 * margin + 6.0) return;
    const Vector2d d = (b - a) / len, n(-d.y(), d.x());
    TrackedEdge coarse, out;
    coarse.line = Vector3d(n.x(), n.y(), -n.dot(a));
    coarse.p0 = a + margin * d;
    coarse.p1 = b - margin * d;
    coarse.polarity = 0.0;
    if (trackEdge(ei, coarse, ms, out) != EdgeStatus::Ok) return;
    lines[k] = out.line;
  }
  std::array<Vector2d, 4> uv;
  for (int k = 0; k < 4; ++k) {
    const Vector3d x = lines[(k + 3) % 4].cross(lines[k]);  // edges k-1 and k meet at corner k
    if (!(std::abs(x.z()) > 1e-12)) return;
    uv[k] = lens_.toImage(x.head<2>() / x.z());
    const double tolerance = near_border_[k] ? s_.search_radius_px : 2.0;
    if (!uv[k].allFinite() || (uv[k] - last_.uv[k]).norm() > tolerance) return;
    if (uv[k].x() < 0.0 || uv[k].y() < 0.0 || uv[k].x() > gray.cols - 1 || uv[k].y() > gray.rows - 1) return;
  }
  last_.uv = uv;
  for (int k = 0; k < 4; ++k) last_.status[k] = CornerStatus::Ok;  // near-border ones measured by edges
  refined_by_edges_ = true;
}

const CornerMeasurement& CornerTracker::initialise(const cv::Mat& image, const std::array<Vector2d, 4>& predicted) {
  search(image, predicted, s_.init_radius_px, true);
  previous_ = last_.uv;
  has_previous_ = false;
  previous_ok_.fill(false);
  return last_;
}

const CornerMeasurement& CornerTracker::track(const cv::Mat& image) {
  // Only corners found in the previous frame are searched again: a lost corner stays lost until
  // the caller re-initialises the tracker from a prediction (never re-acquired by chance).
  const std::array<CornerStatus, 4> was = last_.status;
  std::array<Vector2d, 4> predicted = last_.uv;
  for (int i = 0; i < 4; ++i)
    if (has_previous_ && previous_ok_[i]) predicted[i] = 2.0 * last_.uv[i] - previous_[i];
  const std::array<Vector2d, 4> before = last_.uv;
  search(image, predicted, s_.search_radius_px, false);
  for (int i = 0; i < 4; ++i)
    if (was[i] != CornerStatus::Ok) {
      last_.status[i] = was[i];
      last_.uv[i] = before[i];
    }
  for (int i = 0; i < 4; ++i) previous_ok_[i] = was[i] == CornerStatus::Ok;
  previous_ = before;
  has_previous_ = true;
  return last_;
}

}  // namespace vservo
