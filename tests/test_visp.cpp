// Built only when ViSP is found: vservo and ViSP compute the same twist on the benchmark's task,
// so docs/performance.md compares the same work; and how many heap allocations each spends.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "bench_tasks.hpp"
#include "visp_servo.hpp"
#include "vservo/control/ibvs.hpp"

using namespace vservo;
using vservo::bench::SquareTask;
using vservo::bench::VispPointServo;

namespace {
Eigen::VectorXd row(const Eigen::Matrix2Xd& s, int r) { return s.row(r).transpose(); }
}  // namespace

TEST(VispEquivalence, SameTwistAsVispAtSeveralStatesOfTheTask) {
  for (int n : {4, 8, 16}) {
    SquareTask task = SquareTask::make(n);
    const Eigen::VectorXd xs = row(task.s_star, 0), ys = row(task.s_star, 1);
    VispPointServo visp(n, xs.data(), ys.data(), task.Z_star.data(), task.lambda);
    for (InverseMethod method : {InverseMethod::NormalEquations, InverseMethod::Svd}) {
      PointIbvsSettings s;
      s.lambda = task.lambda;
      s.inverse.method = method;
      PointIbvs ibvs(s, n);
      ibvs.setDesired(task.s_star, task.Z_star);
      // States along a straight line from the start pose to near the goal.
      for (double a : {0.0, 0.25, 0.5, 0.75, 0.95}) {
        const Pose cMo = poseFromTranslationRotationVector(
            (1 - a) * task.cMo.translation() + a * task.cdMo.translation(),
            (1 - a) * logSO3(task.cMo.linear()) + a * logSO3(task.cdMo.linear()));
        task.setState(cMo);
        const Eigen::VectorXd x = row(task.s, 0), y = row(task.s, 1);
        visp.setCurrent(x.data(), y.data(), task.Z.data());
        Twist v_visp;
        visp.computeControlLaw(v_visp.data());
        Twist v;
        ASSERT_EQ(ibvs.step(task.s, task.Z, v), StepStatus::Ok);
        EXPECT_LT((v - v_visp).cwiseAbs().maxCoeff(), 1e-9) << "n " << n << " a " << a << "\n"
                                                            << v.transpose() << "\n" << v_visp.transpose();
      }
    }
  }
}

TEST(VispEquivalence, HeapAllocationsPerControlLawStep) {
  if (!vservo::testing::allocationCountingAvailable()) GTEST_SKIP() << "no malloc hooks under ASan";
  const SquareTask task = SquareTask::make(4);
  const Eigen::VectorXd xs = row(task.s_star, 0), ys = row(task.s_star, 1);
  VispPointServo visp(4, xs.data(), ys.data(), task.Z_star.data(), task.lambda);
  const Eigen::VectorXd x = row(task.s, 0), y = row(task.s, 1);
  visp.setCurrent(x.data(), y.data(), task.Z.data());
  double v6[6];
  visp.computeControlLaw(v6);
  std::size_t visp_allocs;
  {
    vservo::testing::AllocationGuard g;
    visp.computeControlLaw(v6);
    visp_allocs = g.count();
  }
  PointIbvs ibvs({}, 4);
  ibvs.setDesired(task.s_star, task.Z_star);
  Twist v;
  ibvs.step(task.s, task.Z, v);
  std::size_t ours;
  {
    vservo::testing::AllocationGuard g;
    ibvs.step(task.s, task.Z, v);
    ours = g.count();
  }
  EXPECT_EQ(ours, 0u);
  EXPECT_GT(visp_allocs, 50u);  // measured: see docs/performance.md
  RecordProperty("visp_allocations_per_step", static_cast<int>(visp_allocs));
  std::printf("heap allocations per 4-point control-law step: ViSP %zu, vservo %zu\n", visp_allocs, ours);
}
