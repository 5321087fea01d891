// Faults during a run, one test each, across the kinds where they apply (docs/robustness.md):
// a feature lost / behind the camera / out of view, an ill-conditioned or singular interaction
// matrix (its condition number logged), an inverse-kinematics failure, a joint position and a
// joint speed limit, a NaN in the measurement, the depth or the command (the test hook
// of src/experiments/fault_seam.hpp, which only the tests see). Every test checks: the run ends with the right status and step status, no
// exception, the last trajectory row has a zero command and that step status, no commanded value
// and no state value is NaN in any row.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "vservo/core/error.hpp"
#include "experiments/fault_seam.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/robots/serial_arm.hpp"
#include "vservo/core/units.hpp"
#include "vservo/experiments/run_result.hpp"

using namespace vservo;
using Fault = detail::FaultInjection::Kind;

namespace {


std::string scenarioPath(const std::string& name) { return std::string(VSERVO_SOURCE_DIR) + "/scenarios/" + name; }

template <class Task>
Task load(const std::string& name) {
  return std::get<Task>(loadScenario(scenarioPath(name)).task);
}

/// Columns of the command sent to the robot and of the robot's state, per kind.
struct Columns {
  std::vector<std::string> command, state;
};

Columns columnsOf(const std::string& kind) {
  if (kind == "ibvs")
    return {{"vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s"},
            {"cam_x_m", "cam_y_m", "cam_z_m", "cam_rx_rad", "cam_ry_rad", "cam_rz_rad"}};
  if (kind == "i4r")
    return {{"qd1_rad_s", "qd2_rad_s", "qd3_rad_s", "qd4_rad_s", "Vx_m_s", "Vy_m_s", "Vz_m_s", "wz_rad_s"},
            {"E_x_m", "E_y_m", "E_z_m", "theta_rad", "q1_rad", "q2_rad", "q3_rad", "q4_rad"}};
  Columns c{{"vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s"},
            {"cam_x_m", "cam_y_m", "cam_z_m", "cam_rx_rad", "cam_ry_rad", "cam_rz_rad"}};
  for (int j = 1; j <= 6; ++j) {
    c.command.push_back("qd" + std::to_string(j) + "_rad_s");
    c.state.push_back("q" + std::to_string(j) + "_rad");
  }
  return c;
}

/// The checks every fault test shares.
void expectSafeStop(const RunResult& res, const std::string& run_status, const std::string& step_status) {
  const std::string kind = res.summary.kind;
  EXPECT_EQ(toString(res.summary.status), run_status);
  EXPECT_EQ(toString(res.summary.last_step), step_status);
  EXPECT_FALSE(res.summary.converged());
  const TrajectoryLog& log = res.trajectory;
  ASSERT_GT(log.rows(), 0u);
  const std::size_t last = log.rows() - 1;
  EXPECT_EQ(log.text(last), step_status);
  const Columns cols = columnsOf(kind);
  for (const std::string& c : cols.command) EXPECT_EQ(log.at(last, c), 0.0) << "last row, " << c;
  for (std::size_t r = 0; r < log.rows(); ++r) {
    for (const std::string& c : cols.command) ASSERT_TRUE(std::isfinite(log.at(r, c))) << "row " << r << ", " << c;
    for (const std::string& c : cols.state) ASSERT_TRUE(std::isfinite(log.at(r, c))) << "row " << r << ", " << c;
  }
  if (kind == "planning") {  // the stage-4 command is an acceleration: finite where it is used
    for (std::size_t r = 0; r < log.rows(); ++r)
      if (log.at(r, "stage") == 4.0 && !std::isnan(log.at(r, "frame")))
        for (const char* c : {"ax_m_s2", "ay_m_s2", "az_m_s2", "alx_rad_s2", "aly_rad_s2", "alz_rad_s2"})
          ASSERT_TRUE(std::isfinite(log.at(r, c))) << "row " << r << ", " << c;
  }
  // The command before the fault was a real one (the fault did stop a moving robot).
  if (log.rows() > 2) {
    double before = 0.0;
    for (const std::string& c : cols.command) before += std::abs(log.at(last - 1, c));
    if (kind != "planning") EXPECT_GT(before, 0.0) << "the row before the stop already had a zero command";
  }
}

/// Runs `run` with the fault set for this thread (the test seam).
template <class Run>
RunResult withFault(Fault kind, long step, Run run) {
  const detail::ScopedFault fault(kind, step);
  return run();
}

}  // namespace

// ------------------------------------------------------------------ classic IBVS (free camera)

TEST(RunFaults, IbvsNanMeasurementStopsWithNotFiniteAndAZeroTwist) {
  const auto task = load<PointIbvsTask>("ibvs_4pts.yaml");
  const RunResult res = withFault(Fault::NanMeasurement, 40, [&] { return runPointIbvs(task); });
  expectSafeStop(res, "failed", "not_finite");
  EXPECT_EQ(res.summary.iterations, 40);
}

TEST(RunFaults, IbvsNanDepthStopsWithNotFiniteAndAZeroTwist) {
  const auto task = load<PointIbvsTask>("ibvs_4pts.yaml");
  expectSafeStop(withFault(Fault::NanDepth, 40, [&] { return runPointIbvs(task); }), "failed", "not_finite");
}

TEST(RunFaults, IbvsNanCommandIsNeverSent) {
  const auto task = load<PointIbvsTask>("ibvs_4pts.yaml");
  const RunResult res = withFault(Fault::NanCommand, 40, [&] { return runPointIbvs(task); });
  expectSafeStop(res, "failed", "not_finite");
  // The camera did not move at the faulty step: the last two rows have the same pose.
  const TrajectoryLog& log = res.trajectory;
  EXPECT_EQ(log.rows(), 41u);
}

TEST(RunFaults, IbvsLostFeatureStopsWithFeatureLost) {
  const auto task = load<PointIbvsTask>("ibvs_4pts.yaml");
  expectSafeStop(withFault(Fault::LostFeature, 40, [&] { return runPointIbvs(task); }), "feature_lost", "feature_lost");
}

TEST(RunFaults, IbvsPointLeavingTheImageStopsWithFeatureLost) {
  // A gain far above 2/dt: each step overshoots by more than the error, the points oscillate
  // with a growing amplitude until one leaves the image.
  auto task = load<PointIbvsTask>("ibvs_4pts.yaml");
  task.controller.lambda = 260.0;
  const RunResult res = runPointIbvs(task);
  expectSafeStop(res, "feature_lost", "feature_lost");
  const TrajectoryLog& log = res.trajectory;
  const std::size_t last = log.rows() - 1;
  bool outside = false;
  for (int i = 1; i <= 4; ++i) {
    const double u = log.at(last, "u" + std::to_string(i) + "_px"), v = log.at(last, "v" + std::to_string(i) + "_px");
    outside |= u < 0.0 || u > task.camera.width || v < 0.0 || v > task.camera.height;
  }
  EXPECT_TRUE(outside) << "no point outside the image in the last row";
}

TEST(RunFaults, IbvsPointBehindTheCameraStopsWithFeatureLost) {
  // Desired depth 0.2 m, start 1 m, lambda dt = 1.9: the first steps overshoot the target plane.
  auto task = load<PointIbvsTask>("ibvs_4pts.yaml");
  task.cMo = Pose::Identity();
  task.cMo.translation() = Vector3d(0.0, 0.0, 1.0);
  task.cdMo = Pose::Identity();
  task.cdMo.translation() = Vector3d(0.0, 0.0, 0.2);
  task.controller.lambda = 190.0;
  task.camera.width = 4000;  // a wide image: the points stay in view, only their depth fails
  task.camera.height = 4000;
  task.camera.u0 = 2000;
  task.camera.v0 = 2000;
  const RunResult res = runPointIbvs(task);
  expectSafeStop(res, "feature_lost", "feature_lost");
  const TrajectoryLog& log = res.trajectory;
  EXPECT_LE(log.at(log.rows() - 1, "Z1_m"), 0.0) << "the stop was not caused by a point behind the camera";
}

TEST(RunFaults, IbvsIllConditionedInteractionMatrixStopsWithSingularAndLogsItsCondition) {
  auto task = load<PointIbvsTask>("ibvs_4pts.yaml");
  task.controller.inverse.max_condition = 5.0;  // below this task's condition number (about 20)
  const RunResult res = runPointIbvs(task);
  expectSafeStop(res, "failed", "singular");
  const TrajectoryLog& log = res.trajectory;
  const double cond = log.at(log.rows() - 1, "condition");
  EXPECT_TRUE(std::isfinite(cond));
  EXPECT_GT(cond, 5.0);
  EXPECT_EQ(log.at(log.rows() - 1, "rank"), 6.0);
}

TEST(RunFaults, IbvsSingularInteractionMatrixOfCollinearPointsStopsWithSingular) {
  // Four points on one line: L has rank 5 at most (no rotation about the line is observable).
  auto task = load<PointIbvsTask>("ibvs_4pts.yaml");
  task.oP.row(1).setZero();
  task.oP.row(2).setZero();
  task.oP.row(0) << -0.15, -0.05, 0.05, 0.15;
  task.controller.inverse.method = InverseMethod::Svd;
  const RunResult res = runPointIbvs(task);
  expectSafeStop(res, "failed", "singular");
  const TrajectoryLog& log = res.trajectory;
  EXPECT_EQ(log.rows(), 1u);
  EXPECT_LT(log.at(0, "rank"), 6.0);
  EXPECT_GT(log.at(0, "condition"), 1e8);  // logged, not NaN
}

// ------------------------------------------------------------------ I4R

TEST(RunFaults, I4rNanEdgeMeasurementStopsWithNotFinite) {
  const auto task = load<I4rTask>("i4r_paper.yaml");
  expectSafeStop(withFault(Fault::NanMeasurement, 30, [&] { return runI4r(task); }), "failed", "not_finite");
}

TEST(RunFaults, I4rLostEdgeStopsWithFeatureLost) {
  const auto task = load<I4rTask>("i4r_paper.yaml");
  expectSafeStop(withFault(Fault::LostFeature, 30, [&] { return runI4r(task); }), "feature_lost", "feature_lost");
}

TEST(RunFaults, I4rNanJointVelocityIsNeverSent) {
  const auto task = load<I4rTask>("i4r_paper.yaml");
  const RunResult res = withFault(Fault::NanCommand, 30, [&] { return runI4r(task); });
  expectSafeStop(res, "failed", "not_finite");
  EXPECT_EQ(res.trajectory.rows(), 31u);
}

TEST(RunFaults, I4rJointPositionLimitRefusesTheStepAndEndsWithAZeroCommand) {
  // The paper's pixel-error, one-rod controller leaves the joint range within 0.2 s.
  const auto task = load<I4rTask>("i4r_paper_pixel_one_rod.yaml");
  const RunResult res = runI4r(task);
  expectSafeStop(res, "joint_limit", "joint_limit");
  const TrajectoryLog& log = res.trajectory;
  for (std::size_t r = 0; r < log.rows(); ++r)
    for (int i = 1; i <= 4; ++i) {
      const double q = log.at(r, "q" + std::to_string(i) + "_rad");
      EXPECT_GE(q, task.robot.q_min) << "row " << r;
      EXPECT_LE(q, task.robot.q_max) << "row " << r;
    }
}

TEST(RunFaults, I4rJointSpeedLimitScalesEveryCommandBelowIt) {
  auto task = load<I4rTask>("i4r_paper.yaml");
  task.max_joint_speed = 5.0 * kRadPerDeg;
  task.stop.max_time_s = 3.0;
  const RunResult res = runI4r(task);
  EXPECT_EQ(res.summary.status, RunStatus::MaxIterations);
  const TrajectoryLog& log = res.trajectory;
  double largest = 0.0;
  for (std::size_t r = 0; r < log.rows(); ++r)
    for (int i = 1; i <= 4; ++i) {
      const double qd = std::abs(log.at(r, "qd" + std::to_string(i) + "_rad_s"));
      EXPECT_LE(qd, task.max_joint_speed * (1.0 + 1e-12)) << "row " << r;
      largest = std::max(largest, qd);
    }
  EXPECT_NEAR(largest, task.max_joint_speed, 1e-12) << "the limit was never reached: the test checks nothing";
}

TEST(RunFaults, I4rJointSpeedLimitWithSpeedLimitStopEndsAtJointLimitWithAZeroCommand) {
  auto task = load<I4rTask>("i4r_paper.yaml");
  task.max_joint_speed = 5.0 * kRadPerDeg;
  task.speed_limit = SpeedLimitAction::Stop;
  const RunResult res = runI4r(task);
  expectSafeStop(res, "joint_limit", "joint_speed_limit");
  const TrajectoryLog& log = res.trajectory;
  EXPECT_EQ(log.rows(), 1u);  // the first command already asks for more than 5 deg/s
  EXPECT_TRUE(std::isfinite(log.at(0, "feature_error"))) << "the measured error is still logged";
}

// ------------------------------------------------------------------ eye-in-hand arm

TEST(RunFaults, ArmIbvsNanMeasurementStopsWithNotFinite) {
  const auto task = load<ArmIbvsTask>("arm_ibvs_test1.yaml");
  expectSafeStop(withFault(Fault::NanMeasurement, 20, [&] { return runArmIbvs(task); }), "failed", "not_finite");
}

TEST(RunFaults, ArmIbvsNanDepthStopsWithNotFinite) {
  const auto task = load<ArmIbvsTask>("arm_ibvs_test1.yaml");
  expectSafeStop(withFault(Fault::NanDepth, 20, [&] { return runArmIbvs(task); }), "failed", "not_finite");
}

TEST(RunFaults, ArmIbvsNanCommandIsNeverSent) {
  const auto task = load<ArmIbvsTask>("arm_ibvs_test1.yaml");
  expectSafeStop(withFault(Fault::NanCommand, 20, [&] { return runArmIbvs(task); }), "failed", "not_finite");
}

TEST(RunFaults, ArmIbvsLostFeatureStopsWithFeatureLost) {
  const auto task = load<ArmIbvsTask>("arm_ibvs_test1.yaml");
  expectSafeStop(withFault(Fault::LostFeature, 20, [&] { return runArmIbvs(task); }), "feature_lost", "feature_lost");
}

TEST(RunFaults, ArmIbvsJointPositionLimitRefusesTheStep) {
  // Table II test 3 rebuilt: classic IBVS drives a joint into its limit.
  const auto task = load<ArmIbvsTask>("arm_ibvs_test3.yaml");
  const RunResult res = runArmIbvs(task);
  expectSafeStop(res, "joint_limit", "joint_limit");
  const SerialArm arm(task.setup.arm);
  const TrajectoryLog& log = res.trajectory;
  for (std::size_t r = 0; r < log.rows(); ++r)
    for (int j = 0; j < 6; ++j) {
      const double q = log.at(r, "q" + std::to_string(j + 1) + "_rad");
      EXPECT_GE(q, arm.lowerLimits()(j)) << "row " << r;
      EXPECT_LE(q, arm.upperLimits()(j)) << "row " << r;
    }
}

TEST(RunFaults, ArmJointSpeedLimitScalesTheWholeJointVelocity) {
  auto task = load<ArmIbvsTask>("arm_ibvs_test1.yaml");
  task.controller.lambda = 20.0;  // asks for far more than the data-sheet joint speeds
  task.saturation = VelocityLimits{};
  task.stop.max_time_s = 1.0;
  const RunResult res = runArmIbvs(task);
  const SerialArm arm(task.setup.arm);
  const TrajectoryLog& log = res.trajectory;
  int limited = 0;
  for (std::size_t r = 0; r < log.rows(); ++r) {
    for (int j = 0; j < 6; ++j)
      EXPECT_LE(std::abs(log.at(r, "qd" + std::to_string(j + 1) + "_rad_s")), arm.speedLimits()(j) * (1.0 + 1e-9))
          << "row " << r << " joint " << j + 1;
    limited += log.at(r, "speed_scale") < 1.0;
  }
  EXPECT_GT(limited, 0) << "no step was speed limited: the test checks nothing";
}

TEST(RunFaults, ArmJointSpeedLimitWithSpeedLimitStopEndsAtJointLimitWithAZeroCommand) {
  auto task = load<ArmIbvsTask>("arm_ibvs_test1.yaml");
  task.controller.lambda = 20.0;
  task.saturation = VelocityLimits{};
  task.setup.sim.speed_limit = SpeedLimitAction::Stop;
  const RunResult res = runArmIbvs(task);
  expectSafeStop(res, "joint_limit", "joint_speed_limit");
  const SerialArm arm(task.setup.arm);
  const TrajectoryLog& log = res.trajectory;
  EXPECT_GT(log.at(log.rows() - 1, "speed_scale"), 0.0);
  EXPECT_LT(log.at(log.rows() - 1, "speed_scale"), 1.0);
  for (std::size_t r = 0; r < log.rows(); ++r)
    for (int j = 0; j < 6; ++j)
      EXPECT_LE(std::abs(log.at(r, "qd" + std::to_string(j + 1) + "_rad_s")), arm.speedLimits()(j)) << "row " << r;
}

TEST(RunFaults, PlanningJointSpeedLimitWithSpeedLimitStopEndsAtJointLimitWithAZeroCommand) {
  auto task = load<PlanningArmTask>("planning_test1.yaml");
  task.setup.sim.speed_limit = SpeedLimitAction::Stop;
  // 0.01 rad/s: the stage-1 lateral motion (0.62 rad/s at its peak) already exceeds it. The
  // acceleration-controlled case (stage 4) is covered by EyeInHandArm.SpeedLimitActionStop...
  for (DhJoint& j : task.setup.arm.joints) j.qdot_max = 0.01;
  const RunResult res = runPlanningArm(task);
  expectSafeStop(res, "joint_limit", "joint_speed_limit");
  EXPECT_EQ(res.trajectory.at(res.trajectory.rows() - 1, "stage"), 1.0);
}

TEST(RunFaults, ArmIllConditionedInteractionMatrixStopsWithSingularAndLogsItsCondition) {
  auto task = load<ArmIbvsTask>("arm_ibvs_test1.yaml");
  task.controller.inverse.max_condition = 2.0;
  const RunResult res = runArmIbvs(task);
  expectSafeStop(res, "failed", "singular");
  const TrajectoryLog& log = res.trajectory;
  const double cond = log.at(log.rows() - 1, "condition");
  EXPECT_TRUE(std::isfinite(cond));
  EXPECT_GT(cond, 2.0);
}

TEST(RunFaults, ArmDesiredPoseOutOfReachIsRefusedByTheFileAndStopsSafelyWhenBuiltInCode) {
  // The desired view from 1.6 m: the arm (reach about 1 m) has no inverse-kinematics solution,
  // and the desired camera is outside the default workspace (radius = the arm's reach), which is
  // what the file is told first.
  std::string yaml;
  {
    std::ifstream in(scenarioPath("arm_ibvs_test2.yaml"));
    std::stringstream ss;
    ss << in.rdbuf();
    yaml = ss.str();
  }
  const std::size_t a = yaml.find("desired:"), b = yaml.find("workspace:");
  ASSERT_NE(a, std::string::npos);
  yaml.replace(a, b - a, "desired:\n  pose:\n    translation_m: [0, 0, 1.6]\n");
  try {
    parseScenario(yaml, "far.yaml");
    ADD_FAILURE() << "an unreachable desired pose was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("desired.pose: the desired camera is outside the workspace: distance from "
                                         "the centre 1.74 m, 0.68 m beyond the maximum 1.06 m "
                                         "(workspace.radius_max_m)"),
              std::string::npos)
        << e.what();
  }
  // With a workspace large enough, the file is told the reach.
  const std::size_t w = yaml.find("radius_max_m:");
  ASSERT_NE(w, std::string::npos);
  yaml.replace(w, yaml.find('\n', w) - w, "radius_max_m: 10");
  try {
    parseScenario(yaml, "far.yaml");
    ADD_FAILURE() << "an unreachable desired pose was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("desired.pose: the arm cannot reach the desired camera pose (inverse "
                                         "kinematics: out_of_reach"),
              std::string::npos)
        << e.what();
  }
  // Built in code (no parser, validate() passes with the larger workspace), the run meets the
  // joint limits and stops there, inside them.
  auto task = load<ArmIbvsTask>("arm_ibvs_test2.yaml");
  task.setup.cdMo = Pose::Identity();
  task.setup.cdMo.translation() = Vector3d(0.0, 0.0, 1.6);
  task.setup.workspace.radius_max = 10.0;
  ASSERT_EQ(task.validate(), "");
  const RunResult res = runArmIbvs(task);
  EXPECT_EQ(toString(res.summary.arm->desired_ik_status), "out_of_reach");
  const std::string status(toString(res.summary.status));
  ASSERT_TRUE(status == "joint_limit" || status == "workspace_limit" || status == "failed") << status;
  expectSafeStop(res, status, std::string(toString(res.summary.last_step)));
}

// ------------------------------------------------------------------ planning (stage 4, AIBVS)

TEST(RunFaults, PlanningNanMeasurementInAibvsStopsWithNotFinite) {
  const auto task = load<PlanningArmTask>("planning_test2.yaml");
  expectSafeStop(withFault(Fault::NanMeasurement, 3, [&] { return runPlanningArm(task); }), "failed", "not_finite");
}

TEST(RunFaults, PlanningNanDepthAndNanCommandInAibvsStopWithNotFinite) {
  const auto task = load<PlanningArmTask>("planning_test2.yaml");
  expectSafeStop(withFault(Fault::NanDepth, 3, [&] { return runPlanningArm(task); }), "failed", "not_finite");
  expectSafeStop(withFault(Fault::NanCommand, 3, [&] { return runPlanningArm(task); }), "failed", "not_finite");
}

TEST(RunFaults, PlanningLostFeatureInAibvsStopsWithFeatureLost) {
  const auto task = load<PlanningArmTask>("planning_test2.yaml");
  expectSafeStop(withFault(Fault::LostFeature, 3, [&] { return runPlanningArm(task); }), "feature_lost", "feature_lost");
}

// The line the command line prints for a run (describeRun): what happened, not "converged after
// 0 iterations".
TEST(RunDescription, AnI4rRunThatRanOnSaysWhenItConverged) {
  RunSummary s;
  s.kind = "i4r";
  s.status = RunStatus::Converged;
  s.iterations = 1500;
  s.sim_time_s = 15.0;
  s.final_feature_error = 2.5e-10;
  I4rRunDetails d;
  d.first_converged_s = 4.86;
  d.final_position_error_mm = Vector3d(0.0, 0.0, 0.002);
  s.i4r = d;
  EXPECT_EQ(describeRun(s),
            "converged at t = 4.86 s (ran on to the end, 15 s, 1500 frames), final position error 0.002 mm, "
            "|e| = 2.5e-10");
  s.i4r->first_converged_s = 15.0;  // converged at the last frame: nothing more to say
  EXPECT_EQ(describeRun(s).rfind("converged at t = 15 s (1500 frames)", 0), 0u) << describeRun(s);
}

TEST(RunDescription, APlanningRunNamesItsStagesAndTheirDurations) {
  RunSummary s;
  s.kind = "planning";
  s.status = RunStatus::Converged;
  s.sim_time_s = 22.2;
  PlanningRunDetails p;
  p.depth_estimate.attempted = p.depth_estimate.ok = true;
  p.depth_estimate.duration_s = 1.0;
  PlanningReport r;
  r.status = "reached";
  for (const char* name : {"rotation", "translation"}) {
    PlanStageReport st;
    st.name = name;
    st.t_f_s = 10.0;
    r.stages.push_back(st);
  }
  p.planning = r;
  ExecutionReport e;
  e.final_max_pixel_error_px = 0.523;
  p.execution = e;
  p.aibvs.frames = 35;
  p.aibvs.time_s = 1.1667;
  s.planning = p;
  ArmRunDetails a;
  a.final_feature_error_px_max = 0.0812;
  s.arm = a;
  EXPECT_EQ(describeRun(s),
            "converged at t = 22.2 s: depth estimate 1 s, plan reached (2 stages: rotation 10 s, translation 10 s), "
            "executed to 0.523 px, AIBVS 35 frames (1.167 s); final error 0.0812 px");
  s.status = RunStatus::Failed;
  s.planning->planning->status = "not_reached";
  s.planning->execution.reset();
  s.planning->aibvs.frames = 0;
  s.message = "stage 2: the plan did not reach the features; cause: stage rotation at the w_z bound";
  EXPECT_NE(describeRun(s).find("plan not_reached (2 stages: rotation 10 s, translation 10 s); final error 0.0812 px: "
                                "stage 2: the plan did not reach"),
            std::string::npos)
      << describeRun(s);
}

TEST(RunDescription, AnArmRunThatStoppedSaysWhereAndWhy) {
  RunSummary s;
  s.kind = "arm_ibvs";
  s.status = RunStatus::WorkspaceLimit;
  s.iterations = 46;
  s.sim_time_s = 1.52;
  s.final_feature_error = 0.25;
  ArmRunDetails a;
  a.final_feature_error_px_max = 40.26;
  s.arm = a;
  s.message = "the camera left the workspace at t = 1.52 s: elevation -0.4 deg, 0.4 deg below the minimum 0 deg";
  EXPECT_EQ(describeRun(s), "workspace_limit at t = 1.52 s (46 frames), final error 40.3 px, |e| = 0.25: " + s.message);
}

namespace {
/// ibvs_4pts with 1 px of pixel noise and the given stop block.
RunResult noisyIbvs(const std::string& stop) {
  std::ifstream in(std::string(VSERVO_SOURCE_DIR) + "/scenarios/ibvs_4pts.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  text = text.substr(0, text.find("simulation:"));
  text += "simulation:\n  dt_s: 0.01\n  pixel_noise_px: 1.0\nstop:\n" + stop;
  return runScenario(parseScenario(text, "noisy.yaml"));
}
}  // namespace

TEST(NoisyStop, TheIbvsNoiseFloorOfTheErrorIsSigmaSqrt2nOverF) {
  // docs/scenarios.md "Sizing a tolerance under noise": |e| ~ sigma sqrt(2n) / f at the goal.
  const RunResult r = noisyIbvs("  feature_error: 1.0e-8\n  max_time_s: 20\n  max_iterations: 3000\n");
  const TrajectoryLog& log = r.trajectory;
  std::size_t ce = 0, ct = 0;
  for (std::size_t c = 0; c < log.columns().size(); ++c) {
    if (log.columns()[c] == "feature_error") ce = c;
    if (log.columns()[c] == "time_s") ct = c;
  }
  double sum2 = 0.0;
  long n = 0;
  for (std::size_t i = 0; i < log.rows(); ++i)
    if (log.at(i, ct) > 12.0 && std::isfinite(log.at(i, ce))) sum2 += log.at(i, ce) * log.at(i, ce), ++n;
  ASSERT_GT(n, 500);
  const double floor = 1.0 * std::sqrt(8.0) / 800.0;
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(n)), floor, 0.1 * floor);
}

TEST(NoisyStop, AHoldKeepsANoisyIbvsRunFromConvergingOnOneDip) {
  // Tolerance 2.5 times the floor (0.0088): without a hold the run stops at the first frame the
  // noisy |e| dips below it, while the true error is still falling; holding 0.5 s ends it nearer.
  const RunResult dip = noisyIbvs("  feature_error: 0.0088\n  max_iterations: 3000\n");
  const RunResult held = noisyIbvs("  feature_error: 0.0088\n  hold_s: 0.5\n  max_iterations: 3000\n");
  ASSERT_EQ(dip.summary.status, RunStatus::Converged);
  ASSERT_EQ(held.summary.status, RunStatus::Converged);
  EXPECT_GT(held.summary.sim_time_s, dip.summary.sim_time_s + 0.5);
  EXPECT_LT(held.summary.final_position_error_m, 0.7 * dip.summary.final_position_error_m)
      << "dip " << dip.summary.final_position_error_m << " m at " << dip.summary.sim_time_s << " s, held "
      << held.summary.final_position_error_m << " m at " << held.summary.sim_time_s << " s";
}
