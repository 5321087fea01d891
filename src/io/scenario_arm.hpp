// Private: the blocks every eye-in-hand arm scenario kind shares (camera, arm, hand_eye, target,
// initial, desired, workspace, simulation, stop), parsed and validated through yaml::Field.
#pragma once

#include "vservo/experiments/arm.hpp"
#include "yaml_field.hpp"

namespace vservo::yaml {

/// camera, arm, hand_eye, target, initial, desired, workspace, simulation (the caller checks the
/// top-level keys). initial/desired given as pixels are solved by PnP of the square target
/// (the residuals go to ArmSetup::provenance) and, for initial, the IK branch nearest to
/// ik_reference_deg inside the joint limits.
ArmSetup parseArmSetup(const Field& root);

/// `controller:` block with type: predictive (scenario_predictive.cpp): depth (true /
/// estimated), horizon, weights, constraints (mode hard / soft / off, margins, penalties),
/// solver. The camera is set later from the setup's model camera.
void parsePredictiveController(const Field& ctl, PredictiveSettings& settings, DepthSource& depth);
/// `depth_estimate:` block (baseline_m, duration_s, frames).
void parseArmDepthEstimate(const Field& f, ArmDepthEstimateSettings& settings);

/// The optional `stop` block (scenario_common.hpp's keys), with the check that the run's rows fit.
StopRule parseArmStop(const Field& root, const StopRule& defaults);

}  // namespace vservo::yaml
