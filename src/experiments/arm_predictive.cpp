// The visual predictive controller on the eye-in-hand arm (controller.type: predictive of an
// arm_ibvs scenario; experiments/arm.hpp, planning/predictive.hpp).
#include <cmath>
#include <numbers>

#include "arm_common.hpp"
#include "fault_seam.hpp"
#include "vservo/core/error.hpp"
#include "vservo/experiments/arm_check.hpp"
#include "vservo/core/format.hpp"
#include "vservo/planning/depth_estimation.hpp"
#include "vservo/planning/plan_player.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {
constexpr int kDepthStage = 1;
constexpr int kPredictiveStage = 5;
/// Solves that fail one after the other (no solve succeeding in between) before the run ends
/// `failed`: the plan runs out and the arm stands still, so going on to the time budget would
/// only report `max_iterations` (docs/predictive.md).
constexpr long kMaxConsecutiveFailedSolves = 30;

/// The predictive controller, which declares itself finished after kMaxConsecutiveFailedSolves
/// failed solves in a row; the run then ends `failed` with a message saying so.
class GiveUpOnFailedSolves final : public Controller {
 public:
  GiveUpOnFailedSolves(Controller& inner, const PredictiveController& mpc) : inner_(inner), mpc_(mpc) {}
  std::string_view name() const override { return inner_.name(); }
  CommandKinds produces() const override { return inner_.produces(); }
  void start(const ControlInput& in) override { inner_.start(in); }
  StepStatus update(const ControlInput& in, Command& command) override {
    const StepStatus st = inner_.update(in, command);
    const PredictiveStats& s = mpc_.stats();
    if (s.solved > solved_) run_ = 0;
    if (s.failed > failed_) {
      if (run_ == 0) first_failure_s_ = in.time_s;
      run_ += s.failed - failed_;
    }
    solved_ = s.solved;
    failed_ = s.failed;
    if (run_ >= kMaxConsecutiveFailedSolves && !gave_up_) {
      gave_up_ = true;
      solver_status_ = mpc_.lastReport().solver_status;
    }
    return st;
  }
  double errorNorm() const override { return inner_.errorNorm(); }
  const InverseReport* inverseReport() const override { return inner_.inverseReport(); }
  bool finished() const override { return gave_up_ || inner_.finished(); }
  bool gaveUp() const { return gave_up_; }
  double firstFailureS() const { return first_failure_s_; }
  const char* solverStatus() const { return solver_status_; }

 private:
  Controller& inner_;
  const PredictiveController& mpc_;
  long solved_ = 0, failed_ = 0, run_ = 0;
  double first_failure_s_ = kNaN;
  bool gave_up_ = false;
  const char* solver_status_ = "";
};

/// The predictive run's own trajectory.csv columns (after the shared arm columns).
const std::vector<std::string> kExtraColumns = {
    "mpc_solve",                  // 0 none, 1 solved, 2 held, 3 late, 4 failed (at this frame)
    "mpc_iterations",             // IPOPT iterations of this frame's solve
    "mpc_solve_ms",               // its wall time
    "mpc_objective",              // its objective (with the slack penalties)
    "mpc_predicted_error_px",     // largest point error predicted at the horizon's end (model px)
    "mpc_min_image_margin_px",    // smallest predicted distance of a point to the border (model px)
    "mpc_slack_visibility_px",    // slack of each soft class at the solution (0 when hard or off)
    "mpc_slack_joints_rad",
    "mpc_slack_speeds_rad_s",
    "mpc_slack_workspace",
    "image_margin_px",            // smallest distance of a measured point to the image border
};

double solveCode(PredictiveSolve s) {
  switch (s) {
    case PredictiveSolve::None: return 0.0;
    case PredictiveSolve::Solved: return 1.0;
    case PredictiveSolve::Held: return 2.0;
    case PredictiveSolve::Late: return 3.0;
    case PredictiveSolve::Failed: return 4.0;
  }
  return 0.0;
}

class PredictiveObserver final : public LoopObserver {
 public:
  PredictiveObserver(const ArmSetup& setup, ArmPlant& sim, detail::ArmRecorder& rec, detail::ArmCameraParts& parts,
                     const Frame& frame)
      : obs(4, 0), mean(4, 0), setup_(setup), sim_(sim), rec_(rec), parts_(parts), frame_(frame),
        frame_period_(1.0 / setup.sim.camera_fps) {}

  void onCycle(const CycleInfo& c) override {
    if (!c.new_frame && !(c.stop && stage == kPredictiveStage)) return;
    const Measurements& m = *c.measurements;
    if (c.new_frame) {
      obs = m;
      rec_.trackFrame(sim_.time(), obs, frame_period_);
      parts_.sendFrame(frame_);
    }
    if (stage == kPredictiveStage && c.control_ran && c.new_frame) {
      last = c.control;
      if (c.control == StepStatus::Ok) ++frames;
    }
    double* row = rec_.stateRow(toString(last), sim_, stage, c.new_frame ? frame_.index : -1, &obs,
                                c.command->twist(), nullptr, kNaN);
    const std::size_t x = rec_.extraOffset();
    row[x + 10] = detail::imageMargin(setup_.camera, obs);
    if (mpc && stage == kPredictiveStage && c.control_ran && c.new_frame && c.control == StepStatus::Ok) {
      const PredictiveSolve fs = mpc->lastFrameStatus();
      row[x + 0] = solveCode(fs);
      if (fs == PredictiveSolve::Solved || fs == PredictiveSolve::Late || fs == PredictiveSolve::Failed) {
        const PredictiveSolveReport& r = mpc->lastReport();
        row[x + 1] = r.iterations;
        row[x + 2] = r.wall_time_s * 1e3;
        row[x + 3] = r.objective;
        row[x + 4] = r.predicted_final_error_px;
        row[x + 5] = r.min_margin[kVisibility] + mpc->settings().visibility_margin_px;
        for (int k = 0; k < kPredictiveConstraints; ++k) row[x + 6 + static_cast<std::size_t>(k)] = r.slack[static_cast<std::size_t>(k)];
      }
    }
    if (stage == 1) {
      if (first_frame_is_before && c.stage_cycle == 0) before = obs;
      if (averaging) {
        mean.uv += obs.uv;
        mean.xy += obs.xy;
        mean.depth_m = obs.depth_m;
        for (std::size_t i = 0; i < 4; ++i)
          if (obs.point_status[i] != FeatureStatus::Ok &&
              (mean.point_status[i] == FeatureStatus::Ok || obs.point_status[i] == FeatureStatus::BehindCamera))
            mean.point_status[i] = obs.point_status[i];
        ++averaged;
      }
    }
  }

  void onRobotStep(const CycleInfo& c) override {
    if (c.robot_status == StepStatus::Ok || c.robot_status == StepStatus::WorkspaceLimit) rec_.track(sim_);
    if (c.robot_status == StepStatus::Ok) return;
    last = c.robot_status;
    // The final state, between frames.
    parts_.truth(obs);
    double* row = rec_.stateRow(toString(last), sim_, stage, -1, &obs, Twist::Zero(), nullptr, kNaN);
    row[rec_.extraOffset() + 10] = detail::imageMargin(setup_.camera, obs);
  }

  void startAveraging() {
    mean = obs;
    mean.uv.setZero();
    mean.xy.setZero();
    for (auto& s : mean.point_status) s = FeatureStatus::Ok;
    averaged = 0;
    averaging = true;
  }
  Measurements averagedFrames() {
    averaging = false;
    if (averaged == 0) return obs;
    Measurements out = mean;
    out.uv /= static_cast<double>(averaged);
    out.xy /= static_cast<double>(averaged);
    return out;
  }

  int stage = kPredictiveStage;
  const PredictiveController* mpc = nullptr;  ///< the controller of the predictive stage
  StepStatus last = StepStatus::Ok;
  long frames = 0;
  Measurements obs;
  Measurements before{4, 0};
  bool first_frame_is_before = false;
  bool averaging = false;
  Measurements mean;
  int averaged = 0;

 private:
  const ArmSetup& setup_;
  ArmPlant& sim_;
  detail::ArmRecorder& rec_;
  detail::ArmCameraParts& parts_;
  const Frame& frame_;
  double frame_period_;
};

}  // namespace

RunResult runArmPredictive(const ArmIbvsTask& task, const RunControl& control) {
  if (const std::string why = task.validate(); !why.empty()) throw InvalidArgument(why);
  if (task.type != ArmControllerType::Predictive) throw InvalidArgument("controller.type: must be predictive");
  const ArmSetup& setup = task.setup;
  detail::ArmRun arm_run(setup, task.stop.max_time_s, control.frames, kExtraColumns);
  ArmPlant& sim = arm_run.sim;
  detail::ArmRecorder& rec = arm_run.rec;
  detail::ArmCameraParts& parts = arm_run.parts;
  const double period = sim.period_s();

  PredictiveSettings ps = task.predictive;
  ps.camera = setup.modelCamera();
  PredictiveArmModel model;
  model.arm = setup.arm;
  model.eMc = setup.modelHandEye();
  model.has_workspace = true;
  model.workspace = setup.workspace;
  const bool estimated = task.depth == DepthSource::BasePoints;
  PointDepthSettings ds;
  ds.source = estimated ? DepthSource::BasePoints : DepthSource::Measured;
  ds.bP = Eigen::Matrix3Xd::Zero(3, 4);  // replaced by the estimate below

  const detail::FaultInjection fault = detail::faultInjection();
  const bool faulty = fault.kind != detail::FaultInjection::Kind::None;
  detail::FaultyExtractor faulty_extractor(parts.extractor(), fault, /*armed=*/!estimated);
  ServoLoop loop(sim, parts.camera(), faulty ? static_cast<FeatureExtractor&>(faulty_extractor) : parts.extractor());
  rec.track(sim);

  PredictiveObserver ob(setup, sim, rec, parts, loop.frame());
  parts.truth(ob.obs);

  const long budget_cycles = std::lround(task.stop.max_time_s / period);
  auto stageRule = [&](const StopRule& r) { return detail::withBudgetLeft(r, budget_cycles, loop.cycle(), period); };
  auto runStage = [&](Controller& c, const StopRule& rule, const Eigen::Matrix2Xd& desired = Eigen::Matrix2Xd()) {
    LoopRun r;
    r.controller = &c;
    r.stop = rule;
    r.desired_uv = desired;
    r.observer = &ob;
    r.interrupt = control.interrupt;
    return loop.run(r);
  };
  std::optional<RunStatus> stop;
  std::string message;
  auto endOf = [&](const LoopResult& lr) {
    if (!lr.finished) {
      stop = lr.status;
      if (lr.last_step != StepStatus::Ok) ob.last = lr.last_step;
    }
  };

  PredictiveRunDetails pd;
  pd.depth = estimated ? "estimated" : "true";
  // ---------------------------------------------------------------- stage 1: depth estimate
  if (estimated) {
    ob.stage = kDepthStage;
    HoldStill hold;
    auto framesAtRest = [&](int n) {
      if (stop) return ob.obs;
      ob.startAveraging();
      StopRule rule = stageRule(StopRule{});
      rule.max_iterations = n - 1;
      const LoopResult lr = runStage(hold, rule);
      if (!(lr.status == RunStatus::MaxIterations && lr.frames == n)) endOf(lr);
      return ob.averagedFrames();
    };
    const ArmDepthEstimateSettings& de_s = task.depth_estimate;
    const int n_avg = de_s.frames;
    ob.before = ob.obs;
    if (n_avg > 1) ob.before = framesAtRest(n_avg);
    LateralMotion lateral(de_s.baseline_m, de_s.duration_s, period);
    if (!stop) {
      ob.first_frame_is_before = n_avg == 1;
      endOf(runStage(lateral, stageRule(StopRule{})));
      ob.first_frame_is_before = false;
    }
    sim.stop();
    Measurements after(4, 0);
    if (n_avg > 1) {
      after = framesAtRest(n_avg);
    } else {
      parts.extraFrame(sim.time(), after);
    }
    ob.obs = after;
    DepthEstimateReport de;
    de.baseline_m = de_s.baseline_m;
    de.duration_s = lateral.duration();
    de.frames = n_avg;
    de.Z_true_m = after.depth_m;
    if (!stop) {
      if (!detail::allInView(ob.before) || !detail::allInView(after)) {
        ob.last = StepStatus::FeatureLost;
        stop = RunStatus::FeatureLost;
        message = "depth estimate: a point is outside the image before or after the lateral motion";
      } else {
        const DepthEstimate depth = estimateDepthFromLateralMotion(Points4(ob.before.xy), Points4(after.xy), de_s.baseline_m);
        de.attempted = true;
        de.ok = depth.status == DepthEstimateStatus::Ok;
        de.Z_estimated_m = depth.Z;
        de.mean_Z_m = depth.mean_Z;
        de.max_abs_error_m = (depth.Z - de.Z_true_m).cwiseAbs().maxCoeff();
        if (!de.ok) {
          stop = RunStatus::Failed;
          message = "depth estimate: the disparity has the wrong sign or is too small";
        } else {
          // The estimated points in the base frame, from the pose the robot reports.
          ds.bP = detail::reportedCameraPose(sim) * backProject(Points4(after.xy), depth.Z);
          de.bP_estimated_m = ds.bP;
        }
      }
    }
    pd.depth_estimate = de;
    rec.stateRow(toString(ob.last), sim, kDepthStage, -1, &ob.obs, Twist::Zero(), nullptr, kNaN);
  }
  pd.control_start_s = sim.time();

  // ---------------------------------------------------------------- the receding horizon
  PredictiveController c(ps, ds, &model);
  c.setDesired(rec.desiredPoints());
  if (!stop) {
    ob.stage = kPredictiveStage;
    ob.mpc = &c;
    StandardPointDepth standard_depth(ds, 4);
    detail::FaultyDepth faulty_depth(standard_depth, fault);
    detail::FaultyController faulty_ctl(c, fault);
    if (faulty) {
      c.setDepth(&faulty_depth);
      faulty_extractor.arm();
    }
    GiveUpOnFailedSolves watched(faulty ? static_cast<Controller&>(faulty_ctl) : c, c);
    const LoopResult lr = runStage(watched, stageRule(task.stop), rec.desiredPixels());
    stop = lr.status;
    if (lr.last_step != StepStatus::Ok) ob.last = lr.last_step;
    if (watched.gaveUp() && lr.finished) {
      const PredictiveStats& st = c.stats();
      stop = RunStatus::Failed;
      message = "the predictive controller's solves failed " + std::to_string(kMaxConsecutiveFailedSolves) +
                " times in a row from t = " + formatNumber(watched.firstFailureS(), 4) + " s (IPOPT: " +
                std::string(*watched.solverStatus() ? watched.solverStatus() : "no status") + "; " +
                std::to_string(st.failed) + " of " + std::to_string(st.solves) +
                " solves failed): the run ends and the arm is stopped (docs/predictive.md, \"When solves fail\")";
    }
  }

  const PredictiveStats& st = c.stats();
  pd.horizon_s = ps.horizon_s;
  pd.samples = ps.samples;
  pd.blocks = ps.blocks;
  pd.solve_every = ps.solve_every;
  pd.solve_mode = std::string(toString(ps.solve_mode));
  for (int k = 0; k < kPredictiveConstraints; ++k)
    pd.modes[static_cast<std::size_t>(k)] = std::string(toString(c.mode(k)));
  pd.frames = st.frames;
  pd.solves = st.solves;
  pd.solved = st.solved;
  pd.held = st.held;
  pd.late = st.late;
  pd.failed = st.failed;
  pd.exhausted_cycles = st.exhausted_cycles;
  pd.max_consecutive_unsolved = st.max_consecutive_unsolved;
  pd.iterations_mean = st.solves > 0 ? static_cast<double>(st.iterations_total) / static_cast<double>(st.solves) : 0.0;
  pd.iterations_max = st.iterations_max;
  pd.solve_time_mean_s = st.solves > 0 ? st.wall_time_total_s / static_cast<double>(st.solves) : 0.0;
  pd.solve_time_p50_s = st.wallTimePercentile(50.0);
  pd.solve_time_p99_s = st.wallTimePercentile(99.0);
  pd.solve_time_max_s = st.wall_time_max_s;
  pd.max_slack = st.max_slack;
  pd.solves_with_slack = st.solves_with_slack;

  RunResult res;
  RunSummary& s = res.summary;
  s.scenario = task.name;
  s.kind = "arm_ibvs";
  s.status = stop ? *stop : RunStatus::MaxIterations;
  s.last_step = ob.last;
  // The bound that stopped the run (the lost point, the joint, the workspace), as arm_ibvs says it.
  if (message.empty() && stop) message = describeArmStop(*stop, setup, sim.q(), sim.bMc(), sim.time());
  s.message = message;
  s.iterations = ob.frames;
  s.max_condition = 0.0;
  Measurements final_obs(4, 0);
  parts.truth(final_obs);
  ArmRunDetails d;
  rec.summarize(s, d, sim, final_obs);
  d.images = parts.images();
  if (d.images) {
    d.max_corner_extraction_error_px = parts.maxCornerErrorPx();
    d.frames_with_a_lost_corner = parts.lostCornerFrames();
  }
  d.final_twist_norm = c.lastReport().v_first.norm();
  s.arm = d;
  s.predictive = pd;
  res.trajectory = std::move(rec.log());
  return res;
}

}  // namespace vservo
