// vservo/io/sweep.hpp - robustness sweeps: one base scenario run many times with seeded random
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
// unsharded sweep (runs.csv up to its last column, wall_s).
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

#include <nlohmann/json.hpp>

#include "vservo/io/scenario.hpp"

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
  /// Canonical JSON (the hash is taken over its dump).
  nlohmann::json toJson() const;
  /// Inverse of toJson; throws InvalidArgument naming the field.
  static SweepSpec fromJson(const nlohmann::json& j);
  /// 16 hex digits: FNV-1a 64 of toJson().dump() and the vservo version.
  std::string hash() const;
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

/// A sweep ready to run. Construction parses the scenario and checks the spec: every parameter
/// applies to the kind, values are finite and >= 0, the grid is rectangular, the unperturbed
/// task validates. Throws ScenarioError (bad scenario text) or InvalidArgument (bad spec).
class Sweep {
 public:
  explicit Sweep(SweepSpec spec);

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

/// runs.csv: header and one row per record (records in index order). Numbers with 10
/// significant digits, "nan" when missing; the note is quoted when needed.
std::string runsCsv(const Sweep& sweep, const std::vector<RunRecord>& records);
/// Parses runs.csv text written by runsCsv for this sweep; throws InvalidArgument (`what` names
/// the file in messages).
std::vector<RunRecord> parseRunsCsv(const Sweep& sweep, const std::string& text, const std::string& what);

/// Nearest-rank percentile (p in (0, 100]) of finite values; NaN when there are none.
double nearestRankPercentile(std::vector<double> values, double p);

/// aggregate.json: per grid point the runs, status counts, success rate (converged / valid runs)
/// and percentiles 50/90/99/max of every metric over the converged runs.
nlohmann::json aggregate(const Sweep& sweep, const std::vector<RunRecord>& records, const Shard& shard,
                         bool complete);

/// Writes sweep.json, runs.csv and aggregate.json (in this order, each atomically) into `dir`
/// (created). The aggregate is computed from the runs.csv text.
void writeOutputs(const std::filesystem::path& dir, const Sweep& sweep, const Shard& shard,
                  const std::vector<RunRecord>& records);

/// What merge() read: the sweep and every run, in index order.
struct MergedSweep {
  std::optional<Sweep> sweep;
  std::vector<RunRecord> records;
  std::vector<Shard> shards;  ///< as found, in argument order
};

/// Reads the output folders of the shards of one sweep and checks that they are exactly its N
/// shards: the same spec (hash), each shard once, none missing, every run present once in the
/// shard it belongs to. Throws InvalidArgument with the reason (naming the folder).
MergedSweep merge(const std::vector<std::filesystem::path>& dirs);

/// Reads a sweep output folder's sweep.json and returns the sweep and its shard.
std::pair<Sweep, Shard> readSweepJson(const std::filesystem::path& dir);

}  // namespace vservo::sweep
