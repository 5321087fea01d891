// vservo/io/results.hpp - a run's result files: summary.json from the typed summary
// (experiments/run_result.hpp; the keys are listed in docs/cli.md) with the scenario's geometry for
// the report (docs/report.md), and trajectory.csv from the trajectory table.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "vservo/experiments/scenario.hpp"

namespace vservo {

/// summary.json's content: the typed summary's fields under the documented keys, and a
/// "geometry" block (frames, units and the task's geometry for the report's 3D and image views).
nlohmann::json summaryJson(const Scenario& scenario, const RunResult& result);

/// trajectory.csv: a header row, numbers with 12 significant digits ("nan" for missing values),
/// the text column last.
std::string trajectoryCsv(const TrajectoryLog& log);

}  // namespace vservo
