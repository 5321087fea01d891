#include "vservo/robots/i4r.hpp"
#include "vservo/core/units.hpp"

#include <cmath>
#include <limits>

#include <Eigen/LU>

namespace vservo {

std::array<I4rLeg, 4> defaultI4rLegs() {
  const double mm = 1e-3;
  const Vector3d x = Vector3d::UnitX(), y = Vector3d::UnitY();
  std::array<I4rLeg, 4> legs;
  legs[0] = {Vector3d(300, 300, 0) * mm, y, x, Vector3d(100, 100, 0) * mm, 1.0};
  legs[1] = {Vector3d(-300, 300, 0) * mm, -y, -x, Vector3d(-100, 100, 0) * mm, 1.0};
  legs[2] = {Vector3d(300, -300, 0) * mm, y, x, Vector3d(100, -100, 0) * mm, 0.0};
  legs[3] = {Vector3d(-300, -300, 0) * mm, -y, -x, Vector3d(-100, -100, 0) * mm, 0.0};
  return legs;
}

std::string I4rModel::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(l)) return "l: arm length must be > 0";
  if (!positive(L)) return "L: forearm length must be > 0";
  if (!positive(H)) return "H: parallelogram width must be > 0";
  if (!positive(R)) return "R: rod radius must be > 0";
  if (!positive(K)) return "K: rack-and-pinion ratio must be > 0";
  if (!positive(gamma)) return "gamma: must be > 0";
  if (!std::isfinite(q_min) || !std::isfinite(q_max) || !(q_min < q_max))
    return "joint_range: q_min must be < q_max";
  for (int i = 0; i < 4; ++i) {
    const I4rLeg& g = legs[i];
    const std::string leg = "legs[" + std::to_string(i) + "].";
    if (!g.P.allFinite() || !g.EB.allFinite()) return leg + "P: must be finite";
    if (std::abs(g.z_p.norm() - 1.0) > 1e-9) return leg + "z_p: must be a unit vector";
    if (std::abs(g.e1.norm() - 1.0) > 1e-9) return leg + "x0: must be a unit vector";
    if (std::abs(g.z_p.dot(g.e1)) > 1e-9) return leg + "x0: must be orthogonal to z_p";
    if (g.eps != 0.0 && g.eps != 1.0) return leg + "eps: must be 0 or 1";
  }
  if (legs[0].eps != legs[1].eps || legs[2].eps != legs[3].eps)
    return "legs: eps must be equal for legs 1 and 2 and for legs 3 and 4 (B_1 - B_2 is rigid)";
  // The attachment-point reconstruction (eq 24) relies on these relations.
  const Vector3d gx = gamma * Vector3d::UnitX();
  if ((legs[0].EB - legs[1].EB - gx).norm() > 1e-9)
    return "gamma: EB_1 - EB_2 must equal gamma x_b";
  if ((legs[2].EB - legs[3].EB - gx).norm() > 1e-9)
    return "gamma: EB_3 - EB_4 must equal gamma x_b";
  if ((legs[0].z_p + legs[1].z_p).norm() > 1e-9 || (legs[2].z_p + legs[3].z_p).norm() > 1e-9)
    return "legs: z_p of legs 2 and 4 must be opposite to legs 1 and 3";
  return {};
}

namespace {
bool validLeg(int i) { return i >= 0 && i < 4; }
}  // namespace

Vector3d armDirection(const I4rModel& m, int i, double q) {
  if (!validLeg(i)) return Vector3d::Constant(kNaN);
  const I4rLeg& g = m.legs[i];
  return std::cos(q) * g.e1 + std::sin(q) * g.z_p.cross(g.e1);
}

Vector3d armTip(const I4rModel& m, int i, double q) {
  if (!validLeg(i)) return Vector3d::Constant(kNaN);
  return m.legs[i].P + m.l * armDirection(m, i, q);
}

Vector3d plateAttachment(const I4rModel& m, int i, const I4rPose& pose) {
  if (!validLeg(i)) return Vector3d::Constant(kNaN);
  const I4rLeg& g = m.legs[i];
  return pose.E + g.EB - g.eps * m.K * pose.theta * Vector3d::UnitX();
}

Rod rod(const I4rModel& m, int i, int j, double q, const I4rPose& pose) {
  if (!validLeg(i) || (j != 0 && j != 1)) return {Vector3d::Constant(kNaN), Vector3d::Constant(kNaN)};
  const double s = j == 0 ? -0.5 : 0.5;
  const Vector3d off = s * m.H * m.legs[i].z_p;
  return {armTip(m, i, q) + off, plateAttachment(m, i, pose) + off};
}

IkStatus inverseKinematics(const I4rModel& m, const I4rPose& pose, JointVector4& q) {
  if (!pose.E.allFinite() || !std::isfinite(pose.theta) || !m.validate().empty()) return IkStatus::InvalidInput;
  bool limit = false;
  for (int i = 0; i < 4; ++i) {
    const I4rLeg& g = m.legs[i];
    const Vector3d D = plateAttachment(m, i, pose) - g.P;
    // |D - l x(q)|^2 = L^2  <=>  a cos q + b sin q = c
    const double a = D.dot(g.e1), b = D.dot(g.z_p.cross(g.e1));
    const double c = (D.squaredNorm() + m.l * m.l - m.L * m.L) / (2.0 * m.l);
    const double r = std::hypot(a, b);
    if (!(r > 0.0) || std::abs(c) > r) return IkStatus::OutOfReach;
    q(i) = std::atan2(b, a) - std::acos(c / r);
    // Map to the branch's representative closest to the joint range centre.
    const double centre = 0.5 * (m.q_min + m.q_max);
    q(i) = centre + std::remainder(q(i) - centre, kTwoPi);
    if (q(i) < m.q_min || q(i) > m.q_max) limit = true;
  }
  return limit ? IkStatus::OutsideJointLimits : IkStatus::Ok;
}

FkResult forwardKinematics(const I4rModel& m, const JointVector4& q, const I4rPose& guess,
                           double tolerance, int max_iter) {
  FkResult res;
  res.pose = guess;
  // NaN in, no solution out (std::max below would drop a NaN residual and call it converged).
  if (!q.allFinite() || !guess.E.allFinite() || !std::isfinite(guess.theta)) {
    res.residual = kNaN;
    return res;
  }
  Vector3d A[4];
  for (int i = 0; i < 4; ++i) A[i] = armTip(m, i, q(i));
  const Vector3d xb = Vector3d::UnitX();
  for (int it = 0; it <= max_iter; ++it) {
    Eigen::Vector4d f;
    Eigen::Matrix4d J;
    double worst = 0.0;
    for (int i = 0; i < 4; ++i) {
      const Vector3d d = plateAttachment(m, i, res.pose) - A[i];
      f(i) = d.squaredNorm() - m.L * m.L;
      const double r = std::abs(d.norm() - m.L);
      worst = std::isnan(worst) || std::isnan(r) ? kNaN : std::max(worst, r);
      J.block<1, 3>(i, 0) = 2.0 * d.transpose();
      J(i, 3) = -2.0 * m.legs[i].eps * m.K * d.dot(xb);
    }
    res.iterations = it;
    res.residual = worst;
    if (!std::isfinite(worst)) return res;
    if (worst < tolerance) {
      res.converged = true;
      double up = 0.0;
      for (int i = 0; i < 4; ++i) up += (plateAttachment(m, i, res.pose) - A[i]).z();
      res.assembly = up < 0.0 ? I4rAssembly::Below : I4rAssembly::Above;
      return res;
    }
    if (it == max_iter) break;
    // The 4x4 closure Jacobian's inverse in closed form (Eigen's cofactor formula), singular when
    // |det J| is below 1e-13 of Hadamard's bound (the product of its row norms), i.e. when its
    // rows are that close to linearly dependent. This replaced a full-pivoting LU, several times
    // slower at the 1 kHz of the simulation.
    Eigen::Matrix4d Jinv;
    double det = 0.0;
    bool invertible = false;
    J.computeInverseAndDetWithCheck(Jinv, det, invertible, 0.0);
    const double hadamard = J.rowwise().norm().prod();
    if (!invertible || !(std::abs(det) > 1e-13 * hadamard)) return res;
    const Eigen::Vector4d step = Jinv * f;
    res.pose.E -= step.head<3>();
    res.pose.theta -= step(3);
  }
  return res;
}

I4rPose workingModeGuess(const I4rModel& m, const JointVector4& q) {
  I4rPose g;
  Vector3d mean = Vector3d::Zero();
  for (int i = 0; i < 4; ++i) mean += armTip(m, i, q(i)) - m.legs[i].EB;
  g.E = mean / 4.0 - m.L * Vector3d::UnitZ();
  g.theta = 0.0;
  return g;
}

FkResult forwardKinematics(const I4rModel& m, const JointVector4& q) {
  return forwardKinematics(m, q, workingModeGuess(m, q));
}

Eigen::Matrix<double, 3, 4> plateInteraction(double eps, double K, const Vector3d& x_b) {
  Eigen::Matrix<double, 3, 4> G;
  G.leftCols<3>().setIdentity();
  G.col(3) = -eps * K * x_b;
  return G;
}

Eigen::Matrix<double, 1, 4> inverseDifferentialRow(double eps, double K, double l, const Vector3d& u,
                                                   const Vector3d& y_p, const Vector3d& x_b) {
  Eigen::Matrix<double, 1, 4> D;
  const double den = l * y_p.dot(u);
  D.head<3>() = u.transpose() / den;
  D(3) = -eps * K * u.dot(x_b) / den;
  return D;
}

Eigen::Matrix<double, 3, 4> legDirectionInteraction(double eps, double K, double L, const Vector3d& u,
                                                    const Vector3d& y_p, const Vector3d& x_b) {
  const Matrix3d P = Matrix3d::Identity() - y_p * u.transpose() / y_p.dot(u);
  return (P * plateInteraction(eps, K, x_b)) / L;
}

Eigen::Matrix4d inverseDifferentialModel(const I4rModel& m, const JointVector4& q, const I4rPose& pose) {
  Eigen::Matrix4d D;
  for (int i = 0; i < 4; ++i) {
    const Vector3d x = armDirection(m, i, q(i));
    const Vector3d u = (plateAttachment(m, i, pose) - armTip(m, i, q(i))) / m.L;
    const Vector3d y = m.legs[i].z_p.cross(x);
    D.row(i) = inverseDifferentialRow(m.legs[i].eps, m.K, m.l, u, y, Vector3d::UnitX());
  }
  return D;
}

}  // namespace vservo
