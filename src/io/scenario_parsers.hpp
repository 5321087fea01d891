// Private: one parser per scenario kind.
#pragma once

#include "vservo/io/scenario_file.hpp"
#include "yaml_field.hpp"

namespace vservo::yaml {

PointIbvsTask parsePointIbvsScenario(const Field& root, const std::string& name);
I4rTask parseI4rScenario(const Field& root, const std::string& name);
HexapodTask parseHexapodScenario(const Field& root, const std::string& name);
ArmIbvsTask parseArmIbvsScenario(const Field& root, const std::string& name);
PlanningArmTask parsePlanningScenario(const Field& root, const std::string& name);

}  // namespace vservo::yaml
