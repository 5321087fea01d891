#include "vservo/planning/predictive.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <numbers>
#include <optional>
#include <thread>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include "ipopt_common.hpp"
#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {

constexpr double kPredictedMinDepth = 1e-6;  // m: a predicted depth below this is not in front
constexpr int kMaxVars = 6 * kMaxPredictiveBlocks + kPredictiveConstraints;
constexpr std::array<int, kPredictiveConstraints> kValues = {8, 6, 6, 3};
/// The scale of each class's values for the smooth maximum's conservatism (px, rad, rad/s, m or
/// rad): it over-estimates a class's largest value by at most aggregation_slack times this.
constexpr std::array<double, kPredictiveConstraints> kAggregationScale = {100.0, 1.0, 10.0, 1.0};

using BodyJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 6 * kMaxPredictiveBlocks>;
using RowsJacobian = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 8, 6 * kMaxPredictiveBlocks>;
using HessianMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxVars, kMaxVars>;

/// The arm's axes and origins at q (base frame): what eJe and its derivatives need, in one pass.
struct ArmFrames {
  std::array<Vector3d, 6> z, o;  ///< axis and origin of joint i (DH frame i-1)
  Vector3d pe = Vector3d::Zero();  ///< flange origin
  Matrix3d R = Matrix3d::Identity();  ///< bRe
};

void armFrames(const SerialArmParameters& p, const JointVector& q, ArmFrames& F) {
  Pose T = Pose::Identity();
  for (int i = 0; i < 6; ++i) {
    const auto si = static_cast<std::size_t>(i);
    F.z[si] = T.linear().col(2);
    F.o[si] = T.translation();
    const DhJoint& j = p.joints[si];
    const double th = q(i) + j.theta_offset;
    const double ct = std::cos(th), st = std::sin(th), ca = std::cos(j.alpha), sa = std::sin(j.alpha);
    Pose M;
    M.matrix() << ct, -st * ca, st * sa, j.a * ct, st, ct * ca, -ct * sa, j.a * st, 0.0, sa, ca, j.d, 0.0, 0.0, 0.0, 1.0;
    T = T * M;
  }
  F.pe = T.translation();
  F.R = T.linear();
}

/// eJe at the frames F (6 x 6, flange frame).
Matrix6d flangeJacobian(const ArmFrames& F) {
  Matrix6d J;
  const Matrix3d Rt = F.R.transpose();
  for (int j = 0; j < 6; ++j) {
    const auto sj = static_cast<std::size_t>(j);
    J.block<3, 1>(0, j) = Rt * F.z[sj].cross(F.pe - F.o[sj]);
    J.block<3, 1>(3, j) = Rt * F.z[sj];
  }
  return J;
}

/// W = [d(eJe)/dq_i q_dot]_i (6 x 6): d(eJe) q_dot = W dq. With bJ_j = (z_j x (p_e - o_j), z_j):
/// d bJ_j / dq_i = (z_i x (z_j x (p_e - o_j)), z_i x z_j) for i < j, (z_j x (z_i x (p_e - o_i)), 0)
/// for i >= j, and d bRe^T / dq_i = -bRe^T [z_i]x.
Matrix6d flangeJacobianRate(const ArmFrames& F, const Vector6d& qd) {
  std::array<Vector3d, 6> zp;  // z_i x (p_e - o_i)
  for (std::size_t i = 0; i < 6; ++i) zp[i] = F.z[i].cross(F.pe - F.o[i]);
  Vector3d ve = Vector3d::Zero(), we = Vector3d::Zero();
  for (std::size_t j = 0; j < 6; ++j) ve += qd(static_cast<int>(j)) * zp[j], we += qd(static_cast<int>(j)) * F.z[j];
  const Matrix3d Rt = F.R.transpose();
  Matrix6d W;
  Vector3d B = Vector3d::Zero();  // sum_{j <= i} qd_j z_j
  Vector3d A = ve, C = we;        // sums over j > i (suffixes), updated as i grows
  for (int i = 0; i < 6; ++i) {
    const auto si = static_cast<std::size_t>(i);
    B += qd(i) * F.z[si];
    A -= qd(i) * zp[si];
    C -= qd(i) * F.z[si];
    const Vector3d& z = F.z[si];
    W.block<3, 1>(0, i) = Rt * (z.cross(A) + B.cross(zp[si]) - z.cross(ve));
    W.block<3, 1>(3, i) = Rt * (z.cross(C) - z.cross(we));
  }
  return W;
}

double steadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

// ------------------------------------------------------------------ settings, plan, stats

std::string PredictiveSettings::validate() const {
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (!std::isfinite(horizon_s) || horizon_s <= 0.0 || horizon_s > 600.0) return "horizon_s: must be in (0, 600] s";
  if (samples < 1 || samples > 200) return "samples: must be an integer in [1, 200]";
  if (blocks < 1 || blocks > kMaxPredictiveBlocks)
    return "blocks: must be an integer in [1, " + std::to_string(kMaxPredictiveBlocks) + "]";
  if (blocks > samples) return "blocks: must not exceed samples (each block needs a sample)";
  if (!std::isfinite(first_block_s) || first_block_s < 0.0 || (first_block_s > 0.0 && first_block_s >= horizon_s))
    return "first_block_s: must be in [0, horizon_s) (0: equal blocks)";
  if (first_block_s > 0.0 && blocks < 2) return "first_block_s: needs blocks >= 2";
  if (solve_every < 1 || solve_every > 100000) return "solve_every: must be an integer in [1, 100000]";
  for (int j = 0; j < 6; ++j)
    if (!std::isfinite(max_twist(j)) || max_twist(j) <= 0.0)
      return "max_twist[" + std::to_string(j) + "]: must be a finite number > 0";
  for (int j = 0; j < 6; ++j) {
    if (!std::isfinite(feature_weights(j)) || feature_weights(j) < 0.0)
      return "feature_weights[" + std::to_string(j) + "]: must be a finite number >= 0";
    if (!std::isfinite(rate_weight(j)) || rate_weight(j) < 0.0)
      return "rate_weight[" + std::to_string(j) + "]: must be a finite number >= 0";
  }
  if (!std::isfinite(terminal_weight) || terminal_weight < 0.0) return "terminal_weight: must be a finite number >= 0";
  if (!std::isfinite(point_weight) || point_weight < 0.0) return "point_weight: must be a finite number >= 0";
  if (feature_weights.maxCoeff() <= 0.0 && point_weight <= 0.0)
    return "feature_weights: at least one weight (or point_weight) must be > 0";
  for (int c = 0; c < kPredictiveConstraints; ++c)
    if (!std::isfinite(penalty[static_cast<std::size_t>(c)]) || penalty[static_cast<std::size_t>(c)] <= 0.0)
      return std::string(predictiveConstraintName(c)) + ".penalty: must be a finite number > 0";
  if (!std::isfinite(visibility_margin_px) || visibility_margin_px < 0.0 ||
      2.0 * visibility_margin_px >= std::min(camera.width, camera.height))
    return "visibility.margin_px: must be >= 0 and less than half the image";
  if (!std::isfinite(joint_margin_rad) || joint_margin_rad < 0.0 || joint_margin_rad > 1.0)
    return "joint_limits.margin_deg: must be in [0, 57.3] deg";
  if (!std::isfinite(joint_speed_fraction) || joint_speed_fraction <= 0.0 || joint_speed_fraction > 1.0)
    return "joint_speeds.fraction: must be in (0, 1]";
  if (!std::isfinite(workspace_margin_m) || workspace_margin_m < 0.0 || workspace_margin_m > 1.0)
    return "workspace.margin_m: must be in [0, 1] m";
  if (max_iterations < 1 || max_iterations > 100000) return "solver.max_iterations: must be an integer in [1, 100000]";
  if (!std::isfinite(tolerance) || tolerance <= 0.0) return "solver.tolerance: must be a finite number > 0";
  if (!std::isfinite(acceptable_tolerance) || acceptable_tolerance < tolerance)
    return "solver.acceptable_tolerance: must be a finite number >= solver.tolerance";
  if (!std::isfinite(effort_weight) || effort_weight < 0.0) return "effort_weight: must be a finite number >= 0";
  if (!std::isfinite(deadline_s) || deadline_s < 0.0) return "solver.deadline_s: must be a finite number >= 0 (0: none)";
  if (!std::isfinite(aggregation_slack) || aggregation_slack <= 0.0 || aggregation_slack > 0.1)
    return "solver.aggregation_slack: must be in (0, 0.1]";
  return {};
}

double PredictivePlan::horizon() const {
  double h = 0.0;
  for (int j = 0; j < blocks; ++j) h += duration[static_cast<std::size_t>(j)];
  return h;
}

Twist PredictivePlan::twistAt(double tau) const {
  if (!valid || !(tau >= 0.0)) return Twist::Zero();
  for (int j = 0; j < blocks; ++j) {
    const double d = duration[static_cast<std::size_t>(j)];
    if (tau < d) return v[static_cast<std::size_t>(j)];
    tau -= d;
  }
  return Twist::Zero();
}

Pose PredictivePlan::displacementAt(double tau) const {
  Pose M = Pose::Identity();
  if (!valid) return M;
  tau = std::clamp(tau, 0.0, horizon());
  for (int j = 0; j < blocks && tau > 0.0; ++j) {
    const double d = std::min(tau, duration[static_cast<std::size_t>(j)]);
    M = M * expSE3(v[static_cast<std::size_t>(j)] * d);
    tau -= d;
  }
  return M;
}

static std::array<double, kMaxPredictiveBlocks> blockDurations(const PredictiveSettings& s) {
  std::array<double, kMaxPredictiveBlocks> d{};
  if (s.blocks == 1 || s.first_block_s <= 0.0) {
    for (int j = 0; j < s.blocks; ++j) d[static_cast<std::size_t>(j)] = s.horizon_s / s.blocks;
  } else {
    d[0] = s.first_block_s;
    for (int j = 1; j < s.blocks; ++j) d[static_cast<std::size_t>(j)] = (s.horizon_s - s.first_block_s) / (s.blocks - 1);
  }
  return d;
}

double PredictiveStats::wallTimePercentile(double p) const {
  long n = 0;
  for (long c : wall_time_histogram) n += c;
  if (n == 0) return kNaN;
  const long rank = std::clamp(static_cast<long>(std::ceil(p / 100.0 * static_cast<double>(n) - 1e-9)), 1L, n);
  long acc = 0;
  for (std::size_t b = 0; b < wall_time_histogram.size(); ++b) {
    acc += wall_time_histogram[b];
    if (acc >= rank) return b + 1 == wall_time_histogram.size() ? wall_time_max_s : (static_cast<double>(b) + 1.0) * 1e-4;
  }
  return wall_time_max_s;
}

// ------------------------------------------------------------------ the optimisation

/// The problem of one solve: variables, objective, aggregated constraints and their derivatives,
/// everything preallocated at construction; and its IPOPT application.
class PredictiveController::Problem {
 public:
  Problem(const PredictiveSettings& s, const PredictiveArmModel* arm) : s_(s) {
    if (arm) {
      arm_.emplace(arm->arm);
      if (arm_->dof() != 6) throw InvalidArgument("arm: 6 joints are needed");
      if (!arm_->ikSupported()) throw InvalidArgument("arm: " + arm_->ikSupportReason());
      if (!arm->eMc.matrix().allFinite()) throw InvalidArgument("hand_eye: must be finite");
      eMc_ = arm->eMc;
      cMe_ = arm->eMc.inverse();
      eVc_ = twistTransform(arm->eMc);
      if (arm->has_workspace) {
        if (const std::string why = arm->workspace.validate(); !why.empty()) throw InvalidArgument("workspace." + why);
        ws_ = arm->workspace;
      }
      for (int i = 0; i < 6; ++i)
        if (2.0 * s.joint_margin_rad >= arm_->upperLimits()(i) - arm_->lowerLimits()(i))
          throw InvalidArgument("joint_limits.margin_deg: leaves no range for joint " + std::to_string(i + 1));
    }
    mode_ = s.modes;
    if (!arm_) mode_[kJointLimits] = mode_[kJointSpeeds] = mode_[kWorkspace] = ConstraintMode::Off;
    if (!ws_) mode_[kWorkspace] = ConstraintMode::Off;
    N_ = s.samples;
    nb_ = s.blocks;
    nv_ = 6 * nb_;
    dur_ = blockDurations(s);
    t_.resize(N_);
    tau_.resize(N_);
    b_.resize(N_);
    sw_.resize(N_);
    {
      int k = 0;
      double start = 0.0;
      for (int j = 0; j < nb_; ++j) {
        const int nj = N_ / nb_ + (j == 0 ? N_ % nb_ : 0);
        const double d = dur_[static_cast<std::size_t>(j)];
        for (int i = 0; i < nj; ++i, ++k) {
          tau_[k] = d * (i + 1) / nj;
          t_[k] = start + tau_[k];
          b_[k] = j;
        }
        start += d;
      }
      for (int kk = 0; kk < N_; ++kk) sw_[kk] = std::sqrt((t_[kk] - (kk > 0 ? t_[kk - 1] : 0.0)) / s.horizon_s);
    }
    V_ = 0;
    ns_ = 0;
    for (int c = 0; c < kPredictiveConstraints; ++c) {
      off_[c] = V_;
      if (mode_[c] != ConstraintMode::Off) V_ += kValues[c];
      slack_[c] = -1;
      if (mode_[c] == ConstraintMode::Soft) slack_[c] = nv_ + ns_++;
    }
    n_ = nv_ + ns_;
    per_sample_ = s.per_sample_constraints;
    m_ = per_sample_ ? 2 * V_ * N_ : 2 * V_;
    lo_.resize(V_);
    up_.resize(V_);
    lo_eff_.resize(V_);
    up_eff_.resize(V_);
    beta_.resize(V_);
    cls_.resize(V_);
    for (int c = 0; c < kPredictiveConstraints; ++c) {
      if (mode_[c] == ConstraintMode::Off) continue;
      for (int i = 0; i < kValues[c]; ++i) cls_[off_[c] + i] = c;
      const int o = off_[c];
      switch (c) {
        case kVisibility:
          for (int p = 0; p < 4; ++p) {
            lo_(o + 2 * p) = lo_(o + 2 * p + 1) = s.visibility_margin_px;
            up_(o + 2 * p) = s.camera.width - s.visibility_margin_px;
            up_(o + 2 * p + 1) = s.camera.height - s.visibility_margin_px;
          }
          break;
        case kJointLimits:
          lo_.segment(o, 6) = arm_->lowerLimits().array() + s.joint_margin_rad;
          up_.segment(o, 6) = arm_->upperLimits().array() - s.joint_margin_rad;
          break;
        case kJointSpeeds:
          up_.segment(o, 6) = arm_->speedLimits() * s.joint_speed_fraction;
          lo_.segment(o, 6) = -up_.segment(o, 6);
          break;
        case kWorkspace: {
          lo_.segment(o, 3) << -kInf, ws_->elevation_min, ws_->azimuth_min;
          up_.segment(o, 3) << ws_->radius_max - s.workspace_margin_m, ws_->elevation_max, ws_->azimuth_max;
          if (ws_->fullAzimuth()) lo_(o + 2) = -kInf, up_(o + 2) = kInf;
          break;
        }
      }
    }
    for (int j = 0; j < V_; ++j)
      beta_(j) = std::log(static_cast<double>(std::max(N_, 2))) / (s.aggregation_slack * kAggregationScale[cls_[j]]);
    lo_eff_ = lo_;
    up_eff_ = up_;
    // residuals: six features per sample, the terminal six, points per sample, rates per block
    r_feat_ = 0;
    r_term_ = 6 * N_;
    r_pts_ = r_term_ + 6;
    r_rate_ = r_pts_ + (s.point_weight > 0.0 ? 8 * N_ : 0);
    r_eff_ = r_rate_ + 6 * nb_;
    nr_ = r_eff_ + 6 * nb_;
    r_.setZero(nr_);
    G_.setZero(nr_, nv_);
    graw_.setZero(V_, N_);
    dgraw_.setZero(std::max(1, N_ * V_), nv_);
    x_.setZero(n_);
    g_.setZero(m_);
    J_.setZero(std::max(1, m_), n_);
    grad_.setZero(n_);
    H_.setZero(n_, n_);
    HL_.setZero(n_, n_);
    gl0_.setZero(n_);
    gl1_.setZero(n_);
    xh_.setZero(n_);
    x0_.setZero(n_);
    x_best_.setZero(n_);
    z_l_.setZero(n_);
    z_u_.setZero(n_);
    lambda_.setZero(std::max(1, m_));
    Bk_.setZero(6, nv_);
    for (int i = 0; i < 6; ++i) {
      wq_(i) = std::sqrt(s.feature_weights(i));
      wt_(i) = std::sqrt(s.feature_weights(i) * s.terminal_weight);
      wr_(i) = std::sqrt(s.rate_weight(i));
      we_(i) = std::sqrt(s.effort_weight / nb_) / s.max_twist(i);
    }
    wp_ = std::sqrt(s.point_weight);
    q0_.setZero(6);
    // IPOPT, configured once.
    app_ = IpoptApplicationFactory();
    app_->RethrowNonIpoptException(false);
    Ipopt::SmartPtr<Ipopt::OptionsList> opt = app_->Options();
    opt->SetStringValue("sb", "yes");
    opt->SetIntegerValue("print_level", 0);  // library code prints nothing
    opt->SetStringValue("hessian_approximation", "exact");
    opt->SetNumericValue("tol", s.tolerance);
    opt->SetNumericValue("constr_viol_tol", 1e-7);
    opt->SetNumericValue("bound_relax_factor", 0.0);
    opt->SetIntegerValue("max_iter", s.max_iterations);
    opt->SetIntegerValue("acceptable_iter", 3);
    opt->SetNumericValue("acceptable_tol", s.acceptable_tolerance);
    opt->SetStringValue("mu_strategy", "adaptive");
    opt->SetStringValue("mu_oracle", "probing");
    opt->SetNumericValue("max_cpu_time", s.deadline_s > 0.0 ? s.deadline_s : 1e6);
    if (app_->Initialize("") != Ipopt::Solve_Succeeded) throw InvalidArgument("solver: IPOPT did not initialise");
  }

  int n() const { return n_; }
  int m() const { return m_; }
  int nv() const { return nv_; }
  ConstraintMode mode(int c) const { return mode_[c]; }
  bool hasArm() const { return arm_.has_value(); }
  bool needsJoints() const {
    return mode_[kJointLimits] != ConstraintMode::Off || mode_[kJointSpeeds] != ConstraintMode::Off;
  }
  const SerialArm* arm() const { return arm_ ? &*arm_ : nullptr; }
  const Pose& cMe() const { return cMe_; }
  const Points3x4& c0P() const { return c0P_; }

  /// The state of this solve; false (with the reason) when it cannot be solved from.
  bool setState(const PredictiveState& st, const Points4& s_star, const char*& why) {
    has_cache_ = false;
    if (!st.s.allFinite() || !st.Z.allFinite()) {
      why = "non-finite points or depths";
      return false;
    }
    for (int i = 0; i < 4; ++i)
      if (!(st.Z(i) > kPredictedMinDepth)) {
        why = "a depth is not positive";
        return false;
      }
    if (!(minEdgeLength(st.s) > 1e-9)) {
      why = "degenerate image";
      return false;
    }
    c0P_ = backProject(st.s, st.Z);
    s_star_ = s_star;
    sn_star_ = sixFeatures(s_star);
    v_prev_ = st.v_prev.allFinite() ? st.v_prev : Twist::Zero();
    if (arm_) {
      if (needsJoints() && (st.q.size() != 6 || !st.q.allFinite())) {
        why = "no joint state";
        return false;
      }
      if (!st.bMc.matrix().allFinite()) {
        why = "non-finite camera pose";
        return false;
      }
      if (st.q.size() == 6) q0_ = st.q;
      bMc0_ = st.bMc;
    }
    // The workspace's angular bounds shrunk by the margin at the current distance.
    if (mode_[kWorkspace] != ConstraintMode::Off) {
      const int o = off_[kWorkspace];
      const double R = std::max(0.05, (bMc0_.translation() - ws_->centre).norm());
      const double da = s_.workspace_margin_m / R;
      lo_(o + 1) = ws_->elevation_min + da;
      up_(o + 1) = ws_->elevation_max - da;
      if (std::isfinite(lo_(o + 2))) lo_(o + 2) = ws_->azimuth_min + da, up_(o + 2) = ws_->azimuth_max - da;
    }
    // Hard bounds the current state violates are relaxed to it (zero motion stays feasible).
    lo_eff_ = lo_;
    up_eff_ = up_;
    Eigen::Matrix<double, 23, 1> g0;
    g0.setConstant(kNaN);
    if (mode_[kVisibility] != ConstraintMode::Off)
      for (int p = 0; p < 4; ++p) {
        g0(off_[kVisibility] + 2 * p) = s_.camera.u0 + s_.camera.fx * st.s(0, p);
        g0(off_[kVisibility] + 2 * p + 1) = s_.camera.v0 + s_.camera.fy * st.s(1, p);
      }
    if (mode_[kJointLimits] != ConstraintMode::Off) g0.segment(off_[kJointLimits], 6) = q0_;
    if (mode_[kJointSpeeds] != ConstraintMode::Off) g0.segment(off_[kJointSpeeds], 6).setZero();
    if (mode_[kWorkspace] != ConstraintMode::Off)
      g0.segment(off_[kWorkspace], 3) = workspaceCoordinates(*ws_, bMc0_.translation());
    // The smooth maximum of N equal samples exceeds them by exactly log(N) / beta: a bound within
    // that of the current value is moved out to it, so that zero motion is feasible.
    for (int j = 0; j < V_; ++j) {
      if (mode_[cls_[j]] != ConstraintMode::Hard || !std::isfinite(g0(j))) continue;
      const double d = std::log(static_cast<double>(std::max(N_, 2))) / beta_(j) * 1.000001;
      if (std::isfinite(up_(j)) && g0(j) + d > up_(j)) up_eff_(j) = g0(j) + d;
      if (std::isfinite(lo_(j)) && g0(j) - d < lo_(j)) lo_eff_(j) = g0(j) - d;
    }
    return true;
  }

  Twist block(const double* x, int j) const {
    Twist v;
    for (int i = 0; i < 6; ++i) v(i) = x[6 * j + i];
    return v;
  }

  /// Evaluates everything at x (cached); derivatives when `derivs`.
  bool evaluate(const double* x, bool derivs) {
    bool same = has_cache_;
    for (int i = 0; same && i < n_; ++i) same = x[i] == x_(i);
    if (same && (cache_derivs_ || !derivs)) return cache_ok_;
    for (int i = 0; i < n_; ++i) x_(i) = x[i];
    has_cache_ = true;
    cache_derivs_ = derivs;
    cache_ok_ = evaluateAt(derivs);
    return cache_ok_;
  }

  double f() const { return f_; }
  const Eigen::VectorXd& grad() const { return grad_; }
  const Eigen::VectorXd& g() const { return g_; }
  const Eigen::MatrixXd& J() const { return J_; }
  const HessianMatrix& H() const { return H_; }

  /// Smallest margin of class c along the last evaluated trajectory, unrelaxed bounds.
  double margin(int c) const {
    if (mode_[c] == ConstraintMode::Off) return kInf;
    double best = kInf;
    for (int k = 0; k < N_; ++k)
      for (int i = 0; i < kValues[c]; ++i) {
        const int j = off_[c] + i;
        const double val = graw_(j, k);
        if (std::isfinite(lo_(j))) best = std::min(best, val - lo_(j));
        if (std::isfinite(up_(j))) best = std::min(best, up_(j) - val);
      }
    return best;
  }
  /// Largest violation of the hard classes' relaxed bounds along the last evaluated trajectory.
  double hardViolation() const {
    double worst = 0.0;
    for (int k = 0; k < N_; ++k)
      for (int j = 0; j < V_; ++j) {
        if (mode_[cls_[j]] != ConstraintMode::Hard) continue;
        const double range = std::isfinite(lo_(j)) && std::isfinite(up_(j)) ? up_(j) - lo_(j) : 1.0;
        const double val = graw_(j, k);
        if (std::isfinite(up_eff_(j))) worst = std::max(worst, (val - up_eff_(j)) / range);
        if (std::isfinite(lo_eff_(j))) worst = std::max(worst, (lo_eff_(j) - val) / range);
      }
    return worst;
  }
  double finalErrorPx() const { return final_error_px_; }
  double slack(int c) const { return slack_[c] >= 0 ? x_(slack_[c]) : 0.0; }

  /// Initial guess of the first solve: the linearised least-squares twist v = -k A^+ e0 held over
  /// the horizon, k = sum t / sum t^2 (the stage terms' optimum for a linear model), clipped to
  /// 0.95 of the bounds.
  void linearGuess(double* x) const {
    const Points4 s0 = projectPoints(c0P_);
    Matrix6d A;
    sixFeatureInteraction(s0, c0P_.row(2).transpose(), A);
    const Vector6d e0 = sixFeatureError(sixFeatures(s0), sn_star_);
    const Vector6d sw = s_.feature_weights.cwiseSqrt();
    Matrix6d B = sw.asDiagonal() * A;
    Eigen::JacobiSVD<Matrix6d> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
    svd.setThreshold(1e-10);
    double st = 0.0, st2 = 0.0;
    for (double t : t_) st += t, st2 += t * t;
    const Vector6d v = -svd.solve(Vector6d(sw.cwiseProduct(e0))) * (st / st2);
    for (int j = 0; j < nb_; ++j)
      for (int i = 0; i < 6; ++i) {
        const double lim = 0.95 * s_.max_twist(i);
        x[6 * j + i] = std::isfinite(v(i)) ? std::clamp(v(i), -lim, lim) : 0.0;
      }
    for (int i = nv_; i < n_; ++i) x[i] = 0.0;
  }

  // ---- IPOPT ----
  Eigen::VectorXd x0_, x_best_, z_l_, z_u_, lambda_;
  bool warm_ = false;       ///< multipliers of the previous solve are available
  bool has_solution_ = false;
  double obj_best_ = 0.0;

  PredictiveSolveReport solve(double (*clock)()) {
    PredictiveSolveReport rep;
    const auto now = [clock] { return clock ? clock() : steadySeconds(); };
    const double t_begin = now();
    Ipopt::ApplicationReturnStatus status = Ipopt::Internal_Error;
    int iterations = 0;
    has_solution_ = false;
    {
      const std::lock_guard<std::mutex> lock(detail::ipoptMutex());
      try {
        app_->Options()->SetStringValue("warm_start_init_point", warm_ ? "yes" : "no");
        if (!Ipopt::IsValid(nlp_)) nlp_ = new Nlp(*this);
        status = app_->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp_)));
        if (Ipopt::IsValid(app_->Statistics())) iterations = app_->Statistics()->IterationCount();
      } catch (...) {
        status = Ipopt::NonIpopt_Exception_Thrown;
      }
    }
    rep.wall_time_s = now() - t_begin;
    rep.iterations = iterations;
    rep.solver_status = detail::ipoptStatusName(status);
    const bool converged = status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
    bool usable = converged && has_solution_ && x_best_.allFinite();
    if (usable) {
      // The solution's own trajectory: every hard class within its (relaxed) bounds.
      usable = evaluate(x_best_.data(), false) && hardViolation() <= 1e-6;
    } else if (has_solution_ && x_best_.allFinite()) {
      evaluate(x_best_.data(), false);
    }
    warm_ = usable;
    const bool late = status == Ipopt::Maximum_CpuTime_Exceeded || (s_.deadline_s > 0.0 && rep.wall_time_s > s_.deadline_s);
    rep.status = late ? PredictiveSolve::Late : usable ? PredictiveSolve::Solved : PredictiveSolve::Failed;
    if (has_solution_ && x_best_.allFinite() && cache_ok_) {
      rep.objective = f_;
      rep.v_first = block(x_best_.data(), 0);
      for (int c = 0; c < kPredictiveConstraints; ++c) {
        rep.slack[static_cast<std::size_t>(c)] = slack(c);
        rep.min_margin[static_cast<std::size_t>(c)] = margin(c);
      }
      rep.predicted_final_error_px = final_error_px_;
    } else {
      for (int c = 0; c < kPredictiveConstraints; ++c) rep.min_margin[static_cast<std::size_t>(c)] = kNaN;
      rep.predicted_final_error_px = kNaN;
    }
    return rep;
  }

 private:
  class Nlp final : public Ipopt::TNLP {
   public:
    explicit Nlp(Problem& p) : p_(p) {}
    bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                      IndexStyleEnum& index_style) override {
      n = p_.n_;
      m = p_.m_;
      nnz_jac_g = n * m;
      nnz_h_lag = n * (n + 1) / 2;
      index_style = C_STYLE;
      return true;
    }
    bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                         Ipopt::Number* g_u) override {
      for (int j = 0; j < p_.nb_; ++j)
        for (int i = 0; i < 6; ++i) {
          x_l[6 * j + i] = -p_.s_.max_twist(i);
          x_u[6 * j + i] = p_.s_.max_twist(i);
        }
      for (int i = p_.nv_; i < n; ++i) x_l[i] = 0.0, x_u[i] = detail::kIpoptInf;
      for (int r = 0; r < m; ++r) g_l[r] = -detail::kIpoptInf, g_u[r] = 0.0;
      return true;
    }
    bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                            Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) override {
      if (init_x)
        for (int i = 0; i < n; ++i) x[i] = p_.x0_(i);
      if (init_z)
        for (int i = 0; i < n; ++i) z_L[i] = p_.z_l_(i), z_U[i] = p_.z_u_(i);
      if (init_lambda)
        for (int r = 0; r < m; ++r) lambda[r] = p_.lambda_(r);
      return true;
    }
    bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
      if (!p_.evaluate(x, false)) return false;
      f = p_.f_;
      return std::isfinite(f);
    }
    bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
      if (!p_.evaluate(x, true)) return false;
      for (int i = 0; i < n; ++i) g[i] = p_.grad_(i);
      return true;
    }
    bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Number* g) override {
      if (!p_.evaluate(x, false)) return false;
      for (int r = 0; r < m; ++r) g[r] = p_.g_(r);
      return true;
    }
    bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Index, Ipopt::Index* iRow,
                    Ipopt::Index* jCol, Ipopt::Number* values) override {
      if (values == nullptr) {
        for (Ipopt::Index r = 0; r < m; ++r)
          for (Ipopt::Index c = 0; c < n; ++c) iRow[r * n + c] = r, jCol[r * n + c] = c;
        return true;
      }
      if (!p_.evaluate(x, true)) return false;
      for (Ipopt::Index r = 0; r < m; ++r)
        for (Ipopt::Index c = 0; c < n; ++c) values[r * n + c] = p_.J_(r, c);
      return true;
    }
    bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
                const Ipopt::Number* lambda, bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
                Ipopt::Number* values) override {
      if (values == nullptr) {
        int k = 0;
        for (Ipopt::Index r = 0; r < n; ++r)
          for (Ipopt::Index c = 0; c <= r; ++c) iRow[k] = r, jCol[k] = c, ++k;
        return true;
      }
      if (p_.s_.exact_hessian) {
        if (!p_.lagrangianHessian(x, obj_factor, lambda)) return false;
        int k = 0;
        for (Ipopt::Index r = 0; r < n; ++r)
          for (Ipopt::Index c = 0; c <= r; ++c) values[k++] = p_.HL_(r, c);
        return true;
      }
      if (!p_.evaluate(x, true)) return false;
      int k = 0;
      for (Ipopt::Index r = 0; r < n; ++r)
        for (Ipopt::Index c = 0; c <= r; ++c) values[k++] = obj_factor * p_.H_(r, c);
      return true;
    }
    void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number* z_L,
                           const Ipopt::Number* z_U, Ipopt::Index m, const Ipopt::Number*, const Ipopt::Number* lambda,
                           Ipopt::Number obj_value, const Ipopt::IpoptData*,
                           Ipopt::IpoptCalculatedQuantities*) override {
      if (n != p_.n_) return;
      for (int i = 0; i < n; ++i) {
        p_.x_best_(i) = x[i];
        p_.z_l_(i) = z_L ? z_L[i] : 0.0;
        p_.z_u_(i) = z_U ? z_U[i] : 0.0;
      }
      for (int r = 0; r < m; ++r) p_.lambda_(r) = lambda ? lambda[r] : 0.0;
      p_.obj_best_ = obj_value;
      p_.has_solution_ = true;
    }

   private:
    Problem& p_;
  };

  /// The Lagrangian's gradient obj_factor grad f + J^T lambda at the cached point into out.
  void lagrangianGradient(double obj_factor, const double* lambda, Eigen::Ref<Eigen::VectorXd> out) const {
    for (int i = 0; i < n_; ++i) {
      double acc = obj_factor * grad_(i);
      for (int r = 0; r < m_; ++r) acc += lambda[r] * J_(r, i);
      out(i) = acc;
    }
  }

  /// HL_ = the Lagrangian's Hessian by forward differences of its analytic gradient, symmetrised.
  bool lagrangianHessian(const double* x, double obj_factor, const double* lambda) {
    if (!evaluate(x, true)) return false;
    lagrangianGradient(obj_factor, lambda, gl0_);
    for (int i = 0; i < n_; ++i) xh_(i) = x[i];
    for (int i = 0; i < n_; ++i) {
      const double h = i < nv_ ? 1e-6 * s_.max_twist(i % 6) : 1e-6 * std::max(1.0, std::abs(x[i]));
      xh_(i) = x[i] + h;
      if (!evaluate(xh_.data(), true)) {
        // a step outside the prediction's domain: the other side
        xh_(i) = x[i] - h;
        if (!evaluate(xh_.data(), true)) return false;
        lagrangianGradient(obj_factor, lambda, gl1_);
        HL_.col(i) = (gl0_ - gl1_) / h;
      } else {
        lagrangianGradient(obj_factor, lambda, gl1_);
        HL_.col(i) = (gl1_ - gl0_) / h;
      }
      xh_(i) = x[i];
    }
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < i; ++j) HL_(i, j) = HL_(j, i) = 0.5 * (HL_(i, j) + HL_(j, i));
    return HL_.allFinite();
  }

  bool evaluateAt(bool derivs) {
    const double* x = x_.data();
    // Blocks: E_j = exp(v_j Tb), prefixes P_j = E_0 .. E_{j-1}, right Jacobians J_r(v_j Tb) Tb.
    std::array<Pose, kMaxPredictiveBlocks + 1> P;
    std::array<Matrix6d, kMaxPredictiveBlocks> JrTb;
    P[0] = Pose::Identity();
    for (int j = 0; j < nb_; ++j) {
      const double Tj = dur_[static_cast<std::size_t>(j)];
      const Vector6d xi = block(x, j) * Tj;
      P[static_cast<std::size_t>(j) + 1] = P[static_cast<std::size_t>(j)] * expSE3(xi);
      if (derivs) JrTb[static_cast<std::size_t>(j)] = rightJacobianSE3(xi) * Tj;
    }
    JointVector q_prev = q0_;
    JointVector q(6);
    Matrix86d Ls;
    if (derivs) G_.setZero();
    for (int k = 0; k < N_; ++k) {
      const int b = b_[k];
      const Twist vb = block(x, b);
      const Vector6d xi = vb * tau_[k];
      const Pose M = P[static_cast<std::size_t>(b)] * expSE3(xi);  // c0Mc(t_k)
      if (derivs) {
        Bk_.setZero();
        Bk_.block<6, 6>(0, 6 * b) = rightJacobianSE3(xi) * tau_[k];
        for (int i = 0; i < b; ++i) {
          // the sample's pose seen from the end of block i: R = P_{i+1}^-1 M
          const Pose R = P[static_cast<std::size_t>(i) + 1].inverse() * M;
          Bk_.block<6, 6>(0, 6 * i) = twistTransform(R.inverse()) * JrTb[static_cast<std::size_t>(i)];
        }
      }
      const Matrix3d Rt = M.linear().transpose();
      Points3x4 cP;
      for (int i = 0; i < 4; ++i) {
        cP.col(i) = Rt * (c0P_.col(i) - M.translation());
        if (!(cP(2, i) > kPredictedMinDepth)) return false;
      }
      const Points4 s = projectPoints(cP);
      if (!(minEdgeLength(s) > 1e-12)) return false;
      const Vector4d Z = cP.row(2).transpose();
      const Vector6d e = sixFeatureError(sixFeatures(s), sn_star_);
      r_.segment<6>(r_feat_ + 6 * k) = sw_[k] * wq_.cwiseProduct(e);
      const bool last = k == N_ - 1;
      if (last) {
        r_.segment<6>(r_term_) = wt_.cwiseProduct(e);
        double mx = 0.0;
        for (int i = 0; i < 4; ++i)
          mx = std::max(mx, std::hypot(s_.camera.fx * (s(0, i) - s_star_(0, i)), s_.camera.fy * (s(1, i) - s_star_(1, i))));
        final_error_px_ = mx;
      }
      const bool need_ls = derivs || wp_ > 0.0;
      if (need_ls) stackedInteraction4(s, Z, Ls);
      if (derivs) {
        Matrix6d A;
        sixFeatureInteraction(s, Z, A);
        const Matrix6d WA = (sw_[k] * wq_).asDiagonal() * A;
        G_.block(r_feat_ + 6 * k, 0, 6, nv_) = WA.lazyProduct(Bk_);
        if (last) {
          const Matrix6d WT = wt_.asDiagonal() * A;
          G_.block(r_term_, 0, 6, nv_) = WT.lazyProduct(Bk_);
        }
      }
      if (wp_ > 0.0) {
        const double w = wp_ * sw_[k];
        for (int i = 0; i < 4; ++i) {
          r_(r_pts_ + 8 * k + 2 * i) = w * (s(0, i) - s_star_(0, i));
          r_(r_pts_ + 8 * k + 2 * i + 1) = w * (s(1, i) - s_star_(1, i));
        }
        if (derivs) G_.block(r_pts_ + 8 * k, 0, 8, nv_) = (w * Ls).lazyProduct(Bk_);
      }
      if (mode_[kVisibility] != ConstraintMode::Off) {
        const int o = off_[kVisibility];
        for (int i = 0; i < 4; ++i) {
          graw_(o + 2 * i, k) = s_.camera.u0 + s_.camera.fx * s(0, i);
          graw_(o + 2 * i + 1, k) = s_.camera.v0 + s_.camera.fy * s(1, i);
        }
        if (derivs) {
          Matrix86d Lpx = Ls;
          for (int i = 0; i < 4; ++i) Lpx.row(2 * i) *= s_.camera.fx, Lpx.row(2 * i + 1) *= s_.camera.fy;
          dgraw_.block(k * V_ + o, 0, 8, nv_) = Lpx.lazyProduct(Bk_);
        }
      }
      if (needsJoints() || mode_[kWorkspace] != ConstraintMode::Off) {
        const Pose bMc = bMc0_ * M;
        if (needsJoints()) {
          if (arm_->ikNearest(bMc * cMe_, q_prev, q, IkLimits::Ignore) != IkStatus::Ok) return false;
          q_prev = q;
          ArmFrames F;
          armFrames(arm_->parameters(), q, F);
          const Matrix6d J6 = flangeJacobian(F);
          const Eigen::PartialPivLU<Matrix6d> lu(J6);
          if (!(std::abs(lu.determinant()) > 1e-12)) return false;
          const Matrix6d D = lu.solve(eVc_);  // dq / d(camera body twist)
          if (mode_[kJointLimits] != ConstraintMode::Off) {
            graw_.block<6, 1>(off_[kJointLimits], k) = q;
            if (derivs) dgraw_.block(k * V_ + off_[kJointLimits], 0, 6, nv_) = D.lazyProduct(Bk_);
          }
          if (mode_[kJointSpeeds] != ConstraintMode::Off) {
            const Vector6d qd = D * vb;
            graw_.block<6, 1>(off_[kJointSpeeds], k) = qd;
            if (derivs) {
              // q_dot = eJe(q)^-1 eVc v: d q_dot = -eJe^-1 (d eJe) q_dot = -eJe^-1 W dq, dq = D dxi.
              const Matrix6d WD = flangeJacobianRate(F, qd) * D;
              const Matrix6d S = -lu.solve(WD);
              auto rows = dgraw_.block(k * V_ + off_[kJointSpeeds], 0, 6, nv_);
              rows = S.lazyProduct(Bk_);
              rows.block<6, 6>(0, 6 * b) += D;
            }
          }
        }
        if (mode_[kWorkspace] != ConstraintMode::Off) {
          const Vector3d p = bMc.translation();
          graw_.block<3, 1>(off_[kWorkspace], k) = workspaceCoordinates(*ws_, p);
          if (derivs) {
            const Vector3d d = p - ws_->centre;
            const double rho2 = d.x() * d.x() + d.y() * d.y(), rho = std::sqrt(rho2), R2 = rho2 + d.z() * d.z();
            if (!(rho > 1e-12)) return false;
            const double R = std::sqrt(R2);
            Matrix3d Gw;
            Gw.row(0) = d.transpose() / R;
            Gw.row(1) << -d.z() * d.x() / (rho * R2), -d.z() * d.y() / (rho * R2), rho / R2;
            Gw.row(2) << -d.y() / rho2, d.x() / rho2, 0.0;
            Eigen::Matrix<double, 3, 6> Dw;
            Dw.leftCols<3>() = Gw * bMc.linear();
            Dw.rightCols<3>().setZero();
            dgraw_.block(k * V_ + off_[kWorkspace], 0, 3, nv_) = Dw.lazyProduct(Bk_);
          }
        }
      }
    }
    // rates
    for (int j = 0; j < nb_; ++j) {
      const Twist d = block(x, j) - (j == 0 ? v_prev_ : block(x, j - 1));
      r_.segment<6>(r_rate_ + 6 * j) = wr_.cwiseProduct(d);
      r_.segment<6>(r_eff_ + 6 * j) = we_.cwiseProduct(block(x, j));
      if (derivs) {
        for (int i = 0; i < 6; ++i) {
          G_(r_rate_ + 6 * j + i, 6 * j + i) = wr_(i);
          if (j > 0) G_(r_rate_ + 6 * j + i, 6 * (j - 1) + i) = -wr_(i);
          G_(r_eff_ + 6 * j + i, 6 * j + i) = we_(i);
        }
      }
    }
    if (!r_.allFinite() || !graw_.allFinite()) return false;
    // objective
    f_ = r_.squaredNorm();
    for (int c = 0; c < kPredictiveConstraints; ++c)
      if (slack_[c] >= 0) {
        const double sg = x[slack_[c]];
        f_ += s_.penalty[static_cast<std::size_t>(c)] * (sg + 0.5 * sg * sg);
      }
    if (derivs) {
      for (int i = 0; i < nv_; ++i) {
        double acc = 0.0;
        for (int r = 0; r < nr_; ++r) acc += G_(r, i) * r_(r);
        grad_(i) = 2.0 * acc;
      }
      H_.setZero();
      for (int i = 0; i < nv_; ++i)
        for (int j = 0; j <= i; ++j) {
          double acc = 0.0;
          for (int r = 0; r < nr_; ++r) acc += G_(r, i) * G_(r, j);
          H_(i, j) = H_(j, i) = 2.0 * acc;
        }
      for (int c = 0; c < kPredictiveConstraints; ++c)
        if (slack_[c] >= 0) {
          const double pen = s_.penalty[static_cast<std::size_t>(c)];
          grad_(slack_[c]) = pen * (1.0 + x[slack_[c]]);
          H_(slack_[c], slack_[c]) = pen;
        }
    }
    // aggregated constraints: per value and side, the smooth maximum over the samples
    if (derivs) J_.setZero();
    if (per_sample_) {
      for (int k = 0; k < N_; ++k)
        for (int j = 0; j < V_; ++j) {
          const int c = cls_[j];
          const bool hard = mode_[c] == ConstraintMode::Hard;
          for (int side = 0; side < 2; ++side) {
            const int row = 2 * (k * V_ + j) + side;
            const double bound = side == 0 ? (hard ? up_eff_(j) : up_(j)) : (hard ? lo_eff_(j) : lo_(j));
            if (!std::isfinite(bound)) {
              g_(row) = -1.0;
              continue;
            }
            const double sign = side == 0 ? 1.0 : -1.0;
            g_(row) = sign * (graw_(j, k) - bound);
            if (slack_[c] >= 0) g_(row) -= x[slack_[c]];
            if (derivs) {
              for (int i = 0; i < nv_; ++i) J_(row, i) = sign * dgraw_(k * V_ + j, i);
              if (slack_[c] >= 0) J_(row, slack_[c]) = -1.0;
            }
          }
        }
      return std::isfinite(f_) && g_.allFinite() && (!derivs || (grad_.allFinite() && J_.allFinite()));
    }
    for (int j = 0; j < V_; ++j) {
      const int c = cls_[j];
      const bool hard = mode_[c] == ConstraintMode::Hard;
      for (int side = 0; side < 2; ++side) {
        const int row = 2 * j + side;
        const double bound = side == 0 ? (hard ? up_eff_(j) : up_(j)) : (hard ? lo_eff_(j) : lo_(j));
        if (!std::isfinite(bound)) {
          g_(row) = -1.0;  // no bound on this side: inactive
          continue;
        }
        const double sign = side == 0 ? 1.0 : -1.0;
        double mx = -kInf;
        for (int k = 0; k < N_; ++k) mx = std::max(mx, sign * (graw_(j, k) - bound));
        double sum = 0.0;
        for (int k = 0; k < N_; ++k) sum += std::exp(beta_(j) * (sign * (graw_(j, k) - bound) - mx));
        g_(row) = mx + std::log(sum) / beta_(j);
        if (slack_[c] >= 0) g_(row) -= x[slack_[c]];
        if (derivs) {
          for (int k = 0; k < N_; ++k) {
            const double w = std::exp(beta_(j) * (sign * (graw_(j, k) - bound) - mx)) / sum;
            for (int i = 0; i < nv_; ++i) J_(row, i) += w * sign * dgraw_(k * V_ + j, i);
          }
          if (slack_[c] >= 0) J_(row, slack_[c]) = -1.0;
        }
      }
    }
    return std::isfinite(f_) && g_.allFinite() && (!derivs || (grad_.allFinite() && J_.allFinite()));
  }

  const PredictiveSettings s_;
  std::optional<SerialArm> arm_;
  Pose eMc_ = Pose::Identity(), cMe_ = Pose::Identity();
  Matrix6d eVc_ = Matrix6d::Identity();
  std::optional<WorkspaceBounds> ws_;
  std::array<ConstraintMode, kPredictiveConstraints> mode_{};
  int N_ = 0, nb_ = 0, nv_ = 0, n_ = 0, m_ = 0, V_ = 0, ns_ = 0, nr_ = 0;
  int r_feat_ = 0, r_term_ = 0, r_pts_ = 0, r_rate_ = 0, r_eff_ = 0;
  std::array<double, kMaxPredictiveBlocks> dur_{};
  std::vector<double> t_, tau_, sw_;
  std::vector<int> b_, cls_;
  std::array<int, kPredictiveConstraints> off_{}, slack_{};
  Eigen::VectorXd lo_, up_, lo_eff_, up_eff_, beta_;
  Vector6d wq_, wt_, wr_, we_;
  double wp_ = 0.0;
  // state
  Points3x4 c0P_ = Points3x4::Zero();
  Points4 s_star_ = Points4::Zero();
  Vector6d sn_star_ = Vector6d::Zero();
  Twist v_prev_ = Twist::Zero();
  JointVector q0_;
  Pose bMc0_ = Pose::Identity();
  // cache
  Eigen::VectorXd x_, r_, g_, grad_;
  Eigen::MatrixXd G_, graw_, dgraw_, J_;
  HessianMatrix H_, HL_;
  Eigen::VectorXd gl0_, gl1_, xh_;
  BodyJacobian Bk_;
  double f_ = 0.0, final_error_px_ = 0.0;
  bool has_cache_ = false, cache_derivs_ = false, cache_ok_ = false, per_sample_ = false;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
  Ipopt::SmartPtr<Nlp> nlp_;

  friend class PredictiveController;
};

// ------------------------------------------------------------------ the background solver

class PredictiveController::Worker {
 public:
  explicit Worker(PredictiveController& owner) : owner_(owner), thread_([this] { run(); }) {}
  ~Worker() {
    {
      const std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    cv_.notify_one();
    thread_.join();
  }

  /// Queues the newest state (replacing a queued one not yet taken). Never blocks on a solve.
  void post(const PredictiveState& st, double t0, const Points4& s_star, const PredictivePlan& warm) {
    {
      const std::lock_guard<std::mutex> lock(m_);
      job_ = st;
      job_t0_ = t0;
      job_star_ = s_star;
      job_warm_ = warm;
      has_job_ = true;
    }
    cv_.notify_one();
  }

  /// A finished solve, if one is ready and the lock is free (never waits).
  bool take(PredictiveSolveReport& rep, PredictivePlan& plan, PredictiveState& st) {
    std::unique_lock<std::mutex> lock(m_, std::try_to_lock);
    if (!lock.owns_lock() || !has_result_) return false;
    rep = res_report_;
    plan = res_plan_;
    st = res_state_;
    has_result_ = false;
    return true;
  }
  bool busy() {
    const std::lock_guard<std::mutex> lock(m_);
    return busy_ || has_job_;
  }
  void clear() {
    const std::lock_guard<std::mutex> lock(m_);
    has_job_ = false;
    has_result_ = false;
  }

 private:
  void run() {
    for (;;) {
      PredictiveState st;
      double t0 = 0.0;
      Points4 star;
      PredictivePlan warm;
      {
        std::unique_lock<std::mutex> lock(m_);
        cv_.wait(lock, [this] { return stop_ || has_job_; });
        if (stop_) return;
        st = job_;
        t0 = job_t0_;
        star = job_star_;
        warm = job_warm_;
        has_job_ = false;
        busy_ = true;
      }
      PredictivePlan plan;
      const PredictiveSolveReport rep = owner_.solveInto(st, t0, star, warm, plan);
      {
        const std::lock_guard<std::mutex> lock(m_);
        res_report_ = rep;
        res_plan_ = plan;
        res_state_ = st;
        has_result_ = true;
        busy_ = false;
      }
    }
  }

  PredictiveController& owner_;
  std::mutex m_;
  std::condition_variable cv_;
  bool stop_ = false, has_job_ = false, has_result_ = false, busy_ = false;
  PredictiveState job_;
  double job_t0_ = 0.0;
  Points4 job_star_ = Points4::Zero();
  PredictivePlan job_warm_;
  PredictiveSolveReport res_report_;
  PredictivePlan res_plan_;
  PredictiveState res_state_;
  std::thread thread_;
};

// ------------------------------------------------------------------ the controller

PredictiveController::PredictiveController(const PredictiveSettings& settings, const PointDepthSettings& depth,
                                           const PredictiveArmModel* arm)
    : s_(settings), standard_depth_(depth, 4), depth_(&standard_depth_), Z_(Eigen::VectorXd::Ones(4)) {
  if (const std::string why = settings.validate(); !why.empty()) throw InvalidArgument(why);
  problem_ = std::make_unique<Problem>(settings, arm);
  needs_arm_ = problem_->needsJoints();
  state_.q.setZero(6);
  if (s_.solve_mode == PredictiveSolveMode::Background) worker_ = std::make_unique<Worker>(*this);
}

PredictiveController::~PredictiveController() { worker_.reset(); }

void PredictiveController::setDesired(const Points4& s_star) {
  if (!s_star.allFinite()) throw InvalidArgument("PredictiveController::setDesired: s_star: must be finite");
  s_star_ = s_star;
  has_desired_ = true;
}
void PredictiveController::setDepth(PointDepth* depth) { depth_ = depth ? depth : &standard_depth_; }
void PredictiveController::setSolveClock(double (*clock)()) { clock_ = clock; }
ConstraintMode PredictiveController::mode(int c) const {
  return problem_->mode(checkedIndex("PredictiveController::mode", "c", c, kPredictiveConstraints));
}
int PredictiveController::variables() const { return problem_->n(); }
int PredictiveController::constraints() const { return problem_->m(); }

void PredictiveController::start(const ControlInput&) {
  if (worker_) worker_->clear();
  plan_ = PredictivePlan{};
  problem_->warm_ = false;
  frames_since_solve_ = 0;
  unsolved_run_ = 0;
  last_command_.setZero();
  frame_status_ = PredictiveSolve::None;
}

void PredictiveController::prepare(const PredictiveState& state) {
  const char* why = "";
  problem_->setState(state, s_star_, why);
}

bool PredictiveController::objective(const double* x, double& f, double* grad) {
  if (!problem_->evaluate(x, grad != nullptr)) return false;
  f = problem_->f();
  if (grad)
    for (int i = 0; i < problem_->n(); ++i) grad[i] = problem_->grad()(i);
  return true;
}

bool PredictiveController::constraintValues(const double* x, double* g) {
  if (!problem_->evaluate(x, false)) return false;
  for (int r = 0; r < problem_->m(); ++r) g[r] = problem_->g()(r);
  return true;
}

bool PredictiveController::constraintJacobian(const double* x, double* J) {
  if (!problem_->evaluate(x, true)) return false;
  const int n = problem_->n();
  for (int r = 0; r < problem_->m(); ++r)
    for (int c = 0; c < n; ++c) J[r * n + c] = problem_->J()(r, c);
  return true;
}

/// Solves from `st` with the warm start `warm` (the plan being played); writes the plan.
PredictiveSolveReport PredictiveController::solveInto(const PredictiveState& st, double t0, const Points4& s_star,
                                                      const PredictivePlan& warm, PredictivePlan& out) {
  Problem& p = *problem_;
  PredictiveSolveReport rep;
  const char* why = "";
  if (!p.setState(st, s_star, why)) {
    rep.status = PredictiveSolve::Failed;
    rep.solver_status = why;
    p.warm_ = false;
    for (double& m : rep.min_margin) m = kNaN;
    rep.predicted_final_error_px = kNaN;
    return rep;
  }
  // Warm start: the plan being played, shifted to this frame (each block at its middle); the
  // linearised guess when there is none.
  if (warm.valid) {
    const double shift = t0 - warm.t0_s;
    const std::array<double, kMaxPredictiveBlocks> dur = blockDurations(s_);
    double start = 0.0;
    for (int j = 0; j < s_.blocks; ++j) {
      const double d = dur[static_cast<std::size_t>(j)];
      double tau = shift + start + 0.5 * d;
      start += d;
      // beyond the old plan's end: its last block
      if (tau >= warm.horizon()) tau = warm.horizon() - 0.5 * warm.duration[static_cast<std::size_t>(warm.blocks - 1)];
      const Twist v = warm.twistAt(std::max(tau, 0.0));
      for (int i = 0; i < 6; ++i) p.x0_(6 * j + i) = std::clamp(v(i), -s_.max_twist(i), s_.max_twist(i));
    }
    for (int i = p.nv(); i < p.n(); ++i) p.x0_(i) = 0.0;
  } else {
    p.x0_.setZero();
    p.warm_ = false;
  }
  if (!warm.valid && s_.multi_start) {
    // Cold start: the best of several guesses.
    std::optional<PredictiveSolveReport> best;
    Eigen::VectorXd xb, zl, zu, lam;
    double wall = 0.0;
    int iterations = 0;
    for (int guess = 0; guess < 4; ++guess) {
      p.x0_.setZero();
      if (guess == 1) p.linearGuess(p.x0_.data());
      for (int j = 0; guess >= 2 && j < s_.blocks; ++j) p.x0_(6 * j + 5) = (guess == 2 ? 0.9 : -0.9) * s_.max_twist(5);
      p.warm_ = false;
      const PredictiveSolveReport r = p.solve(clock_);
      wall += r.wall_time_s;
      iterations += r.iterations;
      if (r.status == PredictiveSolve::Solved && (!best || r.objective < best->objective)) {
        best = r;
        xb = p.x_best_;
        zl = p.z_l_;
        zu = p.z_u_;
        lam = p.lambda_;
      } else if (!best && guess == 0) {
        best = r;  // the outcome to report if none is solved
      }
    }
    rep = *best;
    rep.wall_time_s = wall;
    rep.iterations = iterations;
    if (rep.status == PredictiveSolve::Solved) {
      p.x_best_ = xb;
      p.z_l_ = zl;
      p.z_u_ = zu;
      p.lambda_ = lam;
      p.warm_ = true;
      p.evaluate(p.x_best_.data(), false);
    }
    if (s_.deadline_s > 0.0 && wall > s_.deadline_s) rep.status = PredictiveSolve::Late;
  } else {
    rep = p.solve(clock_);
  }
  if (rep.status == PredictiveSolve::Solved) {
    out.valid = true;
    out.t0_s = t0;
    out.blocks = s_.blocks;
    out.duration = blockDurations(s_);
    for (int j = 0; j < s_.blocks; ++j) {
      Twist v = p.block(p.x_best_.data(), j);
      for (int i = 0; i < 6; ++i) v(i) = std::clamp(v(i), -s_.max_twist(i), s_.max_twist(i));
      out.v[static_cast<std::size_t>(j)] = v;
    }
  }
  return rep;
}

void PredictiveController::adopt(const PredictiveSolveReport& r, const PredictivePlan& p) {
  report_ = r;
  ++stats_.solves;
  stats_.iterations_total += r.iterations;
  stats_.iterations_max = std::max(stats_.iterations_max, r.iterations);
  stats_.wall_time_total_s += r.wall_time_s;
  stats_.wall_time_max_s = std::max(stats_.wall_time_max_s, r.wall_time_s);
  const long bin = std::clamp(static_cast<long>(r.wall_time_s / 1e-4), 0L,
                              static_cast<long>(stats_.wall_time_histogram.size()) - 1);
  ++stats_.wall_time_histogram[static_cast<std::size_t>(bin)];
  switch (r.status) {
    case PredictiveSolve::Solved:
      ++stats_.solved;
      plan_ = p;
      unsolved_run_ = 0;
      for (int c = 0; c < kPredictiveConstraints; ++c) {
        const double sg = r.slack[static_cast<std::size_t>(c)];
        stats_.max_slack[static_cast<std::size_t>(c)] = std::max(stats_.max_slack[static_cast<std::size_t>(c)], sg);
        if (sg > 1e-9) ++stats_.solves_with_slack[static_cast<std::size_t>(c)];
      }
      break;
    case PredictiveSolve::Late:
      ++stats_.late;
      ++unsolved_run_;
      break;
    default:
      ++stats_.failed;
      ++unsolved_run_;
      break;
  }
  stats_.max_consecutive_unsolved = std::max(stats_.max_consecutive_unsolved, unsolved_run_);
}

const PredictiveSolveReport& PredictiveController::solve(const PredictiveState& state, double t0_s) {
  PredictivePlan p;
  const PredictiveSolveReport r = solveInto(state, t0_s, s_star_, plan_, p);
  if (r.status == PredictiveSolve::Solved) state_ = state;
  adopt(r, p);
  return report_;
}

StepStatus PredictiveController::update(const ControlInput& in, Command& command) {
  command.kind = CommandKind::CameraTwist;
  command.value.setZero(6);
  // A finished background solve is adopted at the first cycle after it is ready.
  bool adopted = false;
  if (worker_) {
    PredictiveSolveReport r;
    PredictivePlan p;
    PredictiveState st;
    if (worker_->take(r, p, st)) {
      if (r.status == PredictiveSolve::Solved) state_ = st;
      adopt(r, p);
      adopted = true;
    }
  }
  if (in.measurements) {
    const Measurements& m = *in.measurements;
    ++stats_.frames;
    if (m.xy.cols() != 4 || m.point_status.size() != 4 || !has_desired_) {  // a programming error
      error_norm_ = kNaN;
      last_command_.setZero();
      return StepStatus::InvalidInput;
    }
    for (FeatureStatus fs : m.point_status)
      if (fs != FeatureStatus::Ok) {
        error_norm_ = kNaN;
        last_command_.setZero();
        return StepStatus::FeatureLost;
      }
    const Points4 s = m.xy;
    if (!s.allFinite()) {
      error_norm_ = kNaN;
      last_command_.setZero();
      return StepStatus::NotFinite;
    }
    error_norm_ = (s - s_star_).norm();
    if (!depth_->depths(in, m, Z_) || Z_.size() != 4 || !Z_.allFinite()) {
      last_command_.setZero();
      return StepStatus::NotFinite;
    }
    PredictiveState st;
    st.s = s;
    st.Z = Z_;
    st.v_prev = last_command_;
    if (in.robot) {
      if (in.robot->q.size() == 6) st.q = in.robot->q;
      if (in.robot->has_camera_pose) st.bMc = in.robot->bMc;
    }
    if (needs_arm_ && st.q.size() != 6) {
      last_command_.setZero();
      return StepStatus::KinematicsFailed;
    }
    const double t0 = in.time_s;
    const bool due = frames_since_solve_ % s_.solve_every == 0;
    ++frames_since_solve_;
    if (!due) {
      frame_status_ = PredictiveSolve::Held;
      ++stats_.held;
    } else if (worker_) {
      worker_->post(st, t0, s_star_, plan_);
      frame_status_ = adopted ? report_.status : PredictiveSolve::Held;
      if (!adopted) ++stats_.held;
    } else {
      solve(st, t0);
      frame_status_ = report_.status;
    }
  }
  // The plan's twist now (zero once the plan is exhausted, or before the first plan).
  if (plan_.valid) {
    const double tau = in.time_s - plan_.t0_s;
    if (tau >= plan_.horizon()) ++stats_.exhausted_cycles;
    Twist v = plan_.twistAt(tau);
    for (int i = 0; i < 6; ++i) v(i) = std::clamp(v(i), -s_.max_twist(i), s_.max_twist(i));
    if (!v.allFinite()) v.setZero();
    command.value = v;
    last_command_ = v;
  } else {
    last_command_.setZero();
  }
  return StepStatus::Ok;
}

Points4 PredictiveController::predictedPoints(double tau) const {
  const Points3x4 c0P = backProject(state_.s, state_.Z);
  const Pose cMc0 = plan_.displacementAt(tau).inverse();
  Points3x4 cP;
  for (int i = 0; i < 4; ++i) cP.col(i) = cMc0 * Vector3d(c0P.col(i));
  return projectPoints(cP);
}

bool PredictiveController::predictedJoints(double tau, JointVector& q) const {
  const SerialArm* arm = problem_->arm();
  if (!arm || state_.q.size() != 6) return false;
  // Branch followed along a fine grid, as the constraint does along its samples.
  const int steps = std::max(1, static_cast<int>(std::ceil(tau / 0.01)));
  JointVector prev = state_.q;
  q = prev;
  for (int k = 1; k <= steps; ++k) {
    const Pose bMe = state_.bMc * plan_.displacementAt(tau * k / steps) * problem_->cMe();
    if (arm->ikNearest(bMe, prev, q, IkLimits::Ignore) != IkStatus::Ok) return false;
    prev = q;
  }
  return true;
}

}  // namespace vservo
