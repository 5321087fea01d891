// The I4R model, its leg-edge interaction matrices and the sensorless leg-edge IBVS.
#include <cmath>
#include <fstream>
#include <regex>
#include <numbers>
#include <sstream>

#include "test_helpers.hpp"
#include "vservo/control/leg_edge_ibvs.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"
#include "vservo/experiments/i4r.hpp"
#include "vservo/experiments/trajectory_log.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/io/results.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/robots/i4r.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/simulation/rod_cameras.hpp"

using namespace vservo;
using vservo::testing::numericJacobian;
using vservo::testing::relativeError;

namespace {

Pose lookingDown() {
  Pose cMb = Pose::Identity();
  cMb.linear() = Vector3d(1, -1, -1).asDiagonal();
  return cMb;
}
CameraIntrinsics notesCamera() { return {600, 600, 512, 384, 1024, 768}; }

/// A pose of the end effector from a 4-vector (x, y, z in metres, theta in rad), base frame.
I4rPose poseOf(const Eigen::Vector4d& p) { return {p.head<3>(), p(3)}; }

/// Reduced twist in the camera frame from a base-frame pose rate (E_dot, theta_dot).
Eigen::Vector4d cameraTwist(const Pose& cMb, const Eigen::Vector4d& rate_b) {
  Eigen::Vector4d V;
  V.head<3>() = cMb.linear() * rate_b.head<3>();
  V(3) = rate_b(3);
  return V;
}

/// Random pose inside the notes' well-conditioned box.
I4rPose randomPose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  return {Vector3d(0.2 * u(rng), 0.1 * u(rng), -0.975 + 0.125 * u(rng)), 45 * kRadPerDeg * u(rng)};
}

/// Camera-frame rod geometry of the true robot (B on the axis, unit u) at a pose.
void rodInCamera(const I4rModel& m, const Pose& cMb, int i, int j, const I4rPose& pose, Vector3d& B, Vector3d& u) {
  JointVector4 q;
  EXPECT_EQ(inverseKinematics(m, pose, q), IkStatus::Ok);
  const Rod r = rod(m, i, j, q(i), pose);
  B = cMb * r.B;
  u = cMb.linear() * (r.B - r.A).normalized();
}

/// Perfect measurement of the true robot at a pose.
LegEdgeMeasurement measure(const I4rModel& m, const CameraIntrinsics& cam, const Pose& cMb, const I4rPose& pose) {
  JointVector4 q;
  EXPECT_NE(inverseKinematics(m, pose, q), IkStatus::OutOfReach);
  LegEdgeMeasurement meas;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 2; ++j) {
      const RodImage img = imageRod(m, cam, cMb, i, j, q(i), pose);
      for (int e = 0; e < 2; ++e) {
        meas.pixel_lines[LegEdgeMeasurement::index(i, j, e)] = img.p[e];
        meas.valid[LegEdgeMeasurement::index(i, j, e)] = img.exists;
      }
    }
  return meas;
}

I4rTask paperTask() {
  const Scenario sc = loadScenario(std::string(VSERVO_SOURCE_DIR) + "/scenarios/i4r_paper.yaml");
  return std::get<I4rTask>(sc.task);
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// Cylinder edges (eq 1) and their velocity (eq 32-33), pixel lines (eq 29, 31).

TEST(CylinderEdge, ClosedFormSatisfiesConstraintsAndIsTangentToTheCylinder) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 20; ++k) {
    const Vector3d B(u(rng), u(rng), 1.5 + u(rng));
    const Vector3d dir = Vector3d(u(rng), u(rng), u(rng)).normalized();
    const double R = 0.01 + 0.02 * std::abs(u(rng));
    Vector3d n1, n2;
    ASSERT_TRUE(cylinderEdges(B, dir, R, n1, n2));
    for (const Vector3d& n : {n1, n2}) {
      EXPECT_NEAR(n.norm(), 1.0, 1e-14);
      EXPECT_NEAR(n.dot(dir), 0.0, 1e-14);
      EXPECT_NEAR(n.dot(B), -R, 1e-14);
      // Tangent plane through the optical centre: the whole cylinder lies in n.p <= 0 and
      // touches it (sampled surface, max of n.p ~ 0).
      const Vector3d a = dir.unitOrthogonal(), b = dir.cross(a);
      double best = -1e9;
      for (int s = 0; s < 3600; ++s) {
        const double phi = kTwoPi * s / 3600.0;
        const Vector3d p = B + R * (std::cos(phi) * a + std::sin(phi) * b) + 0.3 * dir;
        best = std::max(best, n.dot(p));
      }
      EXPECT_LE(best, 1e-12);
      EXPECT_GT(best, -R * 1e-5);
    }
    // Labelling: n1 x n2 = (2 R c / d^2) u.
    const Vector3d B0 = B - dir * dir.dot(B);
    const double d2 = B0.squaredNorm(), c = std::sqrt(d2 - R * R);
    EXPECT_LT((n1.cross(n2) - (2 * R * c / d2) * dir).norm(), 1e-14);
  }
}

TEST(CylinderEdge, NoEdgesWhenTheOpticalCentreIsWithinTheRadius) {
  Vector3d n1 = Vector3d::Constant(7), n2 = n1;
  EXPECT_FALSE(cylinderEdges(Vector3d(0.005, 0, 1), Vector3d(0, 0, 1), 0.01, n1, n2));
  EXPECT_EQ(n1, Vector3d::Constant(7));
}

TEST(CylinderEdge, QAndRGiveTheEdgeVelocityFiniteDifferences) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 20; ++k) {
    const Vector3d B(u(rng), u(rng), 1.5 + u(rng));
    const Vector3d dir = Vector3d(u(rng), u(rng), u(rng)).normalized();
    const double R = 0.01;
    const Vector3d Bd(u(rng), u(rng), u(rng));
    Vector3d ud(u(rng), u(rng), u(rng));
    ud -= dir * dir.dot(ud);
    for (int e = 0; e < 2; ++e) {
      auto edge = [&](double t) {
        Vector3d n1, n2;
        const Vector3d ut = (dir + t * ud).normalized();
        cylinderEdges(B + t * Bd, ut, R, n1, n2);
        return e == 0 ? n1 : n2;
      };
      const double h = 1e-7;
      const Vector3d fd = (edge(h) - edge(-h)) / (2 * h);
      Matrix3d Q, Rm;
      edgeVelocityMatrices(edge(0), dir, B, Q, Rm);
      const Vector3d an = Q * Bd + Rm * ud;
      EXPECT_LT((an - fd).norm(), 1e-6 * std::max(1.0, fd.norm())) << "edge " << e;
    }
  }
}

TEST(CylinderEdge, PixelLineJacobianMatchesFiniteDifferences) {
  const Matrix3d K = notesCamera().K();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 20; ++k) {
    const Vector3d n = Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Eigen::MatrixXd fd = numericJacobian([&](const Vector3d& v) -> Eigen::VectorXd { return pixelLine(K, v); }, n, 1e-7);
    const Matrix3d J = pixelLineJacobian(K, pixelLine(K, n));
    // The Jacobian is defined for unit-norm motions (n_dot orthogonal to n): compare on that plane.
    const Matrix3d P = Matrix3d::Identity() - n * n.transpose();
    EXPECT_LT(relativeError(J * P, fd * P), 1e-6);
    // The K^T variant printed in the paper is wrong by orders of magnitude.
    const Matrix3d wrong = (K.transpose() * pixelLine(K, n)).norm() *
                           (Matrix3d::Identity() - pixelLine(K, n) * pixelLine(K, n).transpose()) * K.transpose();
    EXPECT_GT(relativeError(wrong * P, fd * P), 100.0);
  }
  // Round trip pixel line <-> camera normal.
  const Vector3d n = Vector3d(0.3, -0.2, 0.9).normalized();
  EXPECT_LT((cameraNormal(K, pixelLine(K, n)) - n).norm(), 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Kinematics (eq 2-20).

TEST(I4rKinematics, DefaultGeometryIsValid) { EXPECT_EQ(I4rModel::defaultGeometry().validate(), ""); }

TEST(I4rKinematics, InverseThenForwardKinematicsReturnsThePose) {
  const I4rModel m = I4rModel::defaultGeometry();
  std::mt19937_64 rng(4);
  for (int k = 0; k < 200; ++k) {
    const I4rPose p = randomPose(rng);
    JointVector4 q;
    ASSERT_EQ(inverseKinematics(m, p, q), IkStatus::Ok);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR((plateAttachment(m, i, p) - armTip(m, i, q(i))).norm(), m.L, 1e-12);
    const FkResult fk = forwardKinematics(m, q, {Vector3d(0, 0, -0.95), 0.0});
    ASSERT_TRUE(fk.converged);
    EXPECT_LT((fk.pose.E - p.E).norm(), 1e-9);
    EXPECT_NEAR(fk.pose.theta, p.theta, 1e-9);
  }
}

TEST(I4rKinematics, InverseKinematicsOfTheStartPoseIsInsideTheJointRange) {
  const I4rModel m = I4rModel::defaultGeometry();
  JointVector4 q;
  ASSERT_EQ(inverseKinematics(m, {Vector3d(0, 0, -0.95), 0.0}, q), IkStatus::Ok);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(q(i) / kRadPerDeg, 22.46, 0.01);  // symmetric start
}

TEST(I4rKinematics, UnreachablePoseReportsOutOfReach) {
  const I4rModel m = I4rModel::defaultGeometry();
  JointVector4 q;
  EXPECT_EQ(inverseKinematics(m, {Vector3d(0, 0, -2.0), 0.0}, q), IkStatus::OutOfReach);
  // Reachable, but leg 1's arm would have to rise to -34 deg (range starts at -30 deg).
  EXPECT_EQ(inverseKinematics(m, {Vector3d(0, 0, -0.6), 0.0}, q), IkStatus::OutsideJointLimits);
  EXPECT_LT(q(0), m.q_min);
}

TEST(I4rKinematics, ForwardKinematicsReportsFailureForImpossibleJoints) {
  // Rods of 5 cm cannot join arm tips 1.4 m apart: no pose closes the four chains.
  I4rModel m = I4rModel::defaultGeometry();
  m.L = 0.05;
  const FkResult fk = forwardKinematics(m, JointVector4::Zero(), {Vector3d(0, 0, -0.05), 0.0}, 1e-12, 30);
  EXPECT_FALSE(fk.converged);
  EXPECT_GT(fk.residual, 0.1);
}

TEST(I4rKinematics, PlateInteractionGMatchesFiniteDifferences) {
  const I4rModel m = I4rModel::defaultGeometry();
  const Eigen::Vector4d p0(0.05, -0.03, -0.97, 0.2);
  for (int i = 0; i < 4; ++i) {
    const Eigen::MatrixXd fd = numericJacobian(
        [&](const Eigen::Vector4d& p) -> Eigen::VectorXd { return plateAttachment(m, i, poseOf(p)); }, p0);
    EXPECT_LT(relativeError(plateInteraction(m.legs[i].eps, m.K, Vector3d::UnitX()), fd), 1e-8);
  }
}

TEST(I4rKinematics, InverseDifferentialModelMatchesFiniteDifferencesOfInverseKinematics) {
  const I4rModel m = I4rModel::defaultGeometry();
  const Pose cMb = lookingDown();
  std::mt19937_64 rng(5);
  for (int k = 0; k < 10; ++k) {
    const I4rPose p = randomPose(rng);
    const Eigen::Vector4d p0(p.E.x(), p.E.y(), p.E.z(), p.theta);
    const Eigen::MatrixXd fd = numericJacobian(
        [&](const Eigen::Vector4d& x) -> Eigen::VectorXd {
          JointVector4 q;
          inverseKinematics(m, poseOf(x), q);
          return q;
        },
        p0);
    JointVector4 q;
    inverseKinematics(m, p, q);
    EXPECT_LT(relativeError(inverseDifferentialModel(m, q, p), fd), 1e-6);
    // The same model in the camera frame (how the controller uses it), V in the camera frame.
    Eigen::Matrix4d Dc;
    for (int i = 0; i < 4; ++i) {
      const Vector3d x = cMb.linear() * armDirection(m, i, q(i));
      const Vector3d u = cMb.linear() * (plateAttachment(m, i, p) - armTip(m, i, q(i))) / m.L;
      const Vector3d y = (cMb.linear() * m.legs[i].z_p).cross(x);
      Dc.row(i) = inverseDifferentialRow(m.legs[i].eps, m.K, m.l, u, y, cMb.linear() * Vector3d::UnitX());
    }
    Eigen::Matrix4d Tcb = Eigen::Matrix4d::Identity();  // V_c = Tcb * rate_b
    Tcb.topLeftCorner<3, 3>() = cMb.linear();
    EXPECT_LT(relativeError(Dc * Tcb, fd), 1e-6);
  }
}

TEST(I4rKinematics, LegDirectionInteractionMMatchesFiniteDifferences) {
  const I4rModel m = I4rModel::defaultGeometry();
  const Pose cMb = lookingDown();
  const Eigen::Vector4d p0(-0.08, 0.04, -1.02, -0.3);
  for (int i = 0; i < 4; ++i) {
    const Eigen::MatrixXd fd = numericJacobian(
        [&](const Eigen::Vector4d& x) -> Eigen::VectorXd {
          Vector3d B, u;
          rodInCamera(m, cMb, i, 0, poseOf(x), B, u);
          return u;
        },
        p0);
    JointVector4 q;
    inverseKinematics(m, poseOf(p0), q);
    const Vector3d u = cMb.linear() * (plateAttachment(m, i, poseOf(p0)) - armTip(m, i, q(i))) / m.L;
    const Vector3d y = (cMb.linear() * m.legs[i].z_p).cross(cMb.linear() * armDirection(m, i, q(i)));
    const Eigen::Matrix<double, 3, 4> M =
        legDirectionInteraction(m.legs[i].eps, m.K, m.L, u, y, cMb.linear() * Vector3d::UnitX());
    Eigen::Matrix4d Tcb = Eigen::Matrix4d::Identity();
    Tcb.topLeftCorner<3, 3>() = cMb.linear();
    EXPECT_LT(relativeError(M * Tcb, fd), 1e-6) << "leg " << i;
  }
}

// ---------------------------------------------------------------------------------------------
// Vision replaces joint sensors (eq 19-26) and the edge interaction (eq 27-37).

TEST(LegEdgeReconstruction, NoiseFreeReconstructionIsExact) {
  const I4rModel m = I4rModel::defaultGeometry();
  const Pose cMb = lookingDown();
  const CameraIntrinsics cam = notesCamera();
  std::mt19937_64 rng(6);
  for (RodsUsed rods : {RodsUsed::One, RodsUsed::Both}) {
    LegEdgeSettings s;
    s.rods = rods;
    LegEdgeIbvs ctl({m, cam, cMb}, s);
    for (int k = 0; k < 20; ++k) {
      const I4rPose p = randomPose(rng);
      ASSERT_EQ(ctl.reconstruct(measure(m, cam, cMb, p)), StepStatus::Ok);
      JointVector4 q;
      inverseKinematics(m, p, q);
      for (int i = 0; i < 4; ++i) {
        Vector3d B, u;
        rodInCamera(m, cMb, i, 0, p, B, u);
        EXPECT_LT((ctl.reconstruction().u[i] - u).norm(), 1e-12);
        EXPECT_LT((ctl.reconstruction().B1[i] - B).norm(), 1e-9);
        EXPECT_LT((ctl.reconstruction().x_p[i] - cMb.linear() * armDirection(m, i, q(i))).norm(), 1e-9);
      }
    }
  }
}

namespace {
/// Edge normals (camera frame, all 16) of the true robot at pose x = (E, theta).
Eigen::VectorXd allEdges(const I4rModel& m, const Pose& cMb, const Eigen::Vector4d& x) {
  Eigen::VectorXd out(48);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 2; ++j) {
      Vector3d B, u, n1, n2;
      rodInCamera(m, cMb, i, j, poseOf(x), B, u);
      cylinderEdges(B, u, m.R, n1, n2);
      out.segment<3>(3 * LegEdgeMeasurement::index(i, j, 0)) = n1;
      out.segment<3>(3 * LegEdgeMeasurement::index(i, j, 1)) = n2;
    }
  return out;
}
}  // namespace

TEST(LegEdgeInteraction, CameraFrameEdgeInteractionMatchesFiniteDifferences) {
  // c_L = Q G + R M, built by the controller from the reconstruction, against d n / d(pose).
  const I4rModel m = I4rModel::defaultGeometry();
  const Pose cMb = lookingDown();
  const CameraIntrinsics cam = notesCamera();
  const Eigen::Vector4d x0(0.1, 0.03, -1.0, 0.25);
  LegEdgeSettings s;
  s.rods = RodsUsed::Both;
  s.error_frame = EdgeErrorFrame::Camera;
  LegEdgeIbvs ctl({m, cam, cMb}, s);
  // With the desired edges equal to the current ones N = -[n*]x c_L; recover c_L from N with
  // n* . c_L = 0 (unit normals): c_L = [n*]x N.
  const LegEdgeMeasurement meas = measure(m, cam, cMb, poseOf(x0));
  ctl.setDesired(meas);
  Vector4d V;
  JointVector4 qd;
  ASSERT_EQ(ctl.step(meas, V, qd), StepStatus::Ok);
  const Eigen::MatrixXd fd = numericJacobian([&](const Eigen::Vector4d& x) { return allEdges(m, cMb, x); }, x0);
  Eigen::Matrix4d Tcb = Eigen::Matrix4d::Identity();
  Tcb.topLeftCorner<3, 3>() = cMb.linear();
  for (int k = 0; k < 16; ++k) {
    const int idx = ctl.usedEdge(k);
    const Vector3d n = allEdges(m, cMb, x0).segment<3>(3 * idx);
    const Eigen::Matrix<double, 3, 4> cL = skew(n) * ctl.interactionMatrix().middleRows<3>(3 * k);
    EXPECT_LT(relativeError(cL * Tcb, fd.middleRows(3 * idx, 3)), 1e-6) << "edge " << idx;
  }
}

TEST(LegEdgeInteraction, ErrorInteractionNMatchesFiniteDifferencesInBothFrames) {
  const I4rModel m = I4rModel::defaultGeometry();
  const Pose cMb = lookingDown();
  const CameraIntrinsics cam = notesCamera();
  const Eigen::Vector4d x0(-0.05, 0.06, -0.93, -0.15), xs(0.1, 0.0, -1.0, 0.2);
  Eigen::Matrix4d Tcb = Eigen::Matrix4d::Identity();
  Tcb.topLeftCorner<3, 3>() = cMb.linear();
  for (EdgeErrorFrame frame : {EdgeErrorFrame::Camera, EdgeErrorFrame::Pixel}) {
    for (RodsUsed rods : {RodsUsed::One, RodsUsed::Both}) {
      LegEdgeSettings s;
      s.rods = rods;
      s.error_frame = frame;
      LegEdgeIbvs ctl({m, cam, cMb}, s);
      ctl.setDesired(measure(m, cam, cMb, poseOf(xs)));
      auto error = [&](const Eigen::Vector4d& x) -> Eigen::VectorXd {
        Vector4d V;
        JointVector4 qd;
        ctl.step(measure(m, cam, cMb, poseOf(x)), V, qd);
        return ctl.error();
      };
      const Eigen::MatrixXd fd = numericJacobian(error, x0, 1e-7);
      error(x0);
      EXPECT_LT(relativeError(ctl.interactionMatrix() * Tcb, fd), 1e-6)
          << (frame == EdgeErrorFrame::Pixel ? "pixel" : "camera") << " frame, "
          << (rods == RodsUsed::Both ? "both rods" : "one rod");
    }
  }
}

TEST(LegEdgeIbvs, MissingEdgeGivesFeatureLostAndZeroCommand) {
  const I4rModel m = I4rModel::defaultGeometry();
  const Pose cMb = lookingDown();
  const CameraIntrinsics cam = notesCamera();
  LegEdgeIbvs ctl({m, cam, cMb}, {});
  ctl.setDesired(measure(m, cam, cMb, {Vector3d(0.1, 0.0, -1.0), 0.1}));
  LegEdgeMeasurement meas = measure(m, cam, cMb, {Vector3d(0, 0, -0.95), 0.0});
  meas.valid[LegEdgeMeasurement::index(2, 1, 0)] = false;
  Vector4d V = Vector4d::Constant(1);
  JointVector4 qd = JointVector4::Constant(1);
  EXPECT_EQ(ctl.step(meas, V, qd), StepStatus::FeatureLost);
  EXPECT_TRUE(V.isZero());
  EXPECT_TRUE(qd.isZero());
}

TEST(LegEdgeIbvs, NanEdgeGivesNotFiniteAndZeroCommand) {
  const I4rModel m = I4rModel::defaultGeometry();
  const Pose cMb = lookingDown();
  const CameraIntrinsics cam = notesCamera();
  LegEdgeIbvs ctl({m, cam, cMb}, {});
  ctl.setDesired(measure(m, cam, cMb, {Vector3d(0.1, 0.0, -1.0), 0.1}));
  LegEdgeMeasurement meas = measure(m, cam, cMb, {Vector3d(0, 0, -0.95), 0.0});
  meas.pixel_lines[5](1) = kNaN;
  Vector4d V = Vector4d::Constant(1);
  JointVector4 qd = JointVector4::Constant(1);
  EXPECT_EQ(ctl.step(meas, V, qd), StepStatus::NotFinite);
  EXPECT_TRUE(V.isZero() && qd.isZero());
}

TEST(LegEdgeIbvs, DegenerateAttachmentSystemGivesSingularAndZeroCommand) {
  // Every edge of legs 1 and 2 made parallel: the 4x3 (8x3) least-squares system has rank 1.
  const I4rModel m = I4rModel::defaultGeometry();
  const Pose cMb = lookingDown();
  const CameraIntrinsics cam = notesCamera();
  for (RodsUsed rods : {RodsUsed::One, RodsUsed::Both}) {
    LegEdgeSettings s;
    s.rods = rods;
    LegEdgeIbvs ctl({m, cam, cMb}, s);
    ctl.setDesired(measure(m, cam, cMb, {Vector3d(0.1, 0.0, -1.0), 0.1}));
    LegEdgeMeasurement meas = measure(m, cam, cMb, {Vector3d(0, 0, -0.95), 0.0});
    const Vector3d a = meas.pixel_lines[0], b = meas.pixel_lines[1];
    for (int leg : {0, 1})
      for (int j = 0; j < 2; ++j) {
        meas.pixel_lines[LegEdgeMeasurement::index(leg, j, 0)] = a;
        meas.pixel_lines[LegEdgeMeasurement::index(leg, j, 1)] = (a + 1e-9 * b).normalized();
      }
    Vector4d V = Vector4d::Constant(1);
    JointVector4 qd = JointVector4::Constant(1);
    EXPECT_EQ(ctl.step(meas, V, qd), StepStatus::Singular);
    EXPECT_TRUE(V.isZero() && qd.isZero() && V.allFinite());
  }
}

TEST(LegEdgeIbvs, RodThroughTheOpticalCentreHasNoEdgesAndIsReportedLost) {
  // Camera placed on the axis of rod 1 of leg 1: that rod has no edges.
  const I4rModel m = I4rModel::defaultGeometry();
  const CameraIntrinsics cam = notesCamera();
  const I4rPose p{Vector3d(0, 0, -0.95), 0.0};
  JointVector4 q;
  inverseKinematics(m, p, q);
  const Rod r = rod(m, 0, 0, q(0), p);
  const Vector3d u = (r.B - r.A).normalized();
  Pose bMc = Pose::Identity();
  bMc.translation() = r.A - 0.3 * u;  // 0.3 m before A on the rod's axis, looking along it
  bMc.linear() = Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), u).toRotationMatrix();
  const Pose cMb = bMc.inverse();
  const RodImage img = imageRod(m, cam, cMb, 0, 0, q(0), p);
  EXPECT_FALSE(img.exists);
  LegEdgeIbvs ctl({m, cam, lookingDown()}, {});
  ctl.setDesired(measure(m, cam, lookingDown(), p));
  const LegEdgeMeasurement meas = measure(m, cam, cMb, p);
  Vector4d V;
  JointVector4 qd;
  EXPECT_EQ(ctl.step(meas, V, qd), StepStatus::FeatureLost);
  EXPECT_TRUE(V.isZero() && qd.isZero());
}

// ---------------------------------------------------------------------------------------------
// Closed loop.

namespace {
double fitSlope(const TrajectoryLog& log, const std::string& col, double t0, double t1) {
  const std::size_t ct = log.columnIndex("time_s"), cy = log.columnIndex(col);
  double n = 0, st = 0, sy = 0, stt = 0, sty = 0;
  for (std::size_t r = 0; r < log.rows(); ++r) {
    const double t = log.at(r, ct), y = log.at(r, cy);
    if (t < t0 || t > t1 || !(y > 0)) continue;
    const double ly = std::log(y);
    n += 1, st += t, sy += ly, stt += t * t, sty += t * ly;
  }
  return (n * sty - st * sy) / (n * stt - st * st);
}
}  // namespace

TEST(I4rClosedLoop, NoiseFreePaperTaskReachesTheGoalWithEdgeErrorsDecayingAtTwiceLambda) {
  for (RodsUsed rods : {RodsUsed::Both, RodsUsed::One}) {
    I4rTask t = paperTask();
    t.controller.rods = rods;
    const RunResult r = runI4r(t);
    ASSERT_EQ(r.summary.status, RunStatus::Converged);
    EXPECT_LT(r.summary.final_position_error_m, 1e-4);
    EXPECT_LT(r.summary.final_rotation_error_deg, 0.01);
    // Every e^T e decays at 2 lambda once the error is in the linear regime (t >= 4/lambda).
    const double lambda = t.controller.lambda;
    const double t_end = r.summary.sim_time_s;
    for (int k = 0; k < t.controller.edgesUsed(); ++k) {
      const int idx = LegEdgeIbvs({t.calibration_error.apply(t.robot, t.camera, t.cMb)}, t.controller).usedEdge(k);
      const std::string col = "eTe_leg" + std::to_string(idx / 4 + 1) + "_rod" + std::to_string((idx / 2) % 2 + 1) +
                              "_edge" + std::to_string(idx % 2 + 1);
      const double rate = -fitSlope(r.trajectory, col, 4.0 / lambda, t_end - 1.0);
      EXPECT_NEAR(rate, 2 * lambda, 0.05 * 2 * lambda) << col;
    }
  }
}

TEST(I4rClosedLoop, SameSeedSameNoisyRunDifferentSeedDifferentRun) {
  I4rTask t = paperTask();
  t.edge_noise_max_rad = 0.2 * kRadPerDeg;
  t.stop.max_time_s = 3.0;
  t.stop.run_full_time = true;
  const RunResult a = runI4r(t), b = runI4r(t);
  t.seed += 1;
  const RunResult c = runI4r(t);
  EXPECT_EQ(trajectoryCsv(a.trajectory), trajectoryCsv(b.trajectory));
  EXPECT_NE(trajectoryCsv(a.trajectory), trajectoryCsv(c.trajectory));
}

TEST(I4rClosedLoop, SmallCalibrationErrorsStillConvergeToTheTaughtImage) {
  I4rTask t = paperTask();
  t.calibration_error.l = 0.002;
  t.calibration_error.L = -0.002;
  t.calibration_error.motor_points[1] = Vector3d(0.002, -0.001, 0.001);
  t.calibration_error.fx = 6.0;
  t.calibration_error.u0 = -3.0;
  t.calibration_error.camera_pose = poseFromTranslationRotationVector(Vector3d(0.002, 0, 0), Vector3d(0, 0, 0.3 * kRadPerDeg));
  t.stop.feature_error = 1e-8;
  const RunResult r = runI4r(t);
  EXPECT_EQ(r.summary.status, RunStatus::Converged);
  // The image error vanishes, so the robot reaches the goal it was shown.
  EXPECT_LT(r.summary.final_position_error_m, 1e-4);
}

TEST(I4rScenario, UnreachableGoalIsReportedAtLoad) {
  const std::string file = std::string(VSERVO_SOURCE_DIR) + "/scenarios/i4r_paper.yaml";
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  text.replace(text.find("E_mm: [150, 50, -1000]"), 22, "E_mm: [150, 50, -2500]");
  try {
    parseScenario(text, "bad.yaml");
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("goal: the pose is out of reach"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.yaml:"), std::string::npos);
  }
}

TEST(I4rScenario, MotorAxisCalibrationErrorsAreReadAndTheLoopStillConverges) {
  const std::string file = std::string(VSERVO_SOURCE_DIR) + "/scenarios/i4r_paper.yaml";
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string with_axes = std::regex_replace(
      text, std::regex("\nstop:"), "\ncalibration_error:\n  motor_axes_deg: [[0.5, 0, 0], [0, 0.5, 0]]\nstop:");
  const Scenario sc = parseScenario(with_axes, "axes.yaml");
  const I4rTask& t = std::get<I4rTask>(sc.task);
  EXPECT_NEAR(t.calibration_error.motor_axis_rotation[0].x(), 0.5 * kRadPerDeg, 1e-15);
  EXPECT_NEAR(t.calibration_error.motor_axis_rotation[1].y(), 0.5 * kRadPerDeg, 1e-15);
  EXPECT_EQ(runI4r(t).summary.status, RunStatus::Converged);
  const std::string three = std::regex_replace(
      text, std::regex("\nstop:"), "\ncalibration_error:\n  motor_axes_deg: [[0.5, 0, 0], [0, 0.5, 0], [0, 0, 1]]\nstop:");
  try {
    parseScenario(three, "bad.yaml");
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("calibration_error.motor_axes_deg: expected 2 rotation vectors"), std::string::npos)
        << e.what();
  }
}
