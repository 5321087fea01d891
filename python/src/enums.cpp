// python/src/enums.cpp - every status and choice enum of the library (see enums.hpp).
#include "enums.hpp"

#include "vservo/control/ibvs.hpp"
#include "vservo/control/leg_edge_ibvs.hpp"
#include "vservo/control/least_squares.hpp"
#include "vservo/core/command.hpp"
#include "vservo/core/measurement.hpp"
#include "vservo/core/status.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/loop/servo_loop.hpp"
#include "vservo/planning/planner.hpp"
#include "vservo/planning/velocity_profile.hpp"
#include "vservo/robots/i4r.hpp"
#include "vservo/robots/serial_arm.hpp"
#include "vservo/vision/camera_source.hpp"
#include "vservo/vision/corner_tracker.hpp"
#include "vservo/vision/edge_tracker.hpp"

namespace vservo::python {

void bindEnums(py::module_& m) {
  bindEnum<RunStatus>(m, "RunStatus", "How a servoing run ended (summary.json 'status').",
                      {{"Converged", RunStatus::Converged},
                       {"MaxIterations", RunStatus::MaxIterations},
                       {"Diverged", RunStatus::Diverged},
                       {"FeatureLost", RunStatus::FeatureLost},
                       {"JointLimit", RunStatus::JointLimit},
                       {"WorkspaceLimit", RunStatus::WorkspaceLimit},
                       {"Failed", RunStatus::Failed},
                       {"Interrupted", RunStatus::Interrupted},
                       {"StaleImage", RunStatus::StaleImage},
                       {"DeadlineMissed", RunStatus::DeadlineMissed},
                       {"RobotSilent", RunStatus::RobotSilent}});
  bindEnum<StepStatus>(m, "StepStatus",
                       "Outcome of one control step (never an exception): the command is zero unless Ok.",
                       {{"Ok", StepStatus::Ok},
                        {"FeatureLost", StepStatus::FeatureLost},
                        {"Singular", StepStatus::Singular},
                        {"NotFinite", StepStatus::NotFinite},
                        {"JointLimit", StepStatus::JointLimit},
                        {"JointSpeedLimit", StepStatus::JointSpeedLimit},
                        {"KinematicsFailed", StepStatus::KinematicsFailed},
                        {"WorkspaceLimit", StepStatus::WorkspaceLimit},
                        {"StaleImage", StepStatus::StaleImage},
                        {"DeadlineMissed", StepStatus::DeadlineMissed},
                        {"RobotSilent", StepStatus::RobotSilent},
                        {"InvalidInput", StepStatus::InvalidInput}});
  bindEnum<IkStatus>(m, "IkStatus", "Outcome of an inverse-kinematics call (serial arms, the I4R).",
                     {{"Ok", IkStatus::Ok},
                      {"OutOfReach", IkStatus::OutOfReach},
                      {"OutsideJointLimits", IkStatus::OutsideJointLimits},
                      {"NotSupported", IkStatus::NotSupported},
                      {"InvalidInput", IkStatus::InvalidInput}});
  bindEnum<SpeedLimitAction>(m, "SpeedLimitAction", "What a joint speed above its limit does: Scale (direction kept) or Stop.",
                             {{"Scale", SpeedLimitAction::Scale}, {"Stop", SpeedLimitAction::Stop}});
  bindEnum<CommandKind>(m, "CommandKind",
                        "Command kinds: CameraTwist cV (m/s, rad/s, camera frame), CameraAcceleration cA,\n"
                        "JointVelocity q_dot (rad/s), JointAcceleration q_ddot (rad/s^2).",
                        {{"CameraTwist", CommandKind::CameraTwist},
                         {"CameraAcceleration", CommandKind::CameraAcceleration},
                         {"JointVelocity", CommandKind::JointVelocity},
                         {"JointAcceleration", CommandKind::JointAcceleration}});
  bindEnum<FeatureStatus>(m, "FeatureStatus", "State of one measured feature in one frame.",
                          {{"Ok", FeatureStatus::Ok},
                           {"OutOfView", FeatureStatus::OutOfView},
                           {"BehindCamera", FeatureStatus::BehindCamera},
                           {"NotFound", FeatureStatus::NotFound}});
  bindEnum<FrameStatus>(m, "FrameStatus", "What CameraSource.grab() returns: New, NoFrame (nothing new; text 'none'), Failed, Ended.",
                        {{"New", FrameStatus::New}, {"NoFrame", FrameStatus::None}, {"Failed", FrameStatus::Failed},
                         {"Ended", FrameStatus::Ended}});
  bindEnum<Visibility>(m, "Visibility", "Where a projected point falls (NotFinite: a NaN or Inf coordinate, nothing projected).",
                       {{"InView", Visibility::InView},
                        {"OutsideImage", Visibility::OutsideImage},
                        {"BehindCamera", Visibility::BehindCamera},
                        {"InvalidCamera", Visibility::InvalidCamera},
                        {"NotFinite", Visibility::NotFinite}});
  bindEnum<InteractionAt>(m, "InteractionAt", "Where classic IBVS takes L: at the current, desired or mean features.",
                          {{"Current", InteractionAt::Current}, {"Desired", InteractionAt::Desired},
                           {"Mean", InteractionAt::Mean}});
  bindEnum<InverseMethod>(m, "InverseMethod", "How the pseudo-inverse is computed (control/least_squares.hpp).",
                          {{"Svd", InverseMethod::Svd},
                           {"DampedLeastSquares", InverseMethod::DampedLeastSquares},
                           {"NormalEquations", InverseMethod::NormalEquations}});
  bindEnum<EdgeErrorFrame>(m, "EdgeErrorFrame", "Leg-edge error on pixel-frame lines (the paper) or camera-frame normals.",
                           {{"Pixel", EdgeErrorFrame::Pixel}, {"Camera", EdgeErrorFrame::Camera}});
  bindEnum<RodsUsed>(m, "RodsUsed", "One rod per I4R leg (the paper) or both.",
                     {{"One", RodsUsed::One}, {"Both", RodsUsed::Both}});
  bindEnum<I4rAssembly>(m, "I4rAssembly", "The I4R's assembly mode: Below (working mode) or Above (mirrored).",
                        {{"Below", I4rAssembly::Below}, {"Above", I4rAssembly::Above}});
  bindEnum<IkLimits>(m, "IkLimits", "Joint limits in the serial-arm IK: Enforce or Ignore.",
                     {{"Enforce", IkLimits::Enforce}, {"Ignore", IkLimits::Ignore}});
  bindEnum<PlanStatus>(m, "PlanStatus", "Outcome of TrajectoryPlanner.plan().",
                       {{"Reached", PlanStatus::Reached},
                        {"NotReached", PlanStatus::NotReached},
                        {"Infeasible", PlanStatus::Infeasible},
                        {"SolverFailed", PlanStatus::SolverFailed}});
  bindEnum<PredictionModel>(m, "PredictionModel", "The planner's image prediction: Exact or FixedInteraction (eq 15).",
                            {{"Exact", PredictionModel::Exact}, {"FixedInteraction", PredictionModel::FixedInteraction}});
  bindEnum<PlanMode>(m, "PlanMode", "Decoupled (rotation then translation, the paper) or Coupled.",
                     {{"Decoupled", PlanMode::Decoupled}, {"Coupled", PlanMode::Coupled}});
  bindEnum<ConstraintAggregation>(m, "ConstraintAggregation", "How sampled constraints reach IPOPT.",
                                  {{"PerSample", ConstraintAggregation::PerSample},
                                   {"SmoothMax", ConstraintAggregation::SmoothMax}});
  bindEnum<PlannerHessian>(m, "PlannerHessian", "The Hessian IPOPT works with.",
                           {{"GaussNewton", PlannerHessian::GaussNewton},
                            {"LimitedMemory", PlannerHessian::LimitedMemory}});
  bindEnum<ProfileShape>(m, "ProfileShape", "Velocity profile shapes (planning/velocity_profile.hpp).",
                         {{"HalfSine", ProfileShape::HalfSine},
                          {"Trapezoid", ProfileShape::Trapezoid},
                          {"MinimumJerk", ProfileShape::MinimumJerk}});
  bindEnum<LoopTiming>(m, "LoopTiming", "The servo loop's clock: Simulated (deterministic) or WallClock.",
                       {{"Simulated", LoopTiming::Simulated}, {"WallClock", LoopTiming::WallClock}});
  bindEnum<EdgeStatus>(m, "EdgeStatus", "A tracked edge: Ok or Lost.", {{"Ok", EdgeStatus::Ok}, {"Lost", EdgeStatus::Lost}});
  bindEnum<CornerStatus>(m, "CornerStatus", "A tracked corner: Ok, OutOfView or NotFound.",
                         {{"Ok", CornerStatus::Ok}, {"OutOfView", CornerStatus::OutOfView},
                          {"NotFound", CornerStatus::NotFound}});
}

}  // namespace vservo::python
