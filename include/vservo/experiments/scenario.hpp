// vservo/experiments/scenario.hpp - a loaded experiment of one of the scenario kinds, and running
// it. Scenario files are read by io/scenario_file.hpp; docs/scenarios.md is the format.
#pragma once

#include <string>
#include <string_view>
#include <variant>

#include "vservo/experiments/arm.hpp"
#include "vservo/experiments/hexapod.hpp"
#include "vservo/experiments/i4r.hpp"
#include "vservo/experiments/point_ibvs.hpp"

namespace vservo {

using ExperimentTask = std::variant<PointIbvsTask, I4rTask, ArmIbvsTask, PlanningArmTask, HexapodTask>;

/// The scenario kind of a task: "ibvs", "i4r", "arm_ibvs", "planning".
std::string_view kindOf(const ExperimentTask& task);

struct Scenario {
  std::string file;  ///< path as given (messages only)
  std::string name;  ///< 'name' field, or the file stem
  std::string kind;  ///< 'kind' field: "ibvs", ...
  ExperimentTask task;
};

/// Runs a loaded scenario. Throws InvalidArgument if its task does not validate.
RunResult runScenario(const Scenario& scenario, const RunControl& control = {});

}  // namespace vservo
