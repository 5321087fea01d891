// The loops through rendered images with a strong lens distortion (k1 = -0.25): the shipped
// scenarios i4r_paper_images_distorted (shortened) and planning_test2_images_distorted converge.
// Label shipped: not run under the sanitizers (as the shipped-scenario test); the distortion code
// paths they use (renderer, trackers, undistortion) run there in test_distortion.
#include "vservo/experiments/i4r.hpp"
#include "vservo/experiments/scenario.hpp"
#include "vservo/io/scenario_file.hpp"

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
