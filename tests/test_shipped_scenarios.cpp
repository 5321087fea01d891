// Every shipped scenario (scenarios/*.yaml) against its recorded result
// (tests/data/shipped_results.json): the summary (every field, numbers to a relative 1e-7) and
// the trajectory (row count, step statuses, and per column the sum, sum of magnitudes, min, max,
// first and last finite value, and the count of NaN). A change of the servo loop, a controller, a
// robot or a camera that changes any shipped result fails here, naming the field or column.
//
// The record was written by scripts/record-shipped-results.sh (this test with
// VSERVO_RECORD_SHIPPED=1) after the servo-loop redesign, whose outputs were compared byte for
// byte with the previous code's (docs/architecture.md says which rows differ and why). Re-record
// only for an intended change, and say why in the commit.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <map>
#include <set>
#include <sstream>

#include "vservo/io/results.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/core/units.hpp"

namespace fs = std::filesystem;
using namespace vservo;

namespace {

const fs::path kRecord = fs::path(VSERVO_SOURCE_DIR) / "tests" / "data" / "shipped_results.json";

/// Keys that measure the machine, not the result.
bool ignoredKey(const std::string& k) { return k == "wall_time_s" || k == "vservo_version"; }

nlohmann::json stripped(const nlohmann::json& j) {
  if (j.is_object()) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [k, v] : j.items())
      if (!ignoredKey(k)) out[k] = stripped(v);
    return out;
  }
  if (j.is_array()) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& v : j) out.push_back(stripped(v));
    return out;
  }
  return j;
}

/// Trajectory columns that measure the machine: the predictive controller's solve wall time.
bool ignoredColumn(const std::string& c) { return c == "mpc_solve_ms"; }

nlohmann::json trajectoryStats(const TrajectoryLog& log) {
  nlohmann::json cols = nlohmann::json::object();
  for (std::size_t c = 0; c < log.columns().size(); ++c) {
    if (ignoredColumn(log.columns()[c])) continue;
    double sum = 0.0, sum_abs = 0.0, mn = kInf, mx = -kInf, first = kNaN, last = kNaN;
    long nans = 0;
    for (std::size_t r = 0; r < log.rows(); ++r) {
      const double v = log.at(r, c);
      if (!std::isfinite(v)) {
        ++nans;
        continue;
      }
      sum += v;
      sum_abs += std::abs(v);
      mn = std::min(mn, v);
      mx = std::max(mx, v);
      if (std::isnan(first)) first = v;
      last = v;
    }
    auto n = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    cols[log.columns()[c]] = {{"sum", n(sum)}, {"sum_abs", n(sum_abs)}, {"min", n(mn)}, {"max", n(mx)},
                              {"first", n(first)}, {"last", n(last)}, {"nan", nans}};
  }
  std::map<std::string, long> statuses;
  for (std::size_t r = 0; r < log.rows(); ++r) ++statuses[std::string(log.text(r))];
  return {{"rows", log.rows()}, {"columns", cols}, {"statuses", statuses}};
}

/// Differences between a recorded and a new value, one line each (numbers: relative 1e-7,
/// absolute 1e-9).
void compare(const nlohmann::json& rec, const nlohmann::json& now, const std::string& path,
             std::vector<std::string>& out) {
  if (rec.is_number() && now.is_number()) {
    const double a = rec.get<double>(), b = now.get<double>();
    if (!(std::abs(a - b) <= 1e-9 + 1e-7 * std::max(std::abs(a), std::abs(b))))
      out.push_back(path + ": recorded " + rec.dump() + ", now " + now.dump());
    return;
  }
  if (rec.type() != now.type()) {
    out.push_back(path + ": recorded " + rec.dump() + ", now " + now.dump());
    return;
  }
  if (rec.is_object()) {
    for (const auto& [k, v] : rec.items()) {
      if (!now.contains(k)) out.push_back(path + "." + k + ": missing now");
      else compare(v, now[k], path + "." + k, out);
    }
    for (const auto& [k, v] : now.items())
      if (!rec.contains(k)) out.push_back(path + "." + k + ": new (not recorded)");
    return;
  }
  if (rec.is_array()) {
    if (rec.size() != now.size()) {
      out.push_back(path + ": " + std::to_string(rec.size()) + " entries recorded, " + std::to_string(now.size()) + " now");
      return;
    }
    for (std::size_t i = 0; i < rec.size(); ++i) compare(rec[i], now[i], path + "[" + std::to_string(i) + "]", out);
    return;
  }
  if (rec != now) out.push_back(path + ": recorded " + rec.dump() + ", now " + now.dump());
}

std::vector<fs::path> shippedScenarios() {
  std::vector<fs::path> v;
  for (const auto& e : fs::directory_iterator(fs::path(VSERVO_SOURCE_DIR) / "scenarios"))
    if (e.path().extension() == ".yaml") v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

class ShippedScenario : public ::testing::TestWithParam<std::string> {};

}  // namespace

TEST_P(ShippedScenario, ResultEqualsTheRecordedOne) {
  const fs::path file = fs::path(VSERVO_SOURCE_DIR) / "scenarios" / (GetParam() + ".yaml");
  const Scenario sc = loadScenario(file);
  const RunResult r = runScenario(sc);
  const nlohmann::json now = {{"summary", stripped(summaryJson(sc, r))}, {"trajectory", trajectoryStats(r.trajectory)}};

  if (std::getenv("VSERVO_RECORD_SHIPPED")) {
    // Recording: one file per scenario next to the record, merged by the recorder script below.
    std::ofstream(kRecord.string() + "." + GetParam()) << now.dump(1) << "\n";
    GTEST_SKIP() << "recorded";
  }
  std::ifstream in(kRecord);
  ASSERT_TRUE(in) << kRecord << " is missing";
  const nlohmann::json all = nlohmann::json::parse(in);
  ASSERT_TRUE(all.contains(GetParam())) << GetParam() << " is not recorded in " << kRecord;
  std::vector<std::string> diffs;
  compare(all[GetParam()], now, GetParam(), diffs);
  std::string text;
  for (std::size_t i = 0; i < diffs.size() && i < 25; ++i) text += "  " + diffs[i] + "\n";
  EXPECT_TRUE(diffs.empty()) << diffs.size() << " differences:\n" << text;
}

TEST(ShippedScenarios, EveryShippedScenarioIsRecordedAndEveryRecordShipped) {
  std::ifstream in(kRecord);
  ASSERT_TRUE(in);
  const nlohmann::json all = nlohmann::json::parse(in);
  std::set<std::string> shipped;
  for (const fs::path& p : shippedScenarios()) shipped.insert(p.stem().string());
  for (const std::string& s : shipped) EXPECT_TRUE(all.contains(s)) << s << " is not recorded";
  for (const auto& [k, v] : all.items()) EXPECT_TRUE(shipped.count(k)) << k << " is recorded but not shipped";
}

INSTANTIATE_TEST_SUITE_P(Scenarios, ShippedScenario, ::testing::ValuesIn([] {
                           std::vector<std::string> names;
                           for (const fs::path& p : shippedScenarios()) names.push_back(p.stem().string());
                           return names;
                         }()),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });
