// Issue 24's laws alone (control/task.hpp, pbvs.hpp, two_half_d.hpp, gain.hpp): every interaction
// matrix against finite differences of its feature along a camera motion, the stacked task against
// point IBVS, the closed forms and path properties of PBVS and 2 1/2 D, statuses and errors.
// ViSP's agreement is tests/test_visp_tasks.cpp.
#include <cmath>
#include <functional>

#include "test_helpers.hpp"
#include "vservo/control/gain.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/control/pbvs.hpp"
#include "vservo/control/task.hpp"
#include "vservo/control/two_half_d.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"
#include "vservo/features/line.hpp"
#include "vservo/features/point.hpp"
#include "vservo/features/pose_features.hpp"
#include "vservo/geometry/homography.hpp"
#include "vservo/geometry/se3.hpp"

using namespace vservo;

// Expects `stmt` to throw `type` with `text` in its message.
#define EXPECT_THROW_MSG(stmt, type, text)                                                     \
  do {                                                                                         \
    try {                                                                                      \
      stmt;                                                                                    \
      ADD_FAILURE() << #stmt " did not throw";                                                 \
    } catch (const type& ex) {                                                                 \
      EXPECT_NE(std::string(ex.what()).find(text), std::string::npos) << ex.what();            \
    }                                                                                          \
  } while (0)

namespace {

const Pose kCMo = poseFromTranslationRotationVector({0.11, -0.07, 0.9}, Vector3d(0.3, -0.4, 0.9));
const Pose kCdMo = poseFromTranslationRotationVector({0.02, 0.01, 0.7}, Vector3d(0.05, 0.1, -0.2));

// Central differences of a feature s(cMo) along the camera twist cV: the camera moves by
// exp(cV dt) in its own frame, the target stays: c'Mo = exp(cV dt)^-1 cMo. Returns ds/dt per unit
// of each twist component (a rows x 6 matrix).
Eigen::MatrixXd numericInteraction(int rows, const std::function<Eigen::VectorXd(const Pose&)>& s) {
  const double h = 1e-6;
  Eigen::MatrixXd L(rows, 6);
  for (int j = 0; j < 6; ++j) {
    Twist v = Twist::Zero();
    v(j) = 1.0;
    const Pose plus = expSE3(v * h).inverse() * kCMo, minus = expSE3(-v * h).inverse() * kCMo;
    L.col(j) = (s(plus) - s(minus)) / (2 * h);
  }
  return L;
}

double maxDiff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).cwiseAbs().maxCoeff(); }

const Vector3d kOP(0.04, -0.03, 0.02);
const Vector4d kPlane1(0, 0, 1, 0), kPlane2(1, 0.2, 0, -0.05);

}  // namespace

TEST(FeatureInteraction, PointAndLogDepthAgainstFiniteDifferences) {
  auto xy = [](const Pose& M) {
    const Vector3d P = M * kOP;
    return Eigen::VectorXd(Vector2d(P.x() / P.z(), P.y() / P.z()));
  };
  const Vector3d P = kCMo * kOP;
  const Matrix26d L = pointInteractionMatrix(P.x() / P.z(), P.y() / P.z(), P.z());
  EXPECT_LT(maxDiff(L, numericInteraction(2, xy)), 1e-8);
  const double Zd = 0.7;
  auto logZ = [&](const Pose& M) {
    Eigen::VectorXd s(1);
    s(0) = std::log((M * kOP).z() / Zd);
    return s;
  };
  Eigen::Matrix<double, 1, 6> Lz;
  logDepthInteraction(P.x() / P.z(), P.y() / P.z(), P.z(), Lz);
  EXPECT_LT(maxDiff(Lz, numericInteraction(1, logZ)), 1e-8);
}

TEST(FeatureInteraction, LineAgainstFiniteDifferencesWithViSPsPlane) {
  auto line = [](const Pose& M) {
    LineFeature l;
    EXPECT_TRUE(projectLine(transformPlane(M, kPlane1), transformPlane(M, kPlane2), l));
    return Eigen::VectorXd(Vector2d(l.rho, l.theta));
  };
  LineFeature l;
  ASSERT_TRUE(projectLine(transformPlane(kCMo, kPlane1), transformPlane(kCMo, kPlane2), l));
  // the image line: two points of the 3D line project onto x cos + y sin = rho
  const Vector3d dir = kPlane1.head<3>().cross(kPlane2.head<3>());
  for (double t : {-0.3, 0.0, 0.4}) {
    const Vector3d oX = Vector3d(0.05, 0.0, 0.0) + t * dir;  // on both planes (x = 0.05, z = 0)
    ASSERT_NEAR(kPlane1.head<3>().dot(oX) + kPlane1(3), 0.0, 1e-15);
    ASSERT_NEAR(kPlane2.head<3>().dot(oX) + kPlane2(3), 0.0, 1e-15);
    const Vector3d X = kCMo * oX;
    EXPECT_NEAR(X.x() / X.z() * std::cos(l.theta) + X.y() / X.z() * std::sin(l.theta), l.rho, 1e-12);
    EXPECT_NEAR(l.plane.head<3>().dot(X) + l.plane(3), 0.0, 1e-12);  // the plane contains the line
  }
  EXPECT_LT(l.plane(3), 0.0);
  Matrix26d L;
  lineInteraction(l.rho, l.theta, l.plane, L);
  EXPECT_LT(maxDiff(L, numericInteraction(2, line)), 1e-8);
  // any plane of the line (D != 0) gives the same matrix
  const Vector4d other = 0.7 * transformPlane(kCMo, kPlane2) - 1.3 * transformPlane(kCMo, kPlane1);
  Matrix26d L2;
  lineInteraction(l.rho, l.theta, other, L2);
  EXPECT_LT(maxDiff(L, L2), 1e-12);
}

TEST(FeatureInteraction, TranslationsAndThetaUAgainstFiniteDifferences) {
  auto cdMc = [](const Pose& M) { return Pose(kCdMo * M.inverse()); };
  const Pose g = cdMc(kCMo);
  Eigen::Matrix<double, 3, 6> L;
  translationCdMcInteraction(g.linear(), L);
  EXPECT_LT(maxDiff(L, numericInteraction(3, [&](const Pose& M) { return Eigen::VectorXd(cdMc(M).translation()); })),
            1e-8);
  translationCMoInteraction(kCMo.translation(), L);
  EXPECT_LT(maxDiff(L, numericInteraction(3, [](const Pose& M) { return Eigen::VectorXd(M.translation()); })), 1e-8);
  thetaUInteraction(logSO3(g.linear()), true, L);
  EXPECT_LT(maxDiff(L, numericInteraction(3, [&](const Pose& M) { return Eigen::VectorXd(logSO3(cdMc(M).linear())); })),
            1e-8);
  thetaUInteraction(logSO3(g.linear().transpose()), false, L);
  EXPECT_LT(maxDiff(L, numericInteraction(3, [&](const Pose& M) {
                      return Eigen::VectorXd(logSO3(cdMc(M).linear().transpose()));
                    })),
            1e-8);
  // L_w (theta u) = theta u, at large and tiny angles
  for (const Vector3d tu : {Vector3d(0.3, -1.2, 2.5), Vector3d(1e-8, 0, 0), Vector3d::Zero().eval()})
    EXPECT_LT((thetaUInteractionBlock(tu, true) * tu - tu).norm(), 1e-14);
}

TEST(AdaptiveGain, ViSPsFormulaLimitsAndSlope) {
  const AdaptiveGain g = AdaptiveGain::adaptive(4.0, 0.4, 30.0);
  EXPECT_DOUBLE_EQ(g(0.0), 4.0);
  EXPECT_NEAR(g(1e3), 0.4, 1e-15);
  const double h = 1e-7;
  EXPECT_NEAR((g(h) - g(0.0)) / h, -30.0, 1e-4);
  EXPECT_NEAR(g(0.1), 3.6 * std::exp(-30.0 / 3.6 * 0.1) + 0.4, 1e-15);
  EXPECT_EQ(AdaptiveGain::constant(0.7)(123.0), 0.7);
  EXPECT_TRUE(g.validate().empty());
  EXPECT_NE(AdaptiveGain::adaptive(0.4, 4.0, 30.0).validate().find("lambda_0: must be >= lambda_inf"), std::string::npos);
  EXPECT_NE(AdaptiveGain::adaptive(4.0, 0.4, 0.0).validate().find("slope_0: must be > 0"), std::string::npos);
  EXPECT_NE(AdaptiveGain::adaptive(kNaN, 0.4, 1.0).validate().find("lambda_0"), std::string::npos);
  EXPECT_NE(AdaptiveGain::adaptive(1.0, 0.0, 1.0).validate().find("lambda_inf"), std::string::npos);
  EXPECT_NE(AdaptiveGain::adaptive(1.0, 0.5, -1.0).validate().find("slope_0"), std::string::npos);
  PointIbvsSettings s;
  s.adaptive = AdaptiveGain::adaptive(1.0, 2.0, 1.0);
  EXPECT_THROW(PointIbvs(s, 4), InvalidArgument);
}

namespace {
struct Points {
  Eigen::Matrix2Xd xy, xy_star;
  Eigen::VectorXd Z, Z_star;
  explicit Points(int n, double a) : xy(2, n), xy_star(2, n), Z(n), Z_star(n) {
    for (int i = 0; i < n; ++i) {
      const double t = kTwoPi * i / n;
      xy_star.col(i) << 0.1 * std::cos(t), 0.1 * std::sin(t);
      Z_star(i) = 0.75;
      xy.col(i) << 0.13 * std::cos(t + a) + 0.02, 0.11 * std::sin(t + a) - 0.01;
      Z(i) = 0.9 + 0.05 * i;
    }
  }
};
}  // namespace

TEST(Task, OnPointsGivesPointIbvsTwistTo1e12) {
  for (InverseMethod m : {InverseMethod::NormalEquations, InverseMethod::Svd, InverseMethod::DampedLeastSquares})
    for (InteractionAt at : {InteractionAt::Current, InteractionAt::Desired, InteractionAt::Mean})
      for (int n : {3, 4, 9}) {
        PointIbvsSettings ps;
        ps.lambda = 0.7;
        ps.interaction = at;
        ps.inverse.method = m;
        ps.inverse.damping = 0.01;
        PointIbvs ibvs(ps, n);
        TaskSettings ts;
        ts.features.assign(n, TaskFeatureKind::Point);
        ts.gain = AdaptiveGain::constant(0.7);
        ts.interaction = at;
        ts.inverse = ps.inverse;
        Task task(ts);
        for (double a : {0.0, 0.3, 1.2}) {
          const Points p(n, a);
          ibvs.setDesired(p.xy_star, p.Z_star);
          TaskFeatures d = task.makeFeatures(), cur = task.makeFeatures();
          for (int i = 0; i < n; ++i) {
            ASSERT_EQ(d.setPoint(i, p.xy_star(0, i), p.xy_star(1, i), p.Z_star(i)), StepStatus::Ok);
            ASSERT_EQ(cur.setPoint(i, p.xy(0, i), p.xy(1, i), p.Z(i)), StepStatus::Ok);
          }
          task.setDesired(d);
          Twist v1, v2;
          ASSERT_EQ(ibvs.step(p.xy, p.Z, v1), StepStatus::Ok);
          ASSERT_EQ(task.step(cur, v2), StepStatus::Ok);
          EXPECT_LT((v1 - v2).cwiseAbs().maxCoeff(), 1e-12) << toString(m) << " " << toString(at) << " n " << n;
          EXPECT_LT((ibvs.error() - task.error()).cwiseAbs().maxCoeff(), 1e-15);
        }
      }
}

TEST(Task, LineThetaErrorIsWrapped) {
  TaskSettings ts;
  ts.features = {TaskFeatureKind::Line, TaskFeatureKind::Line, TaskFeatureKind::Line};
  Task task(ts);
  TaskFeatures d = task.makeFeatures(), cur = task.makeFeatures();
  const double th[3] = {kPi - 0.01, -kPi + 0.02, 0.5};
  const double th_cur[3] = {-kPi + 0.01, kPi - 0.03, 0.4};
  for (int i = 0; i < 3; ++i) {
    LineFeature l;
    l.rho = 0.1 * i;
    l.theta = th[i];
    l.plane << std::cos(i), std::sin(i), 0.3, -0.8;
    d.setLine(i, l);
    l.theta = th_cur[i];
    l.rho += 0.01;
    cur.setLine(i, l);
  }
  task.setDesired(d);
  Twist v;
  task.step(cur, v);
  EXPECT_NEAR(task.error()(1), 0.02, 1e-12);
  EXPECT_NEAR(task.error()(3), -0.05, 1e-12);
  EXPECT_NEAR(task.error()(5), -0.1, 1e-12);
  EXPECT_NEAR(task.error()(0), 0.01, 1e-15);
}

TEST(Task, BadSettingsAndDesiredFeaturesAreRefusedWithTheirReason) {
  TaskSettings ts;
  EXPECT_THROW_MSG(Task{ts}, InvalidArgument, "features: a task needs at least one feature");
  ts.features = {TaskFeatureKind::Point};
  ts.gain = AdaptiveGain::adaptive(1.0, 2.0, 3.0);
  EXPECT_THROW_MSG(Task{ts}, InvalidArgument, "gain.lambda_0: must be >= lambda_inf");
  ts.gain = AdaptiveGain::constant(0.5);
  ts.features.assign(kMaxTaskRows, TaskFeatureKind::Point);
  EXPECT_THROW_MSG(Task{ts}, InvalidArgument, "more than the 1024 a task takes");

  ts.features = {TaskFeatureKind::Point, TaskFeatureKind::ThetaUCdRc, TaskFeatureKind::Line,
                 TaskFeatureKind::LogDepth};
  Task task(ts);
  TaskFeatures d = task.makeFeatures();
  EXPECT_EQ(d.setLine(0, LineFeature{}), StepStatus::InvalidInput);  // feature 0 is a point
  EXPECT_EQ(d.setPoint(7, 0, 0, 1), StepStatus::InvalidInput);
  EXPECT_EQ(d.setPoint(-1, 0, 0, 1), StepStatus::InvalidInput);
  EXPECT_THROW_MSG(task.setDesired(d), InvalidArgument, "feature 0 (point) is not set");
  d.setPoint(0, 0.1, 0.0, -1.0);
  LineFeature l;
  d.setLine(2, l);
  d.setLogDepth(3, 0, 0, 0.8, 1.0);
  EXPECT_THROW_MSG(task.setDesired(d), InvalidArgument, "feature 0 (point): depth Z* = -1 m must be > 0");
  d.setPoint(0, 0.1, 0.0, 1.0);
  d.setThetaUVector(1, Vector3d(0.1, 0, 0));
  EXPECT_THROW_MSG(task.setDesired(d), InvalidArgument, "feature 1 (theta_u_cdRc) must be zero");
  d.setThetaUVector(1, Vector3d::Zero());
  l.plane(3) = 0.0;
  d.setLine(2, l);
  EXPECT_THROW_MSG(task.setDesired(d), InvalidArgument, "the plane passes through the camera centre");
  l.plane(3) = -1.0;
  d.setLine(2, l);
  d.setPoint(0, kNaN, 0.0, 1.0);
  EXPECT_THROW_MSG(task.setDesired(d), InvalidArgument, "feature 0 (point) is not finite");
  d.setPoint(0, 0.1, 0.0, 1.0);
  EXPECT_NO_THROW(task.setDesired(d));
  TaskSettings other;
  other.features = {TaskFeatureKind::Point};
  EXPECT_THROW_MSG(task.setDesired(Task(other).makeFeatures()), InvalidArgument, "not made for this task");
}

TEST(Task, StepStatusesAndZeroTwist) {
  TaskSettings ts;
  ts.features = {TaskFeatureKind::Point, TaskFeatureKind::Point, TaskFeatureKind::Line, TaskFeatureKind::LogDepth,
                 TaskFeatureKind::ThetaUCdRc};
  Task task(ts);
  TaskFeatures cur = task.makeFeatures();
  Twist v = Twist::Constant(3.0);
  EXPECT_EQ(task.step(cur, v), StepStatus::InvalidInput);  // no desired
  EXPECT_TRUE(v.isZero());
  TaskFeatures d = task.makeFeatures();
  LineFeature l;
  l.rho = 0.05;
  l.plane << 0.1, 0.2, 1.0, -0.9;
  d.setPoint(0, 0.1, 0.1, 0.8);
  d.setPoint(1, -0.1, 0.05, 0.8);
  d.setLine(2, l);
  d.setLogDepth(3, 0.0, 0.0, 0.8, 1.0);
  task.setDesired(d);
  auto good = [&] {
    TaskFeatures c = task.makeFeatures();
    c.setPoint(0, 0.12, 0.09, 0.9);
    c.setPoint(1, -0.08, 0.06, 0.85);
    LineFeature lc = l;
    lc.theta = 0.1;
    c.setLine(2, lc);
    c.setLogDepth(3, 0.01, 0.0, 0.9, 0.9 / 0.8);
    c.setThetaU(4, expSO3(Vector3d(0.1, -0.2, 0.3)));
    return c;
  };
  cur = good();
  EXPECT_EQ(task.step(cur, v), StepStatus::Ok);
  EXPECT_FALSE(v.isZero());
  EXPECT_DOUBLE_EQ(task.gainUsed(), 0.5);
  cur.clear();
  v.setConstant(3.0);
  EXPECT_EQ(task.step(cur, v), StepStatus::InvalidInput);  // unset features
  EXPECT_TRUE(v.isZero());
  cur = good();
  cur.setPoint(1, -0.08, 0.06, -0.85);
  EXPECT_EQ(task.step(cur, v), StepStatus::FeatureLost);
  cur = good();
  cur.setLogDepth(3, 0.0, 0.0, 0.9, 0.0);
  EXPECT_EQ(task.step(cur, v), StepStatus::FeatureLost);
  cur = good();
  LineFeature through = l;
  through.plane(3) = 1e-9;
  cur.setLine(2, through);
  EXPECT_EQ(task.step(cur, v), StepStatus::FeatureLost);
  cur = good();
  cur.setThetaU(4, Matrix3d::Constant(kNaN));
  EXPECT_EQ(task.step(cur, v), StepStatus::NotFinite);
  cur = good();
  cur.setPoint(0, 0.12, kInf, 0.9);
  v.setConstant(3.0);
  EXPECT_EQ(task.step(cur, v), StepStatus::NotFinite);
  EXPECT_TRUE(v.isZero());
  EXPECT_TRUE(std::isnan(task.gainUsed()));
  TaskSettings other;
  other.features = {TaskFeatureKind::Point};
  EXPECT_EQ(task.step(Task(other).makeFeatures(), v), StepStatus::InvalidInput);
  // two points only and a line cannot fix six velocities... but 7 rows of rank 6 can; rank 2:
  TaskSettings pts;
  pts.features = {TaskFeatureKind::Point, TaskFeatureKind::Point, TaskFeatureKind::Point};
  Task t3(pts);
  TaskFeatures d3 = t3.makeFeatures(), c3 = t3.makeFeatures();
  for (int i = 0; i < 3; ++i) {
    d3.setPoint(i, 0.1 * i, 0.0, 1.0);
    c3.setPoint(i, 0.05, 0.05, 1.0);  // three coincident points: rank 2
  }
  t3.setDesired(d3);
  EXPECT_EQ(t3.step(c3, v), StepStatus::Singular);
  EXPECT_TRUE(v.isZero());
}

TEST(Task, AdaptiveGainIsEvaluatedOnTheInfinityNormOfLPlusE) {
  TaskSettings ts;
  ts.features = {TaskFeatureKind::Point, TaskFeatureKind::Point, TaskFeatureKind::Point, TaskFeatureKind::Point};
  ts.gain = AdaptiveGain::adaptive(4.0, 0.4, 30.0);
  Task task(ts);
  const Points p(4, 0.4);
  TaskFeatures d = task.makeFeatures(), c = task.makeFeatures();
  for (int i = 0; i < 4; ++i) {
    d.setPoint(i, p.xy_star(0, i), p.xy_star(1, i), p.Z_star(i));
    c.setPoint(i, p.xy(0, i), p.xy(1, i), p.Z(i));
  }
  task.setDesired(d);
  Twist v;
  ASSERT_EQ(task.step(c, v), StepStatus::Ok);
  const Vector6d x = task.interactionMatrix().completeOrthogonalDecomposition().solve(task.error());
  EXPECT_NEAR(task.gainUsed(), ts.gain(x.cwiseAbs().maxCoeff()), 1e-12);
  EXPECT_LT((v + task.gainUsed() * x).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Pbvs, ClosedFormsOfBothErrors) {
  for (PbvsError err : {PbvsError::CdMc, PbvsError::CMo}) {
    PbvsSettings s;
    s.error = err;
    s.gain = AdaptiveGain::constant(0.8);
    Pbvs pbvs(s);
    pbvs.setDesired(kCdMo);
    Twist v;
    ASSERT_EQ(pbvs.step(kCMo, v), StepStatus::Ok);
    const Pose cdMc = kCdMo * kCMo.inverse();
    const Vector3d tu = logSO3(cdMc.linear());
    EXPECT_LT((v.tail<3>() + 0.8 * tu).norm(), 1e-12) << toString(err);
    Vector3d v_expected;
    if (err == PbvsError::CdMc)
      v_expected = -0.8 * cdMc.linear().transpose() * cdMc.translation();
    else
      v_expected = -0.8 * ((kCdMo.translation() - kCMo.translation()) + kCMo.translation().cross(tu));
    EXPECT_LT((v.head<3>() - v_expected).norm(), 1e-12) << toString(err);
  }
}

namespace {
// Runs a law with small steps and returns the largest distance of a path (a point per step) from
// the straight segment between its ends, relative to the segment's length.
double straightness(const std::vector<Vector3d>& path) {
  const Vector3d a = path.front(), b = path.back(), d = (b - a).normalized();
  double worst = 0.0;
  for (const Vector3d& p : path) worst = std::max(worst, ((p - a) - (p - a).dot(d) * d).norm());
  return worst / (b - a).norm();
}
}  // namespace

TEST(Pbvs, CdMcMovesTheCameraOnAStraightLineCMoTheTarget) {
  for (PbvsError err : {PbvsError::CdMc, PbvsError::CMo}) {
    PbvsSettings s;
    s.error = err;
    s.gain = AdaptiveGain::constant(1.0);
    Pbvs pbvs(s);
    pbvs.setDesired(kCdMo);
    Pose wMc = Pose::Identity();
    const Pose wMo = kCMo;
    std::vector<Vector3d> camera, target;
    for (int k = 0; k < 6000; ++k) {
      const Pose cMo = wMc.inverse() * wMo;
      camera.push_back(wMc.translation());
      target.push_back(cMo.translation());
      Twist v;
      ASSERT_EQ(pbvs.step(cMo, v), StepStatus::Ok);
      wMc = integrateBodyTwist(wMc, v, 1e-3);
    }
    const double cam = straightness(camera), tgt = straightness(target);
    // straight to O(dt) (the twist is held over each 1 ms step: 1.4e-4 measured); the other path
    // bends by more than 1 %
    if (err == PbvsError::CdMc) {
      EXPECT_LT(cam, 1e-3);
      EXPECT_GT(tgt, 1e-2);
    } else {
      EXPECT_LT(tgt, 1e-3);
      EXPECT_GT(cam, 1e-2);
    }
    EXPECT_LT(pbvs.error().norm(), 1e-2);
  }
}

TEST(Pbvs, BadPosesAndSettings) {
  PbvsSettings s;
  s.gain.lambda_0 = -1.0;
  EXPECT_THROW_MSG(Pbvs{s}, InvalidArgument, "gain.lambda_0");
  Pbvs pbvs({});
  Twist v = Twist::Constant(1.0);
  EXPECT_EQ(pbvs.step(kCMo, v), StepStatus::InvalidInput);
  EXPECT_TRUE(v.isZero());
  Pose bad = kCdMo;
  bad.linear() *= 1.1;
  EXPECT_THROW_MSG(pbvs.setDesired(bad), InvalidArgument, "is not a rotation");
  pbvs.setDesired(kCdMo);
  EXPECT_EQ(pbvs.step(bad, v), StepStatus::InvalidInput);
  Pose nan = kCMo;
  nan.translation().x() = kNaN;
  EXPECT_EQ(pbvs.step(nan, v), StepStatus::NotFinite);
  EXPECT_TRUE(v.isZero());
  EXPECT_EQ(pbvs.step(kCMo, v), StepStatus::Ok);
}

TEST(TwoHalfD, RotationDecoupledAndStraightImagePath) {
  TwoHalfDSettings s;
  s.gain = AdaptiveGain::constant(1.0);
  TwoHalfD law(s);
  const Vector3d Pd = kCdMo * kOP;
  law.setDesired(Pd.head<2>() / Pd.z(), Pd.z());
  Pose wMc = Pose::Identity();
  const Pose wMo = kCMo;
  std::vector<Vector3d> image;
  for (int k = 0; k < 6000; ++k) {
    const Pose cMo = wMc.inverse() * wMo;
    const Vector3d P = cMo * kOP;
    image.push_back(Vector3d(P.x() / P.z(), P.y() / P.z(), std::log(P.z() / Pd.z())));
    Twist v;
    ASSERT_EQ(law.stepFromPose(cMo, kCdMo, kOP, v), StepStatus::Ok);
    const Vector3d tu = logSO3((kCdMo * cMo.inverse()).linear());
    ASSERT_LT((v.tail<3>() + tu).norm(), 1e-12);
    wMc = integrateBodyTwist(wMc, v, 1e-3);
  }
  // (x, y, log Z/Z*) moves on a straight line (to O(dt)): the image path of the point is straight
  EXPECT_LT(straightness(image), 1e-4);
  EXPECT_LT(law.error().norm(), 1e-2);
}

TEST(TwoHalfD, StatusesAndErrors) {
  TwoHalfD law({});
  Twist v = Twist::Constant(1.0);
  EXPECT_EQ(law.step(Vector2d(0.1, 0.0), 1.0, Matrix3d::Identity(), v), StepStatus::InvalidInput);
  EXPECT_TRUE(v.isZero());
  EXPECT_THROW_MSG(law.setDesired(Vector2d(0, 0), 0.0), InvalidArgument, "Z* = 0 m must be > 0");
  law.setDesired(Vector2d(0, 0), 0.8);
  EXPECT_EQ(law.step(Vector2d(0.1, 0.0), -1.0, Matrix3d::Identity(), v), StepStatus::FeatureLost);
  EXPECT_EQ(law.step(Vector2d(kNaN, 0.0), 1.0, Matrix3d::Identity(), v), StepStatus::NotFinite);
  EXPECT_EQ(law.step(Vector2d(0.1, 0.0), 1.0, 2.0 * Matrix3d::Identity(), v), StepStatus::InvalidInput);
  EXPECT_EQ(law.step(Vector2d(0.1, 0.0), 1.0, Matrix3d::Identity(), v), StepStatus::Ok);
  EXPECT_NEAR(law.error()(2), std::log(1.0 / 0.8), 1e-15);
}

// ---- the homography of the target's plane and 2 1/2 D from it (geometry/homography.hpp) ----

namespace {
// n points of the plane z = 0 of the target frame o (not all on a line).
Eigen::Matrix3Xd planePoints(int n) {
  Eigen::Matrix3Xd P(3, n);
  for (int i = 0; i < n; ++i) {
    const double t = kTwoPi * i / n + 0.3;
    P.col(i) << (0.1 + 0.02 * i) * std::cos(t), 0.12 * std::sin(t), 0.0;
  }
  return P;
}
void imageOf(const Pose& cMo, const Eigen::Matrix3Xd& oP, Eigen::Matrix2Xd& xy) {
  xy.resize(2, oP.cols());
  for (Eigen::Index i = 0; i < oP.cols(); ++i) {
    const Vector3d P = cMo * Vector3d(oP.col(i));
    xy.col(i) = P.head<2>() / P.z();
  }
}
}  // namespace

TEST(Homography, EuclideanHomographyDepthRatiosAndRotationFromPoints) {
  for (int n : {4, 5, 9}) {
    const Eigen::Matrix3Xd oP = planePoints(n);
    HomographyEstimator est(n);
    for (const Pose& cMo : {kCMo, Pose(poseFromTranslationRotationVector({-0.2, 0.1, 1.4}, Vector3d(0.2, 0.1, 2.8)))}) {
      Eigen::Matrix2Xd xs, x;
      imageOf(kCdMo, oP, xs);
      imageOf(cMo, oP, x);
      Matrix3d H;
      ASSERT_TRUE(est.estimate(xs, x, H));
      const Pose cMcd = cMo * kCdMo.inverse();
      const Vector3d n_star = kCdMo.linear() * Vector3d::UnitZ();
      const double d_star = n_star.dot(kCdMo.translation());
      const Matrix3d H_true = cMcd.linear() + cMcd.translation() * n_star.transpose() / d_star;
      EXPECT_LT(maxDiff(H, H_true), 1e-9) << "n " << n;
      for (int i = 0; i < n; ++i) {
        const double ratio = (cMo * Vector3d(oP.col(i))).z() / (kCdMo * Vector3d(oP.col(i))).z();
        EXPECT_NEAR((H * Vector3d(xs(0, i), xs(1, i), 1.0)).z(), ratio, 1e-9);
      }
      Matrix3d R;
      ASSERT_TRUE(rotationFromHomography(H, n_star, R));
      EXPECT_LT(maxDiff(R, cMcd.linear()), 1e-9);
      ASSERT_TRUE(rotationFromHomography(H, -n_star, R));  // the normal's sign does not matter
      EXPECT_LT(maxDiff(R, cMcd.linear()), 1e-9);
    }
  }
}

TEST(Homography, DegenerateAndBadInputAreRefused) {
  EXPECT_THROW(HomographyEstimator(3), InvalidArgument);
  HomographyEstimator est(4);
  Eigen::Matrix2Xd line(2, 4), other(2, 4);
  line << 0.0, 0.1, 0.2, 0.3, 0.0, 0.1, 0.2, 0.3;  // collinear
  other << 0.1, -0.1, -0.1, 0.1, 0.1, 0.1, -0.1, -0.1;
  Matrix3d H = Matrix3d::Identity();
  EXPECT_FALSE(est.estimate(line, other, H));
  EXPECT_EQ(H, Matrix3d::Identity());
  EXPECT_FALSE(est.estimate(other, Eigen::Matrix2Xd::Zero(2, 3), H));
  other(0, 0) = kNaN;
  EXPECT_FALSE(est.estimate(line, other, H));
  Matrix3d R;
  EXPECT_FALSE(rotationFromHomography(Matrix3d::Zero(), Vector3d::UnitZ(), R));
  EXPECT_FALSE(rotationFromHomography(Matrix3d::Identity(), Vector3d::Zero(), R));
}

TEST(TwoHalfD, FromTheHomographyOfTheTargetsPointsAsFromThePose) {
  const Eigen::Matrix3Xd oP = planePoints(4);
  const Vector3d ref = oP.col(1);  // the reference point, on the plane
  TwoHalfDSettings s;
  s.gain = AdaptiveGain::constant(1.0);
  TwoHalfD from_pose(s), from_h(s);
  const Vector3d Pd = kCdMo * ref;
  from_pose.setDesired(Pd.head<2>() / Pd.z(), Pd.z());
  from_h.setDesired(Pd.head<2>() / Pd.z(), Pd.z());
  const Vector3d n_star = kCdMo.linear() * Vector3d::UnitZ();
  HomographyEstimator est(4);
  Eigen::Matrix2Xd xs, x;
  imageOf(kCdMo, oP, xs);
  Pose wMc = Pose::Identity();
  const Pose wMo = kCMo;
  double worst = 0.0;
  for (int k = 0; k < 400; ++k) {
    const Pose cMo = wMc.inverse() * wMo;
    imageOf(cMo, oP, x);
    Matrix3d H;
    ASSERT_TRUE(est.estimate(xs, x, H));
    Twist v1, v2;
    ASSERT_EQ(from_pose.stepFromPose(cMo, kCdMo, ref, v1), StepStatus::Ok);
    ASSERT_EQ(from_h.stepFromHomography(H, n_star, x.col(1), v2), StepStatus::Ok);
    worst = std::max(worst, (v1 - v2).cwiseAbs().maxCoeff());
    wMc = integrateBodyTwist(wMc, v2, 0.02);
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(from_h.error().norm(), 1e-3);
  Twist v;
  EXPECT_EQ(from_h.stepFromHomography(Matrix3d::Constant(kNaN), n_star, x.col(1), v), StepStatus::NotFinite);
  EXPECT_EQ(from_h.stepFromHomography(-Matrix3d::Identity(), n_star, x.col(1), v), StepStatus::FeatureLost);
  EXPECT_EQ(from_h.stepFromHomography(Matrix3d::Zero() + Vector3d(0, 0, 1).asDiagonal().toDenseMatrix(), n_star,
                                      x.col(1), v),
            StepStatus::Singular);
  EXPECT_TRUE(v.isZero());
}
