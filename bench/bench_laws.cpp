// Step timings of issue 24's laws (docs/tasks.md): the stacked task on 4 points beside the point
// IBVS fast path on the same state (target: the task within 1.5 x), the task on 4 lines and on
// a mix, PBVS with both errors (target: at most 1 us) and 2 1/2 D. Each step includes writing the
// current features (TaskFeatures setters, or the pose for PBVS / 2 1/2 D).
//
// Run: build/bench/bench_laws --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "bench_tasks.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/control/pbvs.hpp"
#include "vservo/control/task.hpp"
#include "vservo/control/two_half_d.hpp"
#include "vservo/features/line.hpp"
#include "vservo/geometry/homography.hpp"
#include "vservo/geometry/se3.hpp"

using namespace vservo;
using namespace vservo::bench;

namespace {

void BM_PointIbvs_4Points(benchmark::State& state) {
  const SquareTask t = SquareTask::make(4);
  PointIbvsSettings s;
  s.lambda = t.lambda;
  PointIbvs ibvs(s, 4);
  ibvs.setDesired(t.s_star, t.Z_star);
  Twist v;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ibvs.step(t.s, t.Z, v));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_PointIbvs_4Points);

void BM_Task_4Points(benchmark::State& state) {
  const SquareTask t = SquareTask::make(4);
  TaskSettings ts;
  ts.features.assign(4, TaskFeatureKind::Point);
  ts.gain = AdaptiveGain::constant(t.lambda);
  Task task(ts);
  TaskFeatures d = task.makeFeatures(), c = task.makeFeatures();
  for (int i = 0; i < 4; ++i) d.setPoint(i, t.s_star(0, i), t.s_star(1, i), t.Z_star(i));
  task.setDesired(d);
  Twist v;
  for (auto _ : state) {
    for (int i = 0; i < 4; ++i) c.setPoint(i, t.s(0, i), t.s(1, i), t.Z(i));
    benchmark::DoNotOptimize(task.step(c, v));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Task_4Points);

void BM_Task_4Points_Adaptive(benchmark::State& state) {
  const SquareTask t = SquareTask::make(4);
  TaskSettings ts;
  ts.features.assign(4, TaskFeatureKind::Point);
  ts.gain = AdaptiveGain::adaptive(4.0, 0.4, 30.0);
  Task task(ts);
  TaskFeatures d = task.makeFeatures(), c = task.makeFeatures();
  for (int i = 0; i < 4; ++i) d.setPoint(i, t.s_star(0, i), t.s_star(1, i), t.Z_star(i));
  task.setDesired(d);
  Twist v;
  for (auto _ : state) {
    for (int i = 0; i < 4; ++i) c.setPoint(i, t.s(0, i), t.s(1, i), t.Z(i));
    benchmark::DoNotOptimize(task.step(c, v));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Task_4Points_Adaptive);

// The square's 4 sides as lines: the plane z = 0 and x = +-0.1 or y = +-0.1 (object frame).
void linesAt(const Pose& cMo, LineFeature* out) {
  const Vector4d z0(0, 0, 1, 0);
  const Vector4d side[4] = {Vector4d(1, 0, 0, 0.1), Vector4d(0, 1, 0, 0.1), Vector4d(1, 0, 0, -0.1),
                            Vector4d(0, 1, 0, -0.1)};
  for (int i = 0; i < 4; ++i) projectLine(transformPlane(cMo, z0), transformPlane(cMo, side[i]), out[i]);
}

void BM_Task_4Lines(benchmark::State& state) {
  const SquareTask t = SquareTask::make(4);
  TaskSettings ts;
  ts.features.assign(4, TaskFeatureKind::Line);
  Task task(ts);
  TaskFeatures d = task.makeFeatures(), c = task.makeFeatures();
  LineFeature ld[4], lc[4];
  linesAt(t.cdMo, ld);
  linesAt(t.cMo, lc);
  for (int i = 0; i < 4; ++i) d.setLine(i, ld[i]);
  task.setDesired(d);
  Twist v;
  for (auto _ : state) {
    for (int i = 0; i < 4; ++i) c.setLine(i, lc[i]);
    benchmark::DoNotOptimize(task.step(c, v));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Task_4Lines);

void pbvs(benchmark::State& state, PbvsError err) {
  const SquareTask t = SquareTask::make(4);
  PbvsSettings s;
  s.error = err;
  Pbvs law(s);
  law.setDesired(t.cdMo);
  Twist v;
  for (auto _ : state) {
    benchmark::DoNotOptimize(law.step(t.cMo, v));
    benchmark::ClobberMemory();
  }
}
void BM_Pbvs_CdMc(benchmark::State& s) { pbvs(s, PbvsError::CdMc); }
void BM_Pbvs_CMo(benchmark::State& s) { pbvs(s, PbvsError::CMo); }
BENCHMARK(BM_Pbvs_CdMc);
BENCHMARK(BM_Pbvs_CMo);

void BM_TwoHalfD(benchmark::State& state) {
  const SquareTask t = SquareTask::make(4);
  TwoHalfD law({});
  const Vector3d oP = t.oP.col(0);
  const Vector3d Pd = t.cdMo * oP;
  law.setDesired(Pd.head<2>() / Pd.z(), Pd.z());
  Twist v;
  for (auto _ : state) {
    benchmark::DoNotOptimize(law.stepFromPose(t.cMo, t.cdMo, oP, v));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_TwoHalfD);

// The homography of the 4 points (DLT) and 2 1/2 D from it.
void BM_TwoHalfD_FromHomography(benchmark::State& state) {
  const SquareTask t = SquareTask::make(4);
  TwoHalfD law({});
  law.setDesired(t.s_star.col(0), t.Z_star(0));
  HomographyEstimator est(4);
  Matrix3d H;
  Twist v;
  for (auto _ : state) {
    est.estimate(t.s_star, t.s, H);
    benchmark::DoNotOptimize(law.stepFromHomography(H, Vector3d::UnitZ(), t.s.col(0), v));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_TwoHalfD_FromHomography);

}  // namespace

BENCHMARK_MAIN();
