// The visual predictive controller (planning/predictive.hpp): its derivatives against finite
// differences, the prediction against the simulated arm, the constraints along the predicted
// horizon, the receding horizon's statuses (solved, held, late, failed) and the commands it then
// sends, the background solver, the settings it refuses.
#include <gtest/gtest.h>

#include <cmath>

#include "test_helpers.hpp"
#include "vservo/experiments/arm.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/planning/predictive.hpp"
#include "vservo/simulation/arm_sim.hpp"

using namespace vservo;

namespace {

std::string scenarioPath(const std::string& file) { return std::string(VSERVO_SOURCE_DIR) + "/scenarios/" + file; }

/// The arm setup of Table II's Test k (scenarios/arm_ibvs_testk.yaml).
ArmSetup testSetup(int k) {
  const Scenario sc = loadScenario(scenarioPath("arm_ibvs_test" + std::to_string(k) + ".yaml"));
  return std::get<ArmIbvsTask>(sc.task).setup;
}

PredictiveArmModel armModel(const ArmSetup& setup) {
  PredictiveArmModel m;
  m.arm = setup.arm;
  m.eMc = setup.eMc;
  m.has_workspace = true;
  m.workspace = setup.workspace;
  return m;
}

/// The state at configuration q of the setup (true depths, exact points).
PredictiveState stateAt(const ArmSetup& setup, const JointVector& q, const Twist& v_prev = Twist::Zero()) {
  const SerialArm arm(setup.arm);
  PredictiveState st;
  st.bMc = arm.fk(q) * setup.eMc;
  const PointObservation o = observePoints(setup.camera, st.bMc, setup.target.pointsInBase());
  st.s = o.xy;
  st.Z = o.Z;
  st.q = q;
  st.v_prev = v_prev;
  return st;
}

Points4 desiredPoints(const ArmSetup& setup) {
  return observePoints(setup.camera, setup.bMcd(), setup.target.pointsInBase()).xy;
}

PredictiveSettings defaults(const ArmSetup& setup) {
  PredictiveSettings s;
  s.camera = setup.camera;
  return s;
}

}  // namespace

TEST(PredictiveDerivatives, ObjectiveGradientMatchesFiniteDifferences) {
  for (int blocks : {1, 3}) {
    const ArmSetup setup = testSetup(2);
    PredictiveSettings st = defaults(setup);
    st.blocks = blocks;
    st.point_weight = 0.5;
    st.rate_weight = Vector6d::Constant(0.3);
    st.modes = {ConstraintMode::Soft, ConstraintMode::Soft, ConstraintMode::Soft, ConstraintMode::Soft};
    const PredictiveArmModel model = armModel(setup);
    PredictiveController c(st, PointDepthSettings{}, &model);
    c.setDesired(desiredPoints(setup));
    c.prepare(stateAt(setup, setup.q0, (Twist() << 0.01, -0.02, 0.03, 0.05, -0.02, 0.1).finished()));
    const int n = c.variables();
    EXPECT_EQ(n, 6 * blocks + 4);
    Eigen::VectorXd x(n);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    for (int i = 0; i < n; ++i) x(i) = i < 6 * blocks ? u(rng) : 0.2 + 0.1 * i;
    double f = 0.0;
    Eigen::VectorXd grad(n);
    ASSERT_TRUE(c.objective(x.data(), f, grad.data()));
    const auto fun = [&](const Eigen::VectorXd& xx) {
      double ff = 0.0;
      c.objective(xx.data(), ff, nullptr);
      return Eigen::VectorXd::Constant(1, ff);
    };
    const Eigen::MatrixXd fd = vservo::testing::numericJacobian(fun, x, 1e-7);
    EXPECT_LT(vservo::testing::relativeError(grad.transpose(), fd), 1e-6) << "blocks " << blocks << "\n" << grad.transpose() << "\n" << fd;
  }
}

TEST(PredictiveDerivatives, ConstraintJacobianMatchesFiniteDifferences) {
  for (int k : {1, 3}) {
    for (int blocks : {1, 2}) {
      const ArmSetup setup = testSetup(k);
      PredictiveSettings st = defaults(setup);
      st.blocks = blocks;
      st.samples = 12;
      st.modes = {ConstraintMode::Soft, ConstraintMode::Hard, ConstraintMode::Soft, ConstraintMode::Hard};
      st.aggregation_slack = 0.05;  // smoother maxima: the finite differences stay accurate
      const PredictiveArmModel model = armModel(setup);
      PredictiveController c(st, PointDepthSettings{}, &model);
      c.setDesired(desiredPoints(setup));
      c.prepare(stateAt(setup, setup.q0));
      const int n = c.variables(), m = c.constraints();
      EXPECT_EQ(m, 2 * (8 + 6 + 6 + 3));
      Eigen::VectorXd x(n);
      std::mt19937_64 rng(11 + k);
      std::uniform_real_distribution<double> u(-0.08, 0.08);
      for (int i = 0; i < n; ++i) x(i) = i < 6 * blocks ? u(rng) : 0.5;
      Eigen::MatrixXd J(m, n);
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Jr(m, n);
      ASSERT_TRUE(c.constraintJacobian(x.data(), Jr.data()));
      J = Jr;
      const auto fun = [&](const Eigen::VectorXd& xx) {
        Eigen::VectorXd g(m);
        c.constraintValues(xx.data(), g.data());
        return g;
      };
      const Eigen::MatrixXd fd = vservo::testing::numericJacobian(fun, x, 1e-7);
      // Row by row, relative to each row's scale (the rows mix pixels, radians and rad/s).
      for (int r = 0; r < m; ++r) {
        const double scale = std::max(fd.row(r).cwiseAbs().maxCoeff(), 1e-3);
        EXPECT_LT((J.row(r) - fd.row(r)).cwiseAbs().maxCoeff() / scale, 1e-5)
            << "test " << k << " blocks " << blocks << " row " << r << "\n" << J.row(r) << "\n" << fd.row(r);
      }
    }
  }
}
