// vservo/io/scenario_file.hpp - scenario files (YAML): load and validate.
//
// The schema is documented in docs/scenarios.md. Every problem is reported as a ScenarioError
// "file:line:column: field: reason" before anything is run or written. Lengths and angles in the
// files are in the units their field names say (_mm, _deg, ...); the tasks they produce are SI.
#pragma once

#include <filesystem>
#include <string>

#include "vservo/experiments/scenario.hpp"

namespace vservo {

/// Loads and validates a scenario file. Throws ScenarioError.
Scenario loadScenario(const std::filesystem::path& file);

/// Loads and validates a scenario from YAML text; `file` is used in messages only.
Scenario parseScenario(const std::string& yaml_text, const std::string& file);

}  // namespace vservo
