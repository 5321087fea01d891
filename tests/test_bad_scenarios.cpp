// The corpus of bad scenario files, tests/data/bad_scenarios/*.yaml. Every file starts with
//   # expect: <the message fragment it must produce: "field: reason">
//   # expect-line: <the line the message names; 0 when the problem has no line>
// and one parameterised test per file checks loadScenario's ScenarioError (file, line, field,
// reason) and the command line (exit status 2, the same message, nothing written). Adding a
// case is adding a file.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "vservo/core/error.hpp"
#include "vservo/io/scenario_file.hpp"

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using Output = vservo::testing::CliOutput;
using vservo::testing::runCli;
using vservo::testing::slurp;
using namespace vservo;

namespace {

const fs::path kCorpus = fs::path(VSERVO_SOURCE_DIR) / "tests" / "data" / "bad_scenarios";

struct BadCase {
  std::string name;     // file stem: the test's name
  fs::path path;
  std::string expect;   // fragment of the message
  int line = -1;        // line the message must name (0: none)
};

std::ostream& operator<<(std::ostream& os, const BadCase& c) { return os << c.path.string(); }

std::vector<BadCase> loadCorpus() {
  std::vector<BadCase> out;
  for (const auto& e : fs::directory_iterator(kCorpus)) {
    if (e.path().extension() != ".yaml") continue;
    BadCase c;
    c.name = e.path().stem().string();
    c.path = e.path();
    std::ifstream in(e.path(), std::ios::binary);
    std::string l;
    while (std::getline(in, l) && l.rfind("# expect", 0) == 0) {
      if (l.rfind("# expect: ", 0) == 0) c.expect = l.substr(10);
      if (l.rfind("# expect-line: ", 0) == 0) c.line = std::stoi(l.substr(15));
    }
    out.push_back(c);
  }
  std::sort(out.begin(), out.end(), [](const BadCase& a, const BadCase& b) { return a.name < b.name; });
  return out;
}

fs::path badScenarioDir(const std::string& name) {
  const fs::path p = vservo::testing::scratchPath("vservo_bad", name);
  return p;
}

/// The prefix "file:line:" (or "file: " when the case names no line) the message must start with.
std::string location(const BadCase& c) {
  return c.line > 0 ? c.path.string() + ":" + std::to_string(c.line) + ":" : c.path.string() + ": ";
}

}  // namespace

class BadScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScenario, LoadScenarioNamesTheFileTheLineTheFieldAndTheReason) {
  const BadCase& c = GetParam();
  ASSERT_FALSE(c.expect.empty()) << c.path << ": no '# expect: ...' first line";
  ASSERT_GE(c.line, 0) << c.path << ": no '# expect-line: N' second line";
  try {
    loadScenario(c.path);
    FAIL() << c.path << " was accepted";
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.file(), c.path.string());
    EXPECT_EQ(e.line(), c.line) << msg;
    EXPECT_EQ(msg.rfind(location(c), 0), 0u) << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "message: " << msg << "\nexpected: " << c.expect;
  }
}

TEST_P(BadScenario, CommandLineExitsWithTwoPrintsTheMessageAndWritesNothing) {
  const BadCase& c = GetParam();
  const fs::path out = badScenarioDir(c.name);
  const Output o = runCli("run '" + c.path.string() + "' --out '" + out.string() + "'");
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_EQ(o.text.rfind("vservo: " + location(c), 0), 0u) << o.text;
  EXPECT_NE(o.text.find(c.expect), std::string::npos) << o.text;
  EXPECT_EQ(std::count(o.text.begin(), o.text.end(), '\n'), 1) << "one line of message:\n" << o.text;
  EXPECT_FALSE(fs::exists(out)) << "the output folder was created";
  fs::remove_all(out);
}

// `vservo check` makes every check `vservo run` makes (issue 25, L4): each file of the corpus is
// refused by check with the same one-line message and exit status 2.
TEST_P(BadScenario, CheckRefusesItWithTheSameMessageAsRun) {
  const BadCase& c = GetParam();
  const Output o = runCli("check '" + c.path.string() + "'");
  EXPECT_EQ(o.status, 2) << o.text;
  EXPECT_EQ(o.text.rfind("vservo: " + location(c), 0), 0u) << o.text;
  EXPECT_NE(o.text.find(c.expect), std::string::npos) << o.text;
  EXPECT_EQ(std::count(o.text.begin(), o.text.end(), '\n'), 1) << "one line of message:\n" << o.text;
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadScenario, ::testing::ValuesIn(loadCorpus()),
                         [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

TEST(BadScenarioCorpus, CoversEveryKindAndEveryClassOfProblem) {
  const std::vector<BadCase> corpus = loadCorpus();
  auto count = [&](const std::string& part) {
    return std::count_if(corpus.begin(), corpus.end(),
                         [&](const BadCase& c) { return c.name.find(part) != std::string::npos; });
  };
  for (const char* kind : {"ibvs_", "i4r_", "arm_ibvs_", "planning_"}) EXPECT_GE(count(kind), 10) << kind;
  for (const char* cls : {"unknown_field", "wrong_type", "nan", "infinity", "duplicate", "yaml_", "empty",
                          "kind", "wraps_int", "too_many", "wrong_size", "in_millimetres", "in_metres",
                          "behind_camera", "outside", "not_a_square", "unreachable", "top_level", "merge_key",
                          "two_documents", "binary"})
    EXPECT_GE(count(cls), 1) << "no bad scenario for: " << cls;
}

TEST(BadScenarioFiles, MissingFile) {
  const Output o = runCli("run /nonexistent/scenario.yaml --out /tmp/vservo_never_written");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.text.find("vservo: /nonexistent/scenario.yaml: no such file"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists("/tmp/vservo_never_written"));
}

TEST(BadScenarioFiles, DirectoryInsteadOfAFile) {
  EXPECT_THROW(
      {
        try {
          loadScenario(kCorpus);
        } catch (const ScenarioError& e) {
          EXPECT_NE(std::string(e.what()).find("is a directory, not a scenario file"), std::string::npos) << e.what();
          throw;
        }
      },
      ScenarioError);
}

TEST(BadScenarioFiles, DeviceOrFifoIsNotReadForever) {
  // /dev/zero would never end; a FIFO would block until a writer comes.
  for (const char* dev : {"/dev/zero", "/dev/null"}) {
    try {
      loadScenario(dev);
      ADD_FAILURE() << dev << " was accepted";
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string(dev) + ": is not a regular file"), std::string::npos) << e.what();
    }
  }
  const fs::path fifo = badScenarioDir("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW(loadScenario(fifo), ScenarioError);
  fs::remove(fifo);
}

TEST(BadScenarioFiles, HugeFileIsRefusedWithoutReadingIt) {
  const fs::path big = badScenarioDir("big.yaml");
  std::ofstream(big) << "kind: ibvs\n";
  fs::resize_file(big, 64u << 20);  // sparse: no disk used
  try {
    loadScenario(big);
    ADD_FAILURE() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("is too large for a scenario file (67108864 bytes, at most 16 MiB)"),
              std::string::npos)
        << e.what();
  }
  fs::remove(big);
}
