#include <cmath>
#include <numbers>

#include "arm_common.hpp"
#include "fault_seam.hpp"
#include "vservo/control/point_controllers.hpp"
#include "vservo/core/error.hpp"
#include "vservo/experiments/arm_check.hpp"
#include "vservo/planning/arm_constraints.hpp"
#include "vservo/planning/depth_estimation.hpp"
#include "vservo/planning/plan_player.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {

/// Logs the frames of every stage and keeps the statistics; the stage tells what a frame row holds.
class PlanningObserver final : public LoopObserver {
 public:
  PlanningObserver(const ArmSetup& setup, ArmPlant& sim, detail::ArmRecorder& rec, detail::ArmCameraParts& parts,
                   const Frame& frame)
      : obs(4, 0), mean(4, 0), sim_(sim), rec_(rec), parts_(parts), frame_(frame),
        frame_period_(1.0 / setup.sim.camera_fps) {}

  void onCycle(const CycleInfo& c) override {
    if (!c.new_frame) return;
    const Measurements& m = *c.measurements;
    obs = m;
    rec_.trackFrame(sim_.time(), obs, frame_period_);
    parts_.sendFrame(frame_);
    if (stage == 4) {
      double condition = kNaN;
      if (c.control_ran) {
        last = c.control;
        const bool solved = c.control == StepStatus::Ok || c.control == StepStatus::Singular;
        if (solved && aibvs) condition = aibvs->inverseReport()->condition;
        if (c.control == StepStatus::Ok) {
          ++aibvs_frames;
          aibvs_cond = std::max(aibvs_cond, aibvs->inverseReport()->condition);
        }
      }
      const Twist cV = c.robot ? c.robot->cV : Twist::Zero();
      const Twist cA = c.command->twist();
      rec_.stateRow(toString(last), sim_, 4, frame_.index, &obs, cV, &cA, condition);
      return;
    }
    rec_.stateRow(toString(last), sim_, stage, frame_.index, &obs, c.command->twist(), nullptr, kNaN);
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
    if (c.robot_status != StepStatus::Ok) last = c.robot_status;
  }

  /// Starts averaging the frames of a stage at rest.
  void startAveraging() {
    mean = obs;
    mean.uv.setZero();
    mean.xy.setZero();
    for (auto& s : mean.point_status) s = FeatureStatus::Ok;
    averaged = 0;
    averaging = true;
  }
  /// The mean of the averaged frames (the last real measurement when none was taken).
  Measurements averagedFrames() {
    averaging = false;
    if (averaged == 0) return obs;
    Measurements out = mean;
    out.uv /= static_cast<double>(averaged);
    out.xy /= static_cast<double>(averaged);
    return out;
  }

  int stage = 1;
  StepStatus last = StepStatus::Ok;
  Measurements obs;  ///< the latest observation
  Measurements before{4, 0};
  bool first_frame_is_before = false;
  bool averaging = false;
  Measurements mean;
  int averaged = 0;
  const Controller* aibvs = nullptr;
  long aibvs_frames = 0;
  double aibvs_cond = 0.0;

 private:
  ArmPlant& sim_;
  detail::ArmRecorder& rec_;
  detail::ArmCameraParts& parts_;
  const Frame& frame_;
  double frame_period_;
};

PlanStageReport stageReport(const StageReport& st) {
  PlanStageReport r;
  r.name = st.name;
  r.solver_status = st.solver_status;
  r.solver_converged = st.solver_converged;
  r.iterations = st.iterations;
  r.objective = st.objective;
  r.wall_time_s = st.wall_time_s;
  r.objective_evaluations = st.objective_evaluations;
  r.trajectory_evaluations = st.trajectory_evaluations;
  r.v_m = st.v_m;
  r.initial_guess = st.initial_guess;
  r.predicted_feature_error = st.feature_error;
  r.predicted_pixel_error_px = st.pixel_error;
  r.min_constraint_margin = st.min_constraint_margin;
  r.tightest_constraint = st.tightest_constraint;
  return r;
}
}  // namespace

std::string PlanningArmTask::validate() const {
  if (std::string why = setup.validate(); !why.empty()) return why;
  if (!std::isfinite(depth_baseline_m) || depth_baseline_m == 0.0)
    return "depth_estimate.baseline_m: must be a finite non-zero number (m)";
  if (!std::isfinite(depth_duration_s) || depth_duration_s <= 0.0)
    return "depth_estimate.duration_s: must be a finite number > 0";
  if (depth_frames < 1 || depth_frames > 1000) return "depth_estimate.frames: must be an integer in [1, 1000]";
  PlannerSettings ps = planner;
  ps.camera = setup.modelCamera();
  if (std::string why = ps.validate(); !why.empty()) return "planner." + why;
  if (!std::isfinite(joint_margin_rad) || joint_margin_rad < 0.0) return "planner.joint_margin_deg: must be >= 0";
  if (std::string why = aibvs.validate(); !why.empty()) return "aibvs." + why;
  if (aibvs_depth != DepthSource::BasePoints && aibvs_depth != DepthSource::Measured)
    return "aibvs.depth: must be estimated or true";
  if (!std::isfinite(aibvs_max_time_s) || aibvs_max_time_s <= 0.0) return "aibvs.max_time_s: must be > 0";
  if (std::string why = stop.validate(); !why.empty()) return "stop." + why;
  if (!stop.hasTolerance()) return "stop.pixel_error_px: must be > 0";
  if (!std::isfinite(stop.max_time_s)) return "stop.max_time_s: must be finite";
  return {};
}

RunResult runPlanningArm(const PlanningArmTask& task, const RunControl& control) {
  if (const std::string why = task.validate(); !why.empty()) throw InvalidArgument(why);
  const ArmSetup& setup = task.setup;
  detail::ArmRun arm_run(setup, task.stop.max_time_s, control.frames);
  const SerialArm& arm = arm_run.arm;
  ArmPlant& sim = arm_run.sim;
  detail::ArmRecorder& rec = arm_run.rec;
  detail::ArmCameraParts& parts = arm_run.parts;
  const double period = sim.period_s();

  const detail::FaultInjection fault = detail::faultInjection();
  const bool faulty = fault.kind != detail::FaultInjection::Kind::None;
  detail::FaultyExtractor faulty_extractor(parts.extractor(), fault, /*armed=*/false);  // stage 4 only
  ServoLoop loop(sim, parts.camera(), faulty ? static_cast<FeatureExtractor&>(faulty_extractor) : parts.extractor());
  PlanningObserver ob(setup, sim, rec, parts, loop.frame());
  parts.truth(ob.obs);
  rec.track(sim);

  // The run's time budget, in loop cycles from the start; each stage gets what is left.
  const long budget_cycles = std::lround(task.stop.max_time_s / period);
  auto stageRule = [&](const StopRule& r) { return detail::withBudgetLeft(r, budget_cycles, loop.cycle(), period); };
  std::optional<RunStatus> stop;
  std::string message;
  PlanningRunDetails pd;
  pd.depth_estimate_start_s = 0.0;
  auto runStage = [&](Controller& c, const StopRule& rule, const Eigen::Matrix2Xd& desired = Eigen::Matrix2Xd()) {
    LoopRun r;
    r.controller = &c;
    r.stop = rule;
    r.desired_uv = desired;
    r.observer = &ob;
    r.interrupt = control.interrupt;
    return loop.run(r);
  };
  auto endOf = [&](const LoopResult& lr) {
    if (!lr.finished) {
      stop = lr.status;
      if (lr.last_step != StepStatus::Ok) ob.last = lr.last_step;
      if (const std::string why = describeArmStop(lr.status, setup, sim.q(), sim.bMc(), sim.time()); !why.empty())
        message = "stage " + std::to_string(ob.stage) + ": " + why;
    }
  };

  // ---------------------------------------------------------------- stage 1: depth estimate
  HoldStill hold;
  // The mean of n frames at rest (depth_frames > 1).
  auto framesAtRest = [&](int n) {
    if (stop) return ob.obs;  // stopped already: the last real measurement, never a made-up one
    ob.startAveraging();
    StopRule rule = stageRule(StopRule{});
    rule.max_iterations = n - 1;
    const LoopResult lr = runStage(hold, rule);
    if (!(lr.status == RunStatus::MaxIterations && lr.frames == n)) endOf(lr);
    return ob.averagedFrames();
  };
  const int n_avg = task.depth_frames;
  ob.before = ob.obs;
  if (n_avg > 1) ob.before = framesAtRest(n_avg);
  const double b = task.depth_baseline_m;
  LateralMotion lateral(b, task.depth_duration_s, period);
  if (!stop) {
    ob.first_frame_is_before = n_avg == 1;  // one image before the motion: its first frame
    endOf(runStage(lateral, stageRule(StopRule{})));
    ob.first_frame_is_before = false;
  }
  sim.stop();
  // The image after the lateral motion: an extra frame at the end of the motion, or the mean of
  // depth_frames frames at rest.
  Measurements after(4, 0);
  if (n_avg > 1) {
    after = framesAtRest(n_avg);
  } else {
    parts.extraFrame(sim.time(), after);
  }
  const Measurements before = ob.before;
  ob.obs = after;
  DepthEstimateReport& de = pd.depth_estimate;
  de.baseline_m = b;
  de.duration_s = lateral.duration();
  de.frames = n_avg;
  de.Z_true_m = after.depth_m;
  DepthEstimate depth;
  const Points4 xy_after = after.xy;
  if (!stop) {
    if (!detail::allInView(before) || !detail::allInView(after)) {
      ob.last = StepStatus::FeatureLost;
      stop = RunStatus::FeatureLost;
      message = "stage 1: a point is outside the image before or after the lateral motion";
    } else {
      depth = estimateDepthFromLateralMotion(Points4(before.xy), xy_after, b);
      de.attempted = true;
      de.ok = depth.status == DepthEstimateStatus::Ok;
      de.Z_estimated_m = depth.Z;
      de.mean_Z_m = depth.mean_Z;
      de.max_abs_error_m = (depth.Z - de.Z_true_m).cwiseAbs().maxCoeff();
      if (depth.status != DepthEstimateStatus::Ok) {
        stop = RunStatus::Failed;
        message = "stage 1: the depth estimate failed (disparity of the wrong sign or too small)";
      }
    }
  }
  pd.depth_estimate_end_s = sim.time();
  rec.stateRow(toString(ob.last), sim, 1, -1, &ob.obs, Twist::Zero(), nullptr, kNaN);

  // ---------------------------------------------------------------- stage 2: planning
  PlanResult plan;
  // The controller side knows the camera pose the robot reports and its model of the hand-eye
  // transform, not the plant's truth (they differ under a hand-eye calibration error).
  const Pose bMc_plan = detail::reportedCameraPose(sim);
  const Points3x4 bP_est = bMc_plan * backProject(xy_after, depth.Z);
  if (de.attempted && de.ok) de.bP_estimated_m = bP_est;
  if (!stop) {
    PlannerSettings ps = task.planner;
    ps.camera = setup.modelCamera();
    ArmJointLimitConstraint joints(arm, setup.modelHandEye(), sim.q(), task.joint_margin_rad);
    WorkspaceConstraint workspace(setup.workspace);
    PlanningProblem problem = PlanningProblem::fromImage(xy_after, depth.Z, rec.desiredPoints(), bMc_plan);
    if (task.joint_limit_constraint) problem.constraints.push_back(&joints);
    if (task.workspace_constraint) problem.constraints.push_back(&workspace);
    try {
      const TrajectoryPlanner planner(ps);
      plan = planner.plan(problem, task.mode);
    } catch (const InvalidArgument& e) {
      plan.status = PlanStatus::SolverFailed;
      plan.message = std::string("the planning problem was rejected: ") + e.what();
    }
    PlanningReport pr;
    pr.status = std::string(toString(plan.status));
    pr.message = plan.message;
    pr.wall_time_s = plan.wall_time_s;
    pr.duration_s = plan.plan.duration();
    pr.predicted_final_pixel_error_px = plan.final_pixel_error;
    pr.predicted_max_pixel_error_px = plan.max_pixel_error;
    pr.min_constraint_margin = plan.min_constraint_margin;
    for (const TrajectoryConstraint* c : problem.constraints)
      pr.constraints.push_back(c == &joints ? "joint_limits" : "workspace");
    for (const StageReport& st : plan.stages) pr.stages.push_back(stageReport(st));
    pd.planning = pr;
    if (plan.status == PlanStatus::Infeasible || plan.status == PlanStatus::SolverFailed) {
      stop = RunStatus::Failed;
      message = "stage 2: the planner found no plan (" + std::string(toString(plan.status)) + ": " +
                plan.message + ")";
    }
    rec.stateRow(toString(ob.last), sim, 2, -1, &ob.obs, Twist::Zero(), nullptr, kNaN);
  }

  // ---------------------------------------------------------------- stage 3: execution
  pd.execution_start_s = sim.time();
  // When each planned stage is played (simulated time), for the velocity-profile figures.
  if (pd.planning)
    for (std::size_t k = 0; k < pd.planning->stages.size() && k < plan.plan.stages.size(); ++k) {
      pd.planning->stages[k].start_s = sim.time() + plan.plan.stages[k].start_time;
      pd.planning->stages[k].t_f_s = plan.plan.stages[k].profile.t_f;
    }
  if (!stop) {
    PlanPlayer player(plan.plan, period);
    ob.stage = 3;
    endOf(runStage(player, stageRule(StopRule{})));
    sim.stop();
    // After the open-loop motion the points may have left the image and come back: the
    // tracker starts again from the image the plan predicted (a model-based prediction).
    {
      Points4 uv_pred;
      for (int p = 0; p < 4; ++p) uv_pred.col(p) = setup.modelCamera().imagePixel(plan.s_final.col(p));
      parts.reinitialise(uv_pred);
    }
    parts.extraFrame(sim.time(), ob.obs);
    const Vector4d e = rec.pixelErrors(ob.obs);
    ExecutionReport ex;
    ex.final_pixel_error_px = e;
    ex.final_max_pixel_error_px = e.maxCoeff();
    ex.final_in_view = detail::allInView(ob.obs);
    // Both in the model's frame: where the robot reports the camera against where the plan put it.
    ex.final_position_error_m = (detail::reportedCameraPose(sim).translation() - plan.bMc_final.translation()).norm();
    rec.stateRow(toString(ob.last), sim, 3, -1, &ob.obs, Twist::Zero(), nullptr, kNaN);
    if (!stop) {
      if (!ex.final_in_view) {
        ob.last = StepStatus::FeatureLost;
        stop = RunStatus::FeatureLost;
        message = "stage 3: a point is outside the image at the end of the planned motion";
      } else if (e.maxCoeff() < task.stop.pixel_error_px) {
        stop = RunStatus::Converged;
        message = "converged at the end of the planned motion (stage 4 not needed)";
      }
    }
    // Out-of-view time of stage 3, from its frames.
    double t = 0.0;
    const TrajectoryLog& L = rec.log();
    const std::size_t c_in = L.columnIndex("in_view"), c_frame = L.columnIndex("frame"), c_stage = L.columnIndex("stage");
    for (std::size_t k = 0; k < L.rows(); ++k)
      if (L.at(k, c_stage) == 3.0 && !std::isnan(L.at(k, c_frame)) && L.at(k, c_in) == 0.0) t += 1.0 / setup.sim.camera_fps;
    ex.time_out_of_view_s = t;
    pd.execution = ex;
  }
  pd.execution_end_s = sim.time();

  // ---------------------------------------------------------------- stage 4: AIBVS
  pd.aibvs_start_s = sim.time();
  if (!stop) {
    PointDepthSettings ds;
    ds.source = task.aibvs_depth;
    ds.bP = bP_est;
    AibvsController aibvs(task.aibvs, 4, ds);
    aibvs.setDesired(Eigen::Matrix2Xd(rec.desiredPoints()));
    StandardPointDepth standard_depth(ds, 4);
    detail::FaultyDepth faulty_depth(standard_depth, fault);
    detail::FaultyController faulty_ctl(aibvs, fault);
    if (faulty) {
      aibvs.setDepth(&faulty_depth);
      faulty_extractor.arm();
    }
    ob.stage = 4;
    ob.aibvs = &aibvs;
    // The stage's budget: aibvs.max_time_s, or what is left of stop.max_time_s if that is less.
    StopRule rule = task.stop;
    const long stage_cycles = std::lround(task.aibvs_max_time_s / period);
    const long left = std::max(1L, budget_cycles - loop.cycle());
    rule.max_time_s = static_cast<double>(std::min(stage_cycles, left)) * period;
    const LoopResult lr = runStage(faulty ? static_cast<Controller&>(faulty_ctl) : aibvs, rule, rec.desiredPixels());
    endOf(lr);
    if (lr.status == RunStatus::MaxIterations && stage_cycles < left) message = "stage 4: aibvs.max_time_s elapsed";
    // The final state.
    sim.stop();
    parts.truth(ob.obs);
    rec.stateRow(toString(ob.last), sim, 4, -1, &ob.obs, Twist::Zero(), nullptr, kNaN);
  }
  pd.end_s = sim.time();
  pd.aibvs.frames = ob.aibvs_frames;
  pd.aibvs.time_s = sim.time() - pd.aibvs_start_s;
  pd.aibvs.kp = task.aibvs.kp;
  pd.aibvs.kv = task.aibvs.dampingGain();
  pd.aibvs.depth = task.aibvs_depth == DepthSource::Measured ? "true" : "estimated";
  pd.total_task_time_s = sim.time();

  RunResult res;
  RunSummary& s = res.summary;
  s.scenario = task.name;
  s.kind = "planning";
  s.status = stop ? *stop : RunStatus::MaxIterations;
  s.last_step = ob.last;
  s.message = message;
  s.iterations = ob.aibvs_frames;
  s.max_condition = ob.aibvs_cond;  // interaction matrix in stage 4 (0 when not run)
  Measurements final_obs(4, 0);
  parts.truth(final_obs);
  ArmRunDetails d;
  rec.summarize(s, d, sim, final_obs);
  d.images = parts.images();
  if (d.images) {
    d.max_corner_extraction_error_px = parts.maxCornerErrorPx();
    d.frames_with_a_lost_corner = parts.lostCornerFrames();
    d.tracker_initialisations = parts.initialisations();
  }
  s.arm = d;
  s.planning = pd;
  res.trajectory = std::move(rec.log());
  return res;
}

}  // namespace vservo
