// vservo/loop/servo_loop.hpp - the servo loop: camera -> features -> control law -> robot, the
// same for a simulator and for hardware.
//
//   CameraSource (vision/camera_source.hpp)  frames with their capture time
//   FeatureExtractor (vision/feature_extractor.hpp)  a frame in, measurements out
//   Controller (control/controller.hpp)  measurements in, a command out
//   Robot (robots/robot.hpp)  takes the command, reports its state, stop()
//   StopRule (control/stop_rule.hpp)  when the run ends
//
// One cycle, at the robot's period (Robot::period_s()):
//   0 a controller that has finished (Controller::finished(), open-loop stages) ends the run here,
//     before the cycle's frame;
//   1 read the robot's state (RobotSilent ends the run);
//   2 poll the camera; a new frame goes through the extractor;
//   3 at a new frame, the stop rule's checks before the law;
//   4 the controller's update (at every cycle: feedback laws compute at new frames and hold in
//     between, trajectory players follow their time profile); a non-finite command is NotFinite;
//   5 at a new frame, the stop rule's checks after the law; at every cycle its time budget and the
//     caller's interrupt;
//   6 a stop: the command becomes zero and the robot's stop() is called before anything else is
//     reported; otherwise the robot's send(). A refused command ends the run with its status.
// An observer (LoopObserver) sees every cycle and every robot step; the experiments (and a user's
// logger) record from it. Nothing in a cycle allocates or throws (the parts' own guarantees
// permitting: the shipped simulated parts and controllers allocate nothing, the image trackers
// only in OpenCV's detectors). An exception thrown by a part (the robot, the camera, the
// extractor, the controller, the observer: a user's extractor calling OpenCV on a colour image,
// an image of another size than the camera model, vision/trackers.hpp) stops the robot first (a
// zero command and stop()) and then leaves run() unchanged.
//
// Timing (LoopSettings::timing)
//   Simulated   as fast as possible and deterministic: cycle k is at time k * period_s; simulated
//               parts advance their own clocks in send() and decide when a frame is due.
//   WallClock   a fixed-rate cycle on the monotonic clock (core/clock.hpp: the loop's time is
//               monotonicSeconds(), and live sources stamp their frames on the same clock;
//               clock_nanosleep with absolute deadlines):
//               commands at the robot's rate, images used when they arrive, each with its age.
//               Per cycle: the wake-up jitter, the compute time (from wake-up to the return of
//               send()) and, at each new frame, the image age and the image-to-command latency
//               (capture to the return of send()); p50 / p99 / max in LoopResult::timing.
//               Watchdog: an image older than max_image_age_s (or none for that long after the
//               start), more than max_deadline_misses consecutive cycles that finish after their
//               deadline, or a RobotSilent from the robot end the run with a zero command, the
//               robot's stop() and the status that names the cause (StaleImage, DeadlineMissed,
//               RobotSilent). An interrupt (SIGINT / SIGTERM through the caller's flag) stops the
//               robot first; the caller writes its results afterwards.
//               realtime: SCHED_FIFO at realtime_priority and mlockall when the process may; when
//               it may not, the run goes on at normal priority and LoopResult::realtime says why.
// The loop keeps its cycle counter and clock across run() calls, so that a task in stages (the
// planned method: depth estimate, plan, execution, AIBVS) runs each stage as one run() with its
// own controller and stop rule on the same robot and camera.
//
// Units: seconds throughout.
#pragma once

#include <atomic>
#include <optional>
#include <string>
#include <string_view>

#include "vservo/control/controller.hpp"
#include "vservo/control/stop_rule.hpp"
#include "vservo/loop/timing_stats.hpp"
#include "vservo/robots/robot.hpp"
#include "vservo/vision/camera_source.hpp"
#include "vservo/vision/feature_extractor.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

enum class LoopTiming { Simulated, WallClock };

constexpr std::string_view toString(LoopTiming t) {
  switch (t) {
    case LoopTiming::Simulated: return "simulated";
    case LoopTiming::WallClock: return "wall_clock";
  }
  return "simulated";
}

struct LoopSettings {
  LoopTiming timing = LoopTiming::Simulated;
  /// Wall clock: the newest image may be at most this old (s); 0: no check.
  double max_image_age_s = 0.2;
  /// Wall clock: consecutive late cycles tolerated before DeadlineMissed (>= 0).
  int max_deadline_misses = 3;
  /// Wall clock: try SCHED_FIFO and mlockall.
  bool realtime = false;
  int realtime_priority = 80;  ///< SCHED_FIFO priority, 1..99
  /// Empty when valid, otherwise "field: reason".
  std::string validate() const;
};

/// What the observer sees of one cycle.
struct CycleInfo {
  long cycle = 0;            ///< the loop's cycle counter (across runs)
  long stage_cycle = 0;      ///< cycles since this run() started
  double time_s = 0.0;       ///< the loop's clock
  bool new_frame = false;    ///< a new frame was measured at this cycle
  const Frame* frame = nullptr;               ///< the newest frame (when new_frame)
  const Measurements* measurements = nullptr;  ///< the newest measurements (always set)
  const RobotState* robot = nullptr;          ///< the robot's state read at this cycle (or null)
  bool control_ran = false;  ///< the controller's update() ran at this cycle
  StepStatus control = StepStatus::Ok;  ///< its status
  const Command* command = nullptr;     ///< the command about to be sent (zero at a stop)
  std::optional<StopDecision> stop;     ///< set at the cycle that ends the run
  StepStatus robot_status = StepStatus::Ok;  ///< onRobotStep: what send() returned
  double image_age_s = 0.0;             ///< wall clock: age of the newest frame at this cycle
};

class LoopObserver {
 public:
  virtual ~LoopObserver() = default;
  /// After the control decision of a cycle (and after the robot's stop() at a stop).
  virtual void onCycle(const CycleInfo& /*cycle*/) {}
  /// After send() returned (cycle.robot_status). At a refused command the robot is stopped.
  virtual void onRobotStep(const CycleInfo& /*cycle*/) {}
};

/// Wall-clock timing of a run.
struct LoopTimingReport {
  DurationSummary compute;      ///< wake-up to the return of send(), per cycle
  DurationSummary jitter;       ///< wake-up lateness, per cycle
  DurationSummary image_age;    ///< age of each new frame when measured
  DurationSummary latency;      ///< capture to the return of send(), per new frame
  long deadline_misses = 0;     ///< cycles that ended after their deadline (or were skipped)
  long failed_frames = 0;       ///< grab() returned Failed
};

struct LoopResult {
  RunStatus status = RunStatus::Failed;
  StepStatus last_step = StepStatus::Ok;  ///< the step status that ended the run (Ok for budgets, convergence)
  /// Ended because the controller finished (an open-loop stage played to its end): checked at
  /// the start of each cycle, before its frame; status is then Converged, meaning "completed".
  bool finished = false;
  std::string message;     ///< one line when the loop itself decided (watchdog, setup)
  long cycles = 0;         ///< cycles run by this run()
  long frames = 0;         ///< new frames measured
  long updates = 0;        ///< controller updates that returned Ok at a new frame
  double time_s = 0.0;     ///< the loop's clock at the end (simulated: cycle * period; wall clock: monotonicSeconds())
  double duration_s = 0.0; ///< this run's length on the loop's clock, s (time_s minus its value at the start)
  double first_converged_s = kNaN;
  LoopTimingReport timing;  ///< wall clock only
  std::string realtime;     ///< wall clock with realtime: "SCHED_FIFO 80, memory locked" or why not
};

/// Everything one run() needs besides the parts given to the loop.
struct LoopRun {
  Controller* controller = nullptr;
  StopRule stop;
  Eigen::Matrix2Xd desired_uv;  ///< desired point pixels for stop.pixel_error_px (2 x n)
  LoopObserver* observer = nullptr;
  const std::atomic<bool>* interrupt = nullptr;
};

class ServoLoop {
 public:
  /// The parts must outlive the loop. Throws InvalidArgument on bad settings, a robot period
  /// that is not a finite number > 0, or an extractor declaring a negative number of points or lines.
  ServoLoop(Robot& robot, CameraSource& camera, FeatureExtractor& extractor, const LoopSettings& settings = {});

  /// Runs one controller to its stop rule (or its end). Throws InvalidArgument, before anything
  /// moves, when the controller is null, produces a command kind the robot does not accept,
  /// reads another number of points or lines than the extractor measures
  /// (Controller::pointCount(), lineCount()), or the stop rule does not validate (also a rule
  /// with no tolerance and no budget, which would never end); every in-loop fault is a status,
  /// with LoopResult::message naming the part that reported it. An exception thrown by a part
  /// during the run is rethrown after the robot's stop() (see the header comment).
  /// LoopResult::status, with LoopResult::last_step in brackets:
  ///   Converged       [Ok] the stop rule's tolerances held, or the controller finished (an
  ///                   open-loop stage played to its end: LoopResult::finished)
  ///   MaxIterations   [Ok] max_iterations frames or max_time_s used up
  ///   Diverged        [Ok] |e| above divergence_error, or a measured depth beyond max_depth_m
  ///   Interrupted     [Ok] the caller's interrupt flag was set
  ///   FeatureLost, JointLimit, WorkspaceLimit, Failed  [the step status that ended it], as
  ///                   runStatusFor() maps it (core/status.hpp): the controller's refusal
  ///                   (Controller::update: FeatureLost, NotFinite, Singular, JointSpeedLimit,
  ///                   KinematicsFailed, InvalidInput), an Ok command that is not finite
  ///                   (NotFinite), an Ok command whose size does not match its kind or whose
  ///                   kind the controller does not produce (InvalidInput, Command::sizeValid()),
  ///                   an |e| that is not finite with feature_error set (NotFinite), or
  ///                   the robot's refusal (Robot::send: JointLimit, JointSpeedLimit,
  ///                   WorkspaceLimit, NotFinite, Singular, KinematicsFailed, InvalidInput)
  ///   Failed          [FeatureLost] the camera has no more frames (grab() returned Ended; the
  ///                   message says "camera '...' has no more frames": the end of an image
  ///                   sequence or video, not a lost feature)
  ///   Failed          [InvalidInput] the extractor wrote another number of points or lines than
  ///                   it declares (FeatureExtractor::pointCount(), lineCount()), e.g. a camera
  ///                   delivering 3 points through a PassThroughExtractor of 4 (the message names
  ///                   the extractor, the camera and both counts)
  ///   RobotSilent     [RobotSilent] state() or send() reported RobotSilent (message)
  ///   StaleImage      [StaleImage] wall clock: the newest image older than max_image_age_s
  ///   DeadlineMissed  [DeadlineMissed] wall clock: more than max_deadline_misses late cycles
  /// A run that ends MaxIterations without having measured any frame says so in the message
  /// ("camera '...' delivered no frame in N cycles").
  LoopResult run(const LoopRun& run);

  long cycle() const { return cycle_; }
  double period_s() const { return period_; }
  const Measurements& measurements() const { return meas_; }
  const Frame& frame() const { return frame_; }
  const RobotState& robotState() const { return state_; }
  const LoopSettings& settings() const { return settings_; }

 private:
  double now() const;
  LoopResult runCycles(const LoopRun& run);
  Robot& robot_;
  CameraSource& camera_;
  FeatureExtractor& extractor_;
  LoopSettings settings_;
  double period_;
  long cycle_ = 0;
  Frame frame_;
  Measurements meas_;
  RobotState state_;
  Command command_;
  double last_capture_s_ = kNaN;
};

/// Tries SCHED_FIFO at `priority` and mlockall(MCL_CURRENT | MCL_FUTURE) for the calling thread.
/// Returns what it did, or why it could not ("SCHED_FIFO refused: ..."). Never throws.
std::string enableRealtime(int priority, bool& ok);

}  // namespace vservo
