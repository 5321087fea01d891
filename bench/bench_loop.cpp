// The servo loop's own cost and its wall-clock behaviour (docs/performance.md, "The servo loop").
//
//   BM_LoopOverhead*        simulated time, parts that do nothing: what one cycle of
//                           loop/servo_loop.hpp costs by itself (state read, camera poll, stop
//                           rule, observer, send), without and with a frame of 4 points per cycle.
//   BM_WallClockI4rImages   the I4R paper task (scenarios/i4r_paper_images.yaml) on the wall clock:
//                           the loop at 1 kHz commands the kinematic I4R; a simulated camera thread
//                           renders the rods at 100 Hz from the robot's published state, a second
//                           thread tracks the 16 rod edges (ThreadedCamera's pipeline), the
//                           leg-edge controller runs in the loop. 3 s per run.
//   BM_WallClockArmCorners  classic IBVS on the arm (scenarios/arm_ibvs_test1_images.yaml): the
//                           loop at 1 kHz, the target rendered at 30 Hz, its 4 corners tracked.
// Counters: image-to-command latency (capture to the return of the send() that used the frame)
// and compute time per cycle, p50 / p99 in milliseconds, deadline misses, frames used and dropped.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <mutex>

#include "vservo/control/leg_edge_controller.hpp"
#include "vservo/control/point_controllers.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/loop/servo_loop.hpp"
#include "vservo/simulation/i4r_robot.hpp"
#include "vservo/simulation/rod_cameras.hpp"
#include "vservo/simulation/target_camera.hpp"
#include "vservo/vision/corner_extractor.hpp"
#include "vservo/vision/opencv_image.hpp"
#include "vservo/vision/rod_edge_extractor.hpp"
#include "vservo/vision/threaded_camera.hpp"

using namespace vservo;

namespace {

std::filesystem::path scenario(const char* name) { return std::filesystem::path(VSERVO_SOURCE_DIR) / "scenarios" / name; }

class NullRobot final : public Robot {
 public:
  std::string_view name() const override { return "null"; }
  CommandKinds accepts() const override { return {CommandKind::CameraTwist}; }
  double period_s() const override { return 1e-3; }
  StepStatus send(const Command& c) override {
    benchmark::DoNotOptimize(c.value.data());
    return StepStatus::Ok;
  }
  StepStatus state(RobotState& s) override {
    s.has_camera_pose = true;
    return StepStatus::Ok;
  }
  void stop() override {}
};

class NullCamera final : public CameraSource {
 public:
  explicit NullCamera(bool frames) : frames_(frames) {
    frame_.has_features = true;
    frame_.features.resize(4, 0);
    for (auto& s : frame_.features.point_status) s = FeatureStatus::Ok;
    frame_.features.uv.setConstant(100.0);
    frame_.features.xy.setConstant(0.1);
  }
  std::string_view name() const override { return "null"; }
  FrameStatus grab(const FrameRequest& r, Frame& f) override {
    if (!frames_) return FrameStatus::None;
    f.features = frame_.features;
    f.has_features = true;
    f.capture_time_s = r.time_s;
    return FrameStatus::New;
  }

 private:
  bool frames_;
  Frame frame_;
};

void loopOverhead(benchmark::State& state, bool frames) {
  NullRobot robot;
  NullCamera camera(frames);
  PassThroughExtractor ex(4, 0);
  ServoLoop loop(robot, camera, ex);
  HoldStill hold;
  LoopRun run;
  run.controller = &hold;
  const long cycles = 100000;
  run.stop.max_time_s = static_cast<double>(cycles) * 1e-3;
  for (auto _ : state) benchmark::DoNotOptimize(loop.run(run).cycles);
  state.SetItemsProcessed(state.iterations() * cycles);
  // items_per_second: cycles per second (ns per cycle = 1e9 / items_per_second)
}

void BM_LoopOverheadNoFrames(benchmark::State& state) { loopOverhead(state, false); }
void BM_LoopOverheadFourPointFramePerCycle(benchmark::State& state) { loopOverhead(state, true); }

void report(benchmark::State& state, const LoopResult& r, const ThreadedCamera& cam) {
  state.counters["latency_p50_ms"] = r.timing.latency.p50_s * 1e3;
  state.counters["latency_p99_ms"] = r.timing.latency.p99_s * 1e3;
  state.counters["latency_max_ms"] = r.timing.latency.max_s * 1e3;
  state.counters["image_age_p50_ms"] = r.timing.image_age.p50_s * 1e3;
  state.counters["compute_p50_us"] = r.timing.compute.p50_s * 1e6;
  state.counters["compute_p99_us"] = r.timing.compute.p99_s * 1e6;
  state.counters["jitter_p99_us"] = r.timing.jitter.p99_s * 1e6;
  state.counters["deadline_misses"] = static_cast<double>(r.timing.deadline_misses);
  state.counters["cycles"] = static_cast<double>(r.cycles);
  state.counters["frames_used"] = static_cast<double>(r.frames);
  state.counters["frames_dropped"] = static_cast<double>(cam.dropped());
  state.SetLabel(std::string(toString(r.status)));
}

LoopSettings wallClock() {
  LoopSettings ls;
  ls.timing = LoopTiming::WallClock;
  ls.max_image_age_s = 0.5;
  ls.max_deadline_misses = 1000000;  // measured, not enforced, in this benchmark
  return ls;
}

/// Publishes a robot's state for the camera thread.
template <class State>
struct Published {
  std::mutex m;
  State s;
  void set(const State& v) {
    std::lock_guard<std::mutex> l(m);
    s = v;
  }
  State get() {
    std::lock_guard<std::mutex> l(m);
    return s;
  }
};

void BM_WallClockI4rImages100Hz(benchmark::State& state) {
  const Scenario sc = loadScenario(scenario("i4r_paper_images.yaml"));
  const I4rTask& task = std::get<I4rTask>(sc.task);
  const LegEdgeModel model = task.calibration_error.apply(task.robot, task.camera, task.cMb);
  const int rods = task.controller.rods == RodsUsed::Both ? 2 : 1;
  for (auto _ : state) {
    KinematicI4r robot(task.robot, task.start, task.joint_rate_hz);
    RodCameraSettings cs;
    cs.camera = task.camera;
    cs.cMb = task.cMb;
    LegEdgeController ctl(model, task.controller, task.max_joint_speed, task.speed_limit);
    {  // the desired edges from an image at the goal
      JointVector4 q_goal;
      inverseKinematics(task.robot, task.goal, q_goal);
      RenderedRodCamera teach_camera(cs, task.render.atResolutionOf(cs.camera), robot);
      RodEdgeExtractor teach(model, task.extraction, rods);
      Frame f;
      Measurements desired(0, 16);
      teach_camera.renderAt(q_goal, task.goal, 0.0, f);
      teach.initialiseAt(task.goal);
      teach.extract(f, desired);
      ctl.setDesired(desired);
    }
    struct I4rState {
      JointVector4 q;
      I4rPose pose;
    };
    Published<I4rState> pub;
    pub.set({robot.q(), robot.pose()});
    RenderedRodCamera render(cs, task.render.atResolutionOf(cs.camera), robot);
    RodEdgeExtractor tracker(model, task.extraction, rods);
    tracker.initialiseAt(task.start);
    ThreadedCamera camera(
        [&](Frame& f) {
          const I4rState s = pub.get();
          render.renderAt(s.q, s.pose, 0.0, f);
          return true;
        },
        100.0, 0.0, "i4r_camera", &tracker);
    PassThroughExtractor pass(0, 16);
    ServoLoop loop(robot, camera, pass, wallClock());
    struct Publisher : LoopObserver {
      Published<I4rState>* p;
      KinematicI4r* r;
      void onRobotStep(const CycleInfo&) override { p->set({r->q(), r->pose()}); }
    } publisher;
    publisher.p = &pub;
    publisher.r = &robot;
    LoopRun run;
    run.controller = &ctl;
    run.stop.max_time_s = 3.0;
    run.observer = &publisher;
    camera.start();
    const LoopResult r = loop.run(run);
    camera.stop();
    report(state, r, camera);
  }
}

void BM_WallClockArmCorners30Hz(benchmark::State& state) {
  const Scenario sc = loadScenario(scenario("arm_ibvs_test1_images.yaml"));
  const ArmIbvsTask& task = std::get<ArmIbvsTask>(sc.task);
  const ArmSetup& setup = task.setup;
  for (auto _ : state) {
    const SerialArm arm(setup.arm);
    EyeInHandArm sim(arm, setup.eMc, setup.q0, setup.sim);
    sim.setWorkspace(setup.workspace);
    const Points3x4 bP = setup.target.pointsInBase();
    Published<Pose> pub;
    pub.set(sim.bMc());
    RenderedTargetCamera render(setup.camera, setup.target, setup.render.atResolutionOf(setup.camera), setup.sim.camera_fps,
                                setup.sim.joint_rate_hz, [&] { return pub.get(); });
    // The desired pixels from an image at the desired pose, as the experiment does.
    Points4 uv_star;
    {
      Frame f;
      render.renderAt(setup.bMcd(), 0.0, f);
      CornerTracker teach(setup.corners);
      std::array<Vector2d, 4> guess;
      const PointObservation od = observePoints(setup.camera, setup.bMcd(), bP);
      for (int i = 0; i < 4; ++i) guess[i] = od.uv.col(i);
      const CornerMeasurement& m = teach.initialise(toMat(f.image), guess);
      for (int i = 0; i < 4; ++i) uv_star.col(i) = m.uv[i];
    }
    const CameraIntrinsics model = setup.modelCamera();
    Eigen::Matrix2Xd xy_star(2, 4);
    for (int i = 0; i < 4; ++i) xy_star.col(i) = model.toNormalized(uv_star.col(i));
    const PointObservation od = observePoints(setup.camera, setup.bMcd(), bP);
    PointIbvsController ibvs(task.controller, 4, {}, task.saturation);
    ibvs.setDesired(xy_star, Eigen::VectorXd(od.Z));
    CornerExtractor corners(setup.corners, model);
    corners.reinitialise(observePoints(setup.camera, setup.bMc0(), bP).uv);
    ThreadedCamera camera(
        [&](Frame& f) {
          render.renderAt(pub.get(), 0.0, f);
          return true;
        },
        setup.sim.camera_fps, 0.0, "arm_camera", &corners);
    PassThroughExtractor pass(4, 0);
    ServoLoop loop(sim, camera, pass, wallClock());
    struct Publisher : LoopObserver {
      Published<Pose>* p;
      EyeInHandArm* s;
      void onRobotStep(const CycleInfo&) override { p->set(s->bMc()); }
    } publisher;
    publisher.p = &pub;
    publisher.s = &sim;
    LoopRun run;
    run.controller = &ibvs;
    run.stop.pixel_error_px = 0.5;
    run.stop.max_time_s = 3.0;
    run.desired_uv = uv_star;
    run.observer = &publisher;
    camera.start();
    const LoopResult r = loop.run(run);
    camera.stop();
    report(state, r, camera);
  }
}

}  // namespace

BENCHMARK(BM_LoopOverheadNoFrames)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoopOverheadFourPointFramePerCycle)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WallClockI4rImages100Hz)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_WallClockArmCorners30Hz)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();
BENCHMARK_MAIN();
