#include "vservo/experiments/scenario.hpp"
#include "overloaded.hpp"

namespace vservo {

namespace {
using detail::Overloaded;
}  // namespace

std::string_view kindOf(const ExperimentTask& task) {
  return std::visit(Overloaded{[](const PointIbvsTask&) { return std::string_view("ibvs"); },
                               [](const I4rTask&) { return std::string_view("i4r"); },
                               [](const HexapodTask&) { return std::string_view("hexapod"); },
                               [](const ArmIbvsTask&) { return std::string_view("arm_ibvs"); },
                               [](const PlanningArmTask&) { return std::string_view("planning"); }},
                    task);
}

RunResult runScenario(const Scenario& scenario, const RunControl& control) {
  return std::visit(Overloaded{
                        [&](const PointIbvsTask& t) { return runPointIbvs(t, control); },
                        [&](const I4rTask& t) { return runI4r(t, control); },
                        [&](const HexapodTask& t) { return runHexapod(t, control); },
                        [&](const ArmIbvsTask& t) { return runArmIbvs(t, control); },
                        [&](const PlanningArmTask& t) { return runPlanningArm(t, control); },
                    },
                    scenario.task);
}

}  // namespace vservo
