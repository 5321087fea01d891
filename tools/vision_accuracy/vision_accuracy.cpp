// Measures the accuracy of vservo's extractors on rendered images with known truth
// (docs/vision.md):
//   - rod edges of the I4R at the notes' camera (1024x768): angle between the extracted and the
//     true camera-frame edge normal, over random poses of the robot's workspace, for several
//     sensor-noise levels; compared with the paper's noise model (angle uniform in [0, a]);
//   - the planning target's corners at the second paper's camera (320x240): pixel error.
// Usage: build/tools/vision_accuracy/vision_accuracy [--poses N] [--seed S]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <random>
#include <vector>

#include "vservo/features/cylinder_edge.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/experiments/i4r.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/simulation/rod_cameras.hpp"
#include "vservo/simulation/rod_cameras.hpp"
#include "vservo/vision/corner_tracker.hpp"
#include "vservo/vision/edge_tracker.hpp"
#include "vservo/core/units.hpp"
#include "vservo/core/format.hpp"

using namespace vservo;

namespace {
double pct(std::vector<double> v, double p) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double idx = p / 100.0 * (v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(idx)), hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (idx - lo) * (v[hi] - v[lo]);
}
void row(const std::string& label, const std::vector<double>& v, const char* unit, int lost) {
  double mean = 0;
  for (double x : v) mean += x;
  mean /= std::max<std::size_t>(1, v.size());
  std::printf("| %s | %zu | %d | %.4f | %.4f | %.4f | %.4f | %.4f | %s |\n", label.c_str(), v.size(), lost, mean, pct(v, 50),
              pct(v, 90), pct(v, 99), pct(v, 100), unit);
}
}  // namespace

int main(int argc, char** argv) {
  int poses = 30;
  unsigned long seed = 1;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--poses") && i + 1 < argc) poses = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--seed") && i + 1 < argc) seed = std::strtoul(argv[++i], nullptr, 10);
    else {
      std::fprintf(stderr, "usage: vision_accuracy [--poses N] [--seed S]\n");
      return 2;
    }
  }
  const I4rModel m = I4rModel::defaultGeometry();
  const CameraIntrinsics cam{600, 600, 512, 384, 1024, 768};
  Pose cMb = Pose::Identity();
  cMb.linear() = Vector3d(1, -1, -1).asDiagonal();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::printf("| case | samples | lost | mean | median | p90 | p99 | max | unit |\n|---|---|---|---|---|---|---|---|---|\n");
  for (double noise : {0.0, 1.0, 2.0, 4.0}) {
    std::vector<double> err;
    int lost = 0;
    RenderSettings rs;
    rs.noise_std = noise;
    rs.seed = seed;
    SceneRenderer renderer(rs);
    for (int k = 0; k < poses; ++k) {
      const I4rPose p{Vector3d(0.2 * u(rng), 0.1 * u(rng), -0.975 + 0.125 * u(rng)), 0.7 * u(rng)};
      JointVector4 q;
      if (inverseKinematics(m, p, q) != IkStatus::Ok) continue;
      const cv::Mat img = renderer.renderRods(rodSilhouettes(m, cam, cMb, q, p));
      const EdgeImage ei(img);
      const auto segs = detectSegments(img);
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 2; ++j) {
          const RodImage truth = imageRod(m, cam, cMb, i, j, q(i), p);
          for (int e = 0; e < 2; ++e) {
            TrackedEdge coarse, out;
            coarse.line = truth.p[e] / truth.p[e].head<2>().norm();
            coarse.line.z() += 1.0;  // a coarse prediction 1 px off
            coarse.p0 = truth.a_px;
            coarse.p1 = truth.b_px;
            if (initialiseEdge(ei, segs, coarse, {}, out) != EdgeStatus::Ok) {
              ++lost;
              continue;
            }
            const Vector3d n = cameraNormal(cam.K(), out.line.normalized());
            err.push_back(std::atan2(truth.n[e].cross(n).norm(), truth.n[e].dot(n)) * kDegPerRad);
          }
        }
    }
    row("rod edge normal, 1024x768, noise " + formatNumber(noise) + " grey", err, "deg", lost);
  }
  // The paper's noise model for comparison: angle uniform in [0, a].
  for (double a : {0.2, 0.4}) {
    std::uniform_real_distribution<double> ang(0.0, a);
    std::vector<double> v(100000);
    for (double& x : v) x = ang(rng);
    row("paper noise model, up to " + formatNumber(a) + " deg", v, "deg", 0);
  }
  // Corners of the planning target.
  const CameraIntrinsics pcam = CameraIntrinsics::fromMetric(0.004, 110000, 110000, 160, 120, 320, 240);
  for (double noise : {0.0, 1.0, 2.0, 4.0}) {
    std::vector<double> err;
    int lost = 0;
    RenderSettings rs;
    rs.width = 320;
    rs.height = 240;
    rs.background_level = 90;
    rs.noise_std = noise;
    rs.seed = seed;
    SceneRenderer renderer(rs);
    for (int k = 0; k < poses * 4; ++k) {
      const Pose cMo = poseFromTranslationRotationVector(Vector3d(0.04 * u(rng), 0.03 * u(rng), 0.4 + 0.1 * u(rng)),
                                                         Vector3d(0.3 * u(rng), 0.3 * u(rng), 3.1 * u(rng)));
      std::array<Vector2d, 4> truth;
      const double h = 0.02, sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
      bool inside = true;
      for (int i = 0; i < 4; ++i) {
        const Projection pr = project(pcam, cMo * Vector3d(sx[i] * h, sy[i] * h, 0));
        truth[i] = pr.uv;
        if (!pcam.contains(pr.uv, 15.0)) inside = false;
      }
      if (!inside) continue;
      const cv::Mat img = renderer.renderPolygons(cornerTargetPolygons(pcam, cMo, 0.04));
      std::array<Vector2d, 4> guess = truth;
      for (auto& g : guess) g += Vector2d(2.0, -2.0);
      CornerTracker t({});
      const CornerMeasurement& cm = t.initialise(img, guess);
      for (int i = 0; i < 4; ++i) {
        if (cm.status[i] != CornerStatus::Ok) {
          ++lost;
          continue;
        }
        err.push_back((cm.uv[i] - truth[i]).norm());
      }
    }
    row("target corner, 320x240, noise " + formatNumber(noise) + " grey", err, "px", lost);
  }
  return 0;
}
