// ViSP as the oracle of every law of issue 24 (control/task.hpp, pbvs.hpp, two_half_d.hpp,
// gain.hpp; docs/tasks.md): a run in vservo and one in ViSP 3.5 (vpServo on vpSimulatorCamera,
// bench/visp_bridge/visp_tasks.hpp) from the same start, the same gain and the same 40 ms steps:
// the same number of iterations to the same tolerance, the interaction matrix of the first step
// to 1e-12 and the velocities to 1e-9 at each of the first 50 iterations. The vservo side
// computes its features with its own code (projection, projectLine, logSO3) and integrates its
// twist with its own integrateBodyTwist after the simulator's saturation (1 m/s, 90 deg/s,
// one factor for the whole twist, as vpRobot::saturateVelocities).
#include <gtest/gtest.h>

#include <cstdio>

#include "visp_tasks.hpp"
#include "vservo/control/gain.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/control/pbvs.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/control/task.hpp"
#include "vservo/control/two_half_d.hpp"
#include "vservo/core/units.hpp"
#include "vservo/features/line.hpp"
#include "vservo/geometry/se3.hpp"

using namespace vservo;
using vservo::bench::VispFeature;
using vservo::bench::VispFeatureSpec;
using vservo::bench::VispRunResult;
using vservo::bench::VispRunSpec;

namespace {

void toRowMajor(const Pose& M, double* out) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out[4 * r + c] = M.matrix()(r, c);
}

// The target: a 0.2 m square of 4 points in its z = 0 plane (and a fifth point off the plane for
// depth features), its 4 sides as lines (the plane z = 0 and the plane x = +-0.1 or y = +-0.1).
struct Target {
  Eigen::Matrix3Xd oP;
  std::vector<Vector4d> plane1, plane2;
  Target() {
    oP.resize(3, 5);
    oP.col(0) << -0.1, -0.1, 0.0;
    oP.col(1) << 0.1, -0.1, 0.0;
    oP.col(2) << 0.1, 0.1, 0.0;
    oP.col(3) << -0.1, 0.1, 0.0;
    oP.col(4) << 0.02, 0.03, 0.05;
    const Vector4d z0(0, 0, 1, 0);
    plane1 = {z0, z0, z0, z0};
    plane2 = {Vector4d(1, 0, 0, 0.1), Vector4d(0, 1, 0, 0.1), Vector4d(1, 0, 0, -0.1), Vector4d(0, 1, 0, -0.1)};
  }
};

TaskFeatureKind toKind(VispFeature f) {
  switch (f) {
    case VispFeature::Point: return TaskFeatureKind::Point;
    case VispFeature::Line: return TaskFeatureKind::Line;
    case VispFeature::TranslationCdMc: return TaskFeatureKind::TranslationCdMc;
    case VispFeature::TranslationCMo: return TaskFeatureKind::TranslationCMo;
    case VispFeature::ThetaUCdRc: return TaskFeatureKind::ThetaUCdRc;
    case VispFeature::ThetaUCRcd: return TaskFeatureKind::ThetaUCRcd;
    case VispFeature::LogDepth: return TaskFeatureKind::LogDepth;
  }
  return TaskFeatureKind::Point;
}

// Feature values of the task's features at the target pose cMo (desired side: cdMo).
void fill(TaskFeatures& f, const std::vector<VispFeatureSpec>& spec, const Target& tg, const Pose& cMo,
          const Pose& cdMo, bool desired) {
  const Pose cdMc = cdMo * cMo.inverse();
  for (int k = 0; k < static_cast<int>(spec.size()); ++k) {
    const int i = spec[k].index;
    switch (spec[k].kind) {
      case VispFeature::Point: {
        const Vector3d P = cMo * Vector3d(tg.oP.col(i));
        f.setPoint(k, P.x() / P.z(), P.y() / P.z(), P.z());
        break;
      }
      case VispFeature::Line: {
        LineFeature l;
        ASSERT_TRUE(projectLine(transformPlane(cMo, tg.plane1[i]), transformPlane(cMo, tg.plane2[i]), l));
        f.setLine(k, l);
        break;
      }
      case VispFeature::TranslationCdMc:
        if (!desired) f.setTranslationCdMc(k, cdMc);
        break;
      case VispFeature::TranslationCMo:
        f.setTranslationCMo(k, cMo.translation());
        break;
      case VispFeature::ThetaUCdRc:
        if (!desired) f.setThetaU(k, cdMc.linear());
        break;
      case VispFeature::ThetaUCRcd:
        if (!desired) f.setThetaU(k, cdMc.linear().transpose());
        break;
      case VispFeature::LogDepth: {
        const Vector3d P = cMo * Vector3d(tg.oP.col(i));
        const Vector3d Pd = cdMo * Vector3d(tg.oP.col(i));
        f.setLogDepth(k, P.x() / P.z(), P.y() / P.z(), P.z(), P.z() / Pd.z());
        break;
      }
    }
  }
}

struct LawRun {
  std::vector<Twist> v;
  std::vector<double> error;
  Task::StackedL L0;
  int iterations = 0;
  bool converged = false;
  StepStatus status = StepStatus::Ok;
};

VispRunSpec makeSpec(const std::vector<VispFeatureSpec>& features, const Pose& cMo, const Pose& cdMo,
                     const AdaptiveGain& gain, InteractionAt at) {
  const Target tg;
  VispRunSpec s;
  s.features = features;
  for (int i = 0; i < tg.oP.cols(); ++i)
    for (int r = 0; r < 3; ++r) s.oP.push_back(tg.oP(r, i));
  for (std::size_t i = 0; i < tg.plane1.size(); ++i) {
    for (int r = 0; r < 4; ++r) s.oPlanes.push_back(tg.plane1[i](r));
    for (int r = 0; r < 4; ++r) s.oPlanes.push_back(tg.plane2[i](r));
  }
  toRowMajor(cMo, s.cMo);
  toRowMajor(cdMo, s.cdMo);
  s.interaction = at == InteractionAt::Current ? 0 : at == InteractionAt::Desired ? 1 : 2;
  s.lambda_0 = gain.lambda_0;
  s.lambda_inf = gain.lambda_inf;
  s.slope_0 = gain.slope_0;
  return s;
}

// One law step of vservo at the pose cMo: the caller's closure.
template <typename StepFn>
LawRun runVservo(const VispRunSpec& spec, const Pose& cMo0, StepFn&& step) {
  LawRun run;
  const VelocityLimits limits{};  // unused: saturateUniform below, as the simulator
  (void)limits;
  Vector6d vmax;
  vmax << 1.0, 1.0, 1.0, 90.0 * kRadPerDeg, 90.0 * kRadPerDeg, 90.0 * kRadPerDeg;
  Pose wMc = Pose::Identity();
  const Pose wMo = wMc * cMo0;
  Pose cMo = cMo0;
  for (int it = 0; it < spec.max_iterations; ++it) {
    Twist v;
    double err = 0.0;
    run.status = step(cMo, v, err, it == 0 ? &run.L0 : nullptr);
    if (run.status != StepStatus::Ok) return run;
    run.v.push_back(v);
    run.error.push_back(err);
    run.iterations = it + 1;
    if (err < spec.tolerance) {
      run.converged = true;
      break;
    }
    Twist vs = v;
    if (spec.saturate) saturateUniform(vs, vmax);
    wMc = integrateBodyTwist(wMc, vs, spec.dt);
    cMo = wMc.inverse() * wMo;
  }
  return run;
}

struct Agreement {
  double max_dv = 0.0;  // over the first 50 iterations
  double max_dL = 0.0;  // first iteration
};

Agreement compare(const LawRun& ours, const VispRunResult& visp, const char* what) {
  Agreement a;
  EXPECT_EQ(ours.status, StepStatus::Ok) << what;
  EXPECT_TRUE(visp.converged) << what;
  EXPECT_TRUE(ours.converged) << what;
  EXPECT_EQ(ours.iterations, visp.iterations) << what;
  const int n = std::min<int>({50, static_cast<int>(ours.v.size()), visp.iterations});
  EXPECT_GE(n, std::min(50, visp.iterations)) << what;
  for (int k = 0; k < n; ++k) {
    Twist vv;
    for (int c = 0; c < 6; ++c) vv(c) = visp.v[6 * k + c];
    const double d = (ours.v[k] - vv).cwiseAbs().maxCoeff();
    a.max_dv = std::max(a.max_dv, d);
    EXPECT_LT(d, 1e-9) << what << " iteration " << k << "\n vservo " << ours.v[k].transpose() << "\n ViSP   "
                       << vv.transpose();
  }
  EXPECT_EQ(ours.L0.rows(), visp.rows) << what;
  if (ours.L0.rows() == visp.rows)
    for (int r = 0; r < visp.rows; ++r)
      for (int c = 0; c < 6; ++c) a.max_dL = std::max(a.max_dL, std::abs(ours.L0(r, c) - visp.L[6 * r + c]));
  EXPECT_LT(a.max_dL, 1e-12) << what;
  double all = 0.0;  // over every common iteration (reported, not required)
  for (int k = 0; k < std::min<int>(static_cast<int>(ours.v.size()), visp.iterations); ++k)
    for (int c = 0; c < 6; ++c) all = std::max(all, std::abs(ours.v[k](c) - visp.v[6 * k + c]));
  std::printf("%-50s iterations vservo %4d ViSP %4d  max |dv| first 50 %.1e, all %.1e  |dL0| %.1e\n", what,
              ours.iterations, visp.iterations, a.max_dv, all, a.max_dL);
  return a;
}

const Pose kGoal = poseFromTranslationRotationVector({0.0, 0.0, 0.75}, Vector3d::Zero());
const Pose kStart = poseFromTranslationRotationVector({0.12, -0.08, 1.1},
                                                      Vector3d(10, -15, 50) * kRadPerDeg);

// The stacked task against ViSP on the features `spec`.
Agreement checkTask(const char* what, const std::vector<VispFeatureSpec>& features, const Pose& cMo0,
                    const AdaptiveGain& gain, InteractionAt at, InverseMethod method = InverseMethod::NormalEquations) {
  const VispRunSpec spec = makeSpec(features, cMo0, kGoal, gain, at);
  const VispRunResult visp = bench::runVispTask(spec);
  const Target tg;
  TaskSettings ts;
  for (const auto& f : features) ts.features.push_back(toKind(f.kind));
  ts.gain = gain;
  ts.interaction = at;
  ts.inverse.method = method;
  Task task(ts);
  TaskFeatures d = task.makeFeatures(), cur = task.makeFeatures();
  fill(d, features, tg, kGoal, kGoal, true);
  task.setDesired(d);
  const LawRun ours = runVservo(spec, cMo0, [&](const Pose& cMo, Twist& v, double& err, Task::StackedL* L0) {
    fill(cur, features, tg, cMo, kGoal, false);
    const StepStatus st = task.step(cur, v);
    err = task.error().norm();
    if (L0) *L0 = task.interactionMatrix();
    return st;
  });
  return compare(ours, visp, what);
}

std::vector<VispFeatureSpec> fourPoints() {
  return {{VispFeature::Point, 0}, {VispFeature::Point, 1}, {VispFeature::Point, 2}, {VispFeature::Point, 3}};
}

}  // namespace

TEST(VispOracle, StackedTaskOfPointsEveryInteractionChoiceAndBothInverses) {
  for (InverseMethod m : {InverseMethod::NormalEquations, InverseMethod::Svd}) {
    const bool svd = m == InverseMethod::Svd;
    checkTask(svd ? "task 4 points, current, SVD" : "task 4 points, current", fourPoints(), kStart,
              AdaptiveGain::constant(0.5), InteractionAt::Current, m);
    checkTask(svd ? "task 4 points, desired, SVD" : "task 4 points, desired", fourPoints(), kStart,
              AdaptiveGain::constant(0.5), InteractionAt::Desired, m);
    checkTask(svd ? "task 4 points, mean, SVD" : "task 4 points, mean", fourPoints(), kStart,
              AdaptiveGain::constant(0.5), InteractionAt::Mean, m);
  }
}

TEST(VispOracle, AdaptiveGainOnPointsTaskAndPointIbvs) {
  const AdaptiveGain g = AdaptiveGain::adaptive(4.0, 0.4, 30.0);
  checkTask("task 4 points, adaptive (4, 0.4, 30)", fourPoints(), kStart, g, InteractionAt::Current);
  // The point IBVS fast path with the same adaptive gain.
  const VispRunSpec spec = makeSpec(fourPoints(), kStart, kGoal, g, InteractionAt::Current);
  const VispRunResult visp = bench::runVispTask(spec);
  const Target tg;
  PointIbvsSettings s;
  s.adaptive = g;
  PointIbvs ibvs(s, 4);
  Eigen::Matrix2Xd xy(2, 4), xy_star(2, 4);
  Eigen::VectorXd Z(4), Z_star(4);
  auto project = [&](const Pose& cMo, Eigen::Matrix2Xd& p, Eigen::VectorXd& z) {
    for (int i = 0; i < 4; ++i) {
      const Vector3d P = cMo * Vector3d(tg.oP.col(i));
      p.col(i) = P.head<2>() / P.z();
      z(i) = P.z();
    }
  };
  project(kGoal, xy_star, Z_star);
  ibvs.setDesired(xy_star, Z_star);
  const LawRun ours = runVservo(spec, kStart, [&](const Pose& cMo, Twist& v, double& err, Task::StackedL* L0) {
    project(cMo, xy, Z);
    const StepStatus st = ibvs.step(xy, Z, v);
    err = ibvs.error().norm();
    if (L0) *L0 = ibvs.interactionMatrix();
    return st;
  });
  compare(ours, visp, "point IBVS, adaptive (4, 0.4, 30)");
}

// The continuous gain (control/gain.hpp, SmoothStart): vpServo::setMu + computeControlLaw(t),
// t = it * dt from the first iteration, against the stacked task with SmoothStartState applied
// with the gain its step used, as the controllers do; constant and adaptive gains.
TEST(VispOracle, ContinuousGainOnPointsTaskConstantAndAdaptive) {
  for (const AdaptiveGain& g : {AdaptiveGain::constant(0.5), AdaptiveGain::adaptive(4.0, 0.4, 30.0)}) {
    const std::string what = g.isConstant() ? "task 4 points, continuous gain mu 4, lambda 0.5"
                                            : "task 4 points, continuous gain mu 4, adaptive (4, 0.4, 30)";
    VispRunSpec spec = makeSpec(fourPoints(), kStart, kGoal, g, InteractionAt::Current);
    spec.mu = 4.0;
    const VispRunResult visp = bench::runVispTask(spec);
    const Target tg;
    TaskSettings ts;
    for (const auto& f : fourPoints()) ts.features.push_back(toKind(f.kind));
    ts.gain = g;
    ts.interaction = InteractionAt::Current;
    Task task(ts);
    TaskFeatures d = task.makeFeatures(), cur = task.makeFeatures();
    fill(d, fourPoints(), tg, kGoal, kGoal, true);
    task.setDesired(d);
    SmoothStart smooth;
    smooth.mu = spec.mu;
    SmoothStartState state;
    int it = 0;
    const LawRun ours = runVservo(spec, kStart, [&](const Pose& cMo, Twist& v, double& err, Task::StackedL* L0) {
      fill(cur, fourPoints(), tg, cMo, kGoal, false);
      const StepStatus st = task.step(cur, v);
      if (st == StepStatus::Ok) state.apply(smooth, task.gainUsed(), static_cast<double>(it) * spec.dt, v);
      ++it;
      err = task.error().norm();
      if (L0) *L0 = task.interactionMatrix();
      return st;
    });
    ASSERT_FALSE(ours.v.empty());
    EXPECT_EQ(ours.v.front().norm(), 0.0) << what << ": the first command is zero";
    compare(ours, visp, what.c_str());
  }
}

TEST(VispOracle, StackedTaskOfLines) {
  const std::vector<VispFeatureSpec> lines = {
      {VispFeature::Line, 0}, {VispFeature::Line, 1}, {VispFeature::Line, 2}, {VispFeature::Line, 3}};
  checkTask("task 4 lines, current", lines, kStart, AdaptiveGain::constant(0.5), InteractionAt::Current);
  checkTask("task 4 lines, mean", lines, kStart, AdaptiveGain::constant(0.5), InteractionAt::Mean);
  checkTask("task 4 lines, desired, adaptive", lines, kStart, AdaptiveGain::adaptive(2.0, 0.3, 10.0),
            InteractionAt::Desired);
}

TEST(VispOracle, StackedTaskOfMixedFeatures) {
  checkTask("task 2 points + line + log depth + theta-u",
            {{VispFeature::Point, 0}, {VispFeature::Point, 2}, {VispFeature::Line, 1}, {VispFeature::LogDepth, 4},
             {VispFeature::ThetaUCdRc, 0}},
            kStart, AdaptiveGain::constant(0.5), InteractionAt::Current);
  checkTask("task c*t_c + theta-u of cRc*", {{VispFeature::TranslationCdMc, 0}, {VispFeature::ThetaUCRcd, 0}},
            kStart, AdaptiveGain::constant(0.5), InteractionAt::Current);
  checkTask("task c t_o + theta-u of c*Rc, mean", {{VispFeature::TranslationCMo, 0}, {VispFeature::ThetaUCdRc, 0}},
            kStart, AdaptiveGain::constant(0.5), InteractionAt::Mean);
}

namespace {
Agreement checkPbvs(const char* what, PbvsError error, const Pose& start, const AdaptiveGain& gain) {
  const std::vector<VispFeatureSpec> f = {
      {error == PbvsError::CdMc ? VispFeature::TranslationCdMc : VispFeature::TranslationCMo, 0},
      {VispFeature::ThetaUCdRc, 0}};
  const VispRunSpec spec = makeSpec(f, start, kGoal, gain, InteractionAt::Current);
  const VispRunResult visp = bench::runVispTask(spec);
  PbvsSettings s;
  s.error = error;
  s.gain = gain;
  Pbvs pbvs(s);
  pbvs.setDesired(kGoal);
  const LawRun ours = runVservo(spec, start, [&](const Pose& cMo, Twist& v, double& err, Task::StackedL* L0) {
    const StepStatus st = pbvs.step(cMo, v);
    err = pbvs.error().norm();
    if (L0) *L0 = pbvs.interactionMatrix();
    return st;
  });
  return compare(ours, visp, what);
}
}  // namespace

TEST(VispOracle, PbvsBothErrors) {
  checkPbvs("PBVS c*Mc", PbvsError::CdMc, kStart, AdaptiveGain::constant(0.5));
  checkPbvs("PBVS cMo", PbvsError::CMo, kStart, AdaptiveGain::constant(0.5));
  checkPbvs("PBVS c*Mc, adaptive (2, 0.2, 20)", PbvsError::CdMc, kStart, AdaptiveGain::adaptive(2.0, 0.2, 20.0));
  // A large rotation: 160 deg about the optical axis and a retreat.
  const Pose far = poseFromTranslationRotationVector({0.05, 0.02, 1.6}, Vector3d(0, 0, 160) * kRadPerDeg);
  checkPbvs("PBVS cMo, 160 deg about z", PbvsError::CMo, far, AdaptiveGain::constant(0.5));
  checkPbvs("PBVS c*Mc, 160 deg about z", PbvsError::CdMc, far, AdaptiveGain::constant(0.5));
}

TEST(VispOracle, TwoHalfD) {
  for (const AdaptiveGain& g : {AdaptiveGain::constant(0.5), AdaptiveGain::adaptive(2.0, 0.3, 15.0)}) {
    const std::vector<VispFeatureSpec> f = {
        {VispFeature::Point, 4}, {VispFeature::LogDepth, 4}, {VispFeature::ThetaUCdRc, 0}};
    const VispRunSpec spec = makeSpec(f, kStart, kGoal, g, InteractionAt::Current);
    const VispRunResult visp = bench::runVispTask(spec);
    const Target tg;
    TwoHalfDSettings s;
    s.gain = g;
    TwoHalfD law(s);
    const Vector3d oP = tg.oP.col(4);
    const Vector3d Pd = kGoal * oP;
    law.setDesired(Pd.head<2>() / Pd.z(), Pd.z());
    const LawRun ours = runVservo(spec, kStart, [&](const Pose& cMo, Twist& v, double& err, Task::StackedL* L0) {
      const StepStatus st = law.stepFromPose(cMo, kGoal, oP, v);
      err = law.error().norm();
      if (L0) *L0 = law.interactionMatrix();
      return st;
    });
    compare(ours, visp, g.isConstant() ? "2 1/2 D" : "2 1/2 D, adaptive (2, 0.3, 15)");
  }
}

// Departure on purpose (docs/tasks.md): a task whose L is rank deficient. ViSP returns the
// pseudo-inverse's minimum-norm twist; vservo refuses with Singular and a zero twist.
TEST(VispOracle, DepartureRankDeficientTaskIsSingularWhereVispMoves) {
  const std::vector<VispFeatureSpec> f = {{VispFeature::Point, 0}, {VispFeature::Point, 0}, {VispFeature::Point, 1}};
  VispRunSpec spec = makeSpec(f, kStart, kGoal, AdaptiveGain::constant(0.5), InteractionAt::Current);
  spec.max_iterations = 1;
  const VispRunResult visp = bench::runVispTask(spec);
  ASSERT_EQ(visp.iterations, 1);
  double vnorm = 0.0;
  for (int c = 0; c < 6; ++c) vnorm += visp.v[c] * visp.v[c];
  EXPECT_GT(vnorm, 1e-6);  // ViSP moves
  TaskSettings ts;
  ts.features = {TaskFeatureKind::Point, TaskFeatureKind::Point, TaskFeatureKind::Point};
  Task task(ts);
  TaskFeatures d = task.makeFeatures(), cur = task.makeFeatures();
  const Target tg;
  fill(d, f, tg, kGoal, kGoal, true);
  task.setDesired(d);
  fill(cur, f, tg, kStart, kGoal, false);
  Twist v;
  EXPECT_EQ(task.step(cur, v), StepStatus::Singular);  // rank 4 < 6
  EXPECT_EQ(v, Twist::Zero());
}
