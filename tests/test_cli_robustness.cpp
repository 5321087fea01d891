// The command line against bad arguments, unusable output folders and signals (docs/cli.md,
// docs/robustness.md). The tests run as root in CI: a folder is "not writable" only where even
// root cannot write (sysfs, an immutable folder); each such test checks its premise first and is
// skipped when the machine does not provide it.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using Output = vservo::testing::CliOutput;
using vservo::testing::runCli;
using vservo::testing::slurp;

extern char** environ;

namespace {

fs::path cliScratchDir(const std::string& name) {
  const fs::path p = vservo::testing::scratchPath("vservo_clirob", name);
  return p;
}

std::string scenario(const std::string& name) { return vservo::testing::shippedScenario(name); }
std::string longRun(const std::string& name) {
  return std::string(VSERVO_SOURCE_DIR) + "/tests/data/interrupt/" + name;
}

std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

// ------------------------------------------------------------------ arguments

TEST(CliArguments, EveryBadArgumentExitsWithTwoAndWritesNothing) {
  const fs::path out = cliScratchDir("args");
  const std::string sc = scenario("ibvs_4pts.yaml"), o = " --out " + out.string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"run " + sc + o + " --frobnicate", "--frobnicate"},
      {"run " + sc + " extra.yaml" + o, "extra.yaml"},
      {"run " + sc, "--out is required"},
      {"run" + o, "scenario is required"},
      {"run " + sc + o + " --save-frames --frames-every 0", "--frames-every"},
      {"run " + sc + o + " --save-frames --frames-every many", "--frames-every"},
      {"run " + sc + o + " --save-frames --frames-every 2.5", "--frames-every"},
      {"run " + sc + o + " --frames-every 2", "--frames-every requires --save-frames"},
      {"", "A subcommand is required"},
      {"fly " + sc, "A subcommand is required"},
  };
  for (const auto& [args, message] : cases) {
    const Output r = runCli(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.text;
    EXPECT_TRUE(contains(r.text, message)) << args << "\n" << r.text;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
}

// ------------------------------------------------------------------ output folder

TEST(CliOutputFolder, MissingFolderIsCreatedWithItsParents) {
  const fs::path root = cliScratchDir("missing");
  const fs::path out = root / "a" / "b" / "c";
  const Output r = runCli("run " + scenario("ibvs_4pts.yaml") + " --out " + out.string() + " --quiet");
  EXPECT_EQ(r.status, 0) << r.text;
  EXPECT_EQ(entries(out), (std::vector<std::string>{"summary.json", "trajectory.csv"}));
  fs::remove_all(root);
}

TEST(CliOutputFolder, NonEmptyFolderIsRefusedWithoutOverwriteAndItsFilesAreKept) {
  const fs::path out = cliScratchDir("nonempty");
  fs::create_directories(out);
  std::ofstream(out / "notes.txt") << "mine\n";
  Output r = runCli("run " + scenario("ibvs_4pts.yaml") + " --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.text;
  EXPECT_TRUE(contains(r.text, "vservo: --out: '" + out.string() + "' is not empty (it holds 'notes.txt'); pass --overwrite"))
      << r.text;
  EXPECT_EQ(entries(out), (std::vector<std::string>{"notes.txt"}));
  r = runCli("run " + scenario("ibvs_4pts.yaml") + " --out " + out.string() + " --overwrite --quiet");
  EXPECT_EQ(r.status, 0) << r.text;
  EXPECT_EQ(entries(out), (std::vector<std::string>{"notes.txt", "summary.json", "trajectory.csv"}));
  EXPECT_EQ(slurp(out / "notes.txt"), "mine\n");
  fs::remove_all(out);
}

TEST(CliOutputFolder, FolderWithResultsIsReplacedOnlyWithOverwrite) {
  const fs::path out = cliScratchDir("results");
  ASSERT_EQ(runCli("run " + scenario("ibvs_rot180.yaml") + " --out " + out.string() + " -q").status, 1);
  const std::string first = slurp(out / "summary.json");
  Output r = runCli("run " + scenario("ibvs_4pts.yaml") + " --out " + out.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.text, "already holds results (summary.json); pass --overwrite")) << r.text;
  EXPECT_EQ(slurp(out / "summary.json"), first);
  EXPECT_EQ(runCli("run " + scenario("ibvs_4pts.yaml") + " --out " + out.string() + " --overwrite -q").status, 0);
  EXPECT_EQ(nlohmann::json::parse(slurp(out / "summary.json"))["scenario"], "ibvs_4pts");
  EXPECT_EQ(entries(out), (std::vector<std::string>{"summary.json", "trajectory.csv"}));
  fs::remove_all(out);
}

TEST(CliOutputFolder, AFileOnThePathIsNotAFolder) {
  const fs::path f = cliScratchDir("afile");
  std::ofstream(f) << "x";
  const Output r = runCli("run " + scenario("ibvs_4pts.yaml") + " --out " + (f / "sub").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.text, "vservo: --out: '" + f.string() + "' is not a folder")) << r.text;
  fs::remove(f);
}

TEST(CliOutputFolder, FolderThatCannotBeCreatedEvenByRootIsBadInputBeforeTheRun) {
  const fs::path out = fs::path("/sys") / ("vservo_test_" + std::to_string(::getpid()));
  std::error_code ec;
  if (fs::create_directory(out, ec)) {  // not sysfs here: the premise does not hold
    fs::remove(out, ec);
    GTEST_SKIP() << "/sys is writable on this machine";
  }
  // A long run: the check must come before it (the command returns at once).
  const auto t0 = std::chrono::steady_clock::now();
  const Output r = runCli("run " + longRun("ibvs_long.yaml") + " --out " + out.string());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status, 2) << r.text;
  EXPECT_TRUE(contains(r.text, "vservo: --out: cannot create '" + out.string() + "'")) << r.text;
  EXPECT_LT(seconds, 30.0) << "the run was not skipped";
}

TEST(CliOutputFolder, ExistingFolderThatEvenRootCannotWriteIsBadInputBeforeTheRun) {
  const fs::path out = cliScratchDir("immutable");
  fs::create_directories(out);
  const bool immutable = std::system(("chattr +i '" + out.string() + "' 2>/dev/null").c_str()) == 0;
  const bool writable = [&] {
    std::ofstream probe(out / "probe");
    return probe.good();
  }();
  if (!immutable || writable) {
    std::system(("chattr -i '" + out.string() + "' 2>/dev/null").c_str());
    fs::remove_all(out);
    GTEST_SKIP() << "chattr +i is not supported here (filesystem or capabilities)";
  }
  for (const char* flag : {"", " --overwrite"}) {
    const Output r = runCli("run " + longRun("ibvs_long.yaml") + " --out " + out.string() + flag);
    EXPECT_EQ(r.status, 2) << r.text;
    EXPECT_TRUE(contains(r.text, "vservo: --out: '" + out.string() + "' is not writable: Operation not permitted"))
        << r.text;
  }
  std::system(("chattr -i '" + out.string() + "'").c_str());
  EXPECT_TRUE(fs::is_empty(out));
  fs::remove_all(out);
}

// ------------------------------------------------------------------ SIGINT / SIGTERM

namespace {

struct InterruptCase {
  std::string name;      // test name
  std::string file;      // tests/data/interrupt/...
  int signal;
  int times;             // signals sent (timeout(1) sends two: to the process and its group)
  std::vector<std::string> command;  // command columns that must be zero in the last row
};

std::ostream& operator<<(std::ostream& os, const InterruptCase& c) { return os << c.name; }

const std::vector<std::string> kTwist = {"vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s"};
const std::vector<std::string> kArm = {"vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s",
                                       "qd1_rad_s", "qd2_rad_s", "qd3_rad_s", "qd4_rad_s", "qd5_rad_s", "qd6_rad_s"};
const std::vector<std::string> kI4r = {"qd1_rad_s", "qd2_rad_s", "qd3_rad_s", "qd4_rad_s",
                                       "Vx_m_s",    "Vy_m_s",    "Vz_m_s",    "wz_rad_s"};

std::vector<InterruptCase> interruptCases() {
  return {
      {"IbvsSigint", "ibvs_long.yaml", SIGINT, 1, kTwist},
      {"IbvsSigtermTwice", "ibvs_long.yaml", SIGTERM, 2, kTwist},
      {"I4rSigterm", "i4r_long.yaml", SIGTERM, 1, kI4r},
      {"I4rImagesSigint", "i4r_images_long.yaml", SIGINT, 1, kI4r},
      {"ArmIbvsSigterm", "arm_ibvs_long.yaml", SIGTERM, 1, kArm},
      {"ArmIbvsImagesSigint", "arm_ibvs_images_long.yaml", SIGINT, 1, kArm},
      {"PlanningSigint", "planning_long.yaml", SIGINT, 1, kArm},
  };
}

std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

}  // namespace

class CliInterrupt : public ::testing::TestWithParam<InterruptCase> {};

TEST_P(CliInterrupt, SignalDuringTheRunWritesACompleteResultMarkedInterrupted) {
  const InterruptCase& c = GetParam();
  const fs::path out = cliScratchDir("int_" + c.name);
  const fs::path log = cliScratchDir("int_" + c.name + ".log");
  const std::string cli = VSERVO_CLI, file = longRun(c.file), out_s = out.string();
  std::vector<char*> argv = {const_cast<char*>(cli.c_str()), const_cast<char*>("run"), const_cast<char*>(file.c_str()),
                             const_cast<char*>("--out"), const_cast<char*>(out_s.c_str()), nullptr};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, cli.c_str(), &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);

  // The output folder appears once the scenario is loaded and checked: the run starts then.
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  int status = 0;
  bool exited = false;
  while (!fs::exists(out) && clock::now() - t0 < std::chrono::seconds(120)) {
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_FALSE(exited) << "vservo ended before the signal:\n" << slurp(log);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (int k = 0; k < c.times; ++k) ::kill(pid, c.signal);
  const auto t1 = clock::now();
  while (waitpid(pid, &status, WNOHANG) != pid) {
    if (clock::now() - t1 > std::chrono::seconds(300)) {
      ::kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      FAIL() << "vservo did not stop within 300 s of the signal";
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const std::string text = slurp(log);
  ASSERT_TRUE(WIFEXITED(status)) << "ended by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0) << "\n" << text;
  EXPECT_EQ(WEXITSTATUS(status), 1) << text;  // not converged
  EXPECT_TRUE(contains(text, ": interrupted at t = ")) << text;

  // Exactly the two result files, no temporary left, both complete.
  EXPECT_EQ(entries(out), (std::vector<std::string>{"summary.json", "trajectory.csv"}));
  const nlohmann::json summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["status"], "interrupted");
  EXPECT_FALSE(summary["converged"].get<bool>());
  const std::string csv = slurp(out / "trajectory.csv");
  ASSERT_FALSE(csv.empty());
  EXPECT_EQ(csv.back(), '\n') << "the last row is cut";
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);
  const std::vector<std::string> header = splitCsvLine(line);
  std::vector<std::string> last;
  std::size_t rows = 0;
  while (std::getline(lines, line)) {
    const std::vector<std::string> cells = splitCsvLine(line);
    ASSERT_EQ(cells.size(), header.size()) << "row " << rows << " is not whole: " << line;
    last = cells;
    ++rows;
  }
  ASSERT_GT(rows, 0u);
  EXPECT_EQ(last.back(), "ok") << "the last step itself was fine: the run was stopped, not failed";
  for (const std::string& col : c.command) {
    const auto it = std::find(header.begin(), header.end(), col);
    ASSERT_NE(it, header.end()) << col;
    EXPECT_EQ(std::stod(last[static_cast<std::size_t>(it - header.begin())]), 0.0) << "last row, " << col;
  }
  fs::remove_all(out);
  fs::remove(log);
}

INSTANTIATE_TEST_SUITE_P(LongRuns, CliInterrupt, ::testing::ValuesIn(interruptCases()),
                         [](const ::testing::TestParamInfo<InterruptCase>& info) { return info.param.name; });
