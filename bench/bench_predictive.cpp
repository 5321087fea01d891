// The visual predictive controller's solve (planning/predictive.hpp) against the 33 ms camera
// period (docs/predictive.md): the solves of the closed loop on the four rebuilt Table II tests
// (scenarios/predictive_testN.yaml), as the loop makes them: at every camera frame, from the
// simulated arm's state, warm-started from the plan being played; the arm then plays the plan for
// one frame period (not timed). A run that converges (1 px), stops or reaches 60 s starts again
// from the initial configuration (a cold, multi-start solve). Manual time: each iteration's time
// is its solve's wall time; the counters give its distribution (p50, p99, max), IPOPT iterations
// and the share of solves over the frame period, for the warm-started solves (every frame of a
// run but its first); the cold solves (the first frame of each run, the robot at rest) are
// counted apart (cold_solves, cold_max_ms).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <ctime>
#include <vector>

#include "vservo/experiments/arm.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/planning/predictive.hpp"
#include "vservo/simulation/arm_sim.hpp"

using namespace vservo;

namespace {

/// CPU time of this thread (s): what a solve costs without the other processes of a shared machine.
double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::clamp(std::ceil(p / 100.0 * static_cast<double>(v.size())), 1.0,
                                                        static_cast<double>(v.size())));
  return v[rank - 1];
}

void closedLoopSolves(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Scenario sc =
      loadScenario(std::string(VSERVO_SOURCE_DIR) + "/scenarios/predictive_test" + std::to_string(n) + ".yaml");
  const ArmIbvsTask& task = std::get<ArmIbvsTask>(sc.task);
  const ArmSetup& setup = task.setup;
  PredictiveSettings ps = task.predictive;
  ps.camera = setup.modelCamera();
  PredictiveArmModel model;
  model.arm = setup.arm;
  model.eMc = setup.modelHandEye();
  model.has_workspace = true;
  model.workspace = setup.workspace;
  PredictiveController c(ps, PointDepthSettings{}, &model);
  const Points3x4 bP = setup.target.pointsInBase();
  const Points4 uv_star = observePoints(setup.camera, setup.bMcd(), bP).uv;
  c.setDesired(observePoints(setup.camera, setup.bMcd(), bP).xy);
  const SerialArm arm(setup.arm);
  std::unique_ptr<EyeInHandArm> sim;
  auto restart = [&] {
    sim = std::make_unique<EyeInHandArm>(arm, setup.eMc, setup.q0, setup.sim);
    sim->setWorkspace(setup.workspace);
    c.start(ControlInput{});
  };
  restart();
  const double frame = 1.0 / setup.sim.camera_fps;
  std::vector<double> times, cold_times;  // warm-started solves; cold (multi-start) ones
  std::vector<double> cpu_times;          // the warm solves' thread CPU times
  std::vector<int> iterations;
  long late_or_failed = 0, restarts = 0;
  for (auto _ : state) {
    const PointObservation o = observePoints(setup.camera, sim->bMc(), bP);
    PredictiveState st;
    st.s = o.xy;
    st.Z = o.Z;
    st.q = sim->q();
    st.bMc = sim->bMc();
    st.v_prev = c.plan().twistAt(sim->time() - c.plan().t0_s);
    const bool warm = c.plan().valid;
    const double cpu0 = threadCpuSeconds();
    const PredictiveSolveReport& r = c.solve(st, sim->time());
    if (warm) cpu_times.push_back(threadCpuSeconds() - cpu0);
    state.SetIterationTime(r.wall_time_s);
    (warm ? times : cold_times).push_back(r.wall_time_s);
    if (warm) iterations.push_back(r.iterations);
    if (r.status != PredictiveSolve::Solved) ++late_or_failed;
    // One frame period of the plan on the arm (not timed).
    const double next = sim->time() + frame;
    bool ok = true;
    while (ok && sim->time() < next - 1e-9) ok = sim->stepVelocity(c.plan().twistAt(sim->time() - c.plan().t0_s)) == StepStatus::Ok;
    const Points4 uv = observePoints(setup.camera, sim->bMc(), bP).uv;
    const double err = (uv - uv_star).colwise().norm().maxCoeff();
    if (!ok || err < task.stop.pixel_error_px || sim->time() > task.stop.max_time_s) {
      restart();
      ++restarts;
    }
  }
  state.counters["p50_ms"] = percentile(times, 50.0) * 1e3;
  state.counters["p99_ms"] = percentile(times, 99.0) * 1e3;
  state.counters["p50_cpu_ms"] = percentile(cpu_times, 50.0) * 1e3;
  state.counters["p99_cpu_ms"] = percentile(cpu_times, 99.0) * 1e3;
  state.counters["max_ms"] = percentile(times, 100.0) * 1e3;
  long over = 0;
  for (double t : times) over += t > frame ? 1 : 0;
  state.counters["over_33ms_pct"] = 100.0 * static_cast<double>(over) / static_cast<double>(std::max<std::size_t>(times.size(), 1));
  double it_sum = 0.0;
  for (int i : iterations) it_sum += i;
  state.counters["iterations_mean"] = it_sum / static_cast<double>(std::max<std::size_t>(iterations.size(), 1));
  state.counters["iterations_max"] = iterations.empty() ? 0 : *std::max_element(iterations.begin(), iterations.end());
  state.counters["cold_solves"] = static_cast<double>(cold_times.size());
  state.counters["cold_max_ms"] = percentile(cold_times, 100.0) * 1e3;
  state.counters["unsolved"] = static_cast<double>(late_or_failed);
  state.counters["restarts"] = static_cast<double>(restarts);
}
BENCHMARK(closedLoopSolves)->Name("BM_Predictive_ClosedLoopSolve")->DenseRange(1, 4)->Iterations(600)->UseManualTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
