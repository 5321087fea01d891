// The loops through rendered images with a strong lens distortion (k1 = -0.25): the shipped
// scenarios i4r_paper_images_distorted (shortened) and planning_test2_images_distorted converge;
// every other loop through the same kind of lens.
// Label shipped: not run under the sanitizers (as the shipped-scenario test); the distortion code
// paths they use (renderer, trackers, undistortion) run there in test_distortion.
#include "vservo/experiments/arm.hpp"
#include "vservo/experiments/i4r.hpp"
#include "vservo/experiments/scenario.hpp"
#include "vservo/io/scenario_file.hpp"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

using namespace vservo;

// ---------------------------------------------------------------------------------------------
// The loops through images with k1 = -0.25.

TEST(DistortedImageLoop, I4rWithStrongBarrelDistortionConverges) {
  const Scenario sc = loadScenario(std::string(VSERVO_SOURCE_DIR) + "/scenarios/i4r_paper_images_distorted.yaml");
  I4rTask t = std::get<I4rTask>(sc.task);
  ASSERT_EQ(t.camera.distortion.k1, -0.25);
  t.controller.lambda = 2.0;  // same task, fewer frames for the test
  t.stop.max_time_s = 5.0;
  t.stop.run_full_time = true;
  const RunResult r = runI4r(t);
  EXPECT_EQ(r.summary.last_step, StepStatus::Ok);
  EXPECT_LT(r.summary.final_position_error_m, 1e-3);
  EXPECT_LT(r.summary.final_rotation_error_deg, 1.0);
}

TEST(DistortedImageLoop, PlanningTest2WithStrongBarrelDistortionConvergesWithinOnePixelAndAHalf) {
  const Scenario sc = loadScenario(std::string(VSERVO_SOURCE_DIR) + "/scenarios/planning_test2_images_distorted.yaml");
  const RunResult r = runScenario(sc);
  EXPECT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  ASSERT_TRUE(r.summary.arm);
  for (double e : r.summary.arm->final_pixel_error_px) EXPECT_LT(e, 1.5);
  EXPECT_LT(r.summary.arm->max_corner_extraction_error_px, 1.0);
}

// ---------------------------------------------------------------------------------------------
// Every loop through a lens: the geometric point IBVS of the free camera, the arm's IBVS
// (exact projection and rendered images), the planner's two stages and AIBVS, and the I4R's
// geometric rod edges, each with a strong barrel lens plus tangential terms (the controller's
// model carries the same calibrated lens). The desired features come from the desired pose
// through the lens, so a loop that left the lens out anywhere (a pixel taken as ideal, a
// prediction through a pinhole) would settle at another pose: the final pose error against the
// desired pose is the check.

namespace {

const LensDistortion kStrongLens{-0.25, 0.05, 0.001, -0.001, 0.0};

Scenario withLens(const std::string& name, const LensDistortion& lens) {
  Scenario sc = loadScenario(std::string(VSERVO_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
  std::visit(
      [&](auto& t) {
        if constexpr (requires { t.setup.camera; }) t.setup.camera.distortion = lens;
        else t.camera.distortion = lens;
      },
      sc.task);
  return sc;
}

}  // namespace

TEST(DistortionInEveryLoop, FreeCameraPointIbvsSeesDistortedPixelsButRunsOnTheSameUndistortedFeatures) {
  // Exact measurements: the lens moves every measured pixel, and undistortion must give back the
  // pinhole run's normalised features, so the whole run is the pinhole run's.
  const RunResult pin = runScenario(withLens("ibvs_4pts", LensDistortion{}));
  const RunResult r = runScenario(withLens("ibvs_4pts", kStrongLens));
  EXPECT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  EXPECT_LT(r.summary.final_position_error_m, 1e-6);
  EXPECT_LT(r.summary.final_rotation_error_deg, 1e-4);
  ASSERT_EQ(r.trajectory.rows(), pin.trajectory.rows());
  double pixel_shift = 0.0, feature_gap = 0.0;
  for (std::size_t k = 0; k < r.trajectory.rows(); k += 50)
    for (const char* c : {"u1_px", "v1_px", "u2_px", "v2_px", "u3_px", "v3_px", "u4_px", "v4_px"})
      pixel_shift = std::max(pixel_shift, std::abs(r.trajectory.at(k, c) - pin.trajectory.at(k, c)));
  for (std::size_t k = 0; k < r.trajectory.rows(); k += 50)
    for (const char* c : {"x1", "y1", "x2", "y2", "x3", "y3", "x4", "y4"})
      feature_gap = std::max(feature_gap, std::abs(r.trajectory.at(k, c) - pin.trajectory.at(k, c)));
  EXPECT_GT(pixel_shift, 1.0) << "the lens must move the measured pixels";
  EXPECT_LT(feature_gap, 1e-9) << "the controller must see the undistorted features";
}

TEST(DistortionInEveryLoop, ArmIbvsWithExactProjectionReachesTheDesiredPoseThroughTheLens) {
  Scenario sc = withLens("arm_ibvs_test1", kStrongLens);
  auto& t = std::get<ArmIbvsTask>(sc.task);
  t.stop.pixel_error_px = 0.01;  // tighter than the scenario's 1 px: the pose then tells
  const RunResult r = runScenario(sc);
  EXPECT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  EXPECT_LT(r.summary.final_position_error_m, 1e-4);
  EXPECT_LT(r.summary.final_rotation_error_deg, 0.01);
}

TEST(DistortionInEveryLoop, ArmIbvsThroughRenderedImagesConvergesNearTheDesiredPoseThroughTheLens) {
  const RunResult r = runScenario(withLens("arm_ibvs_test1_images", kStrongLens));
  EXPECT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  ASSERT_TRUE(r.summary.arm);
  for (double e : r.summary.arm->final_pixel_error_px) EXPECT_LT(e, 1.0);
  EXPECT_LT(r.summary.arm->max_corner_extraction_error_px, 0.5);
  EXPECT_LT(r.summary.final_position_error_m, 5e-3);
  EXPECT_LT(r.summary.final_rotation_error_deg, 1.0);
}

TEST(DistortionInEveryLoop, PlanningWithExactProjectionEndsWhereThePinholeRunEnds) {
  const RunResult pin = runScenario(withLens("planning_test1", LensDistortion{}));
  const RunResult r = runScenario(withLens("planning_test1", kStrongLens));
  EXPECT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  ASSERT_TRUE(r.summary.arm);
  for (double e : r.summary.arm->final_pixel_error_px) EXPECT_LT(e, 1.0);
  // Exact measurements: the stage-1 depths, the plan and AIBVS get the pinhole run's undistorted
  // features back from the distorted pixels, so the run ends where the pinhole run ends.
  EXPECT_NEAR(r.summary.final_position_error_m, pin.summary.final_position_error_m, 1e-6);
  EXPECT_NEAR(r.summary.final_rotation_error_deg, pin.summary.final_rotation_error_deg, 1e-4);
}

TEST(DistortionInEveryLoop, I4rWithGeometricEdgesIsUnchangedByTheLens) {
  // The geometric rod camera measures the edges as lines in ideal pixels (what the lens-aware
  // tracker delivers), so the lens must change nothing but the visibility checks.
  const RunResult pin = runScenario(withLens("i4r_paper", LensDistortion{}));
  const RunResult r = runScenario(withLens("i4r_paper", kStrongLens));
  EXPECT_EQ(r.summary.status, RunStatus::Converged) << r.summary.message;
  EXPECT_LT(r.summary.final_position_error_m, 1e-6);
  EXPECT_NEAR(r.summary.final_position_error_m, pin.summary.final_position_error_m, 1e-9);
}
