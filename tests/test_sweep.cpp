// Robustness sweeps (include/vservo/io/sweep_files.hpp, app/sweep_command.cpp): the perturbations are
// what they say, the results do not depend on the threads or the shard split, merge rejects
// what is not one sweep, and the command line's exit statuses.
#include <gtest/gtest.h>

#include <set>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <random>
#include <regex>
#include <sstream>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"
#include "vservo/experiments/sweep.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/io/sweep_files.hpp"

namespace fs = std::filesystem;
using namespace vservo;
using namespace vservo::sweep;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string scenarioText(const std::string& name) {
  return slurp(fs::path(VSERVO_SOURCE_DIR) / "scenarios" / name);
}

/// The I4R paper task with 0.2 deg of noise, made short: lambda 3, 3 s, converged after 0.5 s
/// below 0.02, tail 1 s (a run takes a few milliseconds).
std::string shortI4r() {
  std::string t = scenarioText("i4r_paper_noise02.yaml");
  t = std::regex_replace(t, std::regex("lambda: 1.0"), "lambda: 3.0");
  t = std::regex_replace(t, std::regex("hold_s: 2.0"), "hold_s: 0.5");
  t = std::regex_replace(t, std::regex("max_time_s: 15"), "max_time_s: 3");
  t = std::regex_replace(t, std::regex("tail_s: 5.0"), "tail_s: 1.0");
  return t;
}

/// Classic IBVS on the arm, Test 1, stopped after 2 s of simulated time.
std::string shortArm() {
  return std::regex_replace(scenarioText("arm_ibvs_test1.yaml"), std::regex("max_time_s: 60"), "max_time_s: 2");
}

SweepSpec spec(const std::string& text, long runs, std::map<std::string, double> params = {},
               std::vector<std::string> keys = {}, std::vector<std::vector<double>> values = {}) {
  SweepSpec s;
  s.scenario_file_name = "test.yaml";
  s.scenario_text = text;
  s.runs = runs;
  s.seed = 7;
  s.params = std::move(params);
  s.grid_keys = std::move(keys);
  s.grid_values = std::move(values);
  return s;
}

/// runs.csv without its last column (wall_s, the only one that varies between executions).
std::string withoutWallTime(const std::string& csv) {
  std::istringstream in(csv);
  std::string line, out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

std::size_t column(const Sweep& sw, const std::string& name) {
  const auto cols = sw.perturbationColumns();
  const auto it = std::find(cols.begin(), cols.end(), name);
  EXPECT_NE(it, cols.end()) << name;
  return static_cast<std::size_t>(it - cols.begin());
}

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("vservo_sweep_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

struct Output {
  int status;
  std::string text;
};
Output runCli(const std::string& args) {
  const std::string cmd = std::string(VSERVO_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string text;
  std::array<char, 4096> buf;
  while (std::size_t n = fread(buf.data(), 1, buf.size(), p)) text.append(buf.data(), n);
  const int rc = pclose(p);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, text};
}
}  // namespace

TEST(Sweep, RunSeedDependsOnTheSweepSeedGridIndexAndRunOnly) {
  std::set<std::uint64_t> seeds;
  for (std::uint64_t s : {1ULL, 2ULL})
    for (long g = 0; g < 5; ++g)
      for (long r = 0; r < 50; ++r) seeds.insert(runSeed(s, g, r));
  EXPECT_EQ(seeds.size(), 2u * 5u * 50u);  // all distinct
  EXPECT_EQ(runSeed(3, 1, 4), runSeed(3, 1, 4));
  // More runs per point keep the first runs: run (g, r) is the same whatever spec.runs is.
  const std::map<std::string, double> p = {{"kin_mm", 2.0}, {"intrinsics_pct", 3.0}};
  const Sweep a = makeSweep(spec(shortI4r(), 3, p, {"noise_deg"}, {{0.0, 0.2}}));
  const Sweep b = makeSweep(spec(shortI4r(), 5, p, {"noise_deg"}, {{0.0, 0.2}}));
  const PerturbedRun ra = a.perturb(1 * 3 + 2), rb = b.perturb(1 * 5 + 2);
  EXPECT_EQ(ra.record.seed, rb.record.seed);
  EXPECT_EQ(ra.record.perturbation, rb.record.perturbation);
  // Computed in any order, twice: the same perturbation.
  const PerturbedRun again = a.perturb(5);
  EXPECT_EQ(again.record.perturbation, ra.record.perturbation);
  EXPECT_NE(a.perturb(4).record.perturbation, ra.record.perturbation);
}

TEST(Sweep, I4rPerturbationsStayWithinTheirAmplitudesAndAreWhatTheModelGets) {
  const std::map<std::string, double> amp = {{"kin_mm", 3.0},     {"kin_deg", 1.5},       {"radius_mm", 0.5},
                                             {"rack_pct", 2.0},   {"intrinsics_pct", 4.0}, {"cam_mm", 2.0},
                                             {"cam_deg", 0.5},    {"start_mm", 5.0},      {"start_deg", 2.0}};
  const Sweep sw = makeSweep(spec(shortI4r(), 60, amp));
  const Scenario nominal_scenario = parseScenario(shortI4r(), "x.yaml");
  const I4rTask& nominal = std::get<I4rTask>(nominal_scenario.task);
  const auto cols = sw.perturbationColumns();
  std::vector<double> largest(cols.size(), 0.0);
  for (long i = 0; i < 60; ++i) {
    const PerturbedRun pr = sw.perturb(i);
    const std::vector<double>& v = pr.record.perturbation;
    ASSERT_EQ(v.size(), cols.size());
    for (std::size_t k = 0; k < cols.size(); ++k) largest[k] = std::max(largest[k], std::abs(v[k]));
    const I4rTask& t = std::get<I4rTask>(pr.scenario.task);
    const I4rCalibrationError& c = t.calibration_error;
    // Lengths and motor points in mm, within +-3 mm, and exactly the model's offsets.
    EXPECT_NEAR(c.l * 1e3, v[column(sw, "dl_mm")], 1e-9);
    EXPECT_NEAR(c.L * 1e3, v[column(sw, "dL_mm")], 1e-9);
    EXPECT_NEAR(c.H * 1e3, v[column(sw, "dH_mm")], 1e-9);
    EXPECT_NEAR(c.gamma * 1e3, v[column(sw, "dgamma_mm")], 1e-9);
    EXPECT_NEAR(c.motor_points[3].z() * 1e3, v[column(sw, "dP4z_mm")], 1e-9);
    for (const char* name : {"dl_mm", "dL_mm", "dH_mm", "dgamma_mm", "dP1x_mm", "dP2y_mm", "dP4z_mm"})
      EXPECT_LE(std::abs(v[column(sw, name)]), 3.0) << name;
    EXPECT_LE(std::abs(v[column(sw, "dR_mm")]), 0.5);
    EXPECT_NEAR(c.K, nominal.robot.K * v[column(sw, "dK_pct")] / 100.0, 1e-15);
    // Intrinsics: relative to the true values, within 4 %.
    EXPECT_NEAR(c.fx, v[column(sw, "dfx_px")], 1e-12);
    EXPECT_LE(std::abs(c.fx), 0.04 * nominal.camera.fx + 1e-12);
    EXPECT_LE(std::abs(c.v0), 0.04 * nominal.camera.v0 + 1e-12);
    // Motor axes: z_p of legs 1 and 2 tilted by exactly axis12_deg (<= 1.5), still opposite.
    const LegEdgeModel model = c.apply(nominal.robot, nominal.camera, nominal.cMb);
    EXPECT_EQ(model.validate(), "");
    const Vector3d z1 = model.kinematics.legs[0].z_p, z1_true = nominal.robot.legs[0].z_p;
    EXPECT_NEAR(std::atan2(z1.cross(z1_true).norm(), z1.dot(z1_true)) / kRadPerDeg, v[column(sw, "axis12_deg")], 1e-9);
    EXPECT_LE(v[column(sw, "axis12_deg")], 1.5);
    EXPECT_GE(v[column(sw, "axis12_deg")], 0.0);
    EXPECT_NEAR((model.kinematics.legs[0].z_p + model.kinematics.legs[1].z_p).norm(), 0.0, 1e-12);
    const Vector3d z3 = model.kinematics.legs[2].z_p, z3_true = nominal.robot.legs[2].z_p;
    EXPECT_NEAR(std::atan2(z3.cross(z3_true).norm(), z3.dot(z3_true)) / kRadPerDeg, v[column(sw, "axis34_deg")], 1e-9);
    // Camera pose: the model's cMb = cMb * dT, dT within 2 mm per axis and 0.5 deg.
    EXPECT_NEAR(c.camera_pose.translation().x() * 1e3, v[column(sw, "cam_dx_mm")], 1e-9);
    EXPECT_NEAR(rotationAngle(c.camera_pose.linear()) / kRadPerDeg, v[column(sw, "cam_rot_deg")], 1e-9);
    EXPECT_LE(v[column(sw, "cam_rot_deg")], 0.5);
    // Start pose: E within 5 mm per axis, theta within 2 deg.
    EXPECT_NEAR((t.start.E.y() - nominal.start.E.y()) * 1e3, v[column(sw, "start_dy_mm")], 1e-9);
    EXPECT_NEAR((t.start.theta - nominal.start.theta) / kRadPerDeg, v[column(sw, "start_dtheta_deg")], 1e-9);
    EXPECT_LE(std::abs(v[column(sw, "start_dtheta_deg")]), 2.0);
    EXPECT_EQ(v[column(sw, "noise_deg")], 0.2);  // the file's, no noise_deg given
    EXPECT_NE(t.seed, nominal.seed);
  }
  // The draws fill their ranges (60 runs: the largest |value| is above half the amplitude).
  EXPECT_GT(largest[column(sw, "dl_mm")], 1.5);
  EXPECT_GT(largest[column(sw, "axis34_deg")], 0.75);
  EXPECT_GT(largest[column(sw, "dfy_px")], 0.02 * nominal.camera.fy);
  EXPECT_GT(largest[column(sw, "start_dz_mm")], 2.5);
}

TEST(Sweep, NoiseSettingSetsTheNoiseAndScalesTheConvergenceTolerance) {
  const Sweep sw = makeSweep(spec(shortI4r(), 2, {}, {"noise_deg"}, {{0.0, 1.0}}));
  const PerturbedRun r0 = sw.perturb(0), r1 = sw.perturb(3);
  const I4rTask& t0 = std::get<I4rTask>(r0.scenario.task);
  const I4rTask& t1 = std::get<I4rTask>(r1.scenario.task);
  EXPECT_EQ(t0.edge_noise_max_rad, 0.0);
  EXPECT_DOUBLE_EQ(t0.stop.feature_error, 0.02);  // the file's 0.02 kept
  EXPECT_DOUBLE_EQ(t1.edge_noise_max_rad, 1.0 * kRadPerDeg);
  EXPECT_DOUBLE_EQ(t1.stop.feature_error, 0.1);   // 0.1 * noise_deg
  // No amplitudes: the model is the truth.
  EXPECT_EQ(t1.calibration_error.l, 0.0);
  EXPECT_TRUE(t1.calibration_error.camera_pose.isApprox(Pose::Identity(), 0.0));
}

TEST(Sweep, MotorAxisRotationTurnsBothLegsOfItsPairOnly) {
  const Scenario sc = parseScenario(shortI4r(), "x.yaml");
  const I4rTask& t = std::get<I4rTask>(sc.task);
  I4rCalibrationError c;
  c.motor_axis_rotation[1] = Vector3d(0.0, 0.0, 1.0) * (1.0 * kRadPerDeg);  // turn legs 3-4 about z_b
  const LegEdgeModel m = c.apply(t.robot, t.camera, t.cMb);
  EXPECT_EQ(m.validate(), "");
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(m.kinematics.legs[i].z_p.isApprox(t.robot.legs[i].z_p, 0.0)) << i;
    EXPECT_TRUE(m.kinematics.legs[i].e1.isApprox(t.robot.legs[i].e1, 0.0)) << i;
  }
  const Matrix3d Rz = expSO3(Vector3d(0.0, 0.0, 1.0 * kRadPerDeg));
  for (int i = 2; i < 4; ++i) {
    EXPECT_LT((m.kinematics.legs[i].z_p - Rz * t.robot.legs[i].z_p).norm(), 1e-15) << i;
    EXPECT_LT((m.kinematics.legs[i].e1 - Rz * t.robot.legs[i].e1).norm(), 1e-15) << i;
    EXPECT_NEAR(m.kinematics.legs[i].z_p.dot(m.kinematics.legs[i].e1), 0.0, 1e-15);
  }
  EXPECT_GT((m.kinematics.legs[2].z_p - t.robot.legs[2].z_p).norm(), 0.017);  // 1 deg on a unit vector
}

TEST(Sweep, ArmStartPerturbationMovesTheStartCameraByTheDrawnOffsetInItsFrame) {
  const Sweep sw = makeSweep(spec(shortArm(), 20, {{"start_mm", 20.0}, {"start_deg", 5.0}}));
  const Scenario sc = parseScenario(shortArm(), "x.yaml");
  const ArmIbvsTask& nominal = std::get<ArmIbvsTask>(sc.task);
  const Pose bMc0 = nominal.setup.bMc0();
  int valid = 0;
  for (long i = 0; i < 20; ++i) {
    const PerturbedRun pr = sw.perturb(i);
    if (!pr.invalid.empty()) continue;
    ++valid;
    const std::vector<double>& v = pr.record.perturbation;
    const Pose dT = bMc0.inverse() * std::get<ArmIbvsTask>(pr.scenario.task).setup.bMc0();
    EXPECT_NEAR(dT.translation().x() * 1e3, v[column(sw, "start_dx_mm")], 1e-6);
    EXPECT_NEAR(dT.translation().y() * 1e3, v[column(sw, "start_dy_mm")], 1e-6);
    EXPECT_NEAR(dT.translation().z() * 1e3, v[column(sw, "start_dz_mm")], 1e-6);
    EXPECT_NEAR(rotationAngle(dT.linear()) / kRadPerDeg, v[column(sw, "start_rot_deg")], 1e-6);
    for (const char* n : {"start_dx_mm", "start_dy_mm", "start_dz_mm"}) EXPECT_LE(std::abs(v[column(sw, n)]), 20.0);
    EXPECT_LE(v[column(sw, "start_rot_deg")], 5.0);
    EXPECT_GT(v[column(sw, "start_dq_max_deg")], 0.0);
  }
  EXPECT_GE(valid, 15);
}

TEST(Sweep, ArmIntrinsicsAndPixelNoiseReachTheControllersModelAndStartPosesStayAsDrawnBefore) {
  const Scenario sc = parseScenario(shortArm(), "x.yaml");
  const ArmSetup& nominal = std::get<ArmIbvsTask>(sc.task).setup;
  const Sweep both = makeSweep(spec(shortArm(), 10, {{"start_mm", 20.0}, {"intrinsics_pct", 5.0}, {"pixel_noise_px", 0.5}}));
  const Sweep start_only = makeSweep(spec(shortArm(), 10, {{"start_mm", 20.0}}));
  std::set<std::uint64_t> seeds;
  for (long i = 0; i < 10; ++i) {
    const PerturbedRun pr = both.perturb(i), ps = start_only.perturb(i);
    const std::vector<double>& v = pr.record.perturbation;
    const ArmSetup& s = std::get<ArmIbvsTask>(pr.scenario.task).setup;
    // The intrinsics error is what the controller's camera gets, within 5 % of each true value.
    EXPECT_DOUBLE_EQ(s.intrinsics_error.fx, v[column(both, "dfx_px")]);
    EXPECT_DOUBLE_EQ(s.intrinsics_error.v0, v[column(both, "dv0_px")]);
    EXPECT_LE(std::abs(v[column(both, "dfx_px")]), 0.05 * nominal.camera.fx);
    EXPECT_LE(std::abs(v[column(both, "du0_px")]), 0.05 * nominal.camera.u0);
    EXPECT_DOUBLE_EQ(s.modelCamera().u0, nominal.camera.u0 + v[column(both, "du0_px")]);
    EXPECT_DOUBLE_EQ(s.pixel_noise_px, 0.5);
    EXPECT_DOUBLE_EQ(v[column(both, "pixel_noise_px")], 0.5);
    seeds.insert(s.seed);
    EXPECT_EQ(s.render.seed, s.seed);
    // Drawn after the start: the same starts as a start-only sweep.
    for (const char* n : {"start_dx_mm", "start_dy_mm", "start_dz_mm", "start_rot_deg"})
      EXPECT_EQ(v[column(both, n)], ps.record.perturbation[column(start_only, n)]) << n;
    EXPECT_EQ(ps.record.perturbation[column(start_only, "dfx_px")], 0.0);
  }
  EXPECT_EQ(seeds.size(), 10u) << "every run has its own noise seed";
}

TEST(Sweep, APerturbedTaskThatNoLongerValidatesIsAnInvalidRunNotACrash) {
  // 0.3 m off: the square leaves the image (or the arm its reach) in most runs.
  const Sweep arm = makeSweep(spec(shortArm(), 10, {{"start_mm", 300.0}}));
  int invalid = 0;
  for (long i = 0; i < 10; ++i) {
    const PerturbedRun pr = arm.perturb(i);
    if (pr.invalid.empty()) continue;
    ++invalid;
    const RunRecord r = arm.run(i);
    EXPECT_EQ(r.status, "invalid");
    EXPECT_FALSE(r.converged);
    EXPECT_EQ(r.note, pr.invalid);
    EXPECT_NE(r.note.find("initial"), std::string::npos) << r.note;
  }
  EXPECT_GE(invalid, 5);
  // The I4R 2 m off: out of reach.
  const Sweep i4r = makeSweep(spec(shortI4r(), 3, {{"start_mm", 2000.0}}));
  int i4r_invalid = 0;
  for (long i = 0; i < 3; ++i) {
    const RunRecord r = i4r.run(i);
    i4r_invalid += r.status == "invalid";
    if (r.status == "invalid") EXPECT_NE(r.note.find("start"), std::string::npos) << r.note;
  }
  EXPECT_GE(i4r_invalid, 2);
}

TEST(Sweep, SameOutputsWithOneAndTwoThreads) {
  const Sweep sw = makeSweep(spec(shortI4r(), 5, {{"kin_mm", 2.0}, {"intrinsics_pct", 2.0}}, {"noise_deg"}, {{0.0, 0.4}}));
  ExecuteOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const ExecuteResult a = execute(sw, one), b = execute(sw, two);
  ASSERT_FALSE(a.interrupted);
  ASSERT_FALSE(b.interrupted);
  EXPECT_EQ(a.threads, 1);
  EXPECT_EQ(b.threads, 2);
  ASSERT_EQ(a.records.size(), 10u);
  EXPECT_EQ(withoutWallTime(runsCsv(sw, a.records)), withoutWallTime(runsCsv(sw, b.records)));
  EXPECT_EQ(aggregate(sw, a.records, {}, true).dump(), aggregate(sw, b.records, {}, true).dump());
  int converged = 0;
  for (const RunRecord& r : a.records) converged += r.converged;
  EXPECT_GT(converged, 0);  // the comparison is about real runs
  // The arm kind too (2 s of classic IBVS per run).
  const Sweep arm = makeSweep(spec(shortArm(), 3, {{"start_mm", 10.0}, {"start_deg", 2.0}}));
  const ExecuteResult c = execute(arm, one), d = execute(arm, two);
  EXPECT_EQ(withoutWallTime(runsCsv(arm, c.records)), withoutWallTime(runsCsv(arm, d.records)));
}

TEST(Sweep, MergedShardsEqualTheUnshardedSweep) {
  const Sweep sw = makeSweep(spec(shortI4r(), 4, {{"kin_deg", 1.0}, {"cam_mm", 2.0}}, {"noise_deg"}, {{0.1, 0.3}}));
  const fs::path root = scratch("merge");
  ExecuteOptions o;
  o.threads = 2;
  writeOutputs(root / "full", sw, {}, execute(sw, o).records);
  std::vector<fs::path> dirs;
  for (long k : {3, 1, 2}) {
    ExecuteOptions s;
    s.threads = 2;
    s.shard = {k, 3};
    const ExecuteResult r = execute(sw, s);
    for (const RunRecord& rec : r.records) EXPECT_EQ(rec.index % 3, k - 1);
    dirs.push_back(root / ("shard" + std::to_string(k)));
    writeOutputs(dirs.back(), sw, s.shard, r.records);
    const nlohmann::json agg = nlohmann::json::parse(slurp(dirs.back() / "aggregate.json"));
    EXPECT_FALSE(agg["complete"].get<bool>());
  }
  const MergedSweep m = merge(dirs);
  ASSERT_EQ(m.records.size(), 8u);
  writeOutputs(root / "merged", *m.sweep, {}, m.records);
  EXPECT_EQ(slurp(root / "full" / "aggregate.json"), slurp(root / "merged" / "aggregate.json"));
  EXPECT_EQ(slurp(root / "full" / "sweep.json"), slurp(root / "merged" / "sweep.json"));
  EXPECT_EQ(withoutWallTime(slurp(root / "full" / "runs.csv")), withoutWallTime(slurp(root / "merged" / "runs.csv")));
  EXPECT_TRUE(nlohmann::json::parse(slurp(root / "merged" / "aggregate.json"))["complete"].get<bool>());
  fs::remove_all(root);
}

TEST(Sweep, MergeRejectsMissingOverlappingForeignAndUnfinishedShards) {
  const fs::path root = scratch("merge_bad");
  const Sweep sw = makeSweep(spec(shortI4r(), 2, {{"kin_mm", 1.0}}));
  const Sweep other = makeSweep(spec(shortI4r(), 2, {{"kin_mm", 1.5}}));
  auto shard = [&](const Sweep& s, long k, long n, const std::string& name) {
    ExecuteOptions o;
    o.shard = {k, n};
    writeOutputs(root / name, s, o.shard, execute(s, o).records);
    return root / name;
  };
  const fs::path s1 = shard(sw, 1, 2, "s1"), s2 = shard(sw, 2, 2, "s2"), o2 = shard(other, 2, 2, "o2");
  const fs::path t1 = shard(sw, 1, 3, "t1");
  auto message = [](const std::vector<fs::path>& dirs) {
    try {
      merge(dirs);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({s1}).find("missing shard(s) 2/2"), std::string::npos) << message({s1});
  EXPECT_NE(message({s1, s1, s2}).find("overlapping"), std::string::npos);
  EXPECT_NE(message({s1, o2}).find("another sweep"), std::string::npos);
  EXPECT_NE(message({s1, t1}).find("different splits"), std::string::npos);
  EXPECT_NE(message({}).find("no shard folders"), std::string::npos);
  EXPECT_NE(message({root / "nowhere"}).find("not a folder"), std::string::npos);
  EXPECT_EQ(message({s2, s1}), "no error");
  // A shard whose runs.csv lost a row, or that did not finish (no aggregate.json).
  fs::copy(s2, root / "s2cut", fs::copy_options::recursive);
  {
    std::string csv = slurp(root / "s2cut" / "runs.csv");
    csv = csv.substr(0, csv.rfind('\n', csv.size() - 2) + 1);
    std::ofstream(root / "s2cut" / "runs.csv", std::ios::binary) << csv;
  }
  EXPECT_NE(message({s1, root / "s2cut"}).find("0 runs, shard 2/2 has 1"), std::string::npos)
      << message({s1, root / "s2cut"});
  fs::remove(root / "s2cut" / "aggregate.json");
  EXPECT_NE(message({s1, root / "s2cut"}).find("did not finish"), std::string::npos);
  // An edited spec no longer matches its hash.
  {
    std::string j = slurp(s2 / "sweep.json");
    j = std::regex_replace(j, std::regex("\"runs_per_point\": 2"), "\"runs_per_point\": 3");
    fs::create_directories(root / "s2edit");
    fs::copy(s2, root / "s2edit", fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    std::ofstream(root / "s2edit" / "sweep.json", std::ios::binary) << j;
  }
  EXPECT_NE(message({s1, root / "s2edit"}).find("does not match its spec"), std::string::npos);
  fs::remove_all(root);
}

TEST(Sweep, PercentilesAreNearestRankOverFiniteValues) {
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  std::shuffle(v.begin(), v.end(), std::mt19937(3));
  v.push_back(kNaN);
  EXPECT_EQ(nearestRankPercentile(v, 50), 50.0);
  EXPECT_EQ(nearestRankPercentile(v, 90), 90.0);
  EXPECT_EQ(nearestRankPercentile(v, 99), 99.0);
  EXPECT_EQ(nearestRankPercentile(v, 100), 100.0);
  EXPECT_EQ(nearestRankPercentile({4.0, 1.0, 3.0}, 50), 3.0);  // rank ceil(1.5) = 2
  EXPECT_EQ(nearestRankPercentile({7.0}, 99), 7.0);
  EXPECT_TRUE(std::isnan(nearestRankPercentile({kNaN}, 50)));
}

TEST(Sweep, AggregateCountsStatusesAndTakesPercentilesOverConvergedRuns) {
  const Sweep sw = makeSweep(spec(shortI4r(), 4));
  std::vector<RunRecord> recs(4);
  const std::size_t m = sw.metricColumns().size();
  const char* statuses[] = {"converged", "joint_limit", "invalid", "converged"};
  for (long i = 0; i < 4; ++i) {
    recs[i].index = i;
    recs[i].status = statuses[i];
    recs[i].converged = recs[i].status == "converged";
    recs[i].metrics.assign(m, 100.0 + i);  // the failed runs' values must not count
  }
  const nlohmann::json a = aggregate(sw, recs, {}, true);
  const nlohmann::json& p = a["points"][0];
  EXPECT_EQ(p["runs"], 4);
  EXPECT_EQ(p["valid"], 3);
  EXPECT_EQ(p["invalid"], 1);
  EXPECT_EQ(p["converged"], 2);
  EXPECT_DOUBLE_EQ(p["success_rate"].get<double>(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(p["success_rate_all"].get<double>(), 0.5);
  EXPECT_EQ(p["statuses"]["joint_limit"], 1);
  EXPECT_EQ(p["metrics"]["tail_theta_deg"]["n"], 2);
  EXPECT_EQ(p["metrics"]["tail_theta_deg"]["p50"], 100.0);
  EXPECT_EQ(p["metrics"]["tail_theta_deg"]["max"], 103.0);
}

TEST(Sweep, SpecHashChangesWithWhatTheResultsDependOn) {
  const SweepSpec base = spec(shortI4r(), 4, {{"kin_mm", 1.0}}, {"noise_deg"}, {{0.0, 0.2}});
  const std::string h = specHash(base);
  EXPECT_EQ(h.size(), 16u);
  EXPECT_EQ(specHash(spec(shortI4r(), 4, {{"kin_mm", 1.0}}, {"noise_deg"}, {{0.0, 0.2}})), h);
  SweepSpec s = base;
  s.runs = 5;
  EXPECT_NE(specHash(s), h);
  s = base;
  s.seed = 8;
  EXPECT_NE(specHash(s), h);
  s = base;
  s.params["kin_mm"] = 1.1;
  EXPECT_NE(specHash(s), h);
  s = base;
  s.grid_values[0][1] = 0.3;
  EXPECT_NE(specHash(s), h);
  s = base;
  s.scenario_text += "\n# a comment\n";
  EXPECT_NE(specHash(s), h);
  EXPECT_EQ(specHash(specFromJson(specJson(base))), h);
}

TEST(Sweep, BadSpecsAreRejectedNamingTheParameter) {
  auto message = [](const SweepSpec& s) {
    try {
      const Sweep sw = makeSweep(s);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(spec(shortI4r(), 2, {{"kin_cm", 1.0}})).find("kin_cm: unknown parameter"), std::string::npos);
  EXPECT_NE(message(spec(shortI4r(), 2, {{"pixel_noise_px", 1.0}})).find("does not apply to kind i4r"),
            std::string::npos);
  EXPECT_NE(message(spec(shortArm(), 2, {{"kin_mm", 1.0}})).find("kin_mm: does not apply to kind arm_ibvs"),
            std::string::npos);
  EXPECT_NE(message(spec(shortI4r(), 2, {{"kin_mm", -1.0}})).find("kin_mm: must be a finite number >= 0"),
            std::string::npos);
  EXPECT_NE(message(spec(shortI4r(), 0)).find("runs: must be at least 1"), std::string::npos);
  EXPECT_NE(message(spec(shortI4r(), 2, {}, {"start_mm", "start_deg"}, {{1, 2}, {1}})).find("start_deg has 1 values"),
            std::string::npos);
  EXPECT_NE(message(spec(shortI4r(), 2, {{"kin_mm", 1.0}}, {"kin_mm"}, {{1, 2}})).find("both as a fixed value"),
            std::string::npos);
  EXPECT_EQ(message(spec(shortI4r(), 2, {}, {"start_mm", "start_deg"}, {{1, 2}, {1, 2}})), "no error");
  EXPECT_THROW(makeSweep(spec("kind: i4r\nfoo: 1\n", 2)), ScenarioError);
}

TEST(Sweep, ShardsAreParsedAsKOverNFromOne) {
  const Shard s = parseShard("2/8");
  EXPECT_EQ(s.k, 2);
  EXPECT_EQ(s.n, 8);
  EXPECT_TRUE(s.contains(9));
  EXPECT_FALSE(s.contains(8));
  for (const char* bad : {"0/2", "3/2", "2", "a/b", "1/0", "-1/2", "1/2/3", ""})
    EXPECT_THROW(parseShard(bad), InvalidArgument) << bad;
}

TEST(Sweep, AnInterruptedSweepSaysSo) {
  const Sweep sw = makeSweep(spec(shortI4r(), 3));
  std::atomic<bool> stop{true};
  ExecuteOptions o;
  o.interrupt = &stop;
  const ExecuteResult r = execute(sw, o);
  EXPECT_TRUE(r.interrupted);
}

TEST(SweepCli, SweepShardsAndMergeOnTheCommandLine) {
  const fs::path root = scratch("cli");
  fs::create_directories(root);
  const fs::path scen = root / "short_i4r.yaml";
  std::ofstream(scen) << shortI4r();
  const std::string base = "sweep " + scen.string() + " --runs 3 --grid noise_deg=0,0.3 --kin-mm 1 --cam-deg 0.5 ";
  const Output full = runCli(base + "--threads 2 --out " + (root / "full").string());
  ASSERT_EQ(full.status, 0) << full.text;
  // stderr is a pipe here: plain progress lines, and a summary per grid point.
  EXPECT_NE(full.text.find("vservo sweep: 6/6 runs (100%)"), std::string::npos) << full.text;
  EXPECT_NE(full.text.find("noise_deg = 0.3"), std::string::npos) << full.text;
  for (int k : {1, 2})
    ASSERT_EQ(runCli(base + "--shard " + std::to_string(k) + "/2 -q --out " + (root / ("s" + std::to_string(k))).string())
                  .status,
              0);
  const Output m = runCli("merge " + (root / "s2").string() + " " + (root / "s1").string() + " --out " +
                          (root / "merged").string());
  ASSERT_EQ(m.status, 0) << m.text;
  EXPECT_EQ(slurp(root / "full" / "aggregate.json"), slurp(root / "merged" / "aggregate.json"));
  EXPECT_EQ(withoutWallTime(slurp(root / "full" / "runs.csv")), withoutWallTime(slurp(root / "merged" / "runs.csv")));
  // Bad input: exit 2, a message, nothing written.
  struct Bad {
    std::string args, says;
  };
  const std::vector<Bad> bad = {
      {base + "--shard 3/2 --out " + (root / "x").string(), "--shard '3/2': K must be between 1 and N"},
      {base + "--shard two --out " + (root / "x").string(), "expected K/N"},
      {"sweep " + scen.string() + " --grid frob=1,2 --out " + (root / "x").string(), "frob: unknown parameter"},
      {"sweep " + scen.string() + " --grid noise_deg=0,x --out " + (root / "x").string(), "'x' is not a number"},
      {"sweep " + scen.string() + " --pixel-noise-px 1 --out " + (root / "x").string(), "does not apply to kind i4r"},
      {"sweep " + scen.string() + " --kin-mm -1 --out " + (root / "x").string(), "--kin-mm"},
      {"sweep " + scen.string() + " --runs 0 --out " + (root / "x").string(), "--runs"},
      {"sweep " + (root / "none.yaml").string() + " --out " + (root / "x").string(), "no such file"},
      {base + "--out " + (root / "full").string(), "already holds results"},
      {"merge " + (root / "s1").string() + " --out " + (root / "x").string(), "missing shard(s) 2/2"},
      {"merge " + (root / "s1").string() + " " + (root / "s1").string() + " --out " + (root / "x").string(),
       "overlapping"},
      {"merge " + (root / "s1").string() + " " + (root / "s2").string() + " --out " + (root / "merged").string(),
       "already holds results"},
      {"merge " + (root / "s1").string() + " " + (root / "full").string() + " --out " + (root / "x").string(),
       "different splits"},
  };
  for (const Bad& b : bad) {
    const Output o = runCli(b.args);
    EXPECT_EQ(o.status, 2) << b.args << "\n" << o.text;
    EXPECT_NE(o.text.find(b.says), std::string::npos) << b.args << "\n" << o.text;
  }
  EXPECT_FALSE(fs::exists(root / "x"));
  fs::remove_all(root);
}

TEST(SweepCli, HelpListsEveryParameterAndReplayWritesOneRunOfTheSweep) {
  const Output h = runCli("sweep --help");
  EXPECT_EQ(h.status, 0);
  for (const ParameterInfo& p : parameters()) {
    std::string opt = "--" + std::string(p.key);
    std::replace(opt.begin(), opt.end(), '_', '-');
    EXPECT_NE(h.text.find(opt), std::string::npos) << opt;
  }
  EXPECT_NE(h.text.find("--shard"), std::string::npos);
  const fs::path root = scratch("replay");
  fs::create_directories(root);
  const fs::path scen = root / "short_i4r.yaml";
  std::ofstream(scen) << shortI4r();
  const std::string base = "sweep " + scen.string() + " --runs 2 --grid noise_deg=0.2,0.5 --intrinsics-pct 3 ";
  ASSERT_EQ(runCli(base + "-q --out " + (root / "sweep").string()).status, 0);
  const Output r = runCli(base + "--replay 3 --out " + (root / "run3").string());
  ASSERT_LE(r.status, 1) << r.text;
  const nlohmann::json s = nlohmann::json::parse(slurp(root / "run3" / "summary.json"));
  std::istringstream csv(slurp(root / "sweep" / "runs.csv"));
  std::string line;
  for (int i = 0; i < 5; ++i) std::getline(csv, line);  // header + runs 0..3
  EXPECT_EQ(line.rfind("3,1,0.5,1," + std::to_string(s["sweep"]["seed"].get<std::uint64_t>()) + ",", 0), 0u) << line;
  EXPECT_NE(line.find("," + s["status"].get<std::string>() + ","), std::string::npos);
  EXPECT_DOUBLE_EQ(s["edge_noise_max_deg"].get<double>(), 0.5);
  EXPECT_TRUE(fs::exists(root / "run3" / "trajectory.csv"));
  EXPECT_EQ(runCli(base + "--replay 4 --out " + (root / "run4").string()).status, 2);  // runs 0..3
  fs::remove_all(root);
}

/// The hexapod's perturbations: within their amplitudes, exactly what the controller's model gets,
/// and joint_space swaps the controller (docs/hexapod.md, "The sweeps").
TEST(Sweep, HexapodPerturbationsReachTheModelAndJointSpaceSwapsTheController) {
  const std::string text = scenarioText("hexapod_rotation30.yaml");
  const Sweep sw = makeSweep(spec(text, 8, {{"base_mm", 2.0}, {"platform_mm", 3.0}, {"start_mm", 10.0}, {"start_deg", 2.0}},
                                  {"joint_space"}, {{0.0, 1.0}}));
  const Scenario nominal_scenario = parseScenario(text, "x.yaml");
  const HexapodTask& nominal = std::get<HexapodTask>(nominal_scenario.task);
  for (long i = 0; i < 16; ++i) {
    const PerturbedRun pr = sw.perturb(i);
    ASSERT_EQ(pr.invalid, "") << i;
    const std::vector<double>& v = pr.record.perturbation;
    ASSERT_EQ(v.size(), sw.perturbationColumns().size());
    const HexapodTask& t = std::get<HexapodTask>(pr.scenario.task);
    EXPECT_NEAR(t.calibration_error.base_points[2].y() * 1e3, v[column(sw, "db3y_mm")], 1e-9);
    EXPECT_NEAR(t.calibration_error.platform_points[5].z() * 1e3, v[column(sw, "dp6z_mm")], 1e-9);
    EXPECT_LE(std::abs(v[column(sw, "db1x_mm")]), 2.0);
    EXPECT_LE(std::abs(v[column(sw, "dp4y_mm")]), 3.0);
    EXPECT_NEAR((t.start.translation() - nominal.start.translation()).x() * 1e3, v[column(sw, "start_dx_mm")], 1e-9);
    EXPECT_NEAR(rotationAngle(t.start.linear() * nominal.start.linear().transpose()) * kDegPerRad,
                v[column(sw, "start_rot_deg")], 1e-9);
    EXPECT_EQ(t.control == HexapodControl::JointSpace, i >= 8);
    EXPECT_EQ(v[column(sw, "joint_space")], i >= 8 ? 1.0 : 0.0);
  }
  // The leg law lands on the taught goal whatever the model; the joint-space baseline does not.
  const RunRecord leg = sw.run(0, {});
  const RunRecord joint = sw.run(8, {});
  EXPECT_TRUE(leg.converged) << leg.note;
  EXPECT_TRUE(joint.converged) << joint.note;
  const auto cols = sw.metricColumns();
  const auto pos = static_cast<std::size_t>(std::find(cols.begin(), cols.end(), "final_position_mm") - cols.begin());
  EXPECT_LT(leg.metrics[pos], 1e-3);
  EXPECT_GT(joint.metrics[pos], 0.1);
  // joint_space takes 0 or 1 only.
  try {
    makeSweep(spec(text, 1, {{"joint_space", 2.0}}));
    ADD_FAILURE() << "joint_space = 2 was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("joint_space: must be 0 or 1"), std::string::npos) << e.what();
  }
}
