// vservo/io/sweep_files.hpp - a sweep's files (docs/robustness.md): sweep.json (the spec and its
// shard), runs.csv (one row per run) and aggregate.json (per grid point), the spec's canonical
// JSON and its hash, and the merge of the shards of one sweep. The engine is
// experiments/sweep.hpp.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "vservo/experiments/sweep.hpp"

namespace vservo::sweep {

/// Canonical JSON of a spec (the hash is taken over its dump).
nlohmann::json specJson(const SweepSpec& spec);
/// Inverse of specJson; throws InvalidArgument naming the field.
SweepSpec specFromJson(const nlohmann::json& j);
/// 16 hex digits: FNV-1a 64 of specJson(spec).dump() and the vservo version.
std::string specHash(const SweepSpec& spec);

/// Parses the spec's scenario text and builds the sweep. Throws ScenarioError (bad scenario
/// text) or InvalidArgument (bad spec).
Sweep makeSweep(SweepSpec spec);

/// The base scenario's own calibration error and noise (what the sweep's perturbations are added
/// to, or what a noise setting replaces), as runs.csv's `scenario_<column>` columns: I4R the
/// model errors of the file's `calibration_error` (the perturbation columns' units) and its edge
/// noise; the arm kinds the controller's intrinsics error and the pixel noise; ibvs the pixel noise.
std::vector<std::pair<std::string, double>> scenarioColumns(const Sweep& sweep);

/// runs.csv: header and one row per record (records in index order): index, grid_index,
/// grid_<key>..., run, seed, the perturbation columns, the scenario columns (scenarioColumns,
/// the same in every row), status, converged, the metrics, note, wall_s. Numbers with 10
/// significant digits, "nan" when missing; the note is quoted when needed.
std::string runsCsv(const Sweep& sweep, const std::vector<RunRecord>& records);
/// Parses runs.csv text written by runsCsv for this sweep; throws InvalidArgument (`what` names
/// the file in messages).
std::vector<RunRecord> parseRunsCsv(const Sweep& sweep, const std::string& text, const std::string& what);

/// aggregate.json: per grid point the runs, status counts, success rate (converged / valid runs)
/// and percentiles 50/90/99/max of every metric over the converged runs.
nlohmann::json aggregate(const Sweep& sweep, const std::vector<RunRecord>& records, const Shard& shard,
                         bool complete);

/// Writes sweep.json, runs.csv and aggregate.json (in this order, each atomically) into `dir`
/// (created). The aggregate is computed from the runs.csv text. `scenario_path`, when given, is
/// recorded in sweep.json (where the scenario file was read; not part of the spec or its hash).
void writeOutputs(const std::filesystem::path& dir, const Sweep& sweep, const Shard& shard,
                  const std::vector<RunRecord>& records, const std::filesystem::path& scenario_path = {});

/// The scenario_path recorded in DIR/sweep.json, or empty.
std::filesystem::path readScenarioPath(const std::filesystem::path& dir);

/// The "sweep" block a replayed run's summary.json carries (spec hash, index, seed, perturbation).
nlohmann::json runJson(const Sweep& sweep, const RunRecord& record);

/// What merge() read: the sweep and every run, in index order.
struct MergedSweep {
  std::optional<Sweep> sweep;
  std::vector<RunRecord> records;
  std::vector<Shard> shards;  ///< as found, in argument order
  std::filesystem::path scenario_path;  ///< the first folder's recorded scenario path (or empty)
};

/// Reads the output folders of the shards of one sweep and checks that they are exactly its N
/// shards: the same spec (hash), each shard once, none missing, every run present once in the
/// shard it belongs to. Throws InvalidArgument with the reason (naming the folder).
MergedSweep merge(const std::vector<std::filesystem::path>& dirs);

/// Reads a sweep output folder's sweep.json and returns the sweep and its shard.
std::pair<Sweep, Shard> readSweepJson(const std::filesystem::path& dir);

}  // namespace vservo::sweep
