// One test per kind of bad scenario input: each checks that the message names the file, the
// line, the field and the reason.
#include <gtest/gtest.h>

#include <numbers>
#include <regex>
#include <sstream>
#include <variant>

#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

namespace {
const std::string kValid = R"(kind: ibvs
name: t
camera:
  fx_px: 800
  fy_px: 800
  u0_px: 320
  v0_px: 240
  width_px: 640
  height_px: 480
target:
  points_m:
    - [-0.1, -0.1, 0.0]
    - [ 0.1, -0.1, 0.0]
    - [ 0.1,  0.1, 0.0]
    - [-0.1,  0.1, 0.0]
initial_pose:
  translation_m: [0.05, -0.05, 1.0]
  rpy_deg: [10, -10, 30]
desired_pose:
  translation_m: [0.0, 0.0, 0.75]
controller:
  lambda: 1.0
  interaction: current
simulation:
  dt_s: 0.01
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  if (pos == std::string::npos) throw std::logic_error("test bug: '" + from + "' not in scenario");
  return s.replace(pos, from.size(), to);
}

/// Parses `text` and returns the ScenarioError message (fails the test if it parses).
std::string errorOf(const std::string& text) {
  try {
    parseScenario(text, "bad.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "scenario was accepted:\n" << text;
  return {};
}

::testing::AssertionResult mentions(const std::string& msg, const std::string& what) {
  if (msg.find(what) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "message '" << msg << "' does not mention '" << what << "'";
}
}  // namespace

TEST(ScenarioErrors, ValidScenarioParses) { EXPECT_NO_THROW(parseScenario(kValid, "ok.yaml")); }

TEST(ScenarioErrors, UnknownKeyIsNamedWithItsLineAndASuggestion) {
  const std::string msg = errorOf(replace(kValid, "  lambda: 1.0", "  lamda: 1.0"));
  EXPECT_TRUE(mentions(msg, "bad.yaml:22:3: controller.lamda: unknown field (did you mean 'lambda'?)"));
}

TEST(ScenarioErrors, UnknownTopLevelKey) {
  const std::string msg = errorOf(kValid + "colour: blue\n");
  EXPECT_TRUE(mentions(msg, "bad.yaml:26:1: colour: unknown field"));
}

TEST(ScenarioErrors, WrongTypeSaysWhatWasExpected) {
  const std::string msg = errorOf(replace(kValid, "lambda: 1.0", "lambda: fast"));
  EXPECT_TRUE(mentions(msg, "bad.yaml:22:11: controller.lambda: expected a number, got 'fast'"));
}

TEST(ScenarioErrors, ListWhereANumberIsExpected) {
  const std::string msg = errorOf(replace(kValid, "dt_s: 0.01", "dt_s: [0.01]"));
  EXPECT_TRUE(mentions(msg, "simulation.dt_s: expected a number, got a list"));
}

TEST(ScenarioErrors, MissingFieldNamesTheField) {
  const std::string msg = errorOf(replace(kValid, "  dt_s: 0.01\n", "  {}\n"));
  EXPECT_TRUE(mentions(msg, "bad.yaml"));
  const std::string msg2 = errorOf(replace(kValid, "simulation:\n  dt_s: 0.01\n", ""));
  EXPECT_TRUE(mentions(msg2, "missing required field 'simulation'"));
  const std::string msg3 = errorOf(replace(kValid, "  fy_px: 800\n", ""));
  EXPECT_TRUE(mentions(msg3, "bad.yaml:4:3: camera: missing required field 'fy_px'"));
}

TEST(ScenarioErrors, FieldWithoutValue) {
  const std::string msg = errorOf(replace(kValid, "lambda: 1.0", "lambda:"));
  EXPECT_TRUE(mentions(msg, "controller.lambda: has no value"));
}

TEST(ScenarioErrors, NanIsRejected) {
  const std::string msg = errorOf(replace(kValid, "dt_s: 0.01", "dt_s: .nan"));
  EXPECT_TRUE(mentions(msg, "bad.yaml:25:9: simulation.dt_s: must be a finite number, got NaN"));
}

TEST(ScenarioErrors, InfinityIsRejected) {
  const std::string msg = errorOf(replace(kValid, "translation_m: [0.0, 0.0, 0.75]", "translation_m: [0.0, .inf, 0.75]"));
  EXPECT_TRUE(mentions(msg, "desired_pose.translation_m[1]: must be a finite number, got infinity"));
}

TEST(ScenarioErrors, NonPositiveTimeStepIsOutOfRange) {
  EXPECT_TRUE(mentions(errorOf(replace(kValid, "dt_s: 0.01", "dt_s: 0")), "simulation.dt_s: must be > 0, got 0"));
  EXPECT_TRUE(mentions(errorOf(replace(kValid, "dt_s: 0.01", "dt_s: -0.01")), "simulation.dt_s: must be > 0, got -0.01"));
}

TEST(ScenarioErrors, PointBehindTheCameraAtTheStart) {
  const std::string msg = errorOf(replace(kValid, "translation_m: [0.05, -0.05, 1.0]", "translation_m: [0.05, -0.05, -1.0]"));
  EXPECT_TRUE(mentions(msg, "bad.yaml:17:3: initial_pose: target point 1 is behind the camera"));
}

TEST(ScenarioErrors, PointOutsideTheImageAtTheStart) {
  const std::string msg = errorOf(replace(kValid, "translation_m: [0.05, -0.05, 1.0]", "translation_m: [2.0, -0.05, 1.0]"));
  EXPECT_TRUE(mentions(msg, "initial_pose: target point 1 projects outside the image"));
}

TEST(ScenarioErrors, DuplicateKey) {
  const std::string msg = errorOf(replace(kValid, "  lambda: 1.0\n", "  lambda: 1.0\n  lambda: 2.0\n"));
  EXPECT_TRUE(mentions(msg, "bad.yaml:23:3: controller.lambda: duplicate field"));
}

TEST(ScenarioErrors, YamlSyntaxErrorHasALine) {
  const std::string msg = errorOf(replace(kValid, "  rpy_deg: [10, -10, 30]", "  rpy_deg: [10, -10, 30"));
  EXPECT_TRUE(mentions(msg, "bad.yaml:"));
  EXPECT_TRUE(mentions(msg, "YAML syntax error"));
}

TEST(ScenarioErrors, BadChoiceListsTheChoices) {
  const std::string msg = errorOf(replace(kValid, "interaction: current", "interaction: sideways"));
  EXPECT_TRUE(mentions(msg, "controller.interaction: must be one of current, desired, mean; got 'sideways'"));
}

TEST(ScenarioErrors, WrongListLength) {
  const std::string msg = errorOf(replace(kValid, "translation_m: [0.0, 0.0, 0.75]", "translation_m: [0.0, 0.75]"));
  EXPECT_TRUE(mentions(msg, "desired_pose.translation_m: expected a list of 3 numbers, got 2"));
}

TEST(ScenarioErrors, UnknownKind) {
  EXPECT_TRUE(mentions(errorOf(replace(kValid, "kind: ibvs", "kind: pbvs")), "kind: must be one of"));
}

TEST(ScenarioErrors, EmptyFile) { EXPECT_TRUE(mentions(errorOf(""), "bad.yaml: the file is empty")); }

TEST(ScenarioErrors, TopLevelNotAMapping) {
  EXPECT_TRUE(mentions(errorOf("- 1\n- 2\n"), "a scenario must be a mapping"));
}

TEST(ScenarioErrors, DesiredPixelsOfTheWrongCount) {
  const std::string text = replace(kValid, "desired_pose:\n  translation_m: [0.0, 0.0, 0.75]\n",
                                   "desired_pixels: [[100, 100], [200, 100], [200, 200], [100, 200], [150, 150]]\n");
  EXPECT_TRUE(mentions(errorOf(text), "desired_pixels: expected 4 pixel pairs (one per point of target.points_m), got 5"));
}

TEST(ScenarioErrors, DesiredPoseAndPixelsTogether) {
  const std::string text = kValid + "desired_pixels: [[100, 100], [200, 100], [200, 200], [100, 200]]\n";
  EXPECT_TRUE(mentions(errorOf(text), "give desired_pose or desired_pixels, not both"));
}

TEST(ScenarioErrors, DesiredPixelsThatAreNotAnImageOfTheTarget) {
  const std::string text = replace(kValid, "desired_pose:\n  translation_m: [0.0, 0.0, 0.75]\n",
                                   "desired_pixels: [[100, 100], [500, 100], [110, 110], [100, 400]]\n");
  EXPECT_TRUE(mentions(errorOf(text), "desired_pixels: "));
}

TEST(ScenarioErrors, DesiredPixelsGiveTheDesiredPoseByPnp) {
  const std::string text = replace(kValid, "desired_pose:\n  translation_m: [0.0, 0.0, 0.75]\n",
                                   "desired_pixels: [[213.3333333, 133.3333333], [426.6666667, 133.3333333], "
                                   "[426.6666667, 346.6666667], [213.3333333, 346.6666667]]\n");
  const Scenario sc = parseScenario(text, "ok.yaml");
  const auto& t = std::get<PointIbvsTask>(sc.task);
  EXPECT_NEAR(t.cdMo.translation().z(), 0.75, 1e-6);
  EXPECT_NEAR(t.cdMo.translation().head<2>().norm(), 0.0, 1e-6);
}

TEST(ScenarioErrors, TooFewTargetPoints) {
  const std::string text = replace(kValid, "    - [ 0.1,  0.1, 0.0]\n    - [-0.1,  0.1, 0.0]\n", "");
  EXPECT_TRUE(mentions(errorOf(text), "target.points_m: expected at least 3 points, got 2"));
}

TEST(ScenarioErrors, NegativeIntegerWhereACountIsExpected) {
  const std::string text = kValid + "stop:\n  max_iterations: -5\n";
  EXPECT_TRUE(mentions(errorOf(text), "stop.max_iterations: must be between 1 and 2000000, got -5"));
}

TEST(ScenarioErrors, MissingFile) {
  try {
    loadScenario("/nonexistent/scenario.yaml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_TRUE(mentions(e.what(), "/nonexistent/scenario.yaml: no such file"));
  }
}

namespace {
const std::string kI4r = R"(kind: i4r
name: t
camera:
  fx_px: 600
  fy_px: 600
  u0_px: 512
  v0_px: 384
  width_px: 1024
  height_px: 768
camera_pose:
  translation_m: [0.01, -0.02, 0.03]
  rpy_deg: [180, 0, 10]
start:
  E_mm: [0, 0, -950]
  theta_deg: 0
goal:
  E_mm: [150, 50, -1000]
  theta_deg: 20
controller:
  lambda: 1.0
)";

Pose i4rCameraPose(const std::string& text) {
  const Scenario sc = parseScenario(text, "t.yaml");
  return std::get<I4rTask>(sc.task).cMb;
}
}  // namespace

TEST(ScenarioErrors, I4rCameraPoseInMillimetresIsTheSameAsInMetres) {
  const Pose m = i4rCameraPose(kI4r);
  const Pose mm = i4rCameraPose(replace(kI4r, "translation_m: [0.01, -0.02, 0.03]", "translation_mm: [10, -20, 30]"));
  EXPECT_LT((m.matrix() - mm.matrix()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(m.translation().z(), 0.03, 1e-15);
}

TEST(ScenarioErrors, I4rCameraPoseGivenAsBMcIsInvertedToCMb) {
  const Pose cMb = i4rCameraPose(kI4r);
  const Pose bMc = cMb.inverse();
  // The same camera written as bMc (translation in mm, rotation as theta u).
  const Vector3d t = bMc.translation() * 1e3, tu = logSO3(bMc.linear()) * kDegPerRad;
  std::ostringstream pose;
  pose.precision(17);
  pose << "camera_pose:\n  frame: bMc\n  translation_mm: [" << t.x() << ", " << t.y() << ", " << t.z()
       << "]\n  thetau_deg: [" << tu.x() << ", " << tu.y() << ", " << tu.z() << "]\n";
  const Pose back = i4rCameraPose(
      replace(kI4r, "camera_pose:\n  translation_m: [0.01, -0.02, 0.03]\n  rpy_deg: [180, 0, 10]\n", pose.str()));
  EXPECT_LT((back.matrix() - cMb.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  // Written as bMc without saying so, it is taken as cMb: a different camera.
  EXPECT_GT((bMc.matrix() - cMb.matrix()).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(ScenarioErrors, I4rCameraThatSeesNoRodIsBlamedNotTheStart) {
  const std::string msg = errorOf(replace(kI4r, "rpy_deg: [180, 0, 10]", "rpy_deg: [0, 0, 10]"));
  EXPECT_TRUE(mentions(msg, "bad.yaml:11:3: camera_pose: no rod is visible from this camera at the start")) << msg;
  EXPECT_TRUE(mentions(msg, "camera_pose is cMb, the base in the camera frame, unless it says frame: bMc"));
}

TEST(ScenarioErrors, I4rCalibrationCameraPoseAcceptsMetresOrMillimetresNotBoth) {
  const Scenario a = parseScenario(kI4r + "calibration_error:\n  camera_pose: {translation_mm: [1, 2, 3]}\n", "t.yaml");
  const Scenario b = parseScenario(kI4r + "calibration_error:\n  camera_pose: {translation_m: [0.001, 0.002, 0.003]}\n", "t.yaml");
  EXPECT_LT((std::get<I4rTask>(a.task).calibration_error.camera_pose.translation() -
             std::get<I4rTask>(b.task).calibration_error.camera_pose.translation()).norm(), 1e-15);
  EXPECT_TRUE(mentions(errorOf(kI4r + "calibration_error:\n  camera_pose: {translation_m: [0, 0, 0], translation_mm: [1, 2, 3]}\n"),
                       "calibration_error.camera_pose.translation_mm: give the translation as translation_m or translation_mm, not both"));
}

TEST(ScenarioErrors, CountMessagesSayHowManyOfWhatWereExpected) {
  // Too few and too many say the same thing.
  for (const char* rows : {"[[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "[[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [0, 0, 0]]"}) {
    const std::string msg = errorOf(kI4r + "calibration_error:\n  motor_points_mm: " + rows + "\n");
    EXPECT_TRUE(mentions(msg, "calibration_error.motor_points_mm: expected 4 offsets (one per motor), got ")) << msg;
  }
}
