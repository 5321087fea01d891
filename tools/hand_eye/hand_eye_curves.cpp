// Error curves of the hand-eye calibration against pose noise (docs/real-images.md): for each of
// OpenCV's five methods, the eMc error (rotation, deg; translation, mm) over 20 synthetic sets of
// 15 stations per noise level, median and 90th percentile. Prints CSV:
//   method,noise_deg,noise_mm,rot_err_deg_median,rot_err_deg_p90,trans_err_mm_median,trans_err_mm_p90
#include <algorithm>
#include <cstdio>

#include "hand_eye_synthetic.hpp"
#include "vservo/vision/hand_eye.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

int main() {
  std::printf("method,noise_deg,noise_mm,rot_err_deg_median,rot_err_deg_p90,trans_err_mm_median,trans_err_mm_p90\n");
  const Pose truth = synthetic::trueEmc();
  for (HandEyeMethod m : {HandEyeMethod::Tsai, HandEyeMethod::Park, HandEyeMethod::Horaud, HandEyeMethod::Andreff,
                          HandEyeMethod::Daniilidis})
    for (double level : {0.0, 0.05, 0.1, 0.2, 0.5, 1.0}) {
      // level: rotation noise in deg; translation noise level mm (1 mm per 1 deg: a PnP of a
      // 20 cm pattern at 40 cm gives errors of that ratio).
      std::vector<double> re, te;
      for (unsigned long seed = 1; seed <= 20; ++seed) {
        const auto s = synthetic::makeStations(15, level, level * 1e-3, seed);
        const HandEyeResult r = calibrateHandEye(s.bMe, s.cMo, m);
        re.push_back(logSO3(truth.linear().transpose() * r.eMc.linear()).norm() * kDegPerRad);
        te.push_back((r.eMc.translation() - truth.translation()).norm() * 1e3);
      }
      auto pct = [](std::vector<double> v, double p) {
        std::sort(v.begin(), v.end());
        return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))];
      };
      std::printf("%s,%g,%g,%.6g,%.6g,%.6g,%.6g\n", std::string(toString(m)).c_str(), level, level, pct(re, 0.5), pct(re, 0.9),
                  pct(te, 0.5), pct(te, 0.9));
    }
}
