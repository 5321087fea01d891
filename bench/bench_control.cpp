// Control-step timings (docs/performance.md): classic 4-point IBVS (the control law alone and
// the whole step), its scaling with the number of points, the I4R leg-edge step. When ViSP is
// found at configure time the same binary also times ViSP's vpServo on the same task, in the
// same run, and prints the ratio (bench/visp_compare.hpp).
//
// Run: build/bench/bench_control --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>

#include "vservo/control/ibvs.hpp"
#include "vservo/control/leg_edge_ibvs.hpp"
#include "vservo/control/hexapod_leg_ibvs.hpp"
#include "vservo/simulation/hexapod_robot.hpp"
#include "vservo/features/point.hpp"
#include "vservo/geometry/camera.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/experiments/i4r.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/simulation/rod_cameras.hpp"
#include "bench_tasks.hpp"
#ifdef VSERVO_HAVE_VISP
#include "visp_servo.hpp"
#endif

#include <cstdio>
#include <map>
#include <string>

using namespace vservo;
using namespace vservo::bench;

namespace {

void controlLaw(benchmark::State& state, InverseMethod method) {
  const SquareTask task = SquareTask::make(static_cast<int>(state.range(0)));
  PointIbvsSettings s;
  s.lambda = task.lambda;
  s.interaction = InteractionAt::Current;
  s.inverse.method = method;
  PointIbvs ibvs(s, task.n);
  ibvs.setDesired(task.s_star, task.Z_star);
  Twist v;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ibvs.step(task.s, task.Z, v));
    benchmark::ClobberMemory();
  }
  state.counters["points"] = task.n;
}

void BM_Ibvs_ControlLaw_Svd(benchmark::State& s) { controlLaw(s, InverseMethod::Svd); }
void BM_Ibvs_ControlLaw_NormalEquations(benchmark::State& s) { controlLaw(s, InverseMethod::NormalEquations); }
BENCHMARK(BM_Ibvs_ControlLaw_Svd)->Arg(4)->Arg(8)->Arg(16)->Arg(32)->Arg(64);
BENCHMARK(BM_Ibvs_ControlLaw_NormalEquations)->Arg(4)->Arg(8)->Arg(16)->Arg(32)->Arg(64);

/// The whole step of a simulated loop: project the points at the current camera pose, build the
/// features, control law, integrate the camera over dt.
void wholeStep(benchmark::State& state, InverseMethod method) {
  const SquareTask task = SquareTask::make(static_cast<int>(state.range(0)));
  PointIbvsSettings s;
  s.lambda = task.lambda;
  s.inverse.method = method;
  PointIbvs ibvs(s, task.n);
  ibvs.setDesired(task.s_star, task.Z_star);
  Eigen::Matrix2Xd xy(2, task.n);
  Eigen::VectorXd Z(task.n);
  Twist v;
  Pose oMc0 = task.cMo.inverse();
  Pose oMc = oMc0;
  long k = 0;
  for (auto _ : state) {
    const Pose cMo = oMc.inverse();
    for (int i = 0; i < task.n; ++i) {
      const Projection p = project(task.camera, cMo * Vector3d(task.oP.col(i)));
      xy.col(i) = p.xy;
      Z(i) = p.Z;
    }
    ibvs.step(xy, Z, v);
    oMc = integrateBodyTwist(oMc, v, task.dt);
    if (++k % 500 == 0) oMc = oMc0;  // stay on the task's early, general part
    benchmark::DoNotOptimize(oMc);
  }
}
void BM_Ibvs_WholeStep_Svd(benchmark::State& s) { wholeStep(s, InverseMethod::Svd); }
void BM_Ibvs_WholeStep_NormalEquations(benchmark::State& s) { wholeStep(s, InverseMethod::NormalEquations); }
BENCHMARK(BM_Ibvs_WholeStep_Svd)->Arg(4);
BENCHMARK(BM_Ibvs_WholeStep_NormalEquations)->Arg(4);

/// The I4R leg-edge step: reconstruction from the edges, interaction matrices, control law.
void legEdgeStep(benchmark::State& state, RodsUsed rods, EdgeErrorFrame frame, InverseMethod method) {
  const I4rModel m = I4rModel::defaultGeometry();
  Pose cMb = Pose::Identity();
  cMb.linear() = Vector3d(1, -1, -1).asDiagonal();
  const CameraIntrinsics cam{600, 600, 512, 384, 1024, 768};
  auto measure = [&](const I4rPose& p) {
    JointVector4 q;
    inverseKinematics(m, p, q);
    LegEdgeMeasurement meas;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 2; ++j) {
        const RodImage img = imageRod(m, cam, cMb, i, j, q(i), p);
        for (int e = 0; e < 2; ++e) {
          meas.pixel_lines[LegEdgeMeasurement::index(i, j, e)] = img.p[e];
          meas.valid[LegEdgeMeasurement::index(i, j, e)] = true;
        }
      }
    return meas;
  };
  LegEdgeSettings s;
  s.rods = rods;
  s.error_frame = frame;
  s.inverse.method = method;
  LegEdgeIbvs ctl({m, cam, cMb}, s);
  ctl.setDesired(measure({Vector3d(0.15, 0.05, -1.0), 0.349}));
  const LegEdgeMeasurement now = measure({Vector3d(0.0, 0.0, -0.95), 0.0});
  Vector4d V;
  JointVector4 qd;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ctl.step(now, V, qd));
    benchmark::ClobberMemory();
  }
}
void BM_LegEdge_Step_OneRod(benchmark::State& s) {
  legEdgeStep(s, RodsUsed::One, EdgeErrorFrame::Camera, InverseMethod::Svd);
}
void BM_LegEdge_Step_BothRods(benchmark::State& s) {
  legEdgeStep(s, RodsUsed::Both, EdgeErrorFrame::Camera, InverseMethod::Svd);
}
void BM_LegEdge_Step_BothRods_NormalEquations(benchmark::State& s) {
  legEdgeStep(s, RodsUsed::Both, EdgeErrorFrame::Camera, InverseMethod::NormalEquations);
}
void BM_LegEdge_Step_OneRod_NormalEquations(benchmark::State& s) {
  legEdgeStep(s, RodsUsed::One, EdgeErrorFrame::Camera, InverseMethod::NormalEquations);
}
void BM_LegEdge_Step_OneRod_PixelFrame(benchmark::State& s) {
  legEdgeStep(s, RodsUsed::One, EdgeErrorFrame::Pixel, InverseMethod::Svd);
}
/// The hexapod's leg-observation step: 12 edges read, 6 leg lines rebuilt, the stacked matrix, its
/// exact sigma_min (eigenvalues of N^T N), the pseudo-inverse, q_dot = J tau.
void hexapodStep(benchmark::State& state, HexapodFeature feature, InverseMethod method) {
  const HexapodModel m;
  const CameraIntrinsics cam{500, 500, 512, 384, 1024, 768};
  Pose cMb = Pose::Identity();
  cMb.translation() = Vector3d(0.0, 0.0, 0.1);
  Pose start = m.home;
  start.translation() += Vector3d(0.03, -0.02, 0.02);
  const KinematicHexapod robot(m, start, 1000.0);
  HexapodCameraSettings cs;
  cs.camera = cam;
  cs.cMb = cMb;
  HexapodEdgeCamera camera(cs, robot);
  Measurements goal(0, kHexapodEdges), now(0, kHexapodEdges);
  camera.observe(m.home, 0.0, goal);
  camera.observe(start, 0.0, now);
  HexapodLawSettings s;
  s.feature = feature;
  s.inverse.method = method;
  HexapodLegIbvs law(HexapodLawModel::from(m, cam, cMb), s);
  law.setDesired(goal);
  const LegVector q = robot.q();
  Twist tau;
  LegVector qd;
  for (auto _ : state) {
    benchmark::DoNotOptimize(law.step(now, q, tau, qd));
    benchmark::ClobberMemory();
  }
}
void BM_Hexapod_Step_LegDirection(benchmark::State& s) { hexapodStep(s, HexapodFeature::LegDirection, InverseMethod::NormalEquations); }
void BM_Hexapod_Step_EdgeNormal(benchmark::State& s) { hexapodStep(s, HexapodFeature::EdgeNormal, InverseMethod::NormalEquations); }
void BM_Hexapod_Step_LegDirection_Svd(benchmark::State& s) { hexapodStep(s, HexapodFeature::LegDirection, InverseMethod::Svd); }
BENCHMARK(BM_Hexapod_Step_LegDirection);
BENCHMARK(BM_Hexapod_Step_EdgeNormal);
BENCHMARK(BM_Hexapod_Step_LegDirection_Svd);
BENCHMARK(BM_LegEdge_Step_OneRod);
BENCHMARK(BM_LegEdge_Step_BothRods);
BENCHMARK(BM_LegEdge_Step_BothRods_NormalEquations);
BENCHMARK(BM_LegEdge_Step_OneRod_PixelFrame);
BENCHMARK(BM_LegEdge_Step_OneRod_NormalEquations);

#ifdef VSERVO_HAVE_VISP
/// ViSP's objects for a task, fed from Eigen storage.
struct VispTask {
  explicit VispTask(const SquareTask& t)
      : visp(t.n, Eigen::VectorXd(t.s_star.row(0).transpose()).data(), Eigen::VectorXd(t.s_star.row(1).transpose()).data(),
             t.Z_star.data(), t.lambda) {}
  void setCurrent(const Eigen::Matrix2Xd& s, const Eigen::VectorXd& Z) {
    x = s.row(0).transpose();
    y = s.row(1).transpose();
    visp.setCurrent(x.data(), y.data(), Z.data());
  }
  VispPointServo visp;
  Eigen::VectorXd x, y;
};

void BM_Visp_ControlLaw(benchmark::State& state) {
  const SquareTask task = SquareTask::make(static_cast<int>(state.range(0)));
  VispTask visp(task);
  visp.setCurrent(task.s, task.Z);
  double v[6];
  for (auto _ : state) {
    visp.visp.computeControlLaw(v);
    benchmark::DoNotOptimize(v);
    benchmark::ClobberMemory();
  }
  state.counters["points"] = task.n;
}
BENCHMARK(BM_Visp_ControlLaw)->Arg(4)->Arg(8)->Arg(16)->Arg(32)->Arg(64);

void BM_Visp_WholeStep(benchmark::State& state) {
  const SquareTask task = SquareTask::make(static_cast<int>(state.range(0)));
  VispTask visp(task);
  Eigen::Matrix2Xd xy(2, task.n);
  Eigen::VectorXd Z(task.n);
  Pose oMc0 = task.cMo.inverse(), oMc = oMc0;
  long k = 0;
  Twist v;
  for (auto _ : state) {
    const Pose cMo = oMc.inverse();
    for (int i = 0; i < task.n; ++i) {
      const Projection p = project(task.camera, cMo * Vector3d(task.oP.col(i)));
      xy.col(i) = p.xy;
      Z(i) = p.Z;
    }
    visp.setCurrent(xy, Z);
    visp.visp.computeControlLaw(v.data());
    oMc = integrateBodyTwist(oMc, v, task.dt);
    if (++k % 500 == 0) oMc = oMc0;
    benchmark::DoNotOptimize(oMc);
  }
}
BENCHMARK(BM_Visp_WholeStep)->Arg(4);
#endif

/// Prints the console table and, at the end, the ViSP / vservo time ratios of the same run.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs)
      if (r.run_type == Run::RT_Iteration || r.aggregate_name == "median")
        times_[r.run_name.str()] = r.GetAdjustedRealTime();
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    bool header = false;
    for (const auto& [name, t] : times_) {
      if (name.rfind("BM_Visp_", 0) != 0) continue;
      const std::string ours = "BM_Ibvs_" + name.substr(8);
      for (const char* method : {"_Svd", "_NormalEquations"}) {
        std::string o = ours;
        const std::size_t slash = o.find('/');
        o.insert(slash == std::string::npos ? o.size() : slash, method);
        const auto it = times_.find(o);
        if (it == times_.end()) continue;
        if (!header) {
          std::printf("\nViSP / vservo, same run (real time):\n");
          header = true;
        }
        std::printf("  %-40s %10.1f ns   %-48s %10.1f ns   ratio %.2f\n", name.c_str(), t, o.c_str(), it->second,
                    t / it->second);
      }
    }
  }

 private:
  std::map<std::string, double> times_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
