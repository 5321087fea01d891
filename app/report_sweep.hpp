// vservo report on sweep folders (what `vservo sweep` writes: sweep.json, runs.csv,
// aggregate.json; docs/robustness.md): the data of a sweep's page in the report (docs/report.md).
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace vservo::app {

/// True when `dir` holds a sweep.json (a sweep's output folder).
bool isSweepFolder(const std::filesystem::path& dir);

/// The sweep in `dir` for the report: sweep.json (checked against its spec hash), aggregate.json
/// and runs.csv (parsed and checked against the sweep), the overall success rate and error
/// statistics, the base scenario's own calibration error and noise, and the worst runs with the
/// command that replays each one (`vservo sweep ... --replay INDEX --out DIR/replay_INDEX`).
/// `name` is the sweep's name in the report. Throws vservo::InvalidArgument naming the file
/// (a folder that is not a finished sweep, a malformed or edited file).
nlohmann::json loadSweep(const std::filesystem::path& dir, const std::string& name);

/// Quotes `s` for a POSIX shell when it holds anything but [A-Za-z0-9_./=,:+-@%].
std::string shellQuote(const std::string& s);

}  // namespace vservo::app
