// The servo loop (loop/servo_loop.hpp): its cycle order and stop rule in simulated time, the
// checks at setup, a refused command, the controller's end, and on the wall clock the fixed rate,
// the timing statistics and the watchdog (a stale image, missed deadlines, a silent robot, an
// interrupt), each ending with the robot's stop() before the loop returns.
#include <gtest/gtest.h>

#include <sched.h>
#include <sys/mman.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "vservo/control/point_controllers.hpp"
#include "vservo/control/point_depth.hpp"
#include "vservo/core/clock.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"
#include "vservo/loop/servo_loop.hpp"
#include "vservo/robots/robot.hpp"
#include "vservo/simulation/free_camera.hpp"
#include "vservo/simulation/point_camera.hpp"
#include "vservo/vision/camera_source.hpp"
#include "vservo/vision/threaded_camera.hpp"

using namespace vservo;

namespace {

const CameraIntrinsics kCam{800, 800, 320, 240, 640, 480};

Eigen::Matrix3Xd square() {
  Eigen::Matrix3Xd P(3, 4);
  P << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1, 0, 0, 0, 0;
  return P;
}

/// A robot that records what the loop did to it and can be made to refuse or fall silent.
class ProbeRobot final : public Robot {
 public:
  explicit ProbeRobot(double period = 0.01) : period_(period) {}
  std::string_view name() const override { return "probe"; }
  CommandKinds accepts() const override { return {CommandKind::CameraTwist}; }
  double period_s() const override { return period_; }
  StepStatus send(const Command& c) override {
    ++sends;
    last = c.twist();
    if (!c.allFinite()) ++nan_sent;
    if (refuse_after >= 0 && sends > refuse_after) return StepStatus::JointLimit;
    return StepStatus::Ok;
  }
  StepStatus state(RobotState& s) override {
    ++states;
    s.has_camera_pose = true;
    s.bMc = poseFromTranslationRotationVector({0, 0, -0.5}, {0, 0, 0});
    if (silent_after >= 0 && states > silent_after) return StepStatus::RobotSilent;
    return StepStatus::Ok;
  }
  void stop() override {
    ++stops;
    stopped_after_sends = sends;
  }
  double period_;
  long sends = 0, states = 0, stops = 0, nan_sent = 0, stopped_after_sends = -1;
  long refuse_after = -1, silent_after = -1;
  Twist last = Twist::Zero();
};

/// A camera that delivers a fixed view of the square at every cycle.
class FixedCamera final : public CameraSource {
 public:
  std::string_view name() const override { return "fixed"; }
  FrameStatus grab(const FrameRequest& r, Frame& f) override {
    if (ended) return FrameStatus::Ended;
    f.has_features = true;
    f.features.resize(4, 0);
    f.capture_time_s = r.time_s;
    f.index = index++;
    const Pose cMw = poseFromTranslationRotationVector({0.02, 0, 0.6}, {0, 0, 0.1});
    for (int i = 0; i < 4; ++i) {
      const Projection p = project(kCam, cMw * Vector3d(square().col(i)));
      f.features.uv.col(i) = p.uv;
      f.features.xy.col(i) = p.xy;
      f.features.depth_m(i) = p.Z;
      f.features.point_status[i] = FeatureStatus::Ok;
    }
    return FrameStatus::New;
  }
  long index = 0;
  bool ended = false;
};

/// A controller that returns a fixed twist (or NaN, or sleeps) and counts its calls.
class ScriptedController final : public Controller {
 public:
  std::string_view name() const override { return "scripted"; }
  CommandKinds produces() const override { return {kind}; }
  StepStatus update(const ControlInput& in, Command& c) override {
    ++updates;
    if (in.measurements) ++with_frames;
    if (sleep_s > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(sleep_s));
    c = Command::cameraTwist(Twist::Constant(0.01));
    c.kind = kind;
    if (nan_at >= 0 && updates > nan_at) c.value(0) = kNaN;
    return StepStatus::Ok;
  }
  double errorNorm() const override { return 1.0; }
  bool finished() const override { return finish_after >= 0 && updates >= finish_after; }
  CommandKind kind = CommandKind::CameraTwist;
  long updates = 0, with_frames = 0, nan_at = -1, finish_after = -1;
  double sleep_s = 0.0;
};

StopRule budget(double seconds) {
  StopRule r;
  r.max_time_s = seconds;
  return r;
}

}  // namespace

// ------------------------------------------------------------------ simulated time

TEST(ServoLoop, SimulatedPointIbvsConvergesAndRunsOneCyclePerRobotPeriod) {
  const Pose cMo = poseFromTranslationRotationVector({0.03, -0.02, 0.9}, {0.1, -0.05, 0.4});
  FreeCameraRobot robot(cMo.inverse(), 0.01);
  PointCameraSettings cs;
  cs.camera = kCam;
  PointCamera camera(cs, square(), [&] { return robot.bMc(); });
  PassThroughExtractor ex(4, 0);
  Eigen::Matrix2Xd xy_star(2, 4);
  Eigen::VectorXd Z_star(4);
  for (int i = 0; i < 4; ++i) {
    const Projection p = project(kCam, Pose(Eigen::Translation3d(0, 0, 0.6)) * Vector3d(square().col(i)));
    xy_star.col(i) = p.xy;
    Z_star(i) = p.Z;
  }
  PointIbvsSettings law;
  law.lambda = 1.0;
  PointIbvsController ibvs(law, 4);
  ibvs.setDesired(xy_star, Z_star);
  ServoLoop loop(robot, camera, ex);
  LoopRun run;
  run.controller = &ibvs;
  run.stop.feature_error = 1e-6;
  run.stop.max_time_s = 30.0;
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::Converged);
  EXPECT_LT(ibvs.errorNorm(), 1e-6);
  EXPECT_EQ(r.frames, r.cycles + 1);  // a frame at every cycle, the last one converged
  EXPECT_EQ(robot.steps(), r.cycles);
  EXPECT_NEAR(r.time_s, 0.01 * static_cast<double>(r.cycles), 1e-9);
  // |e| decays at lambda: from ~0.2 to 1e-6 takes about ln(2e5) / lambda = 12 s.
  EXPECT_NEAR(r.time_s, std::log(0.2 / 1e-6), 2.0);
}

TEST(ServoLoop, SetupRefusesAControllerWhoseCommandTheRobotDoesNotAccept) {
  ProbeRobot robot;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  ScriptedController ctl;
  ctl.kind = CommandKind::JointVelocity;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(1.0);
  EXPECT_THROW(loop.run(run), InvalidArgument);
  EXPECT_EQ(robot.sends, 0);
  run.controller = nullptr;
  EXPECT_THROW(loop.run(run), InvalidArgument);
  ctl.kind = CommandKind::CameraTwist;
  run.controller = &ctl;
  run.stop.pixel_error_px = 1.0;  // needs desired pixels
  EXPECT_THROW(loop.run(run), InvalidArgument);
}

TEST(ServoLoop, ANonFiniteCommandIsNeverSentAndEndsTheRunWithAZeroCommand) {
  ProbeRobot robot;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  ScriptedController ctl;
  ctl.nan_at = 5;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(10.0);
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::Failed);
  EXPECT_EQ(r.last_step, StepStatus::NotFinite);
  EXPECT_EQ(robot.nan_sent, 0);
  EXPECT_EQ(robot.sends, 5);
  EXPECT_GE(robot.stops, 1);
}

TEST(ServoLoop, ARefusedCommandEndsTheRunWithTheRobotsStatusAndStopsIt) {
  ProbeRobot robot;
  robot.refuse_after = 7;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  ScriptedController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(10.0);
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::JointLimit);
  EXPECT_EQ(r.last_step, StepStatus::JointLimit);
  EXPECT_EQ(robot.sends, 8);
  EXPECT_EQ(robot.stopped_after_sends, 8);
}

TEST(ServoLoop, AFinishedControllerEndsTheStageBeforeTheNextFrameAndTheCycleCounterGoesOn) {
  ProbeRobot robot;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  ScriptedController ctl;
  ctl.finish_after = 12;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(10.0);
  const LoopResult r = loop.run(run);
  EXPECT_TRUE(r.finished);
  EXPECT_EQ(r.cycles, 12);
  EXPECT_EQ(robot.sends, 12);
  EXPECT_EQ(camera.index, 12);  // the 13th cycle's frame was not taken
  EXPECT_EQ(loop.cycle(), 12);
  // A second stage continues the clock: its time budget counts from its own start.
  ScriptedController next;
  run.controller = &next;
  run.stop = budget(0.05);
  const LoopResult r2 = loop.run(run);
  EXPECT_EQ(r2.status, RunStatus::MaxIterations);
  EXPECT_EQ(r2.cycles, 5);
  EXPECT_EQ(loop.cycle(), 17);
}

TEST(ServoLoop, AnEndedCameraAndAnInterruptStopTheRobotAndSaySo) {
  ProbeRobot robot;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  ScriptedController ctl;
  std::atomic<bool> flag{true};
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(10.0);
  run.interrupt = &flag;
  LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::Interrupted);
  EXPECT_EQ(robot.sends, 0);
  EXPECT_EQ(robot.stops, 1);
  flag = false;
  camera.ended = true;
  r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::Failed);
  EXPECT_NE(r.message.find("no more frames"), std::string::npos) << r.message;
  EXPECT_EQ(robot.stops, 2);
}

/// A camera that never has a frame (NoFrame at every cycle) or whose frames carry `points` points.
class ShortCamera final : public CameraSource {
 public:
  std::string_view name() const override { return "short"; }
  FrameStatus grab(const FrameRequest& r, Frame& f) override {
    if (points < 0) return FrameStatus::None;
    f.has_features = true;
    f.features.resize(points, 0);
    f.capture_time_s = r.time_s;
    f.index = index++;
    return FrameStatus::New;
  }
  int points = -1;
  long index = 0;
};

TEST(ServoLoop, AnExtractorMeasuringAnotherPointCountThanItDeclaresEndsFailedNamingBothCounts) {
  // Issue 25 P7: a camera of 3 points through a 4-point pass-through extractor.
  ProbeRobot robot;
  ShortCamera camera;
  camera.points = 3;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  ScriptedController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(1.0);
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::Failed);
  EXPECT_EQ(r.last_step, StepStatus::InvalidInput);
  EXPECT_EQ(ctl.updates, 0) << "the law never sees measurements of the wrong size";
  EXPECT_EQ(robot.sends, 0);
  EXPECT_EQ(robot.stops, 1);
  EXPECT_NE(r.message.find("extractor 'pass_through' measured 3 points and 0 lines in frame 0 of camera 'short', "
                           "but declares 4 points and 0 lines"),
            std::string::npos)
      << r.message;
}

TEST(ServoLoop, AnExtractorWhosePointStatusesAreShorterThanItsPointsEndsFailedBeforeTheLawReadsThem) {
  // The counts agree (4 x 0) but one per-point member is short: a law indexing the statuses by
  // point would read past it.
  struct ShortStatuses final : public FeatureExtractor {
    std::string_view name() const override { return "short_statuses"; }
    int pointCount() const override { return 4; }
    int lineCount() const override { return 0; }
    void extract(const Frame& frame, Measurements& out) override {
      out = frame.features;
      out.point_status.resize(2);
    }
  };
  ProbeRobot robot;
  ShortCamera camera;
  camera.points = 4;
  ShortStatuses ex;
  ServoLoop loop(robot, camera, ex);
  ScriptedController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(1.0);
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::Failed);
  EXPECT_EQ(r.last_step, StepStatus::InvalidInput);
  EXPECT_EQ(ctl.updates, 0);
  EXPECT_EQ(robot.sends, 0);
  EXPECT_EQ(robot.stops, 1);
  EXPECT_NE(r.message.find("its statuses, sigmas or depths have other sizes"), std::string::npos) << r.message;
}

TEST(ServoLoop, ACameraThatNeverDeliversSaysSoWhenTheBudgetRunsOutAndTheDurationIsTheRunsOwn) {
  ProbeRobot robot(0.01);
  ShortCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  ScriptedController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(0.3);
  LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::MaxIterations);
  EXPECT_EQ(r.frames, 0);
  EXPECT_EQ(r.message, "camera 'short' delivered no frame in 30 cycles (0.3 s): grab() never returned New");
  EXPECT_NEAR(r.duration_s, 0.3, 1e-12);
  run.stop = budget(0.2);
  r = loop.run(run);  // the loop's clock goes on across runs; the duration is this run's
  EXPECT_NEAR(r.duration_s, 0.2, 1e-12);
  EXPECT_NEAR(r.time_s, 0.5, 1e-12);
}

TEST(ServoLoop, ARobotThatFallsSilentEndsTheRunWithRobotSilent) {
  ProbeRobot robot;
  robot.silent_after = 20;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  ScriptedController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(10.0);
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::RobotSilent);
  EXPECT_EQ(r.last_step, StepStatus::RobotSilent);
  EXPECT_NE(r.message.find("did not report"), std::string::npos);
  EXPECT_GE(robot.stops, 1);
  EXPECT_EQ(robot.sends, 19);  // the state read at the first run() plus 19 cycles
}

// ------------------------------------------------------------------ misuse (issue 25)

namespace {
/// An extractor that throws at its n-th frame (a user's extractor calling a tracker on a colour
/// image: cv::Exception).
class ThrowingExtractor final : public FeatureExtractor {
 public:
  std::string_view name() const override { return "throwing"; }
  int pointCount() const override { return 4; }
  int lineCount() const override { return 0; }
  void extract(const Frame& f, Measurements& m) override {
    if (++calls > throw_at) throw std::runtime_error("extractor failed");
    m = f.features;
  }
  long calls = 0, throw_at = 3;
};

/// A controller whose command has three values for a six-value kind.
class ShortCommandController final : public Controller {
 public:
  std::string_view name() const override { return "short"; }
  CommandKinds produces() const override { return {CommandKind::CameraTwist}; }
  StepStatus update(const ControlInput&, Command& c) override {
    c.kind = CommandKind::CameraTwist;
    c.value = CommandVector::Constant(3, 0.1);
    return StepStatus::Ok;
  }
  double errorNorm() const override { return 1.0; }
};
}  // namespace

TEST(ServoLoop, AnExceptionFromAPartStopsTheRobotBeforeItLeavesTheLoop) {
  ProbeRobot robot;
  FixedCamera camera;
  ThrowingExtractor ex;
  ServoLoop loop(robot, camera, ex);
  ScriptedController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(10.0);
  EXPECT_THROW(loop.run(run), std::runtime_error);
  EXPECT_EQ(robot.sends, 3);
  EXPECT_EQ(robot.stops, 1);
  EXPECT_EQ(robot.stopped_after_sends, 3);
}

TEST(ServoLoop, AnExceptionFromTheControllerOrTheRobotAlsoStopsTheRobotFirst) {
  struct ThrowingController final : public Controller {
    std::string_view name() const override { return "throws"; }
    CommandKinds produces() const override { return {CommandKind::CameraTwist}; }
    StepStatus update(const ControlInput&, Command& c) override {
      if (++n > 2) throw std::logic_error("law failed");
      c = Command::cameraTwist(Twist::Constant(0.01));
      return StepStatus::Ok;
    }
    double errorNorm() const override { return 1.0; }
    int n = 0;
  };
  ProbeRobot robot;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  ThrowingController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(10.0);
  EXPECT_THROW(loop.run(run), std::logic_error);
  EXPECT_EQ(robot.sends, 2);
  EXPECT_EQ(robot.stops, 1);
}

TEST(ServoLoop, ACommandShorterThanItsKindIsNeverSentAndEndsWithInvalidInputAndAMessage) {
  ProbeRobot robot;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  ShortCommandController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(10.0);
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::Failed);
  EXPECT_EQ(r.last_step, StepStatus::InvalidInput);
  EXPECT_EQ(robot.sends, 0);
  EXPECT_EQ(robot.stops, 1);
  EXPECT_NE(r.message.find("3 values"), std::string::npos) << r.message;
}

TEST(ServoLoop, AStopRuleWithNoToleranceAndNoBudgetIsRefusedAtSetup) {
  ProbeRobot robot;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  ScriptedController ctl;
  std::atomic<bool> flag{false};
  // (a safety net so that today's loop, which runs for ever, ends the test)
  struct Interrupter final : public LoopObserver {
    std::atomic<bool>* flag;
    long n = 0;
    void onCycle(const CycleInfo&) override {
      if (++n > 1000) *flag = true;
    }
  } obs;
  obs.flag = &flag;
  LoopRun run;
  run.controller = &ctl;
  run.stop = StopRule{};
  run.observer = &obs;
  run.interrupt = &flag;
  try {
    loop.run(run);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("max_time_s"), std::string::npos) << e.what();
  }
  EXPECT_EQ(robot.sends, 0);
}

TEST(ServoLoop, ALawForAnotherPointCountThanTheExtractorsIsRefusedAtSetup) {
  ProbeRobot robot;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  PointIbvsController three(PointIbvsSettings{}, 3);
  Eigen::Matrix2Xd xy = Eigen::Matrix2Xd::Zero(2, 3);
  xy << -0.1, 0.1, 0.1, -0.1, -0.1, 0.1;
  three.setDesired(xy, Eigen::VectorXd::Constant(3, 0.6));
  LoopRun run;
  run.controller = &three;
  run.stop = budget(1.0);
  try {
    loop.run(run);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("3 points"), std::string::npos) << what;
    EXPECT_NE(what.find("4"), std::string::npos) << what;
  }
  EXPECT_EQ(robot.sends, 0);
}

TEST(ServoLoop, AControllersInvalidInputEndsTheRunWithAMessageNamingTheController) {
  ProbeRobot robot;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  PointIbvsController ibvs(PointIbvsSettings{}, 4);  // no setDesired()
  LoopRun run;
  run.controller = &ibvs;
  run.stop = budget(1.0);
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.last_step, StepStatus::InvalidInput);
  EXPECT_EQ(robot.sends, 0);
  EXPECT_NE(r.message.find("point_ibvs"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("invalid_input"), std::string::npos) << r.message;
}

TEST(ServoLoop, PointIbvsWithMeasuredDepthsFromACameraWithoutDepthEndsWithAMessageSayingSo) {
  ProbeRobot robot;
  FixedCamera camera;
  struct NoDepth final : public FeatureExtractor {
    std::string_view name() const override { return "no_depth"; }
    int pointCount() const override { return 4; }
    int lineCount() const override { return 0; }
    void extract(const Frame& f, Measurements& m) override {
      m = f.features;
      m.depth_m.setConstant(kNaN);  // a real camera measures no depth
    }
  } ex;
  ServoLoop loop(robot, camera, ex);
  PointIbvsController ibvs(PointIbvsSettings{}, 4);  // DepthSource::Measured
  Eigen::Matrix2Xd xy(2, 4);
  xy << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1;
  ibvs.setDesired(xy, Eigen::VectorXd::Constant(4, 0.6));
  LoopRun run;
  run.controller = &ibvs;
  run.stop = budget(1.0);
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.last_step, StepStatus::NotFinite);
  EXPECT_EQ(robot.sends, 0);
  EXPECT_NE(r.message.find("depth"), std::string::npos) << r.message;
}

TEST(ServoLoop, MaxIterationsNGivesNPlusOneControllerUpdatesAsDocumented) {
  ProbeRobot robot;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  ScriptedController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop.max_iterations = 10;
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::MaxIterations);
  EXPECT_EQ(ctl.updates, 11);  // frames 0..10 of the run (stop_rule.hpp)
  EXPECT_EQ(robot.sends, 10);  // the last update's command is not sent: the run stops there
}

// ------------------------------------------------------------------ wall clock

namespace {
/// A threaded camera that sees the fixed view (capture on its own thread).
std::unique_ptr<ThreadedCamera> fixedThreadedCamera(double fps, std::atomic<bool>* freeze = nullptr) {
  auto fixed = std::make_shared<FixedCamera>();
  return std::make_unique<ThreadedCamera>(
      [fixed, freeze](Frame& f) {
        if (freeze && freeze->load()) return false;
        fixed->grab(FrameRequest{}, f);
        return true;
      },
      fps);
}
}  // namespace

TEST(ServoLoopWallClock, KeepsTheRateUsesFramesWhenTheyArriveAndReportsTheTiming) {
  ProbeRobot robot(0.002);  // 500 Hz
  auto camera = fixedThreadedCamera(100.0);
  camera->start();
  PassThroughExtractor ex(4, 0);
  LoopSettings ls;
  ls.timing = LoopTiming::WallClock;
  ls.max_image_age_s = 0.2;
  ls.max_deadline_misses = 1000;  // a loaded CI machine must not end this run
  ServoLoop loop(robot, *camera, ex, ls);
  ScriptedController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(0.5);
  const auto t0 = std::chrono::steady_clock::now();
  const LoopResult r = loop.run(run);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  camera->stop();
  EXPECT_EQ(r.status, RunStatus::MaxIterations);
  EXPECT_EQ(r.cycles, 250);
  EXPECT_GT(wall, 0.45);  // the budget is wall time: 250 cycles of 2 ms
  EXPECT_LT(wall, 1.5);
  // About one frame per camera period of the run's wall time (100 Hz: 50 in 0.5 s; more when a
  // loaded machine stretches the run), each used once; their age below a camera period and a cycle.
  EXPECT_GT(r.frames, 25);
  EXPECT_LT(static_cast<double>(r.frames), wall * 100.0 * 1.2 + 5.0) << "in " << wall << " s of wall time";
  EXPECT_EQ(r.timing.image_age.count, static_cast<std::uint64_t>(r.frames));
  EXPECT_LT(r.timing.image_age.p50_s, 0.012);
  EXPECT_GT(r.timing.compute.count, 200u);
  EXPECT_LE(r.timing.compute.p50_s, r.timing.compute.max_s);
  EXPECT_GE(r.timing.latency.p50_s, r.timing.image_age.p50_s * 0.5);
  EXPECT_EQ(ctl.with_frames, r.frames);
}

TEST(ServoLoopWallClock, AStaleImageGivesAZeroCommandTheRobotsStopAndStaleImage) {
  ProbeRobot robot(0.002);
  std::atomic<bool> freeze{false};
  auto camera = fixedThreadedCamera(100.0, &freeze);
  camera->start();
  PassThroughExtractor ex(4, 0);
  LoopSettings ls;
  ls.timing = LoopTiming::WallClock;
  ls.max_image_age_s = 0.05;
  ls.max_deadline_misses = 1000;
  ServoLoop loop(robot, *camera, ex, ls);
  ScriptedController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(5.0);
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    freeze = true;  // the camera stops delivering
  });
  const LoopResult r = loop.run(run);
  t.join();
  camera->stop();
  EXPECT_EQ(r.status, RunStatus::StaleImage);
  EXPECT_EQ(r.last_step, StepStatus::StaleImage);
  EXPECT_NE(r.message.find("old"), std::string::npos) << r.message;
  EXPECT_EQ(robot.stopped_after_sends, robot.sends);  // stopped, nothing sent afterwards
}

TEST(ServoLoopWallClock, NoImageAtAllIsStaleAfterTheMaximumAge) {
  ProbeRobot robot(0.002);
  std::atomic<bool> freeze{true};
  auto camera = fixedThreadedCamera(100.0, &freeze);
  camera->start();
  PassThroughExtractor ex(4, 0);
  LoopSettings ls;
  ls.timing = LoopTiming::WallClock;
  ls.max_image_age_s = 0.03;
  ls.max_deadline_misses = 1000;
  ServoLoop loop(robot, *camera, ex, ls);
  ScriptedController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(5.0);
  const LoopResult r = loop.run(run);
  camera->stop();
  EXPECT_EQ(r.status, RunStatus::StaleImage);
  EXPECT_NE(r.message.find("no image"), std::string::npos) << r.message;
  EXPECT_GT(r.timing.failed_frames, 0);
}

TEST(ServoLoopWallClock, ControllerSlowerThanThePeriodEndsWithDeadlineMissed) {
  ProbeRobot robot(0.001);
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  LoopSettings ls;
  ls.timing = LoopTiming::WallClock;
  ls.max_image_age_s = 0.0;
  ls.max_deadline_misses = 3;
  ServoLoop loop(robot, camera, ex, ls);
  ScriptedController ctl;
  ctl.sleep_s = 0.004;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(5.0);
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::DeadlineMissed);
  EXPECT_EQ(r.cycles, 4);  // the 4th consecutive late cycle ends it
  EXPECT_GE(r.timing.deadline_misses, 4);
  EXPECT_EQ(robot.stopped_after_sends, robot.sends);
  EXPECT_NE(r.message.find("deadline"), std::string::npos) << r.message;
}

TEST(ServoLoopWallClock, RealtimeSchedulingIsTriedAndItsOutcomeReported) {
  ProbeRobot robot(0.002);
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  LoopSettings ls;
  ls.timing = LoopTiming::WallClock;
  ls.max_image_age_s = 0.0;
  ls.max_deadline_misses = 1000;
  ls.realtime = true;
  ls.realtime_priority = 10;
  ServoLoop loop(robot, camera, ex, ls);
  ScriptedController ctl;
  LoopRun run;
  run.controller = &ctl;
  run.stop = budget(0.02);
  const LoopResult r = loop.run(run);
  EXPECT_EQ(r.status, RunStatus::MaxIterations);
  // Either it worked or it says why not; both are fine here (root in CI, a user elsewhere).
  EXPECT_TRUE(r.realtime.find("SCHED_FIFO 10") == 0) << r.realtime;
  EXPECT_TRUE(r.realtime.find("refused") != std::string::npos || r.realtime.find("memory locked") != std::string::npos)
      << r.realtime;
  // Back to normal scheduling for the other tests of this process.
  sched_param sp{};
  sp.sched_priority = 0;
  sched_setscheduler(0, SCHED_OTHER, &sp);
  munlockall();
}

TEST(ServoLoopWallClock, BadLoopSettingsAreRefusedNamingTheField) {
  ProbeRobot robot;
  FixedCamera camera;
  PassThroughExtractor ex(4, 0);
  LoopSettings ls;
  ls.realtime_priority = 0;
  try {
    ServoLoop loop(robot, camera, ex, ls);
    FAIL() << "accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("realtime_priority"), std::string::npos) << e.what();
  }
  ls = LoopSettings{};
  ls.max_image_age_s = -1.0;
  EXPECT_THROW(ServoLoop(robot, camera, ex, ls), InvalidArgument);
}

TEST(HoldStill, RefusesASizeItsCommandKindCannotHold) {
  EXPECT_THROW(vservo::HoldStill(vservo::CommandKind::JointVelocity, 9), vservo::InvalidArgument);
  EXPECT_THROW(vservo::HoldStill(vservo::CommandKind::JointVelocity, 0), vservo::InvalidArgument);
  EXPECT_THROW(vservo::HoldStill(vservo::CommandKind::CameraTwist, 4), vservo::InvalidArgument);
  vservo::HoldStill ok(vservo::CommandKind::JointVelocity, vservo::kMaxCommandSize);
  vservo::Command c;
  EXPECT_EQ(ok.update({}, c), vservo::StepStatus::Ok);
  EXPECT_EQ(c.value.size(), vservo::kMaxCommandSize);
}
