// The command-line program, run as a user would: exit statuses, messages, files written.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using Output = vservo::testing::CliOutput;
using vservo::testing::runCli;
using vservo::testing::slurp;

namespace {
fs::path scratch(const std::string& name) {
  const fs::path p = vservo::testing::scratchPath("vservo_cli_test", name);
  return p;
}

std::string scenario(const std::string& name) { return vservo::testing::shippedScenario(name); }

}  // namespace

TEST(Cli, VersionAndHelp) {
  const Output v = runCli("--version");
  EXPECT_EQ(v.status, 0);
  EXPECT_NE(v.text.find("vservo 0."), std::string::npos) << v.text;
  EXPECT_EQ(runCli("--help").status, 0);
  const Output h = runCli("run --help");
  EXPECT_EQ(h.status, 0);
  EXPECT_NE(h.text.find("--out"), std::string::npos);
}

TEST(Cli, UnknownOptionIsBadInput) { EXPECT_EQ(runCli("run --frobnicate").status, 2); }

TEST(Cli, NominalScenarioConvergesAndWritesBothFiles) {
  const fs::path out = scratch("nominal");
  const Output o = runCli("run " + scenario("ibvs_4pts.yaml") + " --out " + out.string());
  EXPECT_EQ(o.status, 0) << o.text;
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_TRUE(summary["converged"].get<bool>());
  EXPECT_EQ(summary["status"], "converged");
  EXPECT_LT(summary["final_feature_error"].get<double>(), 1e-6);
  for (const char* key : {"scenario", "iterations", "sim_time_s", "final_position_error_m",
                          "final_rotation_error_deg"})
    EXPECT_TRUE(summary.contains(key)) << key;
  const std::string csv = slurp(out / "trajectory.csv");
  EXPECT_EQ(csv.rfind("time_s,iteration,x1,y1", 0), 0u);
  for (const char* col : {"feature_error", "cam_x_m", "vx_m_s", "wz_rad_s"})
    EXPECT_NE(csv.substr(0, csv.find('\n')).find(col), std::string::npos) << col;
  // Only the two result files: no temporary left behind.
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(out)) files += e.is_regular_file();
  EXPECT_EQ(files, 2u);
  fs::remove_all(out);
}

TEST(Cli, Rotation180ReportsNonConvergenceWithExitStatusOne) {
  const fs::path out = scratch("rot180");
  const Output o = runCli("run " + scenario("ibvs_rot180.yaml") + " --out " + out.string());
  EXPECT_EQ(o.status, 1) << o.text;
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_FALSE(summary["converged"].get<bool>());
  fs::remove_all(out);
}

TEST(Cli, BadScenarioExitsWithTwoAndWritesNothing) {
  const fs::path dir = scratch("bad");
  fs::create_directories(dir);
  const fs::path bad = dir / "bad.yaml";
  std::string text = slurp(scenario("ibvs_4pts.yaml"));
  text.replace(text.find("dt_s: 0.01"), 10, "dt_s: -1");
  std::ofstream(bad) << text;
  const fs::path out = dir / "out";
  const Output o = runCli("run " + bad.string() + " --out " + out.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.text.find(bad.string() + ":"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("simulation.dt_s: must be > 0"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(dir);
}

TEST(Cli, ExistingResultsAreNotOverwrittenWithoutFlag) {
  const fs::path out = scratch("existing");
  fs::create_directories(out);
  std::ofstream(out / "summary.json") << "{\"keep\": true}\n";
  const Output o = runCli("run " + scenario("ibvs_4pts.yaml") + " --out " + out.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.text.find("--overwrite"), std::string::npos) << o.text;
  EXPECT_EQ(slurp(out / "summary.json"), "{\"keep\": true}\n");
  EXPECT_EQ(runCli("run " + scenario("ibvs_4pts.yaml") + " --out " + out.string() + " --overwrite").status, 0);
  fs::remove_all(out);
}

TEST(Cli, OutputPathThatIsAFileIsBadInput) {
  const fs::path f = scratch("afile");
  std::ofstream(f) << "x";
  const Output o = runCli("run " + scenario("ibvs_4pts.yaml") + " --out " + f.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.text.find("is not a folder"), std::string::npos) << o.text;
  fs::remove(f);
}

TEST(Cli, RunPrintsWhenItConvergedAndAfterHowManyFrames) {
  const fs::path out = scratch("runline");
  const Output o = runCli("run " + scenario("ibvs_4pts.yaml") + " --out " + out.string());
  EXPECT_EQ(o.status, 0) << o.text;
  EXPECT_NE(o.text.find("ibvs_4pts: converged at t = "), std::string::npos) << o.text;
  EXPECT_NE(o.text.find(" frames), final error "), std::string::npos) << o.text;
  EXPECT_EQ(o.text.find("iterations"), std::string::npos) << o.text;
  fs::remove_all(out);
}

TEST(Cli, CheckPrintsTheArmsStartAndGoalWithTheNearestBounds) {
  const Output o = runCli("check " + scenario("arm_ibvs_test1.yaml"));
  EXPECT_EQ(o.status, 0) << o.text;
  for (const char* line :
       {"start (initial):", "reachable: yes, IK branch (shoulder +1, elbow +1, wrist +1)",
        "joint margin: joint 5 has 60.4 deg to its maximum 120 deg (q = 59.6 deg)",
        "wrist: 59.6 deg from its singularity", "workspace: nearest bound: distance from the centre 0.469 m",
        "nearest the image border: point 3, 21.36 px from the bottom border", "goal (desired):",
        "on the start's IK branch", "nothing near a bound"})
    EXPECT_NE(o.text.find(line), std::string::npos) << line << "\n" << o.text;
}

TEST(Cli, CheckPrintsTheI4rRodsAndFlagsAJointNearItsLimit) {
  const fs::path dir = scratch("check_i4r");
  fs::create_directories(dir);
  std::string text = slurp(scenario("i4r_paper.yaml"));
  // The goal's joint 1 is at 16.66 deg: a range starting at 15 deg leaves it 1.66 deg.
  text += "robot:\n  joint_range_deg: [15, 90]\n";
  std::ofstream(dir / "near.yaml") << text;
  const Output ok = runCli("check " + scenario("i4r_paper.yaml"));
  EXPECT_EQ(ok.status, 0) << ok.text;
  EXPECT_NE(ok.text.find("least visible: rod 2 of leg 3, 388.2 px"), std::string::npos) << ok.text;
  EXPECT_NE(ok.text.find("nothing near a bound"), std::string::npos) << ok.text;
  const Output near = runCli("check " + (dir / "near.yaml").string());
  EXPECT_EQ(near.status, 0) << near.text;
  EXPECT_NE(near.text.find("joint 1 has 1.66 deg to its minimum 15 deg  <- near"), std::string::npos) << near.text;
  EXPECT_NE(near.text.find("1 quantity is near a bound"), std::string::npos) << near.text;
  fs::remove_all(dir);
}

TEST(Cli, CheckOfAFileThatDoesNotLoadPrintsTheLoadErrorWithStatusTwo) {
  const std::string bad = std::string(VSERVO_SOURCE_DIR) + "/tests/data/bad_scenarios/arm_ibvs_desired_below_mounting_plane.yaml";
  const Output o = runCli("check " + bad);
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("desired"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("workspace.elevation_deg"), std::string::npos) << o.text;
}

TEST(Cli, TheWorkedArmExampleOfTheDocsChecksAndConverges) {
  // docs/scenarios.md, "Worked example: your own arm task from a camera pose": the two commands.
  const std::string file = std::string(VSERVO_SOURCE_DIR) + "/examples/scenarios/my_arm_task.yaml";
  const Output c = runCli("check " + file);
  EXPECT_EQ(c.status, 0) << c.text;
  EXPECT_NE(c.text.find("reachable: yes, IK branch"), std::string::npos) << c.text;
  EXPECT_NE(c.text.find("on the start's IK branch"), std::string::npos) << c.text;
  const fs::path out = scratch("my_arm_task");
  const Output r = runCli("run " + file + " --out " + out.string());
  EXPECT_EQ(r.status, 0) << r.text;
  EXPECT_NE(r.text.find("my_arm_task: converged at t = "), std::string::npos) << r.text;
  fs::remove_all(out);
}

// ------------------------------------------------------------------ issue 25, L5 and L6

namespace {
/// A copy of a shipped scenario with `from` replaced by `to`, in `dir`.
fs::path editedScenario(const std::string& shipped, const std::string& from, const std::string& to, const fs::path& dir) {
  std::string text = slurp(scenario(shipped));
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  fs::create_directories(dir);
  const fs::path p = dir / shipped;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}
}  // namespace

// L6: docs/cli.md says summary.json's message says what ended a run; arm_ibvs summaries had none.
TEST(Cli, EverySummaryHasAMessageSayingWhatEndedTheRun) {
  for (const char* name : {"ibvs_4pts.yaml", "ibvs_rot180.yaml", "i4r_paper.yaml", "arm_ibvs_test1.yaml", "arm_ibvs_test3.yaml"}) {
    const fs::path out = scratch(std::string("message_") + name);
    const Output o = runCli("run " + scenario(name) + " --out " + out.string() + " -q");
    EXPECT_LE(o.status, 1) << name << "\n" << o.text;
    const auto s = nlohmann::json::parse(slurp(out / "summary.json"));
    ASSERT_TRUE(s.contains("message")) << name;
    ASSERT_TRUE(s["message"].is_string()) << name;
    EXPECT_FALSE(s["message"].get<std::string>().empty()) << name;
    if (std::string(name) == "arm_ibvs_test3.yaml")  // the bound that stopped it
      EXPECT_NE(s["message"].get<std::string>().find("joint 5 has"), std::string::npos) << s["message"];
    fs::remove_all(out);
  }
}

// L5: 1766 of 1801 solves failed from t = 1.17 s and the run went on to max_iterations with an
// empty message and last_step_status ok. Solves that cannot converge in 2 IPOPT iterations fail
// from the first frame here.
TEST(Cli, PredictiveRunWhoseSolvesKeepFailingEndsFailedAndSaysSo) {
  const fs::path dir = scratch("predictive_failing");
  const fs::path sc = editedScenario("predictive_test1.yaml", "  point_weight: 10", "  solver: {max_iterations: 2}\n  point_weight: 10", dir);
  const Output o = runCli("run " + sc.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(o.status, 1) << o.text;
  const auto s = nlohmann::json::parse(slurp(dir / "out" / "summary.json"));
  EXPECT_EQ(s["status"], "failed") << s.dump(1);
  const std::string m = s["message"].get<std::string>();
  EXPECT_NE(m.find("the predictive controller's solves failed 30 times in a row from t = 0 s (IPOPT: "
                   "Maximum_Iterations_Exceeded; 30 of 30 solves failed): the run ends and the arm is stopped"),
            std::string::npos)
      << m;
  EXPECT_LT(s["sim_time_s"].get<double>(), 10.0) << m;
  EXPECT_GE(s["predictive"]["max_consecutive_unsolved"].get<long>(), 30);
  EXPECT_NE(o.text.find(m), std::string::npos) << "the run's line ends with the message:\n" << o.text;
  fs::remove_all(dir);
}
