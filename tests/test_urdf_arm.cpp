// General serial chains and URDF arms: the DENSO as a URDF against its DH model, FK / Jacobian /
// Jacobian derivative against finite differences on the UR5e, the 7-joint Panda and a chain with
// a prismatic joint and tilted axes, numerical IK round trips and statuses, the bad-URDF corpus.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "test_helpers.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/io/urdf_arm.hpp"
#include "vservo/robots/denso_vs6556g.hpp"
#include "vservo/robots/serial_arm.hpp"

using namespace vservo;
using vservo::testing::relativeError;
namespace fs = std::filesystem;

namespace {

const fs::path kArms = fs::path(VSERVO_SOURCE_DIR) / "scenarios" / "arms";
const fs::path kCorpus = fs::path(VSERVO_SOURCE_DIR) / "tests" / "data" / "bad_urdf";

SerialArm ur5e() { return SerialArm(loadUrdfArm((kArms / "ur5e.urdf").string(), "base_link", "flange")); }
SerialArm panda() { return SerialArm(loadUrdfArm((kArms / "panda.urdf").string(), "base_link", "flange")); }

JointVector randomJoints(const SerialArm& arm, std::mt19937_64& rng, double shrink = 1.0) {
  JointVector q(arm.dof());
  for (int i = 0; i < arm.dof(); ++i) {
    const double lo = std::isfinite(arm.lowerLimits()(i)) ? arm.lowerLimits()(i) : -kPi;
    const double hi = std::isfinite(arm.upperLimits()(i)) ? arm.upperLimits()(i) : kPi;
    const double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo) * shrink;
    q(i) = std::uniform_real_distribution<double>(mid - half, mid + half)(rng);
  }
  return q;
}

double poseDistance(const Pose& A, const Pose& B) {
  return std::max((A.translation() - B.translation()).norm(), (A.linear() - B.linear()).cwiseAbs().maxCoeff());
}

/// A chain exercising what DH arms do not: a prismatic joint, axes off z, a continuous joint and a
/// non-identity tip.
SerialArm prismaticChain() {
  SerialArmParameters p;
  p.name = "prismatic_chain";
  ChainJoint j1;
  j1.name = "turn";
  j1.axis = Vector3d(0, 0, 1);
  j1.origin.translation() = Vector3d(0, 0, 0.2);
  ChainJoint j2;
  j2.name = "slide";
  j2.type = JointType::Prismatic;
  j2.axis = Vector3d(1, 1, 0).normalized();
  j2.origin.translation() = Vector3d(0.1, 0, 0.1);
  j2.origin.linear() = Eigen::AngleAxisd(0.3, Vector3d(1, 0, 0)).toRotationMatrix();
  j2.q_min = 0.0;
  j2.q_max = 0.4;
  ChainJoint j3;
  j3.name = "tilted";
  j3.axis = Vector3d(0.2, -0.5, 0.8).normalized();
  j3.origin.translation() = Vector3d(0.0, 0.05, 0.3);
  ChainJoint j4;
  j4.name = "spin";
  j4.type = JointType::Continuous;
  j4.axis = Vector3d(0, 1, 0);
  j4.origin.translation() = Vector3d(0.15, 0, 0);
  p.chain = {j1, j2, j3, j4};
  p.tip.translation() = Vector3d(0.02, 0.03, 0.1);
  p.tip.linear() = Eigen::AngleAxisd(0.7, Vector3d(0, 1, 0)).toRotationMatrix();
  return SerialArm(p);
}

void expectDerivativesMatchFiniteDifferences(const SerialArm& arm, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int k = 0; k < 40; ++k) {
    const JointVector q0 = randomJoints(arm, rng, 0.9);
    const Pose M0 = arm.fk(q0);
    auto fb = [&](const Eigen::VectorXd& q) {
      const Pose M = arm.fk(JointVector(q));
      Vector6d y;
      y << M.translation(), logSO3(M.linear() * M0.linear().transpose());
      return Eigen::VectorXd(y);
    };
    auto fe = [&](const Eigen::VectorXd& q) { return Eigen::VectorXd(logSE3(M0.inverse() * arm.fk(JointVector(q)))); };
    ArmJacobian bJ, eJe;
    arm.jacobian(q0, bJ);
    arm.jacobianFlange(q0, eJe);
    const Eigen::VectorXd x = q0;
    EXPECT_LT(relativeError(bJ, vservo::testing::numericJacobian(fb, x, 1e-6)), 1e-6) << arm.name();
    EXPECT_LT(relativeError(eJe, vservo::testing::numericJacobian(fe, x, 1e-6)), 1e-6) << arm.name();
    JointVector qd(arm.dof());
    for (int i = 0; i < arm.dof(); ++i) qd(i) = u(rng);
    const double h = 1e-6;
    ArmJacobian Jp, Jm, Jd, Ep, Em, Ed;
    arm.jacobian(q0 + h * qd, Jp);
    arm.jacobian(q0 - h * qd, Jm);
    arm.jacobianDerivative(q0, qd, Jd);
    arm.jacobianFlange(q0 + h * qd, Ep);
    arm.jacobianFlange(q0 - h * qd, Em);
    arm.jacobianFlangeDerivative(q0, qd, Ed);
    EXPECT_LT(relativeError(Jd, (Jp - Jm) / (2 * h)), 1e-6) << arm.name();
    EXPECT_LT(relativeError(Ed, (Ep - Em) / (2 * h)), 1e-6) << arm.name();
  }
}

}  // namespace

// ---------------------------------------------------------------- the DENSO three ways

TEST(UrdfArm, DensoUrdfGivesTheDhModelsFkAndJacobianTo1e12) {
  const SerialArm dh = densoVs6556g();
  const SerialArm urdf(loadUrdfArm((kArms / "denso_vs6556g.urdf").string(), "base_link", "flange"));
  const SerialArm converted(chainFromDh(densoVs6556gParameters()));
  ASSERT_EQ(urdf.dof(), 6);
  EXPECT_FALSE(urdf.isDh());
  EXPECT_TRUE(urdf.ikNumerical());
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(urdf.lowerLimits()(i), dh.lowerLimits()(i), 1e-15);
    EXPECT_NEAR(urdf.upperLimits()(i), dh.upperLimits()(i), 1e-15);
    EXPECT_NEAR(urdf.speedLimits()(i), dh.speedLimits()(i), 1e-15);
  }
  std::mt19937_64 rng(1);
  double worst_fk = 0.0, worst_j = 0.0;
  for (int k = 0; k < 500; ++k) {
    const JointVector q = randomJoints(dh, rng);
    ArmJacobian Jd, Ju, Jc, Dd, Du;
    dh.jacobian(q, Jd);
    urdf.jacobian(q, Ju);
    converted.jacobian(q, Jc);
    JointVector qd = randomJoints(dh, rng);
    dh.jacobianDerivative(q, qd, Dd);
    urdf.jacobianDerivative(q, qd, Du);
    worst_fk = std::max({worst_fk, (dh.fk(q).matrix() - urdf.fk(q).matrix()).cwiseAbs().maxCoeff(),
                         (dh.fk(q).matrix() - converted.fk(q).matrix()).cwiseAbs().maxCoeff()});
    worst_j = std::max({worst_j, (Jd - Ju).cwiseAbs().maxCoeff(), (Jd - Jc).cwiseAbs().maxCoeff(),
                        (Dd - Du).cwiseAbs().maxCoeff() / std::max(1.0, Dd.cwiseAbs().maxCoeff())});
    // The chain's frame i is the URDF joint frame: the DH frame i turned by theta_offset_(i+1)
    // about its z axis, so origins and z axes coincide.
    for (int f = 0; f <= 6; ++f) {
      const Pose A = dh.linkPose(q, f), B = urdf.linkPose(q, f);
      EXPECT_LT((A.translation() - B.translation()).norm(), 1e-12) << f;
      EXPECT_LT((A.linear().col(2) - B.linear().col(2)).norm(), 1e-12) << f;
    }
  }
  EXPECT_LT(worst_fk, 1e-12);
  EXPECT_LT(worst_j, 1e-12);
}

TEST(UrdfArm, DensoUrdfNumericalIkFindsTheClosedFormsSolutionFromANearStart) {
  const SerialArm dh = densoVs6556g();
  const SerialArm urdf(loadUrdfArm((kArms / "denso_vs6556g.urdf").string(), "base_link", "flange"));
  std::mt19937_64 rng(2);
  for (int k = 0; k < 50; ++k) {
    const JointVector q = randomJoints(dh, rng, 0.8);
    const JointVector ref = q + 0.05 * JointVector::Ones(6);
    JointVector qc, qn;
    ASSERT_EQ(dh.ikNearest(dh.fk(q), ref, qc), IkStatus::Ok);
    double r = 1.0;
    ASSERT_EQ(urdf.ikNearest(dh.fk(q), ref, qn, IkLimits::Enforce, nullptr, &r), IkStatus::Ok);
    EXPECT_LT(r, 1e-10);
    EXPECT_LT((qc - qn).cwiseAbs().maxCoeff(), 1e-8) << qc.transpose() << " vs " << qn.transpose();
  }
}

// ---------------------------------------------------------------- derivatives

TEST(UrdfArm, Ur5eJacobianAndItsDerivativeMatchFiniteDifferences) { expectDerivativesMatchFiniteDifferences(ur5e(), 3); }
TEST(UrdfArm, PandaSevenJointJacobianAndItsDerivativeMatchFiniteDifferences) {
  const SerialArm arm = panda();
  ASSERT_EQ(arm.dof(), 7);
  expectDerivativesMatchFiniteDifferences(arm, 4);
}
TEST(UrdfArm, PrismaticTiltedAndContinuousJointsMatchFiniteDifferences) {
  const SerialArm arm = prismaticChain();
  EXPECT_EQ(arm.jointType(1), JointType::Prismatic);
  EXPECT_EQ(arm.jointType(3), JointType::Continuous);
  EXPECT_TRUE(std::isinf(arm.upperLimits()(3)));
  expectDerivativesMatchFiniteDifferences(arm, 5);
}

TEST(UrdfArm, Ur5eFkAtZeroMatchesTheDhTable) {
  // Standard DH at q = 0: flange at (a2 + a3, -(d4 + d6), d1 - d5) with z_6 along -y_0.
  const Pose M = ur5e().fk(JointVector::Zero(6));
  EXPECT_LT((M.translation() - Vector3d(-0.425 - 0.3922, -(0.1333 + 0.0996), 0.1625 - 0.0997)).norm(), 1e-12);
  EXPECT_LT((M.linear().col(2) - Vector3d(0, -1, 0)).norm(), 1e-12);
}

TEST(UrdfArm, PandaFkAtZeroMatchesFrankasTable) {
  // Modified DH at q = 0: flange at (a4 + a5 + a7, 0, d1 + d3 + d5 - d_F) = (0.088, 0, 0.926),
  // pointing down.
  const Pose M = panda().fk(JointVector::Zero(7));
  EXPECT_LT((M.translation() - Vector3d(0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107)).norm(), 1e-12);
  EXPECT_LT((M.linear().col(2) - Vector3d(0, 0, -1)).norm(), 1e-12);
}

// ---------------------------------------------------------------- numerical IK

TEST(UrdfArm, NumericalIkRoundTripsRandomReachablePosesWithinLimits) {
  for (const SerialArm& arm : {ur5e(), panda(), prismaticChain()}) {
    std::mt19937_64 rng(6);
    int near_ok = 0, far_ok = 0;
    const int trials = 60;
    for (int k = 0; k < trials; ++k) {
      const JointVector q = randomJoints(arm, rng, 0.95);
      const Pose target = arm.fk(q);
      JointVector ref = q;
      for (int i = 0; i < arm.dof(); ++i) ref(i) += 0.1 * ((i % 2) ? 1.0 : -1.0);
      JointVector sol;
      double r = 1.0;
      if (arm.ikNearest(target, ref, sol, IkLimits::Enforce, nullptr, &r) == IkStatus::Ok) {
        ++near_ok;
        EXPECT_LT(r, 1e-10) << arm.name();
        EXPECT_TRUE(arm.withinLimits(sol)) << arm.name();
        EXPECT_LT(poseDistance(arm.fk(sol), target), 1e-10) << arm.name();
      }
      // From the middle of the ranges: the multi-start list.
      const IkSolutions all = arm.ikAll(target, JointVector::Zero(arm.dof()), IkLimits::Enforce);
      if (all.status == IkStatus::Ok) {
        ++far_ok;
        EXPECT_LT(all.residual, 1e-10);
        for (int s = 0; s < all.count; ++s) {
          const IkSolution& x = all.solution[static_cast<std::size_t>(s)];
          EXPECT_TRUE(x.within_limits);
          EXPECT_LT(poseDistance(arm.fk(x.q), target), 1e-10) << arm.name();
          for (int t = 0; t < s; ++t)  // distinct, nearest to the reference first
            EXPECT_GT((x.q - all.solution[static_cast<std::size_t>(t)].q).cwiseAbs().maxCoeff(), 1e-6);
          if (s > 0) {
            EXPECT_GE(x.q.squaredNorm(), all.solution[static_cast<std::size_t>(s - 1)].q.squaredNorm());
          }
        }
      }
    }
    EXPECT_EQ(near_ok, trials) << arm.name() << ": every near start converges";
    // A 4-joint chain cannot cancel a general 6-vector error from far away: the multi-start
    // rate is asserted for the 6- and 7-joint arms.
    if (arm.dof() >= 6) {
      EXPECT_GE(far_ok, trials * 9 / 10) << arm.name() << ": the multi-start finds nearly every pose";
    }
  }
}

TEST(UrdfArm, NumericalIkRefusesAPoseOutOfReachWithItsStatus) {
  for (const SerialArm& arm : {ur5e(), panda()}) {
    Pose far = arm.fk(JointVector::Zero(arm.dof()));
    far.translation() = Vector3d(2.5, 0.0, 0.5);  // beyond either arm's reach (about 1 m)
    JointVector q = JointVector::Constant(arm.dof(), 7.0);
    const JointVector before = q;
    EXPECT_EQ(arm.ikNearest(far, JointVector::Zero(arm.dof()), q), IkStatus::OutOfReach) << arm.name();
    EXPECT_EQ(q, before) << "q is left unchanged unless Ok";
    const IkSolutions all = arm.ikAll(far, JointVector::Zero(arm.dof()));
    EXPECT_EQ(all.status, IkStatus::OutOfReach);
    EXPECT_EQ(all.count, 0);
    EXPECT_GT(all.residual, 1.0);
  }
}

TEST(UrdfArm, NumericalIkReportsAPoseReachableOnlyOutsideTheLimits) {
  const SerialArm arm = prismaticChain();
  JointVector q = JointVector::Zero(4);
  q(1) = 0.6;  // the slide's stroke is [0, 0.4]: q(1) = 0.6 is reachable only past it
  const Pose target = arm.fk(q);
  JointVector out;
  EXPECT_EQ(arm.ikNearest(target, JointVector::Zero(4), out, IkLimits::Enforce), IkStatus::OutsideJointLimits);
  ASSERT_EQ(arm.ikNearest(target, JointVector::Zero(4), out, IkLimits::Ignore), IkStatus::Ok);
  EXPECT_LT(poseDistance(arm.fk(out), target), 1e-10);
}

TEST(UrdfArm, NumericalIkRefusesInvalidInput) {
  const SerialArm arm = ur5e();
  JointVector q;
  EXPECT_EQ(arm.ikNearest(arm.fk(JointVector::Zero(6)), JointVector::Zero(5), q), IkStatus::InvalidInput);
  Pose bad = Pose::Identity();
  bad.translation().x() = kNaN;
  EXPECT_EQ(arm.ikNearest(bad, JointVector::Zero(6), q), IkStatus::InvalidInput);
  EXPECT_EQ(arm.ikAll(bad, JointVector::Zero(6)).status, IkStatus::InvalidInput);
}

TEST(UrdfArm, UrdfLimitsAndNamesAreRead) {
  const SerialArm arm = panda();
  EXPECT_EQ(arm.name(), "panda");
  EXPECT_NEAR(arm.upperLimits()(3), -0.0698, 1e-15);
  EXPECT_NEAR(arm.lowerLimits()(5), -0.0175, 1e-15);
  EXPECT_NEAR(arm.speedLimits()(6), 2.61, 1e-15);
  EXPECT_EQ(arm.parameters().chain[0].name, "panda_joint1");
  EXPECT_NEAR(arm.parameters().chain[4].effort_max, 12.0, 1e-15);
  EXPECT_THROW(arm.joint(0), InvalidArgument);  // not a DH arm
}

TEST(UrdfArm, FixedJointsAreFoldedAndAMidChainTipWorks) {
  // From base_link to link3 of the UR5e: 3 moving joints, the tip = link3's frame.
  const SerialArm full = ur5e();
  const SerialArm part(loadUrdfArm((kArms / "ur5e.urdf").string(), "base_link", "link3"));
  ASSERT_EQ(part.dof(), 3);
  const JointVector q = (JointVector(6) << 0.3, -0.8, 1.1, 0.4, -0.2, 0.9).finished();
  // link3 = the frame of joint 3 turned by q3: frame 3 of `full` without F_3.
  const Pose expected = full.linkPose(q, 2) * Pose(Eigen::AngleAxisd(q(2), Vector3d::UnitZ()));
  EXPECT_LT(poseDistance(part.fk(q.head(3)), expected), 1e-12);
}

// ---------------------------------------------------------------- the bad-URDF corpus

struct BadUrdf {
  const char* file;
  const char* base;
  const char* tip;
  const char* message;  ///< a part of the error that names the element and the reason
};

class BadUrdfCorpus : public ::testing::TestWithParam<BadUrdf> {};

TEST_P(BadUrdfCorpus, IsRefusedNamingTheFileTheElementAndTheReason) {
  const BadUrdf& b = GetParam();
  const std::string path = (kCorpus / b.file).string();
  ASSERT_TRUE(fs::exists(path)) << path;
  try {
    (void)loadUrdfArm(path, b.base, b.tip);
    FAIL() << b.file << " was accepted";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
    EXPECT_NE(what.find(b.message), std::string::npos) << "expected '" << b.message << "' in: " << what;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Files, BadUrdfCorpus,
    ::testing::Values(
        BadUrdf{"not_xml.urdf", "base", "tip", "robot: not a valid URDF"},
        BadUrdf{"missing_link.urdf", "base", "nowhere", "link 'nowhere': no such link (tip_link)"},
        BadUrdf{"missing_base.urdf", "nobase", "tip", "link 'nobase': no such link (base_link)"},
        BadUrdf{"disconnected.urdf", "base", "other_tip", "the chain does not connect"},
        BadUrdf{"mimic.urdf", "base", "tip", "joint 'j2': mimic joints are not supported"},
        BadUrdf{"nan_origin.urdf", "base", "tip", "Malformed parent origin element for joint [j1]"},
        BadUrdf{"limit_min_above_max.urdf", "base", "tip", "joint 'j1': limit: lower (1.000000) must be below upper"},
        BadUrdf{"zero_velocity.urdf", "base", "tip", "joint 'j1': limit velocity: must be finite and > 0"},
        BadUrdf{"too_many_joints.urdf", "base", "tip", "more than 8 moving joints"},
        BadUrdf{"floating.urdf", "base", "tip", "joint 'j1': type floating is not supported"},
        BadUrdf{"planar.urdf", "base", "tip", "joint 'j1': type planar is not supported"},
        BadUrdf{"no_moving_joint.urdf", "base", "tip", "has no moving joint"},
        BadUrdf{"zero_axis.urdf", "base", "tip", "joint 'j1': axis: must not be zero"},
        BadUrdf{"closed_loop.urdf", "base", "tip", "link 'tip': a closed loop: it is the child of joints 'j2' and 'j3'"},
        BadUrdf{"closed_loop_elsewhere.urdf", "base", "mid", "link 'tip': a closed loop"}),
    [](const ::testing::TestParamInfo<BadUrdf>& i) {
      std::string n = i.param.file;
      return n.substr(0, n.find('.'));
    });

TEST(UrdfArm, AMissingFileIsRefusedNamingIt) {
  EXPECT_THROW(loadUrdfArm("/nonexistent/arm.urdf", "a", "b"), InvalidArgument);
  try {
    (void)loadUrdfArm("/nonexistent/arm.urdf", "a", "b");
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/arm.urdf: cannot open the file"), std::string::npos);
  }
}

// ---------------------------------------------------------------- settings and conversions

TEST(UrdfArm, NumericalIkOptionsAreCheckedNamingTheField) {
  SerialArm arm = ur5e();
  NumericalIkOptions o;
  o.starts = 0;
  try {
    arm.setNumericalIkOptions(o);
    FAIL() << "starts = 0 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("starts"), std::string::npos) << e.what();
  }
  o = NumericalIkOptions{};
  o.accept = kNaN;
  EXPECT_THROW(arm.setNumericalIkOptions(o), InvalidArgument);
  o = NumericalIkOptions{};
  o.max_iterations = 1;  // one damped step from far away cannot converge
  arm.setNumericalIkOptions(o);
  EXPECT_EQ(arm.numericalIkOptions().max_iterations, 1);
  const Pose target = arm.fk((JointVector(6) << 0.3, -1.2, 1.4, -1.5, -1.4, 0.6).finished());
  JointVector q;
  EXPECT_NE(arm.ikNearest(target, JointVector::Zero(6), q), IkStatus::Ok);
}

TEST(UrdfArm, ChainFromDhRefusesAChainAndBothDescriptionsAtOnce) {
  SerialArmParameters p = chainFromDh(densoVs6556gParameters());
  EXPECT_THROW(chainFromDh(p), InvalidArgument);  // no DH joints
  p.joints = densoVs6556gParameters().joints;
  try {
    const SerialArm both(p);
    FAIL() << "joints and chain accepted together";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("joints and chain"), std::string::npos) << e.what();
  }
}

TEST(UrdfArm, BadChainParametersAreRefusedNamingTheJointAndField) {
  SerialArmParameters p = chainFromDh(densoVs6556gParameters());
  p.chain[2].axis = Vector3d(0, 0, 2);  // not a unit vector
  try {
    const SerialArm a(p);
    FAIL() << "a non-unit axis accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("chain joint 3 'joint_3' axis"), std::string::npos) << e.what();
  }
  p = chainFromDh(densoVs6556gParameters());
  p.chain[0].q_min = 1.0;
  p.chain[0].q_max = -1.0;
  EXPECT_THROW(SerialArm{p}, InvalidArgument);
}
