// The four tests of Keshmiri & Xie's Table II rebuilt as 3D tasks on the simulated DENSO
// VS-6556G: the rebuild reproduces the committed scenario files, the whole method ends below
// 1 px on every point within the joint limits, every planned trajectory respects its bounds,
// the workspace and the joint limits at every sample, and the classic-IBVS baseline ends as
// docs/planning.md reports.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "test_helpers.hpp"
#include "vservo/io/results.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/experiments/planning_tests.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/planning/arm_constraints.hpp"
#include "vservo/experiments/arm.hpp"

using namespace vservo;

namespace {
std::string scenarioPath(const std::string& file) { return std::string(VSERVO_SOURCE_DIR) + "/scenarios/" + file; }

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct PlanningRun {
  PlanningArmTask task;
  RunResult result;
  nlohmann::json summary;  ///< summary.json's content
};

PlanningRun runPlanningTest(int k) {
  const Scenario sc = loadScenario(scenarioPath("planning_test" + std::to_string(k) + ".yaml"));
  PlanningRun r{std::get<PlanningArmTask>(sc.task), {}};
  r.result = runScenario(sc);
  r.summary = summaryJson(sc, r.result);
  return r;
}

const std::vector<PlanningRun>& planningRuns() {
  static const std::vector<PlanningRun> runs = [] {
    std::vector<PlanningRun> v;
    for (int k = 1; k <= 4; ++k) v.push_back(runPlanningTest(k));
    return v;
  }();
  return runs;
}
}  // namespace

TEST(RebuildPlanningTests, ReproducesTheCommittedScenarioFiles) {
  const std::vector<RebuiltTest> tests = rebuildPlanningTests();
  ASSERT_EQ(tests.size(), 4u);
  for (const RebuiltTest& t : tests) {
    for (const auto& [file, text] : t.files())
      EXPECT_EQ(slurp(scenarioPath(file)), text) << file << " is stale: run "
                                                 << "`vservo rebuild-planning-tests --out scenarios/`";
    // Test 1's initial image is 0.4 m away on average (the paper's depth estimate).
    if (t.number == 1) {
      double meanZ = 0.0;
      PlanarSquareTarget sq;
      sq.side_m = t.side_m;
      for (int i = 0; i < 4; ++i) meanZ += (t.cMo_initial * Vector3d(sq.pointsInObject().col(i))).z() / 4.0;
      EXPECT_NEAR(meanZ, 0.4, 1e-3);
    }
    EXPECT_GT(t.min_margin_deg, 10.0) << "Test " << t.number;
  }
}

TEST(PlanningTests, WholeMethodEndsBelowOnePixelOnEveryPointWithinJointLimits) {
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& s = planningRuns()[k].summary;
    SCOPED_TRACE("Test " + std::to_string(k + 1));
    EXPECT_EQ(s["status"], "converged") << s["message"];
    for (double e : s["final_pixel_error_px"]) EXPECT_LT(e, 1.0);
    EXPECT_GT(s["joint_limit_margins"]["min_deg"].get<double>(), 0.0);
    for (double m : s["joint_limit_margins"]["min_over_run_deg"]) EXPECT_GT(m, 0.0);
    EXPECT_GE(s["camera"]["min_workspace_margin"].get<double>(), 0.0);
    // The planner ran and its plan was executed.
    const std::string plan_status = s["planning"]["status"];
    EXPECT_TRUE(plan_status == "reached" || plan_status == "not_reached") << plan_status;
    EXPECT_EQ(s["planning"]["stages"].size(), 2u);
    for (const auto& st : s["planning"]["stages"]) EXPECT_TRUE(st["solver_converged"].get<bool>()) << st["name"];
    // The depth estimate of stage 1 is exact up to the arm's integration error.
    EXPECT_LT(s["depth_estimate"]["max_abs_error_m"].get<double>(), 1e-4);
  }
}

TEST(PlanningTests, EveryPlannedTrajectoryRespectsBoundsWorkspaceAndJointLimitsAtEverySample) {
  for (std::size_t k = 0; k < 4; ++k) {
    SCOPED_TRACE("Test " + std::to_string(k + 1));
    const PlanningRun& run = planningRuns()[k];
    const auto& s = run.summary;
    const TrajectoryLog& log = run.result.trajectory;
    // The plan's start: the row written at stage 2.
    std::size_t row = log.rows();
    for (std::size_t i = 0; i < log.rows(); ++i)
      if (log.at(i, "stage") == 2.0) row = i;
    ASSERT_LT(row, log.rows());
    Pose bMc0 = Pose::Identity();
    bMc0.translation() << log.at(row, "cam_x_m"), log.at(row, "cam_y_m"), log.at(row, "cam_z_m");
    bMc0.linear() = expSO3(Vector3d(log.at(row, "cam_rx_rad"), log.at(row, "cam_ry_rad"), log.at(row, "cam_rz_rad")));
    JointVector q0(6);
    for (int j = 0; j < 6; ++j) q0(j) = log.at(row, "q" + std::to_string(j + 1) + "_rad");

    const PlanningArmTask& task = run.task;
    const SerialArm arm(task.setup.arm);
    ArmJointLimitConstraint joints(arm, task.setup.eMc, q0);
    WorkspaceConstraint workspace(task.setup.workspace);
    Eigen::VectorXd jl(6), ju(6), wl(3), wu(3), g(6), w(3);
    joints.bounds(jl, ju);
    workspace.bounds(wl, wu);
    joints.reset();

    // Dense samples (10 times the planner's), every stage in order, from the plan's start.
    Pose stage_start = bMc0;
    const VelocityProfile& profile = task.planner.profile;
    double worst_joint = 1e9, worst_ws = 1e9;
    for (const auto& st : s["planning"]["stages"]) {
      Twist v;
      for (int j = 0; j < 6; ++j) v(j) = st["v_m"][static_cast<std::size_t>(j)].get<double>();
      for (int j = 0; j < 6; ++j) EXPECT_LE(std::abs(v(j)), task.planner.max_twist(j) * (1 + 1e-9)) << "bound " << j;
      const int n = 10 * task.planner.samples_per_stage;
      for (int i = 1; i <= n; ++i) {
        const Pose bMc = stage_start * expSE3(v * profile.integral(profile.t_f * i / n));
        ASSERT_TRUE(joints.evaluate(bMc, g));
        ASSERT_TRUE(workspace.evaluate(bMc, w));
        worst_joint = std::min(worst_joint, std::min((g - jl).minCoeff(), (ju - g).minCoeff()));
        worst_ws = std::min(worst_ws, std::min((w - wl).minCoeff(), (wu - w).minCoeff()));
      }
      stage_start = stage_start * expSE3(v * profile.area());
    }
    EXPECT_GT(worst_joint, 0.0);
    EXPECT_GT(worst_ws, 0.0);
  }
}

TEST(PlanningTests, ClassicIbvsBaselineOutcomesOnTheRebuiltTasks) {
  // What docs/planning.md reports for the baseline (cV = -0.5 L^+ e, saturated at the planner's
  // bounds): Tests 1 and 2 converge (the paper says Test 2 fails), Test 3 retreats into a joint
  // limit, Test 4 stops in a local minimum (residual error, vanishing twist).
  std::vector<nlohmann::json> s;
  for (int k = 1; k <= 4; ++k) {
    const Scenario sc = loadScenario(scenarioPath("arm_ibvs_test" + std::to_string(k) + ".yaml"));
    s.push_back(summaryJson(sc, runScenario(sc)));
  }
  EXPECT_EQ(s[0]["status"], "converged");
  EXPECT_EQ(s[1]["status"], "converged");
  EXPECT_EQ(s[2]["status"], "joint_limit");
  EXPECT_GT(s[2]["camera"]["max_retreat_m"].get<double>(), 0.1);
  EXPECT_EQ(s[3]["status"], "max_iterations");
  EXPECT_GT(s[3]["final_feature_error_px_max"].get<double>(), 1.0);
  EXPECT_LT(s[3]["final_twist_norm"].get<double>(), 1e-3);
}

TEST(PlanningTests, AnalyticAndFiniteDifferenceConstraintJacobiansGiveTheSamePlan) {
  // The planner's fast paths (analytic constraint Jacobian, smooth-max aggregation) against its
  // exact, slow forms on Test 1 (joint limits through the IK and the workspace).
  const Scenario sc = loadScenario(std::string(VSERVO_SOURCE_DIR) + "/scenarios/planning_test1.yaml");
  const PlanningArmTask& task = std::get<PlanningArmTask>(sc.task);
  const ArmSetup& setup = task.setup;
  const SerialArm arm(setup.arm);
  const Pose bMc0 = setup.bMc0();
  const PointObservation obs = observePoints(setup.camera, bMc0, setup.target.pointsInBase());
  Points4 s_star;
  const Points4 uv_star = setup.desiredPixels();
  for (int i = 0; i < 4; ++i) s_star.col(i) = setup.camera.toNormalized(uv_star.col(i));
  auto planWith = [&](bool analytic, ConstraintAggregation agg,
                      PlannerHessian hessian = PlannerHessian::LimitedMemory) {
    PlannerSettings ps = task.planner;
    ps.camera = setup.camera;
    ps.analytic_constraint_jacobian = analytic;
    ps.constraint_aggregation = agg;
    ps.hessian = hessian;
    ArmJointLimitConstraint joints(arm, setup.eMc, setup.q0, task.joint_margin_rad);
    WorkspaceConstraint workspace(setup.workspace);
    PlanningProblem problem = PlanningProblem::fromImage(obs.xy, obs.Z, s_star, bMc0);
    problem.constraints = {&joints, &workspace};
    return TrajectoryPlanner(ps).plan(problem, PlanMode::Decoupled);
  };
  const PlanResult fast = planWith(true, ConstraintAggregation::SmoothMax);
  const PlanResult fd = planWith(false, ConstraintAggregation::SmoothMax);
  const PlanResult exact = planWith(false, ConstraintAggregation::PerSample);
  const PlanResult gn = planWith(true, ConstraintAggregation::SmoothMax, PlannerHessian::GaussNewton);
  ASSERT_EQ(gn.plan.stages.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k)
    EXPECT_LT((gn.plan.stages[k].v_m - fast.plan.stages[k].v_m).norm(), 1e-6) << "Gauss-Newton, stage " << k;
  ASSERT_EQ(fast.plan.stages.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_LT((fast.plan.stages[k].v_m - fd.plan.stages[k].v_m).norm(), 1e-6) << "stage " << k;
    EXPECT_LT((fast.plan.stages[k].v_m - exact.plan.stages[k].v_m).norm(), 1e-4) << "stage " << k;
  }
  EXPECT_GE(fast.min_constraint_margin, 0.0);
  EXPECT_NEAR(fast.max_pixel_error, exact.max_pixel_error, 0.01);
}

TEST(PlanningTests, PixelNoiseAndIntrinsicsErrorsEnterTheDepthEstimateAndThePlanAndTest1StillConverges) {
  const Scenario sc = loadScenario(scenarioPath("planning_test1.yaml"));
  const PlanningArmTask nominal = std::get<PlanningArmTask>(sc.task);
  const RunResult exact = runPlanningArm(nominal);
  // Pixel noise: the depth estimate is no longer exact, the plan differs, the loop still converges.
  PlanningArmTask noisy = nominal;
  noisy.setup.pixel_noise_px = 0.3;
  noisy.setup.seed = 2;
  const RunResult rn = runPlanningArm(noisy);
  EXPECT_EQ(rn.summary.status, RunStatus::Converged) << rn.summary.message;
  const double depth_error = rn.summary.planning->depth_estimate.max_abs_error_m;
  EXPECT_GT(depth_error, 1e-4);  // 0.3 px on a disparity of tens of pixels: millimetres
  EXPECT_LT(depth_error, 0.05);
  EXPECT_NE(rn.summary.planning->planning->stages[0].objective, exact.summary.planning->planning->stages[0].objective);
  // Intrinsics 2 % off: the planner predicts with the wrong camera, AIBVS finishes the job.
  PlanningArmTask biased = nominal;
  biased.setup.intrinsics_error = {0.02 * nominal.setup.camera.fx, 0.02 * nominal.setup.camera.fy,
                                   0.02 * nominal.setup.camera.u0, -0.02 * nominal.setup.camera.v0};
  const RunResult rb = runPlanningArm(biased);
  EXPECT_EQ(rb.summary.status, RunStatus::Converged) << rb.summary.message;
  for (double e : rb.summary.arm->final_pixel_error_px) EXPECT_LT(e, 1.0);
  EXPECT_GT(std::abs(rb.summary.planning->depth_estimate.max_abs_error_m -
                     exact.summary.planning->depth_estimate.max_abs_error_m),
            1e-4);
}

TEST(PlanningTests, AveragingTheDepthImagesOverTenFramesShrinksTheDepthErrorUnderPixelNoise) {
  const Scenario sc = loadScenario(scenarioPath("planning_test1.yaml"));
  PlanningArmTask task = std::get<PlanningArmTask>(sc.task);
  task.setup.pixel_noise_px = 1.0;
  task.stop.max_time_s = 2.0;  // stage 1 only matters here
  auto depthError = [&](int frames) {
    double sum = 0.0;
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      PlanningArmTask t = task;
      t.depth_frames = frames;
      t.setup.seed = seed;
      const RunResult r = runPlanningArm(t);
      EXPECT_EQ(r.summary.planning->depth_estimate.frames, frames);
      sum += r.summary.planning->depth_estimate.max_abs_error_m;
    }
    return sum / 4.0;
  };
  const double one = depthError(1), ten = depthError(10);
  // The noise of a mean of 10 frames is sqrt(10) = 3.2 times smaller.
  EXPECT_LT(ten, one / 2.0) << "1 frame: " << one << " m, 10 frames: " << ten << " m";
  EXPECT_GT(one, 1e-3);  // 1 px of noise on a 0.1 m baseline at 0.4 m: millimetres
  task.depth_frames = 0;
  EXPECT_NE(task.validate().find("depth_estimate.frames"), std::string::npos);
}

TEST(PlanningTests, DepthEstimateWithAnIntrinsicsErrorIsTheModelsConsistentEstimate) {
  // No noise, fx 2 % too large and u0 10 px off in the controller: both images are normalised by
  // the same model, so the disparity is du / fx_model and Z_est = Z_true fx_model / fx exactly
  // (u0 cancels). Normalising one image with the true camera (the bug this guards) would not.
  const Scenario sc = loadScenario(scenarioPath("planning_test1.yaml"));
  PlanningArmTask task = std::get<PlanningArmTask>(sc.task);
  task.setup.intrinsics_error = {0.02 * task.setup.camera.fx, 0.0, 10.0, 0.0};
  task.stop.max_time_s = 1.5;
  const RunResult r = runPlanningArm(task);
  const DepthEstimateReport& d = r.summary.planning->depth_estimate;
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(d.Z_estimated_m(i) / d.Z_true_m(i), 1.02, 2e-4) << "point " << i;
}

TEST(PlanningTests, AStopDuringTheDepthMotionLogsARealMeasurementNotAveragedZeros) {
  const Scenario sc = loadScenario(scenarioPath("planning_test1.yaml"));
  PlanningArmTask task = std::get<PlanningArmTask>(sc.task);
  task.depth_frames = 10;
  task.stop.max_time_s = 0.5;  // ends during the lateral motion, before the frames at its end
  const RunResult r = runPlanningArm(task);
  EXPECT_EQ(r.summary.status, RunStatus::MaxIterations);
  const TrajectoryLog& log = r.trajectory;
  const std::size_t last = log.rows() - 1;
  const Points3x4 bP = task.setup.target.pointsInBase();
  const Vector3d t(log.at(last, "cam_x_m"), log.at(last, "cam_y_m"), log.at(last, "cam_z_m"));
  const Vector3d rv(log.at(last, "cam_rx_rad"), log.at(last, "cam_ry_rad"), log.at(last, "cam_rz_rad"));
  const PointObservation truth = observePoints(task.setup.camera, poseFromTranslationRotationVector(t, rv), bP);
  for (int i = 0; i < 4; ++i) {
    // The last real frame (noise-free), taken up to one camera period (33 ms, about 3 px of
    // motion here) before the stop; averaged zeros would be 200 px off.
    EXPECT_NEAR(log.at(last, "u" + std::to_string(i + 1) + "_px"), truth.uv(0, i), 10.0) << i;
    EXPECT_NEAR(log.at(last, "v" + std::to_string(i + 1) + "_px"), truth.uv(1, i), 10.0) << i;
  }
}

TEST(PlanningTests, ImageModeWithAnIntrinsicsErrorRestartsTheTrackerAtTheModelsPrediction) {
  const Scenario sc = loadScenario(scenarioPath("planning_test1_images.yaml"));
  PlanningArmTask task = std::get<PlanningArmTask>(sc.task);
  task.setup.intrinsics_error = {0.0, 0.0, 16.0, 16.0};
  const RunResult r = runPlanningArm(task);
  EXPECT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  // The six-feature error of the final row (true projection) and of the last frame agree: both
  // are normalised by the controller's model.
  const TrajectoryLog& log = r.trajectory;
  std::size_t frame_row = log.rows() - 1;
  while (frame_row > 0 && std::isnan(log.at(frame_row, "frame"))) --frame_row;
  EXPECT_NEAR(log.at(log.rows() - 1, "e_xc"), log.at(frame_row, "e_xc"), 2e-3);
}
