// vservo/experiments/sweep.hpp - robustness sweeps: one base scenario run many times with seeded random
// perturbations (measurement noise, calibration errors of the controller's model, start poses),
// on a pool of threads, with outputs that do not depend on the number of threads, the shard split
// or the order of execution (docs/robustness.md).
//
// Frames and units: the perturbations are given in the units their names say (_mm, _deg, _px,
// _pct) and applied in the frames of each task (I4R: base frame b for the kinematic parameters and
// the start pose, the model's cMb = cMb * dT for the camera pose; arm and free camera: the start
// camera moved by dT expressed in its own frame c). The tasks themselves are SI (m, rad, s).
//
// Determinism: run `index` = grid_index * runs + run draws its perturbation from its own
// std::mt19937_64 seeded by runSeed(sweep seed, grid_index, run) (splitmix64), always in the same
// order whatever the amplitudes; the simulation's own seed is derived from the same run seed. A
// run is a pure function of (spec, index). runs.csv and aggregate.json are written from the
// records in index order, and the aggregate is always computed from the text of runs.csv (the
// full run and `merge` take the same path), so a merged set of shards is byte-identical to the
// unsharded sweep (runs.csv up to its last column, wall_s). The files (runs.csv, aggregate.json,
// sweep.json), the spec's canonical JSON and its hash are io/sweep_files.hpp's; makeSweep() there
// builds a Sweep from a spec.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vservo/experiments/scenario.hpp"

namespace vservo::sweep {

/// One perturbation parameter (`vservo sweep --help` and docs/robustness.md list them all).
struct ParameterInfo {
  std::string_view key;      ///< e.g. "kin_mm"; the command-line option is --kin-mm
  std::string_view unit;     ///< "mm", "deg", "px", "%"
  bool setting;              ///< true: a value given to every run (a noise level); false: an amplitude
  std::string_view kinds;    ///< the scenario kinds it applies to, comma separated
  std::string_view meaning;  ///< what it changes and how it is drawn
};

/// The parameter table (fixed order).
const std::vector<ParameterInfo>& parameters();
/// The entry for `key`, or nullptr.
const ParameterInfo* findParameter(std::string_view key);
/// Largest value a parameter accepts, by its unit: 10000 mm, 180 deg, 1000 px, 100 %. Beyond it
/// every perturbed run would be invalid (or the perturbation meaningless): bad input, not a sweep.
double parameterLimit(const ParameterInfo& p);

/// What a sweep is: everything its results depend on (hashed), nothing about how it is run
/// (threads, shard, output folder).
struct SweepSpec {
  std::string scenario_file_name;  ///< file name only (informative, part of the hash)
  std::string scenario_text;       ///< the scenario's YAML text
  long runs = 20;                  ///< runs per grid point (>= 1)
  std::uint64_t seed = 1;          ///< the sweep seed
  std::map<std::string, double> params;  ///< fixed parameter values (keys of parameters())
  /// One grid axis: every key takes its k-th value at grid point k (several keys vary together,
  /// all lists have the same length). Empty: a single point.
  std::vector<std::string> grid_keys;
  std::vector<std::vector<double>> grid_values;  ///< [key][point]

  long gridPoints() const;
  long totalRuns() const { return gridPoints() * runs; }
};

/// `--shard K/N`: run `index` belongs to shard K when index % N == K - 1 (interleaved, so every
/// shard gets a share of every grid point).
struct Shard {
  long k = 1;
  long n = 1;
  bool contains(long index) const { return index % n == k - 1; }
  bool whole() const { return n == 1; }
};
/// Parses "K/N" (1 <= K <= N); throws InvalidArgument with the reason.
Shard parseShard(const std::string& text);

/// The seed of run (grid_index, run) of a sweep seeded `seed` (splitmix64 of the three).
std::uint64_t runSeed(std::uint64_t seed, long grid_index, long run);

/// One row of runs.csv.
struct RunRecord {
  long index = 0;
  long grid_index = 0;
  long run = 0;
  std::uint64_t seed = 0;
  std::vector<double> perturbation;  ///< Sweep::perturbationColumns()
  std::string status;                ///< summary.json's status, or "invalid" / "error"
  bool converged = false;
  std::vector<double> metrics;       ///< Sweep::metricColumns(); NaN when not available
  std::string note;                  ///< why invalid / error; the planner's status (planning)
  double wall_s = 0.0;               ///< wall time of the run (not deterministic; last column)
};

/// A run's task with its perturbation applied, before it is run.
struct PerturbedRun {
  RunRecord record;     ///< index, seed and perturbation filled in
  Scenario scenario;    ///< the base scenario with the perturbation
  std::string invalid;  ///< non-empty: the perturbed task does not validate (the reason)
};

/// A sweep ready to run. Construction checks the spec against the base scenario (the spec's
/// scenario text, parsed: io/sweep_files.hpp's makeSweep does both): every parameter applies to
/// the kind, values are finite and >= 0, the grid is rectangular, the unperturbed task validates.
/// `hash` identifies the spec in the output files. Throws InvalidArgument (bad spec).
class Sweep {
 public:
  Sweep(SweepSpec spec, Scenario base, std::string hash);

  const SweepSpec& spec() const { return spec_; }
  const std::string& hash() const { return hash_; }
  const std::string& kind() const { return base_.kind; }
  const std::string& scenarioName() const { return base_.name; }
  long totalRuns() const { return spec_.totalRuns(); }

  std::vector<std::string> perturbationColumns() const;
  std::vector<std::string> metricColumns() const;
  /// The header of runs.csv.
  std::vector<std::string> csvHeader() const;
  /// The parameter values at grid point g (fixed values overridden by the grid).
  std::map<std::string, double> pointParams(long grid_index) const;

  /// The task of run `index` with its perturbation (deterministic).
  PerturbedRun perturb(long index) const;
  /// Runs run `index`: its row, and optionally its full result (summary.json, trajectory.csv).
  /// Never throws for a run's failure: an invalid perturbed task is status "invalid", an
  /// exception inside the run status "error" (note: the message).
  RunRecord run(long index, const RunControl& control = {}, RunResult* result = nullptr) const;

 private:
  SweepSpec spec_;
  std::string hash_;
  Scenario base_;
};

/// Reported about every 0.25 s while a sweep runs, and once at the end.
struct Progress {
  long done = 0;
  long total = 0;
  double elapsed_s = 0.0;
  int threads = 1;
};

struct ExecuteOptions {
  int threads = 0;  ///< 0: std::thread::hardware_concurrency()
  Shard shard;
  const std::atomic<bool>* interrupt = nullptr;  ///< stops handing out runs, interrupts running ones
  std::function<void(const Progress&)> progress;  ///< called from the calling thread only
};

struct ExecuteResult {
  std::vector<RunRecord> records;  ///< the shard's runs in index order (complete unless interrupted)
  bool interrupted = false;
  int threads = 1;
  double wall_s = 0.0;
};

/// Runs the shard's runs on a pool of threads. Planning runs (IPOPT with MUMPS, which is not
/// thread-safe) hold a process-wide lock: they run one at a time per process; spread them over
/// processes with shards.
ExecuteResult execute(const Sweep& sweep, const ExecuteOptions& options = {});

/// Nearest-rank percentile (p in (0, 100]) of finite values; NaN when there are none.
double nearestRankPercentile(std::vector<double> values, double p);

}  // namespace vservo::sweep
