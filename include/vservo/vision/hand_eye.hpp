// vservo/vision/hand_eye.hpp - hand-eye calibration of an eye-in-hand camera (the arm's eMc)
// from flange poses and target poses, with OpenCV's calibrateHandEye (its five methods).
//
// Frames: base b, flange (end effector) e, camera c, calibration target o. Inputs, one pair per
// station of the arm: bMe_i (the flange in the base, from the arm's forward kinematics) and
// cMo_i (the target in the camera, e.g. from PnP on a calibration pattern or an AprilTag).
// Unknown: eMc (the camera in the flange). The target is fixed in the base: bMo = bMe_i eMc cMo_i
// for every i. Units: metres, radians.
//
// Residuals: each station's estimate of the fixed target, bMo_i = bMe_i eMc cMo_i, against their
// mean (chordal mean of the rotations, mean of the translations): the RMS and largest rotation
// (deg) and translation (m) deviations. They are zero for exact data and grow with the noise of
// the poses and with an eMc error.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "vservo/core/types.hpp"

namespace vservo {

enum class HandEyeMethod { Tsai, Park, Horaud, Andreff, Daniilidis };

constexpr std::string_view toString(HandEyeMethod m) {
  switch (m) {
    case HandEyeMethod::Tsai: return "tsai";
    case HandEyeMethod::Park: return "park";
    case HandEyeMethod::Horaud: return "horaud";
    case HandEyeMethod::Andreff: return "andreff";
    case HandEyeMethod::Daniilidis: return "daniilidis";
  }
  return "tsai";
}

struct HandEyeResult {
  Pose eMc = Pose::Identity();
  Pose bMo = Pose::Identity();  ///< the mean of the stations' estimates of the target
  double rotation_rms_deg = 0.0, rotation_max_deg = 0.0;
  double translation_rms_m = 0.0, translation_max_m = 0.0;
  std::vector<double> rotation_deg, translation_m;  ///< per station
};

/// Throws InvalidArgument with fewer than 3 stations, different counts, a non-finite or
/// non-rigid pose (naming its index), or stations whose flange rotations leave eMc undetermined
/// (all about one axis).
HandEyeResult calibrateHandEye(const std::vector<Pose>& bMe, const std::vector<Pose>& cMo, HandEyeMethod method);

/// The residuals of a given eMc on the stations (as in HandEyeResult).
HandEyeResult handEyeResiduals(const std::vector<Pose>& bMe, const std::vector<Pose>& cMo, const Pose& eMc);

}  // namespace vservo
