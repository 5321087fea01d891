#include <cmath>
#include <numbers>

#include "arm_run_common.hpp"
#include "vservo/core/error.hpp"
#include "vservo/planning/depth_estimation.hpp"
#include "vservo/simulation/planning_task.hpp"

namespace vservo {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json vec(const Eigen::Ref<const Eigen::VectorXd>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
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
  if (!std::isfinite(aibvs_max_time_s) || aibvs_max_time_s <= 0.0) return "aibvs.max_time_s: must be > 0";
  if (std::string why = stop.validate(); !why.empty()) return "stop." + why;
  return {};
}

RunResult runPlanningArm(const PlanningArmTask& task, const RunControl& control) {
  if (const std::string why = task.validate(); !why.empty()) throw InvalidArgument(why);
  const ArmSetup& setup = task.setup;
  const SerialArm arm(setup.arm);
  EyeInHandArm sim(arm, setup.eMc, setup.q0, setup.sim);
  detail::ArmRun run(setup, arm);
  detail::ArmCamera camera(setup, run.targetInBase(), control.frames);
  run.setDesiredPixels(camera.desiredPixels());
  const double rate = setup.sim.joint_rate_hz;
  const double dt = 1.0 / rate;
  const double frame_period = 1.0 / setup.sim.camera_fps;
  run.log().reserve(static_cast<std::size_t>(task.stop.max_time_s * setup.sim.camera_fps) + 64);
  FrameClock clock(rate, setup.sim.camera_fps);

  RunStatus status = RunStatus::MaxIterations;
  std::optional<RunStatus> stop;
  StepStatus last = StepStatus::Ok;
  std::string message;
  long i = 0;  // joint steps, all stages
  PointObservation obs = observePoints(setup.camera, sim.bMc(), run.targetInBase());
  run.track(sim);
  detail::ArmRowData r;

  auto logRow = [&](int stage, long frame, const Twist& cV, const Twist* cA) {
    const JointVector q = sim.q(), qd = sim.qDot();
    r.time = sim.time();
    r.stage = stage;
    r.frame = frame;
    r.obs = &obs;
    r.bMc = sim.bMc();
    r.q = &q;
    r.q_dot = &qd;
    r.cV = cV;
    if (cA) r.cA = *cA;
    else r.cA.setConstant(kNaN);
    r.speed_scale = sim.lastSpeedScale();
    r.condition = sim.steps() > 0 ? sim.lastCondition() : kNaN;
    run.row(toString(last), r);
  };
  // A frame if one is due at joint step i: observe, track, log. True when taken.
  auto frameIfDue = [&](int stage, const Twist& cV, const Twist* cA) {
    if (!clock.due(i)) return false;
    obs = camera.frame(sim.bMc(), clock.frames() - 1, sim.time());
    run.trackFrame(sim.time(), obs, frame_period);
    logRow(stage, clock.frames() - 1, cV, cA);
    return true;
  };
  // The joint step's outcome: a stop status or nothing.
  auto afterStep = [&](StepStatus st) -> std::optional<RunStatus> {
    ++i;
    if (st != StepStatus::Ok) {
      last = st;
      return runStatusFor(st);
    }
    run.track(sim);
    if (workspaceMargin(setup.workspace, sim.bMc().translation()) < 0.0) {
      last = StepStatus::WorkspaceLimit;
      return RunStatus::WorkspaceLimit;
    }
    if (sim.time() > task.stop.max_time_s) return RunStatus::MaxIterations;
    if (control.interrupted()) return RunStatus::Interrupted;
    return std::nullopt;
  };
  auto finalRow = [&](int stage) {
    sim.stop();
    obs = observePoints(setup.camera, sim.bMc(), run.targetInBase());
    logRow(stage, -1, Twist::Zero(), nullptr);
  };

  nlohmann::json j_depth, j_plan, j_exec, j_aibvs, j_times;
  j_times["depth_estimate_start_s"] = 0.0;

  // ---------------------------------------------------------------- stage 1: depth estimate
  // The mean of the measured points over n camera frames with the arm at rest (depth_frames > 1).
  auto framesAtRest = [&](int n) {
    if (stop) return obs;  // stopped already: the last real measurement, never a made-up one
    PointObservation mean = obs;
    mean.uv.setZero();
    mean.xy.setZero();
    mean.all_in_image = mean.all_in_front = true;
    int got = 0;
    while (!stop) {
      if (frameIfDue(1, Twist::Zero(), nullptr)) {
        mean.uv += obs.uv;
        mean.xy += obs.xy;
        mean.Z = obs.Z;
        mean.all_in_image = mean.all_in_image && obs.all_in_image;
        mean.all_in_front = mean.all_in_front && obs.all_in_front;
        if (++got == n) break;
      }
      stop = afterStep(sim.stepVelocity(Twist::Zero()));
    }
    if (got == 0) return obs;  // stopped before any frame at rest
    mean.uv /= static_cast<double>(got);
    mean.xy /= static_cast<double>(got);
    return mean;
  };
  const int n_avg = task.depth_frames;
  PointObservation before = obs;
  if (n_avg > 1) before = framesAtRest(n_avg);
  const double b = task.depth_baseline_m, T1 = task.depth_duration_s;
  const long n1 = std::max<long>(1, std::lround(T1 * rate));
  const double T1_eff = static_cast<double>(n1) * dt;
  const double v_peak = b * std::numbers::pi / (2.0 * T1_eff);  // int_0^T v_peak sin(pi t/T) = b
  for (long k = 0; k < n1 && !stop; ++k) {
    Twist cV = Twist::Zero();
    cV(0) = v_peak * std::sin(std::numbers::pi * (static_cast<double>(k) + 0.5) / static_cast<double>(n1));
    // One image before the motion: its first frame, measured like every other (noise, model).
    if (frameIfDue(1, cV, nullptr) && k == 0 && n_avg == 1) before = obs;
    stop = afterStep(sim.stepVelocity(cV));
  }
  sim.stop();
  // The image after the lateral motion: an extra frame at the end of the motion, or the mean of
  // depth_frames frames at rest.
  const PointObservation after = n_avg > 1 ? framesAtRest(n_avg) : camera.frame(sim.bMc(), -1, sim.time());
  obs = after;
  j_depth["baseline_m"] = b;
  j_depth["duration_s"] = T1_eff;
  j_depth["frames"] = n_avg;
  j_depth["Z_true_m"] = vec(after.Z);
  DepthEstimate depth;
  if (!stop) {
    if (!before.all_in_image || !after.all_in_image) {
      last = StepStatus::FeatureLost;
      stop = RunStatus::FeatureLost;
      message = "stage 1: a point is outside the image before or after the lateral motion";
    } else {
      depth = estimateDepthFromLateralMotion(before.xy, after.xy, b);
      j_depth["status"] = depth.status == DepthEstimateStatus::Ok ? "ok" : "failed";
      j_depth["Z_estimated_m"] = vec(depth.Z);
      j_depth["mean_Z_m"] = depth.mean_Z;
      j_depth["max_abs_error_m"] = (depth.Z - after.Z).cwiseAbs().maxCoeff();
      if (depth.status != DepthEstimateStatus::Ok) {
        stop = RunStatus::Failed;
        message = "stage 1: the depth estimate failed (disparity of the wrong sign or too small)";
      }
    }
  }
  j_times["depth_estimate_end_s"] = sim.time();
  logRow(1, -1, Twist::Zero(), nullptr);

  // ---------------------------------------------------------------- stage 2: planning
  PlanResult plan;
  const Pose bMc_plan = sim.bMc();
  const Points3x4 bP_est = bMc_plan * backProject(after.xy, depth.Z);
  if (!stop) {
    PlannerSettings ps = task.planner;
    ps.camera = setup.modelCamera();
    ArmJointLimitConstraint joints(arm, setup.eMc, sim.q(), task.joint_margin_rad);
    WorkspaceConstraint workspace(setup.workspace);
    PlanningProblem problem = PlanningProblem::fromImage(after.xy, depth.Z, run.desiredPoints(), bMc_plan);
    if (task.joint_limit_constraint) problem.constraints.push_back(&joints);
    if (task.workspace_constraint) problem.constraints.push_back(&workspace);
    try {
      const TrajectoryPlanner planner(ps);
      plan = planner.plan(problem, task.mode);
    } catch (const InvalidArgument& e) {
      plan.status = PlanStatus::SolverFailed;
      plan.message = std::string("the planning problem was rejected: ") + e.what();
    }
    j_plan["status"] = std::string(toString(plan.status));
    j_plan["message"] = plan.message;
    j_plan["wall_time_s"] = plan.wall_time_s;
    j_plan["duration_s"] = plan.plan.duration();
    j_plan["predicted_final_pixel_error_px"] = vec(plan.final_pixel_error);
    j_plan["predicted_max_pixel_error_px"] = plan.max_pixel_error;
    j_plan["min_constraint_margin"] = plan.min_constraint_margin;
    j_plan["constraints"] = nlohmann::json::array();
    for (const TrajectoryConstraint* c : problem.constraints)
      j_plan["constraints"].push_back(c == &joints ? "joint_limits" : "workspace");
    j_plan["stages"] = nlohmann::json::array();
    for (const StageReport& st : plan.stages) {
      nlohmann::json js;
      js["name"] = st.name;
      js["solver_status"] = st.solver_status;
      js["solver_converged"] = st.solver_converged;
      js["iterations"] = st.iterations;
      js["objective"] = st.objective;
      js["wall_time_s"] = st.wall_time_s;
      js["objective_evaluations"] = st.objective_evaluations;
      js["trajectory_evaluations"] = st.trajectory_evaluations;
      js["v_m"] = vec(st.v_m);
      js["initial_guess"] = vec(st.initial_guess);
      js["predicted_feature_error"] = vec(st.feature_error);
      js["predicted_pixel_error_px"] = vec(st.pixel_error);
      js["min_constraint_margin"] = st.min_constraint_margin;
      js["tightest_constraint"] = st.tightest_constraint;
      j_plan["stages"].push_back(js);
    }
    if (plan.status == PlanStatus::Infeasible || plan.status == PlanStatus::SolverFailed) {
      stop = RunStatus::Failed;
      message = "stage 2: the planner found no plan (" + std::string(toString(plan.status)) + ": " +
                plan.message + ")";
    }
    logRow(2, -1, Twist::Zero(), nullptr);
  }

  // ---------------------------------------------------------------- stage 3: execution
  j_times["execution_start_s"] = sim.time();
  // When each planned stage is played (simulated time), for the velocity-profile figures.
  if (j_plan.contains("stages"))
    for (std::size_t k = 0; k < j_plan["stages"].size() && k < plan.plan.stages.size(); ++k) {
      j_plan["stages"][k]["start_s"] = sim.time() + plan.plan.stages[k].start_time;
      j_plan["stages"][k]["t_f_s"] = plan.plan.stages[k].profile.t_f;
    }
  if (!stop) {
    const long n3 = std::lround(plan.plan.duration() * rate);
    for (long k = 0; k < n3 && !stop; ++k) {
      const Twist cV = plan.plan.twistAt((static_cast<double>(k) + 0.5) * dt);
      frameIfDue(3, cV, nullptr);
      stop = afterStep(sim.stepVelocity(cV));
    }
    sim.stop();
    // After the open-loop motion the points may have left the image and come back: the
    // tracker starts again from the image the plan predicted (a model-based prediction).
    {
      Points4 uv_pred;
      for (int p = 0; p < 4; ++p) uv_pred.col(p) = setup.modelCamera().toPixel(plan.s_final.col(p));
      camera.reinitialise(uv_pred);
    }
    obs = camera.frame(sim.bMc(), -1, sim.time());
    const Vector4d e = run.pixelErrors(obs);
    j_exec["final_pixel_error_px"] = vec(e);
    j_exec["final_max_pixel_error_px"] = e.maxCoeff();
    j_exec["final_in_view"] = obs.all_in_image;
    j_exec["final_position_error_m"] = (sim.bMc().translation() - plan.bMc_final.translation()).norm();
    logRow(3, -1, Twist::Zero(), nullptr);
    if (!stop) {
      if (!obs.all_in_image) {
        last = StepStatus::FeatureLost;
        stop = RunStatus::FeatureLost;
        message = "stage 3: a point is outside the image at the end of the planned motion";
      } else if (e.maxCoeff() < task.stop.pixel_tolerance_px) {
        stop = RunStatus::Converged;
        message = "converged at the end of the planned motion (stage 4 not needed)";
      }
    }
  }
  j_times["execution_end_s"] = sim.time();
  const double out_of_view_stage3 = [&] {
    // out-of-view time up to here, from the frames
    double t = 0.0;
    const auto& L = run.log();
    const std::size_t c_in = L.columnIndex("in_view"), c_frame = L.columnIndex("frame");
    for (std::size_t k = 0; k < L.rows(); ++k)
      if (L.at(k, "stage") == 3.0 && !std::isnan(L.at(k, c_frame)) && L.at(k, c_in) == 0.0) t += frame_period;
    return t;
  }();
  if (j_exec.is_object()) j_exec["time_out_of_view_s"] = out_of_view_stage3;

  // ---------------------------------------------------------------- stage 4: AIBVS
  j_times["aibvs_start_s"] = sim.time();
  long aibvs_frames = 0;
  double aibvs_cond = 0.0;
  if (!stop) {
    PointAibvs aibvs(task.aibvs, 4);
    aibvs.setDesired(Eigen::Matrix2Xd(run.desiredPoints()));
    Eigen::Matrix2Xd xy(2, 4);
    Eigen::VectorXd Z(4);
    Twist cA = Twist::Zero();
    const double t4_end = sim.time() + task.aibvs_max_time_s;
    using Fault = FaultInjection::Kind;  // test hook (run_control.hpp): stage-4 frames
    long f4 = -1;
    while (!stop) {
      if (clock.due(i)) {
        obs = camera.frame(sim.bMc(), clock.frames() - 1, sim.time());
        ++f4;
        if (control.injects(Fault::NanMeasurement, f4)) obs.xy(0, 0) = obs.uv(0, 0) = kNaN;
        if (control.injects(Fault::LostFeature, f4)) obs.all_in_image = false;
        run.trackFrame(sim.time(), obs, frame_period);
        const Vector4d e = run.pixelErrors(obs);
        const Twist cV = sim.cameraTwist();
        bool solved = false;
        if (!detail::frameStops(obs, e, task.stop, stop, last)) {
          xy = obs.xy;
          if (task.aibvs_depth == AibvsDepth::True) {
            Z = obs.Z;
          } else {
            const Pose cMb = sim.bMc().inverse();
            for (int p = 0; p < 4; ++p) Z(p) = (cMb * Vector3d(bP_est.col(p))).z();
          }
          if (control.injects(Fault::NanDepth, f4)) Z(0) = kNaN;
          last = aibvs.computeControlLaw(xy, Z, cV, cA);
          solved = last == StepStatus::Ok || last == StepStatus::Singular;
          if (last == StepStatus::Ok && control.injects(Fault::NanCommand, f4)) cA(0) = kNaN;
          if (last == StepStatus::Ok && !cA.allFinite()) last = StepStatus::NotFinite;  // never sent
          if (last != StepStatus::Ok) {
            stop = runStatusFor(last);
          } else {
            ++aibvs_frames;
            aibvs_cond = std::max(aibvs_cond, aibvs.inverseReport().condition);
          }
        }
        if (stop) cA.setZero();
        r.interaction_condition = solved ? aibvs.inverseReport().condition : kNaN;
        logRow(4, clock.frames() - 1, cV, &cA);
        r.interaction_condition = kNaN;
        if (stop) break;
      }
      stop = afterStep(sim.stepAcceleration(cA));
      if (!stop && sim.time() > t4_end) {
        stop = RunStatus::MaxIterations;
        message = "stage 4: aibvs.max_time_s elapsed";
      }
    }
    finalRow(4);
  }
  j_times["end_s"] = sim.time();
  j_aibvs["frames"] = aibvs_frames;
  j_aibvs["time_s"] = sim.time() - j_times["aibvs_start_s"].get<double>();
  j_aibvs["kp"] = task.aibvs.kp;
  j_aibvs["kv"] = task.aibvs.dampingGain();
  j_aibvs["depth"] = task.aibvs_depth == AibvsDepth::True ? "true" : "estimated";
  status = stop ? *stop : RunStatus::MaxIterations;

  RunResult res{nlohmann::json::object(), std::move(run.log())};
  auto& s = res.summary;
  s["scenario"] = task.name;
  s["kind"] = "planning";
  s["status"] = std::string(toString(status));
  s["converged"] = status == RunStatus::Converged;
  s["last_step_status"] = std::string(toString(last));
  s["message"] = message;
  s["iterations"] = aibvs_frames;
  s["max_condition"] = aibvs_cond;  // interaction matrix in stage 4 (0 when not run)
  run.summarize(s, sim, observePoints(setup.camera, sim.bMc(), run.targetInBase()));
  if (camera.images()) {
    s["vision"] = "images";
    s["max_corner_extraction_error_px"] = camera.maxCornerErrorPx();
    s["frames_with_a_lost_corner"] = camera.lostCornerFrames();
    s["tracker_initialisations"] = camera.reinitialisations();
  } else {
    s["vision"] = "geometric";
  }
  s["depth_estimate"] = j_depth;
  if (!j_plan.is_null()) s["planning"] = j_plan;
  if (!j_exec.is_null()) s["execution"] = j_exec;
  s["aibvs"] = j_aibvs;
  s["stage_times"] = j_times;
  s["total_task_time_s"] = sim.time();
  return res;
}

}  // namespace vservo
