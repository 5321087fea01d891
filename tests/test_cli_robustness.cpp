// The command line against bad arguments, unusable output folders and signals (docs/cli.md,
// docs/robustness.md). The tests run as root in CI: a folder is "not writable" only where even
// root cannot write (sysfs, an immutable folder); each such test checks its premise first and is
// skipped when the machine does not provide it.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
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

// ------------------------------------------------------------------ issue 25, the command line (L1-L8)

namespace {

/// Runs `vservo ARGS` under timeout(1): a hang is a failure (exit status 124 or 137), not a stuck suite.
Output runCliWithin(int seconds, const std::string& args) {
  return vservo::testing::runShell("timeout -s KILL " + std::to_string(seconds) + " " + std::string(VSERVO_CLI) + " " + args);
}

/// A copy of a shipped scenario with `from` replaced by `to` (once), written to `path`.
void editedScenario(const std::string& shipped, const std::string& from, const std::string& to, const fs::path& path) {
  std::string text = slurp(scenario(shipped));
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

/// A grey PGM image (P5) of the given size, mid-grey with a dark disc in the middle.
void writePgm(const fs::path& p, int w, int h) {
  std::ofstream f(p, std::ios::binary);
  f << "P5\n" << w << " " << h << "\n255\n";
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int dx = x - w / 2, dy = y - h / 2;
      f.put(static_cast<char>(dx * dx + dy * dy < 100 ? 20 : 200));
    }
}

}  // namespace

// L1: calibrate read a FIFO given as an image and never returned.
TEST(CliInputFiles, CalibrateRefusesAFifoAmongTheImagesAtOnceInsteadOfBlockingOnIt) {
  const fs::path dir = cliScratchDir("calib_fifo");
  fs::create_directories(dir);
  const fs::path fifo = dir / "img1.png";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto t0 = std::chrono::steady_clock::now();
  const Output r = runCliWithin(60, "calibrate " + fifo.string() + " " + (dir / "img2.png").string() +
                                        " --pattern circles --size 6x6 --spacing-mm 30 --out " + (dir / "x").string());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status, 2) << r.text;
  EXPECT_TRUE(contains(r.text, fifo.string() + ": is a FIFO (named pipe), not a file")) << r.text;
  EXPECT_LT(s, 30.0);
  EXPECT_FALSE(fs::exists(dir / "x"));
  fs::remove_all(dir);
}

// L7: FIFOs, folders and symbolic link loops were all "no such file".
TEST(CliInputFiles, AScenarioThatIsAFifoAFolderOrASymlinkLoopIsNamedAsSuchByRunAndCheck) {
  const fs::path dir = cliScratchDir("not_files");
  fs::create_directories(dir / "folder.yaml");
  const fs::path fifo = dir / "fifo.yaml", a = dir / "a.yaml", b = dir / "b.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fs::create_symlink(b, a);
  fs::create_symlink(a, b);
  const std::vector<std::pair<fs::path, std::string>> cases = {
      {fifo, ": is not a regular file: it is a FIFO (named pipe)"},
      {dir / "folder.yaml", ": is a directory, not a scenario file"},
      {a, ": is not a regular file: it is a symbolic link loop"},
      {dir / "none.yaml", ": no such file"},
  };
  for (const auto& [path, message] : cases)
    for (const std::string cmd : {"run", "check"}) {
      const Output r = runCliWithin(60, cmd + " " + path.string() + (cmd == "run" ? " --out " + (dir / "out").string() : ""));
      EXPECT_EQ(r.status, 2) << cmd << " " << path << "\n" << r.text;
      EXPECT_TRUE(contains(r.text, path.string() + message)) << cmd << " " << path << "\n" << r.text;
    }
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

// L2: a name holding the byte 0xFF passed check, ran, wrote trajectory.csv, then died on summary.json.
TEST(CliInputFiles, InvalidUtf8InANameIsRefusedAtLoadByRunCheckAndSweepAndNothingIsWritten) {
  const fs::path dir = cliScratchDir("utf8");
  const fs::path sc = dir / "bad.yaml";
  editedScenario("ibvs_4pts.yaml", "name: ibvs_4pts", "name: ibvs\xff_4pts", sc);
  for (const std::string cmd : {"run", "check", "sweep"}) {
    const std::string args = cmd == "run"     ? "run " + sc.string() + " --out " + (dir / "out").string()
                             : cmd == "check" ? "check " + sc.string()
                                              : "sweep " + sc.string() + " --runs 2 --out " + (dir / "out").string();
    const Output r = runCliWithin(120, args);
    EXPECT_EQ(r.status, 2) << cmd << "\n" << r.text;
    EXPECT_TRUE(contains(r.text, "bad.yaml:4:7: name: not valid UTF-8 text (the byte 0xFF at character 5)")) << cmd << "\n" << r.text;
    EXPECT_TRUE(contains(r.text, "ibvs\\xFF_4pts") || !contains(r.text, "ibvs_4pts")) << r.text;
    EXPECT_FALSE(fs::exists(dir / "out")) << cmd;
  }
  fs::remove_all(dir);
}

// L7: an RTL override in a name was echoed raw to the terminal.
TEST(CliMessages, ControlAndBidiCharactersOfTheUsersTextAreEscapedInMessagesAndTheRunLine) {
  const fs::path dir = cliScratchDir("bidi");
  const fs::path sc = dir / "bidi.yaml", typo = dir / "typo.yaml";
  editedScenario("ibvs_4pts.yaml", "name: ibvs_4pts", "name: \"evil\\u202Egnp.exe\\e[31m\"", sc);
  Output r = runCliWithin(120, "run " + sc.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.status, 0) << r.text;
  EXPECT_TRUE(contains(r.text, "evil\\u202Egnp.exe\\x1B[31m: converged")) << r.text;
  EXPECT_FALSE(contains(r.text, "\xE2\x80\xAE")) << r.text;
  EXPECT_FALSE(contains(r.text, "\x1B")) << r.text;
  editedScenario("ibvs_4pts.yaml", "  lambda:", "  lam\xE2\x80\xAE" "bda:", typo);
  r = runCliWithin(60, "check " + typo.string());
  EXPECT_EQ(r.status, 2) << r.text;
  EXPECT_TRUE(contains(r.text, "controller.lam\\u202Ebda: unknown field")) << r.text;
  EXPECT_FALSE(contains(r.text, "\xE2\x80\xAE")) << r.text;
  fs::remove_all(dir);
}

// L7: check printed "(camera_pose is cMb)" for a file that says frame: bMc.
TEST(CliCheck, TheI4rCameraPoseIsDescribedInTheFrameTheFileGaveIt) {
  const fs::path dir = cliScratchDir("bmc");
  const fs::path sc = dir / "bmc.yaml";
  editedScenario("i4r_paper.yaml", "camera_pose:", "camera_pose:\n  frame: bMc", sc);
  Output r = runCliWithin(60, "check " + sc.string());
  EXPECT_EQ(r.status, 0) << r.text;
  EXPECT_TRUE(contains(r.text, "(camera_pose is bMc, frame: bMc)")) << r.text;
  EXPECT_FALSE(contains(r.text, "camera_pose is cMb")) << r.text;
  r = runCliWithin(60, "check " + scenario("i4r_paper.yaml"));
  EXPECT_TRUE(contains(r.text, "(camera_pose is cMb, the base in the camera frame)")) << r.text;
  fs::remove_all(dir);
}

// L7: a camera of 640 x 480 on 384 x 288 images was blamed on "the sequence's frames".
TEST(CliTrack, ACameraOfAnotherSizeThanTheImagesIsNamedWithItsFileLineAndColumn) {
  const fs::path dir = cliScratchDir("track_size");
  fs::create_directories(dir / "img");
  for (int k = 0; k < 3; ++k) writePgm(dir / "img" / ("f_" + std::to_string(k) + ".pgm"), 384, 288);
  std::ofstream(dir / "camera.yaml") << "# calibrated elsewhere\ncamera:\n  fx_px: 600\n  fy_px: 600\n  u0_px: 320\n"
                                        "  v0_px: 240\n  width_px: 640\n  height_px: 480\n";
  std::ofstream(dir / "track.yaml") << "source:\n  path: img/f_%d.pgm\ncamera_file: camera.yaml\nfeatures:\n"
                                       "  - {name: d, type: dot, at_px: [192, 144]}\n";
  const Output r = runCliWithin(120, "track " + (dir / "track.yaml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.status, 2) << r.text;
  EXPECT_TRUE(contains(r.text, (dir / "camera.yaml").string() + ":3:3: camera (camera_file): is 640 x 480 px, but the "
                                                                "images are 384 x 288 px (first frame: f_0.pgm)"))
      << r.text;
  EXPECT_FALSE(contains(r.text, "the sequence's frames")) << r.text;
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

// L7: --pixel-noise-px -1 printed a 309-digit bound; --grid start_mm=1e308 made every run invalid and exited 0.
TEST(CliSweep, AmplitudesAndSettingsOutOfTheirRangeAreBadInputWithAShortBound) {
  const fs::path out = cliScratchDir("sweep_range");
  Output r = runCliWithin(60, "sweep " + scenario("ibvs_4pts.yaml") + " --runs 2 --pixel-noise-px -1 --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.text;
  EXPECT_TRUE(contains(r.text, "--pixel-noise-px")) << r.text;
  EXPECT_LT(r.text.size(), 300u) << r.text;
  EXPECT_FALSE(contains(r.text, "179769313486231")) << r.text;
  r = runCliWithin(60, "sweep " + scenario("ibvs_4pts.yaml") + " --runs 2 --grid start_mm=0,1e308 --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.text;
  EXPECT_TRUE(contains(r.text, "start_mm: at most 10000 mm")) << r.text;
  EXPECT_FALSE(fs::exists(out));
}

// L3: report read a 1 GB trajectory.csv whole (20 GB resident) and a 1 GB summary.json before failing.
TEST(CliReport, OversizedInputsAreRefusedBeforeTheyAreReadWithTheirNamedLimit) {
  const fs::path root = cliScratchDir("report_limits");
  const fs::path run = root / "run";
  ASSERT_EQ(runCli("run " + scenario("ibvs_4pts.yaml") + " --out " + run.string() + " -q").status, 0);
  const std::string summary = slurp(run / "summary.json"), csv = slurp(run / "trajectory.csv");
  {
    // A summary.json of 1 GiB (sparse: no disk used), refused by its size.
    std::ofstream(run / "summary.json", std::ios::binary) << summary;
    fs::resize_file(run / "summary.json", 1ull << 30);
    const auto t0 = std::chrono::steady_clock::now();
    const Output r = runCliWithin(60, "report " + root.string() + " --out " + (root / "r.html").string());
    EXPECT_EQ(r.status, 2) << r.text;
    EXPECT_TRUE(contains(r.text, "summary.json: too large for the report (1024 MiB, at most 16 MiB); not read")) << r.text;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
  }
  std::ofstream(run / "summary.json", std::ios::binary) << summary;
  {
    // A trajectory.csv padded to 5 GiB.
    std::ofstream(run / "trajectory.csv", std::ios::binary) << csv;
    fs::resize_file(run / "trajectory.csv", 5ull << 30);
    const Output r = runCliWithin(60, "report " + root.string() + " --out " + (root / "r.html").string());
    EXPECT_EQ(r.status, 2) << r.text;
    EXPECT_TRUE(contains(r.text, "trajectory.csv: too large for the report (5120 MiB, at most 4096 MiB); not read")) << r.text;
  }
  {
    // A row of 1 MiB: not a trajectory, refused at its line without holding the file.
    std::ofstream f(run / "trajectory.csv", std::ios::binary | std::ios::trunc);
    f << csv.substr(0, csv.find('\n') + 1) << std::string(1u << 20, '7') << "\n";
    f.close();
    const Output r = runCliWithin(60, "report " + root.string() + " --out " + (root / "r.html").string());
    EXPECT_EQ(r.status, 2) << r.text;
    EXPECT_TRUE(contains(r.text, "trajectory.csv:2: a row longer than 0.25 MiB (not a vservo trajectory)")) << r.text;
  }
  EXPECT_FALSE(fs::exists(root / "r.html"));
  fs::remove_all(root);
}
