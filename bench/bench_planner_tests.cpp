// The planner on the four rebuilt Table II tests (docs/performance.md, docs/planning.md): both
// stages of the decoupled plan (rotation, then translation) and the coupled 6-DOF plan, with the
// arm's joint-limit and workspace constraints, from the committed scenarios/planning_testN.yaml.
// The problem is the one stage 2 of a run solves, with the true depths at the initial pose.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

#include "vservo/features/six_features.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/planning/arm_constraints.hpp"
#include "vservo/experiments/arm.hpp"

using namespace vservo;

namespace {
void planTest(benchmark::State& state, PlanMode mode) {
  const int n = static_cast<int>(state.range(0));
  const Scenario sc =
      loadScenario(std::string(VSERVO_SOURCE_DIR) + "/scenarios/planning_test" + std::to_string(n) + ".yaml");
  const PlanningArmTask& task = std::get<PlanningArmTask>(sc.task);
  const ArmSetup& setup = task.setup;
  const SerialArm arm(setup.arm);
  const Pose bMc0 = setup.bMc0();
  const PointObservation obs = observePoints(setup.camera, bMc0, setup.target.pointsInBase());
  Points4 s_star;
  const Points4 uv_star = setup.desiredPixels();
  for (int i = 0; i < 4; ++i) s_star.col(i) = setup.camera.toNormalized(uv_star.col(i));
  PlannerSettings ps = task.planner;
  ps.camera = setup.camera;
  const TrajectoryPlanner planner(ps);
  PlanResult last;
  for (auto _ : state) {
    ArmJointLimitConstraint joints(arm, setup.eMc, setup.q0, task.joint_margin_rad);
    WorkspaceConstraint workspace(setup.workspace);
    PlanningProblem problem = PlanningProblem::fromImage(obs.xy, obs.Z, s_star, bMc0);
    problem.constraints = {&joints, &workspace};
    last = planner.plan(problem, mode);
    benchmark::ClobberMemory();  // (DoNotOptimize on a double corrupts it with GCC 12 and benchmark 1.7)
  }
  state.counters["predicted_px"] = benchmark::Counter(last.max_pixel_error);
  int it = 0;
  for (const StageReport& s : last.stages) it += s.iterations;
  state.counters["ipopt_iterations"] = it;
  state.SetLabel(std::string(toString(last.status)));
}
void BM_Planner_Decoupled_BothStages(benchmark::State& s) { planTest(s, PlanMode::Decoupled); }
void BM_Planner_Coupled(benchmark::State& s) { planTest(s, PlanMode::Coupled); }
BENCHMARK(BM_Planner_Decoupled_BothStages)->DenseRange(1, 4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Planner_Coupled)->DenseRange(1, 4)->Unit(benchmark::kMillisecond);
}  // namespace

BENCHMARK_MAIN();
