#include "vservo/control/hexapod_leg_ibvs.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "vservo/core/format.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/geometry/se3.hpp"

namespace vservo {

namespace {
std::string hexLegName(int i) { return "leg " + std::to_string(i + 1); }
}  // namespace

HexapodLawModel HexapodLawModel::from(const HexapodModel& robot, const CameraIntrinsics& camera, const Pose& cMb) {
  HexapodLawModel m;
  m.base_points = robot.base_points;
  m.leg_radius = robot.leg_radius;
  m.camera = camera;
  m.cMb = cMb;
  return m;
}

std::string HexapodLawModel::validate() const {
  for (int i = 0; i < 6; ++i)
    if (!base_points[static_cast<std::size_t>(i)].allFinite())
      return "base_points: the point of " + hexLegName(i) + " must be finite";
  if (!(leg_radius > 0.0) || !std::isfinite(leg_radius)) return "leg_radius: must be a finite number > 0 (m)";
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (!cMb.matrix().allFinite()) return "camera_pose: must be finite";
  return {};
}

int HexapodLawSettings::legsUsed() const {
  int n = 0;
  for (bool b : legs) n += b;
  return n;
}

int HexapodLawSettings::rows() const {
  return 3 * legsUsed() * (feature == HexapodFeature::EdgeNormal ? edges_per_leg : 1);
}

std::string HexapodLawSettings::validate() const {
  if (!(lambda > 0.0) || !std::isfinite(lambda)) return "lambda: must be a finite number > 0 (1/s)";
  if (legsUsed() < 3)
    return "legs: at least 3 legs must be observed (each gives rank 2 of the 6 platform DOF), got " +
           std::to_string(legsUsed());
  if (feature == HexapodFeature::EdgeNormal && edges_per_leg != 1 && edges_per_leg != 2)
    return "edges_per_leg: must be 1 or 2";
  if (feature == HexapodFeature::LegDirection && edges_per_leg != 2)
    return "edges_per_leg: leg_direction rebuilds each direction from both edges (2)";
  if (std::string why = inverse.validate(); !why.empty()) return "inverse." + why;
  if (!(min_sigma >= 0.0) || !std::isfinite(min_sigma)) return "min_sigma: must be a finite number >= 0";
  if (!(min_edge_separation > 0.0) || !(min_edge_separation < 1.0)) return "min_edge_separation: must be in (0, 1)";
  return {};
}

HexapodLegIbvs::HexapodLegIbvs(const HexapodLawModel& model, const HexapodLawSettings& settings)
    : model_(model), settings_(settings), solver_(std::max(settings.rows(), 6), settings.inverse) {
  if (std::string why = model.validate(); !why.empty()) throw InvalidArgument("HexapodLawModel: " + why);
  if (std::string why = settings.validate(); !why.empty()) throw InvalidArgument("HexapodLawSettings: " + why);
  K_ = model_.camera.K();
  for (std::size_t i = 0; i < 6; ++i) c_b_[i] = model_.cMb * model_.base_points[i];
  for (int i = 0; i < 6; ++i) {
    if (!settings_.legs[static_cast<std::size_t>(i)]) continue;
    const int edges = settings_.feature == HexapodFeature::EdgeNormal ? settings_.edges_per_leg : 1;
    for (int k = 0; k < edges; ++k) {
      block_leg_[static_cast<std::size_t>(n_blocks_)] = i;
      block_edge_[static_cast<std::size_t>(n_blocks_)] = settings_.feature == HexapodFeature::EdgeNormal ? k : -1;
      ++n_blocks_;
    }
  }
  N_.setZero(3 * n_blocks_, 6);
  e_.setZero(3 * n_blocks_);
  for (LegLine& l : lines_) l.u = l.B0 = Vector3d::Constant(kNaN);
}

StepStatus HexapodLegIbvs::readLines(const Measurements& m) {
  if (m.lineCount() != kHexapodEdges || m.line_status.size() != static_cast<std::size_t>(kHexapodEdges))
    return StepStatus::InvalidInput;
  for (int k = 0; k < kHexapodEdges; ++k) {
    if (m.line_status[static_cast<std::size_t>(k)] != FeatureStatus::Ok) return StepStatus::FeatureLost;
    const Vector3d p = m.lines.col(k);
    if (!p.allFinite()) return StepStatus::NotFinite;
    if (!(p.squaredNorm() > 0.0)) return StepStatus::FeatureLost;
    c_n_[static_cast<std::size_t>(k)] = cameraNormal(K_, p);
  }
  for (int i = 0; i < 6; ++i) {
    const StepStatus st = legLineFromEdges(c_n_[static_cast<std::size_t>(2 * i)], c_n_[static_cast<std::size_t>(2 * i + 1)],
                                           model_.leg_radius, settings_.min_edge_separation,
                                           lines_[static_cast<std::size_t>(i)]);
    if (st != StepStatus::Ok) return st;
  }
  return StepStatus::Ok;
}

void HexapodLegIbvs::setDesired(const Measurements& desired) {
  if (desired.lineCount() != kHexapodEdges || desired.line_status.size() != static_cast<std::size_t>(kHexapodEdges))
    throw InvalidArgument("HexapodLegIbvs::setDesired: expected the 12 leg-edge lines, got " +
                          std::to_string(desired.lineCount()));
  for (int i = 0; i < 6; ++i) {
    if (!settings_.legs[static_cast<std::size_t>(i)]) continue;
    for (int k = 0; k < 2; ++k) {
      const int idx = hexapodEdgeIndex(i, k);
      if (desired.line_status[static_cast<std::size_t>(idx)] != FeatureStatus::Ok ||
          !desired.lines.col(idx).allFinite() || !(desired.lines.col(idx).squaredNorm() > 0.0))
        throw InvalidArgument("HexapodLegIbvs::setDesired: edge " + std::to_string(k + 1) + " of " + hexLegName(i) +
                              " is not measured (" + std::string(toString(desired.line_status[static_cast<std::size_t>(idx)])) +
                              ") or not finite");
      c_star_[static_cast<std::size_t>(idx)] = cameraNormal(K_, desired.lines.col(idx));
    }
    LegLine l;
    if (legLineFromEdges(c_star_[static_cast<std::size_t>(2 * i)], c_star_[static_cast<std::size_t>(2 * i + 1)],
                         model_.leg_radius, settings_.min_edge_separation, l) != StepStatus::Ok)
      throw InvalidArgument("HexapodLegIbvs::setDesired: the direction of " + hexLegName(i) +
                            " cannot be rebuilt from its two desired edges (they coincide)");
    u_star_[static_cast<std::size_t>(i)] = l.u;
  }
  has_desired_ = true;
}

StepStatus HexapodLegIbvs::step(const Measurements& m, const LegVector& q_legs, Twist& tau, LegVector& q_dot) {
  status_ = stepImpl(m, q_legs, tau, q_dot);
  if (status_ != StepStatus::Ok) {
    tau.setZero();
    q_dot.setZero();
  }
  return status_;
}

StepStatus HexapodLegIbvs::stepImpl(const Measurements& m, const LegVector& q_legs, Twist& tau, LegVector& q_dot) {
  if (!has_desired_) return StepStatus::InvalidInput;
  if (const StepStatus st = readLines(m); st != StepStatus::Ok) return st;
  for (int i = 0; i < 6; ++i)
    if (!std::isfinite(q_legs(i)) || !(q_legs(i) > 0.0)) return StepStatus::NotFinite;
  std::array<Vector3d, 6> u;
  for (std::size_t i = 0; i < 6; ++i) u[i] = lines_[i].u;
  J_ = hexapodInverseJacobian(c_b_, u);
  for (int k = 0; k < n_blocks_; ++k) {
    const auto i = static_cast<std::size_t>(block_leg_[static_cast<std::size_t>(k)]);
    const Matrix36d M = legDirectionInteraction(c_b_[i], u[i], q_legs(static_cast<Eigen::Index>(i)));
    if (settings_.feature == HexapodFeature::LegDirection) {
      e_.segment<3>(3 * k) = u[i].cross(u_star_[i]);
      N_.middleRows<3>(3 * k) = -skew(u_star_[i]) * M;
    } else {
      const auto idx = static_cast<std::size_t>(2 * i + static_cast<std::size_t>(block_edge_[static_cast<std::size_t>(k)]));
      const Vector3d& n = c_n_[idx];
      Matrix3d Q, Rm;
      edgeVelocityMatrices(n, u[i], c_b_[i], Q, Rm);
      e_.segment<3>(3 * k) = n.cross(c_star_[idx]);
      N_.middleRows<3>(3 * k) = -skew(c_star_[idx]) * Rm * M;
    }
  }
  if (!N_.allFinite() || !e_.allFinite()) return StepStatus::NotFinite;
  // sigma_min and the condition, exactly: the eigenvalues of the 6x6 N^T N (fixed size: no heap).
  const Matrix6d NtN = N_.transpose() * N_;
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(NtN, Eigen::EigenvaluesOnly);
  const double lmin = std::max(0.0, eig.eigenvalues()(0)), lmax = std::max(0.0, eig.eigenvalues()(5));
  sigma_min_ = std::sqrt(lmin);
  condition_ = sigma_min_ > 0.0 ? std::sqrt(lmax) / sigma_min_ : kInf;
  if (settings_.min_sigma > 0.0 && sigma_min_ < settings_.min_sigma) return StepStatus::Singular;
  const InverseReport& rep = solver_.solve(N_, e_, x_);
  if (rep.rank < 6 || rep.condition > settings_.inverse.max_condition) return StepStatus::Singular;
  tau = -settings_.lambda * x_;
  q_dot = J_ * tau;
  if (!tau.allFinite() || !q_dot.allFinite()) return StepStatus::NotFinite;
  return StepStatus::Ok;
}

// ---------------------------------------------------------------- HexapodController

HexapodController::HexapodController(const HexapodLawModel& model, const HexapodLawSettings& settings,
                                     double max_leg_speed, SpeedLimitAction speed_limit)
    : law_(model, settings), max_leg_speed_(max_leg_speed), speed_limit_(speed_limit) {
  if (!(max_leg_speed >= 0.0) || !std::isfinite(max_leg_speed))
    throw InvalidArgument("HexapodController: max_leg_speed: must be a finite number >= 0 (m/s)");
}

void HexapodController::start(const ControlInput&) {
  tau_.setZero();
  q_dot_.setZero();
  held_ = StepStatus::Ok;
  law_ok_ = speed_limited_ = false;
  error_norm_ = kNaN;
}

StepStatus HexapodController::update(const ControlInput& in, Command& command) {
  command.kind = CommandKind::JointVelocity;
  if (!in.measurements) {
    command.value = q_dot_;
    return held_;
  }
  StepStatus st = StepStatus::NotFinite;  // no leg lengths reported
  speed_limited_ = false;
  if (in.robot && in.robot->q.size() == 6) {
    q_ = in.robot->q.head<6>();
    st = law_.step(*in.measurements, q_, tau_, q_dot_);
  }
  law_ok_ = st == StepStatus::Ok;
  error_norm_ = law_ok_ ? law_.error().norm() : kNaN;
  if (law_ok_ && max_leg_speed_ > 0.0) {
    const double mx = q_dot_.cwiseAbs().maxCoeff();
    if (mx > max_leg_speed_) {
      if (speed_limit_ == SpeedLimitAction::Stop) {
        st = StepStatus::JointSpeedLimit;
      } else {
        const double s = max_leg_speed_ / mx;
        q_dot_ *= s;
        tau_ *= s;
        speed_limited_ = true;
      }
    }
  }
  if (st != StepStatus::Ok) {
    tau_.setZero();
    q_dot_.setZero();
  }
  held_ = st;
  command.value = q_dot_;
  return st;
}

}  // namespace vservo

namespace vservo {

HexapodJointController::HexapodJointController(const LegVector& q_desired, double lambda, double max_leg_speed,
                                               SpeedLimitAction speed_limit)
    : q_star_(q_desired), lambda_(lambda), max_leg_speed_(max_leg_speed), speed_limit_(speed_limit) {
  if (!(lambda > 0.0) || !std::isfinite(lambda)) throw InvalidArgument("HexapodJointController: lambda: must be > 0");
  if (!q_desired.allFinite() || !(q_desired.minCoeff() > 0.0))
    throw InvalidArgument("HexapodJointController: q_desired: every leg length must be a finite number > 0 (m)");
  if (!(max_leg_speed >= 0.0) || !std::isfinite(max_leg_speed))
    throw InvalidArgument("HexapodJointController: max_leg_speed: must be a finite number >= 0 (m/s)");
}

void HexapodJointController::start(const ControlInput&) {
  q_dot_.setZero();
  held_ = StepStatus::Ok;
  error_norm_ = kNaN;
}

StepStatus HexapodJointController::update(const ControlInput& in, Command& command) {
  command.kind = CommandKind::JointVelocity;
  if (!in.measurements) {
    command.value = q_dot_;
    return held_;
  }
  StepStatus st = StepStatus::NotFinite;
  if (in.robot && in.robot->q.size() == 6 && in.robot->q.allFinite()) {
    const LegVector e = in.robot->q.head<6>() - q_star_;
    error_norm_ = e.norm();
    q_dot_ = -lambda_ * e;
    st = StepStatus::Ok;
    if (max_leg_speed_ > 0.0) {
      const double mx = q_dot_.cwiseAbs().maxCoeff();
      if (mx > max_leg_speed_) {
        if (speed_limit_ == SpeedLimitAction::Stop) st = StepStatus::JointSpeedLimit;
        else q_dot_ *= max_leg_speed_ / mx;
      }
    }
  } else {
    error_norm_ = kNaN;
  }
  if (st != StepStatus::Ok) q_dot_.setZero();
  held_ = st;
  command.value = q_dot_;
  return st;
}

}  // namespace vservo
