// Classic IBVS on the eye-in-hand arm (kind arm_ibvs): convergence and each stop status, the
// result files' fields, and the scenario parser's messages.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "test_helpers.hpp"
#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/experiments/arm.hpp"
#include "vservo/experiments/arm_check.hpp"
#include "vservo/io/results.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

namespace {

/// summary.json's content of a run of `task` (io/results.hpp), to check the written keys.
nlohmann::json summaryJsonOf(const ExperimentTask& task, const RunResult& r) {
  Scenario sc;
  sc.task = task;
  return summaryJson(sc, r);
}

/// A target 0.4 m in front of the camera at q0, seen as a centred square; the desired pose is
/// the initial camera moved by cMcd (in the initial camera frame).
ArmIbvsTask simpleTask(const JointVector& q0, const Pose& c0Mcd) {
  ArmIbvsTask t;
  t.name = "simple";
  ArmSetup& s = t.setup;
  s.eMc = Pose::Identity();
  s.eMc.translation() << 0.0, 0.0, 0.06;
  s.camera = CameraIntrinsics::fromMetric(0.004, 110000, 110000, 160, 120, 320, 240);
  s.target.side_m = 0.04;
  s.q0 = q0;
  const Pose bMc0 = SerialArm(s.arm).fk(q0) * s.eMc;
  Pose c0Mo = Pose::Identity();
  c0Mo.translation() << 0.0, 0.0, 0.4;
  s.target.bMo = bMc0 * c0Mo;
  s.cdMo = c0Mcd.inverse() * c0Mo;
  s.workspace = defaultWorkspace(SerialArm(s.arm), s.eMc);
  t.controller.lambda = 0.8;
  t.stop.max_time_s = 20.0;
  return t;
}

const JointVector kQ0 = jointsFromDegrees({9, -30, 55, 13, 60, 18});  // well inside the limits

Pose motion(double x, double y, double z, double rz_deg) {
  Pose M = Pose::Identity();
  M.translation() << x, y, z;
  M.linear() = Eigen::AngleAxisd(rz_deg * kRadPerDeg, Vector3d::UnitZ()).toRotationMatrix();
  return M;
}
}  // namespace

TEST(ArmIbvs, NominalTaskConvergesBelowOnePixelWithinJointLimits) {
  const ArmIbvsTask t = simpleTask(kQ0, motion(0.03, -0.02, 0.05, 20.0));
  ASSERT_EQ(t.validate(), "");
  const RunResult r = runArmIbvs(t);
  const nlohmann::json s = summaryJsonOf(t, r);
  EXPECT_EQ(s["status"], "converged");
  EXPECT_LT(s["final_feature_error_px_max"].get<double>(), 1.0);
  for (double e : s["final_pixel_error_px"]) EXPECT_LT(e, 1.0);
  EXPECT_LT(s["final_position_error_m"].get<double>(), 2e-3);
  EXPECT_GT(s["joint_limit_margins"]["min_deg"].get<double>(), 0.0);
  for (const char* k : {"scenario", "kind", "status", "converged", "last_step_status", "iterations", "sim_time_s",
                        "dt_s", "initial_feature_error", "final_feature_error", "final_feature_error_px_max",
                        "final_position_error_m", "final_rotation_error_deg", "max_condition", "camera",
                        "q_initial_deg", "q_final_deg", "q_desired_deg"})
    EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_EQ(s["kind"], "arm_ibvs");
  EXPECT_DOUBLE_EQ(s["dt_s"].get<double>(), 1e-3);
  // One row per camera frame (30 fps) plus the final state.
  const double T = s["sim_time_s"].get<double>();
  EXPECT_NEAR(static_cast<double>(r.trajectory.rows()), std::floor(T * 30.0) + 1.0, 2.0);
  for (const char* c : {"time_s", "stage", "u1_px", "err4_px", "cam_x_m", "q6_rad", "qd1_rad_s", "vx_m_s", "wz_rad_s"})
    EXPECT_NO_THROW(r.trajectory.columnIndex(c)) << c;
  // The twist is held between frames: rows 1 and 2 are one camera period apart.
  EXPECT_NEAR(r.trajectory.at(2, "time_s") - r.trajectory.at(1, "time_s"), 1.0 / 30.0, 1.1e-3);
}

TEST(ArmIbvs, OvershootingGainLosesTheFeatures) {
  // 2 frames per second and lambda T = 1.9: the first held twist carries the image 1.9 times as
  // far as the desired shift of 80 px towards the right border, so the points leave the image.
  ArmIbvsTask t = simpleTask(kQ0, motion(-80.0 / 440.0 * 0.4, 0.0, 0.0, 0.0));
  t.setup.sim.camera_fps = 2.0;
  t.controller.lambda = 3.8;
  ASSERT_EQ(t.validate(), "");
  const RunResult r = runArmIbvs(t);
  EXPECT_EQ(r.summary.status, RunStatus::FeatureLost);
  EXPECT_FALSE(r.summary.arm->final_in_view);
}

TEST(ArmIbvs, StopsAtAJointLimitWithoutCrossingIt) {
  // The camera is on the J6 axis: turning the image means turning J6, which starts 5 deg from
  // its +360 deg limit.
  const JointVector q0 = jointsFromDegrees({9, -30, 55, 13, 60, 355});
  const ArmIbvsTask t = simpleTask(q0, motion(0.0, 0.0, 0.0, 30.0));
  const RunResult r = runArmIbvs(t);
  EXPECT_EQ(r.summary.status, RunStatus::JointLimit);
  EXPECT_EQ(r.summary.arm->joint_margins.min_joint, 6);
  const double m = r.summary.arm->joint_margins.min_deg;
  EXPECT_GE(m, 0.0);
  EXPECT_LT(m, 0.1);  // it got to within one joint step of the limit
}

TEST(ArmIbvs, StopsWhenTheCameraLeavesTheWorkspaceAndNamesTheBound) {
  // A 100 deg turn about the optical axis, goal at the start's position: classic IBVS retreats
  // along the optical axis on the way (the camera-retreat problem), which moves the camera away
  // from the base here, through a radius bound just beyond the start and the goal.
  ArmIbvsTask t = simpleTask(kQ0, motion(0.0, 0.0, 0.0, 100.0));
  const Vector3d p0 = (SerialArm(t.setup.arm).fk(kQ0) * t.setup.eMc).translation();
  t.setup.workspace.radius_max = p0.norm() + 0.01;
  ASSERT_EQ(t.validate(), "");
  const RunResult r = runArmIbvs(t);
  EXPECT_EQ(r.summary.status, RunStatus::WorkspaceLimit);
  EXPECT_NEAR(r.summary.arm->camera.min_workspace_margin, 0.0, 1e-3);
  EXPECT_NE(r.summary.message.find("the camera left the workspace at t = "), std::string::npos) << r.summary.message;
  EXPECT_NE(r.summary.message.find("beyond the maximum"), std::string::npos) << r.summary.message;
  EXPECT_NE(r.summary.message.find("(workspace.radius_max_m)"), std::string::npos) << r.summary.message;
}

TEST(ArmIbvs, ADesiredCameraOutsideTheWorkspaceIsRefusedBeforeTheRunNamingTheBound) {
  ArmIbvsTask t = simpleTask(kQ0, motion(0.0, 0.0, -0.15, 0.0));  // retreat 15 cm
  const Vector3d p0 = (SerialArm(t.setup.arm).fk(kQ0) * t.setup.eMc).translation();
  t.setup.workspace.radius_max = p0.norm() + 0.03;
  EXPECT_NE(t.validate().find("desired: the desired camera is outside the workspace: distance from the centre"),
            std::string::npos)
      << t.validate();
  EXPECT_NE(t.validate().find("(workspace.radius_max_m)"), std::string::npos) << t.validate();
  EXPECT_THROW(runArmIbvs(t), InvalidArgument);
}

TEST(ArmIbvs, TaskValidationNamesTheProblem) {
  ArmIbvsTask t = simpleTask(kQ0, motion(0, 0, 0, 0));
  t.setup.q0(4) = 130 * kRadPerDeg;
  EXPECT_NE(t.validate().find("initial: joint 5 is outside its limits"), std::string::npos) << t.validate();
  t = simpleTask(kQ0, motion(0.3, 0, 0, 0));  // the desired image leaves the 320 px image
  EXPECT_NE(t.validate().find("desired:"), std::string::npos) << t.validate();
  t = simpleTask(kQ0, motion(0, 0, 0, 0));
  t.setup.workspace.radius_max = 0.2;
  EXPECT_NE(t.validate().find("outside the workspace"), std::string::npos) << t.validate();
  EXPECT_THROW(runArmIbvs(t), InvalidArgument);
}

// ---------------------------------------------------------------- scenario files

namespace {
const char* kArmYaml = R"(kind: arm_ibvs
camera:
  focal_length_m: 0.004
  pixels_per_m: [110000, 110000]
  u0_px: 120
  v0_px: 187
  width_px: 320
  height_px: 240
hand_eye:
  translation_m: [0, 0, 0.06]
target:
  side_m: 0.0373
  pose_in_base:
    translation_m: [0.400, 0.112, 0.000]
    rpy_deg: [180, 0, -49.7]
initial:
  pixels: [[248, 163], [283, 185], [262, 219], [227, 195]]
  max_pnp_rms_px: 1
  ik_reference_deg: [8.9, -29.8, 54.8, 12.6, 59.6, 17.9]
desired:
  pixels: [[138, 99], [179, 99], [179, 136], [138, 137]]
controller:
  lambda: 0.5
stop:
  max_time_s: 30
)";

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const std::size_t i = s.find(from);
  EXPECT_NE(i, std::string::npos) << from;
  return s.replace(i, from.size(), to);
}

std::string loadError(const std::string& yaml) {
  try {
    parseScenario(yaml, "arm.yaml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ArmScenario, PixelFormIsSolvedByPnpAndInverseKinematics) {
  const Scenario sc = parseScenario(kArmYaml, "arm.yaml");
  EXPECT_EQ(sc.kind, "arm_ibvs");
  const auto& t = std::get<ArmIbvsTask>(sc.task);
  EXPECT_EQ(t.validate(), "");
  // The branch nearest to ik_reference_deg, which the rebuild wrote rounded to 0.1 deg.
  const JointVector ref = jointsFromDegrees({8.9, -29.8, 54.8, 12.6, 59.6, 17.9});
  EXPECT_LT((t.setup.q0 - ref).cwiseAbs().maxCoeff(), 0.1 * kRadPerDeg);
  EXPECT_TRUE(t.setup.provenance.initial_from_pixels);
  EXPECT_LT(t.setup.provenance.initial_pnp_rms_px, 1.0);
  // The initial image at q0 is the PnP reprojection, within the residual of the given pixels.
  const PointObservation o = observePoints(t.setup.camera, t.setup.bMc0(), t.setup.target.pointsInBase());
  EXPECT_LT((o.uv - t.setup.provenance.initial_pixels).colwise().norm().maxCoeff(), 1.0);
  EXPECT_NEAR(t.setup.workspace.radius_max, defaultWorkspace(SerialArm(t.setup.arm), t.setup.eMc).radius_max, 1e-12);
  EXPECT_DOUBLE_EQ(t.stop.pixel_error_px, 1.0);
  EXPECT_DOUBLE_EQ(t.stop.max_time_s, 30.0);
}

TEST(ArmScenario, ErrorsNameTheFieldAndItsLine) {
  std::string e = loadError(replaced(kArmYaml, "  max_pnp_rms_px: 1\n", "  max_pnp_rms: 1\n"));
  EXPECT_NE(e.find("arm.yaml:18:3: initial.max_pnp_rms: unknown field"), std::string::npos) << e;
  e = loadError(replaced(kArmYaml, "[[248, 163], [283, 185], [262, 219], [227, 195]]",
                         "[[248, 163], [283, 185], [262, 219], [227, 175]]"));
  EXPECT_NE(e.find("initial.pixels: these pixels are not an image of the square target"), std::string::npos) << e;
  e = loadError(replaced(kArmYaml, "translation_m: [0.400, 0.112, 0.000]", "translation_m: [1.400, 0.112, 0.000]"));
  EXPECT_NE(e.find("arm.yaml:17:11: initial.pixels: the camera is outside the workspace: distance from the centre "
                   "1.31 m, 0.252 m beyond the maximum 1.06 m (workspace.radius_max_m)"),
            std::string::npos)
      << e;
  // Inside a workspace grown past the arm's reach, the reach is what the file is told.
  e = loadError(replaced(replaced(kArmYaml, "translation_m: [0.400, 0.112, 0.000]", "translation_m: [1.400, 0.112, 0.000]"),
                         "stop:\n", "workspace:\n  radius_max_m: 10\nstop:\n"));
  EXPECT_NE(e.find("initial.pixels: the arm cannot reach this camera pose (inverse kinematics: out_of_reach; the "
                   "camera would be "),
            std::string::npos)
      << e;
  e = loadError(replaced(kArmYaml, "  pixels: [[248, 163], [283, 185], [262, 219], [227, 195]]\n",
                         "  joints_deg: [0, 0, 0, 0, 0, 0]\n  pixels: [[248, 163], [283, 185], [262, 219], [227, 195]]\n"));
  EXPECT_NE(e.find("initial: give one of joints_deg, pose or pixels, not several"), std::string::npos) << e;
  e = loadError(replaced(kArmYaml, "controller:\n  lambda: 0.5\n", "controller:\n  lambda: -1\n"));
  EXPECT_NE(e.find("controller.lambda"), std::string::npos) << e;
  e = loadError(replaced(kArmYaml, "hand_eye:\n", "arm:\n  model: puma\nhand_eye:\n"));
  EXPECT_NE(e.find("arm.model"), std::string::npos) << e;
  e = loadError(replaced(kArmYaml, "stop:\n", "workspace:\n  elevation_deg: [10, 5]\nstop:\n"));
  EXPECT_NE(e.find("workspace.elevation_deg: must be [min, max]"), std::string::npos) << e;
}

TEST(ArmScenario, JointFormAndDesiredPose) {
  std::string y = replaced(kArmYaml,
                           "  pixels: [[248, 163], [283, 185], [262, 219], [227, 195]]\n  max_pnp_rms_px: 1\n"
                           "  ik_reference_deg: [8.9, -29.8, 54.8, 12.6, 59.6, 17.9]\n",
                           "  joints_deg: [8.9, -29.8, 54.8, 12.6, 59.6, 17.9]\n");
  y = replaced(y, "  pixels: [[138, 99], [179, 99], [179, 136], [138, 137]]\n",
               "  pose:\n    translation_m: [0.01, 0.0, 0.4]\n");
  const Scenario sc = parseScenario(y, "arm.yaml");
  const auto& t = std::get<ArmIbvsTask>(sc.task);
  EXPECT_LT((t.setup.q0 - jointsFromDegrees({8.9, -29.8, 54.8, 12.6, 59.6, 17.9})).norm(), 1e-12);
  EXPECT_LT((t.setup.cdMo.translation() - Vector3d(0.01, 0.0, 0.4)).norm(), 1e-15);
  EXPECT_FALSE(t.setup.provenance.initial_from_pixels);
}

namespace {
/// `initial:` block giving the start as the camera pose cMo (full precision).
std::string initialPoseBlock(const Pose& cMo, const std::string& extra = "") {
  const Vector3d t = cMo.translation();
  const Vector3d tu = logSO3(cMo.linear()) * kDegPerRad;
  char buf[400];
  std::snprintf(buf, sizeof buf, "initial:\n  pose:\n    translation_m: [%.17g, %.17g, %.17g]\n    thetau_deg: [%.17g, %.17g, %.17g]\n",
                t.x(), t.y(), t.z(), tu.x(), tu.y(), tu.z());
  return buf + extra;
}
const char* kInitialPixels =
    "initial:\n  pixels: [[248, 163], [283, 185], [262, 219], [227, 195]]\n  max_pnp_rms_px: 1\n"
    "  ik_reference_deg: [8.9, -29.8, 54.8, 12.6, 59.6, 17.9]\n";
}  // namespace

TEST(ArmScenario, AStartGivenAsACameraPoseGivesTheConfigurationItsPixelsGive) {
  const auto pixels = std::get<ArmIbvsTask>(parseScenario(kArmYaml, "arm.yaml").task);
  const Pose cMo = pixels.setup.bMc0().inverse() * pixels.setup.target.bMo;
  const std::string y = replaced(kArmYaml, kInitialPixels,
                                 initialPoseBlock(cMo, "  ik_reference_deg: [8.9, -29.8, 54.8, 12.6, 59.6, 17.9]\n"));
  const auto pose = std::get<ArmIbvsTask>(parseScenario(y, "arm.yaml").task);
  EXPECT_LT((pose.setup.q0 - pixels.setup.q0).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_FALSE(pose.setup.provenance.initial_from_pixels);
}

TEST(ArmScenario, WithoutAnIkReferenceTheStartTakesTheBranchWithTheLargestClearanceThatReachesTheGoal) {
  const auto ref = std::get<ArmIbvsTask>(parseScenario(kArmYaml, "arm.yaml").task);
  const Pose cMo = ref.setup.bMc0().inverse() * ref.setup.target.bMo;
  const auto t = std::get<ArmIbvsTask>(parseScenario(replaced(kArmYaml, kInitialPixels, initialPoseBlock(cMo)), "arm.yaml").task);
  const SerialArm arm(t.setup.arm);
  // The chosen start reproduces the pose, is inside the limits, and reaches the goal on its branch.
  EXPECT_LT(((arm.fk(t.setup.q0) * t.setup.eMc).matrix() - ref.setup.bMc0().matrix()).cwiseAbs().maxCoeff(), 1e-9);
  const ArmSetupCheck chk = checkArmSetup(t.setup);
  ASSERT_EQ(chk.initial.ik, IkStatus::Ok);
  ASSERT_TRUE(chk.desired_on_initial_branch);
  // No other branch of the start that reaches the goal has a larger smallest clearance.
  auto clearance = [&](const JointVector& q) {
    return std::min(arm.limitMargins(q).minCoeff(), arm.wristSingularityDistance(q));
  };
  const double chosen = std::min(clearance(chk.initial.q), clearance(chk.desired.q));
  const Pose bMe0 = t.setup.bMc0() * t.setup.eMc.inverse();
  const Pose bMed = t.setup.bMcd() * t.setup.eMc.inverse();
  const IkSolutions all = arm.ikAll(bMe0, JointVector::Zero(6), IkLimits::Enforce);
  int others = 0;
  for (int i = 0; i < all.count; ++i) {
    const IkSolution& s = all.solution[static_cast<std::size_t>(i)];
    if (!s.within_limits || s.branch == chk.initial.branch) continue;
    const IkSolutions goal = arm.ikAll(bMed, s.q, IkLimits::Enforce);
    for (int k = 0; k < goal.count; ++k) {
      const IkSolution& g = goal.solution[static_cast<std::size_t>(k)];
      if (!(g.branch == s.branch) || !g.within_limits) continue;
      ++others;
      EXPECT_LE(std::min(clearance(s.q), clearance(g.q)), chosen + 1e-12);
    }
  }
  std::printf("[ info ] start branch (%d, %d, %d), clearance %.1f deg, %d other branches reach the goal\n",
              chk.initial.branch.shoulder, chk.initial.branch.elbow, chk.initial.branch.wrist, chosen / kRadPerDeg, others);
  // And the run from it converges.
  EXPECT_EQ(runArmIbvs(t).summary.status, RunStatus::Converged);
}

TEST(ArmCheck, ReportsMarginsBranchesWristAndTheNearestBorderOfEveryPoint) {
  const auto t = std::get<ArmIbvsTask>(parseScenario(kArmYaml, "arm.yaml").task);
  const ArmSetupCheck c = checkArmSetup(t.setup);
  const SerialArm arm(t.setup.arm);
  for (const ArmPoseCheck* p : {&c.initial, &c.desired}) {
    ASSERT_EQ(p->ik, IkStatus::Ok);
    EXPECT_GE(p->branches_within_limits, 1);
    // Joint margins, tightest joint and the wrist distance are those of the configuration.
    EXPECT_LT((p->joint_margin_rad - arm.limitMargins(p->q)).norm(), 1e-15);
    EXPECT_DOUBLE_EQ(p->joint_margin_rad(p->tightest_joint), p->joint_margin_rad.minCoeff());
    EXPECT_NEAR(p->wrist_singularity_rad, std::abs(p->q(4)), 1e-12);  // DENSO: theta_5 = q_5, |q_5| < 90 deg
    EXPECT_TRUE(p->workspace.inside());
    for (const TargetPointView& v : p->view) {
      ASSERT_TRUE(v.inImage());
      const double nearest = std::min({v.uv.x(), 320.0 - v.uv.x(), v.uv.y(), 240.0 - v.uv.y()});
      EXPECT_DOUBLE_EQ(v.border_margin_px, nearest);
    }
  }
  // The start's pixels are the file's (PnP residual 0.34 px RMS): the nearest border of point 3
  // (262, 219) is the bottom, about 21 px away.
  EXPECT_STREQ(c.initial.view[2].border, "bottom");
  EXPECT_NEAR(c.initial.view[2].border_margin_px, 240.0 - 219.0, 1.0);
  EXPECT_NE(describeJointMargin(arm, c.initial).find("joint "), std::string::npos);
}

TEST(ArmCheck, DescribesTheWorkspaceBoundNearestToAPointInsideAndOutside) {
  WorkspaceBounds w;
  w.radius_max = 1.0;
  EXPECT_EQ(describeWorkspacePosition(w, Vector3d(0.5, 0.0, -0.1)),
            "elevation -11.3 deg, 11.3 deg below the minimum 0 deg (workspace.elevation_deg)");
  EXPECT_EQ(describeWorkspacePosition(w, Vector3d(1.2, 0.0, 0.1)),
            "distance from the centre 1.2 m, 0.204 m beyond the maximum 1 m (workspace.radius_max_m)");
  // Inside, the nearest bound by margin (metres for the radius, radians for the angles, as
  // workspaceMargin compares them).
  EXPECT_EQ(describeWorkspacePosition(w, Vector3d(0.5, 0.0, 0.6)),
            "nearest bound: distance from the centre 0.781 m, 0.219 m inside the maximum 1 m (workspace.radius_max_m)");
  w.azimuth_max = 0.5;
  const WorkspacePosition p = workspacePosition(w, Vector3d(0.0, 0.5, 0.2));
  EXPECT_EQ(p.nearest, WorkspaceBound::AzimuthMax);
  EXPECT_NEAR(p.nearestMargin(), 0.5 - kPi / 2, 1e-15);
  EXPECT_FALSE(p.inside());
}

// ------------------------------------------------------------------ measurement noise and model

namespace {
/// Measured minus true pixels at every camera-frame row of an arm run (the true projection is
/// recomputed from the logged camera pose bMc).
std::vector<double> pixelResiduals(const ArmSetup& s, const TrajectoryLog& log) {
  std::vector<double> r;
  const Points3x4 bP = s.target.pointsInBase();
  for (std::size_t row = 0; row < log.rows(); ++row) {
    if (std::isnan(log.at(row, "frame"))) continue;
    const Vector3d t(log.at(row, "cam_x_m"), log.at(row, "cam_y_m"), log.at(row, "cam_z_m"));
    const Vector3d rv(log.at(row, "cam_rx_rad"), log.at(row, "cam_ry_rad"), log.at(row, "cam_rz_rad"));
    const PointObservation truth = observePoints(s.camera, poseFromTranslationRotationVector(t, rv), bP);
    for (int i = 0; i < 4; ++i) {
      r.push_back(log.at(row, "u" + std::to_string(i + 1) + "_px") - truth.uv(0, i));
      r.push_back(log.at(row, "v" + std::to_string(i + 1) + "_px") - truth.uv(1, i));
    }
  }
  return r;
}
}  // namespace

TEST(ArmMeasurement, PixelNoiseIsZeroMeanGaussianWithTheGivenStandardDeviation) {
  ArmIbvsTask t = simpleTask(kQ0, motion(0.03, -0.02, 0.05, 20.0));
  t.setup.pixel_noise_px = 0.5;
  t.setup.seed = 11;
  ASSERT_EQ(t.validate(), "");
  const RunResult r = runArmIbvs(t);
  const std::vector<double> res = pixelResiduals(t.setup, r.trajectory);
  ASSERT_GT(res.size(), 800u);
  double mean = 0.0, sq = 0.0, within1 = 0.0;
  for (double e : res) {
    mean += e;
    sq += e * e;
    within1 += std::abs(e) < 0.5;
  }
  const double n = static_cast<double>(res.size());
  mean /= n;
  const double sd = std::sqrt(sq / n - mean * mean);
  EXPECT_LT(std::abs(mean), 4.0 * 0.5 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.5, 0.05);
  EXPECT_NEAR(within1 / n, 0.6827, 0.05);  // a Gaussian's share within one standard deviation
  // Without noise the measured pixels are the projection.
  t.setup.pixel_noise_px = 0.0;
  for (double e : pixelResiduals(t.setup, runArmIbvs(t).trajectory)) ASSERT_LT(std::abs(e), 1e-9);
}

TEST(ArmMeasurement, SameSeedSameNoisyRunOtherSeedOtherRun) {
  ArmIbvsTask t = simpleTask(kQ0, motion(0.03, -0.02, 0.05, 20.0));
  t.setup.pixel_noise_px = 0.3;
  t.setup.seed = 5;
  t.stop.max_time_s = 2.0;
  const RunResult a = runArmIbvs(t), b = runArmIbvs(t);
  t.setup.seed = 6;
  const RunResult c = runArmIbvs(t);
  ASSERT_EQ(a.trajectory.rows(), b.trajectory.rows());
  double same = 0.0, other = 0.0;
  for (std::size_t row = 0; row < a.trajectory.rows() && row < c.trajectory.rows(); ++row) {
    same = std::max(same, std::abs(a.trajectory.at(row, "u1_px") - b.trajectory.at(row, "u1_px")));
    other = std::max(other, std::abs(a.trajectory.at(row, "u1_px") - c.trajectory.at(row, "u1_px")));
  }
  EXPECT_EQ(same, 0.0);
  EXPECT_GT(other, 0.05);
}

TEST(ArmMeasurement, NoisyClassicIbvsConvergesWithTheTruePixelErrorNearTheNoise) {
  ArmIbvsTask t = simpleTask(kQ0, motion(0.03, -0.02, 0.05, 20.0));
  t.setup.pixel_noise_px = 0.3;
  t.setup.seed = 3;
  const RunResult r = runArmIbvs(t);
  EXPECT_EQ(r.summary.status, RunStatus::Converged);
  // The stop rule reads measured pixels; the reported error is the true one, within a few sigma.
  EXPECT_LT(r.summary.arm->final_feature_error_px_max, 1.0 + 4.0 * 0.3);
  EXPECT_DOUBLE_EQ(r.summary.arm->pixel_noise_px, 0.3);
}

TEST(ArmMeasurement, IntrinsicsErrorChangesTheControllerOnlyAndTeachByShowingStillConverges) {
  ArmIbvsTask t = simpleTask(kQ0, motion(0.03, -0.02, 0.05, 20.0));
  const RunResult nominal = runArmIbvs(t);
  t.setup.intrinsics_error = {0.05 * t.setup.camera.fx, -0.05 * t.setup.camera.fy, 8.0, -8.0};
  ASSERT_EQ(t.validate(), "");
  const RunResult biased = runArmIbvs(t);
  // The true pixels are still the measurement (no noise): the residual to the projection is 0.
  for (double e : pixelResiduals(t.setup, biased.trajectory)) ASSERT_LT(std::abs(e), 1e-9);
  // The controller's normalisation differs, so the commanded twist does.
  EXPECT_GT(std::abs(biased.trajectory.at(0, "vx_m_s") - nominal.trajectory.at(0, "vx_m_s")), 1e-4);
  // The desired image is the same pixels: the loop still converges to them (teach by showing).
  EXPECT_EQ(biased.summary.status, RunStatus::Converged);
  EXPECT_LT(biased.summary.arm->final_feature_error_px_max, 1.0);
  EXPECT_DOUBLE_EQ(biased.summary.arm->intrinsics_error_px[2], 8.0);
  // An error that makes the controller's camera invalid is refused.
  t.setup.intrinsics_error.fx = -2.0 * t.setup.camera.fx;
  EXPECT_NE(t.validate().find("calibration_error.camera"), std::string::npos) << t.validate();
  t.setup.intrinsics_error = {};
  t.setup.pixel_noise_px = kNaN;
  EXPECT_NE(t.validate().find("simulation.pixel_noise_px"), std::string::npos) << t.validate();
}
