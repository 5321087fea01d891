#include <cmath>

#include "arm_common.hpp"
#include "fault_seam.hpp"
#include <optional>

#include "vservo/control/point_controllers.hpp"
#include "vservo/control/pose_controllers.hpp"
#include "vservo/core/error.hpp"
#include "vservo/experiments/arm_check.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {

class ArmIbvsObserver final : public LoopObserver {
 public:
  ArmIbvsObserver(const ArmSetup& setup, ArmPlant& sim, detail::ArmRecorder& rec, detail::ArmCameraParts& parts,
                  const Controller& ibvs, const Twist& law_twist, const Frame& frame)
      : last_obs_(4, 0), setup_(setup), sim_(sim), rec_(rec), parts_(parts), ibvs_(ibvs), law_twist_(law_twist), frame_(frame),
        frame_period_(1.0 / setup.sim.camera_fps) {}

  void onCycle(const CycleInfo& c) override {
    if (!c.new_frame && !c.stop) return;
    const Measurements& obs = *c.measurements;
    if (c.new_frame) {
      rec_.trackFrame(sim_.time(), obs, frame_period_);
      parts_.sendFrame(frame_);
    }
    bool solved = false;
    if (c.control_ran && c.new_frame) {
      last_ = c.control;
      solved = c.control == StepStatus::Ok || c.control == StepStatus::Singular;
      if (c.control == StepStatus::Ok && !(c.stop && c.stop->status == RunStatus::Diverged)) {
        cond_max_ = std::max(cond_max_, ibvs_.inverseReport()->condition);
        last_command_ = law_twist_;
        ++frames_;
      }
    }
    rec_.stateRow(toString(last_), sim_, 0, c.new_frame ? frame_.index : -1, &obs, c.command->twist(), nullptr,
                  solved ? ibvs_.inverseReport()->condition : kNaN);
    last_obs_ = obs;
  }

  void onRobotStep(const CycleInfo& c) override {
    if (c.robot_status == StepStatus::Ok || c.robot_status == StepStatus::WorkspaceLimit) rec_.track(sim_);
    if (c.robot_status == StepStatus::Ok) return;
    // The final state, between frames.
    last_ = c.robot_status;
    parts_.truth(last_obs_);
    const JointVector q = sim_.q(), qd = sim_.qDot();
    detail::ArmRowData r;
    r.time = sim_.time();
    r.frame = -1;
    r.obs = &last_obs_;
    r.bMc = sim_.bMc();
    r.q = &q;
    r.q_dot = &qd;
    r.speed_scale = sim_.lastSpeedScale();
    r.condition = sim_.lastCondition();
    rec_.row(toString(last_), r);
  }

  StepStatus last_ = StepStatus::Ok;
  long frames_ = 0;
  double cond_max_ = 0.0;
  Twist last_command_ = Twist::Zero();
  Measurements last_obs_;

 private:
  const ArmSetup& setup_;
  ArmPlant& sim_;
  detail::ArmRecorder& rec_;
  detail::ArmCameraParts& parts_;
  const Controller& ibvs_;
  const Twist& law_twist_;  ///< the law's own twist at its last frame (before any stop decision)
  const Frame& frame_;
  double frame_period_;
};
}  // namespace

std::string ArmIbvsTask::validate() const {
  if (std::string why = setup.validate(); !why.empty()) return why;
  if (type == ArmControllerType::Predictive) {
    PredictiveSettings ps = predictive;
    ps.camera = setup.modelCamera();
    if (std::string why = ps.validate(); !why.empty()) return "controller." + why;
    if (depth != DepthSource::Measured && depth != DepthSource::BasePoints)
      return "controller.depth: must be true or estimated for the predictive controller";
    if (depth == DepthSource::BasePoints) {
      if (!std::isfinite(depth_estimate.baseline_m) || depth_estimate.baseline_m == 0.0)
        return "depth_estimate.baseline_m: must be a finite non-zero number (m)";
      if (!std::isfinite(depth_estimate.duration_s) || depth_estimate.duration_s <= 0.0)
        return "depth_estimate.duration_s: must be a finite number > 0";
      if (depth_estimate.frames < 1 || depth_estimate.frames > 1000)
        return "depth_estimate.frames: must be an integer in [1, 1000]";
    }
    if (std::string why = stop.validate(); !why.empty()) return "stop." + why;
    if (!stop.hasTolerance()) return "stop.pixel_error_px: must be > 0";
    if (!std::isfinite(stop.max_time_s)) return "stop.max_time_s: must be finite";
    return {};
  }
  if (std::string why = smooth_start.validate(); !why.empty()) return "controller." + why;
  if (type == ArmControllerType::Pbvs || type == ArmControllerType::TwoHalfD) {
    const std::string why = type == ArmControllerType::Pbvs ? pbvs.validate() : two_half_d.validate();
    if (!why.empty()) return "controller." + why;
    if (reference_point < 0 || reference_point > 3) return "controller.reference_point: must be 1 to 4";
    if (std::string w = saturation.validate(); !w.empty()) return "controller.saturation." + w;
    if (std::string w = stop.validate(); !w.empty()) return "stop." + w;
    if (!stop.hasTolerance()) return "stop.pixel_error_px: must be > 0";
    if (!std::isfinite(stop.max_time_s)) return "stop.max_time_s: must be finite";
    return {};
  }
  if (std::string why = controller.validate(); !why.empty()) return "controller." + why;
  if (std::string why = saturation.validate(); !why.empty()) return "controller.saturation." + why;
  if (depth == DepthSource::Constant && !(constant_depth_m > 0.0)) return "controller.depth_m: must be > 0";
  if (depth == DepthSource::BasePoints) return "controller.depth: base_points is not available for arm_ibvs";
  if (std::string why = stop.validate(); !why.empty()) return "stop." + why;
  if (!stop.hasTolerance()) return "stop.pixel_error_px: must be > 0";
  if (!std::isfinite(stop.max_time_s)) return "stop.max_time_s: must be finite";
  return {};
}

RunResult runArmIbvs(const ArmIbvsTask& task, const RunControl& control) {
  if (task.type == ArmControllerType::Predictive) return runArmPredictive(task, control);
  if (const std::string why = task.validate(); !why.empty()) throw InvalidArgument(why);
  const ArmSetup& setup = task.setup;
  detail::ArmRun arm_run(setup, task.stop.max_time_s, control.frames);
  ArmPlant& sim = arm_run.sim;
  detail::ArmRecorder& rec = arm_run.rec;
  detail::ArmCameraParts& parts = arm_run.parts;

  PointDepthSettings depth;
  depth.source = task.depth;
  depth.constant_m = task.constant_depth_m;
  PointIbvsController ibvs(task.controller, 4, depth, task.saturation);
  ibvs.setDesired(Eigen::Matrix2Xd(rec.desiredPoints()), Eigen::VectorXd(rec.desiredDepths()));
  // PBVS and 2 1/2 D from what the controller knows: the camera pose the arm reports (its model),
  // the target pose bMo, the goal cdMo and, from the homography, the desired image of the points
  // in the model camera's normalisation.
  const Pose& bMo = setup.target.bMo;
  std::optional<PbvsController> pbvs;
  std::optional<TwoHalfDPoseController> two_half_d_pose;
  std::optional<TwoHalfDController> two_half_d;
  Controller* law = &ibvs;
  const Twist* law_twist = &ibvs.twist();
  if (task.type == ArmControllerType::Pbvs) {
    pbvs.emplace(task.pbvs, bMo, task.saturation);
    pbvs->setDesired(setup.cdMo);
    law = &*pbvs;
    law_twist = &pbvs->twist();
  } else if (task.type == ArmControllerType::TwoHalfD && task.two_half_d_source == TwoHalfDSource::Pose) {
    two_half_d_pose.emplace(task.two_half_d, bMo, setup.cdMo,
                            Vector3d(setup.target.pointsInObject().col(task.reference_point)), task.saturation);
    law = &*two_half_d_pose;
    law_twist = &two_half_d_pose->twist();
  } else if (task.type == ArmControllerType::TwoHalfD) {
    // The square lies in its plane z_o = 0: its normal at the goal is cdRo's third column.
    two_half_d.emplace(task.two_half_d, 4, task.reference_point, Vector3d(setup.cdMo.linear().col(2)),
                       task.saturation);
    two_half_d->setDesired(Eigen::Matrix2Xd(rec.desiredPoints()), rec.desiredDepths()(task.reference_point));
    law = &*two_half_d;
    law_twist = &two_half_d->twist();
  }
  if (task.smooth_start.enabled()) {
    ibvs.setSmoothStart(task.smooth_start);
    if (pbvs) pbvs->setSmoothStart(task.smooth_start);
    if (two_half_d_pose) two_half_d_pose->setSmoothStart(task.smooth_start);
    if (two_half_d) two_half_d->setSmoothStart(task.smooth_start);
  }

  const detail::FaultInjection fault = detail::faultInjection();
  const bool faulty = fault.kind != detail::FaultInjection::Kind::None;
  detail::FaultyExtractor faulty_extractor(parts.extractor(), fault);
  detail::FaultyController faulty_ctl(*law, fault);
  StandardPointDepth standard_depth(depth, 4);
  standard_depth.setDesired(rec.desiredDepths());
  detail::FaultyDepth faulty_depth(standard_depth, fault);
  if (faulty) ibvs.setDepth(&faulty_depth);

  ServoLoop loop(sim, parts.camera(), faulty ? static_cast<FeatureExtractor&>(faulty_extractor) : parts.extractor());
  rec.track(sim);
  ArmIbvsObserver obs(setup, sim, rec, parts, *law, *law_twist, loop.frame());
  parts.truth(obs.last_obs_);
  LoopRun run;
  run.controller = faulty ? static_cast<Controller*>(&faulty_ctl) : law;
  run.stop = task.stop;
  run.desired_uv = rec.desiredPixels();
  run.observer = &obs;
  run.interrupt = control.interrupt;
  const LoopResult lr = loop.run(run);

  RunResult res;
  RunSummary& s = res.summary;
  s.scenario = task.name;
  s.kind = "arm_ibvs";
  s.status = lr.status;
  s.last_step = obs.last_;
  s.iterations = obs.frames_;
  s.max_condition = obs.cond_max_;
  s.message = describeArmStop(lr.status, setup, sim.q(), sim.bMc(), sim.time());
  if (s.message.empty()) s.message = describeFullTimeRun(task.stop, lr);
  ArmRunDetails d;
  rec.summarize(s, d, sim, obs.last_obs_);
  d.images = parts.images();
  if (d.images) {
    d.max_corner_extraction_error_px = parts.maxCornerErrorPx();
    d.frames_with_a_lost_corner = parts.lostCornerFrames();
  }
  // The last twist the controller commanded (before any stop): near zero in a local minimum.
  d.final_twist_norm = obs.last_command_.norm();
  s.arm = d;
  res.trajectory = std::move(rec.log());
  return res;
}

}  // namespace vservo
