// The six features of Keshmiri & Xie (eqs 5-8): values, the analytic 6x8 Jacobian and the 6x6
// interaction matrix against central finite differences, the 180-degree behaviour of theta_z,
// and the paper's appendix (eq 26) entry by entry.
#include <cmath>
#include <numbers>
#include <random>

#include "test_helpers.hpp"
#include "vservo/features/six_features.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

using namespace vservo;
using vservo::testing::numericJacobian;
using vservo::testing::relativeError;

namespace {
constexpr double kF = 440.0, kU0 = 120.0, kV0 = 187.0;  // Table I

// Table II, pixels: {test}{initial, desired} -> 4 points (u, v).
const double kTable2[4][2][8] = {
    {{248, 163, 283, 185, 262, 219, 227, 195}, {138, 99, 179, 99, 179, 136, 138, 137}},
    {{32, 106, 75, 12, 242, 83, 155, 181}, {139, 100, 179, 98, 180, 135, 139, 136}},
    {{137, 99, 178, 99, 179, 136, 138, 137}, {190, 154, 129, 154, 128, 98, 190, 98}},
    {{107, 210, 16, 206, 26, 133, 114, 137}, {291, 212, 203, 229, 187, 154, 276, 136}},
};

Points4 table2(int test, int which) {
  Points4 s;
  for (int i = 0; i < 4; ++i) {
    s(0, i) = (kTable2[test][which][2 * i] - kU0) / kF;
    s(1, i) = (kTable2[test][which][2 * i + 1] - kV0) / kF;
  }
  return s;
}

Vector8d stack(const Points4& s) { return Eigen::Map<const Vector8d>(s.data()); }
Points4 unstack(const Vector8d& v) { return Eigen::Map<const Points4>(v.data()); }

// A random convex-ish quadrilateral: a perturbed, rotated, scaled square.
Points4 randomQuad(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double a = kPi * u(rng), sc = 0.05 + 0.1 * std::abs(u(rng));
  // One draw per statement: the order of evaluation of function arguments is unspecified (gcc
  // and clang differ), and the quads must be the same with every compiler. y is drawn first,
  // as GCC did when these draws were arguments.
  const double cy = 0.2 * u(rng);
  const double cx = 0.2 * u(rng);
  const Vector2d c(cx, cy);
  const double sq[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  Points4 s;
  for (int i = 0; i < 4; ++i) {
    const double py = sq[i][1] + 0.3 * u(rng);
    const double px = sq[i][0] + 0.3 * u(rng);
    const Vector2d p(px, py);
    s.col(i) = c + sc * (Eigen::Rotation2Dd(a) * p);
  }
  return s;
}

std::vector<Points4> table2Configurations() {
  std::vector<Points4> out;
  for (int t = 0; t < 4; ++t)
    for (int w = 0; w < 2; ++w) out.push_back(table2(t, w));
  return out;
}

// Finite differences of the features w.r.t. the stacked points, with wrapped differences.
Matrix68d numericFeatureJacobian(const Points4& s, double h) {
  Matrix68d J;
  for (int j = 0; j < 8; ++j) {
    Vector8d p = stack(s), m = stack(s);
    p(j) += h;
    m(j) -= h;
    J.col(j) = sixFeatureError(sixFeatures(unstack(p)), sixFeatures(unstack(m))) / (2.0 * h);
  }
  return J;
}

// Finite differences of the features seen by a camera displaced by exp(xi), w.r.t. xi at 0.
Matrix6d numericInteraction(const Points3x4& cP, double h) {
  Matrix6d A;
  for (int j = 0; j < 6; ++j) {
    Vector6d xi = Vector6d::Zero();
    xi(j) = h;
    const auto seen = [&](const Vector6d& d) {
      const Pose cMc2 = expSE3(d).inverse();
      Points3x4 q;
      for (int i = 0; i < 4; ++i) q.col(i) = cMc2 * Vector3d(cP.col(i));
      return sixFeatures(projectPoints(q));
    };
    A.col(j) = sixFeatureError(seen(xi), seen(-xi)) / (2.0 * h);
  }
  return A;
}

Matrix6d analyticA(const Points3x4& cP) {
  Matrix6d A;
  sixFeatureInteraction(projectPoints(cP), cP.row(2).transpose(), A);
  return A;
}
}  // namespace

TEST(SixFeatures, WrapToPiMapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrapToPi(kPi), kPi);
  EXPECT_NEAR(wrapToPi(-kPi), kPi, 1e-15);
  EXPECT_NEAR(wrapToPi(3 * kPi), kPi, 1e-14);
  EXPECT_NEAR(wrapToPi(2 * kPi + 0.1), 0.1, 1e-14);
  EXPECT_NEAR(wrapToPi(-2 * kPi - 0.1), -0.1, 1e-14);
  EXPECT_DOUBLE_EQ(wrapToPi(0.3), 0.3);
  for (double a = -20.0; a < 20.0; a += 0.0137) {
    const double w = wrapToPi(a);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_NEAR(std::remainder(a - w, 2 * kPi), 0.0, 1e-12);
  }
}

TEST(SixFeatures, AxisAlignedSquareHasZeroAnglesCentroidAndPerimeter) {
  Points4 s;
  s << 0.1, 0.3, 0.3, 0.1,  // x: 1 top-left, 2 top-right, 3 bottom-right, 4 bottom-left
      -0.2, -0.2, 0.0, 0.0;
  const Vector6d sn = sixFeatures(s);
  EXPECT_NEAR(sn(kXc), 0.2, 1e-15);
  EXPECT_NEAR(sn(kYc), -0.1, 1e-15);
  EXPECT_NEAR(sn(kPz), 0.8, 1e-15);
  EXPECT_NEAR(sn(kThetaX), 0.0, 1e-15);
  EXPECT_NEAR(sn(kThetaY), 0.0, 1e-15);
  EXPECT_NEAR(sn(kThetaZ), 0.0, 1e-15);
  // The paper's desired images (vertical edges 1-4 and 2-3) are regular points: finite Jacobian.
  Matrix68d J;
  sixFeatureJacobian(table2(0, 1), J);
  EXPECT_TRUE(J.allFinite());
}

TEST(SixFeatures, MatchRepairedAtanFormsWhereTheyAreDefined) {
  // notes/trajectory-planning.md: the well-conditioned atan forms of eq 8.
  std::mt19937_64 rng(11);
  for (int k = 0; k < 200; ++k) {
    Points4 s = randomQuad(rng);
    const auto x = [&](int i) { return s(0, i - 1); };
    const auto y = [&](int i) { return s(1, i - 1); };
    const Vector6d sn = sixFeatures(s);
    // Only where the quotients stay away from the atan branch cut (edges within +-80 deg).
    if (std::abs(x(2) - x(1)) < 0.2 * std::abs(y(2) - y(1)) ||
        std::abs(x(3) - x(4)) < 0.2 * std::abs(y(3) - y(4)) ||
        std::abs(y(4) - y(1)) < 0.2 * std::abs(x(4) - x(1)) ||
        std::abs(y(3) - y(2)) < 0.2 * std::abs(x(3) - x(2)) || x(2) < x(1) || x(3) < x(4) ||
        y(4) < y(1) || y(3) < y(2))
      continue;
    const double tx = 0.5 * (std::atan((y(2) - y(1)) / (x(2) - x(1))) -
                             std::atan((y(3) - y(4)) / (x(3) - x(4))));
    const double ty = 0.5 * (std::atan((x(4) - x(1)) / (y(4) - y(1))) -
                             std::atan((x(3) - x(2)) / (y(3) - y(2))));
    const double tz = 0.5 * (std::atan((x(4) - x(1)) / (y(4) - y(1))) +
                             std::atan((x(3) - x(2)) / (y(3) - y(2))));
    EXPECT_NEAR(sn(kThetaX), tx, 1e-12);
    EXPECT_NEAR(sn(kThetaY), ty, 1e-12);
    EXPECT_NEAR(sn(kThetaZ), tz, 1e-12);
  }
}

TEST(SixFeatures, ThetaZIsContinuousAndTwoPiPeriodicInImageRotation) {
  const Points4 s0 = table2(0, 1);  // Test 1 desired image (vertical side edges)
  const Vector2d c = s0.rowwise().mean();
  const Vector6d sn0 = sixFeatures(s0);
  double prev = sn0(kThetaZ);
  for (double phi = 0.0; phi <= 4.0 * kPi; phi += 0.01) {
    Points4 s;
    for (int i = 0; i < 4; ++i) s.col(i) = c + Eigen::Rotation2Dd(phi) * (s0.col(i) - c);
    const Vector6d sn = sixFeatures(s);
    // Rotating the image by +phi (from x towards y) shifts theta_z by -phi, modulo 2 pi.
    EXPECT_NEAR(wrapToPi(sn(kThetaZ) - (sn0(kThetaZ) - phi)), 0.0, 1e-12) << phi;
    // No jump other than the 2 pi wrap of the representation.
    EXPECT_LT(std::abs(wrapToPi(sn(kThetaZ) - prev)), 0.0101);
    prev = sn(kThetaZ);
    // The other features do not see a rotation about the centroid.
    EXPECT_NEAR(sn(kXc), sn0(kXc), 1e-14);
    EXPECT_NEAR(sn(kPz), sn0(kPz), 1e-13);
    EXPECT_NEAR(sn(kThetaX), sn0(kThetaX), 1e-12);
    EXPECT_NEAR(sn(kThetaY), sn0(kThetaY), 1e-12);
  }
}

TEST(SixFeatures, Test3HalfTurnIsSeenAsThetaZErrorNearPi) {
  // Table II Test 3: a 180 deg rotation about the optical axis. An atan form sees ~0.
  const Vector6d e = sixFeatureError(sixFeatures(table2(2, 0)), sixFeatures(table2(2, 1)));
  EXPECT_GT(std::abs(e(kThetaZ)), kPi - 0.05) << "theta_z error " << e(kThetaZ);
  EXPECT_LT(std::abs(e(kThetaX)), 0.05);
  EXPECT_LT(std::abs(e(kThetaY)), 0.05);
}

TEST(SixFeatures, JacobianMatchesFiniteDifferencesAtRandomAndTable2Configurations) {
  std::mt19937_64 rng(3);
  std::vector<Points4> configs = table2Configurations();
  for (int k = 0; k < 100; ++k) configs.push_back(randomQuad(rng));
  for (const Points4& s : configs) {
    Matrix68d J;
    sixFeatureJacobian(s, J);
    const Matrix68d Jn = numericFeatureJacobian(s, 1e-7);
    EXPECT_LT(relativeError(J, Jn), 1e-6) << "s =\n" << s;
  }
}

TEST(SixFeatures, InteractionMatrixMatchesFiniteDifferencesOfCameraMotion) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> depth(0.3, 0.6);
  std::vector<Points3x4> scenes;
  for (const Points4& s : table2Configurations()) {
    Vector4d Z;
    for (int i = 0; i < 4; ++i) Z(i) = depth(rng);
    scenes.push_back(backProject(s, Z));
    scenes.push_back(backProject(s, Vector4d::Constant(0.4)));
  }
  for (int k = 0; k < 50; ++k) {
    Vector4d Z;
    for (int i = 0; i < 4; ++i) Z(i) = depth(rng);
    scenes.push_back(backProject(randomQuad(rng), Z));
  }
  for (const Points3x4& cP : scenes) {
    const Matrix6d A = analyticA(cP);
    const Matrix6d An = numericInteraction(cP, 1e-6);
    EXPECT_LT(relativeError(A, An), 1e-6) << "cP =\n" << cP;
  }
}

// ---- Appendix (eq 26) ---------------------------------------------------------------------
// Entries a_ij (row i = feature, column j = twist component, 1-based as printed) of the 6x6
// matrix for a target parallel to the image plane (equal depths Z), compared with the printed
// formulas. Findings (also in the report): correct as printed: a11 a12 a13 a14 a15 a16 a21 a22
// a23 a24 a26 a31 a32 a33 a46 a54 a56 a66; a25 has the wrong sign; a64 (first term's cross terms)
// and a65 (both numerators) are wrong; a44, a45 and a55 are garbled beyond reading; a34, a35, a36,
// a41-a43, a51-a53, a61-a63 are not printed (zero only for equal depths, except a36 = 0 always).
namespace {
struct Appendix {
  double x[5], y[5];  // 1-based
  double Z;
  double L2(int i, int j) const {
    return (x[i] - x[j]) * (x[i] - x[j]) + (y[i] - y[j]) * (y[i] - y[j]);
  }
  double L(int i, int j) const { return std::sqrt(L2(i, j)); }
  double sum(double (*f)(double, double)) const {
    double s = 0;
    for (int i = 1; i <= 4; ++i) s += f(x[i], y[i]);
    return s;
  }
};
Appendix appendixFor(const Points4& s, double Z) {
  Appendix a{};
  for (int i = 0; i < 4; ++i) a.x[i + 1] = s(0, i), a.y[i + 1] = s(1, i);
  a.Z = Z;
  return a;
}
}  // namespace

TEST(SixFeaturesAppendix, SurvivingPrintedEntriesMatchTheJacobianForEqualDepths) {
  std::mt19937_64 rng(9);
  std::vector<Points4> configs = table2Configurations();
  for (int k = 0; k < 20; ++k) configs.push_back(randomQuad(rng));
  for (const Points4& s : configs) {
    const double Z = 0.4;
    Matrix6d A;
    sixFeatureInteraction(s, Vector4d::Constant(Z), A);
    const Appendix p = appendixFor(s, Z);
    const auto& x = p.x;
    const auto& y = p.y;
    const double sxy = p.sum([](double a, double b) { return a * b; });
    const double sxx = p.sum([](double a, double) { return a * a; });
    const double syy = p.sum([](double, double b) { return b * b; });
    const double sx = x[1] + x[2] + x[3] + x[4], sy = y[1] + y[2] + y[3] + y[4];
    const double tol = 1e-12;
    EXPECT_NEAR(A(0, 0), -1.0 / Z, tol);                    // a11
    EXPECT_NEAR(A(0, 1), 0.0, tol);                         // a12
    EXPECT_NEAR(A(0, 2), sx / (4 * Z), tol);                // a13 = x_c / Z
    EXPECT_NEAR(A(0, 3), sxy / 4, tol);                     // a14
    EXPECT_NEAR(A(0, 4), -(sxx + 4) / 4, tol);              // a15
    EXPECT_NEAR(A(0, 5), sy / 4, tol);                      // a16
    EXPECT_NEAR(A(1, 0), 0.0, tol);                         // a21
    EXPECT_NEAR(A(1, 1), -1.0 / Z, tol);                    // a22
    EXPECT_NEAR(A(1, 2), sy / (4 * Z), tol);                // a23
    EXPECT_NEAR(A(1, 3), (syy + 4) / 4, tol);               // a24
    EXPECT_NEAR(A(1, 4), -sxy / 4, tol);                    // a25: printed +sum(x y)/4
    if (std::abs(sxy) > 1e-4) EXPECT_GT(std::abs(A(1, 4) - sxy / 4), 1e-6);  // printed is wrong
    EXPECT_NEAR(A(1, 5), -sx / 4, tol);                     // a26
    EXPECT_NEAR(A(2, 0), 0.0, tol);                         // a31
    EXPECT_NEAR(A(2, 1), 0.0, tol);                         // a32
    const double pz = p.L(1, 2) + p.L(1, 4) + p.L(2, 3) + p.L(3, 4);
    EXPECT_NEAR(A(2, 2), pz / Z, tol);                      // a33 = p_z / Z
    EXPECT_NEAR(A(2, 5), 0.0, tol);                         // a36 (not printed)
    EXPECT_NEAR(A(3, 5), 0.0, tol);                         // a46
    const double a54 = (x[2] * y[3] - x[3] * y[2]) * (y[2] - y[3]) / (2 * p.L2(2, 3)) -
                       (x[1] * y[4] - x[4] * y[1]) * (y[1] - y[4]) / (2 * p.L2(1, 4));
    EXPECT_NEAR(A(4, 3), a54, tol);                         // a54
    EXPECT_NEAR(A(4, 5), 0.0, tol);                         // a56
    EXPECT_NEAR(A(5, 5), 1.0, tol);                         // a66
    // The angle features do not depend on translation when the depths are equal.
    EXPECT_LT((A.bottomLeftCorner<3, 3>().cwiseAbs().maxCoeff()), tol);
  }
}

TEST(SixFeaturesAppendix, CorrectedRotationEntriesAndWrongPrintedA64A65) {
  // Closed forms derived from theta = half sums/differences of edge angles; for an edge i->j
  //   w_x: d a_ij = (y_j - y_i)(x_j y_i - x_i y_j)/|ij|^2,  d b_ij = (y_j - y_i)(x_i y_j - x_j y_i)/|ij|^2
  //   w_y: d a_ij = (x_j - x_i)(x_i y_j - x_j y_i)/|ij|^2,  d b_ij = (x_j - x_i)(x_j y_i - x_i y_j)/|ij|^2
  std::mt19937_64 rng(13);
  std::vector<Points4> configs = table2Configurations();
  for (int k = 0; k < 20; ++k) configs.push_back(randomQuad(rng));
  int printed_a64_wrong = 0, printed_a65_wrong = 0;
  for (const Points4& s : configs) {
    Matrix6d A;
    sixFeatureInteraction(s, Vector4d::Constant(0.4), A);
    const Appendix p = appendixFor(s, 0.4);
    const auto& x = p.x;
    const auto& y = p.y;
    const auto daWx = [&](int i, int j) { return (y[j] - y[i]) * (x[j] * y[i] - x[i] * y[j]) / p.L2(i, j); };
    const auto dbWx = [&](int i, int j) { return (y[j] - y[i]) * (x[i] * y[j] - x[j] * y[i]) / p.L2(i, j); };
    const auto daWy = [&](int i, int j) { return (x[j] - x[i]) * (x[i] * y[j] - x[j] * y[i]) / p.L2(i, j); };
    const auto dbWy = [&](int i, int j) { return (x[j] - x[i]) * (x[j] * y[i] - x[i] * y[j]) / p.L2(i, j); };
    const double tol = 1e-12;
    EXPECT_NEAR(A(3, 3), 0.5 * (daWx(1, 2) - daWx(4, 3)), tol);  // a44
    EXPECT_NEAR(A(3, 4), 0.5 * (daWy(1, 2) - daWy(4, 3)), tol);  // a45
    EXPECT_NEAR(A(4, 3), 0.5 * (dbWx(1, 4) - dbWx(2, 3)), tol);  // a54
    EXPECT_NEAR(A(4, 4), 0.5 * (dbWy(1, 4) - dbWy(2, 3)), tol);  // a55
    EXPECT_NEAR(A(5, 3), 0.5 * (dbWx(1, 4) + dbWx(2, 3)), tol);  // a64
    EXPECT_NEAR(A(5, 4), 0.5 * (dbWy(1, 4) + dbWy(2, 3)), tol);  // a65
    const double a64_printed =
        (x[1] * y[4] * y[4] + x[4] * y[1] * y[4] + x[4] * y[1] * y[1] + x[1] * y[1] * y[4]) /
            (2 * p.L2(1, 4)) +
        (x[2] * y[3] * y[3] + x[3] * y[2] * y[2] - x[2] * y[2] * y[3] - x[3] * y[2] * y[3]) /
            (2 * p.L2(2, 3));
    const double a65_printed =
        (x[1] * y[4] + x[4] * y[1] - x[1] * x[4] * y[4] - x[1] * x[4] * y[1]) / (2 * p.L2(1, 4)) +
        (x[2] * x[2] * y[3] + x[3] * x[3] * y[2] - x[2] * y[2] * y[3] - x[3] * y[2] * y[3]) /
            (2 * p.L2(2, 3));
    printed_a64_wrong += std::abs(a64_printed - A(5, 3)) > 1e-3;
    printed_a65_wrong += std::abs(a65_printed - A(5, 4)) > 1e-3;
  }
  EXPECT_EQ(printed_a64_wrong, static_cast<int>(configs.size()));
  EXPECT_EQ(printed_a65_wrong, static_cast<int>(configs.size()));
}

TEST(SixFeaturesAppendix, PaperClaimThatAnglesIgnoreTranslationFailsForTiltedTargets) {
  // Eq 9 claims theta_x, theta_y, theta_z depend on rotation only. With unequal depths (a
  // target not parallel to the image plane) translation changes them.
  const Points4 s = table2(1, 0);  // Test 2 initial: strong perspective
  Matrix6d A;
  sixFeatureInteraction(s, Vector4d(0.35, 0.40, 0.45, 0.40), A);
  EXPECT_GT((A.bottomLeftCorner<3, 3>().cwiseAbs().maxCoeff()), 0.05);
}

TEST(SixFeatures, ProjectAndBackProjectAreInverse) {
  std::mt19937_64 rng(1);
  const Points4 s = randomQuad(rng);
  const Vector4d Z(0.3, 0.4, 0.5, 0.6);
  const Points3x4 cP = backProject(s, Z);
  EXPECT_LT((projectPoints(cP) - s).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((cP.row(2).transpose() - Z).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(minEdgeLength(s), std::min({(s.col(1) - s.col(0)).norm(), (s.col(2) - s.col(1)).norm(),
                                          (s.col(3) - s.col(2)).norm(), (s.col(0) - s.col(3)).norm()}),
              1e-15);
}
