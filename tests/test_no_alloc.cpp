// A control step allocates nothing: every workspace is preallocated at setup. The guard counts
// every call into the malloc family (operator new and Eigen's allocator included).
#include <gtest/gtest.h>

#include <optional>
#include <vector>

#include "alloc_counter.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/control/pbvs.hpp"
#include "vservo/control/pose_controllers.hpp"
#include "vservo/control/task_controller.hpp"
#include "vservo/control/task.hpp"
#include "vservo/control/two_half_d.hpp"
#include "vservo/geometry/homography.hpp"
#include "vservo/features/line.hpp"
#include "vservo/control/leg_edge_ibvs.hpp"
#include "vservo/control/hexapod_leg_ibvs.hpp"
#include "vservo/simulation/hexapod_robot.hpp"
#include "vservo/experiments/i4r.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/simulation/rod_cameras.hpp"
#include "vservo/vision/edge_set_tracker.hpp"
#include "vservo/vision/render.hpp"
#include "vservo/features/point.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/planning/arm_constraints.hpp"
#include "vservo/robots/denso_vs6556g.hpp"
#include "vservo/simulation/arm_sim.hpp"
#include "vservo/control/aibvs.hpp"
#include "vservo/features/six_features.hpp"
#include "vservo/planning/planner.hpp"
#include "vservo/experiments/arm.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/io/urdf_arm.hpp"
#include "vservo/planning/predictive.hpp"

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
    const double a = kTwoPi * i / n;
    star.col(i) << 0.1 * std::cos(a), 0.1 * std::sin(a);
    xy.col(i) << 0.13 * std::cos(a + 0.2) + 0.01, 0.12 * std::sin(a + 0.2) - 0.02;
  }
  const Eigen::VectorXd Z = Eigen::VectorXd::Constant(n, 0.8);
  ibvs.setDesired(star, Z);
  Twist v;
  ASSERT_EQ(ibvs.step(xy, Z, v), StepStatus::Ok);  // warm-up
  std::size_t allocations;
  {
    AllocationGuard g;
    for (int k = 0; k < 10; ++k) {
      ibvs.step(xy, Z, v);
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

// The stacked task (control/task.hpp): setting the current features and the step, with every
// kind of feature, each interaction choice, each inverse and an adaptive gain.
TEST_F(NoAllocation, StackedTaskFeaturesAndStep) {
  for (InverseMethod m : {InverseMethod::NormalEquations, InverseMethod::Svd, InverseMethod::DampedLeastSquares})
    for (InteractionAt at : {InteractionAt::Current, InteractionAt::Desired, InteractionAt::Mean}) {
      TaskSettings ts;
      ts.features = {TaskFeatureKind::Point, TaskFeatureKind::Point, TaskFeatureKind::Line,
                     TaskFeatureKind::LogDepth, TaskFeatureKind::TranslationCdMc, TaskFeatureKind::TranslationCMo,
                     TaskFeatureKind::ThetaUCdRc, TaskFeatureKind::ThetaUCRcd};
      ts.gain = AdaptiveGain::adaptive(4.0, 0.4, 30.0);
      ts.interaction = at;
      ts.inverse.method = m;
      ts.inverse.damping = 0.01;
      Task task(ts);
      TaskFeatures d = task.makeFeatures(), c = task.makeFeatures();
      LineFeature l;
      l.rho = 0.05;
      l.plane << 0.1, 0.2, 1.0, -0.9;
      d.setPoint(0, 0.1, 0.1, 0.8);
      d.setPoint(1, -0.1, 0.05, 0.8);
      d.setLine(2, l);
      d.setLogDepth(3, 0.0, 0.0, 0.8, 1.0);
      d.setTranslationCMo(5, Vector3d(0.0, 0.0, 0.8));
      task.setDesired(d);
      const Pose cdMc = poseFromTranslationRotationVector({0.1, -0.2, 0.05}, {0.1, 0.2, -0.3});
      Twist v;
      std::size_t allocations;
      {
        AllocationGuard g;
        for (int k = 0; k < 10; ++k) {
          const double a = 0.01 * k;
          c.setPoint(0, 0.12 + a, 0.09, 0.9);
          c.setPoint(1, -0.08, 0.06 - a, 0.85);
          c.setLine(2, l);
          c.setLogDepth(3, 0.01, 0.0, 0.9, 0.9 / 0.8);
          c.setTranslationCdMc(4, cdMc);
          c.setTranslationCMo(5, Vector3d(0.01, a, 0.9));
          c.setThetaU(6, cdMc.linear());
          c.setThetaU(7, cdMc.linear().transpose());
          EXPECT_EQ(task.step(c, v), StepStatus::Ok);
        }
        allocations = g.count();
      }
      EXPECT_EQ(allocations, 0u) << toString(m) << " " << toString(at);
    }
}

TEST_F(NoAllocation, PbvsAndTwoHalfDSteps) {
  const Pose cdMo = poseFromTranslationRotationVector({0.0, 0.0, 0.75}, Vector3d::Zero());
  const Pose cMo = poseFromTranslationRotationVector({0.1, -0.1, 1.1}, {0.2, -0.1, 0.8});
  for (PbvsError err : {PbvsError::CdMc, PbvsError::CMo}) {
    PbvsSettings s;
    s.error = err;
    s.gain = AdaptiveGain::adaptive(2.0, 0.2, 20.0);
    Pbvs pbvs(s);
    pbvs.setDesired(cdMo);
    Twist v;
    std::size_t allocations;
    {
      AllocationGuard g;
      for (int k = 0; k < 10; ++k) EXPECT_EQ(pbvs.step(cMo, v), StepStatus::Ok);
      allocations = g.count();
    }
    EXPECT_EQ(allocations, 0u) << toString(err);
  }
  TwoHalfD law({});
  law.setDesired(Vector2d(0.01, 0.02), 0.75);
  Twist v;
  std::size_t allocations;
  {
    AllocationGuard g;
    for (int k = 0; k < 10; ++k) {
      EXPECT_EQ(law.stepFromPose(cMo, cdMo, Vector3d(0.01, 0.02, 0.0), v), StepStatus::Ok);
      EXPECT_EQ(law.step(Vector2d(0.1, 0.0), 0.9, cdMo.linear() * cMo.linear().transpose(), v), StepStatus::Ok);
    }
    allocations = g.count();
  }
  EXPECT_EQ(allocations, 0u);
}

TEST_F(NoAllocation, HomographyAndTwoHalfDFromIt) {
  Eigen::Matrix3Xd oP(3, 4);
  oP << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1, 0, 0, 0, 0;
  const Pose cdMo = poseFromTranslationRotationVector({0.0, 0.0, 0.75}, Vector3d::Zero());
  const Pose cMo = poseFromTranslationRotationVector({0.1, -0.1, 1.1}, {0.2, -0.1, 0.8});
  Eigen::Matrix2Xd xs(2, 4), x(2, 4);
  for (int i = 0; i < 4; ++i) {
    const Vector3d Pd = cdMo * Vector3d(oP.col(i)), P = cMo * Vector3d(oP.col(i));
    xs.col(i) = Pd.head<2>() / Pd.z();
    x.col(i) = P.head<2>() / P.z();
  }
  HomographyEstimator est(4);
  TwoHalfD law({});
  law.setDesired(xs.col(0), 0.75);
  Matrix3d H;
  Twist v;
  std::size_t allocations;
  {
    AllocationGuard g;
    for (int k = 0; k < 10; ++k) {
      EXPECT_TRUE(est.estimate(xs, x, H));
      EXPECT_EQ(law.stepFromHomography(H, Vector3d::UnitZ(), x.col(0), v), StepStatus::Ok);
    }
    allocations = g.count();
  }
  EXPECT_EQ(allocations, 0u);
  // behind the Controller interface, from the measured points
  TwoHalfDController ctl({}, 4, 0, Vector3d::UnitZ());
  ctl.setDesired(xs, 0.75);
  Measurements m(4, 0);
  m.xy = x;
  for (auto& s : m.point_status) s = FeatureStatus::Ok;
  ControlInput in;
  in.measurements = &m;
  Command c = Command::cameraTwist(Twist::Zero());
  ASSERT_EQ(ctl.update(in, c), StepStatus::Ok);
  AllocationGuard g;
  for (int k = 0; k < 10; ++k) EXPECT_EQ(ctl.update(in, c), StepStatus::Ok);
  EXPECT_EQ(g.count(), 0u);
}

TEST_F(NoAllocation, PbvsControllerUpdate) {
  PbvsController pbvs({}, Pose::Identity());
  pbvs.setDesired(poseFromTranslationRotationVector({0.0, 0.0, 0.6}, Vector3d::Zero()));
  Measurements m;
  RobotState state;
  state.has_camera_pose = true;
  state.bMc = poseFromTranslationRotationVector({0.1, 0.0, -1.0}, Vector3d(0, 0.2, 0));
  ControlInput in;
  in.measurements = &m;
  in.robot = &state;
  Command c = Command::cameraTwist(Twist::Zero());
  ASSERT_EQ(pbvs.update(in, c), StepStatus::Ok);
  AllocationGuard g;
  for (int k = 0; k < 10; ++k) {
    in.measurements = (k % 2) ? &m : nullptr;
    pbvs.update(in, c);
  }
  EXPECT_EQ(g.count(), 0u);
}

TEST_F(NoAllocation, TwoHalfDPoseControllerUpdateWithTheContinuousGain) {
  const Pose cdMo = poseFromTranslationRotationVector({0.0, 0.0, 0.6}, Vector3d::Zero());
  TwoHalfDPoseController ctl({}, Pose::Identity(), cdMo, Vector3d(-0.1, -0.1, 0.0));
  ctl.setSmoothStart(SmoothStart{4.0});
  Measurements m;
  RobotState state;
  state.has_camera_pose = true;
  state.bMc = poseFromTranslationRotationVector({0.1, 0.0, -1.0}, Vector3d(0, 0.2, 0));
  ControlInput in;
  in.measurements = &m;
  in.robot = &state;
  Command c = Command::cameraTwist(Twist::Zero());
  ASSERT_EQ(ctl.update(in, c), StepStatus::Ok);
  AllocationGuard g;
  for (int k = 0; k < 10; ++k) {
    in.measurements = (k % 2) ? &m : nullptr;
    in.time_s = 0.01 * k;
    EXPECT_EQ(ctl.update(in, c), StepStatus::Ok);
  }
  EXPECT_EQ(g.count(), 0u);
}

TEST_F(NoAllocation, TaskControllerUpdateOfPointsALinePoseFeaturesAndADepth) {
  Eigen::Matrix3Xd oP(3, 4);
  oP << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1, 0, 0, 0, 0;
  const Pose cdMo = poseFromTranslationRotationVector({0.0, 0.0, 0.6}, Vector3d::Zero());
  const Pose cMo = poseFromTranslationRotationVector({0.05, -0.02, 0.9}, Vector3d(0.1, -0.1, 0.5));
  std::vector<TaskControllerFeature> f(6);
  f[0] = {TaskFeatureKind::Point, 0, 1};
  f[1] = {TaskFeatureKind::Point, 2, 1};
  f[2] = {TaskFeatureKind::Line, 0, 1};
  f[3] = {TaskFeatureKind::LogDepth, 1, 1};
  f[4] = {TaskFeatureKind::ThetaUCdRc, 0, 1};
  f[5] = {TaskFeatureKind::TranslationCMo, 0, 1};
  TaskController ctl({}, f, oP, Pose::Identity());
  ctl.setDesired(cdMo);
  ctl.setSmoothStart(SmoothStart{4.0});
  Measurements m(4, 0);
  for (int i = 0; i < 4; ++i) {
    const Vector3d P = cMo * Vector3d(oP.col(i));
    m.xy.col(i) = P.head<2>() / P.z();
    m.depth_m(i) = P.z();
    m.point_status[static_cast<std::size_t>(i)] = FeatureStatus::Ok;
  }
  RobotState state;
  state.has_camera_pose = true;
  state.bMc = cMo.inverse();
  ControlInput in;
  in.measurements = &m;
  in.robot = &state;
  Command c = Command::cameraTwist(Twist::Zero());
  ctl.start(in);
  ASSERT_EQ(ctl.update(in, c), StepStatus::Ok);
  AllocationGuard g;
  for (int k = 0; k < 10; ++k) {
    in.measurements = (k % 2) ? &m : nullptr;
    in.time_s = 0.01 * k;
    EXPECT_EQ(ctl.update(in, c), StepStatus::Ok);
  }
  EXPECT_EQ(g.count(), 0u);
}

TEST_F(NoAllocation, PointIbvsWithAdaptiveGain) {
  PointIbvsSettings s;
  s.adaptive = AdaptiveGain::adaptive(4.0, 0.4, 30.0);
  PointIbvs ibvs(s, 4);
  Eigen::Matrix2Xd star(2, 4), xy(2, 4);
  star << 0.1, -0.1, -0.1, 0.1, 0.1, 0.1, -0.1, -0.1;
  xy = 1.2 * star;
  const Eigen::VectorXd Z = Eigen::VectorXd::Constant(4, 0.8);
  ibvs.setDesired(star, Z);
  Twist v;
  AllocationGuard g;
  for (int k = 0; k < 10; ++k) ibvs.step(xy, Z, v);
  EXPECT_EQ(g.count(), 0u);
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
    EXPECT_EQ(arm.ikNearest(M, q, q_out, IkLimits::Enforce, &branch), IkStatus::Ok);
    allocations = g.count();
  }
  EXPECT_EQ(allocations, 0u);
}

TEST_F(NoAllocation, UrdfChainFkJacobianDerivativeAndNumericalIk) {
  // The 7-joint Panda from its URDF (loading allocates; the kinematics and the IK must not).
  const SerialArm arm(loadUrdfArm(std::string(VSERVO_SOURCE_DIR) + "/scenarios/arms/panda.urdf", "base_link", "flange"));
  const JointVector q = (JointVector(7) << 0.1, -0.3, 0.2, -1.8, 0.1, 1.6, 0.4).finished();
  const JointVector q_ref = q + JointVector::Constant(7, 0.05);
  JointVector qd = JointVector::Constant(7, 0.3), q_out(7);
  ArmJacobian J, Jd;
  std::size_t allocations;
  {
    AllocationGuard g;
    const Pose M = arm.fk(q);
    arm.jacobian(q, J);
    arm.jacobianFlange(q, J);
    arm.jacobianDerivative(q, qd, Jd);
    arm.jacobianFlangeDerivative(q, qd, Jd);
    EXPECT_EQ(arm.ikNearest(M, q_ref, q_out, IkLimits::Enforce), IkStatus::Ok);
    const IkSolutions all = arm.ikAll(M, q_ref, IkLimits::Enforce);
    EXPECT_EQ(all.status, IkStatus::Ok);
    allocations = g.count();
  }
  EXPECT_EQ(allocations, 0u);
}

TEST_F(NoAllocation, LegEdgeIbvsControlStepBothFramesAndRodCounts) {
  const I4rModel m = I4rModel::defaultGeometry();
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
      ASSERT_EQ(ctl.step(now, V, qd), StepStatus::Ok);
      std::size_t allocations;
      {
        AllocationGuard g;
        for (int k = 0; k < 10; ++k) ctl.step(now, V, qd);
        allocations = g.count();
      }
      EXPECT_EQ(allocations, 0u);
    }
}

TEST_F(NoAllocation, HexapodLawStepsRobotStepsAndEdgeObservation) {
  const HexapodModel m;
  const CameraIntrinsics cam{500, 500, 512, 384, 1024, 768};
  Pose cMb = Pose::Identity();
  cMb.translation() = Vector3d(0.0, 0.0, 0.1);  // the camera 0.1 m below the base centre, looking up
  Pose start = m.home;
  start.translation() += Vector3d(0.03, -0.02, 0.02);
  KinematicHexapod robot(m, start, 1000.0), at_goal(m, m.home, 1000.0);
  HexapodCameraSettings cs;
  cs.camera = cam;
  cs.cMb = cMb;
  cs.noise_max_rad = 1e-3;
  HexapodEdgeCamera camera(cs, robot), goal_camera(cs, at_goal);
  Measurements goal(0, kHexapodEdges), now(0, kHexapodEdges);
  goal_camera.observe(m.home, 0.0, goal);
  camera.observe(start, 0.0, now);
  for (HexapodFeature f : {HexapodFeature::LegDirection, HexapodFeature::EdgeNormal}) {
    HexapodLawSettings s;
    s.feature = f;
    s.min_sigma = 1e-6;
    HexapodController ctl(HexapodLawModel::from(m, cam, cMb), s, m.qdot_max);
    ctl.setDesired(goal);
    RobotState state;
    robot.state(state);
    ControlInput in;
    in.measurements = &now;
    in.robot = &state;
    Command cmd = Command::zero(CommandKind::JointVelocity, 6);
    ASSERT_EQ(ctl.update(in, cmd), StepStatus::Ok);
    ASSERT_EQ(robot.send(cmd), StepStatus::Ok);
    std::size_t allocations;
    {
      AllocationGuard g;
      for (int k = 0; k < 10; ++k) {
        camera.observe(robot.bMp(), cs.noise_max_rad, now);
        robot.state(state);
        ctl.update(in, cmd);
        robot.send(cmd);
      }
      allocations = g.count();
    }
    EXPECT_EQ(allocations, 0u) << toString(f);
    EXPECT_EQ(robot.lastRefusal(), "");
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

TEST_F(NoAllocation, AibvsAccelerationStep) {
  for (int n : {4, 8}) {
    PointAibvs ctl(AibvsSettings{}, n);
    Eigen::Matrix2Xd star(2, n), xy(2, n);
    for (int i = 0; i < n; ++i) {
      const double a = kTwoPi * i / n;
      star.col(i) << 0.1 * std::cos(a), 0.1 * std::sin(a);
      xy.col(i) << 0.13 * std::cos(a + 0.2) + 0.01, 0.12 * std::sin(a + 0.2) - 0.02;
    }
    ctl.setDesired(star);
    const Eigen::VectorXd Z = Eigen::VectorXd::Constant(n, 0.8);
    Twist V, A;
    V << 0.01, -0.02, 0.03, 0.04, -0.05, 0.06;
    ASSERT_EQ(ctl.step(xy, Z, V, A), StepStatus::Ok);  // warm-up
    AllocationGuard g;
    for (int k = 0; k < 10; ++k) {
      ctl.step(xy, Z, V, A);
      V += 0.001 * A;
      xy *= 0.99;
    }
    EXPECT_EQ(g.count(), 0u) << "n = " << n;
  }
}

TEST_F(NoAllocation, SixFeatureJacobianInteractionAndPlannerObjective) {
  Points4 s;
  s << 0.10, 0.21, 0.19, 0.08, -0.20, -0.18, -0.05, -0.07;
  const Vector4d Z(0.41, 0.40, 0.39, 0.40);
  const Points3x4 cP = backProject(s, Z);
  const Vector6d sn_star = sixFeatures(s * 1.1);
  const Vector6d W = Vector6d::Ones();
  Twist v;
  v << 0.01, -0.01, 0.005, 0.03, -0.02, 0.05;
  Matrix68d J;
  Matrix6d A;
  Vector6d grad, sn, e;
  double f = 0.0;
  AllocationGuard g;
  for (int k = 0; k < 10; ++k) {
    sixFeatureJacobian(s, J);
    sixFeatureInteraction(s, Z, A);
    sn = sixFeatures(s);
    e = sixFeatureError(sn, sn_star);
    f += exactStageObjective(cP, sn_star, W, v, 6.366, &grad);
    s *= 1.001;
  }
  EXPECT_EQ(g.count(), 0u);
  EXPECT_TRUE(std::isfinite(f) && J.allFinite() && A.allFinite() && e.allFinite());
}

namespace {
// Records the allocations made by the planner between two consecutive samples of one candidate
// trajectory (pose composition, exponential, constraint bookkeeping): IPOPT's own work happens
// between trajectories, never between samples of one.
class AllocationProbe : public TrajectoryConstraint {
 public:
  int size() const override { return 1; }
  std::string name(int) const override { return "probe"; }
  void bounds(Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> up) const override {
    lo(0) = -1e3;
    up(0) = 1e3;
  }
  void reset() override { first_ = true; }
  bool evaluate(const Pose& bMc, Eigen::Ref<Eigen::VectorXd> g) override {
    const std::size_t now = guard_.count();
    if (!first_) {
      between_ += now - last_;
      ++pairs_;
    }
    first_ = false;
    g(0) = bMc.translation().x();
    last_ = guard_.count();
    return true;
  }
  std::size_t between() const { return between_; }
  long pairs() const { return pairs_; }

 private:
  AllocationGuard guard_;
  bool first_ = true;
  std::size_t last_ = 0, between_ = 0;
  long pairs_ = 0;
};
}  // namespace

TEST_F(NoAllocation, PlannerTrajectoryEvaluationBetweenSamples) {
  Points4 s0, s_star;
  s0 << 0.10, 0.19, 0.21, 0.12, -0.20, -0.18, -0.09, -0.11;
  s_star << 0.02, 0.11, 0.11, 0.02, -0.22, -0.22, -0.13, -0.13;
  PlanningProblem p = PlanningProblem::fromImage(s0, Vector4d(0.41, 0.40, 0.39, 0.40), s_star, Pose::Identity());
  AllocationProbe probe;
  p.constraints = {&probe};
  PlannerSettings st;
  st.camera = {440, 440, 120, 187, 320, 240};
  const PlanResult r = TrajectoryPlanner(st).plan(p, PlanMode::Decoupled);
  EXPECT_NE(r.status, PlanStatus::SolverFailed) << r.message;
  EXPECT_GT(probe.pairs(), 1000);
  EXPECT_EQ(probe.between(), 0u);
}

// ------------------------------------------------------------------ the servo loop

#include "vservo/control/point_controllers.hpp"
#include "vservo/loop/servo_loop.hpp"
#include "vservo/simulation/free_camera.hpp"
#include "vservo/simulation/point_camera.hpp"
#include "vservo/core/units.hpp"

namespace {
/// Counts the allocations between the observer's calls after a warm-up of `skip` cycles.
class LoopAllocationProbe final : public LoopObserver {
 public:
  explicit LoopAllocationProbe(long skip) : skip_(skip) {}
  void onCycle(const CycleInfo& c) override {
    if (c.stage_cycle == skip_) guard_.emplace();
    if (c.stage_cycle > skip_) allocations = guard_->count();
    ++cycles;
  }
  std::optional<AllocationGuard> guard_;
  std::size_t allocations = 0;
  long cycles = 0;

 private:
  long skip_;
};
}  // namespace

TEST_F(NoAllocation, ServoLoopCyclesWithPointIbvsOnTheFreeCameraAndTheArmDoNotAllocate) {
  const CameraIntrinsics cam{800, 800, 320, 240, 640, 480};
  Eigen::Matrix3Xd P(3, 4);
  P << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1, 0, 0, 0, 0;
  Eigen::Matrix2Xd xy_star(2, 4);
  Eigen::VectorXd Z_star(4);
  for (int i = 0; i < 4; ++i) {
    const Projection p = project(cam, Pose(Eigen::Translation3d(0, 0, 0.6)) * Vector3d(P.col(i)));
    xy_star.col(i) = p.xy;
    Z_star(i) = p.Z;
  }
  PointIbvsSettings law;
  VelocityLimits sat;
  sat.linear = 0.05;
  sat.angular = 0.2;
  PointIbvsController ibvs(law, 4, {}, sat);
  ibvs.setDesired(xy_star, Z_star);
  {  // free camera, a frame at every cycle (saturation on)
    const Pose cMo = poseFromTranslationRotationVector({0.03, -0.02, 0.9}, {0.1, -0.05, 0.4});
    FreeCameraRobot robot(cMo.inverse(), 0.01);
    PointCameraSettings cs;
    cs.camera = cam;
    cs.pixel_noise_px = 0.2;
    PointCamera camera(cs, P, [&] { return robot.bMc(); });
    PassThroughExtractor ex(4, 0);
    ServoLoop loop(robot, camera, ex);
    LoopAllocationProbe probe(5);
    LoopRun run;
    run.controller = &ibvs;
    run.stop.max_time_s = 2.0;
    run.observer = &probe;
    loop.run(run);
    EXPECT_EQ(probe.cycles, 201);
    EXPECT_EQ(probe.allocations, 0u) << "allocations in 195 loop cycles";
  }
  {  // the eye-in-hand arm at 1 kHz, frames at 30 fps (the twist held in between)
    const SerialArm arm = densoVs6556g();
    const JointVector q0 = jointsFromDegrees({0, -20, 90, 0, 40, 0});
    Pose eMc = Pose::Identity();
    eMc.translation() << 0, 0, 0.06;
    EyeInHandArm sim(arm, eMc, q0, ArmSimSettings{});
    const Pose bMc0 = sim.bMc();
    Eigen::Matrix3Xd bP = bMc0 * (Pose(Eigen::Translation3d(0.01, 0.0, 0.65)) * P);
    PointCameraSettings cs;
    cs.camera = cam;
    cs.fps = 30.0;
    cs.rate_hz = 1000.0;
    cs.exact_normalised = true;
    PointCamera camera(cs, bP, [&] { return sim.bMc(); });
    PassThroughExtractor ex(4, 0);
    ServoLoop loop(sim, camera, ex);
    LoopAllocationProbe probe(50);
    LoopRun run;
    run.controller = &ibvs;
    run.stop.max_time_s = 1.0;
    run.observer = &probe;
    loop.run(run);
    EXPECT_EQ(probe.cycles, 1001);
    EXPECT_EQ(probe.allocations, 0u) << "allocations in 950 loop cycles";
  }
  {  // a camera with lens distortion: projection and undistortion of every point at every cycle
    CameraIntrinsics lens = cam;
    lens.distortion = {-0.25, 0.05, 1e-3, -5e-4, 0.0};
    const Pose cMo = poseFromTranslationRotationVector({0.03, -0.02, 0.9}, {0.1, -0.05, 0.4});
    FreeCameraRobot robot(cMo.inverse(), 0.01);
    PointCameraSettings cs;
    cs.camera = lens;
    cs.model = lens;
    PointCamera camera(cs, P, [&] { return robot.bMc(); });
    PassThroughExtractor ex(4, 0);
    ServoLoop loop(robot, camera, ex);
    LoopAllocationProbe probe(5);
    LoopRun run;
    run.controller = &ibvs;
    run.stop.max_time_s = 1.0;
    run.observer = &probe;
    loop.run(run);
    EXPECT_EQ(probe.cycles, 101);
    EXPECT_EQ(probe.allocations, 0u) << "allocations in 95 loop cycles with distortion";
  }
}

// ---- the visual predictive controller (planning/predictive.hpp; issue 15) ----

// Its objective, constraints and their derivatives, and a loop step without a solve (between
// frames, and a frame on which no solve is due), allocate nothing. (A step with a solve does:
// IPOPT and MUMPS allocate inside OptimizeTNLP.)
TEST_F(NoAllocation, PredictiveEvaluationAndStepsWithoutASolve) {
  const Scenario sc = loadScenario(std::string(VSERVO_SOURCE_DIR) + "/scenarios/predictive_test1.yaml");
  const ArmSetup& setup = std::get<ArmIbvsTask>(sc.task).setup;
  PredictiveSettings ps = std::get<ArmIbvsTask>(sc.task).predictive;
  ps.camera = setup.camera;
  ps.solve_every = 2;
  PredictiveArmModel model;
  model.arm = setup.arm;
  model.eMc = setup.eMc;
  model.has_workspace = true;
  model.workspace = setup.workspace;
  PredictiveController c(ps, PointDepthSettings{}, &model);
  const Points3x4 bP = setup.target.pointsInBase();
  c.setDesired(observePoints(setup.camera, setup.bMcd(), bP).xy);
  const SerialArm arm(setup.arm);
  RobotState robot;
  robot.q = setup.q0;
  robot.has_camera_pose = true;
  robot.bMc = arm.fk(setup.q0) * setup.eMc;
  const PointObservation o = observePoints(setup.camera, robot.bMc, bP);
  Measurements m(4, 0);
  m.uv = o.uv;
  m.xy = o.xy;
  m.depth_m = o.Z;
  for (auto& s : m.point_status) s = FeatureStatus::Ok;
  ControlInput in;
  in.robot = &robot;
  in.measurements = &m;
  Command cmd;
  cmd.value.setZero(6);
  c.start(in);
  ASSERT_EQ(c.update(in, cmd), StepStatus::Ok);  // frame 0: a solve (allocates inside IPOPT)
  ASSERT_TRUE(c.plan().valid);
  PredictiveState st;
  st.s = o.xy;
  st.Z = o.Z;
  st.q = setup.q0;
  st.bMc = robot.bMc;
  c.prepare(st);
  const int n = c.variables(), mm = c.constraints();
  Eigen::VectorXd x = Eigen::VectorXd::Constant(n, 0.01), grad(n), g(mm), J(mm * n);
  double f = 0.0;
  std::size_t allocations;
  {
    AllocationGuard guard;
    for (int k = 0; k < 3; ++k) {
      x(0) += 1e-3;  // a new point each time (no cache hit)
      EXPECT_TRUE(c.objective(x.data(), f, grad.data()));
      EXPECT_TRUE(c.constraintValues(x.data(), g.data()));
      EXPECT_TRUE(c.constraintJacobian(x.data(), J.data()));
    }
    in.measurements = nullptr;  // cycles between frames
    for (int k = 1; k <= 30; ++k) {
      in.time_s = k * 1e-3;
      EXPECT_EQ(c.update(in, cmd), StepStatus::Ok);
    }
    in.measurements = &m;  // frame 1: no solve due (solve_every 2)
    in.time_s = 1.0 / 30.0;
    EXPECT_EQ(c.update(in, cmd), StepStatus::Ok);
    allocations = guard.count();
  }
  EXPECT_EQ(c.lastFrameStatus(), PredictiveSolve::Held);
  EXPECT_EQ(allocations, 0u);
}

TEST_F(NoAllocation, EdgeSetTrackerTrackingStepsOfARenderedRodAllocateNothingAfterWarmUp) {
  // A rod moving 2 px a frame (the normal search from the constant-velocity prediction, no wide
  // search, no LSD): the images are rendered before the guard, only the tracking is counted.
  RenderSettings rs;
  rs.width = 640;
  rs.height = 480;
  rs.noise_std = 1.0;
  SceneRenderer renderer(rs);
  const double angle = 0.4;
  const Vector2d d(std::cos(angle), std::sin(angle)), n(-d.y(), d.x());
  std::vector<cv::Mat> frames;
  std::vector<RodSilhouette> rods;
  for (int k = 0; k < 10; ++k) {
    const Vector2d c = Vector2d(300, 240) + 2.0 * k * n;
    RodSilhouette r;
    r.line[0] = Vector3d(n.x(), n.y(), -n.dot(c) - 6.0);
    r.line[1] = Vector3d(-n.x(), -n.y(), n.dot(c) - 6.0);
    r.a_px = c - 150.0 * d;
    r.b_px = c + 150.0 * d;
    rods.push_back(r);
    frames.push_back(renderer.renderRods({r}));
  }
  EdgeSetTracker t(2, {});
  const ImageLens identity;
  t.beginFrame(frames[0], identity);
  for (int e = 0; e < 2; ++e) {
    TrackedEdge coarse;
    coarse.line = rods[0].line[e];
    coarse.p0 = rods[0].a_px;
    coarse.p1 = rods[0].b_px;
    ASSERT_EQ(t.initialise(e, coarse), EdgeStatus::Ok);
  }
  std::size_t allocations = 0;
  for (std::size_t k = 1; k < frames.size(); ++k) {
    AllocationGuard g;
    t.beginFrame(frames[k], identity);
    for (int e = 0; e < 2; ++e) EXPECT_EQ(t.track(e), EdgeStatus::Ok) << "frame " << k;
    t.separatePair(0);
    if (k >= 4) allocations += g.count();  // frames 1-3: the scratch vectors grow
  }
  EXPECT_EQ(t.reinitialisations(), 0);
  EXPECT_EQ(allocations, 0u);
}
