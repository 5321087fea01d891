#include <mutex>
#include <optional>
#include "vservo/planning/planner.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include <Eigen/SVD>
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/features/point.hpp"
#include "vservo/core/units.hpp"
#include "ipopt_common.hpp"

namespace vservo {

namespace {

using detail::ipoptMutex;
using detail::ipoptStatusName;

constexpr double kPlannerMinDepth = 1e-9;  // m: a point nearer than this is behind the camera

Points4 imageAfter(const Points3x4& c0P, const Pose& c0Mc, Points3x4* cP_out = nullptr) {
  const Pose cMc0 = c0Mc.inverse();
  Points3x4 cP;
  for (int i = 0; i < 4; ++i) cP.col(i) = cMc0 * Vector3d(c0P.col(i));
  if (cP_out) *cP_out = cP;
  return projectPoints(cP);
}

Vector4d pixelErrors(const CameraIntrinsics& cam, const Points4& s, const Points4& s_star) {
  Vector4d e;
  for (int i = 0; i < 4; ++i)
    e(i) = std::hypot(cam.fx * (s(0, i) - s_star(0, i)), cam.fy * (s(1, i) - s_star(1, i)));
  return e;
}

struct StageSpec {
  std::string name;
  std::array<int, 6> vars{};
  int nvar = 0;
  Vector6d weights = Vector6d::Zero();
};

constexpr std::array<const char*, 6> kTwistNames = {"v_x", "v_y", "v_z", "w_x", "w_y", "w_z"};

/// The stage's peaks without velocity bounds or constraints (exact model): Gauss-Newton with
/// step halving from the unclipped linearised guess. False when it does not bring the stage's
/// weighted feature error below 1e-14 (then nothing is said about the bounds).
bool unboundedStagePeaks(const StageSpec& spec, const Points3x4& csP, const Vector6d& sn_star, double F, Twist& v) {
  const Points4 s0 = projectPoints(csP);
  Matrix6d A;
  sixFeatureInteraction(s0, csP.row(2).transpose(), A);
  const Vector6d sw = spec.weights.cwiseSqrt();
  auto solveStep = [&](const Matrix6d& G, const Vector6d& e) {
    Matrix6d B = Matrix6d::Zero();
    for (int i = 0; i < spec.nvar; ++i) B.col(spec.vars[i]) = sw.cwiseProduct(G.col(spec.vars[i]));
    Eigen::JacobiSVD<Matrix6d> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
    svd.setThreshold(1e-10);
    Vector6d dx = svd.solve(Vector6d(-sw.cwiseProduct(e)));
    for (int j = 0; j < 6; ++j)
      if (spec.weights(j) == 0.0 && std::find(spec.vars.begin(), spec.vars.begin() + spec.nvar, j) ==
                                        spec.vars.begin() + spec.nvar)
        dx(j) = 0.0;
    return dx;
  };
  v = solveStep(A * F, sixFeatureError(sixFeatures(s0), sn_star));
  Vector6d unused;
  double f = exactStageObjective(csP, sn_star, spec.weights, v, F, &unused);
  if (!std::isfinite(f)) return false;
  for (int it = 0; it < 50 && f > 1e-14; ++it) {
    Matrix6d G;
    if (!exactStageErrorJacobian(csP, v, F, G)) return false;
    const Vector6d xi = v * F;
    const Pose M = expSE3(xi);
    const Points4 s = projectPoints(M.inverse() * csP);
    const Vector6d dx = solveStep(G, sixFeatureError(sixFeatures(s), sn_star));
    double step = 1.0;
    bool better = false;
    for (int h = 0; h < 30; ++h, step *= 0.5) {
      const Twist cand = v + step * dx;
      const double fc = exactStageObjective(csP, sn_star, spec.weights, cand, F, nullptr);
      if (std::isfinite(fc) && fc < f) {
        v = cand;
        f = fc;
        better = true;
        break;
      }
    }
    if (!better) break;
  }
  return f <= 1e-14 && v.allFinite();
}

/// When the stage's unbounded peaks exceed max_twist: which components, and the t_f that would
/// fit them (every profile's area is proportional to t_f). Empty when they fit.
std::string boundNote(const StageSpec& spec, const PlannerSettings& st, const Twist& v_req, double F) {
  double worst = 1.0;
  int j_worst = -1;
  for (int i = 0; i < spec.nvar; ++i) {
    const int j = spec.vars[i];
    const double ratio = std::abs(v_req(j)) / st.max_twist(j);
    if (ratio > worst * (1.0 + 1e-3)) {
      worst = ratio;
      j_worst = j;
    }
  }
  if (j_worst < 0) return {};
  const bool angular = j_worst >= 3;
  const double need = std::abs(v_req(j_worst)) * F, can = st.max_twist(j_worst) * F;
  const char axis = "xyz"[j_worst % 3];
  std::ostringstream m;
  m << "stage " << spec.name << " at the " << kTwistNames[static_cast<std::size_t>(j_worst)] << " bound: the image asks for ";
  if (angular)
    m << "a turn of " << formatNumber(need * kDegPerRad, 4) << " deg about the camera's " << axis
      << " axis, and " << toString(st.profile.shape) << " over t_f_s = " << formatNumber(st.profile.t_f, 4) << " at |"
      << kTwistNames[static_cast<std::size_t>(j_worst)] << "| <= " << formatNumber(st.max_twist(j_worst), 4)
      << " rad/s turns at most " << formatNumber(can * kDegPerRad, 4) << " deg";
  else
    m << "a move of " << formatNumber(need, 4) << " m along the camera's " << axis << " axis, and "
      << toString(st.profile.shape) << " over t_f_s = " << formatNumber(st.profile.t_f, 4) << " at |"
      << kTwistNames[static_cast<std::size_t>(j_worst)] << "| <= " << formatNumber(st.max_twist(j_worst), 4)
      << " m/s moves at most " << formatNumber(can, 4) << " m";
  m << ": t_f_s >= " << formatNumber(std::ceil(st.profile.t_f * worst * 10.0) / 10.0, 4) << " needed (or max_twist "
    << kTwistNames[static_cast<std::size_t>(j_worst)] << " >= " << formatNumber(std::abs(v_req(j_worst)) * 1.0005, 3)
    << (angular ? " rad/s)" : " m/s)");
  return m.str();
}

// Everything one stage's optimisation evaluates, preallocated at construction.
class StageEvaluator {
 public:
  StageEvaluator(const PlannerSettings& st, const StageSpec& spec, const Points3x4& csP,
                 const Pose& bMcs, const Vector6d& sn_star,
                 const std::vector<TrajectoryConstraint*>& constraints,
                 const std::vector<Pose>& prefix)
      : st_(st), spec_(spec), csP_(csP), bMcs_(bMcs), sn_star_(sn_star), cons_(constraints),
        prefix_(prefix) {
    F_end_ = st.profile.area();
    const int N = st.samples_per_stage;
    F_k_.resize(N);
    for (int k = 0; k < N; ++k) F_k_[k] = st.profile.integral(st.profile.t_f * (k + 1) / N);
    per_sample_ = 0;
    int max_size = 0;
    for (TrajectoryConstraint* c : cons_) {
      offsets_.push_back(per_sample_);
      per_sample_ += c->size();
      max_size = std::max(max_size, c->size());
    }
    lo_.resize(per_sample_);
    up_.resize(per_sample_);
    for (std::size_t c = 0; c < cons_.size(); ++c)
      cons_[c]->bounds(lo_.segment(offsets_[c], cons_[c]->size()),
                       up_.segment(offsets_[c], cons_[c]->size()));
    m_raw_ = per_sample_ * N;
    aggregate_ = st.constraint_aggregation == ConstraintAggregation::SmoothMax && m_raw_ > 0;
    m_ = aggregate_ ? 2 * per_sample_ : m_raw_;
    g_plus_.resize(m_);
    g_minus_.resize(m_);
    g_raw_.resize(m_raw_);
    dg_raw_.resize(m_raw_, 6);
    D_.resize(std::max(max_size, 1), 6);
    analytic_ = st.analytic_constraint_jacobian;
    beta_.resize(per_sample_);
    for (int j = 0; j < per_sample_; ++j) {
      // Smooth maximum over the N samples, sharp enough that it over-estimates the true maximum
      // by at most log(N) / beta = aggregation_slack * (bound range) (default 1e-3 of the range).
      const double range = std::isfinite(lo_(j)) && std::isfinite(up_(j)) ? up_(j) - lo_(j) : 1.0;
      beta_(j) = std::log(static_cast<double>(N)) / (st.aggregation_slack * std::max(range, 1e-9));
    }
    scratch_.resize(std::max(max_size, 1));
    // Linearisation at the stage start (initial guess, FixedInteraction model).
    s_start_ = projectPoints(csP_);
    Z_start_ = csP_.row(2).transpose();
    sixFeatureInteraction(s_start_, Z_start_, A_start_);
    sn_start_ = sixFeatures(s_start_);
  }

  int nvar() const { return spec_.nvar; }
  int m() const { return m_; }
  double area() const { return F_end_; }
  int objectiveEvaluations() const { return n_obj_; }
  int trajectoryEvaluations() const { return n_traj_; }

  Twist twist(const double* x) const {
    Twist v = Twist::Zero();
    for (int i = 0; i < spec_.nvar; ++i) v(spec_.vars[i]) = x[i];
    return v;
  }

  void toVariables(const Twist& v, int n, double* x) const {
    for (int i = 0; i < n && i < spec_.nvar; ++i) x[i] = v(spec_.vars[i]);
  }

  void variableBounds(double* xl, double* xu) const {
    for (int i = 0; i < spec_.nvar; ++i) {
      xl[i] = -st_.max_twist(spec_.vars[i]);
      xu[i] = st_.max_twist(spec_.vars[i]);
    }
  }

  void constraintBounds(double* gl, double* gu) const {
    if (aggregate_) {
      for (int r = 0; r < m_; ++r) gl[r] = -detail::kIpoptInf, gu[r] = 0.0;
      return;
    }
    const int N = st_.samples_per_stage;
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < per_sample_; ++j) {
        gl[k * per_sample_ + j] = std::isfinite(lo_(j)) ? lo_(j) : -detail::kIpoptInf;
        gu[k * per_sample_ + j] = std::isfinite(up_(j)) ? up_(j) : detail::kIpoptInf;
      }
  }

  // Objective at v (all six components; the other stage's components are zero).
  double objective(const Twist& v, Vector6d* grad) {
    ++n_obj_;
    if (st_.model == PredictionModel::Exact)
      return exactStageObjective(csP_, sn_star_, spec_.weights, v, F_end_, grad);
    Vector6d sn = sn_start_ + A_start_ * v * F_end_;
    const Vector6d e = sixFeatureError(sn, sn_star_);
    const Vector6d We = spec_.weights.cwiseProduct(e);
    if (grad) *grad = 2.0 * F_end_ * A_start_.transpose() * We;
    return e.dot(We);
  }

  // Gauss-Newton approximation 2 G^T W G of the objective's Hessian over the stage's variables
  // (row-major lower triangle, n(n+1)/2 values), G = d e / d v_m.
  bool gaussNewton(const double* x, double scale, double* H) {
    Matrix6d G;
    const Twist v = twist(x);
    if (st_.model == PredictionModel::Exact) {
      if (!exactStageErrorJacobian(csP_, v, F_end_, G)) return false;
    } else {
      G = A_start_ * F_end_;
    }
    const int n = spec_.nvar;
    int k = 0;
    for (int r = 0; r < n; ++r)
      for (int c = 0; c <= r; ++c) {
        const int jr = spec_.vars[r], jc = spec_.vars[c];
        double h = 0.0;
        for (int i = 0; i < 6; ++i) h += G(i, jr) * spec_.weights(i) * G(i, jc);
        H[k++] = scale * 2.0 * h;
      }
    return std::isfinite(H[0]);
  }

  bool objective(const double* x, double& f) {
    f = objective(twist(x), nullptr);
    return std::isfinite(f);
  }

  bool gradient(const double* x, double* g) {
    Vector6d grad;
    const double f = objective(twist(x), &grad);
    if (!std::isfinite(f) || !grad.allFinite()) return false;
    for (int i = 0; i < spec_.nvar; ++i) g[i] = grad(spec_.vars[i]);
    return true;
  }

  // Constraint values of the whole trajectory of twist v into g (m values). False when a sample
  // cannot be evaluated or is not finite.
  bool trajectory(const Twist& v, double* g) {
    ++n_traj_;
    for (TrajectoryConstraint* c : cons_) c->reset();
    for (const Pose& bMc : prefix_)
      for (TrajectoryConstraint* c : cons_) c->evaluate(bMc, scratch_.head(c->size()));
    const int N = st_.samples_per_stage;
    for (int k = 0; k < N; ++k) {
      const Pose bMc = bMcs_ * expSE3(v * F_k_[k]);
      for (std::size_t c = 0; c < cons_.size(); ++c) {
        const int sz = cons_[c]->size();
        Eigen::Map<Eigen::VectorXd> seg(g + k * per_sample_ + offsets_[c], sz);
        if (!cons_[c]->evaluate(bMc, seg)) return false;
        if (!seg.allFinite()) return false;
      }
    }
    return true;
  }

  // IPOPT's constraint values: every sample's values, or (SmoothMax) per value j the smooth
  // maxima over the samples of g - up and of lo - g, each required <= 0.
  bool ipoptConstraints(const Twist& v, double* g) {
    if (!aggregate_) return trajectory(v, g);
    if (!trajectory(v, g_raw_.data())) return false;
    const int N = st_.samples_per_stage;
    for (int j = 0; j < per_sample_; ++j) {
      for (int side = 0; side < 2; ++side) {
        const double bound = side == 0 ? up_(j) : lo_(j);
        double& out = g[2 * j + side];
        if (!std::isfinite(bound)) {
          out = -1.0;  // no bound on this side: inactive
          continue;
        }
        const double sign = side == 0 ? 1.0 : -1.0;
        double mx = -kInf;
        for (int k = 0; k < N; ++k) mx = std::max(mx, sign * (g_raw_(k * per_sample_ + j) - bound));
        double sum = 0.0;
        for (int k = 0; k < N; ++k) sum += std::exp(beta_(j) * (sign * (g_raw_(k * per_sample_ + j) - bound) - mx));
        out = mx + std::log(sum) / beta_(j);
      }
    }
    return true;
  }

  bool constraints(const double* x, double* g) { return ipoptConstraints(twist(x), g); }

  // Dense row-major m x nvar Jacobian: analytic when every constraint provides its derivative
  // along a camera body twist (TrajectoryConstraint::derivative), else central differences of
  // whole trajectories.
  bool jacobian(const double* x, double* J) {
    if (analytic_ && jacobianAnalytic(twist(x), J)) return true;
    return jacobianFd(x, J);
  }

  // d g_k / d v = D_k(bMc_k) J_r(v F_k) F_k: the sample pose is bMcs exp(v F_k), and a change dv
  // of the peak twist moves it by the body twist J_r(v F_k) F_k dv (right Jacobian of exp).
  bool jacobianAnalytic(const Twist& v, double* J) {
    ++n_traj_;
    for (TrajectoryConstraint* c : cons_) c->reset();
    for (const Pose& bMc : prefix_)
      for (TrajectoryConstraint* c : cons_) c->evaluate(bMc, scratch_.head(c->size()));
    const int N = st_.samples_per_stage, n = spec_.nvar;
    for (int k = 0; k < N; ++k) {
      const Vector6d xi = v * F_k_[k];
      const Pose bMc = bMcs_ * expSE3(xi);
      const Matrix6d Jb = rightJacobianSE3(xi) * F_k_[k];
      for (std::size_t c = 0; c < cons_.size(); ++c) {
        const int sz = cons_[c]->size();
        Eigen::Map<Eigen::VectorXd> seg(g_raw_.data() + k * per_sample_ + offsets_[c], sz);
        if (!cons_[c]->evaluate(bMc, seg) || !seg.allFinite()) return false;
        auto D = D_.topRows(sz);
        if (!cons_[c]->derivative(D)) {
          analytic_ = false;  // this constraint has no derivative: finite differences from now on
          return false;
        }
        for (int i = 0; i < sz; ++i)
          for (int jv = 0; jv < n; ++jv)
            dg_raw_(k * per_sample_ + offsets_[c] + i, jv) = D.row(i).dot(Jb.col(spec_.vars[jv]));
      }
    }
    if (!aggregate_) {
      for (int r = 0; r < m_raw_; ++r)
        for (int jv = 0; jv < n; ++jv) J[r * n + jv] = dg_raw_(r, jv);
      return dg_raw_.topRows(m_raw_).allFinite();
    }
    // Smooth maxima: the gradient is the softmax-weighted mean of the samples' gradients.
    for (int j = 0; j < per_sample_; ++j)
      for (int side = 0; side < 2; ++side) {
        const int r = 2 * j + side;
        const double bound = side == 0 ? up_(j) : lo_(j);
        for (int jv = 0; jv < n; ++jv) J[r * n + jv] = 0.0;
        if (!std::isfinite(bound)) continue;
        const double sign = side == 0 ? 1.0 : -1.0;
        double mx = -kInf;
        for (int k = 0; k < N; ++k) mx = std::max(mx, sign * (g_raw_(k * per_sample_ + j) - bound));
        double sum = 0.0;
        for (int k = 0; k < N; ++k) {
          const double w = std::exp(beta_(j) * (sign * (g_raw_(k * per_sample_ + j) - bound) - mx));
          sum += w;
          for (int jv = 0; jv < n; ++jv) J[r * n + jv] += w * sign * dg_raw_(k * per_sample_ + j, jv);
        }
        for (int jv = 0; jv < n; ++jv) J[r * n + jv] /= sum;
      }
    return true;
  }

  bool jacobianFd(const double* x, double* J) {
    const double h = st_.fd_step;
    const int n = spec_.nvar;
    std::array<double, 6> xp{};
    for (int i = 0; i < n; ++i) xp[i] = x[i];
    for (int j = 0; j < n; ++j) {
      xp[j] = x[j] + h;
      if (!ipoptConstraints(twist(xp.data()), g_plus_.data())) return false;
      xp[j] = x[j] - h;
      if (!ipoptConstraints(twist(xp.data()), g_minus_.data())) return false;
      xp[j] = x[j];
      for (int r = 0; r < m_; ++r) J[r * n + j] = (g_plus_(r) - g_minus_(r)) / (2.0 * h);
    }
    return true;
  }

  // Linearised, weighted least-squares guess clipped to 0.95 of the bounds: the minimum-norm
  // solution of W^1/2 A F v = -W^1/2 e0 over the stage's components (the others are masked out).
  Twist initialGuess() const {
    const Vector6d sw = spec_.weights.cwiseSqrt();
    const Vector6d e0 = sixFeatureError(sn_start_, sn_star_);
    Matrix6d B = Matrix6d::Zero();
    for (int i = 0; i < spec_.nvar; ++i) {
      const int j = spec_.vars[i];
      B.col(j) = sw.cwiseProduct(A_start_.col(j)) * F_end_;
    }
    const Vector6d rhs = -sw.cwiseProduct(e0);
    Eigen::JacobiSVD<Matrix6d> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
    svd.setThreshold(1e-10);
    const Vector6d x = svd.solve(rhs);
    Twist v = Twist::Zero();
    for (int i = 0; i < spec_.nvar; ++i) {
      const int j = spec_.vars[i];
      const double lim = 0.95 * st_.max_twist(j);
      v(j) = std::isfinite(x(j)) ? std::clamp(x(j), -lim, lim) : 0.0;
    }
    return v;
  }

  // Smallest margin min(g - lo, up - g) over every value and sample of the trajectory of v, and
  // a description of where it is. +inf without constraints.
  double margin(const Twist& v, std::string& where) {
    where.clear();
    if (m_raw_ == 0) return kInf;
    Eigen::VectorXd g(m_raw_);
    if (!trajectory(v, g.data())) {
      where = "a constraint could not be evaluated along the trajectory";
      return -kInf;
    }
    double best = kInf;
    const int N = st_.samples_per_stage;
    for (int k = 0; k < N; ++k)
      for (std::size_t c = 0; c < cons_.size(); ++c)
        for (int i = 0; i < cons_[c]->size(); ++i) {
          const int j = offsets_[c] + i;
          const double val = g(k * per_sample_ + j);
          double mg = kInf;
          if (std::isfinite(lo_(j))) mg = std::min(mg, val - lo_(j));
          if (std::isfinite(up_(j))) mg = std::min(mg, up_(j) - val);
          if (mg < best) {
            best = mg;
            std::ostringstream os;
            os << cons_[c]->name(i) << " at t = " << formatNumber(st_.profile.t_f * (k + 1) / N) << " s";
            where = os.str();
          }
        }
    return best;
  }

  // Camera poses of the samples of v (to extend the next stage's prefix).
  void samplePoses(const Twist& v, std::vector<Pose>& out) const {
    for (double F : F_k_) out.push_back(bMcs_ * expSE3(v * F));
  }

 private:
  const PlannerSettings& st_;
  StageSpec spec_;
  Points3x4 csP_;
  Pose bMcs_;
  Vector6d sn_star_;
  std::vector<TrajectoryConstraint*> cons_;
  std::vector<Pose> prefix_;
  std::vector<int> offsets_;
  std::vector<double> F_k_;
  double F_end_ = 0.0;
  int per_sample_ = 0;
  int m_ = 0;      // constraints IPOPT sees
  int m_raw_ = 0;  // values of all samples
  bool aggregate_ = false;
  bool analytic_ = true;
  Eigen::VectorXd lo_, up_, g_plus_, g_minus_, scratch_, g_raw_, beta_;
  Eigen::Matrix<double, Eigen::Dynamic, 6> dg_raw_, D_;
  Points4 s_start_;
  Vector4d Z_start_;
  Matrix6d A_start_;
  Vector6d sn_start_;
  int n_obj_ = 0;
  int n_traj_ = 0;
};

class StageNlp final : public Ipopt::TNLP {
 public:
  StageNlp(StageEvaluator& ev, const Twist& guess, bool gauss_newton)
      : ev_(ev), guess_(guess), gauss_newton_(gauss_newton) {}

  // The objective's Gauss-Newton matrix; the constraints' curvature is left out (their
  // multipliers' terms), which IPOPT tolerates as an inexact Hessian.
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
              Ipopt::Number* values) override {
    if (!gauss_newton_) return false;
    if (values == nullptr) {
      int k = 0;
      for (Ipopt::Index r = 0; r < n; ++r)
        for (Ipopt::Index c = 0; c <= r; ++c) iRow[k] = r, jCol[k] = c, ++k;
      return true;
    }
    return ev_.gaussNewton(x, obj_factor, values);
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = ev_.nvar();
    m = ev_.m();
    nnz_jac_g = n * m;
    nnz_h_lag = gauss_newton_ ? n * (n + 1) / 2 : 0;
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override {
    ev_.variableBounds(x_l, x_u);
    ev_.constraintBounds(g_l, g_u);
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number*, Ipopt::Number*, Ipopt::Index, bool init_lambda,
                          Ipopt::Number*) override {
    if (!init_x || init_z || init_lambda) return false;
    ev_.toVariables(guess_, n, x);
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    return ev_.objective(x, f);
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    return ev_.gradient(x, g);
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    return ev_.constraints(x, g);
  }
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Index,
                  Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (Ipopt::Index r = 0; r < m; ++r)
        for (Ipopt::Index c = 0; c < n; ++c) {
          iRow[r * n + c] = r;
          jCol[r * n + c] = c;
        }
      return true;
    }
    return ev_.jacobian(x, values);
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Index,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number obj_value,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    solution_ = n == ev_.nvar() ? ev_.twist(x) : Twist::Constant(kNaN);
    objective_ = obj_value;
    has_solution_ = true;
  }

  bool hasSolution() const { return has_solution_; }
  const Twist& solution() const { return solution_; }
  double objective() const { return objective_; }

 private:
  StageEvaluator& ev_;
  Twist guess_;
  bool gauss_newton_ = false;
  Twist solution_ = Twist::Zero();
  double objective_ = 0.0;
  bool has_solution_ = false;
};

struct StageOutcome {
  Twist v = Twist::Zero();
  bool finite = false;
  bool converged = false;
  bool ipopt_infeasible = false;
  std::string status;
  int iterations = 0;
  double objective = 0.0;
  double wall_time_s = 0.0;
};

StageOutcome solveStage(const PlannerSettings& st, StageEvaluator& ev, const Twist& guess) {
  StageOutcome out;
  const std::lock_guard<std::mutex> ipopt_lock(ipoptMutex());
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const bool gn = st.hessian == PlannerHessian::GaussNewton;
    Ipopt::SmartPtr<StageNlp> nlp = new StageNlp(ev, guess, gn);
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    app->RethrowNonIpoptException(false);
    Ipopt::SmartPtr<Ipopt::OptionsList> opt = app->Options();
    opt->SetStringValue("sb", "yes");
    opt->SetIntegerValue("print_level", 0);
    opt->SetStringValue("hessian_approximation", gn ? "exact" : "limited-memory");
    // With at most 6 variables a longer L-BFGS memory is cheap; on the Test-1-like coupled task
    // it cuts the iterations from about 75 to about 23 (IPOPT's default keeps 6 pairs).
    opt->SetIntegerValue("limited_memory_max_history", 20);
    // At an optimum on a velocity bound with a non-zero residual the L-BFGS iterations can stall
    // just above tol; accept after 5 consecutive iterations at IPOPT's acceptable level (1e-6).
    opt->SetIntegerValue("acceptable_iter", 5);
    opt->SetNumericValue("tol", st.solver_tolerance);
    opt->SetNumericValue("constr_viol_tol", st.constraint_tolerance);
    opt->SetNumericValue("bound_relax_factor", 0.0);
    opt->SetIntegerValue("max_iter", st.max_iterations);
    opt->SetStringValue("mu_strategy", "adaptive");
    // The probing oracle (Mehrotra's probing heuristic) needs fewer linear solves per iteration
    // than the default quality function: with a few dozen constraints each IPOPT iteration costs
    // about 2 ms, mostly MUMPS's per-call overhead (docs/performance.md); 20-40 % faster here.
    opt->SetStringValue("mu_oracle", "probing");
    Ipopt::ApplicationReturnStatus status = app->Initialize("");
    if (status == Ipopt::Solve_Succeeded) status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
    out.status = ipoptStatusName(status);
    // Search_Direction_Becomes_Too_Small: IPOPT cannot improve the point any further in double
    // precision (typical at a non-zero-residual optimum with a very tight tol); counted as
    // converged, the text is kept in the report.
    out.converged = status == Ipopt::Solve_Succeeded ||
                    status == Ipopt::Solved_To_Acceptable_Level ||
                    status == Ipopt::Search_Direction_Becomes_Too_Small;
    out.ipopt_infeasible = status == Ipopt::Infeasible_Problem_Detected;
    if (Ipopt::IsValid(app->Statistics())) out.iterations = app->Statistics()->IterationCount();
    if (nlp->hasSolution()) {
      out.v = nlp->solution();
      out.objective = nlp->objective();
    }
    out.finite = nlp->hasSolution() && out.v.allFinite();
  } catch (...) {
    out.status = "Exception";
    out.finite = false;
  }
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

void checkProblem(const PlanningProblem& p) {
  const std::string pre = "PlanningProblem: ";
  if (!p.c0P.allFinite()) throw InvalidArgument(pre + "c0P: must be finite");
  for (int i = 0; i < 4; ++i)
    if (p.c0P(2, i) <= 1e-6)
      throw InvalidArgument(pre + "c0P: point " + std::to_string(i + 1) +
                            " is not in front of the initial camera (Z = " +
                            formatNumber(p.c0P(2, i)) + " m)");
  if (minEdgeLength(projectPoints(p.c0P)) <= 1e-9)
    throw InvalidArgument(pre + "c0P: the initial image is degenerate (an edge of zero length)");
  if (!p.s_star.allFinite()) throw InvalidArgument(pre + "s_star: must be finite");
  if (minEdgeLength(p.s_star) <= 1e-9)
    throw InvalidArgument(pre + "s_star: the desired image is degenerate (an edge of zero length)");
  if (!p.bMc0.matrix().allFinite()) throw InvalidArgument(pre + "bMc0: must be finite");
  const Matrix3d R = p.bMc0.linear();
  if ((R.transpose() * R - Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || R.determinant() < 0)
    throw InvalidArgument(pre + "bMc0: the rotation is not orthonormal");
  for (std::size_t c = 0; c < p.constraints.size(); ++c) {
    const std::string nm = pre + "constraints[" + std::to_string(c) + "]: ";
    if (p.constraints[c] == nullptr) throw InvalidArgument(nm + "is null");
    const int sz = p.constraints[c]->size();
    if (sz < 1) throw InvalidArgument(nm + "size() must be >= 1");
    Eigen::VectorXd lo(sz), up(sz);
    p.constraints[c]->bounds(lo, up);
    for (int i = 0; i < sz; ++i)
      if (std::isnan(lo(i)) || std::isnan(up(i)) || lo(i) > up(i))
        throw InvalidArgument(nm + "bounds of '" + p.constraints[c]->name(i) +
                              "' are NaN or lower > upper");
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------

std::string PlannerSettings::validate() const {
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (std::string why = profile.validate(); !why.empty()) return "profile." + why;
  for (int j = 0; j < 6; ++j)
    if (!std::isfinite(max_twist(j)) || max_twist(j) <= 0.0)
      return "max_twist[" + std::to_string(j) + "]: must be a finite number > 0";
  for (int j = 0; j < 6; ++j)
    if (!std::isfinite(feature_weights(j)) || feature_weights(j) < 0.0)
      return "feature_weights[" + std::to_string(j) + "]: must be a finite number >= 0";
  if (feature_weights.head<3>().maxCoeff() <= 0.0)
    return "feature_weights: at least one of x_c, y_c, p_z must have a weight > 0";
  if (feature_weights.tail<3>().maxCoeff() <= 0.0)
    return "feature_weights: at least one of theta_x, theta_y, theta_z must have a weight > 0";
  if (samples_per_stage < 1 || samples_per_stage > 100000)
    return "samples_per_stage: must be in [1, 100000]";
  if (!std::isfinite(reach_tolerance_px) || reach_tolerance_px <= 0.0)
    return "reach_tolerance_px: must be > 0";
  if (!std::isfinite(solver_tolerance) || solver_tolerance <= 0.0)
    return "solver_tolerance: must be > 0";
  if (!std::isfinite(constraint_tolerance) || constraint_tolerance <= 0.0)
    return "constraint_tolerance: must be > 0";
  if (max_iterations < 1) return "max_iterations: must be >= 1";
  if (!std::isfinite(fd_step) || fd_step <= 0.0 || fd_step > 1e-2)
    return "fd_step: must be in (0, 1e-2]";
  if (!std::isfinite(aggregation_slack) || aggregation_slack <= 0.0 || aggregation_slack > 0.1)
    return "aggregation_slack: must be in (0, 0.1]";
  return {};
}

PlanningProblem PlanningProblem::fromImage(const Points4& s0, const Vector4d& Z0,
                                           const Points4& s_star, const Pose& bMc0) {
  PlanningProblem p;
  p.c0P = backProject(s0, Z0);
  p.s_star = s_star;
  p.bMc0 = bMc0;
  return p;
}

double Plan::duration() const {
  double d = 0.0;
  for (const PlannedStage& s : stages) d = std::max(d, s.start_time + s.profile.t_f);
  return d;
}

Twist Plan::twistAt(double t) const {
  for (const PlannedStage& s : stages)
    if (t >= s.start_time && t < s.start_time + s.profile.t_f) return s.twistAt(t - s.start_time);
  return Twist::Zero();
}

Twist Plan::accelerationAt(double t) const {
  for (const PlannedStage& s : stages)
    if (t >= s.start_time && t < s.start_time + s.profile.t_f)
      return s.accelerationAt(t - s.start_time);
  return Twist::Zero();
}

Pose Plan::displacementAt(double t) const {
  Pose M = Pose::Identity();
  for (const PlannedStage& s : stages) {
    if (t <= s.start_time) break;
    M = M * s.displacementAt(std::min(t - s.start_time, s.profile.t_f));
  }
  return M;
}

TrajectoryPlanner::TrajectoryPlanner(const PlannerSettings& settings) : settings_(settings) {
  if (const std::string why = settings.validate(); !why.empty())
    throw InvalidArgument("PlannerSettings: " + why);
}

PlanResult TrajectoryPlanner::plan(const PlanningProblem& problem, PlanMode mode) const {
  checkProblem(problem);
  const auto t0 = std::chrono::steady_clock::now();
  const PlannerSettings& st = settings_;
  PlanResult res;
  const Vector6d sn_star = sixFeatures(problem.s_star);

  std::vector<StageSpec> specs;
  if (mode == PlanMode::Decoupled) {
    StageSpec rot{"rotation", {3, 4, 5, 0, 0, 0}, 3, Vector6d::Zero()};
    rot.weights.tail<3>() = st.feature_weights.tail<3>();
    StageSpec tr{"translation", {0, 1, 2, 0, 0, 0}, 3, Vector6d::Zero()};
    tr.weights.head<3>() = st.feature_weights.head<3>();
    specs = {rot, tr};
  } else {
    specs = {StageSpec{"coupled", {0, 1, 2, 3, 4, 5}, 6, st.feature_weights}};
  }

  // The initial pose must already satisfy every constraint.
  res.min_constraint_margin = kInf;
  for (TrajectoryConstraint* c : problem.constraints) {
    c->reset();
    const int sz = c->size();
    Eigen::VectorXd g(sz), lo(sz), up(sz);
    c->bounds(lo, up);
    const bool ok = c->evaluate(problem.bMc0, g);
    for (int i = 0; i < sz; ++i) {
      const double mg = !ok || !std::isfinite(g(i))
                            ? -kInf
                            : std::min(std::isfinite(lo(i)) ? g(i) - lo(i) : kInf,
                                       std::isfinite(up(i)) ? up(i) - g(i) : kInf);
      if (mg < -st.constraint_tolerance) {
        res.status = PlanStatus::Infeasible;
        res.message = "the initial pose violates " + c->name(i) +
                      (ok ? " (margin " + formatNumber(mg) + ")" : " (cannot be evaluated)");
        res.s_final = projectPoints(problem.c0P);
        res.bMc_final = problem.bMc0;
        res.final_feature_error = sixFeatureError(sixFeatures(res.s_final), sn_star);
        res.final_pixel_error = pixelErrors(st.camera, res.s_final, problem.s_star);
        res.max_pixel_error = res.final_pixel_error.maxCoeff();
        res.min_constraint_margin = mg;
        res.wall_time_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return res;
      }
    }
  }

  Points3x4 csP = problem.c0P;
  Pose c0Mcs = Pose::Identity();
  std::vector<Pose> prefix{problem.bMc0};
  double t_start = 0.0;
  bool all_converged = true, infeasible = false, nonfinite = false;
  std::string failure;
  std::string bound_cause;  // the first stage whose unbounded peaks exceed max_twist

  for (const StageSpec& spec : specs) {
    // Attempts, fastest first; the next runs only when the previous did not converge to a
    // feasible point: the Gauss-Newton Hessian leaves the constraints' curvature out and can
    // stall on a strongly active constraint (then L-BFGS); the smooth maximum over-estimates by
    // up to aggregation_slack of a bound's range, so a value sitting on its bound for a whole
    // stage (a distance that stays 0 while the camera only turns) looks violated (then one
    // constraint per sample). The settings outlive ev_holder's reference to them.
    // Before solving: can the stage reach its features at all within the velocity bounds and
    // t_f? (The unbounded, unconstrained peaks of the exact model.)
    Twist v_req = Twist::Constant(kNaN);
    std::string note;
    if (unboundedStagePeaks(spec, csP, sn_star, st.profile.area(), v_req)) note = boundNote(spec, st, v_req, st.profile.area());
    else v_req.setConstant(kNaN);
    if (!note.empty() && bound_cause.empty()) bound_cause = note;
    std::array<PlannerSettings, 3> attempts = {st, st, st};
    attempts[0].max_iterations = std::min(st.max_iterations, 60);
    attempts[1].hessian = PlannerHessian::LimitedMemory;
    attempts[2].hessian = PlannerHessian::LimitedMemory;
    attempts[2].constraint_aggregation = ConstraintAggregation::PerSample;
    std::array<bool, 3> use = {true, st.hessian == PlannerHessian::GaussNewton,
                               st.constraint_aggregation == ConstraintAggregation::SmoothMax};
    if (st.hessian != PlannerHessian::GaussNewton) attempts[0] = st;
    std::optional<StageEvaluator> ev_holder;
    Twist guess = Twist::Zero();
    StageOutcome out;
    double total_time = 0.0;
    int total_iterations = 0;
    bool first = true;
    for (int a = 0; a < 3; ++a) {
      if (!use[a]) continue;
      ev_holder.emplace(attempts[a], spec, csP, problem.bMc0 * c0Mcs, sn_star, problem.constraints, prefix);
      if (first) guess = ev_holder->initialGuess();
      first = false;
      out = solveStage(attempts[a], *ev_holder, guess);
      total_time += out.wall_time_s;
      total_iterations += out.iterations;
      std::string where;
      const bool feasible = out.finite && !out.ipopt_infeasible &&
                            (ev_holder->m() == 0 || ev_holder->margin(out.v, where) >= -st.constraint_tolerance);
      if (out.converged && feasible) break;
    }
    out.wall_time_s = total_time;
    out.iterations = total_iterations;
    StageEvaluator& ev = *ev_holder;

    StageReport rep;
    rep.name = spec.name;
    rep.solver_status = out.status;
    rep.solver_converged = out.converged;
    rep.iterations = out.iterations;
    rep.objective = out.objective;
    rep.wall_time_s = out.wall_time_s;
    rep.initial_guess = guess;
    rep.v_m = out.v;
    rep.required_v_m = v_req;
    rep.bound_note = note;
    for (int i = 0; i < spec.nvar; ++i) {
      const int j = spec.vars[i];
      if (std::abs(out.v(j)) >= st.max_twist(j) * (1.0 - 1e-3)) rep.at_bound.push_back(kTwistNames[static_cast<std::size_t>(j)]);
    }
    rep.objective_evaluations = ev.objectiveEvaluations();

    if (!out.finite) {
      nonfinite = true;
      failure = "stage " + spec.name + ": no finite solution (IPOPT " + out.status + ")";
      rep.trajectory_evaluations = ev.trajectoryEvaluations();
      rep.min_constraint_margin = -kInf;
      res.stages.push_back(rep);
      break;
    }
    all_converged = all_converged && out.converged;
    const Pose csMce = expSE3(out.v * ev.area());
    const Pose c0Mce = c0Mcs * csMce;
    Points3x4 ceP;
    const Points4 s_end = imageAfter(problem.c0P, c0Mce, &ceP);
    rep.feature_error = sixFeatureError(sixFeatures(s_end), sn_star);
    rep.pixel_error = pixelErrors(st.camera, s_end, problem.s_star);
    rep.min_constraint_margin = ev.margin(out.v, rep.tightest_constraint);
    rep.trajectory_evaluations = ev.trajectoryEvaluations();
    res.min_constraint_margin = std::min(res.min_constraint_margin, rep.min_constraint_margin);

    PlannedStage ps;
    ps.name = spec.name;
    ps.v_m = out.v;
    ps.profile = st.profile;
    ps.start_time = t_start;
    res.plan.stages.push_back(ps);
    res.stages.push_back(rep);

    res.s_final = s_end;
    res.bMc_final = problem.bMc0 * c0Mce;
    res.final_feature_error = rep.feature_error;
    res.final_pixel_error = rep.pixel_error;
    res.max_pixel_error = rep.pixel_error.maxCoeff();

    if (out.ipopt_infeasible || !(rep.min_constraint_margin >= -st.constraint_tolerance)) {
      infeasible = true;
      failure = "stage " + spec.name + ": infeasible (IPOPT " + out.status +
                (rep.tightest_constraint.empty() ? std::string()
                                                 : ", tightest: " + rep.tightest_constraint) +
                ")";
      break;
    }
    ev.samplePoses(out.v, prefix);
    csP = ceP;
    c0Mcs = c0Mce;
    t_start += st.profile.t_f;
  }

  // A stage that cannot reach its features within the bounds is the cause to name first: the
  // next stage then starts from the wrong pose, and its failure (an IK branch, a constraint that
  // cannot be evaluated) is a consequence.
  const std::string cause = bound_cause.empty() ? std::string() : "; cause: " + bound_cause;
  std::ostringstream msg;
  if (nonfinite) {
    res.status = PlanStatus::SolverFailed;
    msg << failure << cause;
  } else if (infeasible) {
    res.status = PlanStatus::Infeasible;
    msg << failure << cause;
  } else if (res.max_pixel_error <= st.reach_tolerance_px) {
    res.status = PlanStatus::Reached;
    msg << "predicted final error " << formatNumber(res.max_pixel_error) << " px <= " << formatNumber(st.reach_tolerance_px)
        << " px";
  } else if (all_converged) {
    res.status = PlanStatus::NotReached;
    msg << "solved, but the predicted final error is " << formatNumber(res.max_pixel_error) << " px > "
        << formatNumber(st.reach_tolerance_px) << " px" << cause;
  } else {
    res.status = PlanStatus::SolverFailed;
    msg << "the solver did not converge (";
    for (const StageReport& r : res.stages) msg << r.name << ": " << r.solver_status << "; ";
    msg << "predicted final error " << formatNumber(res.max_pixel_error) << " px)" << cause;
  }
  res.message = msg.str();
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

// ---- Prediction helpers ----------------------------------------------------------------------

Points4 predictPoints(const Points3x4& csP, const Vector6d& xi) {
  const Pose M = expSE3(xi);
  const Matrix3d Rt = M.linear().transpose();
  Points3x4 p;
  for (int i = 0; i < 4; ++i) p.col(i) = Rt * (csP.col(i) - M.translation());
  return projectPoints(p);
}

Vector6d predictSixFeaturesLinear(const Points4& s_start, const Vector4d& Z_start,
                                  const Twist& v_m, double F) {
  Matrix6d A;
  sixFeatureInteraction(s_start, Z_start, A);
  Vector6d sn = sixFeatures(s_start) + A * v_m * F;
  for (int j = 3; j < 6; ++j) sn(j) = wrapToPi(sn(j));
  return sn;
}

Points4 integratePointVelocities(const Points4& s0, const Vector4d& Z0, const Twist& v_m,
                                 const VelocityProfile& profile, double t, int steps) {
  using State = Eigen::Matrix<double, 3, 4>;  // rows x, y, Z
  const auto deriv = [&](double time, const State& X) {
    const Twist V = v_m * profile.value(time);
    State d;
    for (int i = 0; i < 4; ++i) {
      const double x = X(0, i), y = X(1, i), Z = X(2, i);
      const Vector2d sd = pointInteractionMatrix(x, y, Z) * V;
      d(0, i) = sd.x();
      d(1, i) = sd.y();
      d(2, i) = -V(2) + Z * (x * V(4) - y * V(3));
    }
    return d;
  };
  State X;
  X.topRows<2>() = s0;
  X.row(2) = Z0.transpose();
  const double h = t / steps;
  for (int k = 0; k < steps; ++k) {
    const double tk = k * h;
    const State k1 = deriv(tk, X);
    const State k2 = deriv(tk + 0.5 * h, X + 0.5 * h * k1);
    const State k3 = deriv(tk + 0.5 * h, X + 0.5 * h * k2);
    const State k4 = deriv(tk + h, X + h * k3);
    X += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return X.topRows<2>();
}

bool exactStageErrorJacobian(const Points3x4& csP, const Twist& v_m, double F, Matrix6d& G) {
  const Vector6d xi = v_m * F;
  const Pose M = expSE3(xi);
  const Matrix3d Rt = M.linear().transpose();
  Points3x4 p;
  for (int i = 0; i < 4; ++i) {
    p.col(i) = Rt * (csP.col(i) - M.translation());
    if (!(p(2, i) > kPlannerMinDepth)) return false;
  }
  const Points4 s = projectPoints(p);
  if (!(minEdgeLength(s) > 1e-12)) return false;
  Matrix6d A;
  sixFeatureInteraction(s, p.row(2).transpose(), A);
  G = (A * rightJacobianSE3(xi)) * F;
  return G.allFinite();
}

double exactStageObjective(const Points3x4& csP, const Vector6d& sn_star, const Vector6d& weights,
                           const Twist& v_m, double F, Vector6d* gradient) {
  const Vector6d xi = v_m * F;
  const Pose M = expSE3(xi);
  const Matrix3d Rt = M.linear().transpose();
  Points3x4 p;
  for (int i = 0; i < 4; ++i) {
    p.col(i) = Rt * (csP.col(i) - M.translation());
    if (!(p(2, i) > kPlannerMinDepth)) return kNaN;
  }
  const Points4 s = projectPoints(p);
  if (!(minEdgeLength(s) > 1e-12)) return kNaN;
  const Vector6d e = sixFeatureError(sixFeatures(s), sn_star);
  const Vector6d We = weights.cwiseProduct(e);
  if (gradient) {
    Matrix6d A;
    sixFeatureInteraction(s, p.row(2).transpose(), A);
    const Matrix6d G = (A * rightJacobianSE3(xi)) * F;  // d e / d v_m
    *gradient = 2.0 * G.transpose() * We;
  }
  return e.dot(We);
}

}  // namespace vservo
