// ViSP 3.5's vpServo on a task of stacked features, run on ViSP's simulated free camera
// (vpSimulatorCamera), behind a plain interface (visp_tasks.cpp is C++17; see visp_servo.hpp).
// The oracle of tests/test_visp.cpp: vservo's laws run from the same start with the same gain and
// the same steps must give the same velocities and the same iteration count.
//
// Frames: w the world (= the simulator's), c the camera, c* (cd) the desired camera, o the
// target; poses are 4x4 row-major homogeneous matrices aMb (p_a = aMb p_b), metres.
#pragma once

#include <vector>

namespace vservo::bench {

enum class VispFeature {
  Point,            ///< vpFeaturePoint of object point `index` (vpFeatureBuilder, Z from the pose)
  Line,             ///< vpFeatureLine of object line `index` (vpLine from two planes, vpFeatureBuilder)
  TranslationCdMc,  ///< vpFeatureTranslation(cdMc), s* = 0
  TranslationCMo,   ///< vpFeatureTranslation(cMo), s* from cdMo
  ThetaUCdRc,       ///< vpFeatureThetaU(cdRc), s* = 0
  ThetaUCRcd,       ///< vpFeatureThetaU(cRcd), s* = 0
  LogDepth,         ///< vpFeatureDepth of object point `index`: log(Z/Z*), s* = 0
};

struct VispFeatureSpec {
  VispFeature kind;
  int index = 0;
};

struct VispRunSpec {
  std::vector<VispFeatureSpec> features;  ///< added to the vpServo in this order
  std::vector<double> oP;                 ///< object points, 3 per point (m)
  std::vector<double> oPlanes;            ///< object lines, two planes (A, B, C, D) each: 8 per line
  double cMo[16];                         ///< start pose
  double cdMo[16];                        ///< desired pose
  int interaction = 0;                    ///< 0 CURRENT, 1 DESIRED, 2 MEAN
  double lambda_0 = 0.5, lambda_inf = 0.5, slope_0 = 0.0;  ///< vpAdaptiveGain (initStandard)
  double dt = 0.04;                       ///< vpSimulatorCamera::setSamplingTime (s)
  int max_iterations = 2000;
  double tolerance = 1e-4;                ///< stop when |e| (2-norm, vpServo::getError) < tolerance
  bool saturate = true;                   ///< false: max velocities of the simulator set to 1e6
  /// > 0: the continuous gain, vpServo::setMu(mu) and computeControlLaw(t) with t = it * dt (1/s)
  double mu = 0.0;
};

struct VispRunResult {
  std::vector<double> v;       ///< 6 per iteration: vpServo::computeControlLaw()
  std::vector<double> error;   ///< |e| per iteration
  std::vector<double> e;       ///< the error vector of every iteration, rows() per iteration
  std::vector<double> L;       ///< the interaction matrix of iteration 0 (rows x 6, row-major)
  int rows = 0;
  int iterations = 0;          ///< control-law evaluations until |e| < tolerance (included)
  bool converged = false;
};

/// Runs ViSP: at each iteration the features from cMo, computeControlLaw(), |e| checked against
/// the tolerance (stop, converged), else setVelocity(CAMERA_FRAME, v), wMc = getPosition(),
/// cMo = wMc^-1 wMo.
VispRunResult runVispTask(const VispRunSpec& spec);

}  // namespace vservo::bench
