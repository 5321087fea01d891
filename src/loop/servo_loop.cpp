#include "vservo/loop/servo_loop.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "vservo/core/clock.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"

namespace vservo {

namespace {
std::int64_t monotonicNs() { return monotonicNanoseconds(); }
void sleepUntilNs(std::int64_t t_ns) { sleepUntilNanoseconds(t_ns); }
}  // namespace

std::string LoopSettings::validate() const {
  if (!(max_image_age_s >= 0.0) || !std::isfinite(max_image_age_s)) return "max_image_age_s: must be a finite number >= 0";
  if (max_deadline_misses < 0) return "max_deadline_misses: must be >= 0";
  if (realtime_priority < 1 || realtime_priority > 99) return "realtime_priority: must be in 1..99";
  return {};
}

std::string enableRealtime(int priority, bool& ok) {
  ok = false;
  sched_param sp{};
  sp.sched_priority = priority;
  std::string out;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    const int e = errno;
    out = "SCHED_FIFO " + std::to_string(priority) + " refused (" + std::strerror(e) +
          "): run as root, or grant CAP_SYS_NICE or an rtprio limit (/etc/security/limits.conf); "
          "running at normal priority";
  } else {
    out = "SCHED_FIFO " + std::to_string(priority);
    ok = true;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int e = errno;
    out += std::string("; mlockall refused (") + std::strerror(e) + "): memory not locked";
    ok = false;
  } else {
    out += ", memory locked";
  }
  return out;
}

ServoLoop::ServoLoop(Robot& robot, CameraSource& camera, FeatureExtractor& extractor, const LoopSettings& settings)
    : robot_(robot), camera_(camera), extractor_(extractor), settings_(settings), period_(robot.period_s()) {
  if (const std::string why = settings.validate(); !why.empty()) throw InvalidArgument("LoopSettings: " + why);
  if (!(period_ > 0.0) || !std::isfinite(period_))
    throw InvalidArgument("ServoLoop: robot '" + std::string(robot.name()) + "': period_s() must be a finite number > 0");
  if (extractor.pointCount() < 0 || extractor.lineCount() < 0)
    throw InvalidArgument("ServoLoop: extractor '" + std::string(extractor.name()) + "': pointCount() and lineCount() must be >= 0, got " +
                          std::to_string(extractor.pointCount()) + " and " + std::to_string(extractor.lineCount()));
  meas_.resize(extractor.pointCount(), extractor.lineCount());
  command_ = Command::zero(CommandKind::CameraTwist);
}

double ServoLoop::now() const {
  if (settings_.timing == LoopTiming::Simulated) return static_cast<double>(cycle_) * period_;
  return static_cast<double>(monotonicNs()) * 1e-9;
}

LoopResult ServoLoop::run(const LoopRun& r) {
  if (!r.controller) throw InvalidArgument("ServoLoop::run: no controller");
  Controller& ctl = *r.controller;
  if (!robot_.accepts().containsAll(ctl.produces()))
    throw InvalidArgument("ServoLoop::run: controller '" + std::string(ctl.name()) +
                          "' produces a command kind that robot '" + std::string(robot_.name()) + "' does not accept");
  if (const std::string why = r.stop.validate(); !why.empty()) throw InvalidArgument("stop rule: " + why);
  if (ctl.pointCount() >= 0 && ctl.pointCount() != extractor_.pointCount())
    throw InvalidArgument("ServoLoop::run: controller '" + std::string(ctl.name()) + "' reads " +
                          std::to_string(ctl.pointCount()) + " points, extractor '" +
                          std::string(extractor_.name()) + "' measures " + std::to_string(extractor_.pointCount()));
  if (ctl.lineCount() >= 0 && ctl.lineCount() != extractor_.lineCount())
    throw InvalidArgument("ServoLoop::run: controller '" + std::string(ctl.name()) + "' reads " +
                          std::to_string(ctl.lineCount()) + " lines, extractor '" +
                          std::string(extractor_.name()) + "' measures " + std::to_string(extractor_.lineCount()));
  if (r.stop.pixel_error_px > 0.0 && r.desired_uv.cols() != extractor_.pointCount())
    throw InvalidArgument("ServoLoop::run: stop.pixel_error_px needs the desired pixels of the " +
                          std::to_string(extractor_.pointCount()) + " points");

  // Whatever a part (the robot, the camera, the extractor, the controller, the observer) throws,
  // the robot is stopped with a zero command before the exception leaves the loop.
  try {
    return runCycles(r);
  } catch (...) {
    command_.setZero();
    try {
      robot_.stop();
    } catch (...) {  // the original exception says more than a failing stop()
    }
    throw;
  }
}

LoopResult ServoLoop::runCycles(const LoopRun& r) {
  Controller& ctl = *r.controller;
  const bool wall = settings_.timing == LoopTiming::WallClock;
  LoopResult res;
  if (wall && settings_.realtime) {
    bool ok = false;
    res.realtime = enableRealtime(settings_.realtime_priority, ok);
  }
  StopMonitor monitor(r.stop, period_);
  monitor.setDesiredPixels(r.desired_uv);
  monitor.reset(cycle_);
  const long start_cycle = cycle_;
  const std::int64_t period_ns = static_cast<std::int64_t>(std::llround(period_ * 1e9));
  // Wall clock: cycle k of this run wakes at t_start + k period.
  const std::int64_t t_start_ns = wall ? monotonicNs() : 0;
  const double run_start_s = now();
  DurationHistogram h_compute, h_jitter, h_age, h_latency;
  int consecutive_misses = 0;
  long slot = 0;  // wall clock: the cycle's slot since t_start

  bool has_state = robot_.state(state_) == StepStatus::Ok;
  ctl.start(ControlInput{cycle_, now(), nullptr, has_state ? &state_ : nullptr});

  for (;;) {
    std::int64_t wake_ns = 0;
    if (wall) {
      const std::int64_t target = t_start_ns + slot * period_ns;
      sleepUntilNs(target);
      wake_ns = monotonicNs();
      h_jitter.add(static_cast<double>(wake_ns - target) * 1e-9);
    }
    // An open-loop controller that has played its last command ends the stage here, before this
    // cycle's frame (which belongs to the next stage).
    if (ctl.finished()) {
      command_.setZero();
      robot_.stop();
      res.finished = true;
      res.status = RunStatus::Converged;
      break;
    }
    CycleInfo c;
    c.cycle = cycle_;
    c.stage_cycle = cycle_ - start_cycle;
    c.time_s = now();
    c.measurements = &meas_;
    std::optional<StopDecision> stop;

    // 1 the robot's state
    const StepStatus rs = robot_.state(state_);
    has_state = rs == StepStatus::Ok;
    if (rs == StepStatus::RobotSilent) {
      stop = StopDecision{RunStatus::RobotSilent, StepStatus::RobotSilent};
      res.message = "robot '" + std::string(robot_.name()) + "' did not report its state";
    }
    c.robot = has_state ? &state_ : nullptr;

    // 2 the camera
    if (!stop) {
      const FrameStatus fs = camera_.grab(FrameRequest{cycle_, c.time_s}, frame_);
      if (fs == FrameStatus::New) {
        extractor_.extract(frame_, meas_);
        if (!meas_.hasSize(extractor_.pointCount(), extractor_.lineCount())) {
          stop = StopDecision{RunStatus::Failed, StepStatus::InvalidInput};
          res.message = "extractor '" + std::string(extractor_.name()) + "' measured " +
                        std::to_string(meas_.pointCount()) + " points and " + std::to_string(meas_.lineCount()) +
                        " lines in frame " + std::to_string(frame_.index) + " of camera '" +
                        std::string(camera_.name()) + "', but declares " + std::to_string(extractor_.pointCount()) +
                        " points and " + std::to_string(extractor_.lineCount()) +
                        " lines (pointCount(), lineCount(); a pass-through extractor copies the camera's features)";
          if (meas_.pointCount() == extractor_.pointCount() && meas_.lineCount() == extractor_.lineCount())
            res.message += ": its statuses, sigmas or depths have other sizes (Measurements::hasSize)";
        }
        c.new_frame = true;
        c.frame = &frame_;
        ++res.frames;
        last_capture_s_ = frame_.capture_time_s;
        if (wall) h_age.add(now() - frame_.capture_time_s);
      } else if (fs == FrameStatus::Failed) {
        ++res.timing.failed_frames;
      } else if (fs == FrameStatus::Ended) {
        stop = StopDecision{RunStatus::Failed, StepStatus::FeatureLost};
        res.message = "camera '" + std::string(camera_.name()) + "' has no more frames";
      }
    }
    // Watchdog: the image's age.
    if (wall && !stop && settings_.max_image_age_s > 0.0) {
      const double ref = std::isnan(last_capture_s_) ? run_start_s : last_capture_s_;
      c.image_age_s = c.time_s - ref;
      if (c.image_age_s > settings_.max_image_age_s) {
        stop = StopDecision{RunStatus::StaleImage, StepStatus::StaleImage};
        res.message = std::isnan(last_capture_s_)
                          ? "no image within max_image_age_s = " + formatNumber(settings_.max_image_age_s) + " s of the start"
                          : "the newest image is " + formatNumber(c.image_age_s) + " s old (max_image_age_s = " +
                                formatNumber(settings_.max_image_age_s) + " s)";
      }
    }

    // 3 before the law
    if (!stop && c.new_frame) stop = monitor.beforeControl(meas_);
    // 4 the law
    if (!stop) {
      const ControlInput in{cycle_, c.time_s, c.new_frame ? &meas_ : nullptr, c.robot};
      c.control = ctl.update(in, command_);
      c.control_ran = true;
      if (c.control == StepStatus::Ok && !command_.allFinite()) c.control = StepStatus::NotFinite;  // never sent
      if (c.control == StepStatus::Ok && (!command_.sizeValid() || !ctl.produces().contains(command_.kind))) {
        c.control = StepStatus::InvalidInput;  // never sent
        res.message = "controller '" + std::string(ctl.name()) + "' wrote a " + std::string(toString(command_.kind)) +
                      " command of " + std::to_string(command_.value.size()) + " values" +
                      (ctl.produces().contains(command_.kind) ? "" : ", a kind it does not declare in produces()");
      }
      // 5 after the law
      if (c.new_frame) {
        stop = monitor.afterControl(meas_, c.control, ctl.errorNorm());
        if (c.control == StepStatus::Ok) ++res.updates;
      } else if (c.control != StepStatus::Ok) {
        stop = StopDecision{runStatusFor(c.control), c.control};
      }
    }
    if (!stop) stop = monitor.atCycle(cycle_);
    if (!stop && r.interrupt && r.interrupt->load(std::memory_order_relaxed))
      stop = StopDecision{RunStatus::Interrupted, StepStatus::Ok};

    // 6 stop, or send
    if (stop && stop->step != StepStatus::Ok && c.control_ran && c.control == stop->step && res.message.empty())
      res.message = "controller '" + std::string(ctl.name()) + "' returned " + std::string(toString(c.control)) +
                    (c.control == StepStatus::InvalidInput
                         ? " (measurements of the wrong size for the law, or a law used before its setup, e.g. "
                           "setDesired())"
                     : c.control == StepStatus::NotFinite
                         ? " (a NaN or Inf in its input or output, or an input it needs is missing: e.g. no "
                           "depth from a camera that measures none with DepthSource::Measured)"
                         : "");
    if (stop) {
      command_.setZero();
      robot_.stop();
      c.stop = stop;
      c.command = &command_;
      if (r.observer) r.observer->onCycle(c);
      res.status = stop->status;
      res.last_step = stop->step;
      break;
    }
    c.command = &command_;
    if (r.observer) r.observer->onCycle(c);
    c.robot_status = robot_.send(command_);
    ++cycle_;
    if (wall) {
      const std::int64_t done_ns = monotonicNs();
      h_compute.add(static_cast<double>(done_ns - wake_ns) * 1e-9);
      if (c.new_frame) h_latency.add(static_cast<double>(done_ns) * 1e-9 - frame_.capture_time_s);
      // Deadline: the next slot. Late cycles skip the slots they overran.
      const std::int64_t next = t_start_ns + (slot + 1) * period_ns;
      if (done_ns > next) {
        const long overrun = static_cast<long>((done_ns - next) / period_ns) + 1;
        res.timing.deadline_misses += overrun;
        slot += overrun + 1;
        ++consecutive_misses;
      } else {
        ++slot;
        consecutive_misses = 0;
      }
    }
    if (r.observer) r.observer->onRobotStep(c);
    if (c.robot_status != StepStatus::Ok) {
      robot_.stop();
      res.status = runStatusFor(c.robot_status);
      res.last_step = c.robot_status;
      if (c.robot_status == StepStatus::RobotSilent)
        res.message = "robot '" + std::string(robot_.name()) + "' did not acknowledge the command";
      else
        res.message = "robot '" + std::string(robot_.name()) + "' refused the command: " +
                      std::string(toString(c.robot_status));
      break;
    }
    if (wall && consecutive_misses > settings_.max_deadline_misses) {
      command_.setZero();
      robot_.stop();
      res.status = RunStatus::DeadlineMissed;
      res.last_step = StepStatus::DeadlineMissed;
      res.message = std::to_string(consecutive_misses) + " consecutive cycles finished after their deadline (period " +
                    formatNumber(period_ * 1e3) + " ms; max_deadline_misses = " +
                    std::to_string(settings_.max_deadline_misses) + ")";
      break;
    }
  }
  res.cycles = cycle_ - start_cycle;
  res.time_s = now();
  res.duration_s = res.time_s - run_start_s;
  if (res.status == RunStatus::MaxIterations && res.frames == 0 && res.message.empty())
    res.message = "camera '" + std::string(camera_.name()) + "' delivered no frame in " + std::to_string(res.cycles) +
                  " cycles (" + formatNumber(res.duration_s) + " s)" +
                  (res.timing.failed_frames > 0
                       ? ": grab() returned Failed " + std::to_string(res.timing.failed_frames) + " times"
                       : ": grab() never returned New");
  res.first_converged_s = monitor.firstConvergedTime();
  if (wall) {
    res.timing.compute = DurationSummary::of(h_compute);
    res.timing.jitter = DurationSummary::of(h_jitter);
    res.timing.image_age = DurationSummary::of(h_age);
    res.timing.latency = DurationSummary::of(h_latency);
  }
  return res;
}

}  // namespace vservo
