// Google Benchmark: the trajectory-planning core (six features, the exact stage objective, the
// IPOPT planner on a Test-1-like task with and without a trajectory constraint) and the AIBVS
// acceleration step.
#include <benchmark/benchmark.h>

#include "vservo/control/aibvs.hpp"
#include "vservo/features/six_features.hpp"
#include "vservo/vision/pnp.hpp"
#include "vservo/planning/planner.hpp"

using namespace vservo;

namespace {
CameraIntrinsics paperCamera() { return {440.0, 440.0, 120.0, 187.0, 320, 240}; }

// Test-1-like task: initial pose from a PnP of Table II's Test 1 initial image (square of side
// 3.75 cm), desired pose parallel to the target at 0.4 m, centred like Table II's desired image.
PlanningProblem test1Like() {
  const double h = 0.0375 / 2;
  Eigen::Matrix3Xd oP(3, 4);
  oP << -h, h, h, -h, -h, -h, h, h, 0, 0, 0, 0;
  Eigen::Matrix2Xd uv(2, 4);
  uv << 248, 283, 262, 227, 163, 185, 219, 195;
  const Pose cMo = solvePnp(paperCamera(), oP, uv).value().cMo;
  Pose cdMo = Pose::Identity();
  cdMo.translation() << (158.5 - 120.0) / 440.0 * 0.4, (117.75 - 187.0) / 440.0 * 0.4, 0.4;
  PlanningProblem p;
  for (int i = 0; i < 4; ++i) {
    p.c0P.col(i) = cMo * Vector3d(oP.col(i));
    const Vector3d q = cdMo * Vector3d(oP.col(i));
    p.s_star.col(i) << q.x() / q.z(), q.y() / q.z();
  }
  p.bMc0.translation() << 0.4, 0.0, 0.5;
  return p;
}

class Sphere : public TrajectoryConstraint {
 public:
  Sphere(const Vector3d& c, double r) : c_(c), r_(r) {}
  int size() const override { return 1; }
  std::string name(int) const override { return "workspace_radius"; }
  void bounds(Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> up) const override {
    lo(0) = 0.0;
    up(0) = r_;
  }
  bool evaluate(const Pose& bMc, Eigen::Ref<Eigen::VectorXd> g) override {
    g(0) = (bMc.translation() - c_).norm();
    return true;
  }

 private:
  Vector3d c_;
  double r_;
};

PlannerSettings settings() {
  PlannerSettings s;
  s.camera = paperCamera();
  return s;
}
}  // namespace

static void BM_SixFeatureInteraction(benchmark::State& state) {
  const PlanningProblem p = test1Like();
  const Points4 s = projectPoints(p.c0P);
  const Vector4d Z = p.c0P.row(2).transpose();
  Matrix6d A;
  for (auto _ : state) {
    sixFeatureInteraction(s, Z, A);
    benchmark::DoNotOptimize(A.data());
  }
}
BENCHMARK(BM_SixFeatureInteraction);

static void BM_ExactStageObjectiveWithGradient(benchmark::State& state) {
  const PlanningProblem p = test1Like();
  const Vector6d sn_star = sixFeatures(p.s_star);
  const Twist v = (Twist() << 0.004, -0.012, -0.001, -0.03, 0.008, 0.09).finished();
  Vector6d g;
  for (auto _ : state) {
    double f = exactStageObjective(p.c0P, sn_star, Vector6d::Ones(), v, 6.366, &g);
    benchmark::DoNotOptimize(f);
    benchmark::DoNotOptimize(g.data());
  }
}
BENCHMARK(BM_ExactStageObjectiveWithGradient);

static void BM_PlanTest1Like(benchmark::State& state) {
  const PlanMode mode = state.range(0) == 0 ? PlanMode::Decoupled : PlanMode::Coupled;
  PlanningProblem p = test1Like();
  Sphere sphere(p.bMc0.translation(), 0.5);  // inactive: exercises the constraint Jacobian
  if (state.range(1) == 1) p.constraints = {&sphere};
  const TrajectoryPlanner planner(settings());
  int iterations = 0;
  for (auto _ : state) {
    const PlanResult r = planner.plan(p, mode);
    iterations = 0;
    for (const StageReport& s : r.stages) iterations += s.iterations;
    if (r.status != PlanStatus::Reached) state.SkipWithError("not reached");
    benchmark::DoNotOptimize(r.max_pixel_error);
  }
  state.counters["ipopt_iterations"] = iterations;
  state.SetLabel(std::string(mode == PlanMode::Decoupled ? "decoupled" : "coupled") +
                 (state.range(1) ? ", 1 sphere constraint x 40 samples" : ", no constraints"));
}
BENCHMARK(BM_PlanTest1Like)->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1})
    ->Unit(benchmark::kMillisecond);

static void BM_AibvsStep(benchmark::State& state) {
  PointAibvs ctl(AibvsSettings{}, 4);
  Eigen::Matrix2Xd star(2, 4), xy(2, 4);
  star << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1;
  xy = 1.2 * star;
  xy.row(0).array() += 0.02;
  ctl.setDesired(star);
  const Eigen::VectorXd Z = Eigen::VectorXd::Constant(4, 0.8);
  const Twist V = (Twist() << 0.01, -0.02, 0.03, 0.04, -0.05, 0.06).finished();
  Twist A;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ctl.step(xy, Z, V, A));
    benchmark::DoNotOptimize(A.data());
  }
}
BENCHMARK(BM_AibvsStep);

BENCHMARK_MAIN();
