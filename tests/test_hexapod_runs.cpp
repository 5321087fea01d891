// The hexapod experiments (experiments/hexapod.hpp): the shipped scenarios' claims, the hidden
// robot's singularity search and its wrong assembly mode, and the leg-observation law against the
// joint-space baseline under platform calibration errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <cmath>
#include <random>

#include "vservo/experiments/hexapod.hpp"
#include "vservo/experiments/scenario.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/core/units.hpp"

namespace vservo {
namespace {

const std::filesystem::path kScenarios = std::filesystem::path(VSERVO_SOURCE_DIR) / "scenarios";

HexapodTask loadHexapod(const std::string& stem) {
  const Scenario sc = loadScenario(kScenarios / (stem + ".yaml"));
  return std::get<HexapodTask>(sc.task);
}

TEST(HexapodRuns, ShippedNoiseFreeScenariosConvergeToTheGoalPose) {
  for (const char* stem : {"hexapod_translation", "hexapod_rotation30", "hexapod_rotation30_edges"}) {
    const RunResult r = runHexapod(loadHexapod(stem));
    EXPECT_EQ(r.summary.status, RunStatus::Converged) << stem << " " << r.summary.message;
    EXPECT_LT(r.summary.final_position_error_m, 1e-6) << stem;
    EXPECT_LT(r.summary.final_rotation_error_deg, 1e-5) << stem;
    EXPECT_FALSE(r.summary.hexapod->wrong_pose_detected);
    EXPECT_LT(r.summary.hexapod->final_leg_length_error_mm, 1e-3);
    EXPECT_GT(r.summary.hexapod->min_sigma, 0.01) << stem;
  }
}

TEST(HexapodRuns, APathNearAHiddenRobotSingularityStopsWithStatusSingularAndTheSameTaskWithSixLegsConverges) {
  HexapodTask t = loadHexapod("hexapod_three_legs_singular");
  const RunResult r = runHexapod(t);
  EXPECT_EQ(r.summary.status, RunStatus::Failed);
  EXPECT_EQ(r.summary.last_step, StepStatus::Singular);
  EXPECT_NE(r.summary.message.find("near a singularity of the hidden robot of the observed legs (1, 3, 5)"),
            std::string::npos)
      << r.summary.message;
  t.controller.legs.fill(true);
  const RunResult six = runHexapod(t);
  EXPECT_EQ(six.summary.status, RunStatus::Converged) << six.summary.message;
  EXPECT_GT(six.summary.hexapod->min_sigma, 0.05);
}

TEST(HexapodRuns, LegErrorsVanishAtAWrongPoseOfTheThreeLegHiddenRobotAndTheActuatorsReveal) {
  HexapodTask t = loadHexapod("hexapod_three_legs_wrong_mode");
  const RunResult r = runHexapod(t);
  ASSERT_EQ(r.summary.status, RunStatus::Converged);
  EXPECT_LT(r.summary.final_feature_error, 1e-9);      // the image error vanished...
  EXPECT_GT(r.summary.final_rotation_error_deg, 20.0);  // ...at a pose far from the goal
  EXPECT_TRUE(r.summary.hexapod->wrong_pose_detected);
  EXPECT_GT(r.summary.hexapod->final_leg_length_error_mm, 100.0);
  EXPECT_NE(r.summary.message.find("another assembly mode of the hidden robot"), std::string::npos);
  // All six legs observed from the same start: no second mode, the goal is reached.
  t.controller.legs.fill(true);
  const RunResult six = runHexapod(t);
  EXPECT_EQ(six.summary.status, RunStatus::Converged);
  EXPECT_LT(six.summary.final_rotation_error_deg, 1e-5);
  EXPECT_FALSE(six.summary.hexapod->wrong_pose_detected);
}

TEST(HexapodRuns, SingularitySearchFindsSingularitiesForEveryThreeLegChoiceAndNoneWithSixLegs) {
  HiddenRobotSearchSettings s;
  s.samples = 400;
  const std::vector<HiddenRobotSearchResult> found = searchHiddenRobotSingularities(loadHexapod("hexapod_translation"), s);
  ASSERT_EQ(found.size(), 42u);  // 20 + 15 + 6 + 1 choices
  int three = 0;
  for (const HiddenRobotSearchResult& r : found) {
    int n = 0;
    for (bool b : r.legs) n += b;
    EXPECT_LE(r.min_sigma, r.sampled_min_sigma);
    if (n == 3) {
      ++three;
      EXPECT_LT(r.min_sigma, 1e-9) << "a three-leg hidden robot without a singularity in the workspace";
    }
    if (n == 6) EXPECT_GT(r.min_sigma, 0.05);
    if (n == 5) EXPECT_GT(r.min_sigma, 0.005);
  }
  EXPECT_EQ(three, 20);
}

/// The method's claim (Andreff & Martinet 2006): the leg-observation law uses no platform-side
/// parameter, so errors of the platform joints leave its final pose exact, while a joint-space
/// controller servoing to the model's leg lengths at the goal lands off.
TEST(HexapodRuns, PlatformJointErrorsLeaveTheLegLawExactAndMoveTheJointSpaceController) {
  HexapodTask t = loadHexapod("hexapod_rotation30");
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (Vector3d& e : t.calibration_error.platform_points) e = Vector3d(U(rng), U(rng), U(rng)) * 0.002;  // +-2 mm
  const RunResult leg = runHexapod(t);
  EXPECT_EQ(leg.summary.status, RunStatus::Converged);
  EXPECT_LT(leg.summary.final_position_error_m, 1e-6);
  HexapodTask js = t;
  js.control = HexapodControl::JointSpace;
  js.stop.feature_error = 1e-9;  // |q - q*| in m
  const RunResult joint = runHexapod(js);
  EXPECT_EQ(joint.summary.status, RunStatus::Converged);
  EXPECT_GT(joint.summary.final_position_error_m, 5e-4);  // lands off by the model error (mm)
  // Without calibration errors the joint-space controller is exact too (the comparison is fair).
  js.calibration_error = {};
  EXPECT_LT(runHexapod(js).summary.final_position_error_m, 1e-6);
}

/// With the goal taught by an image, e = 0 means the six observed directions are the goal's, which
/// (six legs, one assembly mode) is the goal pose whatever the model: base-joint and camera-pose
/// errors change N and J, hence the path, not where the law ends. The joint-space controller,
/// servoing the model's leg lengths, ends off.
TEST(HexapodRuns, BaseJointAndCameraPoseErrorsLeaveTheTaughtGoalExactForTheLegLawOnly) {
  HexapodTask t = loadHexapod("hexapod_rotation30");
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (Vector3d& e : t.calibration_error.base_points) e = Vector3d(U(rng), U(rng), U(rng)) * 0.002;
  t.calibration_error.camera_pose = poseFromTranslationRotationVector(Vector3d(0.002, -0.001, 0.003),
                                                                      Vector3d(0.3, -0.2, 0.1) * kRadPerDeg);
  const RunResult leg = runHexapod(t);
  EXPECT_EQ(leg.summary.status, RunStatus::Converged);
  EXPECT_LT(leg.summary.final_position_error_m, 1e-6);
  EXPECT_LT(leg.summary.final_rotation_error_deg, 1e-5);
  t.control = HexapodControl::JointSpace;
  t.controller.min_sigma = 0.0;
  const RunResult joint = runHexapod(t);
  EXPECT_EQ(joint.summary.status, RunStatus::Converged);
  EXPECT_GT(joint.summary.final_position_error_m, 5e-4);
}

}  // namespace
}  // namespace vservo

namespace vservo {
namespace {

TEST(HexapodRuns, CameraPlacementRanksEligibleCandidatesByWorkspaceSigmaAndRefusesThoseThatLoseALeg) {
  const std::vector<CameraPlacement> ranked = searchCameraPlacement(loadHexapod("hexapod_rotation30_edges"), 100);
  ASSERT_EQ(ranked.size(), 72u);
  bool seen_ineligible = false;
  double previous = kInf, looking_up = kNaN;
  for (const CameraPlacement& c : ranked) {
    if (!c.every_edge_visible) {
      seen_ineligible = true;
      EXPECT_TRUE(std::isnan(c.min_sigma));
      continue;
    }
    EXPECT_FALSE(seen_ineligible) << "an eligible candidate after an ineligible one";
    EXPECT_LE(c.min_sigma, previous);
    EXPECT_GE(c.min_visible_px, 60.0);
    previous = c.min_sigma;
    if ((c.position_b_m - Vector3d(0.0, 0.0, -0.1)).norm() < 1e-12) looking_up = c.min_sigma;
  }
  EXPECT_TRUE(seen_ineligible);  // the cameras near the platform lose legs
  ASSERT_TRUE(std::isfinite(looking_up));
  EXPECT_GT(ranked.front().min_sigma, 1.3 * looking_up);  // the design beats the first placement
}

}  // namespace
}  // namespace vservo

namespace vservo {
namespace {

TEST(HexapodRuns, BaseJointsCalibratedFromLegImagesReplaceAWrongModelAndTheRunReportsTheirAccuracy) {
  HexapodTask t = loadHexapod("hexapod_rotation30");
  for (Vector3d& e : t.calibration_error.base_points) e = Vector3d(0.005, -0.004, 0.003);
  t.calibration_error.camera_pose = poseFromTranslationRotationVector(Vector3d(0.003, -0.002, 0.004),
                                                                      Vector3d(0.5, -0.3, 0.4) * kRadPerDeg);
  t.calibrate_base_poses = 10;
  const RunResult r = runHexapod(t);
  ASSERT_TRUE(r.summary.hexapod.has_value());
  EXPECT_EQ(r.summary.status, RunStatus::Converged);
  EXPECT_LT(r.summary.hexapod->base_calibration_max_error_mm, 1e-6);  // noise-free: exact
  EXPECT_LT(r.summary.final_position_error_m, 1e-6);
  // With edge noise the calibration is off by millimetres (docs/hexapod.md's table).
  t.edge_noise_max_rad = 0.1 * kRadPerDeg;
  t.stop.feature_error = 0.01;
  t.stop.max_time_s = 5.0;
  const RunResult noisy = runHexapod(t);
  EXPECT_GT(noisy.summary.hexapod->base_calibration_max_error_mm, 0.5);
  EXPECT_LT(noisy.summary.hexapod->base_calibration_max_error_mm, 30.0);
  t.calibrate_base_poses = 1;
  EXPECT_NE(t.validate().find("calibrate_base_poses"), std::string::npos);
}

}  // namespace
}  // namespace vservo
