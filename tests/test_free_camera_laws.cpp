// controller.type pbvs and 2.5d on the free camera (kind ibvs, docs/tasks.md "Scenario fields"):
// the fields reach the task, each law runs in the loop from what a real system sees, and each
// does what its law promises (PBVS c*Mc: a straight camera path; cMo: a straight image path of
// the target's origin; 2 1/2 D: a straight image path of its reference point).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "vservo/geometry/camera.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

namespace {

// A general start (turned 40 deg about the optical axis, tilted, off-centre), a centred goal.
std::string scenarioWith(const std::string& controller) {
  return R"(kind: ibvs
name: t
camera: {fx_px: 800, fy_px: 800, u0_px: 320, v0_px: 240, width_px: 640, height_px: 480}
target:
  points_m:
    - [-0.1, -0.1, 0.0]
    - [ 0.1, -0.1, 0.0]
    - [ 0.1,  0.1, 0.0]
    - [-0.1,  0.1, 0.0]
initial_pose:
  translation_m: [0.08, -0.05, 1.0]
  rpy_deg: [10, -10, 40]
desired_pose:
  translation_m: [0.0, 0.0, 0.6]
controller:
)" + controller + R"(simulation:
  dt_s: 0.01
stop:
  feature_error: 1.0e-8
  max_iterations: 3000
)";
}

PointIbvsTask taskOf(const std::string& controller) {
  return std::get<PointIbvsTask>(parseScenario(scenarioWith(controller), "t.yaml").task);
}

/// Largest distance of a path's points from the chord of its ends, over the chord's length.
double straightness(const std::vector<Vector3d>& path) {
  const Vector3d a = path.front(), b = path.back(), d = (b - a).normalized();
  double worst = 0.0;
  for (const Vector3d& p : path) worst = std::max(worst, ((p - a) - (p - a).dot(d) * d).norm());
  return worst / (b - a).norm();
}

std::vector<Vector3d> cameraPath(const TrajectoryLog& log) {
  std::vector<Vector3d> out;
  const std::size_t x = log.columnIndex("cam_x_m");
  for (std::size_t r = 0; r < log.rows(); ++r) out.emplace_back(log.at(r, x), log.at(r, x + 1), log.at(r, x + 2));
  return out;
}

/// The image path (normalised x, y; z = 0) of the target's origin, the square's centre, projected
/// from the logged camera pose.
std::vector<Vector3d> originImagePath(const TrajectoryLog& log) {
  std::vector<Vector3d> out;
  const std::size_t x = log.columnIndex("cam_x_m"), r0 = log.columnIndex("cam_rx_rad");
  for (std::size_t r = 0; r < log.rows(); ++r) {
    Pose oMc = Pose::Identity();
    oMc.linear() = expSO3(Vector3d(log.at(r, r0), log.at(r, r0 + 1), log.at(r, r0 + 2)));
    oMc.translation() = Vector3d(log.at(r, x), log.at(r, x + 1), log.at(r, x + 2));
    const Vector3d cP = oMc.inverse().translation();  // the origin in the camera frame
    out.emplace_back(cP.x() / cP.z(), cP.y() / cP.z(), 0.0);
  }
  return out;
}

std::vector<Vector3d> pointImagePath(const TrajectoryLog& log, int point) {
  std::vector<Vector3d> out;
  const std::size_t x = log.columnIndex("x" + std::to_string(point));
  for (std::size_t r = 0; r < log.rows(); ++r) out.emplace_back(log.at(r, x), log.at(r, x + 1), 0.0);
  return out;
}

}  // namespace

TEST(FreeCameraLaws, PbvsFieldsReachTheTask) {
  const PointIbvsTask t = taskOf("  type: pbvs\n  error: cMo\n  interaction: mean\n  gain: {lambda_0: 4, lambda_inf: 0.4, slope_0: 30}\n"
                                 "  inverse: {method: svd}\n  saturation: {linear_m_s: 0.5}\n");
  EXPECT_EQ(t.law, FreeCameraLaw::Pbvs);
  EXPECT_EQ(t.pbvs.error, PbvsError::CMo);
  EXPECT_EQ(t.pbvs.interaction, InteractionAt::Mean);
  EXPECT_EQ(t.pbvs.gain.lambda_0, 4.0);
  EXPECT_EQ(t.pbvs.gain.lambda_inf, 0.4);
  EXPECT_EQ(t.pbvs.gain.slope_0, 30.0);
  EXPECT_EQ(t.pbvs.inverse.method, InverseMethod::Svd);
  EXPECT_EQ(t.saturation.linear, 0.5);
  EXPECT_EQ(t.largestGain(), 4.0);
  const PointIbvsTask d = taskOf("  type: pbvs\n  lambda: 2\n");
  EXPECT_EQ(d.pbvs.error, PbvsError::CdMc);  // the default
  EXPECT_TRUE(d.pbvs.gain.isConstant());
  EXPECT_EQ(d.pbvs.gain.lambda_0, 2.0);
}

TEST(FreeCameraLaws, TwoHalfDFieldsReachTheTask) {
  const PointIbvsTask t = taskOf("  type: 2.5d\n  rotation: pose\n  reference_point: 3\n  lambda: 1.5\n");
  EXPECT_EQ(t.law, FreeCameraLaw::TwoHalfD);
  EXPECT_EQ(t.two_half_d_source, TwoHalfDSource::Pose);
  EXPECT_EQ(t.reference_point, 2);
  EXPECT_EQ(t.two_half_d.gain.lambda_0, 1.5);
  const PointIbvsTask d = taskOf("  type: 2.5d\n  lambda: 1.5\n");
  EXPECT_EQ(d.two_half_d_source, TwoHalfDSource::Homography);  // the default
  EXPECT_EQ(d.reference_point, 0);
}

TEST(FreeCameraLaws, IbvsTakesTheAdaptiveGainBlock) {
  const PointIbvsTask t = taskOf("  gain: {lambda_0: 4, lambda_inf: 0.4, slope_0: 30}\n  interaction: desired\n");
  EXPECT_EQ(t.law, FreeCameraLaw::Ibvs);
  ASSERT_TRUE(t.controller.adaptive.has_value());
  EXPECT_EQ(t.controller.adaptive->lambda_inf, 0.4);
  EXPECT_EQ(t.controller.interaction, InteractionAt::Desired);
  const RunResult r = runPointIbvs(t);
  EXPECT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  // The adaptive gain (4 at the goal) converges in fewer steps than the constant 0.4.
  const RunResult slow = runPointIbvs(taskOf("  lambda: 0.4\n  interaction: desired\n"));
  EXPECT_LT(r.summary.iterations, slow.summary.iterations / 2);
}

TEST(FreeCameraLaws, PbvsCdMcConvergesOnAStraightCameraPath) {
  const RunResult r = runPointIbvs(taskOf("  type: pbvs\n  error: cdMc\n  lambda: 1.0\n"));
  ASSERT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  ASSERT_TRUE(r.summary.ibvs.has_value());
  EXPECT_EQ(r.summary.ibvs->controller, "pbvs");
  EXPECT_LT(r.summary.ibvs->law_error, 1e-8);
  EXPECT_LT(r.summary.final_position_error_m, 1e-7);
  EXPECT_LT(r.summary.final_rotation_error_deg, 1e-5);
  // 10 ms steps: straight to the discretisation; the target's image path bends.
  EXPECT_LT(straightness(cameraPath(r.trajectory)), 2e-3);
  EXPECT_GT(straightness(originImagePath(r.trajectory)), 1e-2);
}

TEST(FreeCameraLaws, PbvsCMoConvergesWithTheTargetOnAStraightImagePath) {
  const RunResult r = runPointIbvs(taskOf("  type: pbvs\n  error: cMo\n  lambda: 1.0\n"));
  ASSERT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  EXPECT_LT(r.summary.final_position_error_m, 1e-7);
  // The target's origin moves on a straight line in the camera frame, so its image too.
  EXPECT_LT(straightness(originImagePath(r.trajectory)), 2e-3);
  EXPECT_GT(straightness(cameraPath(r.trajectory)), 1e-2);
}

TEST(FreeCameraLaws, TwoHalfDFromTheHomographyAndFromThePoseConvergeOnTheSamePath) {
  const RunResult h = runPointIbvs(taskOf("  type: 2.5d\n  rotation: homography\n  lambda: 1.0\n"));
  const RunResult p = runPointIbvs(taskOf("  type: 2.5d\n  rotation: pose\n  lambda: 1.0\n"));
  ASSERT_EQ(h.summary.status, RunStatus::Converged) << h.summary.message;
  ASSERT_EQ(p.summary.status, RunStatus::Converged) << p.summary.message;
  EXPECT_EQ(h.summary.iterations, p.summary.iterations);
  EXPECT_LT(h.summary.final_position_error_m, 1e-7);
  // Exact measurements and the exact Z*: the homography gives the pose's c*Rc and depth ratio.
  const std::size_t x = h.trajectory.columnIndex("cam_x_m");
  double worst = 0.0;
  for (std::size_t r = 0; r < h.trajectory.rows(); ++r)
    worst = std::max(worst, std::abs(h.trajectory.at(r, x) - p.trajectory.at(r, x)));
  EXPECT_LT(worst, 1e-7);
  // The reference point (1) on a straight image line.
  EXPECT_LT(straightness(pointImagePath(h.trajectory, 1)), 2e-3);
  EXPECT_GT(straightness(pointImagePath(h.trajectory, 3)), 1e-2);
}

TEST(FreeCameraLaws, TheReferencePointIsTheOneOnAStraightImageLine) {
  const RunResult r = runPointIbvs(taskOf("  type: 2.5d\n  reference_point: 3\n  lambda: 1.0\n"));
  ASSERT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  EXPECT_LT(straightness(pointImagePath(r.trajectory, 3)), 2e-3);
  EXPECT_GT(straightness(pointImagePath(r.trajectory, 1)), 1e-2);
}

TEST(FreeCameraLaws, TaskFieldsReachTheTask) {
  const PointIbvsTask t = taskOf(
      "  type: task\n  lambda: 1.0\n  interaction: mean\n  features:\n"
      "    - {feature: point, point: 2}\n    - {feature: line, points: [1, 4]}\n"
      "    - {feature: translation, of: cMo}\n    - {feature: theta_u, of: cRcd}\n    - {feature: log_depth, point: 3}\n");
  EXPECT_EQ(t.law, FreeCameraLaw::Task);
  EXPECT_EQ(t.task.interaction, InteractionAt::Mean);
  ASSERT_EQ(t.task_features.size(), 5u);
  EXPECT_EQ(t.task_features[0].kind, TaskFeatureKind::Point);
  EXPECT_EQ(t.task_features[0].point, 1);
  EXPECT_EQ(t.task_features[1].kind, TaskFeatureKind::Line);
  EXPECT_EQ(t.task_features[1].point, 0);
  EXPECT_EQ(t.task_features[1].point2, 3);
  EXPECT_EQ(t.task_features[2].kind, TaskFeatureKind::TranslationCMo);
  EXPECT_EQ(t.task_features[3].kind, TaskFeatureKind::ThetaUCRcd);
  EXPECT_EQ(t.task_features[4].kind, TaskFeatureKind::LogDepth);
  EXPECT_EQ(t.task_features[4].point, 2);
}

TEST(FreeCameraLaws, TaskOfTheFourPointsRunsAsClassicIbvs) {
  for (const char* interaction : {"current", "desired", "mean"}) {
    const std::string ia = std::string("  interaction: ") + interaction + "\n";
    const RunResult ibvs = runPointIbvs(taskOf("  type: ibvs\n  lambda: 1.0\n" + ia));
    const RunResult task = runPointIbvs(taskOf("  type: task\n  lambda: 1.0\n" + ia +
                                               "  features:\n    - {feature: point, point: 1}\n"
                                               "    - {feature: point, point: 2}\n    - {feature: point, point: 3}\n"
                                               "    - {feature: point, point: 4}\n"));
    ASSERT_EQ(ibvs.summary.status, RunStatus::Converged) << interaction;
    ASSERT_EQ(task.summary.status, RunStatus::Converged) << interaction;
    EXPECT_EQ(task.summary.iterations, ibvs.summary.iterations) << interaction;
    ASSERT_EQ(task.trajectory.rows(), ibvs.trajectory.rows());
    double worst = 0.0;
    const std::size_t v0 = ibvs.trajectory.columnIndex("vx_m_s");
    for (std::size_t r = 0; r < ibvs.trajectory.rows(); ++r)
      for (std::size_t j = 0; j < 6; ++j)
        worst = std::max(worst, std::abs(ibvs.trajectory.at(r, v0 + j) - task.trajectory.at(r, v0 + j)));
    EXPECT_LT(worst, 1e-9) << interaction;
  }
}

TEST(FreeCameraLaws, TaskOfTheSquaresFourLinesConverges) {
  const RunResult r = runPointIbvs(taskOf(
      "  type: task\n  lambda: 1.0\n  features:\n    - {feature: line, points: [1, 2]}\n"
      "    - {feature: line, points: [2, 3]}\n    - {feature: line, points: [3, 4]}\n    - {feature: line, points: [4, 1]}\n"));
  ASSERT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  EXPECT_LT(r.summary.final_position_error_m, 1e-6);
  EXPECT_LT(r.summary.final_rotation_error_deg, 1e-4);
}

TEST(FreeCameraLaws, MixedTaskOfPointsALineADepthAndARotationConverges) {
  const RunResult r = runPointIbvs(taskOf(
      "  type: task\n  lambda: 1.0\n  mu: 4\n  features:\n    - {feature: point, point: 1}\n"
      "    - {feature: point, point: 3}\n    - {feature: line, points: [1, 2]}\n    - {feature: log_depth, point: 1}\n"
      "    - {feature: theta_u, of: cdRc}\n"));
  ASSERT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  EXPECT_LT(r.summary.final_position_error_m, 1e-6);
  // mu: the continuous gain's first command is zero.
  const std::size_t v0 = r.trajectory.columnIndex("vx_m_s");
  for (std::size_t j = 0; j < 6; ++j) EXPECT_EQ(r.trajectory.at(0, v0 + j), 0.0);
  EXPECT_GT(std::abs(r.trajectory.at(5, v0 + 2)) + std::abs(r.trajectory.at(5, v0 + 5)), 0.0);
}

TEST(FreeCameraLaws, TaskWithTranslationAndThetaUIsPbvs) {
  const RunResult pbvs = runPointIbvs(taskOf("  type: pbvs\n  error: cMo\n  lambda: 1.0\n"));
  const RunResult task = runPointIbvs(taskOf("  type: task\n  lambda: 1.0\n  features:\n"
                                             "    - {feature: translation, of: cMo}\n    - {feature: theta_u, of: cdRc}\n"));
  ASSERT_EQ(pbvs.summary.status, RunStatus::Converged);
  ASSERT_EQ(task.summary.status, RunStatus::Converged);
  EXPECT_EQ(task.summary.iterations, pbvs.summary.iterations);
  const std::size_t x = pbvs.trajectory.columnIndex("cam_x_m");
  EXPECT_NEAR(task.trajectory.at(100, x), pbvs.trajectory.at(100, x), 1e-12);
}

TEST(ArmLaws, PbvsAnd2HalfDConvergeOnTheArmFromItsReportedPoseAndItsCorners) {
  std::ifstream in(std::string(VSERVO_SOURCE_DIR) + "/examples/scenarios/my_arm_task.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string base = ss.str();
  const std::string from = "controller:\n  lambda: 0.5\n";
  ASSERT_NE(base.find(from), std::string::npos);
  for (const std::string ctl : {"  type: pbvs\n  error: cdMc\n  lambda: 0.5\n", "  type: pbvs\n  error: cMo\n  lambda: 0.5\n",
                                "  type: 2.5d\n  lambda: 0.5\n", "  type: 2.5d\n  rotation: pose\n  reference_point: 2\n  lambda: 0.5\n",
                                "  type: pbvs\n  gain: {lambda_0: 2, lambda_inf: 0.5, slope_0: 5}\n  mu: 4\n"}) {
    std::string text = base;
    text.replace(text.find(from), from.size(), "controller:\n" + ctl);
    const Scenario sc = parseScenario(text, "arm.yaml");
    const ArmIbvsTask& t = std::get<ArmIbvsTask>(sc.task);
    EXPECT_NE(t.type, ArmControllerType::Ibvs) << ctl;
    const RunResult r = runScenario(sc);
    EXPECT_EQ(r.summary.status, RunStatus::Converged) << ctl << r.summary.message;
    EXPECT_LT(r.summary.final_position_error_m, 2e-3) << ctl;
  }
}
