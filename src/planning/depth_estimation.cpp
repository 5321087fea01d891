#include "vservo/planning/depth_estimation.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "vservo/core/error.hpp"

namespace vservo {

DepthEstimate estimateDepthFromLateralMotion(const Points4& before, const Points4& after,
                                             double b, double max_depth) {
  if (!std::isfinite(b) || b == 0.0)
    throw InvalidArgument("baseline b: must be a finite non-zero translation along x (m)");
  if (!std::isfinite(max_depth) || max_depth <= 0.0)
    throw InvalidArgument("max_depth: must be a finite number > 0 (m)");
  DepthEstimate out;
  if (!before.allFinite() || !after.allFinite()) {
    out.status = DepthEstimateStatus::NotFinite;
    return out;
  }
  Vector4d Z;
  double dmin = 0.0, dmax = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double disparity = before(0, i) - after(0, i);
    dmin = i == 0 ? disparity : std::min(dmin, disparity);
    dmax = i == 0 ? disparity : std::max(dmax, disparity);
    Z(i) = b / disparity;
    if (!std::isfinite(Z(i)) || Z(i) <= 0.0 || Z(i) > max_depth) {
      out.status = DepthEstimateStatus::DepthOutOfRange;
      return out;
    }
  }
  out.status = DepthEstimateStatus::Ok;
  out.Z = Z;
  out.mean_Z = Z.mean();
  out.disparity_spread = dmax - dmin;
  return out;
}

std::string DepthNoiseStudy::validate() const {
  if (!std::isfinite(depth_m) || depth_m <= 0.0) return "depth_m: must be > 0";
  if (!std::isfinite(side_m) || side_m <= 0.0) return "side_m: must be > 0";
  if (!std::isfinite(baseline_m) || baseline_m == 0.0) return "baseline_m: must be non-zero";
  if (!std::isfinite(pixel_sigma) || pixel_sigma < 0.0) return "pixel_sigma: must be >= 0";
  if (!std::isfinite(focal_px) || focal_px <= 0.0) return "focal_px: must be > 0";
  if (trials < 1) return "trials: must be >= 1";
  return {};
}

DepthNoiseStats depthNoiseStatistics(const DepthNoiseStudy& st) {
  if (const std::string why = st.validate(); !why.empty())
    throw InvalidArgument("DepthNoiseStudy: " + why);
  const double h = 0.5 * st.side_m;
  Points3x4 cP;
  cP << -h, h, h, -h,  //
      -h, -h, h, h,    //
      st.depth_m, st.depth_m, st.depth_m, st.depth_m;
  Points3x4 cP_after = cP;
  cP_after.row(0).array() -= st.baseline_m;
  const Points4 s_before = projectPoints(cP), s_after = projectPoints(cP_after);
  const double sigma_n = st.pixel_sigma / st.focal_px;  // noise in normalised units

  std::mt19937_64 rng(st.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  DepthNoiseStats out;
  out.trials = st.trials;
  double sum = 0.0, sum2 = 0.0, sum_mean = 0.0, sum_mean2 = 0.0;
  long n = 0, n_ok = 0;
  for (int k = 0; k < st.trials; ++k) {
    Points4 b = s_before, a = s_after;
    for (int i = 0; i < 4; ++i)
      for (int r = 0; r < 2; ++r) {
        b(r, i) += sigma_n * noise(rng);
        a(r, i) += sigma_n * noise(rng);
      }
    const DepthEstimate est = estimateDepthFromLateralMotion(b, a, st.baseline_m, 1e6);
    if (est.status != DepthEstimateStatus::Ok) {
      ++out.failures;
      continue;
    }
    for (int i = 0; i < 4; ++i) {
      const double e = est.Z(i) - st.depth_m;
      sum += e;
      sum2 += e * e;
      out.max_abs_error_m = std::max(out.max_abs_error_m, std::abs(e));
      ++n;
    }
    const double em = est.mean_Z - st.depth_m;
    sum_mean += em;
    sum_mean2 += em * em;
    ++n_ok;
  }
  if (n > 0) {
    out.mean_error_m = sum / n;
    out.rms_error_m = std::sqrt(sum2 / n);
    out.std_error_m = std::sqrt(std::max(0.0, sum2 / n - out.mean_error_m * out.mean_error_m));
    const double mm = sum_mean / n_ok;
    out.mean_depth_std_m = std::sqrt(std::max(0.0, sum_mean2 / n_ok - mm * mm));
  }
  out.predicted_std_m = std::sqrt(2.0) * st.pixel_sigma * st.depth_m * st.depth_m /
                        (st.focal_px * std::abs(st.baseline_m));
  return out;
}

}  // namespace vservo
