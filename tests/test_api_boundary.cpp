// No silent wrong answers at the API boundary: every public function that takes a size, a model
// or a camera checks it (setup functions throw InvalidArgument naming the argument; loop-time
// functions return a status or NaN), one test per case found. The first four are the cases a new
// user met (SerialArm sizes, the I4R's mirrored assembly, the default I4R model, a zero camera).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "vservo/control/aibvs.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/control/point_controllers.hpp"
#include "vservo/control/stop_rule.hpp"
#include "vservo/control/leg_edge_controller.hpp"
#include "vservo/control/least_squares.hpp"
#include "vservo/core/error.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/vision/opencv_image.hpp"
#include "vservo/vision/pnp.hpp"
#include "vservo/vision/rod_edge_extractor.hpp"
#include "vservo/robots/denso_vs6556g.hpp"
#include "vservo/robots/i4r.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/simulation/arm_sim.hpp"
#include "vservo/simulation/free_camera.hpp"
#include "vservo/simulation/i4r_robot.hpp"
#include "vservo/simulation/rod_cameras.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

namespace {
bool allNaN(const Eigen::Ref<const Eigen::MatrixXd>& m) { return m.array().isNaN().all(); }
}  // namespace

// ------------------------------------------------------------------ 1. SerialArm sizes

TEST(ApiBoundary, SerialArmFkJacobianAndMarginsOfAWrongSizedJointVectorAreNaNNotAStaleSlot) {
  const SerialArm arm = densoVs6556g();
  const JointVector q5 = jointsFromDegrees({10, -20, 90, 0, 40});
  EXPECT_TRUE(allNaN(arm.fk(q5).matrix()));
  ArmJacobian J;
  arm.jacobian(q5, J);
  EXPECT_EQ(J.cols(), 6);
  EXPECT_TRUE(allNaN(J));
  arm.jacobianFlange(q5, J);
  EXPECT_TRUE(allNaN(J));
  const JointVector q6 = jointsFromDegrees({10, -20, 90, 0, 40, 0});
  arm.jacobianDerivative(q6, q5, J);  // q_dot of the wrong size
  EXPECT_TRUE(allNaN(J));
  arm.jacobianFlangeDerivative(q5, q6, J);
  EXPECT_TRUE(allNaN(J));
  EXPECT_TRUE(allNaN(arm.limitMargins(q5)));
  EXPECT_FALSE(arm.withinLimits(q5));
  EXPECT_TRUE(allNaN(arm.linkPose(q6, 7).matrix()));
  EXPECT_TRUE(allNaN(arm.linkPose(q6, -1).matrix()));
  // The right size gives finite values, and the IK refuses the wrong one.
  EXPECT_TRUE(arm.fk(q6).matrix().allFinite());
  arm.jacobian(q6, J);
  EXPECT_TRUE(J.allFinite());
  JointVector out;
  EXPECT_EQ(arm.ikNearest(arm.fk(q6), q5, out), IkStatus::InvalidInput);
}

TEST(ApiBoundary, TheArmPlantTurnsAWrongSizedJointCommandIntoInvalidInputWithoutMoving) {
  Pose eMc = Pose::Identity();
  EyeInHandArm sim(densoVs6556g(), eMc, jointsFromDegrees({10, -20, 90, 0, 40, 0}), ArmSimSettings{});
  Command c = Command::zero(CommandKind::JointVelocity, 5);
  EXPECT_EQ(sim.send(c), StepStatus::InvalidInput);
  EXPECT_EQ(sim.steps(), 0);
}

TEST(ApiBoundary, TheDensoHomePoseIsWristSingularAndItsCoincidentIkBranchesAreMarked) {
  const SerialArm arm = densoVs6556g();
  const JointVector home = JointVector::Zero(6);
  const IkSolutions all = arm.ikAll(arm.fk(home), home, IkLimits::Ignore);
  ASSERT_EQ(all.status, IkStatus::Ok);
  int coincident = 0;
  for (int i = 0; i < all.count; ++i) coincident += all.solution[static_cast<std::size_t>(i)].coincident ? 1 : 0;
  EXPECT_GT(coincident, 0) << all.count << " solutions, none marked";
  // Away from the singularity no branch coincides.
  const JointVector q = jointsFromDegrees({10, -20, 90, 30, 40, -15});
  const IkSolutions regular = arm.ikAll(arm.fk(q), q, IkLimits::Ignore);
  for (int i = 0; i < regular.count; ++i) EXPECT_FALSE(regular.solution[static_cast<std::size_t>(i)].coincident);
}

// ------------------------------------------------------------------ 2. the I4R's assembly modes

TEST(ApiBoundary, I4rForwardKinematicsFromTheDefaultGuessReportsTheMirroredAssembly) {
  const I4rModel m;
  const I4rPose goal{Vector3d(0.150, 0.050, -1.000), 20.0 * kRadPerDeg};
  JointVector4 q;
  ASSERT_EQ(inverseKinematics(m, goal, q), IkStatus::Ok);
  // What the user met: from I4rPose{} Newton converges, to the plate above the motors.
  const FkResult mirrored = forwardKinematics(m, q, I4rPose{});
  ASSERT_TRUE(mirrored.converged);
  EXPECT_EQ(mirrored.assembly, I4rAssembly::Above);
  EXPECT_FALSE(mirrored.working());
  EXPECT_GT(mirrored.pose.E.z(), 0.5);
  // From the working-mode guess (or the default overload) it is the goal.
  const FkResult fk = forwardKinematics(m, q);
  ASSERT_TRUE(fk.working());
  EXPECT_EQ(fk.assembly, I4rAssembly::Below);
  EXPECT_LT((fk.pose.E - goal.E).norm(), 1e-9);
  EXPECT_NEAR(fk.pose.theta, goal.theta, 1e-9);
}

// ------------------------------------------------------------------ 3. the default I4R model

TEST(ApiBoundary, DefaultI4rModelIsTheDocumentedGeometryAndValidates) {
  const I4rModel m;
  EXPECT_EQ(m.validate(), "");
  EXPECT_NEAR(m.legs[0].P.x(), 0.300, 1e-15);
  EXPECT_NEAR(m.legs[3].EB.y(), -0.100, 1e-15);
  EXPECT_EQ(m.legs[1].eps, 1.0);
  EXPECT_EQ(I4rModel::defaultGeometry().validate(), "");
}

TEST(ApiBoundary, I4rInverseKinematicsRefusesAnInvalidModelAndANonFinitePose) {
  I4rModel bad;
  bad.gamma = 0.3;  // no longer EB_1 - EB_2
  ASSERT_NE(bad.validate(), "");
  JointVector4 q = JointVector4::Constant(7.0);
  EXPECT_EQ(inverseKinematics(bad, {Vector3d(0, 0, -0.95), 0.0}, q), IkStatus::InvalidInput);
  EXPECT_EQ(q, JointVector4::Constant(7.0));  // untouched
  EXPECT_EQ(inverseKinematics(I4rModel{}, {Vector3d(0, kNaN, -0.95), 0.0}, q), IkStatus::InvalidInput);
}

TEST(ApiBoundary, I4rLegAndRodIndicesOutOfRangeGiveNaNNotAnotherLeg) {
  const I4rModel m;
  EXPECT_TRUE(armDirection(m, 4, 0.1).array().isNaN().all());
  EXPECT_TRUE(armTip(m, -1, 0.1).array().isNaN().all());
  EXPECT_TRUE(plateAttachment(m, 7, I4rPose{}).array().isNaN().all());
  const Rod r = rod(m, 0, 2, 0.1, I4rPose{});
  EXPECT_TRUE(r.A.array().isNaN().all() && r.B.array().isNaN().all());
  const CameraIntrinsics cam{600, 600, 512, 384, 1024, 768};
  EXPECT_FALSE(imageRod(m, cam, Pose::Identity(), 4, 0, 0.1, I4rPose{}).exists);
}

// ------------------------------------------------------------------ 4. cameras

TEST(ApiBoundary, ProjectWithAnInvalidCameraSaysSoInsteadOfInViewAtTheOrigin) {
  const CameraIntrinsics zero{};
  const Projection p = project(zero, Vector3d(0.0, 0.0, 1.0));
  EXPECT_EQ(p.visibility, Visibility::InvalidCamera);
  EXPECT_TRUE(p.uv.array().isNaN().all());
  EXPECT_EQ(toString(p.visibility), "invalid_camera");
  CameraIntrinsics nan{800, 800, 320, 240, 640, 480};
  nan.u0 = kNaN;
  EXPECT_EQ(project(nan, Vector3d(0.0, 0.0, 1.0)).visibility, Visibility::InvalidCamera);
  const I4rModel m;
  JointVector4 q;
  ASSERT_EQ(inverseKinematics(m, {Vector3d(0, 0, -0.95), 0.0}, q), IkStatus::Ok);
  EXPECT_FALSE(imageRod(m, zero, Pose::Identity(), 0, 0, q(0), {Vector3d(0, 0, -0.95), 0.0}).exists);
}

TEST(ApiBoundary, SolvePnpNamesTheBadArgumentInsteadOfReturningNoSolution) {
  const CameraIntrinsics cam{800, 800, 320, 240, 640, 480};
  Eigen::Matrix3Xd oP(3, 4);
  oP << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1, 0, 0, 0, 0;
  Eigen::Matrix2Xd uv(2, 4);
  uv << 200, 400, 400, 200, 150, 150, 350, 350;
  auto message = [&](const CameraIntrinsics& c, const Eigen::Matrix3Xd& P, const Eigen::Matrix2Xd& p) {
    try {
      solvePnp(c, P, p);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message(CameraIntrinsics{}, oP, uv).find("camera.fx"), std::string::npos);
  EXPECT_NE(message(cam, oP.leftCols(3), uv.leftCols(3)).find("at least 4 points"), std::string::npos);
  EXPECT_NE(message(cam, oP, uv.leftCols(3)).find("uv: 3 pixels for 4 points"), std::string::npos);
  EXPECT_TRUE(solvePnp(cam, oP, uv).has_value());
}

// ------------------------------------------------------------------ sizes in the control laws

TEST(ApiBoundary, PseudoInverseOfAWrongSizedSystemIsNaNWithRankZero) {
  LeastSquares<6> ls(8, InverseSettings{});
  LeastSquares<6>::MatrixA A = LeastSquares<6>::MatrixA::Identity(6, 6);
  Eigen::VectorXd b = Eigen::VectorXd::Ones(6);
  Vector6d x;
  const InverseReport& r = ls.solve(A, b, x);
  EXPECT_EQ(r.rank, 0);
  EXPECT_TRUE(x.array().isNaN().all());
}

TEST(ApiBoundary, PointIbvsWithTheWrongPointCountIsInvalidInputNotALostFeature) {
  PointIbvs ibvs(PointIbvsSettings{}, 4);
  Eigen::Matrix2Xd star = Eigen::Matrix2Xd::Random(2, 4) * 0.1;
  ibvs.setDesired(star, Eigen::VectorXd::Ones(4));
  Twist v = Twist::Ones();
  EXPECT_EQ(ibvs.step(Eigen::Matrix2Xd::Zero(2, 3), Eigen::VectorXd::Ones(3), v), StepStatus::InvalidInput);
  EXPECT_EQ(v, Twist::Zero());
  EXPECT_EQ(ibvs.lastStatus(), StepStatus::InvalidInput);
  Eigen::Matrix<double, Eigen::Dynamic, 6> L(8, 6);
  stackPointInteraction(Eigen::Matrix2Xd::Zero(2, 4), Eigen::VectorXd::Ones(3), L);
  EXPECT_TRUE(L.array().isNaN().all());
}

TEST(ApiBoundary, FrameClockRefusesRatesThatCannotBeScheduled) {
  EXPECT_THROW(FrameClock(1000.0, 0.0), InvalidArgument);
  EXPECT_THROW(FrameClock(30.0, 60.0), InvalidArgument);
  EXPECT_THROW(FrameClock(kNaN, 30.0), InvalidArgument);
  FrameClock ok(1000.0, 30.0);
  EXPECT_TRUE(ok.due(0));
}

// ------------------------------------------------------------------ 5. statuses (issue 17)
// Found while listing every status at its declaration (tests/check_status_docs.py).

namespace {
Pose i4rCameraLookingDown() {
  Pose cMb = Pose::Identity();
  cMb.linear() = Vector3d(1, -1, -1).asDiagonal();
  return cMb;
}
}  // namespace

TEST(ApiBoundary, LegEdgeControllerGivenMeasurementsWithoutSixteenLinesIsInvalidInputNotALostEdge) {
  const CameraIntrinsics cam{600, 600, 512, 384, 1024, 768};
  const KinematicI4r robot(I4rModel{}, {Vector3d(0, 0, -0.95), 0.0}, 1000.0);
  RodCameraSettings cs;
  cs.camera = cam;
  cs.cMb = i4rCameraLookingDown();
  RodEdgeCamera camera(cs, robot);
  Measurements desired(0, 16), now(0, 16);
  camera.observe(robot.q(), {Vector3d(0.05, 0.0, -1.0), 0.1}, 0.0, desired);
  camera.observe(robot.q(), robot.pose(), 0.0, now);
  LegEdgeController ctl({I4rModel{}, cam, cs.cMb}, LegEdgeSettings{});
  ctl.setDesired(desired);
  Command c = Command::zero(CommandKind::JointVelocity, 4);
  ControlInput in;
  in.measurements = &now;
  ASSERT_EQ(ctl.update(in, c), StepStatus::Ok);  // the same law with the 16 lines works
  ASSERT_FALSE(c.value.isZero());
  // Eight lines (the wrong extractor): a programming error, not FeatureLost; a zero command.
  const Measurements eight(0, 8);
  in.measurements = &eight;
  EXPECT_EQ(ctl.update(in, c), StepStatus::InvalidInput);
  EXPECT_TRUE(c.value.isZero());
  EXPECT_FALSE(ctl.lawOk());
  // A lost edge among the 16 is still FeatureLost.
  Measurements lost = now;
  lost.line_status[3] = FeatureStatus::NotFound;
  in.measurements = &lost;
  EXPECT_EQ(ctl.update(in, c), StepStatus::FeatureLost);
  // Setup: desired edges of the wrong size are named as such.
  try {
    ctl.setDesired(eight);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("16"), std::string::npos) << e.what();
  }
}

TEST(ApiBoundary, RodEdgeCameraReportsRodsOutsideTheImageAsOutOfViewNotAsNotFound) {
  const KinematicI4r robot(I4rModel{}, {Vector3d(0, 0, -0.95), 0.0}, 1000.0);
  RodCameraSettings cs;
  cs.camera = CameraIntrinsics{600, 600, 512, 384, 1024, 768};
  cs.cMb = i4rCameraLookingDown();
  RodEdgeCamera seen(cs, robot);
  Measurements m(0, 16);
  seen.observe(robot.q(), robot.pose(), 0.0, m);
  for (int k = 0; k < 16; ++k) EXPECT_EQ(m.line_status[static_cast<std::size_t>(k)], FeatureStatus::Ok) << k;
  // The camera at the base origin looking up (z_c = z_b): the rods hang behind it. They are out
  // of view, not "in view but not found".
  cs.cMb = Pose::Identity();
  RodEdgeCamera away(cs, robot);
  away.observe(robot.q(), robot.pose(), 0.0, m);
  for (int k = 0; k < 16; ++k) {
    ASSERT_TRUE(away.rodImages()[static_cast<std::size_t>(k / 2)].exists);
    EXPECT_EQ(m.line_status[static_cast<std::size_t>(k)], FeatureStatus::OutOfView) << k;
  }
}

TEST(ApiBoundary, ARefusedWrongSizedCommandLeavesEveryKinematicRobotAtRest) {
  // The arm: moving, then a 5-value joint velocity.
  EyeInHandArm arm(densoVs6556g(), Pose::Identity(), jointsFromDegrees({10, -20, 90, 0, 40, 0}), ArmSimSettings{});
  Command qd = Command::zero(CommandKind::JointVelocity, 6);
  qd.value.setConstant(0.1);
  ASSERT_EQ(arm.send(qd), StepStatus::Ok);
  RobotState s;
  arm.state(s);
  ASSERT_FALSE(s.q_dot.isZero());
  EXPECT_EQ(arm.send(Command::zero(CommandKind::JointVelocity, 5)), StepStatus::InvalidInput);
  arm.state(s);
  EXPECT_TRUE(s.q_dot.isZero());
  EXPECT_TRUE(s.cV.isZero());
  EXPECT_EQ(arm.send(Command::zero(CommandKind::CameraTwist, 5)), StepStatus::InvalidInput);
  EXPECT_EQ(arm.stepJointVelocity(JointVector::Zero(3)), StepStatus::InvalidInput);
  EXPECT_TRUE(arm.qDot().isZero());
  EXPECT_EQ(arm.steps(), 1);

  // The free camera: a twist, then a joint velocity it does not take.
  FreeCameraRobot cam(Pose::Identity(), 0.01);
  ASSERT_EQ(cam.send(Command::cameraTwist(Twist::Constant(0.1))), StepStatus::Ok);
  cam.state(s);
  ASSERT_FALSE(s.cV.isZero());
  const Pose before = cam.bMc();
  EXPECT_EQ(cam.send(Command::zero(CommandKind::JointVelocity, 6)), StepStatus::InvalidInput);
  cam.state(s);
  EXPECT_TRUE(s.cV.isZero());
  EXPECT_TRUE(cam.bMc().isApprox(before));

  // The I4R: a joint velocity, then one of 3 values.
  KinematicI4r i4r(I4rModel{}, {Vector3d(0, 0, -0.95), 0.0}, 1000.0);
  Command q4 = Command::zero(CommandKind::JointVelocity, 4);
  q4.value.setConstant(0.05);
  ASSERT_EQ(i4r.send(q4), StepStatus::Ok);
  i4r.state(s);
  ASSERT_FALSE(s.q_dot.isZero());
  EXPECT_EQ(i4r.send(Command::zero(CommandKind::JointVelocity, 3)), StepStatus::InvalidInput);
  i4r.state(s);
  EXPECT_TRUE(s.q_dot.isZero());
  EXPECT_EQ(i4r.steps(), 1);
}

TEST(ApiBoundary, ObservePointsWithAnInvalidCameraSeesNoPointInsteadOfAllInTheImage) {
  PlanarSquareTarget target;
  target.bMo.translation() = Vector3d(0, 0, 0.5);
  const CameraIntrinsics good{800, 800, 320, 240, 640, 480};
  const PointObservation seen = observePoints(good, Pose::Identity(), target.pointsInBase());
  ASSERT_TRUE(seen.all_in_front && seen.all_in_image);
  const PointObservation none = observePoints(CameraIntrinsics{}, Pose::Identity(), target.pointsInBase());
  EXPECT_FALSE(none.all_in_image);
  EXPECT_FALSE(none.all_in_front);
  EXPECT_TRUE(none.uv.array().isNaN().all());
}

// ------------------------------------------------------------------ 6. misuse as a new user tried it (issue 25)

// C2: a law used before setDesired() must not servo to s* = 0.
TEST(ApiBoundary, PointIbvsBeforeSetDesiredIsInvalidInputNotAServoToTheOrigin) {
  PointIbvs law(PointIbvsSettings{}, 4);
  Eigen::Matrix2Xd xy(2, 4);
  xy << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1;
  Twist cV = Twist::Ones();
  EXPECT_EQ(law.step(xy, Eigen::VectorXd::Constant(4, 0.5), cV), StepStatus::InvalidInput);
  EXPECT_TRUE(cV.isZero());
  law.setDesired(0.5 * xy, Eigen::VectorXd::Constant(4, 0.5));
  EXPECT_EQ(law.step(xy, Eigen::VectorXd::Constant(4, 0.5), cV), StepStatus::Ok);
}

TEST(ApiBoundary, PointControllersAndAibvsBeforeSetDesiredAreInvalidInput) {
  Eigen::Matrix2Xd xy(2, 4);
  xy << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1;
  Measurements m(4, 0);
  m.xy = xy;
  m.depth_m.setConstant(0.5);
  for (auto& st : m.point_status) st = FeatureStatus::Ok;
  RobotState rs;
  rs.has_camera_twist = true;
  rs.cV.setZero();
  ControlInput in{0, 0.0, &m, &rs};
  PointIbvsController ibvs(PointIbvsSettings{}, 4);
  Command c;
  EXPECT_EQ(ibvs.update(in, c), StepStatus::InvalidInput);
  EXPECT_TRUE(c.value.isZero());
  AibvsController aibvs(AibvsSettings{}, 4);
  Command a = Command::zero(CommandKind::CameraAcceleration);
  EXPECT_EQ(aibvs.update(in, a), StepStatus::InvalidInput);
  EXPECT_TRUE(a.value.isZero());
  PointAibvs law(AibvsSettings{}, 4);
  Twist cA = Twist::Ones();
  EXPECT_EQ(law.step(xy, Eigen::VectorXd::Constant(4, 0.5), Twist::Zero(), cA), StepStatus::InvalidInput);
  EXPECT_TRUE(cA.isZero());
}

// C4: an Image whose buffer is shorter than its stated size.
TEST(ApiBoundary, AnImageBufferShorterThanItsSizeIsRefusedNotReadOutOfBounds) {
  Image img;
  img.width = 1024;
  img.height = 768;
  img.pixels.resize(10);
  EXPECT_THROW(toMat(img), InvalidArgument);
  img.resize(1024, 768);
  EXPECT_NO_THROW(toMat(img));
  img.channels = 2;
  EXPECT_THROW(toMat(img), InvalidArgument);  // 1 (grey) or 3 (BGR) only
}

TEST(ApiBoundary, RodEdgeExtractorRefusesAFrameWhoseImageBufferIsShorterThanItsSize) {
  const CameraIntrinsics cam{600, 600, 512, 384, 1024, 768};
  RodEdgeExtractor ex({I4rModel{}, cam, i4rCameraLookingDown()}, MovingEdgeSettings{}, 2);
  Frame f;
  f.has_image = true;
  f.image.width = 1024;
  f.image.height = 768;
  f.image.pixels.resize(10);
  Measurements m(0, 16);
  try {
    ex.extract(f, m);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("pixels"), std::string::npos) << e.what();
  }
}

// C8: a camera model of another size than the images.
TEST(ApiBoundary, RodEdgeExtractorRefusesImagesOfAnotherSizeThanItsCameraModel) {
  const CameraIntrinsics cam{600, 600, 320, 240, 640, 480};
  RodEdgeExtractor ex({I4rModel{}, cam, i4rCameraLookingDown()}, MovingEdgeSettings{}, 2);
  Frame f;
  f.has_image = true;
  f.image.resize(1024, 768);
  std::fill(f.image.pixels.begin(), f.image.pixels.end(), std::uint8_t{60});
  Measurements m(0, 16);
  try {
    ex.extract(f, m);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("1024 x 768"), std::string::npos) << what;
    EXPECT_NE(what.find("640 x 480"), std::string::npos) << what;
  }
}

// C5: a command with fewer values than its kind needs.
TEST(ApiBoundary, AShortCameraCommandHasANaNTwistNotStaleValues) {
  Command c = Command::cameraTwist(Twist::Constant(7.0));
  c.value = CommandVector::Constant(3, 0.1);
  EXPECT_TRUE(c.twist().array().isNaN().all());
  EXPECT_FALSE(Command::cameraTwist(Twist::Constant(0.1)).twist().array().isNaN().any());
}

// C6 / P1: index accessors state and check their preconditions.
TEST(ApiBoundary, SerialArmJointOutOfRangeThrowsNotAGarbageJoint) {
  const SerialArm arm = densoVs6556g();
  EXPECT_NO_THROW(arm.joint(5));
  EXPECT_THROW(arm.joint(6), std::out_of_range);
  EXPECT_THROW(arm.joint(40), std::out_of_range);
  EXPECT_THROW(arm.joint(-1), std::out_of_range);
}

TEST(ApiBoundary, LegEdgeIbvsEdgeAndMotorIndicesOutOfRangeThrowNotReadOutOfBounds) {
  const CameraIntrinsics cam{600, 600, 512, 384, 1024, 768};
  LegEdgeSettings one;
  one.rods = RodsUsed::One;
  const LegEdgeIbvs law({I4rModel{}, cam, i4rCameraLookingDown()}, one);
  EXPECT_NO_THROW(law.edgeError(7));
  EXPECT_NO_THROW(law.usedEdge(7));
  EXPECT_THROW(law.edgeError(8), std::out_of_range);  // 8 edges used with one rod per leg
  EXPECT_THROW(law.usedEdge(8), std::out_of_range);
  EXPECT_THROW(law.edgeError(40), std::out_of_range);
  EXPECT_THROW(law.edgeError(-1), std::out_of_range);
  EXPECT_THROW(law.usedEdge(1000000), std::out_of_range);
  EXPECT_THROW(law.usedEdge(-1), std::out_of_range);
  EXPECT_NO_THROW(law.motorPointCamera(3));
  EXPECT_THROW(law.motorPointCamera(4), std::out_of_range);
  EXPECT_THROW(law.motorAxisCamera(-1), std::out_of_range);
}

TEST(ApiBoundary, LegEdgeMeasurementIndexOutOfRangeThrowsNotAnotherEdge) {
  EXPECT_EQ(LegEdgeMeasurement::index(3, 1, 1), 15);
  EXPECT_THROW(LegEdgeMeasurement::index(5, 0, 0), std::out_of_range);
  EXPECT_THROW(LegEdgeMeasurement::index(0, 2, 0), std::out_of_range);
  EXPECT_THROW(LegEdgeMeasurement::index(0, 0, -1), std::out_of_range);
  EXPECT_THROW(LegEdgeMeasurement::index(7, 5, 3), std::out_of_range);
}

TEST(ApiBoundary, RodEdgeExtractorTrackingOutOfRangeThrows) {
  const CameraIntrinsics cam{600, 600, 512, 384, 1024, 768};
  const RodEdgeExtractor ex({I4rModel{}, cam, i4rCameraLookingDown()}, MovingEdgeSettings{}, 2);
  EXPECT_NO_THROW(ex.tracking(15));
  EXPECT_THROW(ex.tracking(16), std::out_of_range);
  EXPECT_THROW(ex.tracking(99), std::out_of_range);
  EXPECT_THROW(ex.tracking(-1), std::out_of_range);
}

// C7: NaN in, NaN out, never "converged".
TEST(ApiBoundary, I4rForwardKinematicsOfNaNJointsOrANaNGuessDoesNotConverge) {
  const I4rModel m;
  const JointVector4 q(0.3, 0.3, 0.3, 0.3);
  ASSERT_TRUE(forwardKinematics(m, q).converged);
  const FkResult nan_q = forwardKinematics(m, JointVector4(kNaN, 0.3, 0.3, 0.3));
  EXPECT_FALSE(nan_q.converged);
  EXPECT_FALSE(nan_q.working());
  I4rPose guess = workingModeGuess(m, q);
  guess.E.x() = kNaN;
  EXPECT_FALSE(forwardKinematics(m, q, guess).converged);
  guess = workingModeGuess(m, q);
  guess.theta = kInf;
  EXPECT_FALSE(forwardKinematics(m, q, guess).converged);
}

// P2: a stop rule that can never end a run.
TEST(ApiBoundary, AStopRuleWithNoToleranceAndNoBudgetDoesNotValidate) {
  const std::string why = StopRule{}.validate();
  EXPECT_FALSE(why.empty());
  EXPECT_NE(why.find("max_time_s"), std::string::npos) << why;
  StopRule tol;
  tol.feature_error = 1e-6;
  EXPECT_EQ(tol.validate(), "");
  StopRule time;
  time.max_time_s = 1.0;
  EXPECT_EQ(time.validate(), "");
  StopRule frames;
  frames.max_iterations = 10;
  EXPECT_EQ(frames.validate(), "");
  StopRule pixels;
  pixels.pixel_error_px = 0.5;
  EXPECT_EQ(pixels.validate(), "");
}
