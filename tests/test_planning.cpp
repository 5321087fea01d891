// Trajectory planning (Keshmiri & Xie Sections III-V): velocity profiles, exact prediction versus
// the integrated point velocities (eq 3) and versus the paper's fixed-interaction eq 15, the
// depth estimate (eqs 16-17), the SE(3) right Jacobian and objective gradient, and the IPOPT
// planner (reaching, constraints, infeasibility, determinism, silence, bad input).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <random>

#include "test_helpers.hpp"
#include "vservo/core/error.hpp"
#include "vservo/features/six_features.hpp"
#include "vservo/vision/pnp.hpp"
#include "vservo/planning/depth_estimation.hpp"
#include "vservo/planning/planner.hpp"
#include "vservo/planning/velocity_profile.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;
using vservo::testing::relativeError;

namespace {

CameraIntrinsics paperCamera() { return {440.0, 440.0, 120.0, 187.0, 320, 240}; }

// Table II, pixels, tests 1 and 3.
const double kTest1Initial[8] = {248, 163, 283, 185, 262, 219, 227, 195};
const double kTest1Desired[8] = {138, 99, 179, 99, 179, 136, 138, 137};
const double kTest3Initial[8] = {137, 99, 178, 99, 179, 136, 138, 137};
const double kTest3Desired[8] = {190, 154, 129, 154, 128, 98, 190, 98};

Eigen::Matrix2Xd pixels(const double* uv) {
  Eigen::Matrix2Xd m(2, 4);
  for (int i = 0; i < 4; ++i) m.col(i) << uv[2 * i], uv[2 * i + 1];
  return m;
}

// Square target, side 3.75 cm (about 41 px at 0.4 m with f = 440 px), corners ordered like the
// paper's points 1-4 (x right, y down in the object frame).
constexpr double kSide = 0.0375;
Eigen::Matrix3Xd squareModel() {
  const double h = 0.5 * kSide;
  Eigen::Matrix3Xd oP(3, 4);
  oP << -h, h, h, -h, -h, -h, h, h, 0, 0, 0, 0;
  return oP;
}

Points3x4 transform(const Pose& aMb, const Eigen::Matrix3Xd& bP) {
  Points3x4 out;
  for (int i = 0; i < 4; ++i) out.col(i) = aMb * Vector3d(bP.col(i));
  return out;
}

Pose pnp(const double* uv) {
  const auto r = solvePnp(paperCamera(), squareModel(), pixels(uv));
  EXPECT_TRUE(r.has_value());
  return r ? r->cMo : Pose::Identity();
}

// A camera looking down at the table from 0.5 m above the base, 0.4 m in front of it.
Pose baseCamera() {
  Pose bMc = Pose::Identity();
  bMc.linear() = Eigen::AngleAxisd(kPi, Vector3d::UnitX()).toRotationMatrix();
  bMc.translation() << 0.4, 0.0, 0.5;
  return bMc;
}

struct Task {
  PlanningProblem problem;
  Pose c0Mcd;  // the desired camera pose in the initial camera frame (ground truth)
};

// Target fixed; initial camera from cMo, desired camera from cdMo.
Task makeTask(const Pose& cMo, const Pose& cdMo) {
  Task t;
  t.problem.c0P = transform(cMo, squareModel());
  t.problem.s_star = projectPoints(transform(cdMo, squareModel()));
  t.problem.bMc0 = baseCamera();
  t.c0Mcd = cMo * cdMo.inverse();
  return t;
}

// Test-1-like: initial pose from a PnP of Table II's Test 1 initial image, desired pose parallel
// to the target, centred and sized like Table II's desired image (so decoupling is exact).
Task test1Like() {
  Pose cdMo = Pose::Identity();
  const double Zd = 0.4;
  const double xc = (158.5 - 120.0) / 440.0, yc = (117.75 - 187.0) / 440.0;
  cdMo.translation() << xc * Zd, yc * Zd, Zd;
  return makeTask(pnp(kTest1Initial), cdMo);
}

Pose frontoParallel(double x, double y, double z) {
  Pose M = Pose::Identity();
  M.translation() << x, y, z;
  return M;
}

PlannerSettings paperSettings() {
  PlannerSettings s;
  s.camera = paperCamera();
  return s;  // half-sine, t_f = 10 s, eq 23 bounds, Q = I, 40 samples
}

// ---- Test constraints (the arm's joint limits and workspace come from the arm module) ----

/// Camera position within `radius` of `centre` (base frame): g = |p - centre| in [0, radius].
class SphereWorkspace : public TrajectoryConstraint {
 public:
  SphereWorkspace(const Vector3d& centre, double radius) : c_(centre), r_(radius) {}
  int size() const override { return 1; }
  std::string name(int) const override { return "workspace_radius"; }
  void bounds(Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> up) const override {
    lo(0) = 0.0;
    up(0) = r_;
  }
  bool evaluate(const Pose& bMc, Eigen::Ref<Eigen::VectorXd> g) override {
    g(0) = (bMc.translation() - c_).norm();
    return true;
  }

 private:
  Vector3d c_;
  double r_;
};

/// Camera position in an axis-aligned box (base frame), one value per axis.
class BoxWorkspace : public TrajectoryConstraint {
 public:
  BoxWorkspace(const Vector3d& lo, const Vector3d& up) : lo_(lo), up_(up) {}
  int size() const override { return 3; }
  std::string name(int i) const override { return std::string("box_") + "xyz"[i]; }
  void bounds(Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> up) const override {
    lo = lo_;
    up = up_;
  }
  bool evaluate(const Pose& bMc, Eigen::Ref<Eigen::VectorXd> g) override {
    g = bMc.translation();
    return true;
  }

 private:
  Vector3d lo_, up_;
};

/// Rotation of the camera about its optical axis relative to a reference orientation (a stand-in
/// for a wrist joint limit): g = angle between the reference and current x axes projected on the
/// current image plane, in [-limit, limit].
class RollLimit : public TrajectoryConstraint {
 public:
  RollLimit(const Matrix3d& bRref, double limit) : R_(bRref), lim_(limit) {}
  int size() const override { return 1; }
  std::string name(int) const override { return "roll"; }
  void bounds(Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> up) const override {
    lo(0) = -lim_;
    up(0) = lim_;
  }
  bool evaluate(const Pose& bMc, Eigen::Ref<Eigen::VectorXd> g) override {
    const Matrix3d cRref = bMc.linear().transpose() * R_;
    g(0) = std::atan2(cRref(1, 0), cRref(0, 0));
    return true;
  }

 private:
  Matrix3d R_;
  double lim_;
};

/// Stateful: the k-th pose after reset() must be at least k * step metres from the first one.
class MinimumProgress : public TrajectoryConstraint {
 public:
  explicit MinimumProgress(double step) : step_(step) {}
  int size() const override { return 1; }
  std::string name(int) const override { return "progress"; }
  void bounds(Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> up) const override {
    lo(0) = 0.0;
    up(0) = kInf;
  }
  void reset() override { k_ = 0; }
  bool evaluate(const Pose& bMc, Eigen::Ref<Eigen::VectorXd> g) override {
    if (k_ == 0) p0_ = bMc.translation();
    g(0) = (bMc.translation() - p0_).norm() - step_ * k_;
    ++k_;
    return true;
  }

 private:
  double step_;
  int k_ = 0;
  Vector3d p0_ = Vector3d::Zero();
};

/// Cannot be evaluated (returns false) once the camera is farther than `reach` from `centre`.
class Unreachable : public TrajectoryConstraint {
 public:
  Unreachable(const Vector3d& centre, double reach) : c_(centre), reach_(reach) {}
  int size() const override { return 1; }
  std::string name(int) const override { return "reach"; }
  void bounds(Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> up) const override {
    lo(0) = -kInf;
    up(0) = kInf;
  }
  bool evaluate(const Pose& bMc, Eigen::Ref<Eigen::VectorXd> g) override {
    g(0) = (bMc.translation() - c_).norm();
    return g(0) <= reach_;
  }

 private:
  Vector3d c_;
  double reach_;
};

// Margin of a constraint re-evaluated independently on the returned plan at times `times`.
double independentMargin(TrajectoryConstraint& c, const PlanningProblem& p, const Plan& plan,
                         const std::vector<double>& times) {
  const int n = c.size();
  Eigen::VectorXd g(n), lo(n), up(n);
  c.bounds(lo, up);
  c.reset();
  double m = kInf;
  for (double t : times) {
    if (!c.evaluate(p.bMc0 * plan.displacementAt(t), g)) return -kInf;
    for (int i = 0; i < n; ++i) {
      if (std::isfinite(lo(i))) m = std::min(m, g(i) - lo(i));
      if (std::isfinite(up(i))) m = std::min(m, up(i) - g(i));
    }
  }
  return m;
}

std::vector<double> planSampleTimes(const Plan& plan, int per_stage) {
  std::vector<double> t;
  for (const PlannedStage& s : plan.stages)
    for (int k = 1; k <= per_stage; ++k) t.push_back(s.start_time + s.profile.t_f * k / per_stage);
  return t;
}

double simpson(const VelocityProfile& p, double t, int n) {
  const double h = t / n;
  double s = p.value(0.0) + p.value(t);
  for (int k = 1; k < n; ++k) s += (k % 2 ? 4.0 : 2.0) * p.value(k * h);
  return s * h / 3.0;
}
}  // namespace

// ---- Velocity profiles ---------------------------------------------------------------------

TEST(VelocityProfile, AllShapesStartAndEndAtRestAndPeakAtOne) {
  for (ProfileShape shape : {ProfileShape::HalfSine, ProfileShape::Trapezoid, ProfileShape::MinimumJerk})
    for (double tf : {1.0, 10.0, 17.5}) {
      VelocityProfile p{shape, tf, 0.2};
      ASSERT_EQ(p.validate(), "");
      EXPECT_EQ(p.value(0.0), 0.0);
      EXPECT_NEAR(p.value(tf), 0.0, 1e-15);
      EXPECT_NEAR(p.value(0.5 * tf), 1.0, 1e-15) << toString(shape);
      double mx = 0.0;
      for (int k = 0; k <= 10000; ++k) mx = std::max(mx, p.value(tf * k / 10000.0));
      EXPECT_NEAR(mx, 1.0, 1e-12) << toString(shape);
      EXPECT_EQ(p.value(-1.0), 0.0);
      EXPECT_EQ(p.value(tf + 1.0), 0.0);
      EXPECT_EQ(p.integral(-1.0), 0.0);
      EXPECT_DOUBLE_EQ(p.integral(tf + 5.0), p.area());
    }
}

TEST(VelocityProfile, IntegralMatchesQuadratureAndClosedFormAreas) {
  const double tf = 10.0;
  const VelocityProfile hs{ProfileShape::HalfSine, tf};
  const VelocityProfile tr{ProfileShape::Trapezoid, tf, 0.3};
  const VelocityProfile mj{ProfileShape::MinimumJerk, tf};
  EXPECT_NEAR(hs.area(), 2.0 * tf / kPi, 1e-13);
  EXPECT_NEAR(tr.area(), 0.7 * tf, 1e-13);
  EXPECT_NEAR(mj.area(), 8.0 * tf / 15.0, 1e-13);
  for (const VelocityProfile* p : {&hs, &tr, &mj})
    for (double t : {0.7, 2.0, 3.0, 5.0, 6.9, 7.3, 9.99, 10.0}) {
      // The trapezoid has corners: integrate piecewise-smooth exactly by many Simpson panels.
      EXPECT_NEAR(p->integral(t), simpson(*p, t, 200000), 1e-8) << toString(p->shape) << " t=" << t;
    }
}

TEST(VelocityProfile, RateIsTheDerivativeOfValue) {
  for (ProfileShape shape : {ProfileShape::HalfSine, ProfileShape::Trapezoid, ProfileShape::MinimumJerk}) {
    const VelocityProfile p{shape, 8.0, 0.25};
    for (double t : {0.3, 1.1, 3.3, 4.0, 5.7, 6.6, 7.9}) {
      const double h = 1e-6;
      EXPECT_NEAR(p.rate(t), (p.value(t + h) - p.value(t - h)) / (2 * h), 1e-6) << toString(shape);
    }
  }
}

TEST(VelocityProfile, BadParametersAreNamed) {
  const VelocityProfile zero_time{ProfileShape::HalfSine, 0.0};
  const VelocityProfile long_ramp{ProfileShape::Trapezoid, 1.0, 0.6};
  EXPECT_NE(zero_time.validate().find("t_f"), std::string::npos);
  EXPECT_NE(long_ramp.validate().find("ramp_fraction"), std::string::npos);
  EXPECT_EQ(profileShapeFromString("minimum_jerk"), ProfileShape::MinimumJerk);
  EXPECT_THROW(profileShapeFromString("sine"), InvalidArgument);
}

// ---- SE(3) right Jacobian and objective gradient ------------------------------------------

TEST(PlannerMath, ExactObjectiveGradientMatchesFiniteDifferences) {
  const Task t = test1Like();
  const Vector6d sn_star = sixFeatures(t.problem.s_star);
  const Vector6d W = (Vector6d() << 1, 2, 3, 0.5, 1.5, 2.5).finished();
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 20; ++k) {
    Twist v;  // up to 6 cm and 0.5 rad over the stage: the target stays in front of the camera
    for (int j = 0; j < 6; ++j) v(j) = (j < 3 ? 0.01 : 0.08) * u(rng);
    const double F = 2.0 * 10.0 / kPi;
    Vector6d g;
    const double f = exactStageObjective(t.problem.c0P, sn_star, W, v, F, &g);
    ASSERT_TRUE(std::isfinite(f));
    Vector6d gn;
    for (int j = 0; j < 6; ++j) {
      Twist p = v, m = v;
      p(j) += 1e-7;
      m(j) -= 1e-7;
      gn(j) = (exactStageObjective(t.problem.c0P, sn_star, W, p, F, nullptr) -
               exactStageObjective(t.problem.c0P, sn_star, W, m, F, nullptr)) / 2e-7;
    }
    EXPECT_LT(relativeError(g, gn), 1e-6) << "v = " << v.transpose();
  }
}

TEST(PlannerMath, ExactErrorJacobianMatchesFiniteDifferencesOfTheFeatureError) {
  // G = d e / d v_m, used by the planner's Gauss-Newton Hessian 2 G^T W G.
  const Task t = test1Like();
  const Vector6d sn_star = sixFeatures(t.problem.s_star);
  const double F = 2.0 * 10.0 / kPi;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto error = [&](const Twist& v) {
    const Pose M = expSE3(v * F);
    Points3x4 p;
    for (int i = 0; i < 4; ++i) p.col(i) = M.linear().transpose() * (t.problem.c0P.col(i) - M.translation());
    return sixFeatureError(sixFeatures(projectPoints(p)), sn_star);
  };
  for (int k = 0; k < 20; ++k) {
    Twist v;
    for (int j = 0; j < 6; ++j) v(j) = (j < 3 ? 0.01 : 0.08) * u(rng);
    Matrix6d G;
    ASSERT_TRUE(exactStageErrorJacobian(t.problem.c0P, v, F, G));
    Matrix6d N;
    for (int j = 0; j < 6; ++j) {
      Twist p = v, m = v;
      p(j) += 1e-7;
      m(j) -= 1e-7;
      N.col(j) = (error(p) - error(m)) / 2e-7;
    }
    EXPECT_LT(relativeError(G, N), 1e-6) << "v = " << v.transpose();
  }
}

TEST(Planner, GaussNewtonAndLimitedMemoryHessiansGiveTheSamePlan) {
  const Task t = test1Like();
  PlannerSettings gn = paperSettings(), lbfgs = paperSettings();
  gn.hessian = PlannerHessian::GaussNewton;
  lbfgs.hessian = PlannerHessian::LimitedMemory;
  for (PlanMode mode : {PlanMode::Decoupled, PlanMode::Coupled}) {
    const PlanResult a = TrajectoryPlanner(gn).plan(t.problem, mode), b = TrajectoryPlanner(lbfgs).plan(t.problem, mode);
    ASSERT_EQ(a.plan.stages.size(), b.plan.stages.size());
    for (std::size_t k = 0; k < a.plan.stages.size(); ++k)
      EXPECT_LT((a.plan.stages[k].v_m - b.plan.stages[k].v_m).norm(), 1e-6);
    int ia = 0, ib = 0;
    for (const auto& s : a.stages) ia += s.iterations;
    for (const auto& s : b.stages) ib += s.iterations;
    EXPECT_LT(ia, ib) << "Gauss-Newton should need fewer iterations";
  }
}

// ---- Exact prediction, eq 3 and eq 15 ------------------------------------------------------

TEST(Prediction, ExactMotionMatchesFineIntegrationOfPointVelocities) {
  const Task t = test1Like();
  const Points4 s0 = projectPoints(t.problem.c0P);
  const Vector4d Z0 = t.problem.c0P.row(2).transpose();
  const Twist v = (Twist() << 0.02, -0.015, 0.01, 0.06, -0.04, 0.09).finished();
  for (ProfileShape shape : {ProfileShape::HalfSine, ProfileShape::Trapezoid, ProfileShape::MinimumJerk}) {
    const VelocityProfile p{shape, 10.0, 0.25};
    for (double tt : {2.5, 10.0}) {
      const Points4 exact = predictPoints(t.problem.c0P, v * p.integral(tt));
      const Points4 rk4 = integratePointVelocities(s0, Z0, v, p, tt, 4000);
      EXPECT_LT((exact - rk4).cwiseAbs().maxCoeff() * 440.0, 1e-7) << toString(shape);  // px
    }
  }
}

TEST(Prediction, PaperEq15DiffersMeasurablyFromExactPredictionOnTest1) {
  // The plan that the exact model finds for the Test-1-like task, predicted both ways: eq 15
  // (A fixed at each stage's start) against the exact motion, all six features.
  const Task t = test1Like();
  const TrajectoryPlanner planner(paperSettings());
  const PlanResult r = planner.plan(t.problem, PlanMode::Decoupled);
  ASSERT_EQ(r.status, PlanStatus::Reached) << r.message;
  const double F = r.plan.stages[0].profile.area();
  const Points4 s0 = projectPoints(t.problem.c0P);
  const Vector4d Z0 = t.problem.c0P.row(2).transpose();
  const Twist w = r.plan.stages[0].v_m;
  const Vector6d d1 = sixFeatureError(predictSixFeaturesLinear(s0, Z0, w, F),
                                      sixFeatures(predictPoints(t.problem.c0P, w * F)));
  Points3x4 c1P;  // stage 2 starts from the exact end of stage 1
  const Pose c1Mc0 = expSE3(w * F).inverse();
  for (int i = 0; i < 4; ++i) c1P.col(i) = c1Mc0 * Vector3d(t.problem.c0P.col(i));
  const Twist v = r.plan.stages[1].v_m;
  const Vector6d d2 =
      sixFeatureError(predictSixFeaturesLinear(projectPoints(c1P), c1P.row(2).transpose(), v, F),
                      sixFeatures(predictPoints(c1P, v * F)));
  std::cout << "[eq15 vs exact, Test-1-like plan] rotation stage: (x_c, y_c, p_z) error (px) "
            << d1.head<3>().transpose() * 440 << ", theta error (deg) "
            << d1.tail<3>().transpose() * kDegPerRad
            << "\n[eq15 vs exact] translation stage: (x_c, y_c, p_z) error (px) "
            << d2.head<3>().transpose() * 440 << ", theta error (deg) "
            << d2.tail<3>().transpose() * kDegPerRad << "\n";
  EXPECT_GT(d1.head<3>().cwiseAbs().maxCoeff() * 440, 5.0);   // the centroid after the rotation
  EXPECT_GT(d1.tail<3>().cwiseAbs().maxCoeff() * kDegPerRad, 0.05);
  EXPECT_GT(d2.head<3>().cwiseAbs().maxCoeff() * 440, 1.0);
}

TEST(Prediction, PlanningWithEq15LandsFarFromTheDesiredImage) {
  const Task t = test1Like();
  PlannerSettings s = paperSettings();
  s.model = PredictionModel::FixedInteraction;
  const PlanResult lin = TrajectoryPlanner(s).plan(t.problem, PlanMode::Decoupled);
  const PlanResult lin6 = TrajectoryPlanner(s).plan(t.problem, PlanMode::Coupled);
  std::cout << "[eq15 planning, Test-1-like] decoupled: max point error " << lin.max_pixel_error
            << " px; coupled: " << lin6.max_pixel_error << " px (exact model: < 0.05 px)\n";
  EXPECT_NE(lin.status, PlanStatus::Reached);
  EXPECT_NE(lin6.status, PlanStatus::Reached);
  EXPECT_GT(lin.max_pixel_error, 1.0);
  EXPECT_GT(lin6.max_pixel_error, 5.0);
}

// ---- Depth estimate ------------------------------------------------------------------------

TEST(DepthEstimate, LateralMotionGivesExactDepthOnSyntheticScenes) {
  std::mt19937_64 rng(17);
  for (int k = 0; k < 50; ++k) {
    const Pose cMo = vservo::testing::randomPose(rng, 0.05, 0.6) * frontoParallel(0, 0, 0.4);
    Points3x4 cP = transform(cMo, squareModel());
    for (double b : {0.05, 0.1, -0.05}) {
      Points3x4 after = cP;
      after.row(0).array() -= b;  // camera moved by +b along its x axis
      const DepthEstimate d = estimateDepthFromLateralMotion(projectPoints(cP), projectPoints(after), b);
      ASSERT_EQ(d.status, DepthEstimateStatus::Ok);
      EXPECT_LT((d.Z - cP.row(2).transpose()).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

TEST(DepthEstimate, WrongDirectionAndBadInputAreReported) {
  const Points3x4 cP = transform(frontoParallel(0, 0, 0.4), squareModel());
  Points3x4 after = cP;
  after.row(0).array() -= 0.05;
  // Swapping before/after (or the sign of b) gives negative depths: a status, not a number.
  EXPECT_EQ(estimateDepthFromLateralMotion(projectPoints(after), projectPoints(cP), 0.05).status,
            DepthEstimateStatus::DepthOutOfRange);
  Points4 nan = projectPoints(cP);
  nan(0, 2) = kNaN;
  EXPECT_EQ(estimateDepthFromLateralMotion(nan, projectPoints(after), 0.05).status,
            DepthEstimateStatus::NotFinite);
  EXPECT_THROW(estimateDepthFromLateralMotion(projectPoints(cP), projectPoints(after), 0.0),
               InvalidArgument);
}

TEST(DepthEstimate, NoiseStatisticsAgreeWithFirstOrderPrediction) {
  for (double b : {0.05, 0.10})
    for (double sigma : {0.5, 1.0}) {
      DepthNoiseStudy st;
      st.baseline_m = b;
      st.pixel_sigma = sigma;
      st.trials = 20000;
      const DepthNoiseStats r = depthNoiseStatistics(st);
      std::cout << "[depth noise] b = " << b * 100 << " cm, sigma = " << sigma
                << " px, Z = 0.4 m: bias " << r.mean_error_m * 1000 << " mm, std "
                << r.std_error_m * 1000 << " mm (first order " << r.predicted_std_m * 1000
                << " mm), max |err| " << r.max_abs_error_m * 1000 << " mm, 4-point mean std "
                << r.mean_depth_std_m * 1000 << " mm, failures " << r.failures << "\n";
      EXPECT_EQ(r.failures, 0);
      EXPECT_NEAR(r.std_error_m, r.predicted_std_m, 0.05 * r.predicted_std_m);
      // Four independent points: the mean's std is about half the per-point std.
      EXPECT_NEAR(r.mean_depth_std_m, 0.5 * r.std_error_m, 0.1 * r.std_error_m);
      // 1/x is convex: the estimate is biased high by about Z (sigma_d / d)^2.
      EXPECT_GT(r.mean_error_m, 0.0);
    }
}

// ---- Planner -------------------------------------------------------------------------------

TEST(Planner, PureRotationTaskIsReachedExactly) {
  const Pose cMo = frontoParallel(0.01, -0.06, 0.4);
  const Pose c0Mcd = poseFromTranslationRotationVector(Vector3d::Zero(), Vector3d(0.15, -0.2, 0.5));
  const Task t = makeTask(cMo, c0Mcd.inverse() * cMo);
  const PlanResult r = TrajectoryPlanner(paperSettings()).plan(t.problem, PlanMode::Decoupled);
  ASSERT_EQ(r.status, PlanStatus::Reached) << r.message;
  EXPECT_LT(r.final_feature_error.cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(r.max_pixel_error, 0.05);
  // The rotation stage does it all; the translation stage stays (near) zero.
  EXPECT_LT(r.plan.stages[1].v_m.cwiseAbs().maxCoeff(), 1e-6);
  const Pose cdMc = t.c0Mcd.inverse() * r.plan.displacementAt(r.plan.duration());
  EXPECT_LT(rotationAngle(cdMc.linear()), 1e-6);
}

TEST(Planner, PureTranslationTaskIsReachedExactly) {
  const Pose cMo = frontoParallel(0.01, -0.06, 0.4);
  const Pose cdMo = frontoParallel(-0.02, -0.03, 0.33);
  const Task t = makeTask(cMo, cdMo);
  const PlanResult r = TrajectoryPlanner(paperSettings()).plan(t.problem, PlanMode::Decoupled);
  ASSERT_EQ(r.status, PlanStatus::Reached) << r.message;
  EXPECT_LT(r.final_feature_error.cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(r.max_pixel_error, 0.05);
  EXPECT_LT(r.plan.stages[0].v_m.cwiseAbs().maxCoeff(), 1e-6);
  const Pose cdMc = t.c0Mcd.inverse() * r.plan.displacementAt(r.plan.duration());
  EXPECT_LT(cdMc.translation().norm(), 1e-6);
}

TEST(Planner, Test1LikeCombinedTaskIsReachedByDecoupledAndCoupledPlans) {
  const Task t = test1Like();
  const TrajectoryPlanner planner(paperSettings());
  for (PlanMode mode : {PlanMode::Decoupled, PlanMode::Coupled}) {
    const PlanResult r = planner.plan(t.problem, mode);
    ASSERT_EQ(r.status, PlanStatus::Reached) << r.message;
    EXPECT_LT(r.final_feature_error.cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_LT(r.max_pixel_error, 0.05);
    // The camera ends at the desired pose.
    const Pose cdMc = t.c0Mcd.inverse() * r.plan.displacementAt(r.plan.duration());
    EXPECT_LT(cdMc.translation().norm(), 1e-5);
    EXPECT_LT(rotationAngle(cdMc.linear()), 1e-5);
    // The plan as data: twist zero at the ends, peaks within the bounds.
    EXPECT_EQ(r.plan.twistAt(0.0), Twist::Zero());
    EXPECT_EQ(r.plan.twistAt(r.plan.duration()), Twist::Zero());
    for (const PlannedStage& s : r.plan.stages)
      EXPECT_TRUE((s.v_m.cwiseAbs().array() <= paperSettings().max_twist.array() + 1e-12).all());
    std::cout << "[Test-1-like, " << (mode == PlanMode::Decoupled ? "decoupled" : "coupled")
              << "] total " << r.wall_time_s * 1000 << " ms;";
    for (const StageReport& s : r.stages)
      std::cout << " " << s.name << ": " << s.solver_status << ", " << s.iterations << " it, "
                << s.wall_time_s * 1000 << " ms, v_m = (" << s.v_m.transpose() << ")";
    std::cout << "\n";
  }
}

TEST(Planner, PlanTwistIntegratesToThePredictedDisplacement) {
  // Playing Plan::twistAt with exact body-twist steps reproduces Plan::displacementAt.
  const Task t = test1Like();
  const PlanResult r = TrajectoryPlanner(paperSettings()).plan(t.problem, PlanMode::Decoupled);
  ASSERT_EQ(r.status, PlanStatus::Reached);
  Pose M = Pose::Identity();
  const double dt = 1e-3;
  for (double time = 0.0; time < r.plan.duration() - 1e-12; time += dt)
    M = integrateBodyTwist(M, r.plan.twistAt(time + 0.5 * dt), dt);  // midpoint rule
  const Pose D = r.plan.displacementAt(r.plan.duration());
  EXPECT_LT((M.translation() - D.translation()).norm(), 1e-6);
  EXPECT_LT(rotationAngle(M.linear().transpose() * D.linear()), 1e-6);
}

TEST(Planner, ActiveWorkspaceConstraintIsRespectedAtEverySampleAndChangesThePlan) {
  const Pose cMo = frontoParallel(0.01, -0.06, 0.4);
  const Pose cdMo = frontoParallel(-0.05, -0.03, 0.33);  // needs about 0.077 m of travel
  Task t = makeTask(cMo, cdMo);
  const TrajectoryPlanner planner(paperSettings());
  const PlanResult free = planner.plan(t.problem, PlanMode::Decoupled);
  ASSERT_EQ(free.status, PlanStatus::Reached);

  SphereWorkspace sphere(t.problem.bMc0.translation(), 0.05);
  t.problem.constraints = {&sphere};
  const PlanResult r = planner.plan(t.problem, PlanMode::Decoupled);
  EXPECT_EQ(r.status, PlanStatus::NotReached) << r.message;  // the target lies outside the sphere
  EXPECT_GE(r.min_constraint_margin, -1e-6);
  EXPECT_LT(r.min_constraint_margin, 1e-5);  // active
  EXPECT_NE(r.stages[1].tightest_constraint.find("workspace_radius"), std::string::npos);
  EXPECT_GT((r.plan.stages[1].v_m - free.plan.stages[1].v_m).norm(), 1e-3);
  // Independent check at the planner's samples and at a 10x denser sampling.
  EXPECT_GE(independentMargin(sphere, t.problem, r.plan, planSampleTimes(r.plan, 40)), -1e-6);
  EXPECT_GE(independentMargin(sphere, t.problem, r.plan, planSampleTimes(r.plan, 400)), -1e-6);
}

TEST(Planner, ActiveConstraintInTheMiddleOfACoupledTrajectoryIsRespected) {
  // A screw motion (69 deg about the optical axis with an 8 cm sideways move) bulges off the
  // chord; a box face that the end point respects but the bulge would cross.
  const Pose cMo = frontoParallel(0.01, -0.06, 0.4);
  const Pose c0Mcd = poseFromTranslationRotationVector({0.08, 0.0, 0.0}, {0.0, 0.0, 1.2});
  const Task t = makeTask(cMo, c0Mcd.inverse() * cMo);
  const TrajectoryPlanner planner(paperSettings());
  const PlanResult free = planner.plan(t.problem, PlanMode::Coupled);
  ASSERT_EQ(free.status, PlanStatus::Reached) << free.message;
  // Extent of the free path along each base axis, and where it ends.
  Vector3d lo = Vector3d::Constant(1e9), hi = Vector3d::Constant(-1e9);
  for (int k = 0; k <= 400; ++k) {
    const Vector3d p = (t.problem.bMc0 * free.plan.displacementAt(10.0 * k / 400)).translation();
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vector3d p0 = t.problem.bMc0.translation();
  const Vector3d pend = free.bMc_final.translation();
  int axis = -1;
  double best = 0.0;  // the axis where the path overshoots both its start and its end most
  for (int a = 0; a < 3; ++a) {
    const double over = hi(a) - std::max(p0(a), pend(a));
    if (over > best) best = over, axis = a;
  }
  ASSERT_GE(axis, 0) << "the free path does not bulge";
  ASSERT_GT(best, 1e-3);
  Vector3d blo = Vector3d::Constant(-10), bhi = Vector3d::Constant(10);
  bhi(axis) = std::max(p0(axis), pend(axis)) + 0.5 * best;
  BoxWorkspace box(blo, bhi);
  Task tc = t;
  tc.problem.constraints = {&box};
  // The end point itself is inside the box.
  ASSERT_LT(pend(axis), bhi(axis));
  const PlanResult r = planner.plan(tc.problem, PlanMode::Coupled);
  ASSERT_NE(r.status, PlanStatus::SolverFailed) << r.message;
  ASSERT_NE(r.status, PlanStatus::Infeasible) << r.message;
  EXPECT_GE(r.min_constraint_margin, -1e-6);
  // Active: the smooth-maximum aggregation (the default) keeps at most aggregation_slack of the
  // bound's range (here 20 m: 2 cm) on the safe side; the exact per-sample form is tight.
  EXPECT_LT(r.min_constraint_margin, planner.settings().aggregation_slack * 20.0 + 1e-6);
  EXPECT_GE(independentMargin(box, tc.problem, r.plan, planSampleTimes(r.plan, 40)), -1e-6);
  {
    PlannerSettings exact = paperSettings();
    exact.constraint_aggregation = ConstraintAggregation::PerSample;
    const PlanResult re = TrajectoryPlanner(exact).plan(tc.problem, PlanMode::Coupled);
    EXPECT_GE(re.min_constraint_margin, -1e-6);
    EXPECT_LT(re.min_constraint_margin, 1e-5);
  }
  EXPECT_GT((r.plan.stages[0].v_m - free.plan.stages[0].v_m).norm(), 1e-4);
  std::cout << "[mid-trajectory box] overshoot " << best * 1000 << " mm on axis " << axis
            << ", constrained plan error " << r.max_pixel_error << " px, status "
            << toString(r.status) << "\n";
}

TEST(Planner, TaskWhoseOnlySolutionViolatesARollLimitIsNotReached) {
  // Test-1-like needs about -33 deg about the optical axis; a +-10 deg roll limit forbids it.
  Task t = test1Like();
  RollLimit roll(t.problem.bMc0.linear(), 10.0 * kRadPerDeg);
  t.problem.constraints = {&roll};
  const PlanResult r = TrajectoryPlanner(paperSettings()).plan(t.problem, PlanMode::Decoupled);
  EXPECT_EQ(r.status, PlanStatus::NotReached) << r.message;
  EXPECT_GT(r.max_pixel_error, 1.0);
  EXPECT_GE(r.min_constraint_margin, -1e-6);
  // Active within the aggregation's conservatism (aggregation_slack x the 20 deg range).
  EXPECT_LT(r.stages[0].min_constraint_margin, 1e-3 * 20.0 * kRadPerDeg + 1e-6);
}

TEST(Planner, ConstraintNoTrajectoryCanMeetIsInfeasible) {
  // The k-th sample must be k * 5 cm from the start: 2 m at t_f, beyond what the bounds allow,
  // and a rotation stage cannot move the camera at all.
  Task t = test1Like();
  MinimumProgress progress(0.05);
  t.problem.constraints = {&progress};
  const PlanResult r = TrajectoryPlanner(paperSettings()).plan(t.problem, PlanMode::Decoupled);
  EXPECT_EQ(r.status, PlanStatus::Infeasible) << r.message;
  EXPECT_LT(r.min_constraint_margin, -1e-3);
  EXPECT_EQ(r.stages.size(), 1u);  // stops after the failing stage
}

TEST(Planner, InitialPoseOutsideTheWorkspaceIsInfeasibleAndNamed) {
  Task t = test1Like();
  SphereWorkspace sphere(Vector3d::Zero(), 0.3);  // the camera starts 0.64 m from the base
  t.problem.constraints = {&sphere};
  const PlanResult r = TrajectoryPlanner(paperSettings()).plan(t.problem, PlanMode::Decoupled);
  EXPECT_EQ(r.status, PlanStatus::Infeasible);
  EXPECT_NE(r.message.find("initial pose violates workspace_radius"), std::string::npos) << r.message;
  EXPECT_TRUE(r.stages.empty());
}

TEST(Planner, UnevaluableConstraintIsAStatusNotAnException) {
  const Pose cMo = frontoParallel(0.01, -0.06, 0.4);
  const Pose cdMo = frontoParallel(-0.05, -0.03, 0.33);
  Task t = makeTask(cMo, cdMo);
  Unreachable reach(t.problem.bMc0.translation(), 0.03);  // the goal is 0.077 m away
  t.problem.constraints = {&reach};
  PlanResult r;
  ASSERT_NO_THROW(r = TrajectoryPlanner(paperSettings()).plan(t.problem, PlanMode::Decoupled));
  EXPECT_NE(r.status, PlanStatus::Reached) << r.message;
  for (const PlannedStage& s : r.plan.stages) EXPECT_TRUE(s.v_m.allFinite());
}

TEST(Planner, Test3HalfTurnNeedsLongerThanThePapersTenSeconds) {
  // |w_z| <= 0.3 rad/s with a 10 s half-sine turns at most 0.3 * 20/pi = 1.91 rad = 109 deg.
  const Pose cMo = pnp(kTest3Initial), cdMo = pnp(kTest3Desired);
  const Task t = makeTask(cMo, cdMo);
  PlannerSettings s = paperSettings();
  const PlanResult r10 = TrajectoryPlanner(s).plan(t.problem, PlanMode::Decoupled);
  EXPECT_EQ(r10.status, PlanStatus::NotReached) << r10.message;
  EXPECT_NEAR(std::abs(r10.plan.stages[0].v_m(5)), 0.3, 1e-6);  // saturated
  EXPECT_GT(r10.max_pixel_error, 20.0);
  s.profile.t_f = 20.0;
  const PlanResult c20 = TrajectoryPlanner(s).plan(t.problem, PlanMode::Coupled);
  EXPECT_EQ(c20.status, PlanStatus::Reached) << c20.message;
  const PlanResult d20 = TrajectoryPlanner(s).plan(t.problem, PlanMode::Decoupled);
  EXPECT_NE(d20.status, PlanStatus::SolverFailed) << d20.message;
  EXPECT_LT(d20.max_pixel_error, 10.0);
  std::cout << "[Test 3, PnP task] t_f = 10 s decoupled: " << toString(r10.status) << ", "
            << r10.max_pixel_error << " px; t_f = 20 s coupled: " << toString(c20.status) << ", "
            << c20.max_pixel_error << " px; t_f = 20 s decoupled: " << toString(d20.status)
            << ", " << d20.max_pixel_error << " px (decoupling residual), w_z peak "
            << d20.plan.stages[0].v_m(5) << " rad/s\n";
}

TEST(Planner, ATurnBeyondTheBoundsIsDiagnosedBeforeSolvingWithTheTfThatFits) {
  // 125 deg about the optical axis: |w_z| <= 0.3 rad/s over a 10 s half-sine turns at most
  // 0.3 * 20 / pi rad = 109.4 deg; the turn needs |w_z| = 2.1817 / 6.3662 = 0.3427 rad/s, so
  // t_f >= 10 * 0.3427 / 0.3 = 11.42 s.
  const Pose cMo = frontoParallel(0.0, 0.0, 0.4);
  const Pose c0Mcd = poseFromTranslationRotationVector(Vector3d::Zero(), Vector3d(0.0, 0.0, 125.0 * kRadPerDeg));
  const Task t = makeTask(cMo, c0Mcd.inverse() * cMo);
  PlannerSettings s = paperSettings();
  const PlanResult r = TrajectoryPlanner(s).plan(t.problem, PlanMode::Decoupled);
  ASSERT_EQ(r.stages.size(), 2u);
  const StageReport& rot = r.stages[0];
  EXPECT_NEAR(std::abs(rot.required_v_m(5)), 125.0 * kRadPerDeg / (20.0 / kPi), 1e-6);
  EXPECT_EQ(rot.bound_note,
            "stage rotation at the w_z bound: the image asks for a turn of 125 deg about the camera's z axis, and "
            "half_sine over t_f_s = 10 at |w_z| <= 0.3 rad/s turns at most 109.4 deg: t_f_s >= 11.5 needed (or "
            "max_twist w_z >= 0.343 rad/s)");
  // The solver saturates w_z (and may push the other turn components to their bounds while it
  // trades the residual between the features): w_z is among the components at a bound.
  EXPECT_NE(std::find(rot.at_bound.begin(), rot.at_bound.end(), "w_z"), rot.at_bound.end())
      << ::testing::PrintToString(rot.at_bound) << " v_m " << rot.v_m.transpose();
  EXPECT_NE(r.status, PlanStatus::Reached);
  EXPECT_NE(r.message.find("; cause: stage rotation at the w_z bound"), std::string::npos) << r.message;
  // The suggested t_f fits: reached, and nothing to say.
  s.profile.t_f = 11.5;
  const PlanResult ok = TrajectoryPlanner(s).plan(t.problem, PlanMode::Decoupled);
  EXPECT_EQ(ok.status, PlanStatus::Reached) << ok.message;
  EXPECT_EQ(ok.stages[0].bound_note, "");
  EXPECT_TRUE(ok.stages[0].at_bound.empty());
  // Within the bounds the unbounded peaks are the plan's own.
  EXPECT_LT((ok.stages[0].required_v_m - ok.stages[0].v_m).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(Planner, PaperTest1RebuiltByPnpOfBothImages) {
  // Both Table II images through PnP of the square model: the desired pose is slightly tilted,
  // so the decoupled plan leaves a residual that the coupled plan does not.
  const Task t = makeTask(pnp(kTest1Initial), pnp(kTest1Desired));
  const TrajectoryPlanner planner(paperSettings());
  const PlanResult dec = planner.plan(t.problem, PlanMode::Decoupled);
  const PlanResult cou = planner.plan(t.problem, PlanMode::Coupled);
  std::cout << "[paper Test 1 via PnP] initial depths " << t.problem.c0P.row(2)
            << " m; decoupled: " << toString(dec.status) << ", " << dec.max_pixel_error
            << " px; coupled: " << toString(cou.status) << ", " << cou.max_pixel_error << " px\n";
  EXPECT_NE(dec.status, PlanStatus::SolverFailed);
  EXPECT_EQ(cou.status, PlanStatus::Reached) << cou.message;
  EXPECT_LT(cou.max_pixel_error, 0.05);
  EXPECT_LT(dec.max_pixel_error, 10.0);
}

TEST(Planner, SameInputGivesTheSamePlan) {
  Task t = test1Like();
  SphereWorkspace sphere(t.problem.bMc0.translation(), 0.5);
  t.problem.constraints = {&sphere};
  const TrajectoryPlanner planner(paperSettings());
  const PlanResult a = planner.plan(t.problem, PlanMode::Decoupled);
  const PlanResult b = planner.plan(t.problem, PlanMode::Decoupled);
  ASSERT_EQ(a.plan.stages.size(), b.plan.stages.size());
  for (std::size_t i = 0; i < a.plan.stages.size(); ++i) {
    EXPECT_EQ(a.plan.stages[i].v_m, b.plan.stages[i].v_m);  // bitwise
    EXPECT_EQ(a.stages[i].iterations, b.stages[i].iterations);
  }
}

TEST(Planner, PrintsNothing) {
  const Task t = test1Like();
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const PlanResult r = TrajectoryPlanner(paperSettings()).plan(t.problem, PlanMode::Coupled);
  const std::string out = ::testing::internal::GetCapturedStdout();
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(r.status, PlanStatus::Reached);
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
}

TEST(Planner, BadSettingsAndProblemsThrowNamingTheField) {
  const auto message = [](PlannerSettings s) {
    try {
      TrajectoryPlanner p(s);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  PlannerSettings s = paperSettings();
  s.samples_per_stage = 0;
  EXPECT_NE(message(s).find("samples_per_stage"), std::string::npos);
  s = paperSettings();
  s.max_twist(4) = -0.1;
  EXPECT_NE(message(s).find("max_twist[4]"), std::string::npos);
  s = paperSettings();
  s.profile.t_f = 0.0;
  EXPECT_NE(message(s).find("profile.t_f"), std::string::npos);
  s = paperSettings();
  s.feature_weights.tail<3>().setZero();
  EXPECT_NE(message(s).find("feature_weights"), std::string::npos);
  s = paperSettings();
  s.camera.fx = 0.0;
  EXPECT_NE(message(s).find("camera."), std::string::npos);

  const TrajectoryPlanner planner(paperSettings());
  Task t = test1Like();
  t.problem.c0P(2, 1) = -0.1;
  try {
    planner.plan(t.problem);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("c0P: point 2"), std::string::npos) << e.what();
  }
  t = test1Like();
  t.problem.constraints = {nullptr};
  EXPECT_THROW(planner.plan(t.problem), InvalidArgument);
}
