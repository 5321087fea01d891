// The data of a sweep's page in the report (app/report_sweep.hpp, docs/report.md).
#include "report_sweep.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "vservo/core/error.hpp"
#include "vservo/io/atomic_file.hpp"
#include "vservo/io/sweep_files.hpp"
#include "vservo/core/units.hpp"

namespace vservo::app {

namespace {
namespace fs = std::filesystem;
constexpr std::size_t kWorstRuns = 10;  ///< runs listed under "worst runs"

/// The shortest text that reads back as exactly `v` (so a replayed spec hashes the same).
std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string dashedKey(std::string key) {
  std::replace(key.begin(), key.end(), '_', '-');
  return key;
}

nlohmann::json jsonOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

/// The metrics a kind's sweep is judged by first (as `vservo sweep` prints them).
std::vector<std::string> headline(const std::string& kind) {
  if (kind == "i4r") return {"final_position_mm", "tail_theta_deg"};
  if (kind == "hexapod") return {"final_position_mm", "final_rotation_deg"};
  if (kind == "ibvs") return {"final_error_px", "final_feature_error"};
  return {"final_error_px", "final_position_mm"};
}

/// Worst first: an internal error, then runs that ran and did not converge, then invalid
/// perturbed tasks, then converged runs; within each, the largest first headline metric first.
int badness(const sweep::RunRecord& r) {
  if (r.status == "error") return 0;
  if (r.converged) return 3;
  return r.status == "invalid" ? 2 : 1;
}

/// Statistics over a set of runs with the aggregate's definitions (io/sweep_files.hpp).
nlohmann::json overall(const sweep::Sweep& sw, const std::vector<sweep::RunRecord>& records) {
  const std::vector<std::string> metrics = sw.metricColumns();
  long valid = 0, converged = 0;
  std::map<std::string, long> statuses;
  std::vector<std::vector<double>> values(metrics.size());
  for (const sweep::RunRecord& r : records) {
    ++statuses[r.status];
    if (r.status != "invalid") ++valid;
    if (!r.converged) continue;
    ++converged;
    for (std::size_t k = 0; k < metrics.size(); ++k) values[k].push_back(r.metrics[k]);
  }
  nlohmann::json o;
  o["runs"] = records.size();
  o["valid"] = valid;
  o["invalid"] = static_cast<long>(records.size()) - valid;
  o["converged"] = converged;
  o["success_rate"] = valid > 0 ? nlohmann::json(static_cast<double>(converged) / valid) : nlohmann::json();
  o["success_rate_all"] =
      records.empty() ? nlohmann::json() : nlohmann::json(static_cast<double>(converged) / records.size());
  o["statuses"] = statuses;
  nlohmann::json mj = nlohmann::json::object();
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    long n = 0;
    for (double v : values[k]) n += std::isfinite(v) ? 1 : 0;
    mj[metrics[k]] = {{"n", n},
                      {"p50", jsonOrNull(sweep::nearestRankPercentile(values[k], 50.0))},
                      {"p90", jsonOrNull(sweep::nearestRankPercentile(values[k], 90.0))},
                      {"p99", jsonOrNull(sweep::nearestRankPercentile(values[k], 99.0))},
                      {"max", jsonOrNull(sweep::nearestRankPercentile(values[k], 100.0))}};
  }
  o["metrics"] = mj;
  return o;
}
}  // namespace

bool isSweepFolder(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "sweep.json", ec);
}

std::string shellQuote(const std::string& s) {
  const bool plain = !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) {
    return std::isalnum(c) || std::string_view("_./=,:+-@%").find(static_cast<char>(c)) != std::string_view::npos;
  });
  if (plain) return s;
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

nlohmann::json loadSweep(const fs::path& dir, const std::string& name) {
  auto [sw, shard] = sweep::readSweepJson(dir);  // checks the format and the spec hash
  const fs::path sweep_json = dir / "sweep.json", agg_path = dir / "aggregate.json", csv = dir / "runs.csv";
  std::error_code ec;
  if (!fs::is_regular_file(agg_path, ec))
    throw InvalidArgument("'" + dir.string() + "': no aggregate.json: the sweep did not finish (run it again)");
  if (!fs::is_regular_file(csv, ec)) throw InvalidArgument("'" + dir.string() + "': no runs.csv");
  nlohmann::json meta, agg;
  try {
    meta = nlohmann::json::parse(readTextFile(sweep_json));
  } catch (const nlohmann::json::parse_error& e) {
    throw InvalidArgument(sweep_json.string() + ": malformed JSON: " + e.what());
  }
  try {
    agg = nlohmann::json::parse(readTextFile(agg_path));
  } catch (const nlohmann::json::parse_error& e) {
    throw InvalidArgument(agg_path.string() + ": malformed JSON: " + e.what());
  }
  if (!agg.is_object() || agg.value("spec_hash", std::string()) != sw.hash() || !agg.contains("points") ||
      !agg["points"].is_array())
    throw InvalidArgument(agg_path.string() + ": not the aggregate of this sweep (spec " + sw.hash() + ")");
  const std::vector<sweep::RunRecord> records = sweep::parseRunsCsv(sw, readTextFile(csv), csv.string());

  const sweep::SweepSpec& spec = sw.spec();
  const std::vector<std::string> pcols = sw.perturbationColumns(), mcols = sw.metricColumns();
  nlohmann::json s;
  s["name"] = name;
  s["path"] = fs::absolute(dir).lexically_normal().string();
  s["sweep"] = meta;
  s["aggregate"] = agg;
  s["kind"] = sw.kind();
  s["scenario"] = sw.scenarioName();
  s["seed"] = std::to_string(spec.seed);  // a string: JavaScript numbers hold 53 bits
  s["runs_in_csv"] = records.size();
  s["columns"] = {{"perturbation", pcols}, {"metrics", mcols}, {"grid", spec.grid_keys}};
  nlohmann::json units = nlohmann::json::object();
  for (const sweep::ParameterInfo& p : sweep::parameters())
    units[std::string(p.key)] = {{"unit", p.unit}, {"setting", p.setting}, {"meaning", p.meaning}};
  s["parameters"] = units;
  nlohmann::json scen = nlohmann::json::array();
  for (const auto& [col, v] : sweep::scenarioColumns(sw)) scen.push_back({{"column", col}, {"value", jsonOrNull(v)}});
  s["scenario_values"] = scen;
  s["headline"] = headline(sw.kind());
  s["overall"] = overall(sw, records);

  // The command that replays a run: the sweep's own options (the spec: runs, seed, parameters,
  // grid) with --replay INDEX. It names the scenario file the sweep read; the replay is exact
  // when that file still holds the text sweep.json recorded.
  std::string scenario_path = meta.value("scenario_path", std::string());
  std::string path_status = "ok";
  if (scenario_path.empty()) {
    scenario_path = spec.scenario_file_name;
    path_status = "not_recorded";
  } else if (!fs::is_regular_file(scenario_path, ec)) {
    path_status = "missing";
  } else {
    try {
      if (readTextFile(scenario_path) != spec.scenario_text) path_status = "changed";
    } catch (const InvalidArgument&) {
      path_status = "missing";
    }
  }
  const fs::path exe = fs::canonical("/proc/self/exe", ec);
  std::string prefix = shellQuote(ec ? std::string("vservo") : exe.string()) + " sweep " + shellQuote(scenario_path) +
                       " --runs " + std::to_string(spec.runs) + " --seed " + std::to_string(spec.seed);
  for (const auto& [key, v] : spec.params) prefix += " --" + dashedKey(key) + " " + shortest(v);
  for (std::size_t k = 0; k < spec.grid_keys.size(); ++k) {
    prefix += " --grid ";
    prefix += spec.grid_keys[k];
    prefix += '=';
    for (std::size_t i = 0; i < spec.grid_values[k].size(); ++i) {
      if (i) prefix += ',';
      prefix += shortest(spec.grid_values[k][i]);
    }
  }
  s["replay"] = {{"scenario_path", scenario_path}, {"scenario_status", path_status}, {"prefix", prefix}};

  const std::vector<std::string> head = headline(sw.kind());
  const std::size_t key = static_cast<std::size_t>(
      std::find(mcols.begin(), mcols.end(), head.front()) - mcols.begin());
  std::vector<const sweep::RunRecord*> order;
  for (const sweep::RunRecord& r : records) order.push_back(&r);
  std::stable_sort(order.begin(), order.end(), [&](const sweep::RunRecord* a, const sweep::RunRecord* b) {
    if (badness(*a) != badness(*b)) return badness(*a) < badness(*b);
    const double x = key < mcols.size() ? a->metrics[key] : kNaN, y = key < mcols.size() ? b->metrics[key] : kNaN;
    if (std::isnan(x) != std::isnan(y)) return std::isnan(y);  // a number before none
    return x > y;
  });
  nlohmann::json worst = nlohmann::json::array();
  for (std::size_t i = 0; i < order.size() && i < kWorstRuns; ++i) {
    const sweep::RunRecord& r = *order[i];
    nlohmann::json w;
    w["index"] = r.index;
    w["grid_index"] = r.grid_index;
    w["run"] = r.run;
    w["seed"] = std::to_string(r.seed);  // a string: JavaScript numbers hold 53 bits
    nlohmann::json grid = nlohmann::json::object();
    for (std::size_t k = 0; k < spec.grid_keys.size(); ++k)
      grid[spec.grid_keys[k]] = spec.grid_values[k][static_cast<std::size_t>(r.grid_index)];
    w["grid"] = grid;
    w["status"] = r.status;
    w["converged"] = r.converged;
    w["note"] = r.note;
    nlohmann::json m = nlohmann::json::object(), p = nlohmann::json::object();
    for (std::size_t k = 0; k < mcols.size(); ++k) m[mcols[k]] = jsonOrNull(r.metrics[k]);
    for (std::size_t k = 0; k < pcols.size(); ++k) p[pcols[k]] = jsonOrNull(r.perturbation[k]);
    w["metrics"] = m;
    w["perturbation"] = p;
    const fs::path out = fs::absolute(dir).lexically_normal() / ("replay_" + std::to_string(r.index));
    w["replay_folder"] = out.filename().string();
    w["command"] = prefix + " --replay " + std::to_string(r.index) + " --out " + shellQuote(out.string());
    worst.push_back(w);
  }
  s["worst"] = worst;
  return s;
}

}  // namespace vservo::app
