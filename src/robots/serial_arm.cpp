#include "vservo/robots/serial_arm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"
#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace vservo {

namespace {

/// (i-1)M(i) = Rz(theta) Tz(d) Tx(a) Rx(alpha).
Pose dhTransform(double theta, double d, double a, double alpha) {
  const double ct = std::cos(theta), st = std::sin(theta);
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  Pose M;
  M.matrix() << ct, -st * ca, st * sa, a * ct,  //
      st, ct * ca, -ct * sa, a * st,            //
      0.0, sa, ca, d,                           //
      0.0, 0.0, 0.0, 1.0;
  return M;
}

/// theta + 2 pi k nearest to ref; with `enforce`, only among the values inside [lo, hi]
/// (within 1e-12 rad, then clamped). False when no such value exists.
bool chooseAngle(double theta, double ref, double lo, double hi, bool enforce, double& out) {
  if (!enforce) {
    out = theta + kTwoPi * std::round((ref - theta) / kTwoPi);
    return true;
  }
  constexpr double tol = 1e-12;
  const double k_lo = std::ceil((lo - tol - theta) / kTwoPi);
  const double k_hi = std::floor((hi + tol - theta) / kTwoPi);
  bool found = false;
  double best = kInf;
  for (double k = k_lo; k <= k_hi; k += 1.0) {
    const double c = std::clamp(theta + kTwoPi * k, lo, hi);
    const double dist = std::abs(c - ref);
    if (dist < best) {
      best = dist;
      out = c;
      found = true;
    }
  }
  return found;
}

std::string jointField(std::size_t i, const char* field) {
  return "joint " + std::to_string(i + 1) + " " + field;
}

bool isUnit(double s) { return std::abs(std::abs(s) - 1.0) < 1e-9; }
}  // namespace

JointVector jointsFromDegrees(std::initializer_list<double> deg) {
  JointVector q(static_cast<Eigen::Index>(deg.size()));
  Eigen::Index i = 0;
  for (double d : deg) q(i++) = d * kRadPerDeg;
  return q;
}

SerialArm::SerialArm(SerialArmParameters parameters) : p_(std::move(parameters)) {
  if (!p_.joints.empty() && !p_.chain.empty())
    throw InvalidArgument("SerialArm '" + p_.name + "': joints and chain: give one description, not both");
  const bool dh = !p_.joints.empty();
  const std::size_t n = dh ? p_.joints.size() : p_.chain.size();
  if (n < 1 || n > static_cast<std::size_t>(kMaxArmJoints))
    throw InvalidArgument("SerialArm '" + p_.name + "': " + (dh || n == 0 ? "joints" : "chain") +
                          ": expected 1 to " + std::to_string(kMaxArmJoints) + " joints, got " +
                          std::to_string(n));
  n_ = static_cast<int>(n);
  q_min_.resize(n_);
  q_max_.resize(n_);
  qdot_max_.resize(n_);
  if (!dh) {
    initChain();
    ik_reason_ = "closed-form IK needs a DH arm (this arm is a general chain: numerical IK)";
    return;
  }
  base_ = Pose::Identity();
  for (std::size_t i = 0; i < n; ++i) {
    const DhJoint& j = p_.joints[i];
    const std::pair<const char*, double> fields[] = {{"theta_offset", j.theta_offset}, {"d", j.d},
                                                     {"a", j.a}, {"alpha", j.alpha},
                                                     {"q_min", j.q_min}, {"q_max", j.q_max},
                                                     {"qdot_max", j.qdot_max}};
    for (const auto& [name, v] : fields)
      if (!std::isfinite(v))
        throw InvalidArgument("SerialArm '" + p_.name + "': " + jointField(i, name) + ": must be finite");
    if (!(j.q_min < j.q_max))
      throw InvalidArgument("SerialArm '" + p_.name + "': " + jointField(i, "q_min") +
                            ": must be below q_max");
    if (!(j.qdot_max > 0.0))
      throw InvalidArgument("SerialArm '" + p_.name + "': " + jointField(i, "qdot_max") + ": must be > 0");
    q_min_(static_cast<Eigen::Index>(i)) = j.q_min;
    q_max_(static_cast<Eigen::Index>(i)) = j.q_max;
    qdot_max_(static_cast<Eigen::Index>(i)) = j.qdot_max;
    // F_i = Tz(d) Tx(a) Rx(alpha); the motion Rz(q + theta_offset) comes before it.
    const double ca = std::cos(j.alpha), sa = std::sin(j.alpha);
    Pose F;
    F.matrix() << 1.0, 0.0, 0.0, j.a,  //
        0.0, ca, -sa, 0.0,             //
        0.0, sa, ca, j.d,              //
        0.0, 0.0, 0.0, 1.0;
    fixed_[i] = F;
    axis_[i] = Vector3d::UnitZ();
    offset_[i] = j.theta_offset;
    type_[i] = JointType::Revolute;
    z_axis_[i] = true;
  }

  // Closed-form IK applicability.
  const auto& J = p_.joints;
  if (n != 6) ik_reason_ = "closed-form IK needs 6 joints";
  else if (std::abs(J[3].a) > 1e-12 || std::abs(J[4].a) > 1e-12 || std::abs(J[4].d) > 1e-12)
    ik_reason_ = "closed-form IK needs a spherical wrist (a_4 = a_5 = d_5 = 0)";
  else if (!isUnit(std::sin(J[0].alpha)) || !isUnit(std::sin(J[2].alpha)) ||
           !isUnit(std::sin(J[3].alpha)) || !isUnit(std::sin(J[4].alpha)))
    ik_reason_ = "closed-form IK needs alpha_1, alpha_3, alpha_4, alpha_5 = +-pi/2";
  else if (std::abs(std::sin(J[1].alpha)) > 1e-9 || std::cos(J[1].alpha) < 0.0)
    ik_reason_ = "closed-form IK needs alpha_2 = 0 (parallel shoulder and elbow axes)";
  else if (!(J[1].a > 0.0))
    ik_reason_ = "closed-form IK needs a_2 > 0";
  else if (std::hypot(J[2].a, J[3].d) < 1e-9)
    ik_reason_ = "closed-form IK needs a_3 and d_4 not both 0";
}

double SerialArm::wristCentreReach() const {
  if (!ikSupported()) return 0.0;
  // Farthest wrist centre over (q2, q3): 1 deg scan, then a shrinking pattern search.
  auto dist = [&](double q2, double q3) {
    JointVector q = JointVector::Zero(n_);
    q(1) = q2;
    q(2) = q3;
    return linkPose(q, 4).translation().norm();
  };
  const double step0 = kRadPerDeg;
  double b2 = q_min_(1), b3 = q_min_(2), best = -1.0;
  for (double q2 = q_min_(1); q2 <= q_max_(1); q2 += step0)
    for (double q3 = q_min_(2); q3 <= q_max_(2); q3 += step0)
      if (const double d = dist(q2, q3); d > best) best = d, b2 = q2, b3 = q3;
  for (double h = step0; h > 1e-10; h *= 0.5) {
    bool improved = true;
    while (improved) {
      improved = false;
      for (const auto& [d2, d3] : {std::pair{h, 0.0}, {-h, 0.0}, {0.0, h}, {0.0, -h}}) {
        const double c2 = std::clamp(b2 + d2, q_min_(1), q_max_(1));
        const double c3 = std::clamp(b3 + d3, q_min_(2), q_max_(2));
        if (const double d = dist(c2, c3); d > best + 1e-15) best = d, b2 = c2, b3 = c3, improved = true;
      }
    }
  }
  return best;
}

double SerialArm::wristSingularityDistance(const JointVector& q) const {
  if (!ikSupported() || q.size() != n_ || !q.allFinite()) return kNaN;
  const double theta5 = q(4) + p_.joints[4].theta_offset;
  return std::asin(std::min(1.0, std::abs(std::sin(theta5))));
}

Vector3d SerialArm::wristCentreInFlange() const {
  if (!ikSupported()) return Vector3d::Zero();
  const DhJoint& j6 = p_.joints[5];
  return {-j6.a, -j6.d * std::sin(j6.alpha), -j6.d * std::cos(j6.alpha)};
}

bool SerialArm::withinLimits(const JointVector& q, double tol) const {
  if (q.size() != n_) return false;
  for (int i = 0; i < n_; ++i)
    if (!(q(i) >= q_min_(i) - tol && q(i) <= q_max_(i) + tol)) return false;
  return true;
}

namespace {
Pose nanPose() {
  Pose T;
  T.matrix().setConstant(kNaN);
  return T;
}
}  // namespace

JointVector SerialArm::limitMargins(const JointVector& q) const {
  JointVector m(n_);
  if (q.size() != n_) {
    m.setConstant(kNaN);
    return m;
  }
  for (int i = 0; i < n_; ++i) m(i) = std::min(q(i) - q_min_(i), q_max_(i) - q(i));
  return m;
}

Pose SerialArm::motion(int i, double qi) const {
  const auto si = static_cast<std::size_t>(i);
  const Pose& F = fixed_[si];
  const double theta = qi + offset_[si];
  Pose M;
  if (type_[si] == JointType::Prismatic) {
    M = F;
    M.translation() += theta * axis_[si];
    return M;
  }
  if (z_axis_[si]) {
    // Rz(theta) F written out by rows: for the DH form this is exactly the
    // Rz(theta) Tz(d) Tx(a) Rx(alpha) of the standard convention (the same operations, the same
    // rounding as the closed formula).
    const double c = std::cos(theta), s = std::sin(theta);
    const auto& A = F.matrix();
    auto& m = M.matrix();
    for (int k = 0; k < 4; ++k) {
      m(0, k) = c * A(0, k) - s * A(1, k);
      m(1, k) = s * A(0, k) + c * A(1, k);
      m(2, k) = A(2, k);
      m(3, k) = A(3, k);
    }
    return M;
  }
  const Matrix3d R = Eigen::AngleAxisd(theta, axis_[si]).toRotationMatrix();
  M.linear() = R * F.linear();
  M.translation() = R * F.translation();
  M.matrix().row(3) << 0.0, 0.0, 0.0, 1.0;
  return M;
}

void SerialArm::frames(const JointVector& q, std::array<Pose, kMaxArmJoints + 1>& T) const {
  T[0] = base_;
  for (int i = 0; i < n_; ++i) T[static_cast<std::size_t>(i) + 1] = T[static_cast<std::size_t>(i)] * motion(i, q(i));
}

Pose SerialArm::fk(const JointVector& q) const { return linkPose(q, n_); }

Pose SerialArm::linkPose(const JointVector& q, int k) const {
  if (q.size() != n_ || k < 0 || k > n_) return nanPose();
  Pose T = base_;
  for (int i = 0; i < k && i < n_; ++i) T = T * motion(i, q(i));
  return T;
}

void SerialArm::jacobian(const JointVector& q, ArmJacobian& bJ) const {
  bJ.resize(6, n_);
  if (q.size() != n_) {
    bJ.setConstant(kNaN);
    return;
  }
  std::array<Pose, kMaxArmJoints + 1> T;
  frames(q, T);
  const Vector3d pe = T[static_cast<std::size_t>(n_)].translation();
  for (int i = 0; i < n_; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const Vector3d z = z_axis_[si] ? Vector3d(T[si].linear().col(2)) : Vector3d(T[si].linear() * axis_[si]);
    if (type_[si] == JointType::Prismatic) {
      bJ.block<3, 1>(0, i) = z;
      bJ.block<3, 1>(3, i).setZero();
      continue;
    }
    const Vector3d o = T[si].translation();
    bJ.block<3, 1>(0, i) = z.cross(pe - o);
    bJ.block<3, 1>(3, i) = z;
  }
}

void SerialArm::jacobianFlange(const JointVector& q, ArmJacobian& eJe) const {
  jacobian(q, eJe);
  const Matrix3d Rt = fk(q).linear().transpose();
  for (int i = 0; i < n_; ++i) {
    eJe.block<3, 1>(0, i) = Rt * eJe.block<3, 1>(0, i);
    eJe.block<3, 1>(3, i) = Rt * eJe.block<3, 1>(3, i);
  }
}

void SerialArm::jacobianDerivative(const JointVector& q, const JointVector& q_dot,
                                   ArmJacobian& bJ_dot) const {
  bJ_dot.resize(6, n_);
  if (q.size() != n_ || q_dot.size() != n_) {
    bJ_dot.setConstant(kNaN);
    return;
  }
  std::array<Pose, kMaxArmJoints + 1> T;
  frames(q, T);
  std::array<Vector3d, kMaxArmJoints> zs;
  for (int i = 0; i < n_; ++i) {
    const auto si = static_cast<std::size_t>(i);
    zs[si] = z_axis_[si] ? Vector3d(T[si].linear().col(2)) : Vector3d(T[si].linear() * axis_[si]);
  }
  const Vector3d pe = T[static_cast<std::size_t>(n_)].translation();
  // Flange origin velocity.
  Vector3d pe_dot = Vector3d::Zero();
  for (int j = 0; j < n_; ++j) {
    const auto sj = static_cast<std::size_t>(j);
    if (type_[sj] == JointType::Prismatic) pe_dot += q_dot(j) * zs[sj];
    else pe_dot += q_dot(j) * zs[sj].cross(pe - T[sj].translation());
  }
  // omega: angular velocity of link i (frame i); o_dot: velocity of origin o_i.
  Vector3d omega = Vector3d::Zero(), o_dot = Vector3d::Zero();
  for (int i = 0; i < n_; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const Vector3d& z = zs[si];
    const Vector3d o = T[si].translation();
    const Vector3d z_dot = omega.cross(z);
    if (type_[si] == JointType::Prismatic) {
      // Column (z, 0): its derivative (omega x z, 0); the slide moves the next origins.
      bJ_dot.block<3, 1>(0, i) = z_dot;
      bJ_dot.block<3, 1>(3, i).setZero();
      o_dot += omega.cross(T[si + 1].translation() - o) + q_dot(i) * z;
      continue;
    }
    bJ_dot.block<3, 1>(0, i) = z_dot.cross(pe - o) + z.cross(pe_dot - o_dot);
    bJ_dot.block<3, 1>(3, i) = z_dot;
    omega += q_dot(i) * z;  // link i + 1
    o_dot += omega.cross(T[si + 1].translation() - o);
  }
}

void SerialArm::jacobianFlangeDerivative(const JointVector& q, const JointVector& q_dot,
                                         ArmJacobian& eJe_dot) const {
  if (q.size() != n_ || q_dot.size() != n_) {
    eJe_dot.resize(6, n_);
    eJe_dot.setConstant(kNaN);
    return;
  }
  ArmJacobian bJ;
  jacobian(q, bJ);
  jacobianDerivative(q, q_dot, eJe_dot);
  const Matrix3d Rt = fk(q).linear().transpose();
  const Vector3d w = bJ.bottomRows<3>() * q_dot;
  for (int i = 0; i < n_; ++i) {
    const Vector3d dv = eJe_dot.block<3, 1>(0, i) - w.cross(Vector3d(bJ.block<3, 1>(0, i)));
    const Vector3d dw = eJe_dot.block<3, 1>(3, i) - w.cross(Vector3d(bJ.block<3, 1>(3, i)));
    eJe_dot.block<3, 1>(0, i) = Rt * dv;
    eJe_dot.block<3, 1>(3, i) = Rt * dw;
  }
}

IkSolutions SerialArm::ikAll(const Pose& bMe, const JointVector& q_ref, IkLimits limits) const {
  if (ikNumerical()) return ikAllNumerical(bMe, q_ref, limits);
  IkSolutions out;
  out.count = 0;
  if (!ikSupported()) {
    out.status = IkStatus::NotSupported;
    return out;
  }
  if (q_ref.size() != n_ || !q_ref.allFinite() || !bMe.matrix().allFinite()) {
    out.status = IkStatus::InvalidInput;
    return out;
  }
  const auto& J = p_.joints;
  const bool enforce = limits == IkLimits::Enforce;
  const Matrix3d R06 = bMe.linear();
  const Vector3d pw = bMe.translation() + R06 * wristCentreInFlange();

  // Shoulder: z_1 . (p_w - o_1) = d_2 + d_3  <=>  -sin(t1) x + cos(t1) y = k.
  const double s1 = std::sin(J[0].alpha) > 0.0 ? 1.0 : -1.0;
  const double k = -s1 * (J[1].d + J[2].d);
  const double r = std::hypot(pw.x(), pw.y());
  const double gamma = std::atan2(pw.y(), pw.x());
  double th1[2];
  int n_shoulder = 2;
  bool reached = false;
  if (r < 1e-12 && std::abs(k) < 1e-12) {
    th1[0] = th1[1] = q_ref(0) + J[0].theta_offset;  // on the z_0 axis: keep the reference
  } else if (r < std::abs(k) * (1.0 - 1e-12)) {
    n_shoulder = 0;
  } else {
    const double a = std::asin(std::clamp(k / r, -1.0, 1.0));
    th1[0] = gamma - a;
    th1[1] = gamma - kPi + a;
  }

  // Elbow: planar two-link arm (a_2, L3) in the x_1 y_1 plane.
  const double a2 = J[1].a;
  const double e = -std::sin(J[2].alpha) * J[3].d;
  const double L3 = std::hypot(J[2].a, e);
  const double phi = std::atan2(e, J[2].a);
  // Wrist: W = R36 Rx(alpha_6)^T C^T = Rz(t4) Ry(-s4 t5) Rz(sigma t6).
  const double s4 = std::sin(J[3].alpha) > 0.0 ? 1.0 : -1.0;
  const bool c_identity = std::cos(J[3].alpha + J[4].alpha) > 0.0;
  const double sigma = c_identity ? 1.0 : -1.0;
  const Matrix3d Rx6t = Eigen::AngleAxisd(-J[5].alpha, Vector3d::UnitX()).toRotationMatrix();
  const Matrix3d Ct = c_identity ? Matrix3d::Identity()
                                 : Eigen::AngleAxisd(-(J[3].alpha + J[4].alpha), Vector3d::UnitX())
                                       .toRotationMatrix();

  for (int sh = 0; sh < n_shoulder; ++sh) {
    const double t1 = th1[sh];
    const Pose A1 = dhTransform(t1, J[0].d, J[0].a, J[0].alpha);
    const Vector3d p1 = A1.inverse() * pw;
    const double X = p1.x(), Y = p1.y();
    double c = (X * X + Y * Y - a2 * a2 - L3 * L3) / (2.0 * a2 * L3);
    if (c > 1.0 + 1e-10 || c < -1.0 - 1e-10) continue;
    reached = true;
    c = std::clamp(c, -1.0, 1.0);
    for (int el = 0; el < 2; ++el) {
      const double beta = (el == 0 ? 1.0 : -1.0) * std::acos(c);
      const double t2 = std::atan2(Y, X) - std::atan2(L3 * std::sin(beta), a2 + L3 * std::cos(beta));
      const double t3 = beta - phi;
      const Pose T3 = A1 * dhTransform(t2, J[1].d, J[1].a, J[1].alpha) *
                      dhTransform(t3, J[2].d, J[2].a, J[2].alpha);
      const Matrix3d W = T3.linear().transpose() * R06 * Rx6t * Ct;
      const double sv = std::hypot(W(0, 2), W(1, 2));
      const double cv = W(2, 2);
      for (int wr = 0; wr < 2; ++wr) {
        double f, v, p;  // ZYZ angles of W
        if (sv < 1e-10) {
          f = q_ref(3) + J[3].theta_offset;
          if (cv > 0.0) {
            v = 0.0;
            p = std::atan2(W(1, 0), W(0, 0)) - f;
          } else {
            v = kPi;
            p = f - std::atan2(-W(1, 0), W(1, 1));
          }
        } else {
          v = std::atan2(sv, cv);
          f = std::atan2(W(1, 2), W(0, 2));
          p = std::atan2(W(2, 1), -W(2, 0));
          if (wr == 1) v = -v, f += kPi, p += kPi;
        }
        const double theta[6] = {t1, t2, t3, f, -s4 * v, sigma * p};
        IkSolution sol;
        sol.q.resize(6);
        bool ok = true;
        for (int i = 0; i < 6 && ok; ++i)
          ok = chooseAngle(theta[i] - J[static_cast<std::size_t>(i)].theta_offset, q_ref(i),
                           q_min_(i), q_max_(i), enforce, sol.q(i));
        if (!ok) continue;
        sol.branch.shoulder = sh == 0 ? 1 : -1;
        sol.branch.elbow = el == 0 ? 1 : -1;
        sol.branch.wrist = std::sin(theta[4]) >= 0.0 ? 1 : -1;
        if (sv < 1e-10) sol.branch.wrist = wr == 0 ? 1 : -1;
        sol.within_limits = withinLimits(sol.q);
        out.solution[static_cast<std::size_t>(out.count++)] = sol;
      }
    }
  }
  // Branches that meet at a singularity give the same angles: mark the repeats.
  for (int a = 1; a < out.count; ++a)
    for (int b = 0; b < a; ++b)
      if ((out.solution[static_cast<std::size_t>(a)].q - out.solution[static_cast<std::size_t>(b)].q).cwiseAbs().maxCoeff() < 1e-9) {
        out.solution[static_cast<std::size_t>(a)].coincident = true;
        break;
      }
  out.status = out.count > 0 ? IkStatus::Ok
               : reached     ? IkStatus::OutsideJointLimits
                             : IkStatus::OutOfReach;
  return out;
}

IkStatus SerialArm::ikNearest(const Pose& bMe, const JointVector& q_ref, JointVector& q,
                                 IkLimits limits, IkBranch* branch, double* residual) const {
  if (ikNumerical() && q_ref.size() == n_ && q_ref.allFinite() && bMe.matrix().allFinite()) {
    // The continuation first: the start at the reference.
    const bool enforce = limits == IkLimits::Enforce;
    JointVector qs = q_ref;
    if (enforce) qs = qs.cwiseMax(q_min_).cwiseMin(q_max_);
    const double r = solveFrom(bMe, qs, enforce);
    if (r < ik_options_.accept && unwrapSolution(qs, q_ref, enforce)) {
      q = qs;
      if (branch) *branch = IkBranch{};
      if (residual) *residual = r;
      return IkStatus::Ok;
    }
  }
  const IkSolutions all = ikAll(bMe, q_ref, limits);
  if (all.status != IkStatus::Ok) return all.status;
  int best = 0;
  double best_d = kInf;
  for (int i = 0; i < all.count; ++i) {
    const double d = (all.solution[static_cast<std::size_t>(i)].q - q_ref).squaredNorm();
    if (d < best_d) best_d = d, best = i;
  }
  q = all.solution[static_cast<std::size_t>(best)].q;
  if (branch) *branch = all.solution[static_cast<std::size_t>(best)].branch;
  if (residual) *residual = all.residual;
  return IkStatus::Ok;
}

// ------------------------------------------------------------------ general chains

void SerialArm::initChain() {
  const std::string who = "SerialArm '" + p_.name + "': ";
  auto field = [&](std::size_t i, const std::string& f) {
    const ChainJoint& j = p_.chain[i];
    return who + "chain joint " + std::to_string(i + 1) + (j.name.empty() ? "" : " '" + j.name + "'") + " " + f;
  };
  if (!p_.tip.matrix().allFinite()) throw InvalidArgument(who + "tip: must be finite");
  if (!p_.tip.linear().isUnitary(1e-9)) throw InvalidArgument(who + "tip: rotation not orthonormal");
  base_ = p_.chain[0].origin;
  for (std::size_t i = 0; i < p_.chain.size(); ++i) {
    const ChainJoint& j = p_.chain[i];
    if (!j.origin.matrix().allFinite()) throw InvalidArgument(field(i, "origin: must be finite"));
    if (!j.origin.linear().isUnitary(1e-9))
      throw InvalidArgument(field(i, "origin: rotation not orthonormal"));
    if (!j.axis.allFinite()) throw InvalidArgument(field(i, "axis: must be finite"));
    const double len = j.axis.norm();
    if (!(std::abs(len - 1.0) < 1e-6))
      throw InvalidArgument(field(i, "axis: must be a unit vector (length " + std::to_string(len) + ")"));
    double lo = j.q_min, hi = j.q_max;
    if (j.type == JointType::Continuous) {
      lo = -kInf;
      hi = kInf;
    } else {
      if (!std::isfinite(lo)) throw InvalidArgument(field(i, "q_min: must be finite"));
      if (!std::isfinite(hi)) throw InvalidArgument(field(i, "q_max: must be finite"));
      if (!(lo < hi)) throw InvalidArgument(field(i, "q_min: must be below q_max"));
    }
    if (!(j.qdot_max > 0.0) || !std::isfinite(j.qdot_max))
      throw InvalidArgument(field(i, "qdot_max: must be finite and > 0"));
    if (!(j.effort_max > 0.0)) throw InvalidArgument(field(i, "effort_max: must be > 0"));
    q_min_(static_cast<Eigen::Index>(i)) = lo;
    q_max_(static_cast<Eigen::Index>(i)) = hi;
    qdot_max_(static_cast<Eigen::Index>(i)) = j.qdot_max;
    // Motion_i is applied in frame i-1 (= this joint's frame); F_i leads to the next joint's.
    fixed_[i] = i + 1 < p_.chain.size() ? p_.chain[i + 1].origin : p_.tip;
    axis_[i] = j.axis / len;
    offset_[i] = 0.0;
    type_[i] = j.type;
    z_axis_[i] = axis_[i] == Vector3d::UnitZ();
  }
}

SerialArmParameters chainFromDh(const SerialArmParameters& dh) {
  if (dh.joints.empty()) throw InvalidArgument("chainFromDh: '" + dh.name + "' has no DH joints");
  auto rz = [](double t) {
    Pose P = Pose::Identity();
    P.linear() = Eigen::AngleAxisd(t, Vector3d::UnitZ()).toRotationMatrix();
    return P;
  };
  auto fixedPart = [](const DhJoint& j) {  // Tz(d) Tx(a) Rx(alpha)
    Pose P = Pose::Identity();
    P.translation() = Vector3d(j.a, 0.0, j.d);
    P.linear() = Eigen::AngleAxisd(j.alpha, Vector3d::UnitX()).toRotationMatrix();
    return P;
  };
  SerialArmParameters c;
  c.name = dh.name;
  c.source = dh.source.empty() ? "chainFromDh(" + dh.name + ")" : dh.source;
  for (std::size_t i = 0; i < dh.joints.size(); ++i) {
    const DhJoint& j = dh.joints[i];
    ChainJoint cj;
    cj.name = "joint_" + std::to_string(i + 1);
    cj.type = JointType::Revolute;
    // Rz(q + offset) = Rz(offset) Rz(q): the offset goes into this joint's origin.
    cj.origin = (i == 0 ? Pose::Identity() : fixedPart(dh.joints[i - 1])) * rz(j.theta_offset);
    cj.axis = Vector3d::UnitZ();
    cj.q_min = j.q_min;
    cj.q_max = j.q_max;
    cj.qdot_max = j.qdot_max;
    c.chain.push_back(cj);
  }
  c.tip = fixedPart(dh.joints.back());
  return c;
}

void SerialArm::setNumericalIkOptions(const NumericalIkOptions& o) {
  const std::string who = "SerialArm '" + p_.name + "': numerical IK ";
  if (!(o.max_iterations >= 1 && o.max_iterations <= 1000))
    throw InvalidArgument(who + "max_iterations: must be in 1..1000");
  if (!(o.starts >= 1 && o.starts <= 1000)) throw InvalidArgument(who + "starts: must be in 1..1000");
  for (const auto& [name, v] : {std::pair{"tolerance", o.tolerance}, {"accept", o.accept},
                                {"initial_damping", o.initial_damping}})
    if (!(v > 0.0) || !std::isfinite(v)) throw InvalidArgument(who + name + ": must be finite and > 0");
  ik_options_ = o;
}

double SerialArm::reachBound(const Vector3d& p_flange) const {
  if (ikSupported()) return wristCentreReach() + (p_flange - wristCentreInFlange()).norm();
  double r = base_.translation().norm() + p_flange.norm();
  for (int i = 0; i < n_; ++i) {
    const auto si = static_cast<std::size_t>(i);
    r += fixed_[si].translation().norm();
    if (type_[si] == JointType::Prismatic) r += std::max(std::abs(q_min_(i)), std::abs(q_max_(i)));
  }
  return r;
}

namespace {
/// The pose error (target minus current) as (dp, dtheta), base frame: dtheta the rotation vector
/// of bRe_target bRe^T.
Vector6d poseError(const Pose& target, const Pose& current) {
  Vector6d e;
  e.head<3>() = target.translation() - current.translation();
  const Eigen::AngleAxisd aa(Matrix3d(target.linear() * current.linear().transpose()));
  e.tail<3>() = aa.angle() * aa.axis();
  return e;
}
}  // namespace

double SerialArm::solveFrom(const Pose& bMe, JointVector& q, bool enforce) const {
  // Levenberg-Marquardt on the 6-vector pose error with the geometric Jacobian:
  //   dq = J^T (J J^T + lambda I)^-1 e,
  // lambda divided by 10 after a step that lowers |e|, multiplied by 10 (the step refused)
  // otherwise; with `enforce` each step is projected onto the joint limits.
  ArmJacobian J;
  Vector6d e = poseError(bMe, fk(q));
  double r = e.norm();
  double lambda = ik_options_.initial_damping;
  JointVector qn(n_);
  for (int it = 0; it < ik_options_.max_iterations && r >= ik_options_.tolerance; ++it) {
    jacobian(q, J);
    Matrix6d A = J * J.transpose();
    A.diagonal().array() += lambda;
    const Eigen::LDLT<Matrix6d> ldlt(A);
    const Vector6d y = ldlt.solve(e);
    qn = q + J.transpose() * y;
    if (enforce) qn = qn.cwiseMax(q_min_).cwiseMin(q_max_);
    const Vector6d en = poseError(bMe, fk(qn));
    const double rn = en.norm();
    if (rn < r) {
      q = qn;
      e = en;
      r = rn;
      lambda = std::max(lambda * 0.1, 1e-14);
    } else {
      lambda *= 10.0;
      if (lambda > 1e8) break;
    }
  }
  return r;
}

bool SerialArm::unwrapSolution(JointVector& q, const JointVector& q_ref, bool enforce) const {
  for (int i = 0; i < n_; ++i) {
    const auto si = static_cast<std::size_t>(i);
    if (type_[si] == JointType::Prismatic) {
      if (enforce && !(q(i) >= q_min_(i) && q(i) <= q_max_(i))) return false;
      continue;
    }
    double out = q(i);
    if (!chooseAngle(q(i), q_ref(i), q_min_(i), q_max_(i), enforce && type_[si] != JointType::Continuous, out))
      return false;
    q(i) = out;
  }
  return true;
}

IkSolutions SerialArm::ikAllNumerical(const Pose& bMe, const JointVector& q_ref, IkLimits limits) const {
  IkSolutions out;
  out.count = 0;
  out.residual = kInf;
  if (q_ref.size() != n_ || !q_ref.allFinite() || !bMe.matrix().allFinite() ||
      !bMe.linear().isUnitary(1e-6)) {
    out.status = IkStatus::InvalidInput;
    out.residual = kNaN;
    return out;
  }
  // Start s: s = 0 the reference, then a Weyl sequence (fractional parts of s sqrt(prime)) spread
  // over each joint's range ([-pi, pi] for a continuous joint): deterministic.
  constexpr double kRoot[kMaxArmJoints] = {1.4142135623730951, 1.7320508075688772, 2.2360679774997898,
                                           2.6457513110645907, 3.3166247903554, 3.605551275463989,
                                           4.123105625617661, 4.358898943540674};
  auto start = [&](int s, JointVector& q) {
    q = q_ref;
    if (s > 0)
      for (int i = 0; i < n_; ++i) {
        const double u = std::fmod(s * kRoot[i], 1.0);
        const double lo = std::isfinite(q_min_(i)) ? q_min_(i) : -kPi;
        const double hi = std::isfinite(q_max_(i)) ? q_max_(i) : kPi;
        q(i) = lo + u * (hi - lo);
      }
    q = q.cwiseMax(q_min_).cwiseMin(q_max_);
  };
  const bool enforce = limits == IkLimits::Enforce;
  JointVector q(n_);
  for (int s = 0; s < ik_options_.starts; ++s) {
    start(s, q);
    const double r = solveFrom(bMe, q, enforce);
    if (r < out.residual) out.residual = r;
    if (!(r < ik_options_.accept) || !unwrapSolution(q, q_ref, enforce)) continue;
    bool seen = false;
    for (int k = 0; k < out.count && !seen; ++k)
      seen = (out.solution[static_cast<std::size_t>(k)].q - q).cwiseAbs().maxCoeff() < 1e-6;
    if (seen || out.count >= static_cast<int>(out.solution.size())) continue;
    IkSolution sol;
    sol.q = q;
    sol.within_limits = withinLimits(q);
    out.solution[static_cast<std::size_t>(out.count++)] = sol;
  }
  if (out.count > 0) {
    // Nearest to the reference first (insertion sort, no heap).
    for (int a = 1; a < out.count; ++a)
      for (int b = a; b > 0; --b) {
        auto& x = out.solution[static_cast<std::size_t>(b - 1)];
        auto& y = out.solution[static_cast<std::size_t>(b)];
        if ((y.q - q_ref).squaredNorm() < (x.q - q_ref).squaredNorm()) std::swap(x, y);
        else break;
      }
    out.status = IkStatus::Ok;
    return out;
  }
  out.status = IkStatus::OutOfReach;
  if (enforce)
    for (int s = 0; s < ik_options_.starts; ++s) {
      start(s, q);
      if (solveFrom(bMe, q, false) < ik_options_.accept) {
        out.status = IkStatus::OutsideJointLimits;
        break;
      }
    }
  return out;
}

}  // namespace vservo
