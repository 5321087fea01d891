// vservo/control/controller.hpp - measurements in, a command out: the interface every control
// law of vservo offers to the servo loop (loop/servo_loop.hpp).
//
// update() is called once per loop cycle. At a cycle with a new camera frame, `input.measurements`
// holds what the extractor measured (pixel frame, core/measurement.hpp) and a feedback law
// computes a new command; at the other cycles it is null and the law holds its last command
// (zero-order hold), while a trajectory player (planning/plan_player.hpp) plays its time profile.
// `input.robot` is the robot's state when it has one (joint values, camera twist), else null.
//
// Statuses (one type for every law, core/status.hpp): update() returns Ok, or why it could not
// compute a command (the list is at update() below); the command is then zero. It never throws
// and never allocates.
//
// The error: errorNorm() is |e| of the law's task error at its last update with measurements
// (NaN before the first, or when the last could not be computed), the quantity the stop rule's
// feature_error tolerance applies to (control/stop_rule.hpp).
#pragma once

#include <limits>
#include <string_view>

#include "vservo/control/least_squares.hpp"
#include <string>

#include "vservo/core/command.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/measurement.hpp"
#include "vservo/core/status.hpp"
#include "vservo/robots/robot.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

struct ControlInput {
  long cycle = 0;                         ///< the loop's cycle counter
  double time_s = 0.0;                    ///< the loop's clock, s
  const Measurements* measurements = nullptr;  ///< a new frame's measurements, or null
  const RobotState* robot = nullptr;      ///< the robot's state, or null when it has none
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string_view name() const = 0;
  /// The kinds of command update() writes.
  virtual CommandKinds produces() const = 0;
  /// Called by the loop before the first update() of a run (or of a stage of a run).
  virtual void start(const ControlInput& /*input*/) {}
  /// One cycle (see the header comment). Writes `command` (its kind one of produces()). Returns
  ///   Ok                a command to send
  ///   FeatureLost       a feature the law uses is not Ok in the measurements, or lies behind the
  ///                     camera (a depth <= 0)
  ///   NotFinite         a NaN or Inf in its input (features, depths, the robot's camera twist) or
  ///                     in its output, or an input it needs is missing (no depth, no camera twist)
  ///   Singular          its interaction matrix is rank deficient or too ill-conditioned
  ///   JointSpeedLimit   a joint velocity above a limit it was told to refuse (SpeedLimitAction::Stop)
  ///   KinematicsFailed  a kinematic model the law uses failed (none of the shipped laws)
  ///   InvalidInput      measurements of the wrong size for the law, or a law used before its
  ///                     setup (a programming error)
  /// and a zero command whenever it is not Ok. What the servo loop does with them: Ok is sent
  /// (an Ok command that is not finite becomes NotFinite and is not); any other status ends the
  /// run with runStatusFor(status) (core/status.hpp) and last_step = status, after a zero command
  /// and the robot's stop().
  virtual StepStatus update(const ControlInput& input, Command& command) = 0;
  /// |e| at the last update with measurements (NaN when none).
  virtual double errorNorm() const = 0;
  /// The number of points and of lines the law reads from the measurements, or -1 when it does
  /// not depend on them (the default). The servo loop refuses, at setup, a law whose count
  /// differs from the extractor's (FeatureExtractor::pointCount(), lineCount()).
  virtual int pointCount() const { return -1; }
  virtual int lineCount() const { return -1; }
  /// The pseudo-inverse's report of the last update, when the law has one.
  virtual const InverseReport* inverseReport() const { return nullptr; }
  /// Open-loop laws (a planned trajectory, a scripted motion) end: true once their last command
  /// was sent. The loop checks it at the start of each cycle and ends the stage there, before the
  /// cycle's frame.
  virtual bool finished() const { return false; }
};

/// Holds the robot still: a zero command of one kind at every cycle (a stage at rest, e.g. frames
/// averaged before a motion). Never fails.
class HoldStill final : public Controller {
 public:
  /// Throws InvalidArgument for a size the kind cannot hold (6 for the camera kinds, 1 to
  /// kMaxCommandSize for the joint kinds): a larger one would not fit the command's storage.
  explicit HoldStill(CommandKind kind = CommandKind::CameraTwist, int size = 6) : kind_(kind), size_(size) {
    const bool camera = kind == CommandKind::CameraTwist || kind == CommandKind::CameraAcceleration;
    if (camera ? size != 6 : (size < 1 || size > kMaxCommandSize))
      throw InvalidArgument("HoldStill: size " + std::to_string(size) + " for a " + std::string(toString(kind)) +
                            " command (" + (camera ? std::string("6") : "1 to " + std::to_string(kMaxCommandSize)) + ")");
  }
  std::string_view name() const override { return "hold_still"; }
  CommandKinds produces() const override { return {kind_}; }
  /// Returns Ok (never fails) with a zero command.
  StepStatus update(const ControlInput&, Command& command) override {
    command.kind = kind_;
    command.value.setZero(size_);
    return StepStatus::Ok;
  }
  double errorNorm() const override { return kNaN; }

 private:
  CommandKind kind_;
  int size_;
};

}  // namespace vservo
