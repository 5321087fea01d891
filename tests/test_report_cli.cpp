// `vservo report DIR`, run as a user would: bad input gives exit status 2 with a message naming
// the problem and writes nothing (an existing report.html stays as it was, no temporary file is
// left); a results folder gives one self-contained report.html holding every run.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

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
fs::path reportScratchDir(const std::string& name) {
  const fs::path p = vservo::testing::scratchPath("vservo_report_test", name);
  fs::create_directories(p);
  return p;
}

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::size_t filesIn(const fs::path& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) ++n;
  return n;
}

const std::string kCsv = "time_s,iteration,feature_error,step_status\n0,0,1.5,ok\n0.1,1,0.5,ok\n";
}  // namespace

TEST(ReportCli, MissingFolderIsBadInput) {
  const fs::path dir = reportScratchDir("missing") / "nope";
  const Output o = runCli("report " + dir.string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("does not exist"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(dir));
}

TEST(ReportCli, FolderWithoutResultsIsBadInputAndWritesNothing) {
  const fs::path dir = reportScratchDir("empty");
  fs::create_directories(dir / "not_a_run");
  write(dir / "not_a_run" / "notes.txt", "x");
  const Output o = runCli("report " + dir.string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("no results"), std::string::npos) << o.text;
  EXPECT_EQ(filesIn(dir), 0u);
}

TEST(ReportCli, MalformedSummaryIsBadInputNamingTheFileAndKeepsTheOldReport) {
  const fs::path dir = reportScratchDir("malformed");
  write(dir / "run_a" / "summary.json", "{\"kind\": \"ibvs\", \"status\": \"converged\"");  // unterminated
  write(dir / "run_a" / "trajectory.csv", kCsv);
  write(dir / "report.html", "OLD");
  const Output o = runCli("report " + dir.string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("run_a/summary.json"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("malformed JSON"), std::string::npos) << o.text;
  EXPECT_EQ(slurp(dir / "report.html"), "OLD");
  EXPECT_EQ(filesIn(dir), 1u);  // no temporary file left
}

TEST(ReportCli, SummaryWithoutKindIsBadInput) {
  const fs::path dir = reportScratchDir("nokind");
  write(dir / "run_a" / "summary.json", "{\"status\": \"converged\"}");
  write(dir / "run_a" / "trajectory.csv", kCsv);
  const Output o = runCli("report " + dir.string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("kind"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(dir / "report.html"));
}

TEST(ReportCli, MissingOrForeignTrajectoryIsBadInput) {
  const fs::path dir = reportScratchDir("notraj");
  write(dir / "run_a" / "summary.json", "{\"kind\": \"ibvs\", \"status\": \"converged\"}");
  Output o = runCli("report " + dir.string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("no trajectory.csv"), std::string::npos) << o.text;
  write(dir / "run_a" / "trajectory.csv", "a,b\n1,2\n");
  o = runCli("report " + dir.string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_NE(o.text.find("time_s"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(dir / "report.html"));
}

TEST(ReportCli, OutputIntoAMissingFolderIsBadInput) {
  const fs::path dir = reportScratchDir("badout");
  write(dir / "run_a" / "summary.json", "{\"kind\": \"ibvs\", \"status\": \"converged\"}");
  write(dir / "run_a" / "trajectory.csv", kCsv);
  const Output o = runCli("report " + dir.string() + " --out " + (dir / "no" / "such" / "r.html").string());
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_FALSE(fs::exists(dir / "no"));
}

TEST(ReportCli, ResultsFolderGivesOneSelfContainedReportWithEveryRun) {
  const fs::path dir = reportScratchDir("good");
  const std::string sc = std::string(VSERVO_SOURCE_DIR) + "/scenarios/ibvs_4pts.yaml";
  ASSERT_EQ(runCli("run " + sc + " --out " + (dir / "ibvs_4pts").string() + " --quiet").status, 0);
  // an unknown kind is still reported (generic view)
  write(dir / "future_kind" / "summary.json", "{\"kind\": \"something_new\", \"status\": \"converged\", \"scenario\": \"fk\"}");
  write(dir / "future_kind" / "trajectory.csv", kCsv);
  const Output o = runCli("report " + dir.string());
  ASSERT_EQ(o.status, 0) << o.text;
  EXPECT_NE(o.text.find("2 runs"), std::string::npos) << o.text;
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("<script id=\"vservo-data\" type=\"application/json\">"), std::string::npos);
  EXPECT_NE(html.find("\"name\":\"ibvs_4pts\""), std::string::npos);
  EXPECT_NE(html.find("\"kind\":\"something_new\""), std::string::npos);
  EXPECT_EQ(html.find("<script src="), std::string::npos);  // nothing loaded from elsewhere
  EXPECT_EQ(html.find("<link "), std::string::npos);
  // exactly one closing tag per script element: the inlined data and code cannot end them early
  std::size_t closes = 0;
  for (std::size_t p = html.find("</script>"); p != std::string::npos; p = html.find("</script>", p + 1)) ++closes;
  EXPECT_EQ(closes, 2u);
}

TEST(ReportCli, LongTrajectoryIsThinnedEvenlyKeepingTheLastRowAndSevenDigits) {
  const fs::path dir = reportScratchDir("thin");
  std::ostringstream csv;
  csv.precision(12);
  csv << "time_s,iteration,x,step_status\n";
  for (int i = 0; i < 2500; ++i) csv << i * 0.01 << "," << i << "," << 0.123456789012 + i << ",ok\n";
  write(dir / "long" / "summary.json", "{\"kind\": \"ibvs\", \"status\": \"converged\"}");
  write(dir / "long" / "trajectory.csv", csv.str());
  ASSERT_EQ(runCli("report " + dir.string() + " --quiet").status, 0);
  const std::string html = slurp(dir / "report.html");
  const std::string open = "<script id=\"vservo-data\" type=\"application/json\">";
  const std::size_t a = html.find(open) + open.size();
  const nlohmann::json data = nlohmann::json::parse(html.substr(a, html.find("</script>", a) - a));
  const nlohmann::json& run = data["runs"][0];
  EXPECT_EQ(run["rows_total"], 2500);
  std::vector<std::string> lines;
  std::istringstream in(run["csv"].get<std::string>());
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines.front(), "time_s,iteration,x,step_status");
  EXPECT_LE(lines.size() - 1, 1001u);  // at most 1000 rows, plus the last one
  EXPECT_GE(lines.size() - 1, 800u);
  EXPECT_EQ(lines[1], "0,0,0.1234568,ok");          // 7 significant digits, text kept
  EXPECT_EQ(lines.back(), "24.99,2499,2499.123,ok");  // the last row is always kept
}
