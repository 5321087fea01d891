#include "vservo/control/leg_edge_ibvs.hpp"

#include <array>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "vservo/core/error.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

std::string LegEdgeModel::validate() const {
  if (std::string why = kinematics.validate(); !why.empty()) return "kinematics." + why;
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (!cMb.matrix().allFinite()) return "camera_pose: must be finite";
  return {};
}

std::string LegEdgeSettings::validate() const {
  if (!std::isfinite(lambda) || lambda <= 0.0) return "lambda: must be a finite number > 0 (1/s)";
  if (std::string why = inverse.validate(); !why.empty()) return "inverse." + why;
  if (!(max_reconstruction_condition > 1.0)) return "max_reconstruction_condition: must be > 1";
  if (!(min_edge_separation > 0.0)) return "min_edge_separation: must be > 0";
  return {};
}

LegEdgeIbvs::LegEdgeIbvs(const LegEdgeModel& model, const LegEdgeSettings& settings)
    : model_(model),
      settings_(settings),
      n_edges_(settings.edgesUsed()),
      N_(MatrixN::Zero(3 * settings.edgesUsed(), 4)),
      e_(Eigen::VectorXd::Zero(3 * settings.edgesUsed())),
      solver_(3 * settings.edgesUsed(), settings.inverse) {
  if (std::string why = model.validate(); !why.empty()) throw InvalidArgument("LegEdgeModel: " + why);
  if (std::string why = settings.validate(); !why.empty())
    throw InvalidArgument("LegEdgeSettings: " + why);
  K_ = model.camera.K();
  const Matrix3d cRb = model.cMb.linear();
  x_b_ = cRb * Vector3d::UnitX();
  for (int i = 0; i < 4; ++i) {
    P_[i] = model.cMb * model.kinematics.legs[i].P;
    z_p_[i] = cRb * model.kinematics.legs[i].z_p;
  }
  int k = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < (settings.rods == RodsUsed::Both ? 2 : 1); ++j)
      for (int e = 0; e < 2; ++e) used_[k++] = LegEdgeMeasurement::index(i, j, e);
  Dinv_.setZero();
  x_.setZero();
  for (auto* arr : {&c_star_, &p_star_, &c_n_, &p_n_})
    for (auto& v : *arr) v.setZero();
}

StepStatus LegEdgeIbvs::readNormals(const LegEdgeMeasurement& m, std::array<Vector3d, 16>& c_n,
                                    std::array<Vector3d, 16>& p_n) const {
  for (int k = 0; k < n_edges_; ++k) {
    const int idx = used_[k];
    if (!m.valid[idx]) return StepStatus::FeatureLost;
    const Vector3d& p = m.pixel_lines[idx];
    if (!p.allFinite()) return StepStatus::NotFinite;
    const double norm = p.norm();
    if (!(norm > 0.0)) return StepStatus::FeatureLost;
    p_n[idx] = p / norm;
    c_n[idx] = cameraNormal(K_, p_n[idx]);
  }
  return StepStatus::Ok;
}

void LegEdgeIbvs::setDesired(const LegEdgeMeasurement& desired) {
  const StepStatus st = readNormals(desired, c_star_, p_star_);
  if (st != StepStatus::Ok)
    throw InvalidArgument(std::string("LegEdgeIbvs::setDesired: desired edges unusable (") +
                          std::string(toString(st)) + ")");
  has_desired_ = true;
}

StepStatus LegEdgeIbvs::solveAttachment(int a, int b) {
  // Unknown: B_b1 (rod 0 of leg b). Rod j of leg b: B_bj = B_b1 + j H z_pb. Leg a:
  // B_a1 = B_b1 + gamma x_b - H z_pa (eq 24), B_aj = B_a1 + j H z_pa. Each edge gives
  // n . B = -R, i.e. n . B_b1 = -R - n . offset.
  const I4rModel& km = model_.kinematics;
  const int rods = settings_.rods == RodsUsed::Both ? 2 : 1;
  Eigen::Matrix<double, 8, 3> A = Eigen::Matrix<double, 8, 3>::Zero();
  Eigen::Matrix<double, 8, 1> rhs = Eigen::Matrix<double, 8, 1>::Zero();
  int r = 0;
  for (int leg : {a, b}) {
    for (int j = 0; j < rods; ++j) {
      const Vector3d offset = leg == a ? Vector3d(km.gamma * x_b_ - km.H * z_p_[a] + j * km.H * z_p_[a])
                                       : Vector3d(j * km.H * z_p_[b]);
      for (int e = 0; e < 2; ++e) {
        const Vector3d& n = c_n_[LegEdgeMeasurement::index(leg, j, e)];
        A.row(r) = n.transpose();
        rhs(r) = -km.R - n.dot(offset);
        ++r;
      }
    }
  }
  // The condition of A from the closed-form eigenvalues of the 3x3 A^T A (sigma_i^2), the
  // least-squares solution from a Householder QR of A (both fixed size). This replaced a full
  // JacobiSVD of A (8x8 U): same solution to rounding, 4 times cheaper.
  const Matrix3d AtA = A.transpose() * A;
  Eigen::SelfAdjointEigenSolver<Matrix3d> eig;
  eig.computeDirect(AtA, Eigen::EigenvaluesOnly);
  const Vector3d& lam = eig.eigenvalues();  // ascending
  const double cond = lam(0) > 0.0 ? std::sqrt(lam(2) / lam(0)) : kInf;
  rec_.condition[a / 2] = cond;
  if (!(cond <= settings_.max_reconstruction_condition)) return StepStatus::Singular;
  const Eigen::HouseholderQR<Eigen::Matrix<double, 8, 3>> qr(A);
  const Vector3d Bb = qr.solve(rhs);
  rec_.B1[b] = Bb;
  rec_.B1[a] = Bb + km.gamma * x_b_ - km.H * z_p_[a];
  return StepStatus::Ok;
}

StepStatus LegEdgeIbvs::reconstruct(const LegEdgeMeasurement& m) {
  if (StepStatus st = readNormals(m, c_n_, p_n_); st != StepStatus::Ok) return st;
  const I4rModel& km = model_.kinematics;
  for (int i = 0; i < 4; ++i) {
    const Vector3d& n1 = c_n_[LegEdgeMeasurement::index(i, 0, 0)];
    const Vector3d& n2 = c_n_[LegEdgeMeasurement::index(i, 0, 1)];
    const Vector3d c = n1.cross(n2);
    if (!(c.norm() > settings_.min_edge_separation)) return StepStatus::Singular;
    if (settings_.rods == RodsUsed::One) {
      rec_.u[i] = c.normalized();
    } else {
      // Every edge plane of both rods contains u: u is the normal of their best common
      // direction (smallest right singular vector), signed like rod 0's n1 x n2.
      // The right singular vectors of the 4 stacked normals N are the eigenvectors of the 3x3
      // N^T N (closed form, eigenvalues sigma^2 ascending). Through N^T N the smallest one is
      // only accurate to about eps sigma_max^2 / sigma_1^2 (1e-12 here: the two edges of a rod
      // are 1-2 degrees apart), so it gets one first-order correction computed from N itself,
      // u -= sum_k ((N v_k) . (N u)) / (sigma_k^2 - sigma_0^2) v_k, which brings it to the
      // eps sigma_max / sigma_1 of an SVD of N.
      Eigen::Matrix<double, 4, 3> Nm;
      for (int j = 0; j < 2; ++j)
        for (int e = 0; e < 2; ++e) Nm.row(2 * j + e) = c_n_[LegEdgeMeasurement::index(i, j, e)].transpose();
      const Matrix3d S = Nm.transpose() * Nm;
      Eigen::SelfAdjointEigenSolver<Matrix3d> eig;
      eig.computeDirect(S, Eigen::ComputeEigenvectors);
      const Vector3d& lam = eig.eigenvalues();
      if (!(std::sqrt(std::max(lam(1), 0.0)) > settings_.min_edge_separation)) return StepStatus::Singular;
      const Matrix3d& V = eig.eigenvectors();
      Vector3d u = V.col(0);
      const Eigen::Vector4d r = Nm * u;
      for (int k = 1; k < 3; ++k) {
        const double gap = lam(k) - lam(0);
        if (gap > 0.0) u -= ((Nm * V.col(k)).dot(r) / gap) * V.col(k);
      }
      u.normalize();
      if (u.dot(c) < 0.0) u = -u;
      rec_.u[i] = u;
    }
  }
  if (StepStatus st = solveAttachment(0, 1); st != StepStatus::Ok) return st;
  if (StepStatus st = solveAttachment(2, 3); st != StepStatus::Ok) return st;
  for (int i = 0; i < 4; ++i) {
    Vector3d x = (rec_.B1[i] - P_[i] + 0.5 * km.H * z_p_[i] - km.L * rec_.u[i]) / km.l;
    x -= z_p_[i] * z_p_[i].dot(x);  // x_pi is orthogonal to the motor axis by construction
    const double nx = x.norm();
    if (!(nx > 1e-9)) return StepStatus::Singular;
    rec_.x_p[i] = x / nx;
    rec_.y_p[i] = z_p_[i].cross(rec_.x_p[i]);
  }
  for (int i = 0; i < 4; ++i)
    if (!rec_.u[i].allFinite() || !rec_.B1[i].allFinite()) return StepStatus::NotFinite;
  return StepStatus::Ok;
}

StepStatus LegEdgeIbvs::step(const LegEdgeMeasurement& m, Vector4d& V, JointVector4& q_dot) {
  status_ = stepImpl(m, V, q_dot);
  return status_;
}

StepStatus LegEdgeIbvs::stepImpl(const LegEdgeMeasurement& m, Vector4d& V, JointVector4& q_dot) {
  V.setZero();
  q_dot.setZero();
  if (!has_desired_) return StepStatus::InvalidInput;  // setDesired() was not called: a programming error
  if (StepStatus st = reconstruct(m); st != StepStatus::Ok) return st;
  const I4rModel& km = model_.kinematics;
  const bool pixel = settings_.error_frame == EdgeErrorFrame::Pixel;
  for (int i = 0; i < 4; ++i) {
    const Vector3d& u = rec_.u[i];
    const Vector3d& y = rec_.y_p[i];
    const double eps = km.legs[i].eps;
    const double yu = y.dot(u);
    if (!(std::abs(yu) > 1e-9)) return StepStatus::Singular;  // serial singularity of leg i
    Dinv_.row(i) = inverseDifferentialRow(eps, km.K, km.l, u, y, x_b_);
  }
  // The plate's and the leg direction's interaction matrices depend on the leg only: once per
  // leg, not once per edge.
  std::array<Eigen::Matrix<double, 3, 4>, 4> G, Ld;
  for (int i = 0; i < 4; ++i) {
    const double eps = km.legs[i].eps;
    G[i] = plateInteraction(eps, km.K, x_b_);
    Ld[i] = legDirectionInteraction(eps, km.K, km.L, rec_.u[i], rec_.y_p[i], x_b_);
  }
  for (int k = 0; k < n_edges_; ++k) {
    const int idx = used_[k];
    const int leg = idx / 4, rodj = (idx / 2) % 2;
    const Vector3d B = rec_.B1[leg] + rodj * km.H * z_p_[leg];
    const Vector3d& u = rec_.u[leg];
    Matrix3d Q, Rm;
    edgeVelocityMatrices(c_n_[idx], u, B, Q, Rm);
    const Eigen::Matrix<double, 3, 4> cL = Q * G[leg] + Rm * Ld[leg];
    if (pixel) {
      const Eigen::Matrix<double, 3, 4> pL = pixelLineJacobian(K_, p_n_[idx]) * cL;
      N_.middleRows<3>(3 * k) = -skew(p_star_[idx]) * pL;
      e_.segment<3>(3 * k) = p_n_[idx].cross(p_star_[idx]);
    } else {
      N_.middleRows<3>(3 * k) = -skew(c_star_[idx]) * cL;
      e_.segment<3>(3 * k) = c_n_[idx].cross(c_star_[idx]);
    }
  }
  if (!N_.allFinite() || !e_.allFinite()) return StepStatus::NotFinite;
  const InverseReport& rep = solver_.solve(N_, e_, x_);
  if (settings_.inverse.method != InverseMethod::DampedLeastSquares &&
      (rep.rank < 4 || !(rep.condition <= settings_.inverse.max_condition)))
    return StepStatus::Singular;
  V = -settings_.lambda * x_;
  q_dot = Dinv_ * V;
  if (!V.allFinite() || !q_dot.allFinite()) {
    V.setZero();
    q_dot.setZero();
    return StepStatus::NotFinite;
  }
  return StepStatus::Ok;
}

}  // namespace vservo
