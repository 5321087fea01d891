// Synthetic hand-eye stations with a known eMc (tests/test_calibration.cpp and
// tools/hand_eye/hand_eye_curves.cpp): the flange around a nominal pose above a fixed target,
// rotated up to +-30 deg about random axes and moved up to +-10 cm; the target seen from each
// station, its pose perturbed by Gaussian rotation (random axis, angle ~ N(0, rot_deg)) and
// translation (each axis ~ N(0, trans_m)) noise, as PnP on a real pattern would be.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

namespace vservo::synthetic {

struct Stations {
  std::vector<Pose> bMe, cMo;
};

inline Pose trueEmc() {
  // The planning scenarios' camera 6 cm in front of the flange, turned a little (a real mount).
  return poseFromTranslationRotationVector(Vector3d(0.012, -0.008, 0.06), Vector3d(0.03, -0.05, 0.4));
}
inline Pose trueBmo() { return poseFromTranslationRotationVector(Vector3d(0.45, 0.05, 0.02), Vector3d(kPi, 0.0, 0.0)); }

inline Stations makeStations(int n, double rot_deg, double trans_m, unsigned long seed, const Pose& eMc = trueEmc(),
                             const Pose& bMo = trueBmo()) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  // Nominal flange: 40 cm above the target, camera looking down at it.
  const Pose bMe0 = bMo * poseFromTranslationRotationVector(Vector3d(0.0, 0.0, -0.4), Vector3d::Zero()) * eMc.inverse();
  Stations s;
  // Every draw in its own statement: the order in which a function's arguments are evaluated is
  // unspecified (GCC right to left, clang left to right), and the sets must be the same for both
  // compilers. This is GCC's order, in which the documented curves were made.
  auto draw3 = [&](auto& dist) {
    const double z = dist(rng), y = dist(rng), x = dist(rng);
    return Vector3d(x, y, z);
  };
  for (int i = 0; i < n; ++i) {
    Vector3d axis = draw3(u);
    axis.normalize();
    const double angle = u(rng) * 30.0 * kRadPerDeg;
    const Vector3d t = draw3(u) * 0.1;
    const Pose d = poseFromTranslationRotationVector(t, axis * angle);
    const Pose bMe = bMe0 * d;
    Pose cMo = (bMe * eMc).inverse() * bMo;
    Vector3d na = draw3(g);
    na.normalize();
    const double noise_angle = g(rng) * rot_deg * kRadPerDeg;
    const Vector3d noise_t = draw3(g) * trans_m;
    const Pose noise = poseFromTranslationRotationVector(noise_t, na * noise_angle);
    cMo = noise * cMo;
    s.bMe.push_back(bMe);
    s.cMo.push_back(cMo);
  }
  return s;
}

}  // namespace vservo::synthetic
