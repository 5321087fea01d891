// planning/plan_player.hpp: the open-loop stages behind the Controller interface. PlanPlayer holds
// the plan's twist at the middle of each period, so the pose it reaches converges to the plan's
// displacement at second order in the period; LateralMotion's half-sine commands move the camera
// by the baseline exactly (the depth estimate divides by that baseline).
#include <gtest/gtest.h>

#include <cmath>

#include "vservo/control/controller.hpp"
#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/planning/plan_player.hpp"
#include "vservo/planning/planner.hpp"

using namespace vservo;

namespace {

Plan twoStagePlan() {
  Plan p;
  PlannedStage rot;
  rot.name = "rotation";
  rot.v_m << 0.0, 0.0, 0.0, 0.05, -0.08, 0.30;
  rot.profile.shape = ProfileShape::HalfSine;
  rot.profile.t_f = 1.3;
  rot.start_time = 0.0;
  PlannedStage tra;
  tra.name = "translation";
  tra.v_m << 0.04, -0.02, 0.06, 0.0, 0.0, 0.0;
  tra.profile.shape = ProfileShape::MinimumJerk;
  tra.profile.t_f = 0.9;
  tra.start_time = 1.3;
  p.stages = {rot, tra};
  return p;
}

/// Plays `c` to its end on a robot that holds each command over one period (the body twist
/// integrated exactly); the pose reached relative to the start.
Pose play(Controller& c, double period_s, long* commands = nullptr) {
  ControlInput in;
  c.start(in);
  Pose c0Mc = Pose::Identity();
  Command cmd;
  long n = 0;
  while (!c.finished()) {
    EXPECT_EQ(c.update(in, cmd), StepStatus::Ok);
    EXPECT_EQ(cmd.kind, CommandKind::CameraTwist);
    c0Mc = c0Mc * expSE3(cmd.twist() * period_s);
    ++n;
    in.cycle = n;
    in.time_s = static_cast<double>(n) * period_s;
  }
  if (commands) *commands = n;
  return c0Mc;
}

double poseError(const Pose& a, const Pose& b) { return logSE3(a.inverse() * b).norm(); }

}  // namespace

TEST(PlanPlayer, PlaysEveryPeriodAndReachesThePlansDisplacementAtSecondOrder) {
  const Plan plan = twoStagePlan();
  const Pose goal = plan.displacementAt(plan.duration());
  double previous = kNaN;
  for (double period : {0.02, 0.01, 0.005}) {
    PlanPlayer player(plan, period);
    long n = 0;
    const Pose reached = play(player, period, &n);
    EXPECT_EQ(n, std::lround(plan.duration() / period));
    EXPECT_EQ(player.commands(), n);
    const double err = poseError(reached, goal);
    EXPECT_LT(err, 5e-4) << "period " << period;
    if (std::isfinite(previous)) {
      // Halving the period divides the error by about 4 (midpoint rule); at least by 3.
      EXPECT_GT(previous / err, 3.0) << "period " << period << ": " << previous << " -> " << err;
      EXPECT_LT(previous / err, 5.0) << "period " << period << ": " << previous << " -> " << err;
    }
    previous = err;
  }
}

TEST(PlanPlayer, StartRewindsAndItRefusesABadPeriod) {
  PlanPlayer player(twoStagePlan(), 0.01);
  const Pose first = play(player, 0.01);
  EXPECT_TRUE(player.finished());
  const Pose again = play(player, 0.01);  // play() calls start()
  EXPECT_LT(poseError(first, again), 1e-15);
  EXPECT_TRUE(std::isnan(player.errorNorm()));
  EXPECT_THROW(PlanPlayer(twoStagePlan(), 0.0), InvalidArgument);
  EXPECT_THROW(PlanPlayer(twoStagePlan(), kNaN), InvalidArgument);
}

TEST(LateralMotion, CommandsSumToTheBaselineExactlyAlongTheCameraX) {
  for (const auto& [b, duration, period] : {std::tuple{0.10, 1.0, 0.001}, std::tuple{-0.05, 0.05, 0.01},
                                            std::tuple{0.08, 0.002, 0.01}}) {
    LateralMotion m(b, duration, period);
    long n = 0;
    const Pose reached = play(m, period, &n);
    EXPECT_EQ(n, std::max<long>(1, std::lround(duration / period)));
    EXPECT_DOUBLE_EQ(m.duration(), static_cast<double>(n) * period);
    EXPECT_NEAR(reached.translation().x(), b, 1e-14) << "b " << b << ", " << n << " commands";
    EXPECT_NEAR(reached.translation().tail<2>().norm(), 0.0, 1e-15);
    EXPECT_TRUE(reached.linear().isIdentity(1e-15));
  }
}

TEST(LateralMotion, IsAHalfSineSymmetricInTimeAndRefusesBadArguments) {
  LateralMotion m(0.1, 0.1, 0.01);
  ControlInput in;
  m.start(in);
  std::vector<double> v;
  Command cmd;
  while (!m.finished()) {
    m.update(in, cmd);
    v.push_back(cmd.value(0));
  }
  ASSERT_EQ(v.size(), 10u);
  for (std::size_t k = 0; k < v.size(); ++k) {
    EXPECT_GT(v[k], 0.0);
    EXPECT_NEAR(v[k], v[v.size() - 1 - k], 1e-15);
  }
  EXPECT_GT(v[4], v[0] * 5.0) << "peak in the middle, near zero at the ends";
  EXPECT_THROW(LateralMotion(0.0, 1.0, 0.01), InvalidArgument);
  EXPECT_THROW(LateralMotion(kInf, 1.0, 0.01), InvalidArgument);
  EXPECT_THROW(LateralMotion(0.1, -1.0, 0.01), InvalidArgument);
  EXPECT_THROW(LateralMotion(0.1, 1.0, 0.0), InvalidArgument);
}
