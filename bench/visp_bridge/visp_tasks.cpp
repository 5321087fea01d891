// Built as C++17 (ViSP 3.5's headers are not valid C++20). See visp_tasks.hpp.
#include "visp_tasks.hpp"

#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpLine.h>
#include <visp3/core/vpPoint.h>
#include <visp3/robot/vpSimulatorCamera.h>
#include <visp3/visual_features/vpFeatureBuilder.h>
#include <visp3/visual_features/vpFeatureDepth.h>
#include <visp3/visual_features/vpFeatureLine.h>
#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/visual_features/vpFeatureThetaU.h>
#include <visp3/visual_features/vpFeatureTranslation.h>
#include <visp3/vs/vpAdaptiveGain.h>
#include <visp3/vs/vpServo.h>

#include <cmath>
#include <memory>

namespace vservo::bench {

namespace {
vpHomogeneousMatrix fromRowMajor(const double* m) {
  vpHomogeneousMatrix M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M[r][c] = m[4 * r + c];
  return M;
}

struct Features {
  std::vector<std::unique_ptr<vpBasicFeature>> cur, des;
};
}  // namespace

VispRunResult runVispTask(const VispRunSpec& spec) {
  VispRunResult out;
  const vpHomogeneousMatrix cdMo = fromRowMajor(spec.cdMo);
  vpHomogeneousMatrix cMo = fromRowMajor(spec.cMo);
  const std::size_t n_points = spec.oP.size() / 3, n_lines = spec.oPlanes.size() / 8;
  std::vector<vpPoint> points(n_points);
  for (std::size_t i = 0; i < n_points; ++i)
    points[i].setWorldCoordinates(spec.oP[3 * i], spec.oP[3 * i + 1], spec.oP[3 * i + 2]);
  std::vector<vpLine> lines(n_lines);
  for (std::size_t i = 0; i < n_lines; ++i) {
    const double* p = &spec.oPlanes[8 * i];
    lines[i].setWorldCoordinates(p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]);
  }

  vpServo task;
  task.setServo(vpServo::EYEINHAND_CAMERA);
  task.setInteractionMatrixType(spec.interaction == 0   ? vpServo::CURRENT
                                : spec.interaction == 1 ? vpServo::DESIRED
                                                        : vpServo::MEAN,
                                vpServo::PSEUDO_INVERSE);
  vpAdaptiveGain gain(spec.lambda_0, spec.lambda_inf, spec.slope_0);
  if (spec.lambda_0 == spec.lambda_inf) gain.initFromConstant(spec.lambda_0);
  task.setLambda(gain);
  if (spec.mu > 0.0) task.setMu(spec.mu);

  // The features, their desired values from cdMo.
  const vpHomogeneousMatrix cdMc0 = cdMo * cMo.inverse();
  std::vector<vpFeaturePoint> p(spec.features.size()), pd(spec.features.size());
  std::vector<vpFeatureLine> l(spec.features.size()), ld(spec.features.size());
  std::vector<vpFeatureTranslation> t, td;
  std::vector<vpFeatureThetaU> tu;
  std::vector<vpFeatureDepth> z(spec.features.size()), zd(spec.features.size());
  t.reserve(spec.features.size());
  td.reserve(spec.features.size());
  tu.reserve(spec.features.size());
  for (std::size_t k = 0; k < spec.features.size(); ++k) {
    const VispFeatureSpec& f = spec.features[k];
    switch (f.kind) {
      case VispFeature::Point: {
        vpPoint P = points[f.index];
        P.track(cdMo);
        vpFeatureBuilder::create(pd[k], P);
        task.addFeature(p[k], pd[k]);
        break;
      }
      case VispFeature::Line: {
        vpLine L = lines[f.index];
        L.track(cdMo);
        vpFeatureBuilder::create(ld[k], L);
        task.addFeature(l[k], ld[k]);
        break;
      }
      case VispFeature::TranslationCdMc:
        t.emplace_back(vpFeatureTranslation::cdMc);
        td.emplace_back(vpFeatureTranslation::cdMc);
        task.addFeature(t.back(), td.back());
        break;
      case VispFeature::TranslationCMo:
        t.emplace_back(vpFeatureTranslation::cMo);
        td.emplace_back(vpFeatureTranslation::cMo);
        td.back().buildFrom(cdMo);
        task.addFeature(t.back(), td.back());
        break;
      case VispFeature::ThetaUCdRc:
        tu.emplace_back(vpFeatureThetaU::cdRc);
        task.addFeature(tu.back());
        break;
      case VispFeature::ThetaUCRcd:
        tu.emplace_back(vpFeatureThetaU::cRcd);
        task.addFeature(tu.back());
        break;
      case VispFeature::LogDepth: {
        vpPoint P = points[f.index];
        P.track(cdMo);
        zd[k].buildFrom(P.get_x(), P.get_y(), P.get_Z(), 0.0);
        task.addFeature(z[k], zd[k]);
        break;
      }
    }
  }
  (void)cdMc0;

  vpSimulatorCamera robot;
  robot.setSamplingTime(spec.dt);
  if (!spec.saturate) {
    robot.setMaxTranslationVelocity(1e6);
    robot.setMaxRotationVelocity(1e6);
  }
  const vpHomogeneousMatrix wMc = robot.getPosition();
  const vpHomogeneousMatrix wMo = wMc * cMo;

  for (int it = 0; it < spec.max_iterations; ++it) {
    // The current features at cMo.
    const vpHomogeneousMatrix cdMc = cdMo * cMo.inverse();
    std::size_t ti = 0, ri = 0;
    for (std::size_t k = 0; k < spec.features.size(); ++k) {
      const VispFeatureSpec& f = spec.features[k];
      switch (f.kind) {
        case VispFeature::Point: {
          vpPoint P = points[f.index];
          P.track(cMo);
          vpFeatureBuilder::create(p[k], P);
          break;
        }
        case VispFeature::Line: {
          vpLine L = lines[f.index];
          L.track(cMo);
          vpFeatureBuilder::create(l[k], L);
          break;
        }
        case VispFeature::TranslationCdMc:
          t[ti++].buildFrom(cdMc);
          break;
        case VispFeature::TranslationCMo:
          t[ti++].buildFrom(cMo);
          break;
        case VispFeature::ThetaUCdRc:
          tu[ri++].buildFrom(cdMc);
          break;
        case VispFeature::ThetaUCRcd:
          tu[ri++].buildFrom(cdMc.inverse());
          break;
        case VispFeature::LogDepth: {
          vpPoint P = points[f.index];
          P.track(cMo);
          vpPoint Pd = points[f.index];
          Pd.track(cdMo);
          z[k].buildFrom(P.get_x(), P.get_y(), P.get_Z(), std::log(P.get_Z() / Pd.get_Z()));
          break;
        }
      }
    }
    const vpColVector v = spec.mu > 0.0 ? task.computeControlLaw(static_cast<double>(it) * spec.dt)
                                        : task.computeControlLaw();
    const vpColVector e = task.getError();
    if (it == 0) {
      const vpMatrix L = task.getInteractionMatrix();
      out.rows = static_cast<int>(L.getRows());
      for (unsigned r = 0; r < L.getRows(); ++r)
        for (unsigned c = 0; c < 6; ++c) out.L.push_back(L[r][c]);
    }
    for (unsigned r = 0; r < e.size(); ++r) out.e.push_back(e[r]);
    for (int c = 0; c < 6; ++c) out.v.push_back(v[c]);
    const double norm = std::sqrt(e.sumSquare());
    out.error.push_back(norm);
    out.iterations = it + 1;
    if (norm < spec.tolerance) {
      out.converged = true;
      break;
    }
    robot.setVelocity(vpRobot::CAMERA_FRAME, v);
    cMo = robot.getPosition().inverse() * wMo;
  }
  task.kill();
  return out;
}

}  // namespace vservo::bench
