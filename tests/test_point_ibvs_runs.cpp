// Classic point IBVS run on the free camera (experiments/point_ibvs.hpp): convergence rates,
// the interaction choices, the 180 deg turn, saturation and a feature leaving the image.
#include <cmath>

#include "test_helpers.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/experiments/point_ibvs.hpp"

using namespace vservo;

namespace {
PointIbvsTask nominalTask() {
  PointIbvsTask t;
  t.name = "test";
  t.camera = {800, 800, 320, 240, 640, 480};
  t.oP.resize(3, 4);
  t.oP << -0.1, 0.1, 0.1, -0.1, -0.1, -0.1, 0.1, 0.1, 0, 0, 0, 0;
  t.cMo = poseFromTranslationRotationVector({0.05, -0.05, 1.0}, {0.15, -0.15, 0.5});
  t.cdMo = poseFromTranslationRotationVector({0.0, 0.0, 0.75}, Vector3d::Zero());
  t.controller.lambda = 0.5;
  t.controller.interaction = InteractionAt::Current;
  t.depth = DepthSource::Measured;
  t.dt_s = 0.01;
  t.stop.feature_error = 1e-9;
  t.stop.max_iterations = 10000;
  return t;
}

/// Least-squares slope of log|e| against time over rows [first, last).
double fitLogSlope(const TrajectoryLog& log, std::size_t first, std::size_t last) {
  const std::size_t ct = log.columnIndex("time_s"), ce = log.columnIndex("feature_error");
  double st = 0, sy = 0, stt = 0, sty = 0;
  const double n = static_cast<double>(last - first);
  for (std::size_t r = first; r < last; ++r) {
    const double t = log.at(r, ct), y = std::log(log.at(r, ce));
    st += t, sy += y, stt += t * t, sty += t * y;
  }
  return (n * sty - st * sy) / (n * stt - st * st);
}
}  // namespace

TEST(PointIbvs, ExactInteractionErrorDecaysExponentiallyAtRateLambda) {
  // With L exact (current features, true depth) and no saturation, e_dot = -lambda e.
  for (double lambda : {0.5, 1.0, 2.0}) {
    PointIbvsTask t = nominalTask();
    t.controller.lambda = lambda;
    const RunResult r = runPointIbvs(t);
    ASSERT_EQ(r.summary.status, RunStatus::Converged) << "lambda " << lambda;
    const double slope = fitLogSlope(r.trajectory, 0, r.trajectory.rows() - 1);
    EXPECT_NEAR(-slope, lambda, 0.02 * lambda) << "fitted rate " << -slope;
  }
}

TEST(PointIbvs, NominalTaskConvergesToDesiredPose) {
  const RunResult r = runPointIbvs(nominalTask());
  EXPECT_EQ(r.summary.status, RunStatus::Converged);
  EXPECT_LT(r.summary.final_feature_error, 1e-9);
  EXPECT_LT(r.summary.final_position_error_m, 1e-8);
  EXPECT_LT(r.summary.final_rotation_error_deg, 1e-6);
}

TEST(PointIbvs, DesiredAndMeanInteractionAlsoConverge) {
  for (InteractionAt at : {InteractionAt::Desired, InteractionAt::Mean}) {
    PointIbvsTask t = nominalTask();
    t.controller.interaction = at;
    const RunResult r = runPointIbvs(t);
    EXPECT_EQ(r.summary.status, RunStatus::Converged);
  }
}

TEST(PointIbvs, Rotation180AboutOpticalAxisRetreatsAndDoesNotConverge) {
  const Scenario sc = loadScenario(std::string(VSERVO_SOURCE_DIR) + "/scenarios/ibvs_rot180.yaml");
  const RunResult r = runScenario(sc);
  EXPECT_NE(r.summary.status, RunStatus::Converged);
  EXPECT_FALSE(r.summary.converged());
  const TrajectoryLog& log = r.trajectory;
  const std::size_t cz = log.columnIndex("cam_z_m"), cx = log.columnIndex("cam_x_m"),
                    cy = log.columnIndex("cam_y_m"), crz = log.columnIndex("cam_rz_rad"),
                    cvz = log.columnIndex("vz_m_s"), cwz = log.columnIndex("wz_rad_s");
  // The camera starts 0.75 m in front of the target (camera z = -0.75 in the object frame) and
  // moves straight back along its optical axis: monotonic, without turning or drifting sideways.
  const std::size_t last = log.rows() - 1;
  EXPECT_NEAR(log.at(0, cz), -0.75, 1e-12);
  EXPECT_LT(log.at(last, cz), -5.0);
  for (std::size_t k = 1; k <= last; ++k) {
    EXPECT_LT(log.at(k, cz), log.at(k - 1, cz) + 1e-15) << "row " << k;
    EXPECT_NEAR(log.at(k, cx), 0.0, 1e-9);
    EXPECT_NEAR(log.at(k, cy), 0.0, 1e-9);
    EXPECT_NEAR(log.at(k, crz), 0.0, 1e-9);
    if (k < last) {
      EXPECT_LT(log.at(k, cvz), 0.0);            // backwards
      EXPECT_NEAR(log.at(k, cwz), 0.0, 1e-9);    // no rotation about the axis
    }
  }
}

TEST(PointIbvs, SaturatedRunRespectsLimitsAndStillConverges) {
  PointIbvsTask t = nominalTask();
  t.controller.lambda = 2.0;
  t.saturation = {0.05, 0.2};
  const RunResult r = runPointIbvs(t);
  EXPECT_EQ(r.summary.status, RunStatus::Converged);
  const TrajectoryLog& log = r.trajectory;
  const std::size_t c0 = log.columnIndex("vx_m_s");
  for (std::size_t k = 0; k < log.rows(); ++k) {
    Eigen::Vector3d v(log.at(k, c0), log.at(k, c0 + 1), log.at(k, c0 + 2));
    Eigen::Vector3d w(log.at(k, c0 + 3), log.at(k, c0 + 4), log.at(k, c0 + 5));
    EXPECT_LE(v.norm(), 0.05 + 1e-12);
    EXPECT_LE(w.norm(), 0.2 + 1e-12);
  }
}

TEST(PointIbvs, FeatureLeavingTheImageEndsTheRunWithFeatureLost) {
  PointIbvsTask t = nominalTask();
  t.camera = {800, 800, 320, 240, 640, 480};
  // Start with the square near the image border and servo towards a pose that pushes it out
  // on the way (large rotation about the optical axis plus a lateral move, current L).
  t.cMo = poseFromTranslationRotationVector({0.25, 0.0, 0.9}, {0.0, 0.0, 0.0});
  t.cdMo = poseFromTranslationRotationVector({0.0, 0.0, 0.3}, {0.0, 0.0, 2.5});
  const RunResult r = runPointIbvs(t);
  EXPECT_EQ(r.summary.status, RunStatus::FeatureLost);
  EXPECT_EQ(r.trajectory.text(r.trajectory.rows() - 1), "feature_lost");
}
