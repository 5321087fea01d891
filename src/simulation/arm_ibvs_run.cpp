#include <cmath>

#include "arm_run_common.hpp"
#include "vservo/core/error.hpp"
#include "vservo/simulation/arm_tasks.hpp"

namespace vservo {

std::string ArmIbvsTask::validate() const {
  if (std::string why = setup.validate(); !why.empty()) return why;
  if (std::string why = controller.validate(); !why.empty()) return "controller." + why;
  if (std::string why = saturation.validate(); !why.empty()) return "controller.saturation." + why;
  if (depth == DepthSource::Constant && !(constant_depth_m > 0.0)) return "controller.depth_m: must be > 0";
  if (std::string why = stop.validate(); !why.empty()) return "stop." + why;
  return {};
}

RunResult runArmIbvs(const ArmIbvsTask& task, const RunControl& control) {
  if (const std::string why = task.validate(); !why.empty()) throw InvalidArgument(why);
  const ArmSetup& setup = task.setup;
  const SerialArm arm(setup.arm);
  EyeInHandArm sim(arm, setup.eMc, setup.q0, setup.sim);
  detail::ArmRun run(setup, arm);
  const double frame_period = 1.0 / setup.sim.camera_fps;
  const long max_steps = std::lround(task.stop.max_time_s * setup.sim.joint_rate_hz);
  run.log().reserve(static_cast<std::size_t>(task.stop.max_time_s * setup.sim.camera_fps) + 16);

  detail::ArmCamera camera(setup, run.targetInBase(), control.frames);
  run.setDesiredPixels(camera.desiredPixels());
  PointIbvs ibvs(task.controller, 4);
  {
    const Eigen::Matrix2Xd xy_star = run.desiredPoints();
    const Eigen::VectorXd Z_star = run.desiredDepths();
    ibvs.setDesired(xy_star, Z_star);
  }
  Eigen::Matrix2Xd xy(2, 4);
  Eigen::VectorXd Z(4), Z_used(4);

  FrameClock clock(setup.sim.joint_rate_hz, setup.sim.camera_fps);
  Twist cV = Twist::Zero(), last_command = Twist::Zero();
  PointObservation obs = observePoints(setup.camera, sim.bMc(), run.targetInBase());
  RunStatus status = RunStatus::MaxIterations;
  StepStatus last = StepStatus::Ok;
  long frames = 0;
  double cond_max = 0.0;
  run.track(sim);
  detail::ArmRowData r;
  r.stage = 0;

  for (long i = 0;; ++i) {
    std::optional<RunStatus> stop;
    const bool frame = clock.due(i);
    if (frame) {
      obs = camera.frame(sim.bMc(), clock.frames() - 1, sim.time());
      using Fault = FaultInjection::Kind;  // test hook (run_control.hpp)
      const long f = clock.frames() - 1;
      if (control.injects(Fault::NanMeasurement, f)) obs.xy(0, 0) = obs.uv(0, 0) = std::numeric_limits<double>::quiet_NaN();
      if (control.injects(Fault::LostFeature, f)) obs.all_in_image = false;
      run.trackFrame(sim.time(), obs, frame_period);
      const Vector4d e = run.pixelErrors(obs);
      bool solved = false;
      if (!detail::frameStops(obs, e, task.stop, stop, last)) {
        xy = obs.xy;
        Z = obs.Z;
        switch (task.depth) {
          case DepthSource::True: Z_used = Z; break;
          case DepthSource::Desired: Z_used = run.desiredDepths(); break;
          case DepthSource::Constant: Z_used.setConstant(task.constant_depth_m); break;
        }
        if (control.injects(Fault::NanDepth, f)) Z_used(0) = std::numeric_limits<double>::quiet_NaN();
        last = ibvs.computeControlLaw(xy, Z_used, cV);
        solved = last == StepStatus::Ok || last == StepStatus::Singular;
        if (last == StepStatus::Ok) {
          saturateTwist(cV, task.saturation);
          if (control.injects(Fault::NanCommand, f)) cV(0) = std::numeric_limits<double>::quiet_NaN();
          if (!cV.allFinite()) last = StepStatus::NotFinite;  // never sent
        }
        if (last != StepStatus::Ok) {
          stop = runStatusFor(last);
        } else {
          cond_max = std::max(cond_max, ibvs.inverseReport().condition);
          last_command = cV;
          ++frames;
        }
      }
      if (!stop && control.interrupted()) stop = RunStatus::Interrupted;
      if (stop) {  // a zero command: the joints stop (velocity control), the row says so
        cV.setZero();
        sim.stop();
      }
      const JointVector q = sim.q(), qd = sim.qDot();
      r.time = sim.time();
      r.frame = clock.frames() - 1;
      r.obs = &obs;
      r.bMc = sim.bMc();
      r.q = &q;
      r.q_dot = &qd;
      r.cV = cV;
      r.cA.setConstant(std::numeric_limits<double>::quiet_NaN());
      r.speed_scale = sim.lastSpeedScale();
      r.condition = sim.steps() > 0 ? sim.lastCondition() : std::numeric_limits<double>::quiet_NaN();
      r.interaction_condition = solved ? ibvs.inverseReport().condition : std::numeric_limits<double>::quiet_NaN();
      run.row(toString(last), r);
    }
    if (!stop && i >= max_steps) stop = RunStatus::MaxIterations;
    if (!stop) {
      const StepStatus st = sim.stepVelocity(cV);
      if (st != StepStatus::Ok) {
        last = st;
        stop = runStatusFor(st);
      } else {
        run.track(sim);
        if (workspaceMargin(setup.workspace, sim.bMc().translation()) < 0.0) {
          last = StepStatus::WorkspaceLimit;
          stop = RunStatus::WorkspaceLimit;
        }
      }
      if (stop) {  // the final state, between frames
        sim.stop();
        obs = observePoints(setup.camera, sim.bMc(), run.targetInBase());
        const JointVector q = sim.q(), qd = sim.qDot();
        r.time = sim.time();
        r.frame = -1;
        r.obs = &obs;
        r.bMc = sim.bMc();
        r.q = &q;
        r.q_dot = &qd;
        r.cV.setZero();
        r.speed_scale = sim.lastSpeedScale();
        r.condition = sim.lastCondition();
        r.interaction_condition = std::numeric_limits<double>::quiet_NaN();
        run.row(toString(last), r);
      }
    }
    if (stop) {
      status = *stop;
      break;
    }
  }

  RunResult res{nlohmann::json::object(), std::move(run.log())};
  auto& s = res.summary;
  s["scenario"] = task.name;
  s["kind"] = "arm_ibvs";
  s["status"] = std::string(toString(status));
  s["converged"] = status == RunStatus::Converged;
  s["last_step_status"] = std::string(toString(last));
  s["iterations"] = frames;
  s["max_condition"] = cond_max;
  run.summarize(s, sim, obs);
  if (camera.images()) {
    s["vision"] = "images";
    s["max_corner_extraction_error_px"] = camera.maxCornerErrorPx();
    s["frames_with_a_lost_corner"] = camera.lostCornerFrames();
  } else {
    s["vision"] = "geometric";
  }
  // The last twist the controller commanded (before any stop): near zero in a local minimum.
  s["final_twist_norm"] = last_command.norm();
  return res;
}

}  // namespace vservo
