#include "vservo/vision/edge_tracker.hpp"
#include "vservo/core/units.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

namespace vservo {

namespace {

/// Bilinear interpolation of a one-channel image of pixel type T (8-bit or float: the same value
/// either way, the arithmetic is in double). NaN outside the image.
template <typename T>
inline double bilinear(const cv::Mat& img, double u, double v) {
  const int c = static_cast<int>(std::floor(u)), r = static_cast<int>(std::floor(v));
  if (c < 0 || r < 0 || c + 1 >= img.cols || r + 1 >= img.rows) return kNaN;
  const double fu = u - c, fv = v - r;
  const T* p0 = img.ptr<T>(r) + c;
  const T* p1 = p0 + img.step1();
  return (1 - fv) * ((1 - fu) * p0[0] + fu * p0[1]) + fv * ((1 - fu) * p1[0] + fu * p1[1]);
}

/// The image's intensity at a point of the tracker's frame: the image pixel itself, or with a
/// lens the image at the distorted position of an ideal pixel (NaN outside or beyond the fold).
template <typename T>
inline double sample(const EdgeImage& image, const Vector2d& q) {
  if (!image.lens) return bilinear<T>(image.gray, q.x(), q.y());
  const Vector2d p = image.lens->toImage(q);
  if (!p.allFinite()) return kNaN;
  return bilinear<T>(image.gray, p.x(), p.y());
}

/// The along-line interval [t0, t1] of the line o + t d inside the box [lo, hi] shrunk by `margin`.
bool lineInBox(const Vector2d& o, const Vector2d& d, const double box_lo[2], const double box_hi[2], double margin,
               double& t0, double& t1) {
  t0 = -1e300;
  t1 = 1e300;
  const double lo[2] = {box_lo[0] + margin, box_lo[1] + margin}, hi[2] = {box_hi[0] - margin, box_hi[1] - margin};
  for (int k = 0; k < 2; ++k) {
    if (std::abs(d(k)) < 1e-12) {
      if (o(k) < lo[k] || o(k) > hi[k]) return false;
      continue;
    }
    double a = (lo[k] - o(k)) / d(k), b = (hi[k] - o(k)) / d(k);
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 < t1;
}

/// The same for the tracker's frame of `image`: the image (pixel centres 0 .. w - 1), or with a
/// lens the ideal bounds of the image.
bool lineInImage(const Vector2d& o, const Vector2d& d, const EdgeImage& image, double margin, double& t0,
                 double& t1) {
  if (!image.lens) {
    const double lo[2] = {0.0, 0.0}, hi[2] = {image.gray.cols - 1.0, image.gray.rows - 1.0};
    return lineInBox(o, d, lo, hi, margin, t0, t1);
  }
  const Eigen::AlignedBox2d& b = image.lens->idealBounds();
  const double lo[2] = {b.min().x(), b.min().y()}, hi[2] = {b.max().x(), b.max().y()};
  return lineInBox(o, d, lo, hi, margin, t0, t1);
}

/// The median (the upper one of an even count) of v, reordering v.
double medianInPlace(std::vector<double>& v) {
  if (v.empty()) return 0.0;
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

/// Scratch vectors of the tracking step, one set per thread: they keep their capacity, so that a
/// tracking step allocates nothing once they have grown to the longest edge seen.
struct TrackScratch {
  std::vector<Vector2d> points;
  std::vector<double> signs, weights, residuals, abs_residuals;
};
TrackScratch& scratch() {
  thread_local TrackScratch s;
  return s;
}

/// The standard normal distribution function Phi(z) from e = exp(-z^2 / 2), which the caller has
/// computed for the density: W. J. Cody's rational Chebyshev approximations of erf (|z| / sqrt 2
/// <= 0.46875) and of exp(x^2) erfc(x) (up to 4, and beyond) (W. J. Cody, "Rational Chebyshev
/// approximations for the error function", Math. Comp. 23 (107), 631-637, 1969; the coefficients
/// of his CALERF). Against 0.5 erfc(-z / sqrt 2) of the C library: absolute error below 3e-16,
/// relative below 4e-14 for |z| <= 12 (checked on a 1e-4 grid). One exp per sample instead of
/// the exp and the erfc (which takes up to two more exps inside the C library).
inline double normalCdfFromGaussian(double z, double e) {
  const double y = std::abs(z) * 0.7071067811865476;  // erfc's argument
  if (y <= 0.46875) {
    const double s = y * y;
    double num = 1.85777706184603153e-1 * s, den = s;
    num = (num + 3.16112374387056560e00) * s, den = (den + 2.36012909523441209e01) * s;
    num = (num + 1.13864154151050156e02) * s, den = (den + 2.44024637934444173e02) * s;
    num = (num + 3.77485237685302021e02) * s, den = (den + 1.28261652607737228e03) * s;
    const double erf = y * (num + 3.20937758913846947e03) / (den + 2.84423683343917062e03);
    return z >= 0.0 ? 0.5 + 0.5 * erf : 0.5 - 0.5 * erf;
  }
  double r;  // exp(y^2) erfc(y)
  if (y <= 4.0) {
    double num = 2.15311535474403846e-8 * y, den = y;
    num = (num + 5.64188496988670089e-1) * y, den = (den + 1.57449261107098347e01) * y;
    num = (num + 8.88314979438837594e00) * y, den = (den + 1.17693950891312499e02) * y;
    num = (num + 6.61191906371416295e01) * y, den = (den + 5.37181101862009858e02) * y;
    num = (num + 2.98635138197400131e02) * y, den = (den + 1.62138957456669019e03) * y;
    num = (num + 8.81952221241769090e02) * y, den = (den + 3.29079923573345963e03) * y;
    num = (num + 1.71204761263407058e03) * y, den = (den + 4.36261909014324716e03) * y;
    num = (num + 2.05107837782607147e03) * y, den = (den + 3.43936767414372164e03) * y;
    r = (num + 1.23033935479799725e03) / (den + 1.23033935480374942e03);
  } else {
    const double s = 1.0 / (y * y);
    double num = 1.63153871373020978e-2 * s, den = s;
    num = (num + 3.05326634961232344e-1) * s, den = (den + 2.56852019228982242e00) * s;
    num = (num + 3.60344899949804439e-1) * s, den = (den + 1.87295284992346047e00) * s;
    num = (num + 1.25781726111229246e-1) * s, den = (den + 5.27905102951428412e-1) * s;
    num = (num + 1.60837851487422766e-2) * s, den = (den + 6.05183413124413191e-2) * s;
    r = s * (num + 6.58749161529837803e-4) / (den + 2.33520497626869185e-3);
    r = (5.6418958354775628695e-1 - r) / y;  // 1 / sqrt(pi) - ...
  }
  const double tail = 0.5 * e * r;  // Phi(-|z|) = erfc(y) / 2
  return z >= 0.0 ? 1.0 - tail : tail;
}

/// Refines an edge position by fitting the intensity profile I(t) along the normal (t outward,
/// the object inside at t < t0) with a blurred step plus a blurred one-sided ramp inside:
///   I(t) = a + c Phi(z) + b sigma R(z),  z = (t0 - t) / sigma,  R(z) = z Phi(z) + phi(z),
/// so that an intensity slope inside the object (a shaded cylinder's limb) does not drag the
/// estimate inwards as the gradient maximum does. Gauss-Newton on (a, c, b, t0, sigma).
bool fitEdgeProfile(const double* t, const double* I, int n, double& t0) {
  constexpr double kInvSqrt2Pi = 0.3989422804014327;
  double p[5];  // a, c, b, t0, sigma
  // Initial guess: outside level from the outermost samples, inside from the innermost.
  p[0] = I[n - 1];
  p[1] = I[0] - I[n - 1];
  p[2] = 0.0;
  p[3] = t0;
  p[4] = 1.0;
  for (int it = 0; it < 6; ++it) {
    // Normal equations accumulated by hand, lower triangle only (the Cholesky below reads no
    // other): the same arithmetic as JtJ += J J^T, without an outer-product temporary per sample.
    double A[5][5] = {}, g[5] = {};
    const double sg = p[4], inv_sg = 1.0 / sg;
    for (int k = 0; k < n; ++k) {
      const double z = (p[3] - t[k]) * inv_sg;
      const double gauss = std::exp(-0.5 * z * z);
      const double ph = kInvSqrt2Pi * gauss;
      const double Ph = normalCdfFromGaussian(z, gauss);
      const double Rz = z * Ph + ph;
      const double model = p[0] + p[1] * Ph + p[2] * sg * Rz;
      // dmodel/dz = c phi + b sigma Phi ; dz/dt0 = 1/sigma ; dz/dsigma = -z/sigma
      const double dz = p[1] * ph + p[2] * sg * Ph;
      const double dz_sg = dz * inv_sg;
      const double J[5] = {1.0, Ph, sg * Rz, dz_sg, p[2] * Rz - z * dz_sg};
      const double r = I[k] - model;
      for (int i = 0; i < 5; ++i) {
        for (int j = 0; j <= i; ++j) A[i][j] += J[i] * J[j];
        g[i] += J[i] * r;
      }
    }
    // (J^T J (1 + 1e-6 on the diagonal)) step = J^T r by a Cholesky factorisation written out
    // for the fixed 5x5 (3 times cheaper than Eigen's pivoting LDLT, which it replaced: the same
    // step to rounding). A matrix that is not positive definite is a failed fit.
    for (int i = 0; i < 5; ++i) A[i][i] *= 1.0 + 1e-6;
    double C[5][5], inv_d[5], y[5], step[5];
    for (int j = 0; j < 5; ++j) {
      double d = A[j][j];
      for (int k = 0; k < j; ++k) d -= C[j][k] * C[j][k];
      if (!(d > 0.0)) return false;
      C[j][j] = std::sqrt(d);
      inv_d[j] = 1.0 / C[j][j];
      for (int i = j + 1; i < 5; ++i) {
        double v = A[i][j];
        for (int k = 0; k < j; ++k) v -= C[i][k] * C[j][k];
        C[i][j] = v * inv_d[j];
      }
    }
    for (int i = 0; i < 5; ++i) {
      double v = g[i];
      for (int k = 0; k < i; ++k) v -= C[i][k] * y[k];
      y[i] = v * inv_d[i];
    }
    for (int i = 4; i >= 0; --i) {
      double v = y[i];
      for (int k = i + 1; k < 5; ++k) v -= C[k][i] * step[k];
      step[i] = v * inv_d[i];
    }
    for (int i = 0; i < 5; ++i)
      if (!std::isfinite(step[i])) return false;
    for (int i = 0; i < 5; ++i) p[i] += step[i];
    p[4] = std::clamp(p[4], 0.3, 4.0);
    if (std::abs(step[3]) < 1e-3) break;
  }
  if (!std::isfinite(p[3]) || std::abs(p[3] - t0) > 1.5) return false;
  t0 = p[3];
  return true;
}

/// Searches along the normal n at p for the gradient extremum of the given polarity (0: either)
/// within +-range; writes the sub-pixel edge point and the gradient sign.
template <typename T>
bool searchNormal(const EdgeImage& img, const Vector2d& p, const Vector2d& n, double range, double polarity,
                  double min_gradient, Vector2d& edge, double& sign, bool fit_profile = false) {
  // The search samples every h_img = 0.5 IMAGE pixels along the normal; range, gradients and the
  // profile fit are in image pixels. With a lens the normal is in ideal pixels: one image pixel
  // along it is 1 / scale ideal pixels (scale: the lens' local stretch along n), so that the
  // profile seen by the search and the fit is the one an undistorted camera would give.
  constexpr double h_img = 0.5;
  double scale = 1.0;
  if (img.lens) {
    const Vector2d a = img.lens->toImage(p - 0.5 * n), b = img.lens->toImage(p + 0.5 * n);
    scale = (b - a).norm();
    if (!(scale > 1e-3)) return false;
  }
  const double h = h_img / scale;  // the step in the tracker's frame
  constexpr int kMax = 64;
  const int K = std::min(kMax - 2, static_cast<int>(std::ceil(range / h_img)) + 2);
  double I[2 * kMax + 1], g[2 * kMax + 1];
  for (int k = -K; k <= K; ++k) {
    const Vector2d q = p + (k * h) * n;
    I[k + K] = sample<T>(img, q);
    if (!std::isfinite(I[k + K])) return false;
  }
  for (int k = 1; k < 2 * K; ++k) g[k] = (I[k + 1] - I[k - 1]) / (2 * h_img);
  const int kr = static_cast<int>(std::floor(range / h_img));
  int best = -1;
  double best_val = min_gradient;
  for (int k = K - kr; k <= K + kr; ++k) {
    const double v = polarity != 0.0 ? polarity * g[k] : std::abs(g[k]);
    if (v > best_val) best_val = v, best = k;
  }
  if (best < 2 || best >= 2 * K - 1) return false;
  const double gm = g[best - 1], g0 = g[best], gp = g[best + 1];
  const double den = gm - 2 * g0 + gp;
  const double delta = den != 0.0 ? std::clamp(0.5 * (gm - gp) / den, -0.5, 0.5) : 0.0;
  double tpk = (best - K + delta) * h_img;
  sign = g0 >= 0.0 ? 1.0 : -1.0;
  if (fit_profile) {
    // Samples within +-2.5 px of the peak; t measured outward (the object is at negative t).
    double ts[16], Is[16];
    int m = 0;
    for (int k = best - 5; k <= best + 5; ++k) {
      if (k < 0 || k > 2 * K) continue;
      ts[m] = (k - K) * h_img;
      Is[m] = I[k];
      ++m;
    }
    double t_fit = tpk;
    if (m >= 8 && fitEdgeProfile(ts, Is, m, t_fit)) tpk = t_fit;
  }
  edge = p + (tpk / scale) * n;
  return true;
}

}  // namespace

std::string MovingEdgeSettings::validate() const {
  if (!(sample_step_px > 0.0)) return "sample_step_px: must be > 0";
  if (!(search_range_px > 0.0)) return "search_range_px: must be > 0";
  if (!(end_margin_px >= 0.0)) return "end_margin_px: must be >= 0";
  if (!(min_gradient > 0.0)) return "min_gradient: must be > 0";
  if (min_points < 3) return "min_points: must be >= 3";
  if (!(tukey_c > 0.0)) return "tukey_c: must be > 0";
  if (irls_iterations < 0) return "irls_iterations: must be >= 0";
  return {};
}

EdgeImage::EdgeImage(const cv::Mat& image, const ImageLens* image_lens) {
  // 8-bit and float images are read in place (no copy per frame); other depths are converted.
  if (image.type() == CV_32F || image.type() == CV_8U) gray = image;
  else image.convertTo(gray, CV_32F);
  if (image_lens && !image_lens->identity()) lens = image_lens;
}

bool fitLineRobust(const std::vector<Vector2d>& pts, const MovingEdgeSettings& s, Vector3d& line,
                   std::vector<double>& w, double& rms, double& angle_std, double& offset_std) {
  const std::size_t n = pts.size();
  w.assign(n, 1.0);
  if (n < static_cast<std::size_t>(s.min_points)) return false;
  Vector2d nrm = Vector2d::Zero();
  double c = 0.0;
  TrackScratch& scr = scratch();
  std::vector<double>& res = scr.residuals;
  std::vector<double>& absr = scr.abs_residuals;
  res.resize(n);
  absr.resize(n);
  for (int it = 0; it <= s.irls_iterations; ++it) {
    // Weighted total least squares: the normal is the smallest eigenvector of the scatter.
    double sw = 0.0;
    Vector2d mean = Vector2d::Zero();
    for (std::size_t i = 0; i < n; ++i) sw += w[i], mean += w[i] * pts[i];
    if (!(sw > 0.0)) return false;
    mean /= sw;
    Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      const Vector2d d = pts[i] - mean;
      S += w[i] * d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
    nrm = es.eigenvectors().col(0);
    c = -nrm.dot(mean);
    if (it == s.irls_iterations) break;
    for (std::size_t i = 0; i < n; ++i) res[i] = nrm.dot(pts[i]) + c;
    for (std::size_t i = 0; i < n; ++i) absr[i] = std::abs(res[i]);
    const double scale = std::max(1.4826 * medianInPlace(absr), 0.02);
    const double cut = s.tukey_c * scale;
    for (std::size_t i = 0; i < n; ++i) {
      const double u = res[i] / cut;
      w[i] = std::abs(u) < 1.0 ? (1 - u * u) * (1 - u * u) : 0.0;
    }
  }
  // Uncertainty from the weighted residuals and the spread of the points along the line.
  const Vector2d dir(-nrm.y(), nrm.x());
  double sw = 0.0, swr2 = 0.0, st = 0.0;
  int used = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (w[i] <= 0.0) continue;
    const double r = nrm.dot(pts[i]) + c;
    sw += w[i], swr2 += w[i] * r * r, st += w[i] * dir.dot(pts[i]);
    ++used;
  }
  if (used < s.min_points) return false;
  const double tm = st / sw;
  double stt = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (w[i] > 0.0) {
      const double dt = dir.dot(pts[i]) - tm;
      stt += w[i] * dt * dt;
    }
  const double var = swr2 / std::max(sw - 2.0, 1.0);
  rms = std::sqrt(swr2 / sw);
  angle_std = stt > 0.0 ? std::sqrt(var / stt) : kInf;
  offset_std = std::sqrt(var / sw);
  line = Vector3d(nrm.x(), nrm.y(), c);
  return true;
}

namespace {

/// trackEdge on an image of pixel type T: true when the edge is found (out.status Ok).
template <typename T>
bool trackEdgeIn(const EdgeImage& image, const TrackedEdge& predicted, const MovingEdgeSettings& s,
                 TrackedEdge& out) {
  out = predicted;
  out.status = EdgeStatus::Lost;
  out.inliers = 0;
  Vector2d n = predicted.line.head<2>();
  const double nn = n.norm();
  if (!(nn > 0.0) || !predicted.line.allFinite()) return false;
  n /= nn;
  const double c = predicted.line.z() / nn;
  const Vector2d d(-n.y(), n.x());
  const Vector2d o = -c * n;
  double ta = d.dot(predicted.p0), tb = d.dot(predicted.p1);
  if (ta > tb) std::swap(ta, tb);
  double ti0, ti1;
  if (!lineInImage(o, d, image, s.search_range_px + 3.0, ti0, ti1)) return false;
  const double t0 = std::max(ta + s.end_margin_px, ti0), t1 = std::min(tb - s.end_margin_px, ti1);
  if (!(t1 > t0)) return false;

  TrackScratch& scr = scratch();
  std::vector<Vector2d>& pts = scr.points;
  std::vector<double>& signs = scr.signs;
  std::vector<double>& w = scr.weights;
  pts.clear();
  signs.clear();
  for (double t = t0; t <= t1 + 1e-9; t += s.sample_step_px) {
    Vector2d e;
    double sg;
    if (searchNormal<T>(image, o + t * d, n, s.search_range_px, predicted.polarity, s.min_gradient, e, sg,
                        s.profile_fit)) {
      pts.push_back(e);
      signs.push_back(sg);
    }
  }
  Vector3d line;
  double rms, astd, ostd;
  if (!fitLineRobust(pts, s, line, w, rms, astd, ostd)) return false;
  // Keep the predicted orientation (object on the negative side).
  if (line.head<2>().dot(n) < 0.0) line = -line;
  const Vector2d nd(-line.y(), line.x());
  double tmin = 1e300, tmax = -1e300, pol = 0.0;
  int inl = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (w[i] <= 0.0) continue;
    const double t = nd.dot(pts[i]);
    tmin = std::min(tmin, t), tmax = std::max(tmax, t);
    pol += signs[i];
    ++inl;
  }
  const Vector2d on = -line.z() * line.head<2>();
  out.polarity = pol >= 0.0 ? 1.0 : -1.0;
  // Seek the extremities: follow the fitted line beyond the outermost inliers while edge points
  // keep being found on it (the object may have grown or moved along its length).
  double ti_lo, ti_hi;
  if (lineInImage(on, nd, image, 2.0, ti_lo, ti_hi)) {
    const Vector2d ln = line.head<2>();
    for (int dirn : {-1, 1}) {
      double& tend = dirn > 0 ? tmax : tmin;
      int misses = 0;
      for (int k = 1; k <= 200 && misses < 2; ++k) {
        const double t = tend + dirn * s.sample_step_px;
        if (t < ti_lo || t > ti_hi) break;
        Vector2d e;
        double sg;
        if (searchNormal<T>(image, on + t * nd, ln, 1.5, out.polarity, s.min_gradient, e, sg) &&
            std::abs(ln.dot(e) + line.z()) < 1.0) {
          tend = t;
          misses = 0;
        } else {
          tend = t;
          ++misses;
        }
      }
      tend -= dirn * misses * s.sample_step_px;  // back to the last point found
    }
  }
  out.line = line;
  out.p0 = on + (tmin - s.end_margin_px) * nd;
  out.p1 = on + (tmax + s.end_margin_px) * nd;
  out.inliers = inl;
  out.rms_px = rms;
  out.angle_std_rad = astd;
  out.offset_std_px = ostd;
  out.status = EdgeStatus::Ok;
  return true;
}

}  // namespace

EdgeStatus trackEdge(const EdgeImage& image, const TrackedEdge& predicted, const MovingEdgeSettings& s,
                     TrackedEdge& out) {
  const bool found = image.gray.depth() == CV_8U ? trackEdgeIn<unsigned char>(image, predicted, s, out)
                                                 : trackEdgeIn<float>(image, predicted, s, out);
  return found ? EdgeStatus::Ok : EdgeStatus::Lost;
}

std::vector<cv::Vec4f> detectSegments(const cv::Mat& image) {
  cv::Mat g8;
  if (image.type() == CV_8U) g8 = image;
  else image.convertTo(g8, CV_8U);
  std::vector<cv::Vec4f> segs;
  const cv::Ptr<cv::LineSegmentDetector> lsd = cv::createLineSegmentDetector(cv::LSD_REFINE_STD);
  lsd->detect(g8, segs);
  return segs;
}

void toIdealSegments(const ImageLens& lens, std::vector<cv::Vec4f>& segments) {
  if (lens.identity()) return;
  // A straight ideal edge is curved in the image: LSD's segments follow it with small chords.
  // Each segment is cut into pieces of at most 16 px whose ends are mapped; pieces beyond the
  // lens' trusted radius (near a fold, where the undistortion is ill-conditioned) are dropped.
  auto ideal = [&](const Vector2d& p, Vector2d& q) {
    q = lens.toIdeal(p);
    return q.allFinite();
  };
  std::vector<cv::Vec4f> out;
  out.reserve(segments.size() * 2);
  for (const cv::Vec4f& sg : segments) {
    const Vector2d a(sg[0], sg[1]), b(sg[2], sg[3]);
    const int pieces = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 16.0)));
    Vector2d prev;
    bool prev_ok = ideal(a, prev);
    for (int k = 1; k <= pieces; ++k) {
      Vector2d q;
      const bool ok = ideal(a + (b - a) * (static_cast<double>(k) / pieces), q);
      if (ok && prev_ok)
        out.emplace_back(static_cast<float>(prev.x()), static_cast<float>(prev.y()), static_cast<float>(q.x()),
                         static_cast<float>(q.y()));
      prev = q;
      prev_ok = ok;
    }
  }
  segments = std::move(out);
}

EdgeStatus initialiseEdge(const EdgeImage& image, const std::vector<cv::Vec4f>& segments,
                          const TrackedEdge& coarse, const MovingEdgeSettings& s, TrackedEdge& out) {
  out = coarse;
  out.status = EdgeStatus::Lost;
  Vector2d n = coarse.line.head<2>();
  const double nn = n.norm();
  if (!(nn > 0.0)) return EdgeStatus::Lost;
  n /= nn;
  const double c = coarse.line.z() / nn;
  const Vector2d d(-n.y(), n.x());
  double ta = d.dot(coarse.p0), tb = d.dot(coarse.p1);
  if (ta > tb) std::swap(ta, tb);
  const double max_angle = s.lsd_max_angle_deg * kRadPerDeg;
  // Endpoints of the agreeing segments, weighted by length (a total least-squares line).
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  Vector2d mean = Vector2d::Zero();
  double sw = 0.0, tmin = 1e300, tmax = -1e300;
  std::vector<std::pair<Vector2d, double>> ends;
  for (const auto& sg : segments) {
    const Vector2d a(sg[0], sg[1]), b(sg[2], sg[3]);
    const Vector2d v = b - a;
    const double len = v.norm();
    if (len < 5.0) continue;
    if (std::abs(v.normalized().dot(n)) > std::sin(max_angle)) continue;
    if (std::abs(n.dot(a) + c) > s.lsd_max_distance_px || std::abs(n.dot(b) + c) > s.lsd_max_distance_px) continue;
    const double sa = d.dot(a), sb = d.dot(b);
    if (std::max(sa, sb) < ta || std::min(sa, sb) > tb) continue;
    for (const Vector2d& p : {a, b}) {
      ends.emplace_back(p, len);
      mean += len * p;
      sw += len;
      tmin = std::min(tmin, d.dot(p)), tmax = std::max(tmax, d.dot(p));
    }
  }
  if (ends.size() < 2) return EdgeStatus::Lost;
  mean /= sw;
  for (const auto& [p, wgt] : ends) S += wgt * (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
  Vector2d ln = es.eigenvectors().col(0);
  if (ln.dot(n) < 0.0) ln = -ln;
  TrackedEdge seed = coarse;
  seed.line = Vector3d(ln.x(), ln.y(), -ln.dot(mean));
  const Vector2d ld(-ln.y(), ln.x());
  const Vector2d on = -seed.line.z() * ln;
  const double lo = std::max(tmin, ta), hi = std::min(tmax, tb);
  seed.p0 = on + (std::min(lo, hi) - s.end_margin_px) * ld;
  seed.p1 = on + (std::max(lo, hi) + s.end_margin_px) * ld;
  seed.polarity = 0.0;  // measure it
  TrackedEdge first;
  if (trackEdge(image, seed, s, first) != EdgeStatus::Ok) return EdgeStatus::Lost;
  first.p0 = seed.p0;
  first.p1 = seed.p1;
  if (!image.lens) return trackEdge(image, first, s, out);
  // Through a lens the segments' ends are a poorer seed far from the axis (the LSD chords of a
  // curved image edge), and the second pass still misses outer edge points; a third pass from
  // the refined line brings them in, so that an initialised edge is measured as a tracked one
  // (the edge points' residual bias scales with the lens' stretch, so the fitted direction
  // depends on the extent: a teaching image must be measured as the tracking will be).
  TrackedEdge second;
  if (trackEdge(image, first, s, second) != EdgeStatus::Ok) return EdgeStatus::Lost;
  return trackEdge(image, second, s, out);
}

}  // namespace vservo
