// Classic point IBVS, the law alone (control/ibvs.hpp): statuses, zero twists, saturation.
#include <cmath>

#include "test_helpers.hpp"
#include "vservo/control/ibvs.hpp"
#include "vservo/control/saturation.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;

TEST(PointIbvs, NotFiniteInputGivesStatusAndZeroTwist) {
  PointIbvsSettings s;
  PointIbvs ibvs(s, 4);
  Eigen::Matrix2Xd xy = Eigen::Matrix2Xd::Random(2, 4) * 0.1;
  ibvs.setDesired(xy, Eigen::VectorXd::Ones(4));
  Twist v = Twist::Constant(5.0);
  xy(1, 2) = kNaN;
  EXPECT_EQ(ibvs.step(xy, Eigen::VectorXd::Ones(4), v), StepStatus::NotFinite);
  EXPECT_TRUE(v.isZero());
}

TEST(PointIbvs, PointBehindCameraGivesFeatureLostAndZeroTwist) {
  PointIbvs ibvs({}, 4);
  Eigen::Matrix2Xd xy = Eigen::Matrix2Xd::Random(2, 4) * 0.1;
  ibvs.setDesired(xy, Eigen::VectorXd::Ones(4));
  Eigen::VectorXd Z = Eigen::VectorXd::Ones(4);
  Z(0) = -0.5;
  Twist v = Twist::Constant(1.0);
  EXPECT_EQ(ibvs.step(xy, Z, v), StepStatus::FeatureLost);
  EXPECT_TRUE(v.isZero());
}

TEST(PointIbvs, CoincidentPointsGiveSingularStatusAndZeroTwist) {
  PointIbvs ibvs({}, 4);
  Eigen::Matrix2Xd star = Eigen::Matrix2Xd::Random(2, 4) * 0.1;
  ibvs.setDesired(star, Eigen::VectorXd::Ones(4));
  Eigen::Matrix2Xd xy = Eigen::Matrix2Xd::Zero(2, 4);  // all four points on top of each other
  Twist v = Twist::Constant(1.0);
  EXPECT_EQ(ibvs.step(xy, Eigen::VectorXd::Ones(4), v), StepStatus::Singular);
  EXPECT_TRUE(v.isZero());
  EXPECT_LT(ibvs.inverseReport().rank, 6);
}

TEST(PointIbvs, SaturationKeepsTheDirectionOfTheTwist) {
  Twist v;
  v << 0.4, -0.3, 0.0, 0.1, 0.2, -0.2;
  const Twist before = v;
  const double scale = saturateTwist(v, {0.25, 1.0});
  EXPECT_NEAR(v.head<3>().norm(), 0.25, 1e-15);
  EXPECT_NEAR(scale, 0.5, 1e-15);
  EXPECT_LT((v - 0.5 * before).norm(), 1e-15);
}

