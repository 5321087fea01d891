// The visual predictive controller (planning/predictive.hpp): its derivatives against finite
// differences, the prediction against the simulated arm, the constraints along the predicted
// horizon, the receding horizon's statuses (solved, held, late, failed) and the commands it then
// sends, the background solver, the settings it refuses.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>
#include <fstream>
#include <numbers>
#include <sstream>

#include "test_helpers.hpp"
#include "vservo/io/results.hpp"
#include "vservo/core/error.hpp"
#include "vservo/experiments/arm.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/io/sweep_files.hpp"
#include "vservo/planning/predictive.hpp"
#include "vservo/simulation/arm_sim.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

namespace {

std::string scenarioPath(const std::string& file) { return std::string(VSERVO_SOURCE_DIR) + "/scenarios/" + file; }

/// The arm setup of Table II's Test k (scenarios/arm_ibvs_testk.yaml).
ArmSetup testSetup(int k) {
  const Scenario sc = loadScenario(scenarioPath("arm_ibvs_test" + std::to_string(k) + ".yaml"));
  return std::get<ArmIbvsTask>(sc.task).setup;
}

PredictiveArmModel armModel(const ArmSetup& setup) {
  PredictiveArmModel m;
  m.arm = setup.arm;
  m.eMc = setup.eMc;
  m.has_workspace = true;
  m.workspace = setup.workspace;
  return m;
}

/// The state at configuration q of the setup (true depths, exact points).
PredictiveState stateAt(const ArmSetup& setup, const JointVector& q, const Twist& v_prev = Twist::Zero()) {
  const SerialArm arm(setup.arm);
  PredictiveState st;
  st.bMc = arm.fk(q) * setup.eMc;
  const PointObservation o = observePoints(setup.camera, st.bMc, setup.target.pointsInBase());
  st.s = o.xy;
  st.Z = o.Z;
  st.q = q;
  st.v_prev = v_prev;
  return st;
}

Points4 desiredPoints(const ArmSetup& setup) {
  return observePoints(setup.camera, setup.bMcd(), setup.target.pointsInBase()).xy;
}

PredictiveSettings defaults(const ArmSetup& setup) {
  PredictiveSettings s;
  s.camera = setup.camera;
  return s;
}

}  // namespace

TEST(PredictiveDerivatives, ObjectiveGradientMatchesFiniteDifferences) {
  for (int blocks : {1, 3}) {
    const ArmSetup setup = testSetup(2);
    PredictiveSettings st = defaults(setup);
    st.blocks = blocks;
    st.point_weight = 0.5;
    st.rate_weight = Vector6d::Constant(0.3);
    st.modes = {ConstraintMode::Soft, ConstraintMode::Soft, ConstraintMode::Soft, ConstraintMode::Soft};
    const PredictiveArmModel model = armModel(setup);
    PredictiveController c(st, PointDepthSettings{}, &model);
    c.setDesired(desiredPoints(setup));
    c.prepare(stateAt(setup, setup.q0, (Twist() << 0.01, -0.02, 0.03, 0.05, -0.02, 0.1).finished()));
    const int n = c.variables();
    EXPECT_EQ(n, 6 * blocks + 4);
    Eigen::VectorXd x(n);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    for (int i = 0; i < n; ++i) x(i) = i < 6 * blocks ? u(rng) : 0.2 + 0.1 * i;
    double f = 0.0;
    Eigen::VectorXd grad(n);
    ASSERT_TRUE(c.objective(x.data(), f, grad.data()));
    const auto fun = [&](const Eigen::VectorXd& xx) {
      double ff = 0.0;
      c.objective(xx.data(), ff, nullptr);
      return Eigen::VectorXd::Constant(1, ff);
    };
    const Eigen::MatrixXd fd = vservo::testing::numericJacobian(fun, x, 1e-7);
    EXPECT_LT(vservo::testing::relativeError(grad.transpose(), fd), 1e-6) << "blocks " << blocks << "\n" << grad.transpose() << "\n" << fd;
  }
}

TEST(PredictiveDerivatives, ConstraintJacobianMatchesFiniteDifferences) {
  for (int k : {1, 3}) {
    for (int blocks : {1, 2}) {
      const ArmSetup setup = testSetup(k);
      PredictiveSettings st = defaults(setup);
      st.blocks = blocks;
      st.samples = 12;
      st.modes = {ConstraintMode::Soft, ConstraintMode::Hard, ConstraintMode::Soft, ConstraintMode::Hard};
      st.aggregation_slack = 0.05;  // smoother maxima: the finite differences stay accurate
      const PredictiveArmModel model = armModel(setup);
      PredictiveController c(st, PointDepthSettings{}, &model);
      c.setDesired(desiredPoints(setup));
      c.prepare(stateAt(setup, setup.q0));
      const int n = c.variables(), m = c.constraints();
      EXPECT_EQ(m, 2 * (8 + 6 + 6 + 3));
      Eigen::VectorXd x(n);
      std::mt19937_64 rng(11 + k);
      std::uniform_real_distribution<double> u(-0.08, 0.08);
      for (int i = 0; i < n; ++i) x(i) = i < 6 * blocks ? u(rng) : 0.5;
      Eigen::MatrixXd J(m, n);
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Jr(m, n);
      ASSERT_TRUE(c.constraintJacobian(x.data(), Jr.data()));
      J = Jr;
      const auto fun = [&](const Eigen::VectorXd& xx) {
        Eigen::VectorXd g(m);
        c.constraintValues(xx.data(), g.data());
        return g;
      };
      const Eigen::MatrixXd fd = vservo::testing::numericJacobian(fun, x, 1e-7);
      // Row by row, relative to each row's scale (the rows mix pixels, radians and rad/s).
      for (int r = 0; r < m; ++r) {
        const double scale = std::max(fd.row(r).cwiseAbs().maxCoeff(), 1e-3);
        EXPECT_LT((J.row(r) - fd.row(r)).cwiseAbs().maxCoeff() / scale, 1e-5)
            << "test " << k << " blocks " << blocks << " row " << r << "\n" << J.row(r) << "\n" << fd.row(r);
      }
    }
  }
}

namespace {

/// Frame measurements of the four points at the arm's configuration (exact, all Ok).
Measurements framesAt(const ArmSetup& setup, const Pose& bMc, double t) {
  const PointObservation o = observePoints(setup.camera, bMc, setup.target.pointsInBase());
  Measurements m(4, 0);
  m.time_s = t;
  m.uv = o.uv;
  m.xy = o.xy;
  m.depth_m = o.Z;
  for (auto& s : m.point_status) s = FeatureStatus::Ok;
  return m;
}

double pxDistance(const CameraIntrinsics& cam, const Points4& a, const Points4& b) {
  double worst = 0.0;
  for (int i = 0; i < 4; ++i)
    worst = std::max(worst, std::hypot(cam.fx * (a(0, i) - b(0, i)), cam.fy * (a(1, i) - b(1, i))));
  return worst;
}

/// A controllable wall clock for the late-solve path.
double g_fake_clock = 0.0;
double fakeClock() { return g_fake_clock += 100.0; }  // every reading 100 s later

}  // namespace

// The plan's prediction (exact SE(3) motion of the back-projected points) against the arm
// simulation driven by the same twists at 1 kHz: the points and the joints agree along the
// whole first second (the simulation integrates eJe^+ eVc v in joint space, first order).
TEST(PredictivePrediction, MatchesTheSimulatedArmAlongThePlan) {
  for (int k : {1, 2}) {
    const ArmSetup setup = testSetup(k);
    PredictiveSettings st = defaults(setup);
    st.blocks = 2;
    st.first_block_s = 0.5;
    const PredictiveArmModel model = armModel(setup);
    PredictiveController c(st, PointDepthSettings{}, &model);
    c.setDesired(desiredPoints(setup));
    const PredictiveSolveReport& r = c.solve(stateAt(setup, setup.q0), 0.0);
    ASSERT_EQ(r.status, PredictiveSolve::Solved) << r.solver_status;
    ASSERT_GT(c.plan().twistAt(0.0).norm(), 1e-3);  // the plan moves
    EyeInHandArm sim(SerialArm(setup.arm), setup.eMc, setup.q0, setup.sim);
    double worst_px = 0.0, worst_q = 0.0;
    for (int step = 1; step <= 1000; ++step) {
      const double t0 = sim.time();
      ASSERT_EQ(sim.stepVelocity(c.plan().twistAt(t0)), StepStatus::Ok);
      if (step % 50 != 0) continue;
      const Points4 seen = observePoints(setup.camera, sim.bMc(), setup.target.pointsInBase()).xy;
      worst_px = std::max(worst_px, pxDistance(setup.camera, seen, c.predictedPoints(sim.time())));
      JointVector q;
      ASSERT_TRUE(c.predictedJoints(sim.time(), q));
      worst_q = std::max(worst_q, (q - sim.q()).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst_px, 0.2) << "test " << k;
    EXPECT_LT(worst_q, 1e-3) << "test " << k;
  }
}

// Every hard constraint holds along the predicted trajectory of a solve, checked densely (every
// 10 ms, not only at the samples): Test 2 starts with a point 12 px from the top border and
// Test 4 with one 16 px from the left, inside the 20 px margin asked for here.
TEST(PredictiveConstraints, HardBoundsHoldAlongThePredictedTrajectory) {
  for (int k : {2, 4}) {
    const ArmSetup setup = testSetup(k);
    PredictiveSettings st = defaults(setup);
    st.visibility_margin_px = 20.0;
    st.joint_margin_rad = 0.05;
    const PredictiveArmModel model = armModel(setup);
    PredictiveController c(st, PointDepthSettings{}, &model);
    c.setDesired(desiredPoints(setup));
    const PredictiveState s0 = stateAt(setup, setup.q0);
    const PredictiveSolveReport& r = c.solve(s0, 0.0);
    ASSERT_EQ(r.status, PredictiveSolve::Solved) << r.solver_status;
    // The start margin (the bound is relaxed to it when the start violates it).
    double start_margin = 1e9;
    for (int i = 0; i < 4; ++i) {
      const double u = setup.camera.u0 + setup.camera.fx * s0.s(0, i), v = setup.camera.v0 + setup.camera.fy * s0.s(1, i);
      start_margin = std::min({start_margin, u, v, setup.camera.width - u, setup.camera.height - v});
    }
    const double allowed = std::min(st.visibility_margin_px, start_margin) - 0.2;
    const SerialArm arm(setup.arm);
    for (double tau = 0.0; tau <= st.horizon_s + 1e-9; tau += 0.01) {
      const Points4 s = c.predictedPoints(tau);
      for (int i = 0; i < 4; ++i) {
        const double u = setup.camera.u0 + setup.camera.fx * s(0, i), v = setup.camera.v0 + setup.camera.fy * s(1, i);
        ASSERT_GE(std::min({u, v, setup.camera.width - u, setup.camera.height - v}), allowed)
            << "test " << k << " point " << i << " at " << tau << " s";
      }
      JointVector q;
      ASSERT_TRUE(c.predictedJoints(tau, q));
      const JointVector margins = arm.limitMargins(q);
      EXPECT_GE(margins.minCoeff(), std::min(st.joint_margin_rad, arm.limitMargins(setup.q0).minCoeff()) - 2e-3)
          << "test " << k << " at " << tau << " s";
      const Vector3d p = (arm.fk(q) * setup.eMc).translation();
      EXPECT_LE((p - setup.workspace.centre).norm(), setup.workspace.radius_max);
    }
    // The report's own margin, with the unrelaxed bounds, agrees in sign.
    EXPECT_GE(r.min_margin[kVisibility], allowed - st.visibility_margin_px - 0.2);
  }
}

// The receding horizon's statuses and the commands they give: a solved frame adopts the new plan;
// a frame between solves (solve_every) holds it; a late solve (the fake clock makes every solve
// take 100 s against a 60 s deadline) and a failed one (a frame with a negative depth) keep
// playing the last plan, with their status counted; once the plan has run out the command is
// zero. Every command stays inside max_twist.
TEST(PredictiveRecedingHorizon, LateAndFailedSolvesContinueTheLastPlan) {
  const ArmSetup setup = testSetup(1);
  PredictiveSettings st = defaults(setup);
  st.solve_every = 2;
  st.deadline_s = 60.0;  // generous (sanitizer builds): only the fake clock makes a solve late
  const PredictiveArmModel model = armModel(setup);
  PredictiveController c(st, PointDepthSettings{}, &model);
  c.setDesired(desiredPoints(setup));
  const SerialArm arm(setup.arm);
  RobotState robot;
  robot.q = setup.q0;
  robot.has_camera_pose = true;
  robot.bMc = arm.fk(setup.q0) * setup.eMc;
  Measurements m = framesAt(setup, robot.bMc, 0.0);
  ControlInput in;
  in.robot = &robot;
  in.measurements = &m;
  Command cmd;
  c.start(in);
  // frame 0: solved
  ASSERT_EQ(c.update(in, cmd), StepStatus::Ok);
  ASSERT_EQ(c.lastFrameStatus(), PredictiveSolve::Solved) << c.lastReport().solver_status;
  const PredictivePlan plan = c.plan();
  EXPECT_TRUE((cmd.value - plan.twistAt(0.0)).isZero(0.0));
  EXPECT_GT(cmd.value.norm(), 1e-3);
  // frame 1 (no solve due): held, same plan
  in.time_s = 1.0 / 30.0;
  m.time_s = in.time_s;
  ASSERT_EQ(c.update(in, cmd), StepStatus::Ok);
  EXPECT_EQ(c.lastFrameStatus(), PredictiveSolve::Held);
  EXPECT_TRUE((cmd.value - plan.twistAt(in.time_s)).isZero(0.0));
  // frame 2: late (every solve now takes 100 s of "wall time")
  c.setSolveClock(&fakeClock);
  in.time_s = 2.0 / 30.0;
  ASSERT_EQ(c.update(in, cmd), StepStatus::Ok);
  EXPECT_EQ(c.lastFrameStatus(), PredictiveSolve::Late);
  EXPECT_EQ(c.plan().t0_s, plan.t0_s);
  EXPECT_TRUE((cmd.value - plan.twistAt(in.time_s)).isZero(0.0));
  c.setSolveClock(nullptr);
  // frame 4: failed (a depth that is not positive)
  c.setDepth(nullptr);
  Measurements bad = m;
  bad.depth_m(2) = -0.1;
  in.measurements = &bad;
  in.time_s = 3.0 / 30.0;
  c.update(in, cmd);  // held (frame 3)
  in.time_s = 4.0 / 30.0;
  ASSERT_EQ(c.update(in, cmd), StepStatus::Ok);
  EXPECT_EQ(c.lastFrameStatus(), PredictiveSolve::Failed);
  EXPECT_TRUE((cmd.value - plan.twistAt(in.time_s)).isZero(0.0));
  // cycles without a frame, past the horizon: the plan is exhausted, the command is zero
  in.measurements = nullptr;
  in.time_s = plan.horizon() + 0.01;
  ASSERT_EQ(c.update(in, cmd), StepStatus::Ok);
  EXPECT_TRUE(cmd.value.isZero(0.0));
  const PredictiveStats& s = c.stats();
  EXPECT_EQ(s.solved, 1);
  EXPECT_EQ(s.late, 1);
  EXPECT_EQ(s.failed, 1);
  EXPECT_EQ(s.held, 2);
  EXPECT_EQ(s.max_consecutive_unsolved, 2);
  EXPECT_EQ(s.exhausted_cycles, 1);
}

// A solve that IPOPT does not finish (max_iterations 1) is failed, leaves no plan, and the
// command stays zero; a frame with a lost point is FeatureLost with a zero command.
TEST(PredictiveRecedingHorizon, UnfinishedSolveAndLostPointGiveZeroCommands) {
  const ArmSetup setup = testSetup(3);
  PredictiveSettings st = defaults(setup);
  st.max_iterations = 1;
  st.multi_start = false;
  const PredictiveArmModel model = armModel(setup);
  PredictiveController c(st, PointDepthSettings{}, &model);
  c.setDesired(desiredPoints(setup));
  const SerialArm arm(setup.arm);
  RobotState robot;
  robot.q = setup.q0;
  robot.has_camera_pose = true;
  robot.bMc = arm.fk(setup.q0) * setup.eMc;
  Measurements m = framesAt(setup, robot.bMc, 0.0);
  ControlInput in;
  in.robot = &robot;
  in.measurements = &m;
  Command cmd;
  c.start(in);
  ASSERT_EQ(c.update(in, cmd), StepStatus::Ok);
  EXPECT_EQ(c.lastFrameStatus(), PredictiveSolve::Failed);
  EXPECT_STREQ(c.lastReport().solver_status, "Maximum_Iterations_Exceeded");
  EXPECT_FALSE(c.plan().valid);
  EXPECT_TRUE(cmd.value.isZero(0.0));
  m.point_status[1] = FeatureStatus::OutOfView;
  EXPECT_EQ(c.update(in, cmd), StepStatus::FeatureLost);
  EXPECT_TRUE(cmd.value.isZero(0.0));
  m.point_status[1] = FeatureStatus::Ok;
  m.xy(0, 2) = kNaN;
  EXPECT_EQ(c.update(in, cmd), StepStatus::NotFinite);
  EXPECT_TRUE(cmd.value.isZero(0.0));
  // Arm constraints without a joint state: KinematicsFailed, zero.
  m.xy = framesAt(setup, robot.bMc, 0.0).xy;
  in.robot = nullptr;
  EXPECT_EQ(c.update(in, cmd), StepStatus::KinematicsFailed);
  EXPECT_TRUE(cmd.value.isZero(0.0));
}

// The background solve mode (for the wall clock): update() posts the frame and returns at once
// with the current plan's command (zero before the first plan); the worker's plan is adopted at
// the first cycle after it is ready, and the command is then that plan's twist.
TEST(PredictiveRecedingHorizon, BackgroundSolverPlanIsAdoptedAtALaterCycle) {
  const ArmSetup setup = testSetup(1);
  PredictiveSettings st = defaults(setup);
  st.solve_mode = PredictiveSolveMode::Background;
  const PredictiveArmModel model = armModel(setup);
  PredictiveController c(st, PointDepthSettings{}, &model);
  c.setDesired(desiredPoints(setup));
  const SerialArm arm(setup.arm);
  RobotState robot;
  robot.q = setup.q0;
  robot.has_camera_pose = true;
  robot.bMc = arm.fk(setup.q0) * setup.eMc;
  Measurements m = framesAt(setup, robot.bMc, 0.0);
  ControlInput in;
  in.robot = &robot;
  in.measurements = &m;
  Command cmd;
  c.start(in);
  ASSERT_EQ(c.update(in, cmd), StepStatus::Ok);
  EXPECT_EQ(c.lastFrameStatus(), PredictiveSolve::Held);  // posted, not solved inside update()
  in.measurements = nullptr;
  const auto t0 = std::chrono::steady_clock::now();
  long cycles = 0;
  while (!c.plan().valid && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    // 1 us of simulated time per polling cycle: however long the solve takes in wall time (5.8 s
    // under ASan on a loaded machine), the plan is adopted well inside its horizon.
    in.time_s = 1e-6 * static_cast<double>(++cycles);
    ASSERT_EQ(c.update(in, cmd), StepStatus::Ok);
    if (!c.plan().valid) EXPECT_TRUE(cmd.value.isZero(0.0));
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(c.plan().valid) << "no plan after 120 s";
  EXPECT_EQ(c.plan().t0_s, 0.0);  // the plan of the frame that was posted
  EXPECT_TRUE((cmd.value - c.plan().twistAt(in.time_s)).isZero(0.0));
  EXPECT_GT(cmd.value.norm(), 1e-3);
  EXPECT_EQ(c.stats().solved, 1);
}

// Settings that cannot work are refused by the constructor with the field named.
TEST(PredictiveSettingsTest, BadSettingsAreRefusedNamingTheField) {
  const ArmSetup setup = testSetup(1);
  const PredictiveArmModel model = armModel(setup);
  const auto refused = [&](auto change, const std::string& field) {
    PredictiveSettings st = defaults(setup);
    change(st);
    try {
      PredictiveController c(st, PointDepthSettings{}, &model);
      ADD_FAILURE() << "accepted, expected a refusal naming " << field;
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  refused([](PredictiveSettings& s) { s.horizon_s = 0.0; }, "horizon_s");
  refused([](PredictiveSettings& s) { s.horizon_s = kNaN; }, "horizon_s");
  refused([](PredictiveSettings& s) { s.samples = 0; }, "samples");
  refused([](PredictiveSettings& s) { s.blocks = kMaxPredictiveBlocks + 1; }, "blocks");
  refused([](PredictiveSettings& s) { s.blocks = 1, s.first_block_s = 0.5; }, "first_block_s");
  refused([](PredictiveSettings& s) { s.blocks = 2, s.first_block_s = 3.0; }, "first_block_s");
  refused([](PredictiveSettings& s) { s.solve_every = 0; }, "solve_every");
  refused([](PredictiveSettings& s) { s.max_twist(4) = 0.0; }, "max_twist[4]");
  refused([](PredictiveSettings& s) { s.feature_weights(2) = -1.0; }, "feature_weights[2]");
  refused([](PredictiveSettings& s) { s.feature_weights.setZero(); }, "feature_weights");
  refused([](PredictiveSettings& s) { s.penalty[kJointSpeeds] = 0.0; }, "joint_speeds.penalty");
  refused([](PredictiveSettings& s) { s.visibility_margin_px = 130.0; }, "visibility.margin_px");
  refused([](PredictiveSettings& s) { s.joint_speed_fraction = 1.5; }, "joint_speeds.fraction");
  refused([](PredictiveSettings& s) { s.joint_margin_rad = 1.2; }, "joint_limits.margin_deg");
  refused([](PredictiveSettings& s) { s.tolerance = 0.0; }, "solver.tolerance");
  refused([](PredictiveSettings& s) { s.deadline_s = -1.0; }, "solver.deadline_s");
  refused([](PredictiveSettings& s) { s.camera.width = 0.0; }, "camera.");
}

// ------------------------------------------------------------------ hand-eye calibration errors

// With a hand-eye model eMc_model = eMc dT, the plant maps camera twists to joints with the model
// (eJe^-1 eVc_model) and reports the model's camera pose: the model camera moves with the
// commanded body twist v, the true camera (what the camera sees) with dT exp(v t) dT^-1.
TEST(HandEyeError, ThePlantMovesTheModelCameraAndTheTrueCameraSeesTheConjugateMotion) {
  const ArmSetup setup = testSetup(1);
  const Pose dT = poseFromTranslationRotationVector(Vector3d(0.006, -0.004, 0.005), Vector3d(0.03, -0.02, 0.04));
  const SerialArm arm(setup.arm);
  EyeInHandArm sim(arm, setup.eMc, setup.q0, setup.sim);
  EyeInHandArm plain(arm, setup.eMc, setup.q0, setup.sim);
  sim.setHandEyeModel(Pose(setup.eMc * dT));
  RobotState st;
  sim.state(st);
  EXPECT_TRUE(st.bMc.isApprox(arm.fk(setup.q0) * setup.eMc * dT, 1e-12));
  EXPECT_TRUE(sim.bMc().isApprox(arm.fk(setup.q0) * setup.eMc, 1e-12));
  const Pose model0 = st.bMc, true0 = sim.bMc();
  const Twist v = (Twist() << 0.02, -0.01, 0.015, 0.05, 0.03, -0.08).finished();
  for (int i = 0; i < 500; ++i) {
    ASSERT_EQ(sim.stepVelocity(v), StepStatus::Ok);
    ASSERT_EQ(plain.stepVelocity(v), StepStatus::Ok);
  }
  sim.state(st);
  const double t = sim.time();
  const Pose model_motion = model0.inverse() * st.bMc, true_motion = true0.inverse() * sim.bMc();
  const Pose expected_model = expSE3(v * t), expected_true = dT * expSE3(v * t) * dT.inverse();
  EXPECT_LT((model_motion.matrix() - expected_model.matrix()).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT((true_motion.matrix() - expected_true.matrix()).cwiseAbs().maxCoeff(), 1e-4);
  // ... which is not the commanded motion: the error is seen.
  EXPECT_GT((true_motion.matrix() - expected_model.matrix()).cwiseAbs().maxCoeff(), 1e-3);
  // A plant without a model reports its true camera; its joints differ from the model plant's
  // (the same twist mapped with the true eVc).
  EXPECT_GT((plain.q() - sim.q()).cwiseAbs().maxCoeff(), 1e-4);
  RobotState ps;
  plain.state(ps);
  EXPECT_TRUE(ps.bMc.isApprox(plain.bMc(), 0.0));
  // The reported twist is the model camera's.
  EXPECT_LT((st.cV - v).cwiseAbs().maxCoeff(), 1e-4);  // q_dot is the step's, J the new q's
  EXPECT_THROW(sim.setHandEyeModel(Pose(Matrix4d::Constant(kNaN))), InvalidArgument);
}

namespace {
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
std::string withCalibration(const std::string& block) {
  std::string t = slurp(scenarioPath("arm_ibvs_test1.yaml"));
  return t + block;
}
}  // namespace

// calibration_error.hand_eye of a scenario: millimetres and degrees converted at the parser,
// the transform composed on the right of eMc; typos refused with the field named.
TEST(HandEyeError, ScenarioFieldIsParsedAndBadValuesAreRefused) {
  const Scenario sc = parseScenario(
      withCalibration("calibration_error:\n  hand_eye:\n    translation_mm: [1, -2, 3]\n    thetau_deg: [0, 0, 2]\n"),
      "he.yaml");
  const ArmSetup& s = std::get<ArmIbvsTask>(sc.task).setup;
  EXPECT_TRUE(s.hasHandEyeError());
  EXPECT_LT((s.hand_eye_error.translation() - Vector3d(0.001, -0.002, 0.003)).norm(), 1e-15);
  EXPECT_NEAR(Eigen::AngleAxisd(s.hand_eye_error.linear()).angle(), 2.0 * kRadPerDeg, 1e-12);
  EXPECT_TRUE(s.modelHandEye().isApprox(s.eMc * s.hand_eye_error, 1e-15));
  const auto refusal = [](const std::string& text) {
    try {
      parseScenario(text, "he.yaml");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refusal(withCalibration("calibration_error:\n  hand_eye:\n    translation_mm: [600, 0, 0]\n"))
                .find("translation_mm"),
            std::string::npos);
  EXPECT_NE(refusal(withCalibration("calibration_error:\n  hand_eye:\n    thetau_deg: [0, 190, 0]\n")).find("thetau_deg"),
            std::string::npos);
  EXPECT_NE(refusal(withCalibration("calibration_error:\n  hand_eye:\n    rotation_deg: [0, 1, 0]\n")).find("rotation_deg"),
            std::string::npos);
}

// The sweep parameters hand_eye_mm / hand_eye_deg: the drawn error is the one the run gets,
// within its amplitudes, and the other draws (start pose, intrinsics) are unchanged by them.
TEST(HandEyeError, SweepParametersDrawTheErrorAndKeepTheOtherDraws) {
  sweep::SweepSpec spec;
  spec.scenario_file_name = "arm_ibvs_test1.yaml";
  spec.scenario_text = slurp(scenarioPath("arm_ibvs_test1.yaml"));
  spec.runs = 8;
  spec.seed = 3;
  spec.params = {{"start_mm", 5.0}, {"intrinsics_pct", 5.0}};
  const sweep::Sweep plain = sweep::makeSweep(spec);
  spec.params["hand_eye_mm"] = 4.0;
  spec.params["hand_eye_deg"] = 2.0;
  const sweep::Sweep he = sweep::makeSweep(spec);
  const std::vector<std::string> cols = he.perturbationColumns();
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(cols.begin(), cols.end(), name) - cols.begin());
  };
  ASSERT_LT(col("hand_eye_rot_deg"), cols.size());
  for (long i = 0; i < spec.runs; ++i) {
    const sweep::PerturbedRun a = plain.perturb(i), b = he.perturb(i);
    const ArmSetup& sa = std::get<ArmIbvsTask>(a.scenario.task).setup;
    const ArmSetup& sb = std::get<ArmIbvsTask>(b.scenario.task).setup;
    EXPECT_FALSE(sa.hasHandEyeError());
    ASSERT_TRUE(sb.hasHandEyeError());
    EXPECT_TRUE(sa.q0.isApprox(sb.q0, 0.0));
    EXPECT_EQ(sa.intrinsics_error.fx, sb.intrinsics_error.fx);
    for (std::size_t k = 0; k < col("hand_eye_dx_mm"); ++k) EXPECT_EQ(a.record.perturbation[k], b.record.perturbation[k]);
    const Vector3d t = sb.hand_eye_error.translation() * 1e3;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(t(k), b.record.perturbation[col("hand_eye_dx_mm") + static_cast<std::size_t>(k)], 1e-9);
      EXPECT_LE(std::abs(t(k)), 4.0);
    }
    const double angle = Eigen::AngleAxisd(sb.hand_eye_error.linear()).angle() * kDegPerRad;
    EXPECT_NEAR(angle, b.record.perturbation[col("hand_eye_rot_deg")], 1e-9);
    EXPECT_LE(angle, 2.0);
  }
}

// ------------------------------------------------------------------ the four tests

// scenarios/predictive_testN.yaml is the task of arm_ibvs_testN.yaml (generated by
// rebuild-planning-tests) with another controller: the same arm, camera, target, start,
// goal, workspace, simulation and stop rule.
TEST(PredictiveScenarios, SameTaskAsTheIbvsBaseline) {
  for (int k = 1; k <= 4; ++k) {
    const Scenario a = loadScenario(scenarioPath("arm_ibvs_test" + std::to_string(k) + ".yaml"));
    const Scenario b = loadScenario(scenarioPath("predictive_test" + std::to_string(k) + ".yaml"));
    const ArmIbvsTask& ta = std::get<ArmIbvsTask>(a.task);
    const ArmIbvsTask& tb = std::get<ArmIbvsTask>(b.task);
    EXPECT_EQ(ta.type, ArmControllerType::Ibvs);
    EXPECT_EQ(tb.type, ArmControllerType::Predictive);
    const ArmSetup &sa = ta.setup, &sb = tb.setup;
    EXPECT_TRUE(sa.q0.isApprox(sb.q0, 0.0)) << k;
    EXPECT_TRUE(sa.eMc.isApprox(sb.eMc, 0.0)) << k;
    EXPECT_TRUE(sa.cdMo.isApprox(sb.cdMo, 0.0)) << k;
    EXPECT_TRUE(sa.bMc0().isApprox(sb.bMc0(), 0.0)) << k;
    EXPECT_TRUE(sa.target.pointsInBase().isApprox(sb.target.pointsInBase(), 0.0)) << k;
    EXPECT_EQ(sa.camera.fx, sb.camera.fx);
    EXPECT_EQ(sa.camera.u0, sb.camera.u0);
    EXPECT_EQ(sa.camera.v0, sb.camera.v0);
    EXPECT_EQ(sa.workspace.radius_max, sb.workspace.radius_max);
    EXPECT_EQ(sa.sim.camera_fps, sb.sim.camera_fps);
    EXPECT_EQ(ta.stop.pixel_error_px, tb.stop.pixel_error_px);
    EXPECT_EQ(ta.stop.max_time_s, tb.stop.max_time_s);
  }
}

// The done-when of issue 15, on the recorded results of scenarios/predictive_testN.yaml
// (tests/data/shipped_results.json; test_shipped_scenarios checks that the code still produces
// exactly these, so the four closed-loop runs are not repeated here): each test converges (1 px),
// no point ever leaves the image (the measured margin to the border, image_margin_px, stays >= 0
// on every row of the trajectory; the hard visibility bound asks for 10 px, less where the start
// is closer), the joints stay inside their limits, and no solve is late or failed.
TEST(PredictiveScenarios, FourTestsConvergeWithEveryPointInView) {
  std::ifstream in(std::string(VSERVO_SOURCE_DIR) + "/tests/data/shipped_results.json");
  const nlohmann::json record = nlohmann::json::parse(in);
  for (int k = 1; k <= 4; ++k) {
    const std::string name = "predictive_test" + std::to_string(k);
    ASSERT_TRUE(record.contains(name)) << name;
    const nlohmann::json& s = record[name]["summary"];
    EXPECT_EQ(s["status"], "converged") << name;
    EXPECT_EQ(s["controller"], "predictive") << name;
    EXPECT_LE(s["final_feature_error_px_max"].get<double>(), 1.0) << name;
    EXPECT_EQ(s["time_out_of_view_s"].get<double>(), 0.0) << name;
    EXPECT_GE(s["min_image_margin_px"].get<double>(), 0.0) << name;
    EXPECT_TRUE(s["final_in_view"].get<bool>()) << name;
    EXPECT_GT(s["joint_limit_margins"]["min_deg"].get<double>(), 0.0) << name;
    EXPECT_EQ(s["predictive"]["failed"].get<long>() + s["predictive"]["late"].get<long>(), 0) << name;
    EXPECT_GT(s["predictive"]["solved"].get<long>(), 0) << name;
    const nlohmann::json& cols = record[name]["trajectory"]["columns"];
    EXPECT_GE(cols["image_margin_px"]["min"].get<double>(), 0.0) << name;
    EXPECT_EQ(cols["in_view"]["min"].get<double>(), 1.0) << name;
  }
}

// Bad predictive fields of a scenario are refused at load time with the file, line and field
// named (exit status 2 from the command line), before anything runs.
TEST(PredictiveScenarios, BadControllerFieldsAreRefusedNamingTheField) {
  const std::string base = slurp(scenarioPath("predictive_test1.yaml"));
  const auto refusal = [&](const std::string& from, const std::string& to) {
    const std::size_t at = base.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    std::string text = base;
    text.replace(at, from.size(), to);
    try {
      parseScenario(text, "bad.yaml");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::vector<std::array<std::string, 3>> cases = {
      {"horizon_s: 2.0", "horizon_s: -2", "controller.horizon_s"},
      {"horizon_s: 2.0", "horizon_s: 900", "controller.horizon_s"},
      {"samples: 20", "samples: 0", "controller.samples"},
      {"blocks: 1", "blocks: 9", "controller.blocks"},
      {"blocks: 1", "blocks: 1\n  first_block_s: 0.5", "controller.first_block_s"},
      {"point_weight: 10", "point_weight: -1", "controller.point_weight"},
      {"max_twist: [0.1, 0.1, 0.1, 0.1, 0.1, 0.3]", "max_twist: [0.1, 0.1, 0.1, 0.1, 0.0, 0.3]", "controller.max_twist"},
      {"visibility: {mode: hard, margin_px: 10}", "visibility: {mode: maybe, margin_px: 10}", "controller.constraints.visibility.mode"},
      {"visibility: {mode: hard, margin_px: 10}", "visibility: {mode: hard, margin_px: 200}", "visibility.margin_px"},
      {"joint_speeds: {mode: soft, fraction: 1.0, penalty: 100}", "joint_speeds: {mode: soft, fraction: 1.5, penalty: 100}",
       "controller.constraints.joint_speeds.fraction"},
      {"joint_speeds: {mode: soft, fraction: 1.0, penalty: 100}", "joint_speeds: {mode: soft, fraction: 1.0, penalty: 0}",
       "controller.constraints.joint_speeds.penalty"},
      {"workspace: {mode: hard, margin_m: 0.01}", "workspace: {mode: hard, margin_m: 0.01, extra: 1}",
       "controller.constraints.workspace.extra"},
      {"depth: true ", "depth: sometimes ", "controller.depth"},
      {"blocks: 1", "blocks: 1\n  solver: {hessian: bfgs}", "controller.solver.hessian"},
      {"blocks: 1", "blocks: 1\n  lambda: 0.5", "controller.lambda"},
      {"stop:", "depth_estimate:\n  baseline_m: 0.1\nstop:", "depth_estimate"},
  };
  for (const auto& [from, to, field] : cases) {
    const std::string why = refusal(from, to);
    EXPECT_NE(why.find(field), std::string::npos) << to << " -> " << why;
    EXPECT_NE(why.find("bad.yaml:"), std::string::npos) << why;
  }
}

// No oracle: under a hand-eye calibration error the controller side of both eye-in-hand methods
// that estimate the target (the planned method and the predictive controller) places the target
// from the camera pose the robot reports, bMe eMc_model, never from the plant's true pose. With a
// pure translation error d (camera frame) the lateral motion of the depth estimate is unchanged
// (a linear camera velocity maps to the same flange velocity whatever the lever arm), so the
// depths are exact and the believed points are the true ones moved by bRc d: 2.2 cm here. The
// planned method read the plant's true bMc and true eMc until this test (its points came out
// true to 1e-6 m).
TEST(NoOracle, UnderAHandEyeErrorBothMethodsPlaceTheTargetFromTheReportedCameraPose) {
  const Vector3d d(0.02, -0.01, 0.0);
  const Pose error = poseFromTranslationRotationVector(d, Vector3d::Zero());
  auto expectBelieved = [&](const ArmSetup& setup, const DepthEstimateReport& de, const char* method) {
    ASSERT_TRUE(de.attempted && de.ok) << method;
    const Points3x4 truth = setup.target.pointsInBase();
    const Vector3d shift = setup.bMc0().linear() * d;
    for (int i = 0; i < 4; ++i) {
      EXPECT_LT((de.bP_estimated_m.col(i) - (truth.col(i) + shift)).norm(), 1e-3)
          << method << ", point " << i << ": believed " << de.bP_estimated_m.col(i).transpose() << ", true "
          << truth.col(i).transpose() << ", expected true + bRc d";
      EXPECT_GT((de.bP_estimated_m.col(i) - truth.col(i)).norm(), 0.02) << method << " read the plant's true pose";
    }
  };
  {
    PlanningArmTask task = std::get<PlanningArmTask>(loadScenario(scenarioPath("planning_test1.yaml")).task);
    task.setup.hand_eye_error = error;
    const RunResult r = runPlanningArm(task);
    ASSERT_TRUE(r.summary.planning.has_value());
    expectBelieved(task.setup, r.summary.planning->depth_estimate, "planned method");
  }
  {
    ArmIbvsTask task = std::get<ArmIbvsTask>(loadScenario(scenarioPath("predictive_test1.yaml")).task);
    task.setup.hand_eye_error = error;
    task.depth = DepthSource::BasePoints;  // a stage-1 depth estimate, then the points follow the robot's pose
    task.stop.max_time_s = 3.0;            // the depth estimate is at the start
    const RunResult r = runArmPredictive(task);
    ASSERT_TRUE(r.summary.predictive.has_value() && r.summary.predictive->depth_estimate.has_value());
    expectBelieved(task.setup, *r.summary.predictive->depth_estimate, "predictive controller");
  }
}
