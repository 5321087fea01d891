// vservo/planning/depth_estimation.hpp - initial depth from two images taken before and after a
// known lateral camera translation (Keshmiri & Xie eqs 16-17, "motion stereo").
//
// Frames and units: camera frame c (x right, y down, z optical axis). The camera translates by b
// metres along its own x axis without rotating (c_after = c_before * Trans(b, 0, 0)). A point at
// (X, Y, Z) in c_before is at (X - b, Y, Z) in c_after, so in normalised coordinates
//   x_after = x_before - b / Z   =>   Z = b / (x_before - x_after)          (eq 17)
// with x_before playing the paper's x_l and x_after its x_r. b may be negative (a move along -x);
// the disparity then changes sign and Z stays positive. A pure x translation leaves every depth
// unchanged, so the estimate holds for both images. Depth afterwards: for a translation-only
// motion Z_dot = -v_z (the paper's eq 16 prints the opposite sign); in general
// Z_dot = -v_z + Z (x w_y - y w_x). The planner does not propagate depths: it moves the 3D points
// (backProject) exactly.
#pragma once

#include <string_view>

#include <cstdint>
#include <string>

#include "vservo/features/six_features.hpp"

namespace vservo {

enum class DepthEstimateStatus {
  Ok,
  NotFinite,             ///< a NaN / Inf in the images
  DepthOutOfRange,       ///< a disparity of the wrong sign or too small: Z <= 0 or Z > max_depth
};

/// "ok", "not_finite", "depth_out_of_range".
constexpr std::string_view toString(DepthEstimateStatus s) {
  switch (s) {
    case DepthEstimateStatus::Ok: return "ok";
    case DepthEstimateStatus::NotFinite: return "not_finite";
    case DepthEstimateStatus::DepthOutOfRange: return "depth_out_of_range";
  }
  return "not_finite";
}

struct DepthEstimate {
  DepthEstimateStatus status = DepthEstimateStatus::NotFinite;
  Vector4d Z = Vector4d::Zero();  ///< per-point depth, metres (zero unless status is Ok)
  double mean_Z = 0.0;            ///< mean of the four depths, metres
  double disparity_spread = 0.0;  ///< max - min of x_before - x_after (normalised): 0 for a
                                  ///< fronto-parallel target, grows with its tilt
};

/// Z_i = b / (x_before_i - x_after_i) for the four points (normalised coordinates), b in metres.
/// Throws InvalidArgument if b is zero or not finite or max_depth is not > 0 (setup input);
/// image problems are a status, never an exception. DepthEstimate::status:
///   Ok               every Z_i in (0, max_depth]
///   NotFinite        a NaN or Inf in `before` or `after`
///   DepthOutOfRange  a disparity of the wrong sign, zero or too small: some Z_i <= 0, > max_depth
///                    or not finite (Z and mean_Z are then zero)
DepthEstimate estimateDepthFromLateralMotion(const Points4& before, const Points4& after,
                                             double b, double max_depth = 100.0);

/// Monte-Carlo study of the estimate under pixel noise: a square target of side `side_m`,
/// parallel to the image plane, centred on the optical axis at depth `depth_m`; the camera takes
/// one image, moves by `baseline_m` along x and takes another; i.i.d. Gaussian noise of
/// `pixel_sigma` px (std) is added to every measured pixel coordinate of both images.
struct DepthNoiseStudy {
  double depth_m = 0.4;
  double side_m = 0.04;
  double baseline_m = 0.05;
  double pixel_sigma = 0.5;  ///< px
  double focal_px = 440.0;   ///< fx (the x focal length is the one that matters)
  int trials = 20000;
  std::uint64_t seed = 1;
  std::string validate() const;
};

struct DepthNoiseStats {
  int trials = 0;
  int failures = 0;               ///< trials whose estimate was not Ok (counted, not averaged)
  double mean_error_m = 0.0;      ///< mean of (Z_est - Z_true) over all points of Ok trials
  double std_error_m = 0.0;       ///< standard deviation of the per-point error
  double rms_error_m = 0.0;
  double max_abs_error_m = 0.0;
  double mean_depth_std_m = 0.0;  ///< std of the 4-point mean depth's error
  /// First-order prediction of std_error_m: sqrt(2) sigma_px Z^2 / (f_px b).
  double predicted_std_m = 0.0;
};

/// Runs the study (deterministic for a given seed with this standard library). Throws
/// InvalidArgument on bad study parameters.
DepthNoiseStats depthNoiseStatistics(const DepthNoiseStudy& study);

}  // namespace vservo
