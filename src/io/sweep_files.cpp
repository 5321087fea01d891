#include "vservo/io/sweep_files.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "vservo/core/error.hpp"
#include "vservo/io/atomic_file.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/version.hpp"
#include "vservo/core/units.hpp"
#include "vservo/core/format.hpp"
#include "../experiments/overloaded.hpp"

namespace vservo::sweep {

namespace {
namespace fs = std::filesystem;
constexpr const char* kFormat = "vservo-sweep/1";



std::string csvField(const std::string& s) {
  std::string clean = s;
  std::replace(clean.begin(), clean.end(), '\n', ' ');
  std::replace(clean.begin(), clean.end(), '\r', ' ');
  if (clean.find_first_of(",\"") == std::string::npos) return clean;
  std::string out = "\"";
  for (char ch : clean) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (ch == '"') {
        quoted = false;
      } else {
        cur += ch;
      }
    } else if (ch == '"') {
      quoted = true;
    } else if (ch == ',') {
      out.push_back(std::move(cur));
      cur.clear();
    } else {
      cur += ch;
    }
  }
  out.push_back(std::move(cur));
  return out;
}

std::string fnv1a64(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char ch : text) {
    h ^= ch;
    h *= 0x100000001b3ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string shardText(const Shard& s) { return std::to_string(s.k) + "/" + std::to_string(s.n); }

using detail::Overloaded;

/// runs.csv's header: the engine's (Sweep::csvHeader) with the scenario columns after the
/// perturbation columns.
std::vector<std::string> fullHeader(const Sweep& sweep, const std::vector<std::string>& scenario_cols) {
  std::vector<std::string> h = sweep.csvHeader();
  const auto status = std::find(h.begin(), h.end(), "status");
  h.insert(status, scenario_cols.begin(), scenario_cols.end());
  return h;
}
}  // namespace

// ------------------------------------------------------------------ the base scenario's own errors

std::vector<std::pair<std::string, double>> scenarioColumns(const Sweep& sweep) {
  // The spec's scenario text is what the sweep ran (the Sweep keeps its parsed copy private).
  const Scenario base = parseScenario(sweep.spec().scenario_text, sweep.spec().scenario_file_name);
  constexpr double kMm = 1e3;
  std::vector<std::pair<std::string, double>> c;
  auto add = [&c](const std::string& name, double v) { c.emplace_back("scenario_" + name, v); };
  // An arm's intrinsics error, pixel noise and hand-eye error (calibration_error.hand_eye), as
  // the sweep's own columns of the same names (hand_eye_d*_mm, hand_eye_rot_deg) count them.
  auto addArm = [&](const ArmSetup& a) {
    add("dfx_px", a.intrinsics_error.fx);
    add("dfy_px", a.intrinsics_error.fy);
    add("du0_px", a.intrinsics_error.u0);
    add("dv0_px", a.intrinsics_error.v0);
    add("pixel_noise_px", a.pixel_noise_px);
    for (int k = 0; k < 3; ++k) add(std::string("hand_eye_d") + "xyz"[k] + "_mm", a.hand_eye_error.translation()(k) * kMm);
    add("hand_eye_rot_deg", Eigen::AngleAxisd(a.hand_eye_error.linear()).angle() * kDegPerRad);
  };
  std::visit(Overloaded{[&](const I4rTask& t) {
                          const I4rCalibrationError& e = t.calibration_error;
                          add("dl_mm", e.l * kMm);
                          add("dL_mm", e.L * kMm);
                          add("dH_mm", e.H * kMm);
                          add("dgamma_mm", e.gamma * kMm);
                          for (int i = 0; i < 4; ++i)
                            for (int k = 0; k < 3; ++k)
                              add("dP" + std::to_string(i + 1) + "xyz"[k] + "_mm", e.motor_points[i](k) * kMm);
                          add("axis12_deg", e.motor_axis_rotation[0].norm() * kDegPerRad);
                          add("axis34_deg", e.motor_axis_rotation[1].norm() * kDegPerRad);
                          add("dR_mm", e.R * kMm);
                          add("dK_pct", t.robot.K != 0.0 ? 100.0 * e.K / t.robot.K : kNaN);
                          add("dfx_px", e.fx);
                          add("dfy_px", e.fy);
                          add("du0_px", e.u0);
                          add("dv0_px", e.v0);
                          for (int k = 0; k < 3; ++k)
                            add(std::string("cam_d") + "xyz"[k] + "_mm", e.camera_pose.translation()(k) * kMm);
                          add("cam_rot_deg", Eigen::AngleAxisd(e.camera_pose.linear()).angle() * kDegPerRad);
                          add("noise_deg", t.edge_noise_max_rad * kDegPerRad);
                        },
                        [&](const ArmIbvsTask& t) { addArm(t.setup); },
                        [&](const PlanningArmTask& t) { addArm(t.setup); },
                        [&](const PointIbvsTask& t) { add("pixel_noise_px", t.pixel_noise_px); },
                        [&](const auto&) {}},
             base.task);
  return c;
}

nlohmann::json specJson(const SweepSpec& s) {
  nlohmann::json j;
  j["scenario"] = {{"file_name", s.scenario_file_name}, {"text", s.scenario_text}};
  j["runs_per_point"] = s.runs;
  j["seed"] = s.seed;
  j["params"] = nlohmann::json::object();
  for (const auto& [k, v] : s.params) j["params"][k] = v;
  j["grid"] = {{"keys", s.grid_keys}, {"values", s.grid_values}};
  return j;
}

SweepSpec specFromJson(const nlohmann::json& j) {
  SweepSpec s;
  try {
    s.scenario_file_name = j.at("scenario").at("file_name").get<std::string>();
    s.scenario_text = j.at("scenario").at("text").get<std::string>();
    s.runs = j.at("runs_per_point").get<long>();
    s.seed = j.at("seed").get<std::uint64_t>();
    for (const auto& [k, v] : j.at("params").items()) s.params[k] = v.get<double>();
    s.grid_keys = j.at("grid").at("keys").get<std::vector<std::string>>();
    s.grid_values = j.at("grid").at("values").get<std::vector<std::vector<double>>>();
  } catch (const nlohmann::json::exception& e) {
    throw InvalidArgument(std::string("spec: ") + e.what());
  }
  return s;
}

std::string specHash(const SweepSpec& spec) { return fnv1a64(specJson(spec).dump() + "\n" + std::string(kVersion)); }

Sweep makeSweep(SweepSpec spec) {
  Scenario base = parseScenario(spec.scenario_text, spec.scenario_file_name);
  std::string hash = specHash(spec);
  return Sweep(std::move(spec), std::move(base), std::move(hash));
}

nlohmann::json runJson(const Sweep& sweep, const RunRecord& rec) {
  nlohmann::json sw;
  sw["spec_hash"] = sweep.hash();
  sw["index"] = rec.index;
  sw["grid_index"] = rec.grid_index;
  sw["run"] = rec.run;
  sw["seed"] = rec.seed;
  const std::vector<std::string> cols = sweep.perturbationColumns();
  for (std::size_t i = 0; i < cols.size(); ++i) sw["perturbation"][cols[i]] = rec.perturbation[i];
  return sw;
}

// ------------------------------------------------------------------ runs.csv

std::string runsCsv(const Sweep& sweep, const std::vector<RunRecord>& records) {
  // Built with append only (GCC 12 warns falsely on "literal" + std::string).
  const std::vector<std::pair<std::string, double>> scenario = scenarioColumns(sweep);
  std::vector<std::string> scenario_names;
  for (const auto& [name, v] : scenario) scenario_names.push_back(name);
  const std::vector<std::string> header = fullHeader(sweep, scenario_names);
  std::string out;
  auto cell = [&out](const std::string& v) {
    out += ',';
    out += v;
  };
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (i) out += ',';
    out += header[i];
  }
  out += '\n';
  const SweepSpec& spec = sweep.spec();
  for (const RunRecord& r : records) {
    out += std::to_string(r.index);
    cell(std::to_string(r.grid_index));
    for (std::size_t k = 0; k < spec.grid_keys.size(); ++k)
      cell(formatNumber(spec.grid_values[k][static_cast<std::size_t>(r.grid_index)], 10));
    cell(std::to_string(r.run));
    cell(std::to_string(r.seed));
    for (double v : r.perturbation) cell(formatNumber(v, 10));
    for (const auto& [name, v] : scenario) cell(formatNumber(v, 10));
    cell(csvField(r.status));
    cell(r.converged ? "1" : "0");
    for (double v : r.metrics) cell(formatNumber(v, 10));
    cell(csvField(r.note));
    cell(formatNumber(r.wall_s, 10));
    out += '\n';
  }
  return out;
}

std::vector<RunRecord> parseRunsCsv(const Sweep& sweep, const std::string& text, const std::string& what) {
  const std::vector<std::pair<std::string, double>> scenario = scenarioColumns(sweep);
  std::vector<std::string> scenario_names;
  for (const auto& [name, v] : scenario) scenario_names.push_back(name);
  const std::vector<std::string> header = fullHeader(sweep, scenario_names);
  const std::size_t np = sweep.perturbationColumns().size(), nm = sweep.metricColumns().size();
  const std::size_t ng = sweep.spec().grid_keys.size();
  std::vector<RunRecord> out;
  std::istringstream in(text);
  std::string line;
  long lineno = 0;
  auto fail = [&](const std::string& why) {
    throw InvalidArgument(what + ":" + std::to_string(lineno) + ": " + why);
  };
  auto number = [&](const std::string& s) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size()) fail("'" + s + "' is not a number");
    return v;
  };
  auto whole = [&](const std::string& s) {
    if (s.empty() || !std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); }))
      fail("'" + s + "' is not a whole number");
    return std::stoull(s);
  };
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> f = splitCsvLine(line);
    if (lineno == 1) {
      if (f != header) fail("the header is not that of this sweep's runs.csv");
      continue;
    }
    if (f.size() != header.size())
      fail(std::to_string(f.size()) + " fields, " + std::to_string(header.size()) + " expected");
    RunRecord r;
    std::size_t c = 0;
    r.index = static_cast<long>(whole(f[c++]));
    r.grid_index = static_cast<long>(whole(f[c++]));
    c += ng;
    r.run = static_cast<long>(whole(f[c++]));
    r.seed = whole(f[c++]);
    for (std::size_t k = 0; k < np; ++k) r.perturbation.push_back(number(f[c++]));
    for (const auto& [name, v] : scenario) {  // the base scenario's: the same in every row
      const double got = number(f[c++]);
      if (!(got == std::stod(formatNumber(v, 10)) || (std::isnan(got) && std::isnan(v))))
        fail(name + " is " + f[c - 1] + ", the scenario's value is " + formatNumber(v, 10));
    }
    r.status = f[c++];
    if (f[c] != "0" && f[c] != "1") fail("converged must be 0 or 1");
    r.converged = f[c++] == "1";
    for (std::size_t k = 0; k < nm; ++k) r.metrics.push_back(number(f[c++]));
    r.note = f[c++];
    r.wall_s = number(f[c++]);
    if (r.index < 0 || r.index >= sweep.totalRuns()) fail("run index " + std::to_string(r.index) + " out of range");
    if (r.grid_index != r.index / sweep.spec().runs || r.run != r.index % sweep.spec().runs ||
        r.seed != runSeed(sweep.spec().seed, r.grid_index, r.run))
      fail("run " + std::to_string(r.index) + ": grid_index, run or seed do not belong to this sweep");
    out.push_back(std::move(r));
  }
  if (lineno == 0) throw InvalidArgument(what + ": empty file");
  return out;
}

// ------------------------------------------------------------------ aggregate

nlohmann::json aggregate(const Sweep& sweep, const std::vector<RunRecord>& records, const Shard& shard,
                         bool complete) {
  const SweepSpec& spec = sweep.spec();
  nlohmann::json a;
  a["format"] = kFormat;
  a["spec_hash"] = sweep.hash();
  a["scenario"] = sweep.scenarioName();
  a["kind"] = sweep.kind();
  a["complete"] = complete;
  a["shard"] = {{"k", shard.k}, {"n", shard.n}};
  a["runs_per_point"] = spec.runs;
  a["total_runs"] = spec.totalRuns();
  a["runs_in_output"] = records.size();
  a["grid_keys"] = spec.grid_keys;
  a["success"] = "status converged; success_rate = converged / valid runs, success_rate_all = converged / runs "
                 "(invalid: the perturbed task does not validate)";
  a["percentiles"] = "nearest rank (p50, p90, p99, max) over the finite values of the converged runs";
  const std::vector<std::string> metrics = sweep.metricColumns();
  a["points"] = nlohmann::json::array();
  for (long g = 0; g < spec.gridPoints(); ++g) {
    nlohmann::json pt;
    pt["grid_index"] = g;
    pt["values"] = nlohmann::json::object();
    for (std::size_t k = 0; k < spec.grid_keys.size(); ++k)
      pt["values"][spec.grid_keys[k]] = spec.grid_values[k][static_cast<std::size_t>(g)];
    pt["params"] = sweep.pointParams(g);
    long runs = 0, valid = 0, converged = 0;
    std::map<std::string, long> statuses;
    std::vector<std::vector<double>> values(metrics.size());
    for (const RunRecord& r : records) {
      if (r.grid_index != g) continue;
      ++runs;
      ++statuses[r.status];
      if (r.status != "invalid") ++valid;
      if (!r.converged) continue;
      ++converged;
      for (std::size_t k = 0; k < metrics.size(); ++k) values[k].push_back(r.metrics[k]);
    }
    pt["runs"] = runs;
    pt["valid"] = valid;
    pt["invalid"] = runs - valid;
    pt["converged"] = converged;
    pt["success_rate"] = valid > 0 ? nlohmann::json(static_cast<double>(converged) / valid) : nlohmann::json();
    pt["success_rate_all"] = runs > 0 ? nlohmann::json(static_cast<double>(converged) / runs) : nlohmann::json();
    pt["statuses"] = statuses;
    nlohmann::json mj = nlohmann::json::object();
    for (std::size_t k = 0; k < metrics.size(); ++k) {
      long n = 0;
      for (double v : values[k]) n += std::isfinite(v) ? 1 : 0;
      nlohmann::json e;
      e["n"] = n;
      static constexpr std::pair<const char*, double> kLevels[] = {{"p50", 50.0}, {"p90", 90.0}, {"p99", 99.0},
                                                                   {"max", 100.0}};
      for (const auto& [name, p] : kLevels) {
        const double v = nearestRankPercentile(values[k], p);
        e[name] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
      }
      mj[metrics[k]] = e;
    }
    pt["metrics"] = mj;
    a["points"].push_back(pt);
  }
  return a;
}

// ------------------------------------------------------------------ output folders

namespace {
nlohmann::json sweepJson(const Sweep& sweep, const Shard& shard, std::size_t runs_in_shard,
                         const fs::path& scenario_path) {
  nlohmann::json j;
  j["format"] = kFormat;
  j["vservo_version"] = std::string(kVersion);
  j["spec_hash"] = sweep.hash();
  j["scenario"] = sweep.scenarioName();
  // Where the scenario file was read (not part of the spec: the spec holds its text); the
  // report's replay commands name it.
  if (!scenario_path.empty()) j["scenario_path"] = scenario_path.string();
  j["kind"] = sweep.kind();
  j["spec"] = specJson(sweep.spec());
  j["shard"] = {{"k", shard.k}, {"n", shard.n}, {"rule", "run index % n == k - 1"}};
  j["total_runs"] = sweep.totalRuns();
  j["runs_in_shard"] = runs_in_shard;
  return j;
}
}  // namespace

void writeOutputs(const fs::path& dir, const Sweep& sweep, const Shard& shard, const std::vector<RunRecord>& records,
                  const fs::path& scenario_path) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create '" + dir.string() + "': " + ec.message());
  const std::string csv = runsCsv(sweep, records);
  const std::vector<RunRecord> parsed = parseRunsCsv(sweep, csv, (dir / "runs.csv").string());
  const bool complete = shard.whole() && static_cast<long>(records.size()) == sweep.totalRuns();
  writeFileAtomically(dir / "sweep.json", sweepJson(sweep, shard, records.size(), scenario_path).dump(2) + "\n");
  writeFileAtomically(dir / "runs.csv", csv);
  writeFileAtomically(dir / "aggregate.json", aggregate(sweep, parsed, shard, complete).dump(2) + "\n");
}

std::pair<Sweep, Shard> readSweepJson(const fs::path& dir) {
  const fs::path p = dir / "sweep.json";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InvalidArgument("'" + dir.string() + "' is not a folder");
  if (!fs::is_regular_file(p, ec))
    throw InvalidArgument("'" + dir.string() + "': no sweep.json (not the output of vservo sweep)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(readTextFile(p));
  } catch (const nlohmann::json::parse_error& e) {
    throw InvalidArgument(p.string() + ": malformed JSON: " + e.what());
  }
  if (!j.is_object() || j.value("format", std::string()) != kFormat)
    throw InvalidArgument(p.string() + ": format is not " + std::string(kFormat));
  Shard shard;
  std::string stored_hash;
  try {
    shard.k = j.at("shard").at("k").get<long>();
    shard.n = j.at("shard").at("n").get<long>();
    stored_hash = j.at("spec_hash").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw InvalidArgument(p.string() + ": " + e.what());
  }
  if (shard.n < 1 || shard.k < 1 || shard.k > shard.n) throw InvalidArgument(p.string() + ": shard: K must be in 1..N");
  SweepSpec spec;
  try {
    spec = specFromJson(j.at("spec"));
  } catch (const std::exception& e) {
    throw InvalidArgument(p.string() + ": " + e.what());
  }
  if (specHash(spec) != stored_hash)
    throw InvalidArgument(p.string() + ": spec_hash " + stored_hash + " does not match its spec (" + specHash(spec) +
                          "): the file was edited or written by another vservo version than " + std::string(kVersion));
  try {
    return {makeSweep(std::move(spec)), shard};
  } catch (const std::exception& e) {
    throw InvalidArgument(p.string() + ": spec: " + e.what());
  }
}

fs::path readScenarioPath(const fs::path& dir) {
  try {
    const nlohmann::json j = nlohmann::json::parse(readTextFile(dir / "sweep.json"));
    if (j.is_object() && j.contains("scenario_path") && j["scenario_path"].is_string())
      return j["scenario_path"].get<std::string>();
  } catch (const std::exception&) {
  }
  return {};
}

MergedSweep merge(const std::vector<fs::path>& dirs) {
  if (dirs.empty()) throw InvalidArgument("no shard folders given");
  MergedSweep m;
  std::map<long, fs::path> by_k;
  std::vector<std::pair<Shard, fs::path>> found;
  std::string hash;
  for (const fs::path& dir : dirs) {
    // The first folder's sweep is parsed in full; the others only have to carry the same spec.
    std::optional<std::pair<Sweep, Shard>> read;
    read.emplace(readSweepJson(dir));
    const Sweep& sw = read->first;
    const Shard sh = read->second;
    std::error_code ec;
    if (!fs::is_regular_file(dir / "aggregate.json", ec))
      throw InvalidArgument("'" + dir.string() + "': no aggregate.json: shard " + shardText(sh) +
                            " did not finish (run it again)");
    if (!m.sweep) {
      m.sweep.emplace(sw);
      hash = sw.hash();
      m.scenario_path = readScenarioPath(dir);
    } else {
      if (sw.hash() != hash)
        throw InvalidArgument("'" + dir.string() + "' belongs to another sweep (spec " + sw.hash() + ") than '" +
                              dirs.front().string() + "' (spec " + hash +
                              "): same scenario text, runs, seed, parameters and grid are needed");
      if (sh.n != found.front().first.n)
        throw InvalidArgument("'" + dir.string() + "' is shard " + shardText(sh) + " but '" +
                              found.front().second.string() + "' is shard " + shardText(found.front().first) +
                              ": the folders come from different splits");
    }
    if (const auto it = by_k.find(sh.k); it != by_k.end())
      throw InvalidArgument("'" + it->second.string() + "' and '" + dir.string() + "' are both shard " +
                            shardText(sh) + " (overlapping shards)");
    by_k[sh.k] = dir;
    found.emplace_back(sh, dir);
    m.shards.push_back(sh);
  }
  const long n = found.front().first.n;
  std::string missing;
  for (long k = 1; k <= n; ++k)
    if (!by_k.count(k)) missing += (missing.empty() ? "" : ", ") + std::to_string(k) + "/" + std::to_string(n);
  if (!missing.empty()) throw InvalidArgument("missing shard(s) " + missing + " of this sweep");
  const Sweep& sw = *m.sweep;
  std::vector<const RunRecord*> slot(static_cast<std::size_t>(sw.totalRuns()), nullptr);
  std::vector<std::vector<RunRecord>> all;
  all.reserve(found.size());
  for (const auto& [sh, dir] : found) {
    const fs::path csv = dir / "runs.csv";
    std::error_code ec;
    if (!fs::is_regular_file(csv, ec)) throw InvalidArgument("'" + dir.string() + "': no runs.csv");
    all.push_back(parseRunsCsv(sw, readTextFile(csv), csv.string()));
    long expected = 0;
    for (long i = 0; i < sw.totalRuns(); ++i) expected += sh.contains(i) ? 1 : 0;
    for (const RunRecord& r : all.back()) {
      if (!sh.contains(r.index))
        throw InvalidArgument(csv.string() + ": run " + std::to_string(r.index) + " does not belong to shard " +
                              shardText(sh));
      if (slot[static_cast<std::size_t>(r.index)])
        throw InvalidArgument(csv.string() + ": run " + std::to_string(r.index) + " appears twice");
      slot[static_cast<std::size_t>(r.index)] = &r;
    }
    if (static_cast<long>(all.back().size()) != expected)
      throw InvalidArgument(csv.string() + ": " + std::to_string(all.back().size()) + " runs, shard " +
                            shardText(sh) + " has " + std::to_string(expected));
  }
  m.records.reserve(slot.size());
  for (std::size_t i = 0; i < slot.size(); ++i) {
    if (!slot[i]) throw InvalidArgument("run " + std::to_string(i) + " is in none of the shards");
    m.records.push_back(*slot[i]);
  }
  return m;
}

}  // namespace vservo::sweep
