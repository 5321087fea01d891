// `vservo report` on sweeps and the base scenario's columns of runs.csv, run as a user would
// (docs/report.md, docs/robustness.md): small sweeps (a second or two each) of variants of shipped
// scenarios written into a scratch folder.
//   - runs.csv carries the scenario's own calibration error and noise (scenario_<column>) beside
//     the sweep's perturbations;
//   - `vservo report SWEEP_DIR` gives the sweep's data: the aggregate, the overall success rate,
//     the worst runs, each with a command that replays exactly that run (it is run here and its
//     summary.json compared with the row of runs.csv);
//   - a results folder with runs and a sweep shows both; an unfinished or edited sweep is bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using vservo::testing::runCli;
using vservo::testing::shippedScenario;
using vservo::testing::slurp;

namespace {
fs::path sweepReportDir(const std::string& name) {
  const fs::path p = vservo::testing::scratchPath("vservo_report_sweep", name);
  fs::create_directories(p);
  return p;
}

/// A shipped scenario with `from` replaced by `to` (each must occur once), written to `path`.
fs::path variant(const std::string& shipped, const fs::path& path,
                 const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string text = slurp(shippedScenario(shipped));
  for (const auto& [from, to] : edits) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << shipped << ": no '" << from << "'";
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  std::ofstream(path) << text;
  return path;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
};

Csv readCsv(const fs::path& p) {  // runs.csv: no quoted commas in the columns read here
  Csv c;
  std::istringstream in(slurp(p));
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::stringstream s(l);
    for (std::string x; std::getline(s, x, ',');) f.push_back(x);
    return f;
  };
  std::getline(in, line);
  c.header = split(line);
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < f.size() && i < c.header.size(); ++i) row[c.header[i]] = f[i];
    c.rows.push_back(row);
  }
  return c;
}

std::size_t column(const Csv& c, const std::string& name) {
  return static_cast<std::size_t>(std::find(c.header.begin(), c.header.end(), name) - c.header.begin());
}

nlohmann::json reportData(const fs::path& html_path) {
  const std::string html = slurp(html_path);
  const std::string open = "<script id=\"vservo-data\" type=\"application/json\">";
  const std::size_t a = html.find(open);
  if (a == std::string::npos) return {};
  const std::size_t b = a + open.size();
  return nlohmann::json::parse(html.substr(b, html.find("</script>", b) - b));
}

/// The shipped free-camera task with a budget of 1700 iterations: the file's start converges in
/// 1694, so perturbed starts either converge or run out of iterations (or no longer validate).
fs::path shortIbvs(const fs::path& dir) {
  return variant("ibvs_4pts.yaml", dir / "ibvs_short.yaml", {{"max_iterations: 3000", "max_iterations: 1700"}});
}
const std::string kShortSweep = " --runs 4 --grid start_mm=0,100 --start-deg 10 --no-progress --quiet";
}  // namespace

TEST(ReportSweep, RunsCsvPutsTheScenariosOwnCalibrationErrorAndNoiseBesideThePerturbations) {
  const fs::path dir = sweepReportDir("columns");
  // I4R: the file's calibration error and edge noise, and a kinematic amplitude for the sweep.
  const fs::path i4r = variant("i4r_paper_noise02.yaml", dir / "i4r_calib.yaml",
                               {{"controller:\n", "calibration_error:\n  l_mm: 1.5\n  camera: {fx_px: 4}\n"
                                                  "  camera_pose: {translation_mm: [0, 0, 2], rpy_deg: [0, 0, 0]}\n"
                                                  "controller:\n"}});
  ASSERT_EQ(runCli("sweep " + i4r.string() + " --runs 2 --kin-mm 1 --out " + (dir / "i4r").string() +
                   " --no-progress --quiet")
                .status,
            0);
  const Csv c = readCsv(dir / "i4r" / "runs.csv");
  ASSERT_EQ(c.rows.size(), 2u);
  // beside the perturbation columns: after the last of them, before status
  const std::size_t noise = column(c, "noise_deg"), first = column(c, "scenario_dl_mm"), status = column(c, "status");
  ASSERT_LT(first, c.header.size()) << "no scenario_dl_mm column";
  EXPECT_EQ(first, noise + 1);
  EXPECT_EQ(c.header[status - 1], "scenario_noise_deg");
  for (const char* col : {"scenario_dL_mm", "scenario_dH_mm", "scenario_dgamma_mm", "scenario_dP1x_mm", "scenario_dP4z_mm",
                          "scenario_axis12_deg", "scenario_axis34_deg", "scenario_dR_mm", "scenario_dK_pct",
                          "scenario_dfy_px", "scenario_du0_px", "scenario_dv0_px", "scenario_cam_dx_mm",
                          "scenario_cam_dy_mm", "scenario_cam_rot_deg"}) {
    const std::size_t k = column(c, col);
    ASSERT_LT(k, c.header.size()) << col;
    EXPECT_GT(k, noise) << col;
    EXPECT_LT(k, status) << col;
  }
  for (const auto& row : c.rows) {
    EXPECT_DOUBLE_EQ(std::stod(row.at("scenario_dl_mm")), 1.5);
    EXPECT_DOUBLE_EQ(std::stod(row.at("scenario_dfx_px")), 4.0);
    EXPECT_NEAR(std::stod(row.at("scenario_cam_dz_mm")), 2.0, 1e-9);
    EXPECT_DOUBLE_EQ(std::stod(row.at("scenario_noise_deg")), 0.2);
    EXPECT_DOUBLE_EQ(std::stod(row.at("scenario_dL_mm")), 0.0);
    EXPECT_DOUBLE_EQ(std::stod(row.at("scenario_cam_rot_deg")), 0.0);
    // the sweep's own draw stays in its column, within its amplitude
    const double dl = std::stod(row.at("dl_mm"));
    EXPECT_LE(std::abs(dl), 1.0);
    EXPECT_NE(dl, 0.0);
    EXPECT_DOUBLE_EQ(std::stod(row.at("noise_deg")), 0.2);  // the noise the run had (the file's)
  }
  // Arm: the controller's intrinsics error and the pixel noise of the file.
  const fs::path arm = variant("arm_ibvs_test1.yaml", dir / "arm_calib.yaml",
                               {{"\nsimulation:\n", "\ncalibration_error:\n  camera: {fx_px: 3, v0_px: -2}\n"
                                                    "  hand_eye: {translation_mm: [1, -2, 0.5], thetau_deg: [0, 0, 3]}\n"
                                                    "simulation:\n  pixel_noise_px: 0.05\n"}});
  ASSERT_EQ(runCli("sweep " + arm.string() + " --runs 1 --intrinsics-pct 1 --out " + (dir / "arm").string() +
                   " --no-progress --quiet")
                .status,
            0);
  const Csv a = readCsv(dir / "arm" / "runs.csv");
  ASSERT_EQ(a.rows.size(), 1u);
  EXPECT_EQ(column(a, "scenario_dfx_px"), column(a, "hand_eye_rot_deg") + 1);  // after the last perturbation
  EXPECT_DOUBLE_EQ(std::stod(a.rows[0].at("scenario_dfx_px")), 3.0);
  EXPECT_DOUBLE_EQ(std::stod(a.rows[0].at("scenario_dfy_px")), 0.0);
  EXPECT_DOUBLE_EQ(std::stod(a.rows[0].at("scenario_dv0_px")), -2.0);
  EXPECT_DOUBLE_EQ(std::stod(a.rows[0].at("scenario_pixel_noise_px")), 0.05);
  // the file's hand-eye error beside the sweep's hand_eye_* columns (zero here: not perturbed)
  EXPECT_NEAR(std::stod(a.rows[0].at("scenario_hand_eye_dx_mm")), 1.0, 1e-9);
  EXPECT_NEAR(std::stod(a.rows[0].at("scenario_hand_eye_dy_mm")), -2.0, 1e-9);
  EXPECT_NEAR(std::stod(a.rows[0].at("scenario_hand_eye_dz_mm")), 0.5, 1e-9);
  EXPECT_NEAR(std::stod(a.rows[0].at("scenario_hand_eye_rot_deg")), 3.0, 1e-9);
  EXPECT_DOUBLE_EQ(std::stod(a.rows[0].at("hand_eye_rot_deg")), 0.0);
  EXPECT_EQ(column(a, "scenario_hand_eye_rot_deg") + 1, column(a, "status"));
  EXPECT_NE(std::stod(a.rows[0].at("dfx_px")), 0.0);  // the sweep's 1 % draw, beside the file's 3 px
}

TEST(ReportSweep, ASweepFolderGetsItsPageWithTheWorstRunsAndCommandsThatReplayThem) {
  const fs::path dir = sweepReportDir("page");
  const fs::path sweep = dir / "sweep";
  ASSERT_EQ(runCli("sweep " + shortIbvs(dir).string() + kShortSweep + " --out " + sweep.string()).status, 0);
  const auto o = runCli("report " + sweep.string());
  ASSERT_EQ(o.status, 0) << o.text;
  EXPECT_NE(o.text.find("1 sweeps"), std::string::npos) << o.text;
  const nlohmann::json data = reportData(sweep / "report.html");
  ASSERT_EQ(data["sweeps"].size(), 1u);
  EXPECT_TRUE(data["runs"].empty());
  const nlohmann::json& s = data["sweeps"][0];
  EXPECT_EQ(s["name"], "sweep");
  EXPECT_EQ(s["kind"], "ibvs");
  ASSERT_EQ(s["aggregate"]["points"].size(), 2u);

  // The overall numbers agree with runs.csv.
  const Csv c = readCsv(sweep / "runs.csv");
  ASSERT_EQ(c.rows.size(), 8u);
  long converged = 0, invalid = 0;
  for (const auto& row : c.rows) {
    converged += row.at("converged") == "1";
    invalid += row.at("status") == "invalid";
  }
  ASSERT_GT(converged, 0);
  ASSERT_LT(converged + invalid, 8) << "the sweep needs runs that ran and did not converge";
  EXPECT_EQ(s["overall"]["runs"], 8);
  EXPECT_EQ(s["overall"]["converged"], converged);
  EXPECT_EQ(s["overall"]["invalid"], invalid);
  EXPECT_DOUBLE_EQ(s["overall"]["success_rate"].get<double>(), static_cast<double>(converged) / (8 - invalid));
  EXPECT_EQ(s["scenario_values"][0]["column"], "scenario_pixel_noise_px");

  // The worst runs: those that did not converge first, then the invalid ones, then converged.
  const nlohmann::json& worst = s["worst"];
  ASSERT_EQ(worst.size(), 8u);
  std::vector<int> rank;
  for (const auto& w : worst)
    rank.push_back(w["converged"].get<bool>() ? 2 : w["status"] == "invalid" ? 1 : 0);
  EXPECT_TRUE(std::is_sorted(rank.begin(), rank.end()));
  EXPECT_EQ(worst[0]["status"], "max_iterations");

  // The first one's command replays exactly that run (the same spec, index, status and error).
  const nlohmann::json& w = worst[0];
  const long index = w["index"].get<long>();
  const std::string command = w["command"].get<std::string>();
  EXPECT_NE(command.find(" --replay " + std::to_string(index) + " "), std::string::npos) << command;
  const std::string out_dir = (fs::absolute(sweep) / ("replay_" + std::to_string(index))).lexically_normal().string();
  EXPECT_NE(command.find("--out " + out_dir), std::string::npos) << command;
  const auto r = vservo::testing::runCli(command.substr(command.find(" sweep ") + 1));
  EXPECT_EQ(r.status, 1) << command << "\n" << r.text;  // ran, did not converge
  const nlohmann::json replayed = nlohmann::json::parse(slurp(fs::path(out_dir) / "summary.json"));
  EXPECT_EQ(replayed["sweep"]["spec_hash"], s["sweep"]["spec_hash"]);
  EXPECT_EQ(replayed["sweep"]["index"], index);
  EXPECT_EQ(replayed["status"], w["status"]);
  const double px = w["metrics"]["final_error_px"].get<double>();
  EXPECT_NEAR(replayed["final_feature_error_px_max"].get<double>(), px, 1e-8 * std::abs(px));

  // The report of the sweep folder now shows the replayed run too, and opens on the sweep.
  ASSERT_EQ(runCli("report " + sweep.string() + " --quiet").status, 0);
  const nlohmann::json again = reportData(sweep / "report.html");
  ASSERT_EQ(again["runs"].size(), 1u);
  EXPECT_EQ(again["runs"][0]["name"], "replay_" + std::to_string(index));
  EXPECT_EQ(again["sweeps"][0]["worst"][0]["replay_folder"], "replay_" + std::to_string(index));
}

TEST(ReportSweep, AResultsFolderWithRunsAndASweepShowsBoth) {
  const fs::path dir = sweepReportDir("both");
  ASSERT_EQ(runCli("run " + shippedScenario("ibvs_4pts.yaml") + " --out " + (dir / "results" / "ibvs").string() +
                   " --quiet")
                .status,
            0);
  ASSERT_EQ(runCli("sweep " + shippedScenario("ibvs_4pts.yaml") + " --runs 2 --out " +
                   (dir / "results" / "ibvs_sweep").string() + " --no-progress --quiet")
                .status,
            0);
  ASSERT_EQ(runCli("sweep " + shippedScenario("ibvs_4pts.yaml") + " --runs 2 --replay 1 --out " +
                   (dir / "results" / "ibvs_sweep" / "replay_1").string() + " --quiet")
                .status,
            0);
  const auto o = runCli("report " + (dir / "results").string());
  ASSERT_EQ(o.status, 0) << o.text;
  EXPECT_NE(o.text.find("2 runs, 1 sweeps"), std::string::npos) << o.text;
  const nlohmann::json data = reportData(dir / "results" / "report.html");
  ASSERT_EQ(data["runs"].size(), 2u);
  EXPECT_EQ(data["runs"][0]["name"], "ibvs");
  EXPECT_EQ(data["runs"][1]["name"], "ibvs_sweep/replay_1");  // a replay is named inside its sweep
  ASSERT_EQ(data["sweeps"].size(), 1u);
  EXPECT_EQ(data["sweeps"][0]["name"], "ibvs_sweep");
  EXPECT_EQ(data["sweeps"][0]["overall"]["converged"], 2);
}

TEST(ReportSweep, AnUnfinishedOrEditedSweepIsBadInputAndWritesNothing) {
  const fs::path dir = sweepReportDir("bad");
  const fs::path sweep = dir / "sweep";
  ASSERT_EQ(runCli("sweep " + shippedScenario("ibvs_4pts.yaml") + " --runs 1 --out " + sweep.string() +
                   " --no-progress --quiet")
                .status,
            0);
  fs::rename(sweep / "aggregate.json", dir / "aggregate.json");
  auto o = runCli("report " + sweep.string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("did not finish"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(sweep / "report.html"));
  fs::rename(dir / "aggregate.json", sweep / "aggregate.json");
  std::string j = slurp(sweep / "sweep.json");
  j.replace(j.find("\"runs_per_point\": 1"), 19, "\"runs_per_point\": 2");
  std::ofstream(sweep / "sweep.json", std::ios::binary) << j;
  o = runCli("report " + sweep.string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("spec_hash"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(sweep / "report.html"));
}

TEST(ReportCli, PlanningRunsCarryTheirRowsPerStageCountedOverTheWholeTrajectory) {
  const fs::path dir = sweepReportDir("stages");
  ASSERT_EQ(runCli("run " + shippedScenario("planning_test1.yaml") + " --out " + (dir / "p1").string() + " --quiet")
                .status,
            0);
  ASSERT_EQ(runCli("report " + dir.string() + " --quiet").status, 0);
  const nlohmann::json run = reportData(dir / "report.html")["runs"][0];
  const Csv c = readCsv(dir / "p1" / "trajectory.csv");
  std::map<std::string, long> counts;
  for (const auto& row : c.rows) ++counts[row.at("stage")];
  ASSERT_TRUE(run.contains("stage_rows"));
  EXPECT_EQ(run["stage_rows"].size(), counts.size());
  for (const auto& [stage, n] : counts) EXPECT_EQ(run["stage_rows"][stage], n) << "stage " << stage;
  EXPECT_FALSE(run["stage_rows"].contains("4"));  // Test 1 converges at the end of its plan
  EXPECT_EQ(run["summary"]["aibvs"]["frames"], 0);
}
