// The Gough-Stewart hexapod: its description, kinematics, vision-based models, the leg-observation
// law, and closed-loop runs on the kinematic hexapod (robots/hexapod.hpp,
// control/hexapod_leg_ibvs.hpp, simulation/hexapod_robot.hpp). Every matrix against finite
// differences.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/SVD>

#include "test_helpers.hpp"
#include "vservo/control/hexapod_leg_ibvs.hpp"
#include "vservo/core/error.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/loop/servo_loop.hpp"
#include "vservo/robots/hexapod.hpp"
#include "vservo/simulation/hexapod_robot.hpp"
#include "vservo/vision/feature_extractor.hpp"

namespace vservo {
namespace {

using testing::numericJacobian;
using testing::relativeError;

CameraIntrinsics hexCamera() {
  CameraIntrinsics c;
  c.fx = c.fy = 500.0;
  c.u0 = 512.0;
  c.v0 = 384.0;
  c.width = 1024;
  c.height = 768;
  return c;
}

/// The camera at the base centre, 0.1 m below the base joints, looking up along z_b.
Pose hexCameraPose() {
  Pose bMc = Pose::Identity();
  bMc.translation() = Vector3d(0.0, 0.0, -0.1);
  return bMc.inverse();
}

Pose offsetPose(const Pose& bMp, const Vector3d& dt, const Vector3d& rpy_deg) {
  Pose out = bMp;
  out.translation() += dt;
  out.linear() = rotationFromRpy(rpy_deg.x() * kRadPerDeg, rpy_deg.y() * kRadPerDeg, rpy_deg.z() * kRadPerDeg) *
                 bMp.linear();
  return out;
}

// ---------------------------------------------------------------- model and validation

TEST(HexapodModel, ShippedGeometryValidatesWithMidStrokeLegsAtHome) {
  const HexapodModel m;
  EXPECT_EQ(m.validate(), "");
  const HexapodLegs legs = hexapodLegs(m, m.home);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(legs.q(i), 0.9594, 1e-3) << i;  // every leg the same length by symmetry
    EXPECT_NEAR(legs.u[static_cast<std::size_t>(i)].norm(), 1.0, 1e-15);
  }
  EXPECT_GT(hexapodMinLegDistance(legs), 2.0 * m.leg_radius);
}

TEST(HexapodModel, RefusesCoincidentJointsUnreachableHomeCollidingLegsAndNonFiniteNumbers) {
  HexapodModel m;
  m.base_points[3] = m.base_points[2] + Vector3d(1e-4, 0.0, 0.0);
  EXPECT_NE(m.validate().find("base_points_mm: the joints of leg 3 and leg 4 coincide"), std::string::npos) << m.validate();
  m = HexapodModel{};
  m.platform_points[5](1) = kNaN;
  EXPECT_NE(m.validate().find("platform_points_mm: the point of leg 6 must be finite"), std::string::npos);
  m = HexapodModel{};
  m.q_max = 0.9;  // the home legs are 959 mm long
  EXPECT_NE(m.validate().find("home: the home pose is not reachable: leg 1 would be 959."), std::string::npos)
      << m.validate();
  m = HexapodModel{};
  m.leg_radius = 0.1;  // legs of 200 mm diameter touch near the base pairs (174 mm apart)
  EXPECT_NE(m.validate().find("would collide"), std::string::npos) << m.validate();
  m = HexapodModel{};
  m.q_min = 1.0;
  m.q_max = 0.9;
  EXPECT_NE(m.validate().find("stroke_mm"), std::string::npos);
  m = HexapodModel{};
  m.base_joint_max = 10.0 * kRadPerDeg;  // the legs lean 20 deg at home
  EXPECT_NE(m.validate().find("from the base normal"), std::string::npos) << m.validate();
  m = HexapodModel{};
  for (auto& p : m.platform_points) p.setZero();
  EXPECT_NE(m.validate().find("coincide"), std::string::npos);
}

TEST(HexapodModel, ReachNamesTheLegAndTheLimit) {
  const HexapodModel m;
  int leg = -1;
  std::string why;
  EXPECT_EQ(hexapodReach(m, offsetPose(m.home, {0, 0, 0.3}, {0, 0, 0}), &leg, &why), HexapodReach::StrokeLimit);
  EXPECT_NE(why.find("outside its stroke [750, 1150] mm"), std::string::npos) << why;
  EXPECT_EQ(hexapodReach(m, offsetPose(m.home, {0, 0, 0}, {30, 0, 0}), &leg, &why), HexapodReach::PlatformJointLimit)
      << why;
  EXPECT_EQ(leg, 4);
  EXPECT_NE(why.find("leg 5 would be at 51.15"), std::string::npos) << why;
  EXPECT_NE(why.find("from the platform normal, above its platform joint's limit of 50 deg"), std::string::npos) << why;
  HexapodModel fat = m;
  fat.leg_radius = 0.06;  // legs 1 and 6 come 104.2 mm apart at home: 120 mm legs touch
  EXPECT_EQ(hexapodReach(fat, m.home, &leg, &why), HexapodReach::LegCollision);
  EXPECT_EQ(leg, 0);
  EXPECT_NE(why.find("leg 1 and leg 6 would collide: their axes come 104.1"), std::string::npos) << why;
  Pose nan = m.home;
  nan.translation().x() = kNaN;
  EXPECT_EQ(hexapodReach(m, nan), HexapodReach::NotFinite);
  EXPECT_EQ(hexapodReach(m, offsetPose(m.home, {0.05, -0.03, 0.02}, {5, -4, 10})), HexapodReach::Ok);
}

// ---------------------------------------------------------------- kinematics

TEST(HexapodKinematics, InverseJacobianIsTheDerivativeOfTheLegLengthsInTheBaseAndCameraFrames) {
  const HexapodModel m;
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Pose bMp = testing::randomPose(rng, 0.05, 0.15) * m.home;
    const HexapodLegs legs = hexapodLegs(m, bMp);
    // Base frame: bMp' = exp(tau h) bMp.
    auto qOf = [&](const Vector6d& tau) -> Eigen::VectorXd { return hexapodLegs(m, expSE3(tau) * bMp).q; };
    const Eigen::MatrixXd J_fd = numericJacobian(qOf, Vector6d::Zero().eval());
    EXPECT_LT(relativeError(hexapodInverseJacobian(legs.b, legs.u), J_fd), 1e-8);
    // Camera frame: the twist at the camera origin, cMp' = exp(tau h) cMp.
    const Pose cMb = hexCameraPose();
    std::array<Vector3d, 6> cb, cu;
    for (std::size_t i = 0; i < 6; ++i) {
      cb[i] = cMb * legs.b[i];
      cu[i] = cMb.linear() * legs.u[i];
    }
    auto qOfC = [&](const Vector6d& tau) -> Eigen::VectorXd {
      return hexapodLegs(m, cMb.inverse() * expSE3(tau) * cMb * bMp).q;
    };
    EXPECT_LT(relativeError(hexapodInverseJacobian(cb, cu), numericJacobian(qOfC, Vector6d::Zero().eval())), 1e-8);
  }
}

TEST(HexapodKinematics, ForwardKinematicsRecoversRandomPosesInTheGuessAssemblyMode) {
  const HexapodModel m;
  std::mt19937_64 rng(11);
  int tried = 0;
  for (int trial = 0; trial < 200 && tried < 50; ++trial) {
    const Pose bMp = testing::randomPose(rng, 0.1, 0.3) * m.home;
    if (hexapodReach(m, bMp) != HexapodReach::Ok) continue;
    ++tried;
    const HexapodFkResult fk = hexapodForwardKinematics(m, hexapodLegs(m, bMp).q, m.home);
    ASSERT_EQ(fk.status, HexapodFkStatus::Converged) << trial;
    EXPECT_FALSE(fk.assembly_mode_changed);
    EXPECT_TRUE(fk.platform_above_base);
    EXPECT_LT((fk.bMp.matrix() - bMp.matrix()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT(fk.iterations, 10);
  }
  EXPECT_GE(tried, 30);
}

TEST(HexapodKinematics, TheMirrorModeHasTheSameLegLengthsAndIsReportedNeverSilent) {
  const HexapodModel m;
  const Pose bMp = offsetPose(m.home, {0.02, 0.01, 0.0}, {3, -2, 5});
  // Reflection through the base plane z = 0 (the base joints' plane): R' = S R D, t' = S t with
  // S = D = diag(1, 1, -1); the platform joints lie in the platform's z = 0 plane, so D p = p.
  const Matrix3d S = Vector3d(1, 1, -1).asDiagonal();
  Pose mirror = Pose::Identity();
  mirror.linear() = S * bMp.linear() * S;
  mirror.translation() = S * bMp.translation();
  const LegVector q = hexapodLegs(m, bMp).q;
  EXPECT_LT((hexapodLegs(m, mirror).q - q).cwiseAbs().maxCoeff(), 1e-12);
  const HexapodFkResult below = hexapodForwardKinematics(m, q, mirror);
  ASSERT_EQ(below.status, HexapodFkStatus::Converged);
  EXPECT_FALSE(below.platform_above_base);
  // Newton started below the base but pulled above it (a guess between the modes) says so.
  Pose between = mirror;
  between.translation().z() = -0.05;
  const HexapodFkResult fk = hexapodForwardKinematics(m, q, between, {100, 1e-12});
  if (fk.status == HexapodFkStatus::Converged && fk.platform_above_base) EXPECT_TRUE(fk.assembly_mode_changed);
  // Non-finite lengths are refused.
  LegVector bad = q;
  bad(2) = kNaN;
  EXPECT_EQ(hexapodForwardKinematics(m, bad, m.home).status, HexapodFkStatus::NotFinite);
}

// ---------------------------------------------------------------- vision-based models

TEST(HexapodVision, LegLineFromTheTwoEdgesRecoversTheDirectionAndTheAxis) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    const Vector3d B(U(rng) * 0.5, U(rng) * 0.5, 1.0 + U(rng) * 0.5);
    const Vector3d u = Vector3d(U(rng), U(rng), U(rng)).normalized();
    Vector3d n1, n2;
    ASSERT_TRUE(cylinderEdges(B, u, 0.025, n1, n2));
    LegLine line;
    ASSERT_EQ(legLineFromEdges(n1, n2, 0.025, 1e-9, line), StepStatus::Ok);
    EXPECT_LT((line.u - u).norm(), 1e-12);
    const Vector3d B0 = B - u * u.dot(B);
    EXPECT_LT((line.B0 - B0).norm(), 1e-12 * (1.0 + B0.norm() / 0.025));
    EXPECT_LT((line.moment() - B.cross(u)).norm(), 1e-10);
  }
  LegLine line;
  EXPECT_EQ(legLineFromEdges(Vector3d::UnitX(), Vector3d::UnitX(), 0.025, 1e-6, line), StepStatus::Singular);
  EXPECT_EQ(legLineFromEdges(Vector3d(kNaN, 0, 1), Vector3d::UnitX(), 0.025, 1e-6, line), StepStatus::NotFinite);
}

TEST(HexapodVision, LegDirectionAndEdgeNormalInteractionsMatchFiniteDifferences) {
  const HexapodModel m;
  const Pose cMb = hexCameraPose();
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Pose bMp = testing::randomPose(rng, 0.05, 0.15) * m.home;
    const Pose cMp = cMb * bMp;
    for (std::size_t i = 0; i < 6; ++i) {
      const Vector3d b = cMb * m.base_points[i];
      auto legAt = [&](const Vector6d& tau, Vector3d& u) {
        const Vector3d p = expSE3(tau) * (cMp * m.platform_points[i]);
        u = (p - b).normalized();
        return (p - b).norm();
      };
      Vector3d u;
      const double q = legAt(Vector6d::Zero(), u);
      auto uOf = [&](const Vector6d& tau) -> Eigen::VectorXd {
        Vector3d uu;
        legAt(tau, uu);
        return uu;
      };
      const Eigen::MatrixXd M_fd = numericJacobian(uOf, Vector6d::Zero().eval());
      EXPECT_LT(relativeError(legDirectionInteraction(b, u, q), M_fd), 1e-7) << trial << " " << i;
      for (int k = 0; k < 2; ++k) {
        auto nOf = [&](const Vector6d& tau) -> Eigen::VectorXd {
          Vector3d uu;
          legAt(tau, uu);
          Vector3d n1, n2;
          cylinderEdges(b, uu, m.leg_radius, n1, n2);
          return k == 0 ? n1 : n2;
        };
        Vector3d n1, n2;
        cylinderEdges(b, u, m.leg_radius, n1, n2);
        EXPECT_LT(relativeError(edgeNormalInteraction(k == 0 ? n1 : n2, b, u, q),
                                numericJacobian(nOf, Vector6d::Zero().eval())),
                  1e-6)
            << trial << " " << i << " " << k;
      }
    }
  }
}

TEST(HexapodVision, PoseRebuiltFromSixOrFourObservedLinesIsThePlatformPose) {
  const HexapodModel m;
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    const Pose bMp = testing::randomPose(rng, 0.08, 0.2) * m.home;
    const HexapodLegs legs = hexapodLegs(m, bMp);
    std::array<LegLine, 6> lines;
    for (std::size_t i = 0; i < 6; ++i) {
      lines[i].u = legs.u[i];
      lines[i].B0 = legs.b[i] - legs.u[i] * legs.u[i].dot(legs.b[i]);
    }
    for (const std::array<bool, 6>& used : {std::array<bool, 6>{true, true, true, true, true, true},
                                            std::array<bool, 6>{true, false, true, true, false, true}}) {
      const HexapodPoseFromLines r = hexapodPoseFromLines(m, lines, used, m.home);
      ASSERT_EQ(r.status, StepStatus::Ok) << trial;
      EXPECT_LT((r.bMp.matrix() - bMp.matrix()).cwiseAbs().maxCoeff(), 1e-9) << trial;
      EXPECT_LT(r.rms_distance_m, 1e-9);
    }
  }
  std::array<LegLine, 6> lines;
  EXPECT_EQ(hexapodPoseFromLines(m, lines, {true, true, false, false, false, false}, m.home).status,
            StepStatus::InvalidInput);
}

// ---------------------------------------------------------------- the law

struct HexapodRig {
  HexapodModel robot;
  CameraIntrinsics camera = hexCamera();
  Pose cMb = hexCameraPose();
  Measurements observe(const Pose& bMp, double noise = 0.0, unsigned long seed = 0) const {
    KinematicHexapod sim(robot, bMp, 1000.0);
    HexapodCameraSettings cs;
    cs.camera = camera;
    cs.cMb = cMb;
    cs.noise_max_rad = noise;
    cs.seed = seed;
    HexapodEdgeCamera cam(cs, sim);
    Measurements meas(0, kHexapodEdges);
    cam.observe(bMp, noise, meas);
    return meas;
  }
};

TEST(HexapodLaw, TheShippedCameraSeesAllTwelveEdgesOverTheTestPoses) {
  const HexapodRig rig;
  for (const Pose& bMp : {rig.robot.home, offsetPose(rig.robot.home, {0.05, -0.03, 0.05}, {5, 5, 30})}) {
    const Measurements m = rig.observe(bMp);
    for (int k = 0; k < kHexapodEdges; ++k) EXPECT_EQ(m.line_status[static_cast<std::size_t>(k)], FeatureStatus::Ok) << k;
  }
}

TEST(HexapodLaw, StackedMatrixIsTheDerivativeOfTheErrorForBothFeatures) {
  const HexapodRig rig;
  const Pose goal = rig.robot.home;
  const Pose bMp = offsetPose(goal, {0.03, -0.02, 0.04}, {4, -3, 8});
  for (HexapodFeature f : {HexapodFeature::LegDirection, HexapodFeature::EdgeNormal}) {
    for (int edges : {1, 2}) {
      if (f == HexapodFeature::LegDirection && edges == 1) continue;
      HexapodLawSettings s;
      s.feature = f;
      s.edges_per_leg = edges;
      HexapodLegIbvs law(HexapodLawModel::from(rig.robot, rig.camera, rig.cMb), s);
      law.setDesired(rig.observe(goal));
      const LegVector q = hexapodLegs(rig.robot, bMp).q;
      Twist tau;
      LegVector qd;
      ASSERT_EQ(law.step(rig.observe(bMp), q, tau, qd), StepStatus::Ok);
      const Eigen::MatrixXd N = law.interactionMatrix();
      // e(tau h): move the platform by the camera-frame twist and re-observe.
      auto eOf = [&](const Vector6d& t) -> Eigen::VectorXd {
        HexapodLegIbvs l2(HexapodLawModel::from(rig.robot, rig.camera, rig.cMb), s);
        l2.setDesired(rig.observe(goal));
        const Pose moved = rig.cMb.inverse() * expSE3(t) * rig.cMb * bMp;
        Twist t2;
        LegVector q2;
        EXPECT_EQ(l2.step(rig.observe(moved), hexapodLegs(rig.robot, moved).q, t2, q2), StepStatus::Ok);
        return l2.error();
      };
      EXPECT_LT(relativeError(N, numericJacobian(eOf, Vector6d::Zero().eval())), 1e-6) << toString(f) << edges;
      // q_dot = J tau with J the inverse differential model.
      EXPECT_LT((qd - law.inverseDifferential() * tau).norm(), 1e-15);
      EXPECT_GT(law.sigmaMin(), 0.0);
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(N);
      EXPECT_NEAR(law.sigmaMin(), svd.singularValues()(5), 1e-12 * svd.singularValues()(0));
      EXPECT_NEAR(law.condition(), svd.singularValues()(0) / svd.singularValues()(5), 1e-9 * law.condition());
    }
  }
}

TEST(HexapodLaw, RefusesMissingEdgesLegLengthsAndNeverCalledSetDesiredWithAZeroCommand) {
  const HexapodRig rig;
  HexapodLegIbvs law(HexapodLawModel::from(rig.robot, rig.camera, rig.cMb), {});
  Measurements m = rig.observe(rig.robot.home);
  const LegVector q = hexapodLegs(rig.robot, rig.robot.home).q;
  Twist tau = Twist::Ones();
  LegVector qd = LegVector::Ones();
  EXPECT_EQ(law.step(m, q, tau, qd), StepStatus::InvalidInput);
  EXPECT_TRUE(tau.isZero(0.0) && qd.isZero(0.0));
  law.setDesired(m);
  m.line_status[7] = FeatureStatus::OutOfView;
  EXPECT_EQ(law.step(m, q, tau, qd), StepStatus::FeatureLost);
  m = rig.observe(rig.robot.home);
  LegVector bad = q;
  bad(4) = 0.0;
  EXPECT_EQ(law.step(m, bad, tau, qd), StepStatus::NotFinite);
  m.lines(0, 3) = kNaN;
  EXPECT_EQ(law.step(m, q, tau, qd), StepStatus::NotFinite);
  EXPECT_TRUE(tau.isZero(0.0) && qd.isZero(0.0));
  Measurements wrong(0, 16);
  EXPECT_EQ(law.step(wrong, q, tau, qd), StepStatus::InvalidInput);
  HexapodLawSettings two;
  two.legs = {true, true, false, false, false, false};
  EXPECT_THROW(HexapodLegIbvs(HexapodLawModel::from(rig.robot, rig.camera, rig.cMb), two), InvalidArgument);
  EXPECT_THROW(hexapodEdgeIndex(6, 0), IndexError);
  EXPECT_THROW(law.blockLeg(6), IndexError);
}

// ---------------------------------------------------------------- closed loop

struct HexRun {
  LoopResult result;
  Pose final_bMp;
  double sigma_min = kNaN;
};

HexRun runHexapodLoop(const HexapodRig& rig, const Pose& start, const Pose& goal, const HexapodLawSettings& s,
                      double max_time_s = 10.0, double noise = 0.0) {
  KinematicHexapod robot(rig.robot, start, 1000.0);
  HexapodCameraSettings cs;
  cs.camera = rig.camera;
  cs.cMb = rig.cMb;
  cs.noise_max_rad = noise;
  HexapodEdgeCamera camera(cs, robot);
  PassThroughExtractor pass(0, kHexapodEdges);
  HexapodController ctl(HexapodLawModel::from(rig.robot, rig.camera, rig.cMb), s, rig.robot.qdot_max);
  ctl.setDesired(rig.observe(goal));
  ServoLoop loop(robot, camera, pass);
  LoopRun run;
  run.controller = &ctl;
  run.stop.feature_error = 1e-10;
  run.stop.max_time_s = max_time_s;
  HexRun out;
  out.result = loop.run(run);
  out.final_bMp = robot.bMp();
  out.sigma_min = ctl.law().sigmaMin();
  return out;
}

double poseErrorM(const Pose& a, const Pose& b) { return (a.translation() - b.translation()).norm(); }
double poseErrorDeg(const Pose& a, const Pose& b) { return rotationAngle(a.linear().transpose() * b.linear()) * kDegPerRad; }

TEST(HexapodLoop, BothLawsConvergeToTheGoalPoseFromATranslationAndA30DegreeTurn) {
  const HexapodRig rig;
  const Pose goal = rig.robot.home;
  for (const Pose& start : {offsetPose(goal, {0.06, -0.04, 0.05}, {0, 0, 0}), offsetPose(goal, {0.0, 0.0, 0.0}, {4, -3, 30})}) {
    for (HexapodFeature f : {HexapodFeature::LegDirection, HexapodFeature::EdgeNormal}) {
      HexapodLawSettings s;
      s.feature = f;
      s.lambda = 2.0;
      const HexRun r = runHexapodLoop(rig, start, goal, s, 20.0);
      EXPECT_EQ(r.result.status, RunStatus::Converged) << toString(f) << " " << r.result.message;
      EXPECT_LT(poseErrorM(r.final_bMp, goal), 1e-7) << toString(f);
      EXPECT_LT(poseErrorDeg(r.final_bMp, goal), 1e-5) << toString(f);
    }
  }
}

TEST(HexapodLoop, ThreeObservedLegsAndOneEdgePerLegAlsoConvergeNearTheGoal) {
  const HexapodRig rig;
  const Pose goal = rig.robot.home;
  const Pose start = offsetPose(goal, {0.02, -0.01, 0.02}, {2, 1, 5});
  HexapodLawSettings three;
  three.legs = {true, false, true, false, true, false};
  three.lambda = 2.0;
  HexRun r = runHexapodLoop(rig, start, goal, three, 20.0);
  EXPECT_EQ(r.result.status, RunStatus::Converged) << r.result.message;
  EXPECT_LT(poseErrorM(r.final_bMp, goal), 1e-6);
  HexapodLawSettings one_edge;
  one_edge.feature = HexapodFeature::EdgeNormal;
  one_edge.edges_per_leg = 1;
  one_edge.lambda = 2.0;
  r = runHexapodLoop(rig, start, goal, one_edge, 20.0);
  EXPECT_EQ(r.result.status, RunStatus::Converged) << r.result.message;
  EXPECT_LT(poseErrorM(r.final_bMp, goal), 1e-6);
}

TEST(HexapodLoop, ARobotThatWouldLeaveItsStrokeIsStoppedWithJointLimit) {
  const HexapodRig rig;
  const Pose goal = offsetPose(rig.robot.home, {0, 0, 0.25}, {0, 0, 0});  // legs beyond 1150 mm
  const Pose start = rig.robot.home;
  KinematicHexapod robot(rig.robot, start, 1000.0);
  // The goal is unreachable: its edges come from a second, longer-legged robot.
  HexapodRig tall = rig;
  tall.robot.q_max = 1.5;
  HexapodCameraSettings cs;
  cs.camera = rig.camera;
  cs.cMb = rig.cMb;
  HexapodEdgeCamera camera(cs, robot);
  PassThroughExtractor pass(0, kHexapodEdges);
  HexapodController ctl(HexapodLawModel::from(rig.robot, rig.camera, rig.cMb), {}, rig.robot.qdot_max);
  ctl.setDesired(tall.observe(goal));
  ServoLoop loop(robot, camera, pass);
  LoopRun run;
  run.controller = &ctl;
  run.stop.feature_error = 1e-10;
  run.stop.max_time_s = 30.0;
  const LoopResult lr = loop.run(run);
  EXPECT_EQ(lr.status, RunStatus::JointLimit) << lr.message;
  EXPECT_NE(robot.lastRefusal().find("outside its stroke"), std::string::npos) << robot.lastRefusal();
  EXPECT_LE(robot.q().maxCoeff(), rig.robot.q_max);
}

TEST(HexapodRobot, RefusesWrongSizesNonFiniteAndTooFastCommandsAndStaysAtRest) {
  const HexapodModel m;
  KinematicHexapod robot(m, m.home, 1000.0);
  const LegVector q0 = robot.q();
  EXPECT_EQ(robot.send(Command::zero(CommandKind::JointVelocity, 4)), StepStatus::InvalidInput);
  Command c = Command::zero(CommandKind::JointVelocity, 6);
  c.value(2) = kNaN;
  EXPECT_EQ(robot.send(c), StepStatus::NotFinite);
  c.value(2) = 2.0 * m.qdot_max;
  EXPECT_EQ(robot.send(c), StepStatus::JointSpeedLimit);
  EXPECT_EQ(robot.q(), q0);
  c.value.setConstant(0.1);
  EXPECT_EQ(robot.send(c), StepStatus::Ok);
  EXPECT_NEAR(robot.q()(0), q0(0) + 1e-4, 1e-15);
  EXPECT_NEAR(hexapodLegs(m, robot.bMp()).q(3), robot.q()(3), 1e-12);
  Pose out = m.home;
  out.translation().z() = 2.0;
  EXPECT_THROW(KinematicHexapod(m, out, 1000.0), InvalidArgument);
}

}  // namespace
}  // namespace vservo

namespace vservo {
namespace {

TEST(HexapodCalibration, BaseJointsFromLegLinesAtSeveralPosesAreExactWithoutNoiseAndRefuseTooFewOrParallelLines) {
  const HexapodModel m;
  const Pose cMb = hexCameraPose();
  std::mt19937_64 rng(21);
  std::vector<std::array<LegLine, 6>> lines;
  for (int k = 0; k < 10; ++k) {
    const Pose bMp = testing::randomPose(rng, 0.08, 0.2) * m.home;
    const HexapodLegs legs = hexapodLegs(m, bMp);
    std::array<LegLine, 6> pose;
    for (std::size_t i = 0; i < 6; ++i) {
      // The line as the camera rebuilds it from the closed-form edges.
      Vector3d n1, n2;
      ASSERT_TRUE(cylinderEdges(cMb * legs.b[i], cMb.linear() * legs.u[i], m.leg_radius, n1, n2));
      ASSERT_EQ(legLineFromEdges(n1, n2, m.leg_radius, 1e-9, pose[i]), StepStatus::Ok);
    }
    lines.push_back(pose);
  }
  const BaseJointCalibration cal = calibrateBaseJoints(lines);
  ASSERT_EQ(cal.status, StepStatus::Ok);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_LT((cal.c_b[i] - cMb * m.base_points[i]).norm(), 1e-9) << i;
    EXPECT_LT(cal.rms_m[i], 1e-9);
  }
  EXPECT_EQ(calibrateBaseJoints({lines.front()}).status, StepStatus::InvalidInput);
  EXPECT_EQ(calibrateBaseJoints({lines.front(), lines.front()}).status, StepStatus::Singular);  // parallel
  std::vector<std::array<LegLine, 6>> bad = lines;
  bad[3][2].u(0) = kNaN;
  EXPECT_EQ(calibrateBaseJoints(bad).status, StepStatus::NotFinite);
}

}  // namespace
}  // namespace vservo
