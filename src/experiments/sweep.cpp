#include "vservo/experiments/sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <numbers>
#include <random>
#include <set>
#include <thread>

#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/robots/serial_arm.hpp"
#include "vservo/core/units.hpp"
#include "vservo/core/format.hpp"
#include "overloaded.hpp"

namespace vservo::sweep {

namespace {

// ------------------------------------------------------------------ the parameter table

const std::vector<ParameterInfo> kParameters = {
    {"noise_deg", "deg", true, "i4r,hexapod",
     "edge noise: the largest rotation of each measured edge normal (replaces simulation.edge_noise_deg); "
     "the convergence tolerance becomes max(stop.feature_error, 0.1 * noise_deg) as in the shipped noisy scenarios"},
    {"pixel_noise_px", "px", true, "ibvs,arm_ibvs,planning",
     "standard deviation of the Gaussian noise on the measured pixels (replaces simulation.pixel_noise_px)"},
    {"kin_mm", "mm", false, "i4r",
     "model lengths l, L, H, gamma and every coordinate of every motor point P_i: each + U[-a, a]"},
    {"kin_deg", "deg", false, "i4r",
     "model motor axes: z_p and x0 of legs 1-2 (and of legs 3-4) tilted together by U[0, a] about a "
     "direction perpendicular to z_p, uniform in angle"},
    {"radius_mm", "mm", false, "i4r,hexapod", "model rod (hexapod: leg) radius R: + U[-a, a]"},
    {"rack_pct", "%", false, "i4r", "model rack-and-pinion ratio K: x (1 + U[-a, a] / 100)"},
    {"intrinsics_pct", "%", false, "i4r,hexapod,arm_ibvs,planning",
     "the controller's intrinsics fx, fy, u0, v0: each + U[-a, a] / 100 of its true value"},
    {"cam_mm", "mm", false, "i4r,hexapod",
     "model camera pose, translation: cMb_model = cMb_model * dT, each coordinate of dT's translation U[-a, a]"},
    {"cam_deg", "deg", false, "i4r,hexapod",
     "model camera pose, rotation: dT's rotation by U[0, a] about a uniformly random axis"},
    {"start_mm", "mm", false, "i4r,hexapod,ibvs,arm_ibvs,planning",
     "start pose, translation, each coordinate + U[-a, a]: I4R the platform point E, hexapod the platform "
     "origin (base frame); "
     "arm and free camera: the start camera moved in its own frame (arm: the IK branch nearest to the "
     "file's configuration)"},
    {"start_deg", "deg", false, "i4r,hexapod,ibvs,arm_ibvs,planning",
     "start pose, rotation: I4R theta + U[-a, a]; hexapod the platform turned about its origin by U[0, a] "
     "about a uniformly random axis; arm and free camera: the start camera turned by U[0, a] "
     "about a uniformly random axis of its own frame"},
    {"base_mm", "mm", false, "hexapod",
     "model base joints b_i: every coordinate of each + U[-a, a] (calibration_error.base_points_mm)"},
    {"platform_mm", "mm", false, "hexapod",
     "model platform joints: every coordinate of each + U[-a, a] (calibration_error.platform_points_mm; the "
     "leg-observation laws do not read them, joint_space does)"},
    {"joint_space", "-", true, "hexapod",
     "1: the joint-space baseline (controller.type joint_space, the file's lambda) instead of the file's law; "
     "0: the file's law"},
    {"hand_eye_mm", "mm", false, "arm_ibvs,planning",
     "the controller's hand-eye transform, translation: eMc_model = eMc * dT (calibration_error.hand_eye), "
     "each coordinate of dT's translation U[-a, a] (the camera itself stays at the true eMc)"},
    {"hand_eye_deg", "deg", false, "arm_ibvs,planning",
     "the controller's hand-eye transform, rotation: dT's rotation by U[0, a] about a uniformly random axis"},
};

bool appliesTo(const ParameterInfo& p, std::string_view kind) {
  std::string_view k = p.kinds;
  while (!k.empty()) {
    const std::size_t c = k.find(',');
    if (k.substr(0, c) == kind) return true;
    if (c == std::string_view::npos) break;
    k.remove_prefix(c + 1);
  }
  return false;
}


// ------------------------------------------------------------------ random numbers

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// The draws of one run, in a fixed order. Only std::mt19937_64 (whose sequence the standard
/// fixes) and explicit transforms: the same numbers with every standard library.
class Draws {
 public:
  explicit Draws(std::uint64_t seed) : rng_(seed) {}
  double unit() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }  ///< U[0, 1)
  double sym() { return 2.0 * unit() - 1.0; }                                 ///< U[-1, 1)
  Vector3d sym3() {
    Vector3d v;
    v.x() = sym();
    v.y() = sym();
    v.z() = sym();
    return v;
  }
  Vector3d direction() {  ///< uniform on the unit sphere
    const double z = sym();
    const double phi = kTwoPi * unit();
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    return Vector3d(r * std::cos(phi), r * std::sin(phi), z);
  }

 private:
  std::mt19937_64 rng_;
};

struct Params {
  const std::map<std::string, double>& values;
  double get(const char* key) const {
    const auto it = values.find(key);
    return it == values.end() ? 0.0 : it->second;
  }
  bool has(const char* key) const { return values.count(key) != 0; }
};

// ------------------------------------------------------------------ per-kind perturbations

const std::vector<std::string> kI4rPerturbation = {
    "dl_mm", "dL_mm", "dH_mm", "dgamma_mm",
    "dP1x_mm", "dP1y_mm", "dP1z_mm", "dP2x_mm", "dP2y_mm", "dP2z_mm",
    "dP3x_mm", "dP3y_mm", "dP3z_mm", "dP4x_mm", "dP4y_mm", "dP4z_mm",
    "axis12_deg", "axis34_deg", "dR_mm", "dK_pct", "dfx_px", "dfy_px", "du0_px", "dv0_px",
    "cam_dx_mm", "cam_dy_mm", "cam_dz_mm", "cam_rot_deg",
    "start_dx_mm", "start_dy_mm", "start_dz_mm", "start_dtheta_deg", "noise_deg"};
const std::vector<std::string> kI4rMetrics = {
    "final_feature_error", "final_x_mm", "final_y_mm", "final_z_mm", "final_position_mm", "final_theta_deg",
    "tail_x_mm", "tail_y_mm", "tail_z_mm", "tail_theta_deg", "first_converged_s"};
std::vector<std::string> hexapodPerturbationColumns() {
  std::vector<std::string> c;
  for (const char* side : {"db", "dp"})
    for (int i = 1; i <= 6; ++i)
      for (const char* axis : {"x", "y", "z"}) c.push_back(std::string(side) + std::to_string(i) + axis + "_mm");
  for (const char* k : {"dR_mm", "dfx_px", "dfy_px", "du0_px", "dv0_px", "cam_dx_mm", "cam_dy_mm", "cam_dz_mm",
                        "cam_rot_deg", "start_dx_mm", "start_dy_mm", "start_dz_mm", "start_rot_deg", "noise_deg",
                        "joint_space"})
    c.emplace_back(k);
  return c;
}
const std::vector<std::string> kHexapodPerturbation = hexapodPerturbationColumns();
const std::vector<std::string> kHexapodMetrics = {
    "final_feature_error", "final_x_mm", "final_y_mm", "final_z_mm", "final_position_mm", "final_rotation_deg",
    "tail_x_mm", "tail_y_mm", "tail_z_mm", "tail_rotation_deg", "first_converged_s", "min_sigma",
    "leg_length_error_mm"};
const std::vector<std::string> kArmPerturbation = {"start_dx_mm", "start_dy_mm", "start_dz_mm", "start_rot_deg",
                                                   "start_dq_max_deg", "dfx_px", "dfy_px", "du0_px", "dv0_px",
                                                   "pixel_noise_px", "hand_eye_dx_mm", "hand_eye_dy_mm",
                                                   "hand_eye_dz_mm", "hand_eye_rot_deg"};
const std::vector<std::string> kArmMetrics = {"initial_error_px", "final_error_px", "final_position_mm",
                                              "final_rotation_deg", "sim_time_s", "min_joint_margin_deg",
                                              "time_out_of_view_s", "min_image_margin_px", "camera_path_m"};
const std::vector<std::string> kIbvsPerturbation = {"start_dx_mm", "start_dy_mm", "start_dz_mm", "start_rot_deg",
                                                    "pixel_noise_px"};
const std::vector<std::string> kIbvsMetrics = {"final_feature_error", "final_error_px", "final_position_mm",
                                               "final_rotation_deg", "iterations"};

/// I4R: calibration errors of the controller's model, start pose, edge noise.
std::string perturbI4r(I4rTask& t, const Params& p, Draws& d, std::uint64_t sim_seed, std::vector<double>& col) {
  const double kin = p.get("kin_mm") * 1e-3;
  I4rCalibrationError& c = t.calibration_error;
  double* lengths[4] = {&c.l, &c.L, &c.H, &c.gamma};
  for (double* v : lengths) {
    const double dv = d.sym() * kin;
    *v += dv;
    col.push_back(dv * 1e3);
  }
  for (int i = 0; i < 4; ++i) {
    const Vector3d dP = d.sym3() * kin;
    c.motor_points[i] += dP;
    for (int k = 0; k < 3; ++k) col.push_back(dP(k) * 1e3);
  }
  for (int k = 0; k < 2; ++k) {
    const double psi = kTwoPi * d.unit();
    const double angle = d.unit() * p.get("kin_deg") * kRadPerDeg;
    const I4rLeg& leg = t.robot.legs[2 * k];
    const Vector3d axis = std::cos(psi) * leg.e1 + std::sin(psi) * leg.z_p.cross(leg.e1);
    if (angle > 0.0)
      c.motor_axis_rotation[k] = logSO3(expSO3(axis * angle) * expSO3(c.motor_axis_rotation[k]));
    col.push_back(angle / kRadPerDeg);
  }
  const double dR = d.sym() * p.get("radius_mm") * 1e-3;
  c.R += dR;
  col.push_back(dR * 1e3);
  const double dK = d.sym() * p.get("rack_pct");
  c.K += t.robot.K * dK / 100.0;
  col.push_back(dK);
  const double pct = p.get("intrinsics_pct") / 100.0;
  double* intr[4] = {&c.fx, &c.fy, &c.u0, &c.v0};
  const double nominal[4] = {t.camera.fx, t.camera.fy, t.camera.u0, t.camera.v0};
  for (int k = 0; k < 4; ++k) {
    const double dv = d.sym() * pct * nominal[k];
    *intr[k] += dv;
    col.push_back(dv);
  }
  const Vector3d cam_t = d.sym3() * p.get("cam_mm") * 1e-3;
  const Vector3d cam_axis = d.direction();
  const double cam_angle = d.unit() * p.get("cam_deg") * kRadPerDeg;
  c.camera_pose = c.camera_pose * poseFromTranslationRotationVector(cam_t, cam_axis * cam_angle);
  for (int k = 0; k < 3; ++k) col.push_back(cam_t(k) * 1e3);
  col.push_back(cam_angle / kRadPerDeg);
  const Vector3d dE = d.sym3() * p.get("start_mm") * 1e-3;
  const double dth = d.sym() * p.get("start_deg") * kRadPerDeg;
  t.start.E += dE;
  t.start.theta += dth;
  for (int k = 0; k < 3; ++k) col.push_back(dE(k) * 1e3);
  col.push_back(dth / kRadPerDeg);
  if (p.has("noise_deg")) {
    const double n = p.get("noise_deg");
    t.edge_noise_max_rad = n * kRadPerDeg;
    t.stop.feature_error = std::max(t.stop.feature_error, 0.1 * n);
  }
  col.push_back(t.edge_noise_max_rad / kRadPerDeg);
  t.seed = sim_seed;
  return t.validate();
}

/// Hexapod: calibration errors of the controller's model (base joints, platform joints, leg
/// radius, intrinsics, camera pose), the start pose, the edge noise, the controller.
std::string perturbHexapod(HexapodTask& t, const Params& p, Draws& d, std::uint64_t sim_seed, std::vector<double>& col) {
  HexapodCalibrationError& c = t.calibration_error;
  for (int side = 0; side < 2; ++side) {
    const double a = p.get(side == 0 ? "base_mm" : "platform_mm") * 1e-3;
    std::array<Vector3d, 6>& pts = side == 0 ? c.base_points : c.platform_points;
    for (Vector3d& e : pts) {
      const Vector3d de = d.sym3() * a;
      e += de;
      for (int k = 0; k < 3; ++k) col.push_back(de(k) * 1e3);
    }
  }
  const double dR = d.sym() * p.get("radius_mm") * 1e-3;
  c.leg_radius += dR;
  col.push_back(dR * 1e3);
  const double pct = p.get("intrinsics_pct") / 100.0;
  double* intr[4] = {&c.fx, &c.fy, &c.u0, &c.v0};
  const double nominal[4] = {t.camera.fx, t.camera.fy, t.camera.u0, t.camera.v0};
  for (int k = 0; k < 4; ++k) {
    const double dv = d.sym() * pct * nominal[k];
    *intr[k] += dv;
    col.push_back(dv);
  }
  const Vector3d cam_t = d.sym3() * p.get("cam_mm") * 1e-3;
  const Vector3d cam_axis = d.direction();
  const double cam_angle = d.unit() * p.get("cam_deg") * kRadPerDeg;
  c.camera_pose = c.camera_pose * poseFromTranslationRotationVector(cam_t, cam_axis * cam_angle);
  for (int k = 0; k < 3; ++k) col.push_back(cam_t(k) * 1e3);
  col.push_back(cam_angle / kRadPerDeg);
  const Vector3d dt = d.sym3() * p.get("start_mm") * 1e-3;
  const Vector3d axis = d.direction();
  const double angle = d.unit() * p.get("start_deg") * kRadPerDeg;
  t.start.translation() += dt;
  t.start.linear() = expSO3(axis * angle) * t.start.linear();
  for (int k = 0; k < 3; ++k) col.push_back(dt(k) * 1e3);
  col.push_back(angle / kRadPerDeg);
  if (p.has("noise_deg")) {
    const double n = p.get("noise_deg");
    t.edge_noise_max_rad = n * kRadPerDeg;
    t.stop.feature_error = std::max(t.stop.feature_error, 0.1 * n);
  }
  col.push_back(t.edge_noise_max_rad / kRadPerDeg);
  if (p.has("joint_space")) {
    const double js = p.get("joint_space");
    if (js != 0.0 && js != 1.0) return "joint_space: must be 0 or 1, got " + formatNumber(js);
    if (js == 1.0) {
      t.control = HexapodControl::JointSpace;
      t.controller.min_sigma = 0.0;
    }
  }
  col.push_back(t.control == HexapodControl::JointSpace ? 1.0 : 0.0);
  t.seed = sim_seed;
  return t.validate();
}

/// The start camera moved by dT in its own frame; the draws shared by the arm and the free camera.
Pose drawStartMotion(const Params& p, Draws& d, std::vector<double>& col) {
  const Vector3d dt = d.sym3() * p.get("start_mm") * 1e-3;
  const Vector3d axis = d.direction();
  const double angle = d.unit() * p.get("start_deg") * kRadPerDeg;
  for (int k = 0; k < 3; ++k) col.push_back(dt(k) * 1e3);
  col.push_back(angle / kRadPerDeg);
  return poseFromTranslationRotationVector(dt, axis * angle);
}

/// Arm: the start camera pose bMc0 * dT, the configuration the IK branch nearest to the file's;
/// then the controller's intrinsics error and the pixel noise (drawn after the start, so that
/// start-pose sweeps draw the same starts as before these parameters existed).
std::string perturbArm(ArmSetup& s, const Params& p, Draws& d, std::uint64_t sim_seed, std::vector<double>& col) {
  const Pose dT = drawStartMotion(p, d, col);
  std::string invalid;
  if (p.get("start_mm") == 0.0 && p.get("start_deg") == 0.0) {
    col.push_back(0.0);
  } else {
    const SerialArm arm(s.arm);
    const Pose bMe = s.bMc0() * dT * s.eMc.inverse();
    JointVector q(6);
    const IkStatus ik = arm.ikNearest(bMe, s.q0, q, IkLimits::Enforce);
    if (ik != IkStatus::Ok) {
      col.push_back(kNaN);
      invalid = "initial: the perturbed start camera pose has no configuration within the joint limits (" +
                std::string(toString(ik)) + ")";
    } else {
      col.push_back((q - s.q0).cwiseAbs().maxCoeff() / kRadPerDeg);
      s.q0 = q;
      s.provenance.initial_from_pixels = false;
    }
  }
  const double pct = p.get("intrinsics_pct") / 100.0;
  double* intr[4] = {&s.intrinsics_error.fx, &s.intrinsics_error.fy, &s.intrinsics_error.u0, &s.intrinsics_error.v0};
  const double nominal[4] = {s.camera.fx, s.camera.fy, s.camera.u0, s.camera.v0};
  for (int k = 0; k < 4; ++k) {
    const double dv = pct > 0.0 ? d.sym() * pct * nominal[k] : 0.0;
    *intr[k] += dv;
    col.push_back(dv);
  }
  if (p.has("pixel_noise_px")) s.pixel_noise_px = p.get("pixel_noise_px");
  col.push_back(s.pixel_noise_px);
  // The hand-eye error last: the draws above stay those of sweeps made before it existed.
  {
    const Vector3d dt = d.sym3() * p.get("hand_eye_mm") * 1e-3;
    const Vector3d axis = d.direction();
    const double angle = d.unit() * p.get("hand_eye_deg") * kRadPerDeg;
    for (int k = 0; k < 3; ++k) col.push_back(dt(k) * 1e3);
    col.push_back(angle / kRadPerDeg);
    if (p.get("hand_eye_mm") > 0.0 || p.get("hand_eye_deg") > 0.0)
      s.hand_eye_error = Pose(s.hand_eye_error * poseFromTranslationRotationVector(dt, axis * angle));
  }
  s.seed = sim_seed;
  s.render.seed = sim_seed;
  return invalid;
}

/// Free camera: the start camera moved by dT in its own frame (c'Mo = dT^-1 cMo).
std::string perturbPointIbvs(PointIbvsTask& t, const Params& p, Draws& d, std::uint64_t sim_seed,
                             std::vector<double>& col) {
  const Pose dT = drawStartMotion(p, d, col);
  t.cMo = dT.inverse() * t.cMo;
  if (p.has("pixel_noise_px")) t.pixel_noise_px = p.get("pixel_noise_px");
  col.push_back(t.pixel_noise_px);
  t.seed = sim_seed;
  return t.validate();
}

using detail::Overloaded;


}  // namespace

// ------------------------------------------------------------------ parameters, spec, shard

const std::vector<ParameterInfo>& parameters() { return kParameters; }

const ParameterInfo* findParameter(std::string_view key) {
  for (const ParameterInfo& p : kParameters)
    if (p.key == key) return &p;
  return nullptr;
}

double parameterLimit(const ParameterInfo& p) {
  if (p.unit == "mm") return 10000.0;
  if (p.unit == "deg") return 180.0;
  if (p.unit == "px") return 1000.0;
  if (p.unit == "%") return 100.0;
  return 1e6;
}

long SweepSpec::gridPoints() const {
  return grid_keys.empty() || grid_values.empty() ? 1 : static_cast<long>(grid_values.front().size());
}


Shard parseShard(const std::string& text) {
  const std::size_t slash = text.find('/');
  auto whole = [](const std::string& s, long& v) {
    if (s.empty() || s.size() > 9 || !std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); }))
      return false;
    v = std::stol(s);
    return true;
  };
  Shard s;
  if (slash == std::string::npos || !whole(text.substr(0, slash), s.k) || !whole(text.substr(slash + 1), s.n))
    throw InvalidArgument("'" + text + "': expected K/N, two whole numbers (e.g. 2/8)");
  if (s.n < 1 || s.k < 1 || s.k > s.n)
    throw InvalidArgument("'" + text + "': K must be between 1 and N (shards are numbered from 1)");
  return s;
}

std::uint64_t runSeed(std::uint64_t seed, long grid_index, long run) {
  std::uint64_t h = splitmix64(seed);
  h = splitmix64(h ^ static_cast<std::uint64_t>(grid_index));
  return splitmix64(h ^ (static_cast<std::uint64_t>(run) * 0xD1B54A32D192ED03ULL));
}

double nearestRankPercentile(std::vector<double> values, double p) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
               values.end());
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double n = static_cast<double>(values.size());
  long rank = static_cast<long>(std::ceil(p / 100.0 * n - 1e-9));
  rank = std::clamp(rank, 1L, static_cast<long>(values.size()));
  return values[static_cast<std::size_t>(rank - 1)];
}

// ------------------------------------------------------------------ Sweep

Sweep::Sweep(SweepSpec spec, Scenario base, std::string hash)
    : spec_(std::move(spec)), hash_(std::move(hash)), base_(std::move(base)) {
  if (!std::holds_alternative<I4rTask>(base_.task) && !std::holds_alternative<ArmIbvsTask>(base_.task) &&
      !std::holds_alternative<PlanningArmTask>(base_.task) && !std::holds_alternative<PointIbvsTask>(base_.task) &&
      !std::holds_alternative<HexapodTask>(base_.task))
    throw InvalidArgument("kind " + base_.kind + ": sweeps are not supported for this kind");
  if (spec_.runs < 1) throw InvalidArgument("runs: must be at least 1");
  if (spec_.runs > 100000000) throw InvalidArgument("runs: at most 1e8 per grid point");
  auto check = [&](const std::string& key, double v) {
    const ParameterInfo* p = findParameter(key);
    if (!p) {
      std::string known;
      for (const ParameterInfo& q : kParameters) known += (known.empty() ? "" : ", ") + std::string(q.key);
      throw InvalidArgument(key + ": unknown parameter (known: " + known + ")");
    }
    if (!appliesTo(*p, base_.kind))
      throw InvalidArgument(key + ": does not apply to kind " + base_.kind + " (only " + std::string(p->kinds) + ")");
    if (!std::isfinite(v) || v < 0.0) throw InvalidArgument(key + ": must be a finite number >= 0 (got " + formatNumber(v, 10) + ")");
    if (v > parameterLimit(*p))
      throw InvalidArgument(key + ": at most " + formatNumber(parameterLimit(*p)) + " " + std::string(p->unit) + " (got " +
                            formatNumber(v, 10) + "; beyond it every perturbed run would be invalid)");
  };
  for (const auto& [k, v] : spec_.params) check(k, v);
  if (spec_.grid_keys.size() != spec_.grid_values.size())
    throw InvalidArgument("grid: one list of values per key");
  std::set<std::string> seen;
  for (std::size_t i = 0; i < spec_.grid_keys.size(); ++i) {
    const std::string& k = spec_.grid_keys[i];
    if (!seen.insert(k).second) throw InvalidArgument("grid: " + k + " given twice");
    if (spec_.params.count(k)) throw InvalidArgument(k + ": given both as a fixed value and as the grid axis");
    if (spec_.grid_values[i].empty()) throw InvalidArgument("grid: " + k + ": no values");
    if (spec_.grid_values[i].size() != spec_.grid_values.front().size())
      throw InvalidArgument("grid: " + k + " has " + std::to_string(spec_.grid_values[i].size()) + " values, " +
                            spec_.grid_keys.front() + " has " + std::to_string(spec_.grid_values.front().size()) +
                            " (keys of one axis vary together: give them the same number of values)");
    for (double v : spec_.grid_values[i]) check(k, v);
  }
  if (spec_.gridPoints() > 100000) throw InvalidArgument("grid: at most 100000 points");
  // The unperturbed task of every grid point (settings applied, amplitudes zero) must validate.
  for (long g = 0; g < spec_.gridPoints(); ++g) {
    std::map<std::string, double> settings;
    for (const auto& [k, v] : pointParams(g))
      if (findParameter(k)->setting) settings[k] = v;
    const Params p{settings};
    Draws d(0);
    std::vector<double> col;
    Scenario sc = base_;
    const std::string why = std::visit(
        Overloaded{[&](I4rTask& t) { return perturbI4r(t, p, d, 0, col); },
                   [&](HexapodTask& t) { return perturbHexapod(t, p, d, 0, col); },
                   [&](ArmIbvsTask& t) { return t.validate(); },
                   [&](PlanningArmTask& t) { return t.validate(); },
                   [&](PointIbvsTask& t) { return perturbPointIbvs(t, p, d, 0, col); },
                   [&](auto&) { return std::string(); }},
        sc.task);
    if (!why.empty()) {
      std::string where;
      for (std::size_t i = 0; i < spec_.grid_keys.size(); ++i)
        where += " " + spec_.grid_keys[i] + "=" + formatNumber(spec_.grid_values[i][static_cast<std::size_t>(g)], 10);
      throw InvalidArgument("the unperturbed task" + (where.empty() ? std::string() : " at grid point" + where) +
                            " does not validate: " + why);
    }
  }
}

std::vector<std::string> Sweep::perturbationColumns() const {
  if (std::holds_alternative<I4rTask>(base_.task)) return kI4rPerturbation;
  if (std::holds_alternative<HexapodTask>(base_.task)) return kHexapodPerturbation;
  if (std::holds_alternative<PointIbvsTask>(base_.task)) return kIbvsPerturbation;
  return kArmPerturbation;
}

std::vector<std::string> Sweep::metricColumns() const {
  if (std::holds_alternative<I4rTask>(base_.task)) return kI4rMetrics;
  if (std::holds_alternative<HexapodTask>(base_.task)) return kHexapodMetrics;
  if (std::holds_alternative<PointIbvsTask>(base_.task)) return kIbvsMetrics;
  return kArmMetrics;
}

std::vector<std::string> Sweep::csvHeader() const {
  std::vector<std::string> h = {"index", "grid_index"};
  for (const std::string& k : spec_.grid_keys) h.push_back("grid_" + k);
  h.insert(h.end(), {"run", "seed"});
  for (const std::string& c : perturbationColumns()) h.push_back(c);
  h.insert(h.end(), {"status", "converged"});
  for (const std::string& c : metricColumns()) h.push_back(c);
  h.insert(h.end(), {"note", "wall_s"});
  return h;
}

std::map<std::string, double> Sweep::pointParams(long g) const {
  std::map<std::string, double> p = spec_.params;
  for (std::size_t i = 0; i < spec_.grid_keys.size(); ++i)
    p[spec_.grid_keys[i]] = spec_.grid_values[i][static_cast<std::size_t>(g)];
  return p;
}

PerturbedRun Sweep::perturb(long index) const {
  if (index < 0 || index >= totalRuns())
    throw InvalidArgument("run index " + std::to_string(index) + ": out of range (0.." +
                          std::to_string(totalRuns() - 1) + ")");
  PerturbedRun pr;
  RunRecord& r = pr.record;
  r.index = index;
  r.grid_index = index / spec_.runs;
  r.run = index % spec_.runs;
  r.seed = runSeed(spec_.seed, r.grid_index, r.run);
  const std::uint64_t sim_seed = splitmix64(r.seed ^ 0x5EEDC0DE5EEDC0DEULL);
  const std::map<std::string, double> values = pointParams(r.grid_index);
  const Params p{values};
  Draws d(r.seed);
  pr.scenario = base_;
  pr.invalid = std::visit(
      Overloaded{[&](I4rTask& t) { return perturbI4r(t, p, d, sim_seed, r.perturbation); },
                 [&](HexapodTask& t) { return perturbHexapod(t, p, d, sim_seed, r.perturbation); },
                 [&](ArmIbvsTask& t) {
                   const std::string why = perturbArm(t.setup, p, d, sim_seed, r.perturbation);
                   return why.empty() ? t.validate() : why;
                 },
                 [&](PlanningArmTask& t) {
                   const std::string why = perturbArm(t.setup, p, d, sim_seed, r.perturbation);
                   return why.empty() ? t.validate() : why;
                 },
                 [&](PointIbvsTask& t) { return perturbPointIbvs(t, p, d, sim_seed, r.perturbation); },
                 [&](auto&) { return std::string("sweeps are not supported for this kind"); }},
      pr.scenario.task);
  return pr;
}

RunRecord Sweep::run(long index, const RunControl& control, RunResult* result) const {
  PerturbedRun pr = perturb(index);
  RunRecord rec = std::move(pr.record);
  rec.metrics.assign(metricColumns().size(), kNaN);
  if (!pr.invalid.empty()) {
    rec.status = "invalid";
    rec.note = pr.invalid;
    return rec;
  }
  // (IPOPT/MUMPS is not thread-safe: the planner serialises its own solves, planner.cpp.)
  const auto t0 = std::chrono::steady_clock::now();
  try {
    RunResult res = runScenario(pr.scenario, control);
    const RunSummary& s = res.summary;
    rec.status = std::string(toString(s.status));
    rec.converged = s.converged();
    if (s.i4r) {
      const I4rRunDetails& d = *s.i4r;
      rec.metrics = {s.final_feature_error, std::abs(d.final_position_error_mm(0)), std::abs(d.final_position_error_mm(1)),
                     std::abs(d.final_position_error_mm(2)), s.final_position_error_m * 1e3, s.final_rotation_error_deg,
                     d.tail.tx_mm, d.tail.ty_mm, d.tail.tz_mm, d.tail.theta_deg, d.first_converged_s};
    } else if (s.hexapod) {
      const HexapodRunDetails& d = *s.hexapod;
      rec.metrics = {s.final_feature_error, std::abs(d.final_position_error_mm(0)), std::abs(d.final_position_error_mm(1)),
                     std::abs(d.final_position_error_mm(2)), s.final_position_error_m * 1e3, s.final_rotation_error_deg,
                     d.tail.tx_mm, d.tail.ty_mm, d.tail.tz_mm, d.tail.theta_deg, d.first_converged_s, d.min_sigma,
                     d.final_leg_length_error_mm};
      if (d.wrong_pose_detected) rec.note = s.message;
    } else if (s.ibvs) {
      rec.metrics = {s.final_feature_error, s.ibvs->final_feature_error_px_max, s.final_position_error_m * 1e3,
                     s.final_rotation_error_deg, static_cast<double>(s.iterations)};
    } else if (s.arm) {
      const ArmRunDetails& d = *s.arm;
      double initial_px = 0.0;
      for (int i = 0; i < 4; ++i)
        initial_px = std::max(initial_px, std::hypot(d.initial_pixels(0, i) - d.desired_pixels(0, i),
                                                     d.initial_pixels(1, i) - d.desired_pixels(1, i)));
      rec.metrics = {initial_px, d.final_feature_error_px_max, s.final_position_error_m * 1e3,
                     s.final_rotation_error_deg, s.sim_time_s, d.joint_margins.min_deg, d.time_out_of_view_s,
                     d.min_image_margin_px, d.camera.path_length_m};
      if (s.planning && s.planning->planning) rec.note = "plan " + s.planning->planning->status;
    }
    // Why a run failed, when its summary says (e.g. the planning run's stage).
    if (!rec.converged && !s.message.empty()) {
      if (!rec.note.empty()) rec.note += "; ";
      rec.note += s.message;
    }
    // A predictive run that did not converge: its solves say why (issue 25, L8).
    if (!rec.converged && s.predictive) {
      const PredictiveRunDetails& p = *s.predictive;
      if (!rec.note.empty()) rec.note += "; ";
      rec.note += "predictive solves: " + std::to_string(p.failed) + " of " + std::to_string(p.solves) + " failed, " +
                  std::to_string(p.late) + " late, at most " + std::to_string(p.max_consecutive_unsolved) + " unsolved in a row";
    }
    if (result) *result = std::move(res);
  } catch (const InvalidArgument& e) {
    rec.status = "invalid";
    rec.note = e.what();
  } catch (const std::exception& e) {
    rec.status = "error";
    rec.note = e.what();
  } catch (...) {
    rec.status = "error";
    rec.note = "unknown exception";
  }
  rec.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rec;
}

// ------------------------------------------------------------------ execution

ExecuteResult execute(const Sweep& sweep, const ExecuteOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<long> indices;
  for (long i = 0; i < sweep.totalRuns(); ++i)
    if (o.shard.contains(i)) indices.push_back(i);
  ExecuteResult out;
  out.records.resize(indices.size());
  int threads = o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, std::min<int>(threads, static_cast<int>(std::max<std::size_t>(indices.size(), 1))));
  out.threads = threads;

  std::atomic<std::size_t> next{0};
  std::atomic<long> done{0};
  std::atomic<bool> interrupted{false};
  std::mutex m;
  std::condition_variable cv;
  long workers_left = threads;
  RunControl control;
  control.interrupt = o.interrupt;
  auto worker = [&] {
    for (;;) {
      if (control.interrupted()) {
        interrupted = true;
        break;
      }
      const std::size_t k = next.fetch_add(1);
      if (k >= indices.size()) break;
      out.records[k] = sweep.run(indices[k], control);
      if (out.records[k].status == "interrupted") interrupted = true;
      done.fetch_add(1);
      cv.notify_one();
    }
    std::lock_guard<std::mutex> lk(m);
    --workers_left;
    cv.notify_one();
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int i = 0; i < threads; ++i) pool.emplace_back(worker);
  auto report = [&] {
    if (o.progress)
      o.progress({done.load(), static_cast<long>(indices.size()),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), threads});
  };
  {
    std::unique_lock<std::mutex> lk(m);
    while (workers_left > 0) {
      cv.wait_for(lk, std::chrono::milliseconds(250));
      lk.unlock();
      report();
      lk.lock();
    }
  }
  for (std::thread& t : pool) t.join();
  report();
  out.interrupted = interrupted.load() || done.load() != static_cast<long>(indices.size());
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace vservo::sweep
