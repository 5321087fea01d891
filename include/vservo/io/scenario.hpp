// vservo/io/scenario.hpp - scenario files (YAML): load, validate, run.
//
// The schema is documented in docs/scenarios.md. Every problem is reported as a ScenarioError
// "file:line:column: field: reason" before anything is run or written.
#pragma once

#include <filesystem>
#include <string>
#include <variant>

#include "vservo/simulation/arm_tasks.hpp"
#include "vservo/simulation/i4r_sim.hpp"
#include "vservo/simulation/planning_task.hpp"
#include "vservo/simulation/point_ibvs_sim.hpp"

namespace vservo {

struct Scenario {
  std::string file;  ///< path as given
  std::string name;  ///< 'name' field, or the file stem
  std::string kind;  ///< 'kind' field: "ibvs", ...
  std::variant<PointIbvsTask, I4rTask, ArmIbvsTask, PlanningArmTask> task;
};

/// Loads and validates a scenario file. Throws ScenarioError.
Scenario loadScenario(const std::filesystem::path& file);

/// Loads and validates a scenario from YAML text; `file` is used in messages only.
Scenario parseScenario(const std::string& yaml_text, const std::string& file);

/// Runs a loaded scenario.
RunResult runScenario(const Scenario& scenario, const RunControl& control = {});

}  // namespace vservo
