// A control step allocates nothing: every workspace is preallocated at setup. The guard counts
// every call into the malloc family (operator new and Eigen's allocator included).
#include <gtest/gtest.h>

#include <vector>

#include "alloc_counter.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/control/leg_edge_ibvs.hpp"
#include "vservo/simulation/i4r_sim.hpp"
#include "vservo/features/point.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/robots/arm_constraints.hpp"
#include "vservo/robots/denso_vs6556g.hpp"
#include "vservo/simulation/arm_sim.hpp"

using namespace vservo;
using vservo::testing::AllocationGuard;

class NoAllocation : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!vservo::testing::allocationCountingAvailable())
      GTEST_SKIP() << "malloc hooks unavailable under AddressSanitizer";
  }
};

TEST_F(NoAllocation, GuardDetectsOperatorNewAndEigenAllocations) {
  AllocationGuard g;
  std::vector<int>* volatile v = new std::vector<int>(100);
  EXPECT_EQ(g.count(), 2u);  // the vector object and its buffer
  delete v;
  AllocationGuard h;
  Eigen::MatrixXd m(10, 10);  // Eigen's dynamic storage goes through malloc
  m.setZero();
  EXPECT_EQ(h.count(), 1u);
}

namespace {
void checkPointIbvsStepDoesNotAllocate(InverseSettings inverse, InteractionAt at, int n) {
  PointIbvsSettings s;
  s.lambda = 0.7;
  s.interaction = at;
  s.inverse = inverse;
  PointIbvs ibvs(s, n);
  Eigen::Matrix2Xd star(2, n), xy(2, n);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * 3.14159 * i / n;
    star.col(i) << 0.1 * std::cos(a), 0.1 * std::sin(a);
    xy.col(i) << 0.13 * std::cos(a + 0.2) + 0.01, 0.12 * std::sin(a + 0.2) - 0.02;
  }
  const Eigen::VectorXd Z = Eigen::VectorXd::Constant(n, 0.8);
  ibvs.setDesired(star, Z);
  Twist v;
  ASSERT_EQ(ibvs.computeControlLaw(xy, Z, v), StepStatus::Ok);  // warm-up
  std::size_t allocations;
  {
    AllocationGuard g;
    for (int k = 0; k < 10; ++k) {
      ibvs.computeControlLaw(xy, Z, v);
      xy *= 0.99;
    }
    allocations = g.count();
  }
  EXPECT_EQ(allocations, 0u) << "n = " << n;
}
}  // namespace

TEST_F(NoAllocation, PointIbvsControlStepSvd) {
  for (int n : {4, 8, 32})
    for (InteractionAt at : {InteractionAt::Current, InteractionAt::Desired, InteractionAt::Mean})
      checkPointIbvsStepDoesNotAllocate({}, at, n);
}

TEST_F(NoAllocation, PointIbvsControlStepDampedLeastSquares) {
  InverseSettings inv;
  inv.method = InverseMethod::DampedLeastSquares;
  inv.damping = 0.01;
  checkPointIbvsStepDoesNotAllocate(inv, InteractionAt::Current, 4);
}

TEST_F(NoAllocation, PointIbvsControlStepNormalEquations) {
  InverseSettings inv;
  inv.method = InverseMethod::NormalEquations;
  checkPointIbvsStepDoesNotAllocate(inv, InteractionAt::Current, 4);
}

TEST_F(NoAllocation, TwistIntegrationAndProjection) {
  Pose wMc = Pose::Identity();
  Twist v;
  v << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  AllocationGuard g;
  for (int k = 0; k < 100; ++k) wMc = integrateBodyTwist(wMc, v, 0.001);
  EXPECT_EQ(g.count(), 0u);
}

TEST_F(NoAllocation, SerialArmFkJacobianAndIk) {
  const SerialArm arm = densoVs6556g();
  const JointVector q = jointsFromDegrees({10, 20, 30, 40, 50, 60});
  JointVector qd = JointVector::Constant(6, 0.3), q_out(6);
  ArmJacobian J, Jd;
  IkBranch branch;
  std::size_t allocations;
  {
    AllocationGuard g;
    const Pose M = arm.fk(q);
    arm.jacobian(q, J);
    arm.jacobianFlange(q, J);
    arm.jacobianDerivative(q, qd, Jd);
    arm.jacobianFlangeDerivative(q, qd, Jd);
    const IkSolutions all = arm.ikAll(M, q, IkLimits::Ignore);
    EXPECT_EQ(all.count, 8);
    EXPECT_EQ(arm.ikNearest(M, q, q_out, IkLimits::Enforce, &branch), ArmIkStatus::Ok);
    allocations = g.count();
  }
  EXPECT_EQ(allocations, 0u);
}

TEST_F(NoAllocation, LegEdgeIbvsControlStepBothFramesAndRodCounts) {
  const I4rModel m = I4rModel::notesGeometry();
  Pose cMb = Pose::Identity();
  cMb.linear() = Vector3d(1, -1, -1).asDiagonal();
  const CameraIntrinsics cam{600, 600, 512, 384, 1024, 768};
  auto measureAt = [&](const I4rPose& p) {
    JointVector4 q;
    inverseKinematics(m, p, q);
    LegEdgeMeasurement meas;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 2; ++j) {
        const RodImage img = imageRod(m, cam, cMb, i, j, q(i), p);
        for (int e = 0; e < 2; ++e) {
          meas.pixel_lines[LegEdgeMeasurement::index(i, j, e)] = img.p[e];
          meas.valid[LegEdgeMeasurement::index(i, j, e)] = true;
        }
      }
    return meas;
  };
  const LegEdgeMeasurement goal = measureAt({Vector3d(0.15, 0.05, -1.0), 0.35});
  const LegEdgeMeasurement now = measureAt({Vector3d(0.0, 0.0, -0.95), 0.0});
  for (EdgeErrorFrame frame : {EdgeErrorFrame::Camera, EdgeErrorFrame::Pixel})
    for (RodsUsed rods : {RodsUsed::One, RodsUsed::Both}) {
      LegEdgeSettings s;
      s.error_frame = frame;
      s.rods = rods;
      LegEdgeIbvs ctl({m, cam, cMb}, s);
      ctl.setDesired(goal);
      Vector4d V;
      JointVector4 qd;
      ASSERT_EQ(ctl.computeControl(now, V, qd), StepStatus::Ok);
      std::size_t allocations;
      {
        AllocationGuard g;
        for (int k = 0; k < 10; ++k) ctl.computeControl(now, V, qd);
        allocations = g.count();
      }
      EXPECT_EQ(allocations, 0u);
    }
}

TEST_F(NoAllocation, ArmTrajectoryConstraintsEvaluate) {
  const SerialArm arm = densoVs6556g();
  const JointVector q0 = jointsFromDegrees({10, 20, 30, 40, 50, 60});
  ArmJointLimitConstraint joints(arm, Pose::Identity(), q0);
  WorkspaceConstraint workspace(defaultWorkspace(arm, Pose::Identity()));
  Eigen::VectorXd g6(6), g3(3);
  const Pose bMc = arm.fk(q0);
  std::size_t allocations;
  {
    AllocationGuard g;
    joints.reset();
    for (int k = 0; k < 10; ++k) {
      EXPECT_TRUE(joints.evaluate(bMc, g6));
      EXPECT_TRUE(workspace.evaluate(bMc, g3));
    }
    allocations = g.count();
  }
  EXPECT_EQ(allocations, 0u);
}

TEST_F(NoAllocation, EyeInHandArmStepsAndObservation) {
  Pose eMc = Pose::Identity();
  eMc.translation() << 0.0, 0.0, 0.05;
  EyeInHandArm sim(densoVs6556g(), eMc, jointsFromDegrees({10, 30, 60, 20, 50, -30}), {});
  const CameraIntrinsics cam = CameraIntrinsics::fromMetric(0.004, 110000, 110000, 160, 120, 320, 240);
  PlanarSquareTarget target;
  const Points3x4 bP = target.pointsInBase();
  Twist v;
  v << 0.01, 0.02, -0.01, 0.05, -0.02, 0.1;
  FrameClock clock(1000.0, 30.0);
  std::size_t allocations;
  {
    AllocationGuard g;
    for (long k = 0; k < 50; ++k) {
      EXPECT_EQ(sim.stepVelocity(v), StepStatus::Ok);
      EXPECT_EQ(sim.stepAcceleration(v), StepStatus::Ok);
      if (clock.due(k)) {
        const PointObservation o = observePoints(cam, sim.bMc(), bP);
        EXPECT_TRUE(o.Z.allFinite());
      }
    }
    allocations = g.count();
  }
  EXPECT_EQ(allocations, 0u);
}
