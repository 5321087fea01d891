// vservo sweep SCENARIO --runs N [--grid KEY=V,...] [--KEY VALUE ...] --out DIR: robustness sweeps;
// vservo merge DIR... --out DIR: combines the shards of one sweep. The engine is
// include/vservo/experiments/sweep.hpp (files: io/sweep_files.hpp); this file parses the arguments, draws the progress bar and writes.
#include "sweep_command.hpp"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "vservo/core/error.hpp"
#include "vservo/io/atomic_file.hpp"
#include "vservo/io/results.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/io/sweep_files.hpp"
#include "vservo/core/units.hpp"

namespace vservo::app {

namespace {
namespace fs = std::filesystem;
constexpr int kInterrupted = 130;  ///< 128 + SIGINT, the shell's convention

std::atomic<bool> g_stop{false};
extern "C" void onSweepSignal(int) { g_stop.store(true); }

std::string dashedOption(std::string_view key) {
  std::string s(key);
  for (char& c : s)
    if (c == '_') c = '-';
  return s;
}

/// Checks (creating nothing) that `out` can receive the files `names`; empty when fine.
std::string checkOutput(const fs::path& out, bool overwrite, std::initializer_list<const char*> names) {
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec)) return "'" + out.string() + "' exists and is not a folder";
    if (!overwrite)
      for (const char* f : names)
        if (fs::exists(out / f, ec))
          return "'" + out.string() + "' already holds results (" + f + "); pass --overwrite to replace them";
    return {};
  }
  fs::path p = out.has_parent_path() ? out.parent_path() : fs::path(".");
  while (!p.empty() && !fs::exists(p, ec)) p = p.parent_path();
  if (!p.empty() && !fs::is_directory(p, ec)) return "'" + p.string() + "' is not a folder";
  return {};
}

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

/// The progress bar on stderr: redrawn in place on a terminal (at most 5 times a second), plain
/// lines every 10 % (or 60 s) otherwise.
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled), tty_(::isatty(STDERR_FILENO) == 1) {}
  void operator()(const sweep::Progress& p) {
    if (!enabled_) return;
    const bool last = p.done == p.total;
    const double rate = p.elapsed_s > 0 ? p.done / p.elapsed_s : 0.0;
    const double eta = rate > 0 ? (p.total - p.done) / rate : kNaN;
    char line[200];
    const double frac = p.total > 0 ? static_cast<double>(p.done) / p.total : 1.0;
    if (last && printed_last_) return;
    if (tty_) {
      if (!last && p.elapsed_s - last_draw_ < 0.2) return;
      printed_last_ = last;
      last_draw_ = p.elapsed_s;
      constexpr int kWidth = 30;
      const int fill = static_cast<int>(frac * kWidth);
      std::string bar(static_cast<std::size_t>(fill), '#');
      bar.append(static_cast<std::size_t>(kWidth - fill), '.');
      std::snprintf(line, sizeof line, "\r[%s] %ld/%ld %3.0f%%  %.2f runs/s  %s %s  (%d threads)\033[K", bar.c_str(),
                    p.done, p.total, 100.0 * frac, rate, last ? "took" : "ETA",
                    last ? hms(p.elapsed_s).c_str() : hms(eta).c_str(), p.threads);
      std::cerr << line << (last ? "\n" : "") << std::flush;
      return;
    }
    const long step = std::max(1L, p.total / 10);
    if (!last && p.done < next_ && p.elapsed_s - last_draw_ < 60.0) return;
    printed_last_ = last;
    while (next_ <= p.done) next_ += step;
    last_draw_ = p.elapsed_s;
    std::snprintf(line, sizeof line, "vservo sweep: %ld/%ld runs (%.0f%%), %.2f runs/s, %s %s, %d threads\n", p.done,
                  p.total, 100.0 * frac, rate, last ? "took" : "ETA",
                  last ? hms(p.elapsed_s).c_str() : hms(eta).c_str(), p.threads);
    std::cerr << line << std::flush;
  }

 private:
  bool enabled_;
  bool tty_;
  double last_draw_ = -1e9;
  long next_ = 0;
  bool printed_last_ = false;
};

bool parseNumber(const std::string& s, double& v) {
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && std::isfinite(v);
}

/// The sweep's spec from the arguments; throws InvalidArgument naming the option.
sweep::SweepSpec specFromArgs(const SweepArgs& a) {
  sweep::SweepSpec spec;
  std::error_code ec;
  if (!fs::is_regular_file(a.scenario, ec))
    throw InvalidArgument(a.scenario.string() + ": " + (fs::exists(a.scenario, ec) ? "not a file" : "no such file"));
  std::ifstream in(a.scenario, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (!in) throw InvalidArgument(a.scenario.string() + ": cannot be read");
  spec.scenario_text = ss.str();
  spec.scenario_file_name = a.scenario.filename().string();
  spec.runs = a.runs;
  spec.seed = a.seed;
  for (const auto& [key, opt] : a.given)
    if (opt->count() > 0) spec.params[key] = a.values.at(key);
  for (const std::string& g : a.grid) {
    const std::size_t eq = g.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InvalidArgument("--grid '" + g + "': expected KEY=V1,V2,... (e.g. noise_deg=0,0.2,0.4)");
    const std::string key = g.substr(0, eq);
    std::vector<double> values;
    std::stringstream list(g.substr(eq + 1));
    std::string item;
    while (std::getline(list, item, ',')) {
      double v = 0;
      if (!parseNumber(item, v)) throw InvalidArgument("--grid " + key + ": '" + item + "' is not a number");
      values.push_back(v);
    }
    if (values.empty()) throw InvalidArgument("--grid " + key + ": no values");
    if (spec.params.count(key))
      throw InvalidArgument("--grid " + key + " and --" + dashedOption(key) + " both given (the grid sets it)");
    spec.grid_keys.push_back(key);
    spec.grid_values.push_back(std::move(values));
  }
  return spec;
}

/// One line per grid point: success and the spread of the headline metrics.
void printSummary(const sweep::Sweep& sw, const nlohmann::json& agg) {
  const std::vector<std::string> headline =
      sw.kind() == "i4r"       ? std::vector<std::string>{"tail_theta_deg", "final_position_mm"}
      : sw.kind() == "hexapod" ? std::vector<std::string>{"final_position_mm", "final_rotation_deg"}
                               : std::vector<std::string>{"final_error_px"};
  for (const auto& pt : agg["points"]) {
    std::string where;
    for (const auto& [k, v] : pt["values"].items()) {
      where += where.empty() ? "" : ", ";
      where += k;
      where += " = ";
      where += v.dump();
    }
    std::cout << (where.empty() ? std::string() : "  " + where + ": ") << pt["converged"].get<long>() << "/"
              << pt["valid"].get<long>() << " converged";
    if (pt["invalid"].get<long>() > 0) std::cout << " (" << pt["invalid"].get<long>() << " invalid)";
    for (const std::string& m : headline) {
      if (!pt["metrics"].contains(m)) continue;  // a kind without this metric
      const auto& e = pt["metrics"][m];
      if (e["n"].get<long>() > 0)
        std::cout << ", " << m << " p50 " << e["p50"].get<double>() << " p90 " << e["p90"].get<double>() << " max "
                  << e["max"].get<double>();
    }
    std::cout << "\n";
  }
}
}  // namespace

CLI::App* addSweepCommand(CLI::App& app, SweepArgs& a) {
  CLI::App* c = app.add_subcommand(
      "sweep", "Robustness sweep: N seeded runs of a scenario per grid point with random perturbations "
               "(docs/robustness.md)");
  c->add_option("scenario", a.scenario, "Base scenario file (YAML, docs/scenarios.md)")->required();
  c->add_option("--out,-o", a.out, "Output folder: sweep.json, runs.csv, aggregate.json (with --replay: "
                                   "summary.json, trajectory.csv)")
      ->required();
  c->add_option("--runs,-n", a.runs, "Runs per grid point (default 20)")->check(CLI::Range(1L, 100000000L));
  c->add_option("--seed", a.seed, "Sweep seed (default 1); run i's perturbation depends only on (seed, grid "
                                  "index, run index)");
  c->add_option("--grid", a.grid,
                "KEY=V1,V2,...: the grid axis (repeat for keys that vary together, same number of values)");
  for (const sweep::ParameterInfo& p : sweep::parameters()) {
    const std::string desc = std::string(p.setting ? "[setting, " : "[amplitude, ") + std::string(p.unit) +
                             ", " + std::string(p.kinds) + "] " + std::string(p.meaning);
    a.given[std::string(p.key)] =
        c->add_option("--" + dashedOption(p.key), a.values[std::string(p.key)], desc)
            ->check(CLI::Range(0.0, sweep::parameterLimit(p)));
  }
  c->add_option("--threads,-j", a.threads, "Worker threads (default: every core, hardware_concurrency)")
      ->check(CLI::Range(0, 4096));
  c->add_option("--shard", a.shard, "K/N: run only the runs with index % N == K - 1 (1 <= K <= N), for "
                                    "job arrays; combine the N folders with vservo merge");
  c->add_option("--replay", a.replay, "Write run INDEX of the sweep as a full run (summary.json, "
                                      "trajectory.csv) into --out instead of sweeping")
      ->check(CLI::Range(0L, 1000000000000L));
  c->add_flag("--overwrite", a.overwrite, "Replace results already in the output folder");
  c->add_flag("--no-progress", a.no_progress, "No progress bar on stderr");
  c->add_flag("--quiet,-q", a.quiet, "Print nothing but errors (no progress, no summary)");
  c->footer(
      "Amplitudes draw uniformly within +-a (or [0, a] for angles about random axes) for every run; settings\n"
      "apply the same value to every run. A parameter not given keeps the scenario's value (amplitude 0).\n"
      "Runs: index = grid_index * runs + run; run i's random numbers come from mt19937_64 seeded by\n"
      "splitmix64(seed, grid index, run), so the results do not depend on --threads, --shard or the order.\n"
      "Outputs (atomic): sweep.json (the spec and its hash), runs.csv (one row per run, in index order;\n"
      "wall_s, last, is the only column that varies between executions), aggregate.json (per grid point:\n"
      "runs, statuses, success rate = converged / valid runs, p50/p90/p99/max of every metric over the\n"
      "converged runs). A perturbed task that does not validate is a run with status invalid.\n"
      "Planning runs share one process-wide IPOPT lock (MUMPS is not thread-safe); their simulated\n"
      "stages run in parallel.\n"
      "Exit status: 0 done, 2 bad input (nothing written), 3 a run raised an internal error (results\n"
      "written, status error), 130 interrupted (nothing written).\n"
      "Example: vservo sweep scenarios/i4r_paper_noise02.yaml --runs 30 --grid noise_deg=0,0.2,0.4 --out /tmp/s");
  return c;
}

CLI::App* addMergeCommand(CLI::App& app, MergeArgs& a) {
  CLI::App* c = app.add_subcommand(
      "merge", "Combine the shard folders of one sweep (vservo sweep --shard K/N) into the full sweep's outputs");
  c->add_option("dirs", a.dirs, "The N shard folders (any order)")->required();
  c->add_option("--out,-o", a.out, "Output folder: sweep.json, runs.csv, aggregate.json")->required();
  c->add_flag("--overwrite", a.overwrite, "Replace results already in the output folder");
  c->add_flag("--quiet,-q", a.quiet, "Print nothing but errors");
  c->footer(
      "Checks that the folders are the N shards of one sweep (same spec hash, every shard once, every run\n"
      "present once) and writes what the unsharded sweep writes: the same runs.csv (up to wall_s) and a\n"
      "byte-identical aggregate.json. Exit status: 0 merged, 2 bad input (nothing written).");
  return c;
}

int sweepCommand(const SweepArgs& a) {
  std::optional<sweep::Sweep> sw;
  sweep::Shard shard;
  try {
    if (!a.shard.empty()) shard = sweep::parseShard(a.shard);
  } catch (const InvalidArgument& e) {
    std::cerr << "vservo sweep: --shard " << e.what() << "\n";
    return kBadInput;
  }
  try {
    sw.emplace(sweep::makeSweep(specFromArgs(a)));
    if (a.replay >= 0 && a.replay >= sw->totalRuns())
      throw InvalidArgument("--replay " + std::to_string(a.replay) + ": the sweep has runs 0.." +
                            std::to_string(sw->totalRuns() - 1));
  } catch (const ScenarioError& e) {
    std::cerr << "vservo sweep: " << e.what() << "\n";
    return kBadInput;
  } catch (const InvalidArgument& e) {
    std::cerr << "vservo sweep: " << e.what() << "\n";
    return kBadInput;
  }
  const bool replay = a.replay >= 0;
  const std::string why = replay ? checkOutput(a.out, a.overwrite, {"summary.json", "trajectory.csv"})
                                 : checkOutput(a.out, a.overwrite, {"sweep.json", "runs.csv", "aggregate.json"});
  if (!why.empty()) {
    std::cerr << "vservo sweep: --out: " << why << "\n";
    return kBadInput;
  }

  std::signal(SIGINT, onSweepSignal);
  std::signal(SIGTERM, onSweepSignal);
  if (replay) {
    RunResult res;
    RunControl control;
    control.interrupt = &g_stop;
    const sweep::RunRecord r = sw->run(a.replay, control, &res);
    if (r.status == "invalid") {
      std::cerr << "vservo sweep: run " << a.replay << " is invalid: " << r.note << "\n";
      return kBadInput;
    }
    if (r.status == "error") {
      std::cerr << "vservo sweep: internal error in run " << a.replay << ": " << r.note << "\n";
      return kInternalError;
    }
    try {
      std::error_code ec;
      fs::create_directories(a.out, ec);
      sweep::PerturbedRun pr = sw->perturb(a.replay);
      nlohmann::json summary = summaryJson(pr.scenario, res);
      summary["scenario_file"] = sw->spec().scenario_file_name;
      summary["sweep"] = sweep::runJson(*sw, r);
      writeFileAtomically(a.out / "trajectory.csv", trajectoryCsv(res.trajectory));
      writeFileAtomically(a.out / "summary.json", summary.dump(2) + "\n");
    } catch (const std::exception& e) {
      std::cerr << "vservo sweep: --out: " << e.what() << "\n";
      return kBadInput;
    }
    if (!a.quiet)
      std::cout << sw->scenarioName() << " run " << a.replay << " (seed " << r.seed << "): " << r.status << " -> "
                << (a.out / "summary.json").string() << "\n";
    return r.converged ? kConverged : kNotConverged;
  }

  ProgressBar bar(!a.quiet && !a.no_progress);
  sweep::ExecuteOptions opt;
  opt.threads = a.threads;
  opt.shard = shard;
  opt.interrupt = &g_stop;
  opt.progress = [&bar](const sweep::Progress& p) { bar(p); };
  const sweep::ExecuteResult res = sweep::execute(*sw, opt);
  if (res.interrupted) {
    long done = 0;
    for (const auto& r : res.records) done += r.status.empty() || r.status == "interrupted" ? 0 : 1;
    std::cerr << "vservo sweep: interrupted after " << done << " of " << res.records.size()
              << " runs; nothing written\n";
    return kInterrupted;
  }
  try {
    sweep::writeOutputs(a.out, *sw, shard, res.records, fs::absolute(a.scenario).lexically_normal());
  } catch (const std::exception& e) {
    std::cerr << "vservo sweep: --out: " << e.what() << "\n";
    return kBadInput;
  }
  long errors = 0;
  for (const auto& r : res.records) errors += r.status == "error" ? 1 : 0;
  if (!a.quiet) {
    const nlohmann::json agg = nlohmann::json::parse(std::ifstream(a.out / "aggregate.json"));
    std::cout << sw->scenarioName() << " (" << sw->kind() << "), " << res.records.size() << " runs"
              << (shard.whole() ? std::string() : " of shard " + a.shard) << ", spec " << sw->hash() << ", "
              << res.threads << " threads, " << hms(res.wall_s) << " -> " << (a.out / "aggregate.json").string()
              << "\n";
    printSummary(*sw, agg);
  }
  if (errors > 0) {
    std::cerr << "vservo sweep: " << errors << " runs ended with an internal error (status error in runs.csv, "
              << "the message in its note column)\n";
    return kInternalError;
  }
  return 0;
}

int mergeCommand(const MergeArgs& a) {
  sweep::MergedSweep m;
  try {
    m = sweep::merge(a.dirs);
  } catch (const std::exception& e) {
    std::cerr << "vservo merge: " << e.what() << "\n";
    return kBadInput;
  }
  if (const std::string why = checkOutput(a.out, a.overwrite, {"sweep.json", "runs.csv", "aggregate.json"});
      !why.empty()) {
    std::cerr << "vservo merge: --out: " << why << "\n";
    return kBadInput;
  }
  std::error_code ec;
  for (const fs::path& d : a.dirs)
    if (fs::exists(a.out, ec) && fs::equivalent(d, a.out, ec)) {
      std::cerr << "vservo merge: --out: '" << a.out.string() << "' is one of the shard folders\n";
      return kBadInput;
    }
  try {
    sweep::writeOutputs(a.out, *m.sweep, sweep::Shard{}, m.records, m.scenario_path);
  } catch (const std::exception& e) {
    std::cerr << "vservo merge: --out: " << e.what() << "\n";
    return kBadInput;
  }
  if (!a.quiet) {
    std::cout << m.sweep->scenarioName() << ": " << m.shards.size() << " shards, " << m.records.size()
              << " runs, spec " << m.sweep->hash() << " -> " << (a.out / "aggregate.json").string() << "\n";
    printSummary(*m.sweep, nlohmann::json::parse(std::ifstream(a.out / "aggregate.json")));
  }
  return 0;
}

}  // namespace vservo::app
