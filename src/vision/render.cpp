#include "vservo/vision/render.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {

// Clipping buffers: a polygon of up to kMaxPolygonVertices vertices, plus the vertices that
// clipping against a strip (two half-planes) adds.
constexpr int kMaxClip = kMaxPolygonVertices + 8;

/// Sutherland-Hodgman: keeps the part of `in` with n.p + c <= 0.
int clipHalfPlane(const Vector2d* in, int n_in, const Vector2d& n, double c, Vector2d* out) {
  int n_out = 0;
  for (int i = 0; i < n_in; ++i) {
    const Vector2d& p = in[i];
    const Vector2d& q = in[(i + 1) % n_in];
    const double dp = n.dot(p) + c, dq = n.dot(q) + c;
    if (dp <= 0.0) out[n_out++] = p;
    if ((dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0)) out[n_out++] = p + (q - p) * (dp / (dp - dq));
    if (n_out >= kMaxClip - 1) break;
  }
  return n_out;
}

double shoelace(const Vector2d* p, int n) {
  double a = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vector2d& u = p[i];
    const Vector2d& v = p[(i + 1) % n];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return 0.5 * a;
}

/// Edge lines (unit normal n, offset c; inside: n.p + c <= 0) of a convex polygon.
void polygonLines(const std::vector<Vector2d>& poly, std::vector<Vector3d>& lines) {
  lines.clear();
  const int n = static_cast<int>(poly.size());
  double area = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vector2d& u = poly[i];
    const Vector2d& v = poly[(i + 1) % n];
    area += u.x() * v.y() - v.x() * u.y();
  }
  const double sign = area >= 0.0 ? 1.0 : -1.0;
  for (int i = 0; i < n; ++i) {
    const Vector2d d = poly[(i + 1) % n] - poly[i];
    const double len = d.norm();
    if (len <= 0.0) continue;
    // For a counter-clockwise polygon (positive shoelace area) the inside is to the left of d;
    // the outward normal is (d.y, -d.x).
    const Vector2d nrm = sign * Vector2d(d.y(), -d.x()) / len;
    lines.emplace_back(nrm.x(), nrm.y(), -nrm.dot(poly[i]));
  }
}

double coverageFromLines(const std::vector<Vector3d>& lines, double u, double v) {
  Vector2d a[kMaxClip], b[kMaxClip];
  a[0] = {u - 0.5, v - 0.5};
  a[1] = {u + 0.5, v - 0.5};
  a[2] = {u + 0.5, v + 0.5};
  a[3] = {u - 0.5, v + 0.5};
  int n = 4;
  Vector2d* in = a;
  Vector2d* out = b;
  for (const Vector3d& l : lines) {
    n = clipHalfPlane(in, n, l.head<2>(), l.z(), out);
    if (n < 3) return 0.0;
    std::swap(in, out);
  }
  return std::abs(shoelace(in, n));
}

}  // namespace

std::string RenderSettings::validate() const {
  if (width < 8 || height < 8) return "resolution: at least 8 x 8 pixels";
  if (width > 16384 || height > 16384) return "resolution: at most 16384 pixels a side";
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(blur_sigma_px) || blur_sigma_px < 0.0) return "blur_sigma_px: must be >= 0";
  if (!finite(noise_std) || noise_std < 0.0) return "noise_std: must be >= 0";
  if (!finite(gain) || gain <= 0.0) return "gain: must be > 0";
  if (!finite(offset)) return "offset: must be finite";
  if (!finite(light_angle_deg) || std::abs(light_angle_deg) >= 90.0) return "light_angle_deg: must be in (-90, 90)";
  if (!finite(background_level)) return "background_level: must be finite";
  if (!finite(background_texture) || background_texture < 0.0) return "background_texture: must be >= 0";
  if (!finite(background_texture_scale_px) || background_texture_scale_px <= 0.0)
    return "background_texture_scale_px: must be > 0";
  return {};
}

double pixelCoverage(const std::vector<Vector2d>& polygon, double u, double v) {
  std::vector<Vector3d> lines;
  polygonLines(polygon, lines);
  return coverageFromLines(lines, u, v);
}

std::vector<Vector2d> rodPolygon(const RodSilhouette& rod) {
  // Normalise the edge lines, intersect each with the two end lines.
  Vector3d l[2];
  for (int k = 0; k < 2; ++k) {
    const double s = rod.line[k].head<2>().norm();
    if (!(s > 0.0)) return {};
    l[k] = rod.line[k] / s;
  }
  const Vector2d axis = rod.b_px - rod.a_px;
  const double len = axis.norm();
  if (!(len > 0.0)) return {};
  const Vector2d t = axis / len;
  // End lines: t.p - t.a = 0 and t.p - t.b = 0 (homogeneous (t, -t.a)).
  const Vector3d ea(t.x(), t.y(), -t.dot(rod.a_px)), eb(t.x(), t.y(), -t.dot(rod.b_px));
  auto meet = [](const Vector3d& p, const Vector3d& q) -> Vector2d {
    const Vector3d x = p.cross(q);
    return x.head<2>() / x.z();
  };
  std::vector<Vector2d> poly = {meet(l[0], ea), meet(l[0], eb), meet(l[1], eb), meet(l[1], ea)};
  for (const auto& p : poly)
    if (!p.allFinite()) return {};
  return poly;
}

SceneRenderer::SceneRenderer(const RenderSettings& settings) : settings_(settings), rng_(settings.seed) {
  if (std::string why = settings.validate(); !why.empty()) throw InvalidArgument("render settings: " + why);
  buildBackground(settings.width, settings.height);
}

SceneRenderer::SceneRenderer(const RenderSettings& settings, const CameraIntrinsics& lens)
    : settings_(settings), rng_(settings.seed) {
  if (std::string why = settings.validate(); !why.empty()) throw InvalidArgument("render settings: " + why);
  if (std::string why = lens.validate(); !why.empty()) throw InvalidArgument("render camera: " + why);
  if (!lens.hasDistortion()) {
    buildBackground(settings.width, settings.height);
    return;
  }
  if (lens.width != settings.width || lens.height != settings.height)
    throw InvalidArgument("render settings: the resolution must be the camera's with a lens distortion");
  distort_ = true;
  // The ideal position of every image pixel's centre; its bounding box is the canvas.
  const int W = settings.width, H = settings.height;
  map_x_.create(H, W, CV_32F);
  map_y_.create(H, W, CV_32F);
  double umin = 1e300, vmin = 1e300, umax = -1e300, vmax = -1e300;
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      const Vector2d p = lens.idealFromImage(Vector2d(c, r));
      map_x_.at<float>(r, c) = static_cast<float>(p.x());
      map_y_.at<float>(r, c) = static_cast<float>(p.y());
      if (!p.allFinite()) continue;
      umin = std::min(umin, p.x()), umax = std::max(umax, p.x());
      vmin = std::min(vmin, p.y()), vmax = std::max(vmax, p.y());
    }
  if (!(umax >= umin)) throw InvalidArgument("render camera: distortion: no image pixel has an undistorted position");
  // At most 4 times the image a side: a preimage farther out is resampled from the border.
  umin = std::max(umin, -1.5 * W), umax = std::min(umax, 2.5 * W);
  vmin = std::max(vmin, -1.5 * H), vmax = std::min(vmax, 2.5 * H);
  offset_ = Vector2d(3.0 - std::floor(umin), 3.0 - std::floor(vmin));
  const int cw = static_cast<int>(std::ceil(umax + offset_.x())) + 4;
  const int ch = static_cast<int>(std::ceil(vmax + offset_.y())) + 4;
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      float& mx = map_x_.at<float>(r, c);
      float& my = map_y_.at<float>(r, c);
      if (std::isfinite(mx) && std::isfinite(my)) {
        mx += static_cast<float>(offset_.x());
        my += static_cast<float>(offset_.y());
      } else {
        mx = my = -10.0f;  // no preimage: the border value (the flat background)
      }
    }
  buildBackground(cw, ch);
}

void SceneRenderer::buildBackground(int width, int height) {
  const RenderSettings& settings = settings_;
  background_.create(height, width, CV_32F);
  cv::Mat noise(height, width, CV_32F);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (int r = 0; r < noise.rows; ++r) {
    float* p = noise.ptr<float>(r);
    for (int c = 0; c < noise.cols; ++c) p[c] = g(rng_);
  }
  if (settings.background_texture > 0.0) {
    cv::GaussianBlur(noise, noise, cv::Size(), settings.background_texture_scale_px);
    cv::Scalar mean, stddev;
    cv::meanStdDev(noise, mean, stddev);
    const double s = stddev[0] > 0.0 ? settings.background_texture / stddev[0] : 0.0;
    noise.convertTo(background_, CV_32F, s, settings.background_level - s * mean[0]);
  } else {
    background_.setTo(settings.background_level);
  }
}

void SceneRenderer::drawPolygon(cv::Mat& canvas, const std::vector<Vector2d>& poly, double level,
                                const RodSilhouette* rod) {
  if (poly.size() < 3) return;
  std::vector<Vector3d> lines;
  polygonLines(poly, lines);
  double vmin = 1e300, vmax = -1e300;
  for (const auto& p : poly) vmin = std::min(vmin, p.y()), vmax = std::max(vmax, p.y());
  const int r0 = std::max(0, static_cast<int>(std::floor(vmin - 0.5)));
  const int r1 = std::min(canvas.rows - 1, static_cast<int>(std::ceil(vmax + 0.5)));
  // Rod shading: position across the band from the two (normalised) edge lines.
  Vector3d el[2];
  const double light = settings_.light_angle_deg * kRadPerDeg;
  if (rod)
    for (int k = 0; k < 2; ++k) el[k] = rod->line[k] / rod->line[k].head<2>().norm();
  Vector2d strip_in[kMaxClip], strip_a[kMaxClip], strip_b[kMaxClip];
  const int np = static_cast<int>(std::min<std::size_t>(poly.size(), kMaxClip - 8));
  for (int r = r0; r <= r1; ++r) {
    // Columns this row can touch: clip the polygon to the row's strip.
    for (int i = 0; i < np; ++i) strip_in[i] = poly[i];
    int n = clipHalfPlane(strip_in, np, Vector2d(0, -1), r - 0.5, strip_a);  // v >= r - 0.5
    n = clipHalfPlane(strip_a, n, Vector2d(0, 1), -(r + 0.5), strip_b);      // v <= r + 0.5
    if (n < 2) continue;
    double umin = 1e300, umax = -1e300;
    for (int i = 0; i < n; ++i) umin = std::min(umin, strip_b[i].x()), umax = std::max(umax, strip_b[i].x());
    const int c0 = std::max(0, static_cast<int>(std::floor(umin - 0.5)));
    const int c1 = std::min(canvas.cols - 1, static_cast<int>(std::ceil(umax + 0.5)));
    float* row = canvas.ptr<float>(r);
    for (int c = c0; c <= c1; ++c) {
      double dmax = -1e300;
      for (const auto& l : lines) dmax = std::max(dmax, l.x() * c + l.y() * r + l.z());
      double cov;
      if (dmax <= -0.7072) cov = 1.0;
      else if (dmax >= 0.7072) continue;
      else cov = coverageFromLines(lines, c, r);
      if (cov <= 0.0) continue;
      double value = level;
      if (rod) {
        const double d0 = -(el[0].x() * c + el[0].y() * r + el[0].z());
        const double d1 = -(el[1].x() * c + el[1].y() * r + el[1].z());
        const double w = d0 + d1;
        const double s = w > 0.0 ? std::clamp((d0 - d1) / w, -1.0, 1.0) : 0.0;
        const double phi = std::asin(s);
        value = rod->albedo * (0.55 + 0.45 * std::max(0.0, std::cos(phi - light)));
      }
      row[c] = static_cast<float>((1.0 - cov) * row[c] + cov * value);
    }
  }
}

cv::Mat SceneRenderer::finish(cv::Mat& canvas) {
  if (distort_) {
    cv::Mat image;
    cv::remap(canvas, image, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              cv::Scalar(settings_.background_level));
    canvas = image;
  }
  if (settings_.blur_sigma_px > 0.0) cv::GaussianBlur(canvas, canvas, cv::Size(), settings_.blur_sigma_px);
  if (settings_.gain != 1.0 || settings_.offset != 0.0) canvas = canvas * settings_.gain + settings_.offset;
  if (settings_.noise_std > 0.0) {
    cv::Mat noise(canvas.size(), CV_32F);
    cv::RNG cvrng(rng_());
    cvrng.fill(noise, cv::RNG::NORMAL, 0.0, settings_.noise_std);
    canvas += noise;
  }
  cv::Mat out;
  canvas.convertTo(out, CV_8U);  // rounds and saturates
  return out;
}

cv::Mat SceneRenderer::renderRods(const std::vector<RodSilhouette>& rods) {
  cv::Mat canvas = background_.clone();
  std::vector<const RodSilhouette*> order;
  for (const auto& r : rods) order.push_back(&r);
  std::sort(order.begin(), order.end(), [](auto* a, auto* b) { return a->depth > b->depth; });
  for (const RodSilhouette* r : order) {
    if (!distort_) {
      drawPolygon(canvas, rodPolygon(*r), r->albedo, r);
      continue;
    }
    // Ideal pixels -> canvas pixels: lines a u + b v + c = 0 become c - a ox - b oy.
    RodSilhouette shifted = *r;
    for (Vector3d& l : shifted.line) l.z() -= l.x() * offset_.x() + l.y() * offset_.y();
    shifted.a_px += offset_;
    shifted.b_px += offset_;
    drawPolygon(canvas, rodPolygon(shifted), shifted.albedo, &shifted);
  }
  return finish(canvas);
}

cv::Mat SceneRenderer::renderScene(const std::vector<FlatPolygon>& polygons, const std::vector<RodSilhouette>& rods) {
  checkPolygons(polygons);
  struct Shape {
    double depth;
    const FlatPolygon* polygon;
    const RodSilhouette* rod;
  };
  std::vector<Shape> order;
  for (const auto& p : polygons) order.push_back({p.depth, &p, nullptr});
  for (const auto& r : rods) order.push_back({r.depth, nullptr, &r});
  std::stable_sort(order.begin(), order.end(), [](const Shape& a, const Shape& b) { return a.depth > b.depth; });
  cv::Mat canvas = background_.clone();
  for (const Shape& s : order) {
    if (s.polygon) {
      std::vector<Vector2d> v = s.polygon->vertices;
      if (distort_)
        for (Vector2d& x : v) x += offset_;
      drawPolygon(canvas, v, s.polygon->level, nullptr);
      continue;
    }
    RodSilhouette r = *s.rod;
    if (distort_) {
      for (Vector3d& l : r.line) l.z() -= l.x() * offset_.x() + l.y() * offset_.y();
      r.a_px += offset_;
      r.b_px += offset_;
    }
    drawPolygon(canvas, rodPolygon(r), r.albedo, &r);
  }
  return finish(canvas);
}

void SceneRenderer::checkPolygons(const std::vector<FlatPolygon>& polygons) {
  for (std::size_t k = 0; k < polygons.size(); ++k) {
    const std::size_t n = polygons[k].vertices.size();
    if (n < 3 || n > static_cast<std::size_t>(kMaxPolygonVertices))
      throw InvalidArgument("renderPolygons: polygon " + std::to_string(k) + " has " + std::to_string(n) +
                            " vertices (3 to " + std::to_string(kMaxPolygonVertices) + ")");
    for (const Vector2d& v : polygons[k].vertices)
      if (!v.allFinite()) throw InvalidArgument("renderPolygons: polygon " + std::to_string(k) + " has a non-finite vertex");
  }
}

cv::Mat SceneRenderer::renderPolygons(const std::vector<FlatPolygon>& polygons) {
  for (std::size_t k = 0; k < polygons.size(); ++k) {
    const std::size_t n = polygons[k].vertices.size();
    if (n < 3 || n > static_cast<std::size_t>(kMaxPolygonVertices))
      throw InvalidArgument("renderPolygons: polygon " + std::to_string(k) + " has " + std::to_string(n) +
                            " vertices (3 to " + std::to_string(kMaxPolygonVertices) + ")");
    for (const Vector2d& v : polygons[k].vertices)
      if (!v.allFinite()) throw InvalidArgument("renderPolygons: polygon " + std::to_string(k) + " has a non-finite vertex");
  }
  cv::Mat canvas = background_.clone();
  std::vector<const FlatPolygon*> order;
  for (const auto& p : polygons) order.push_back(&p);
  std::stable_sort(order.begin(), order.end(), [](auto* a, auto* b) { return a->depth > b->depth; });
  for (const FlatPolygon* p : order) {
    if (!distort_) {
      drawPolygon(canvas, p->vertices, p->level, nullptr);
      continue;
    }
    std::vector<Vector2d> shifted = p->vertices;
    for (Vector2d& v : shifted) v += offset_;
    drawPolygon(canvas, shifted, p->level, nullptr);
  }
  return finish(canvas);
}

}  // namespace vservo
