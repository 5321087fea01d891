#include "vservo/robots/hexapod.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "vservo/core/format.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/geometry/se3.hpp"

namespace vservo {

namespace {

Vector3d onCircle(double radius, double angle_deg) {
  const double a = angle_deg * kRadPerDeg;
  return {radius * std::cos(a), radius * std::sin(a), 0.0};
}

/// Smallest distance between the segments [a0, a1] and [b0, b1] (Lumelsky's clamped closed form).
double segmentDistance(const Vector3d& a0, const Vector3d& a1, const Vector3d& b0, const Vector3d& b1) {
  const Vector3d d1 = a1 - a0, d2 = b1 - b0, r = a0 - b0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0.0, t = 0.0;
  if (a <= 0.0 && e <= 0.0) return r.norm();
  if (a <= 0.0) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 0.0) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), den = a * e - b * b;
      s = den > 0.0 ? std::clamp((b * f - c * e) / den, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((a0 + s * d1) - (b0 + t * d2)).norm();
}

double angleBetweenUnit(const Vector3d& a, const Vector3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

int signOf(double v) { return v > 0.0 ? 1 : (v < 0.0 ? -1 : 0); }

std::string legName(int i) { return "leg " + std::to_string(i + 1); }

}  // namespace

HexapodModel::HexapodModel() {
  // docs/hexapod.md, "The shipped geometry": base joints on a 0.5 m circle in pairs 20 deg apart
  // about 0, 120 and 240 deg; platform joints on a 0.3 m circle in pairs 20 deg apart about 60, 180
  // and 300 deg; leg i joins base joint i to platform joint i (the classic 6-6 arrangement).
  constexpr std::array<double, 6> base_deg{-10.0, 10.0, 110.0, 130.0, 230.0, 250.0};
  constexpr std::array<double, 6> platform_deg{-50.0, 50.0, 70.0, 170.0, 190.0, 290.0};
  for (std::size_t i = 0; i < 6; ++i) {
    base_points[i] = onCircle(0.5, base_deg[i]);
    platform_points[i] = onCircle(0.3, platform_deg[i]);
  }
}

Pose HexapodModel::homePose() {
  Pose bMp = Pose::Identity();
  bMp.translation() = Vector3d(0.0, 0.0, 0.9);
  return bMp;
}

std::string HexapodModel::validate() const {
  for (int i = 0; i < 6; ++i) {
    if (!base_points[static_cast<std::size_t>(i)].allFinite())
      return "base_points_mm: the point of " + legName(i) + " must be finite";
    if (!platform_points[static_cast<std::size_t>(i)].allFinite())
      return "platform_points_mm: the point of " + legName(i) + " must be finite";
  }
  constexpr double kMinSeparation = 1e-3;
  for (int i = 0; i < 6; ++i)
    for (int j = i + 1; j < 6; ++j) {
      const auto si = static_cast<std::size_t>(i), sj = static_cast<std::size_t>(j);
      if ((base_points[si] - base_points[sj]).norm() < kMinSeparation)
        return "base_points_mm: the joints of " + legName(i) + " and " + legName(j) + " coincide (" +
               formatNumber((base_points[si] - base_points[sj]).norm() * 1e3) +
               " mm apart, at least 1 mm: a 6-6 hexapod has six distinct joints)";
      if ((platform_points[si] - platform_points[sj]).norm() < kMinSeparation)
        return "platform_points_mm: the joints of " + legName(i) + " and " + legName(j) + " coincide (" +
               formatNumber((platform_points[si] - platform_points[sj]).norm() * 1e3) +
               " mm apart, at least 1 mm: a 6-6 hexapod has six distinct joints)";
    }
  if (!(leg_radius > 0.0) || !std::isfinite(leg_radius)) return "leg_radius_mm: must be > 0";
  if (!(q_min > 0.0) || !std::isfinite(q_min)) return "stroke_mm: the shortest leg must be > 0";
  if (!(q_max > q_min) || !std::isfinite(q_max)) return "stroke_mm: the longest leg must be above the shortest";
  for (const auto& [v, name] : {std::pair{base_joint_max, "base_joint_max_deg"},
                                std::pair{platform_joint_max, "platform_joint_max_deg"}})
    if (!(v > 0.0) || v > 0.5 * kPi + 1e-12) return std::string(name) + ": must be in (0, 90]";
  if (!(qdot_max > 0.0) || !std::isfinite(qdot_max)) return "max_leg_speed_mm_s: must be > 0";
  if (!home.matrix().allFinite()) return "home: must be finite";
  int leg = -1;
  std::string detail;
  if (const HexapodReach r = hexapodReach(*this, home, &leg, &detail); r != HexapodReach::Ok)
    return "home: the home pose is not reachable: " + detail;
  const HexapodLegs legs = hexapodLegs(*this, home);
  const Eigen::JacobiSVD<Matrix6d> svd(hexapodInverseJacobian(legs.b, legs.u));
  const double cond = svd.singularValues()(5) / svd.singularValues()(0);
  if (!(cond > 1e-6))
    return "base_points_mm: the inverse differential model is singular at the home pose (the legs cannot hold the "
           "platform: 1/condition = " + formatNumber(cond) + ")";
  return {};
}

HexapodLegs hexapodLegs(const HexapodModel& model, const Pose& bMp) {
  HexapodLegs legs;
  for (std::size_t i = 0; i < 6; ++i) {
    legs.b[i] = model.base_points[i];
    legs.p[i] = bMp * model.platform_points[i];
    const Vector3d d = legs.p[i] - legs.b[i];
    const double q = d.norm();
    legs.q(static_cast<Eigen::Index>(i)) = q;
    legs.u[i] = q > 0.0 ? Vector3d(d / q) : Vector3d::Constant(kNaN);
  }
  return legs;
}

double hexapodMinLegDistance(const HexapodLegs& legs) {
  double m = kInf;
  for (std::size_t i = 0; i < 6; ++i)
    for (std::size_t j = i + 1; j < 6; ++j) m = std::min(m, segmentDistance(legs.b[i], legs.p[i], legs.b[j], legs.p[j]));
  return m;
}

HexapodReach hexapodReach(const HexapodModel& model, const Pose& bMp, int* leg, std::string* detail) {
  auto fail = [&](HexapodReach r, int i, auto&& text) {
    if (leg) *leg = i;
    if (detail) *detail = text();
    return r;
  };
  if (!bMp.matrix().allFinite()) return fail(HexapodReach::NotFinite, 0, [] { return std::string("the pose is not finite"); });
  const HexapodLegs legs = hexapodLegs(model, bMp);
  const Vector3d z_p = bMp.linear().col(2);
  for (int i = 0; i < 6; ++i) {
    const auto si = static_cast<std::size_t>(i);
    const double q = legs.q(i);
    if (!(q >= model.q_min && q <= model.q_max))
      return fail(HexapodReach::StrokeLimit, i, [&] {
        return legName(i) + " would be " + formatNumber(q * 1e3) + " mm long, outside its stroke [" +
               formatNumber(model.q_min * 1e3) + ", " + formatNumber(model.q_max * 1e3) + "] mm";
      });
    const double a_base = angleBetweenUnit(legs.u[si], Vector3d::UnitZ());
    if (a_base > model.base_joint_max)
      return fail(HexapodReach::BaseJointLimit, i, [&] {
        return legName(i) + " would be at " + formatNumber(a_base * kDegPerRad) + " deg from the base normal, above " +
               "its base joint's limit of " + formatNumber(model.base_joint_max * kDegPerRad) + " deg";
      });
    const double a_plat = angleBetweenUnit(legs.u[si], z_p);
    if (a_plat > model.platform_joint_max)
      return fail(HexapodReach::PlatformJointLimit, i, [&] {
        return legName(i) + " would be at " + formatNumber(a_plat * kDegPerRad) +
               " deg from the platform normal, above its platform joint's limit of " +
               formatNumber(model.platform_joint_max * kDegPerRad) + " deg";
      });
  }
  for (int i = 0; i < 6; ++i)
    for (int j = i + 1; j < 6; ++j) {
      const auto si = static_cast<std::size_t>(i), sj = static_cast<std::size_t>(j);
      const double d = segmentDistance(legs.b[si], legs.p[si], legs.b[sj], legs.p[sj]);
      if (d < 2.0 * model.leg_radius)
        return fail(HexapodReach::LegCollision, i, [&] {
          return legName(i) + " and " + legName(j) + " would collide: their axes come " + formatNumber(d * 1e3) +
                 " mm apart, less than twice the leg radius (" + formatNumber(2e3 * model.leg_radius) + " mm)";
        });
    }
  return HexapodReach::Ok;
}

Matrix6d hexapodInverseJacobian(const std::array<Vector3d, 6>& b, const std::array<Vector3d, 6>& u) {
  Matrix6d J;
  for (std::size_t i = 0; i < 6; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    J.block<1, 3>(r, 0) = u[i].transpose();
    J.block<1, 3>(r, 3) = b[i].cross(u[i]).transpose();
  }
  return J;
}

HexapodFkResult hexapodForwardKinematics(const HexapodModel& model, const LegVector& q, const Pose& guess,
                                         const HexapodFkSettings& settings) {
  HexapodFkResult res;
  res.bMp = guess;
  if (!q.allFinite() || !guess.matrix().allFinite()) return res;  // NotFinite
  Vector3d base_centre = Vector3d::Zero();
  for (const Vector3d& b : model.base_points) base_centre += b / 6.0;
  // A rotation that is not orthonormal (an extrapolated guess, rounding) would stay so: Newton's
  // updates only multiply it by rotations. Start from its nearest rotation.
  Pose bMp = guess;
  bMp.linear() = Eigen::Quaterniond(guess.linear()).normalized().toRotationMatrix();
  for (int it = 0;; ++it) {
    const HexapodLegs legs = hexapodLegs(model, bMp);
    const Matrix6d J = hexapodInverseJacobian(legs.b, legs.u);
    if (it == 0) res.guess_det_sign = signOf(J.determinant());
    const LegVector r = legs.q - q;
    res.residual_m = r.cwiseAbs().maxCoeff();
    res.iterations = it;
    if (!std::isfinite(res.residual_m)) {
      res.status = HexapodFkStatus::NotFinite;
      return res;
    }
    if (res.residual_m <= settings.tolerance_m || it >= settings.max_iterations) {
      res.bMp = bMp;
      res.status = res.residual_m <= settings.tolerance_m ? HexapodFkStatus::Converged : HexapodFkStatus::NotConverged;
      res.det_sign = signOf(J.determinant());
      res.platform_above_base = (bMp.translation() - base_centre).z() > 0.0;
      const bool guess_above = (guess.translation() - base_centre).z() > 0.0;
      res.assembly_mode_changed = res.det_sign != res.guess_det_sign || res.platform_above_base != guess_above;
      return res;
    }
    const Eigen::PartialPivLU<Matrix6d> lu(J);
    if (!(lu.rcond() > 1e-12)) {
      res.bMp = bMp;
      res.status = HexapodFkStatus::Singular;
      return res;
    }
    const Vector6d tau = lu.solve(-r);
    bMp = expSE3(tau) * bMp;
  }
}

// ---------------------------------------------------------------- vision-based models

std::array<RodImage, 6> hexapodLegImages(const HexapodModel& robot, const CameraIntrinsics& camera, const Pose& cMb,
                                         const Pose& bMp) {
  std::array<RodImage, 6> imgs;
  for (std::size_t i = 0; i < 6; ++i)
    imgs[i] = imageCylinder(camera, cMb * robot.base_points[i], cMb * (bMp * robot.platform_points[i]), robot.leg_radius);
  return imgs;
}

StepStatus legLineFromEdges(const Vector3d& n1, const Vector3d& n2, double R, double min_separation, LegLine& line) {
  if (!n1.allFinite() || !n2.allFinite() || !std::isfinite(R)) return StepStatus::NotFinite;
  const Vector3d c = n1.cross(n2);
  const double s = c.norm();
  if (!(s >= min_separation)) return StepStatus::Singular;
  line.u = c / s;
  Matrix3d A;
  A.row(0) = n1.transpose();
  A.row(1) = n2.transpose();
  A.row(2) = line.u.transpose();
  line.B0 = A.inverse() * Vector3d(-R, -R, 0.0);
  return line.B0.allFinite() ? StepStatus::Ok : StepStatus::NotFinite;
}

Matrix36d legDirectionInteraction(const Vector3d& b, const Vector3d& u, double q) {
  const Vector3d p = b + q * u;
  const Matrix3d P = (Matrix3d::Identity() - u * u.transpose()) / q;
  Matrix36d M;
  M.leftCols<3>() = P;
  M.rightCols<3>() = -P * skew(p);
  return M;
}

Matrix36d edgeNormalInteraction(const Vector3d& n, const Vector3d& b, const Vector3d& u, double q) {
  Matrix3d Q, Rm;
  edgeVelocityMatrices(n, u, b, Q, Rm);
  return Rm * legDirectionInteraction(b, u, q);
}

HexapodPoseFromLines hexapodPoseFromLines(const HexapodModel& model, const std::array<LegLine, 6>& b_lines,
                                          const std::array<bool, 6>& used, const Pose& guess, int max_iterations,
                                          double tolerance_m) {
  HexapodPoseFromLines res;
  res.bMp = guess;
  int n_used = 0;
  for (std::size_t i = 0; i < 6; ++i) {
    if (!used[i]) continue;
    ++n_used;
    if (!b_lines[i].u.allFinite() || !b_lines[i].B0.allFinite()) return res;  // NotFinite
  }
  if (n_used < 3 || !guess.matrix().allFinite()) {
    res.status = n_used < 3 ? StepStatus::InvalidInput : StepStatus::NotFinite;
    return res;
  }
  Pose bMp = guess;
  bMp.linear() = Eigen::Quaterniond(guess.linear()).normalized().toRotationMatrix();
  for (int it = 0; it <= max_iterations; ++it) {
    Matrix6d H = Matrix6d::Zero();
    Vector6d g = Vector6d::Zero();
    double sq = 0.0;
    for (std::size_t i = 0; i < 6; ++i) {
      if (!used[i]) continue;
      const Vector3d& u = b_lines[i].u;
      const Matrix3d P = Matrix3d::Identity() - u * u.transpose();
      const Vector3d x = bMp * model.platform_points[i];
      const Vector3d r = P * (x - b_lines[i].B0);
      Matrix36d Ji;
      Ji.leftCols<3>() = P;
      Ji.rightCols<3>() = -P * skew(x);
      H += Ji.transpose() * Ji;
      g += Ji.transpose() * r;
      sq += r.squaredNorm();
    }
    res.iterations = it;
    res.rms_distance_m = std::sqrt(sq / n_used);
    res.bMp = bMp;
    if (!std::isfinite(sq)) {
      res.status = StepStatus::NotFinite;
      return res;
    }
    const Eigen::LDLT<Matrix6d> ldlt(H);
    const double dmax = ldlt.vectorD().cwiseAbs().maxCoeff(), dmin = ldlt.vectorD().cwiseAbs().minCoeff();
    if (!(dmin > 1e-14 * dmax)) {
      res.status = StepStatus::Singular;
      return res;
    }
    const Vector6d tau = ldlt.solve(-g);
    bMp = expSE3(tau) * bMp;
    if (tau.norm() < tolerance_m) {
      res.bMp = bMp;
      res.iterations = it + 1;
      res.status = StepStatus::Ok;
      return res;
    }
  }
  res.status = StepStatus::KinematicsFailed;  // the budget ran out: the last iterate, with its rms distance
  return res;
}

BaseJointCalibration calibrateBaseJoints(const std::vector<std::array<LegLine, 6>>& lines, double max_condition) {
  BaseJointCalibration out;
  for (Vector3d& b : out.c_b) b = Vector3d::Constant(kNaN);
  if (lines.size() < 2) return out;  // InvalidInput
  for (std::size_t i = 0; i < 6; ++i) {
    Matrix3d A = Matrix3d::Zero();
    Vector3d rhs = Vector3d::Zero();
    for (const std::array<LegLine, 6>& pose : lines) {
      const LegLine& l = pose[i];
      if (!l.u.allFinite() || !l.B0.allFinite()) {
        out.status = StepStatus::NotFinite;
        return out;
      }
      const Matrix3d P = Matrix3d::Identity() - l.u * l.u.transpose();
      A += P;
      rhs += P * l.B0;
    }
    const Eigen::JacobiSVD<Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double cond = svd.singularValues()(0) / svd.singularValues()(2);
    out.condition[i] = cond;
    if (!(cond < max_condition)) {
      out.status = StepStatus::Singular;
      return out;
    }
    out.c_b[i] = svd.solve(rhs);
    double sq = 0.0;
    for (const std::array<LegLine, 6>& pose : lines) {
      const LegLine& l = pose[i];
      sq += ((Matrix3d::Identity() - l.u * l.u.transpose()) * (out.c_b[i] - l.B0)).squaredNorm();
    }
    out.rms_m[i] = std::sqrt(sq / static_cast<double>(lines.size()));
  }
  out.status = StepStatus::Ok;
  return out;
}

}  // namespace vservo
