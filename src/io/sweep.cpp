#include "vservo/io/sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <numbers>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/io/atomic_file.hpp"
#include "vservo/robots/serial_arm.hpp"
#include "vservo/version.hpp"

namespace vservo::sweep {

namespace {
namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kFormat = "vservo-sweep/1";

// ------------------------------------------------------------------ the parameter table

const std::vector<ParameterInfo> kParameters = {
    {"noise_deg", "deg", true, "i4r",
     "edge noise: the largest rotation of each measured edge normal (replaces simulation.edge_noise_deg); "
     "the convergence tolerance becomes max(stop.feature_error, 0.1 * noise_deg) as in the shipped noisy scenarios"},
    {"pixel_noise_px", "px", true, "ibvs,arm_ibvs,planning",
     "standard deviation of the Gaussian noise on the measured pixels (replaces simulation.pixel_noise_px)"},
    {"kin_mm", "mm", false, "i4r",
     "model lengths l, L, H, gamma and every coordinate of every motor point P_i: each + U[-a, a]"},
    {"kin_deg", "deg", false, "i4r",
     "model motor axes: z_p and x0 of legs 1-2 (and of legs 3-4) tilted together by U[0, a] about a "
     "direction perpendicular to z_p, uniform in angle"},
    {"radius_mm", "mm", false, "i4r", "model rod radius R: + U[-a, a]"},
    {"rack_pct", "%", false, "i4r", "model rack-and-pinion ratio K: x (1 + U[-a, a] / 100)"},
    {"intrinsics_pct", "%", false, "i4r,arm_ibvs,planning",
     "the controller's intrinsics fx, fy, u0, v0: each + U[-a, a] / 100 of its true value"},
    {"cam_mm", "mm", false, "i4r",
     "model camera pose, translation: cMb_model = cMb_model * dT, each coordinate of dT's translation U[-a, a]"},
    {"cam_deg", "deg", false, "i4r",
     "model camera pose, rotation: dT's rotation by U[0, a] about a uniformly random axis"},
    {"start_mm", "mm", false, "i4r,ibvs,arm_ibvs,planning",
     "start pose, translation, each coordinate + U[-a, a]: I4R the platform point E (base frame); "
     "arm and free camera: the start camera moved in its own frame (arm: the IK branch nearest to the "
     "file's configuration)"},
    {"start_deg", "deg", false, "i4r,ibvs,arm_ibvs,planning",
     "start pose, rotation: I4R theta + U[-a, a]; arm and free camera: the start camera turned by U[0, a] "
     "about a uniformly random axis of its own frame"},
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
    const double phi = 2.0 * std::numbers::pi * unit();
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

// ------------------------------------------------------------------ summary access

double num(const nlohmann::json& j) { return j.is_number() ? j.get<double>() : kNaN; }
double field(const nlohmann::json& s, std::initializer_list<const char*> path) {
  const nlohmann::json* j = &s;
  for (const char* k : path) {
    if (!j->is_object() || !j->contains(k)) return kNaN;
    j = &(*j)[k];
  }
  return num(*j);
}
/// Largest distance between two [[u, v] x 4] pixel lists of the summary.
double maxPixelDistance(const nlohmann::json& s, const char* a, const char* b) {
  if (!s.contains(a) || !s.contains(b) || !s[a].is_array() || !s[b].is_array() || s[a].size() != s[b].size())
    return kNaN;
  double m = 0.0;
  for (std::size_t i = 0; i < s[a].size(); ++i)
    m = std::max(m, std::hypot(num(s[a][i][0]) - num(s[b][i][0]), num(s[a][i][1]) - num(s[b][i][1])));
  return m;
}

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
const std::vector<std::string> kArmPerturbation = {"start_dx_mm", "start_dy_mm", "start_dz_mm", "start_rot_deg",
                                                   "start_dq_max_deg", "dfx_px", "dfy_px", "du0_px", "dv0_px",
                                                   "pixel_noise_px"};
const std::vector<std::string> kArmMetrics = {"initial_error_px", "final_error_px", "final_position_mm",
                                              "final_rotation_deg", "sim_time_s", "min_joint_margin_deg",
                                              "time_out_of_view_s"};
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
    const double psi = 2.0 * std::numbers::pi * d.unit();
    const double angle = d.unit() * p.get("kin_deg") * kDeg;
    const I4rLeg& leg = t.robot.legs[2 * k];
    const Vector3d axis = std::cos(psi) * leg.e1 + std::sin(psi) * leg.z_p.cross(leg.e1);
    if (angle > 0.0)
      c.motor_axis_rotation[k] = logSO3(expSO3(axis * angle) * expSO3(c.motor_axis_rotation[k]));
    col.push_back(angle / kDeg);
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
  const double cam_angle = d.unit() * p.get("cam_deg") * kDeg;
  c.camera_pose = c.camera_pose * poseFromTranslationRotationVector(cam_t, cam_axis * cam_angle);
  for (int k = 0; k < 3; ++k) col.push_back(cam_t(k) * 1e3);
  col.push_back(cam_angle / kDeg);
  const Vector3d dE = d.sym3() * p.get("start_mm") * 1e-3;
  const double dth = d.sym() * p.get("start_deg") * kDeg;
  t.start.E += dE;
  t.start.theta += dth;
  for (int k = 0; k < 3; ++k) col.push_back(dE(k) * 1e3);
  col.push_back(dth / kDeg);
  if (p.has("noise_deg")) {
    const double n = p.get("noise_deg");
    t.edge_noise_max_rad = n * kDeg;
    t.stop.feature_error = std::max(t.stop.feature_error, 0.1 * n);
  }
  col.push_back(t.edge_noise_max_rad / kDeg);
  t.seed = sim_seed;
  return t.validate();
}

/// The start camera moved by dT in its own frame; the draws shared by the arm and the free camera.
Pose drawStartMotion(const Params& p, Draws& d, std::vector<double>& col) {
  const Vector3d dt = d.sym3() * p.get("start_mm") * 1e-3;
  const Vector3d axis = d.direction();
  const double angle = d.unit() * p.get("start_deg") * kDeg;
  for (int k = 0; k < 3; ++k) col.push_back(dt(k) * 1e3);
  col.push_back(angle / kDeg);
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
    const ArmIkStatus ik = arm.ikNearest(bMe, s.q0, q, IkLimits::Enforce);
    if (ik != ArmIkStatus::Ok) {
      col.push_back(kNaN);
      invalid = "initial: the perturbed start camera pose has no configuration within the joint limits (" +
                std::string(toString(ik)) + ")";
    } else {
      col.push_back((q - s.q0).cwiseAbs().maxCoeff() / kDeg);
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

void armMetrics(const nlohmann::json& s, std::vector<double>& m) {
  m = {maxPixelDistance(s, "initial_pixels", "desired_pixels"),
       field(s, {"final_feature_error_px_max"}),
       field(s, {"final_position_error_m"}) * 1e3,
       field(s, {"final_rotation_error_deg"}),
       field(s, {"sim_time_s"}),
       field(s, {"joint_limit_margins", "min_deg"}),
       field(s, {"time_out_of_view_s"})};
}

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

// ------------------------------------------------------------------ text helpers

std::string formatNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == 0.0) return "0";  // also -0
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string csvField(const std::string& s) {
  std::string clean = s;
  std::replace(clean.begin(), clean.end(), '\n', ' ');
  std::replace(clean.begin(), clean.end(), '\r', ' ');
  if (clean.find_first_of(",\"") == std::string::npos) return clean;
  std::string out = "\"";
  for (char ch : clean) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}

std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (ch == '"') {
        quoted = false;
      } else {
        cur += ch;
      }
    } else if (ch == '"') {
      quoted = true;
    } else if (ch == ',') {
      out.push_back(std::move(cur));
      cur.clear();
    } else {
      cur += ch;
    }
  }
  out.push_back(std::move(cur));
  return out;
}

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InvalidArgument("cannot read '" + p.string() + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string fnv1a64(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char ch : text) {
    h ^= ch;
    h *= 0x100000001b3ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string shardText(const Shard& s) { return std::to_string(s.k) + "/" + std::to_string(s.n); }

}  // namespace

// ------------------------------------------------------------------ parameters, spec, shard

const std::vector<ParameterInfo>& parameters() { return kParameters; }

const ParameterInfo* findParameter(std::string_view key) {
  for (const ParameterInfo& p : kParameters)
    if (p.key == key) return &p;
  return nullptr;
}

long SweepSpec::gridPoints() const {
  return grid_keys.empty() || grid_values.empty() ? 1 : static_cast<long>(grid_values.front().size());
}

nlohmann::json SweepSpec::toJson() const {
  nlohmann::json j;
  j["scenario"] = {{"file_name", scenario_file_name}, {"text", scenario_text}};
  j["runs_per_point"] = runs;
  j["seed"] = seed;
  j["params"] = nlohmann::json::object();
  for (const auto& [k, v] : params) j["params"][k] = v;
  j["grid"] = {{"keys", grid_keys}, {"values", grid_values}};
  return j;
}

SweepSpec SweepSpec::fromJson(const nlohmann::json& j) {
  SweepSpec s;
  try {
    s.scenario_file_name = j.at("scenario").at("file_name").get<std::string>();
    s.scenario_text = j.at("scenario").at("text").get<std::string>();
    s.runs = j.at("runs_per_point").get<long>();
    s.seed = j.at("seed").get<std::uint64_t>();
    for (const auto& [k, v] : j.at("params").items()) s.params[k] = v.get<double>();
    s.grid_keys = j.at("grid").at("keys").get<std::vector<std::string>>();
    s.grid_values = j.at("grid").at("values").get<std::vector<std::vector<double>>>();
  } catch (const nlohmann::json::exception& e) {
    throw InvalidArgument(std::string("spec: ") + e.what());
  }
  return s;
}

std::string SweepSpec::hash() const { return fnv1a64(toJson().dump() + "\n" + std::string(kVersion)); }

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

Sweep::Sweep(SweepSpec spec) : spec_(std::move(spec)) {
  base_ = parseScenario(spec_.scenario_text, spec_.scenario_file_name);
  if (!std::holds_alternative<I4rTask>(base_.task) && !std::holds_alternative<ArmIbvsTask>(base_.task) &&
      !std::holds_alternative<PlanningArmTask>(base_.task) && !std::holds_alternative<PointIbvsTask>(base_.task))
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
    if (!std::isfinite(v) || v < 0.0) throw InvalidArgument(key + ": must be a finite number >= 0 (got " + formatNumber(v) + ")");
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
                   [&](ArmIbvsTask& t) { return t.validate(); },
                   [&](PlanningArmTask& t) { return t.validate(); },
                   [&](PointIbvsTask& t) { return perturbPointIbvs(t, p, d, 0, col); },
                   [&](auto&) { return std::string(); }},
        sc.task);
    if (!why.empty()) {
      std::string where;
      for (std::size_t i = 0; i < spec_.grid_keys.size(); ++i)
        where += " " + spec_.grid_keys[i] + "=" + formatNumber(spec_.grid_values[i][static_cast<std::size_t>(g)]);
      throw InvalidArgument("the unperturbed task" + (where.empty() ? std::string() : " at grid point" + where) +
                            " does not validate: " + why);
    }
  }
  hash_ = spec_.hash();
}

std::vector<std::string> Sweep::perturbationColumns() const {
  if (std::holds_alternative<I4rTask>(base_.task)) return kI4rPerturbation;
  if (std::holds_alternative<PointIbvsTask>(base_.task)) return kIbvsPerturbation;
  return kArmPerturbation;
}

std::vector<std::string> Sweep::metricColumns() const {
  if (std::holds_alternative<I4rTask>(base_.task)) return kI4rMetrics;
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
    const nlohmann::json& s = res.summary;
    rec.status = s.value("status", std::string("failed"));
    rec.converged = rec.status == "converged";
    if (std::holds_alternative<I4rTask>(pr.scenario.task)) {
      auto axis = [&](int k) {
        return s.contains("final_position_error_mm") ? std::abs(num(s["final_position_error_mm"][k])) : kNaN;
      };
      rec.metrics = {field(s, {"final_feature_error"}), axis(0), axis(1), axis(2),
                     field(s, {"final_position_error_m"}) * 1e3, field(s, {"final_rotation_error_deg"}),
                     field(s, {"tail", "tx_mm"}), field(s, {"tail", "ty_mm"}), field(s, {"tail", "tz_mm"}),
                     field(s, {"tail", "theta_deg"}), field(s, {"first_converged_s"})};
    } else if (std::holds_alternative<PointIbvsTask>(pr.scenario.task)) {
      rec.metrics = {field(s, {"final_feature_error"}), field(s, {"final_feature_error_px_max"}),
                     field(s, {"final_position_error_m"}) * 1e3, field(s, {"final_rotation_error_deg"}),
                     field(s, {"iterations"})};
    } else {
      armMetrics(s, rec.metrics);
      if (std::holds_alternative<PlanningArmTask>(pr.scenario.task) && s.contains("planning") &&
          s["planning"].is_object() && s["planning"].contains("status") && s["planning"]["status"].is_string())
        rec.note = "plan " + s["planning"]["status"].get<std::string>();
    }
    // Why a run failed, when its summary says (e.g. the planning run's stage).
    if (!rec.converged && s.contains("message") && s["message"].is_string() && !s["message"].get<std::string>().empty()) {
      if (!rec.note.empty()) rec.note += "; ";
      rec.note += s["message"].get<std::string>();
    }
    if (result) {
      res.summary["scenario_file"] = spec_.scenario_file_name;
      nlohmann::json sw;
      sw["spec_hash"] = hash_;
      sw["index"] = rec.index;
      sw["grid_index"] = rec.grid_index;
      sw["run"] = rec.run;
      sw["seed"] = rec.seed;
      const std::vector<std::string> cols = perturbationColumns();
      for (std::size_t i = 0; i < cols.size(); ++i) sw["perturbation"][cols[i]] = rec.perturbation[i];
      res.summary["sweep"] = sw;
      *result = std::move(res);
    }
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

// ------------------------------------------------------------------ runs.csv

std::string runsCsv(const Sweep& sweep, const std::vector<RunRecord>& records) {
  // Built with append only (GCC 12 warns falsely on "literal" + std::string).
  const std::vector<std::string> header = sweep.csvHeader();
  std::string out;
  auto cell = [&out](const std::string& v) {
    out += ',';
    out += v;
  };
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (i) out += ',';
    out += header[i];
  }
  out += '\n';
  const SweepSpec& spec = sweep.spec();
  for (const RunRecord& r : records) {
    out += std::to_string(r.index);
    cell(std::to_string(r.grid_index));
    for (std::size_t k = 0; k < spec.grid_keys.size(); ++k)
      cell(formatNumber(spec.grid_values[k][static_cast<std::size_t>(r.grid_index)]));
    cell(std::to_string(r.run));
    cell(std::to_string(r.seed));
    for (double v : r.perturbation) cell(formatNumber(v));
    cell(csvField(r.status));
    cell(r.converged ? "1" : "0");
    for (double v : r.metrics) cell(formatNumber(v));
    cell(csvField(r.note));
    cell(formatNumber(r.wall_s));
    out += '\n';
  }
  return out;
}

std::vector<RunRecord> parseRunsCsv(const Sweep& sweep, const std::string& text, const std::string& what) {
  const std::vector<std::string> header = sweep.csvHeader();
  const std::size_t np = sweep.perturbationColumns().size(), nm = sweep.metricColumns().size();
  const std::size_t ng = sweep.spec().grid_keys.size();
  std::vector<RunRecord> out;
  std::istringstream in(text);
  std::string line;
  long lineno = 0;
  auto fail = [&](const std::string& why) {
    throw InvalidArgument(what + ":" + std::to_string(lineno) + ": " + why);
  };
  auto number = [&](const std::string& s) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size()) fail("'" + s + "' is not a number");
    return v;
  };
  auto whole = [&](const std::string& s) {
    if (s.empty() || !std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); }))
      fail("'" + s + "' is not a whole number");
    return std::stoull(s);
  };
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> f = splitCsvLine(line);
    if (lineno == 1) {
      if (f != header) fail("the header is not that of this sweep's runs.csv");
      continue;
    }
    if (f.size() != header.size())
      fail(std::to_string(f.size()) + " fields, " + std::to_string(header.size()) + " expected");
    RunRecord r;
    std::size_t c = 0;
    r.index = static_cast<long>(whole(f[c++]));
    r.grid_index = static_cast<long>(whole(f[c++]));
    c += ng;
    r.run = static_cast<long>(whole(f[c++]));
    r.seed = whole(f[c++]);
    for (std::size_t k = 0; k < np; ++k) r.perturbation.push_back(number(f[c++]));
    r.status = f[c++];
    if (f[c] != "0" && f[c] != "1") fail("converged must be 0 or 1");
    r.converged = f[c++] == "1";
    for (std::size_t k = 0; k < nm; ++k) r.metrics.push_back(number(f[c++]));
    r.note = f[c++];
    r.wall_s = number(f[c++]);
    if (r.index < 0 || r.index >= sweep.totalRuns()) fail("run index " + std::to_string(r.index) + " out of range");
    if (r.grid_index != r.index / sweep.spec().runs || r.run != r.index % sweep.spec().runs ||
        r.seed != runSeed(sweep.spec().seed, r.grid_index, r.run))
      fail("run " + std::to_string(r.index) + ": grid_index, run or seed do not belong to this sweep");
    out.push_back(std::move(r));
  }
  if (lineno == 0) throw InvalidArgument(what + ": empty file");
  return out;
}

// ------------------------------------------------------------------ aggregate

nlohmann::json aggregate(const Sweep& sweep, const std::vector<RunRecord>& records, const Shard& shard,
                         bool complete) {
  const SweepSpec& spec = sweep.spec();
  nlohmann::json a;
  a["format"] = kFormat;
  a["spec_hash"] = sweep.hash();
  a["scenario"] = sweep.scenarioName();
  a["kind"] = sweep.kind();
  a["complete"] = complete;
  a["shard"] = {{"k", shard.k}, {"n", shard.n}};
  a["runs_per_point"] = spec.runs;
  a["total_runs"] = spec.totalRuns();
  a["runs_in_output"] = records.size();
  a["grid_keys"] = spec.grid_keys;
  a["success"] = "status converged; success_rate = converged / valid runs, success_rate_all = converged / runs "
                 "(invalid: the perturbed task does not validate)";
  a["percentiles"] = "nearest rank (p50, p90, p99, max) over the finite values of the converged runs";
  const std::vector<std::string> metrics = sweep.metricColumns();
  a["points"] = nlohmann::json::array();
  for (long g = 0; g < spec.gridPoints(); ++g) {
    nlohmann::json pt;
    pt["grid_index"] = g;
    pt["values"] = nlohmann::json::object();
    for (std::size_t k = 0; k < spec.grid_keys.size(); ++k)
      pt["values"][spec.grid_keys[k]] = spec.grid_values[k][static_cast<std::size_t>(g)];
    pt["params"] = sweep.pointParams(g);
    long runs = 0, valid = 0, converged = 0;
    std::map<std::string, long> statuses;
    std::vector<std::vector<double>> values(metrics.size());
    for (const RunRecord& r : records) {
      if (r.grid_index != g) continue;
      ++runs;
      ++statuses[r.status];
      if (r.status != "invalid") ++valid;
      if (!r.converged) continue;
      ++converged;
      for (std::size_t k = 0; k < metrics.size(); ++k) values[k].push_back(r.metrics[k]);
    }
    pt["runs"] = runs;
    pt["valid"] = valid;
    pt["invalid"] = runs - valid;
    pt["converged"] = converged;
    pt["success_rate"] = valid > 0 ? nlohmann::json(static_cast<double>(converged) / valid) : nlohmann::json();
    pt["success_rate_all"] = runs > 0 ? nlohmann::json(static_cast<double>(converged) / runs) : nlohmann::json();
    pt["statuses"] = statuses;
    nlohmann::json mj = nlohmann::json::object();
    for (std::size_t k = 0; k < metrics.size(); ++k) {
      long n = 0;
      for (double v : values[k]) n += std::isfinite(v) ? 1 : 0;
      nlohmann::json e;
      e["n"] = n;
      static constexpr std::pair<const char*, double> kLevels[] = {{"p50", 50.0}, {"p90", 90.0}, {"p99", 99.0},
                                                                   {"max", 100.0}};
      for (const auto& [name, p] : kLevels) {
        const double v = nearestRankPercentile(values[k], p);
        e[name] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
      }
      mj[metrics[k]] = e;
    }
    pt["metrics"] = mj;
    a["points"].push_back(pt);
  }
  return a;
}

// ------------------------------------------------------------------ output folders

namespace {
nlohmann::json sweepJson(const Sweep& sweep, const Shard& shard, std::size_t runs_in_shard) {
  nlohmann::json j;
  j["format"] = kFormat;
  j["vservo_version"] = std::string(kVersion);
  j["spec_hash"] = sweep.hash();
  j["scenario"] = sweep.scenarioName();
  j["kind"] = sweep.kind();
  j["spec"] = sweep.spec().toJson();
  j["shard"] = {{"k", shard.k}, {"n", shard.n}, {"rule", "run index % n == k - 1"}};
  j["total_runs"] = sweep.totalRuns();
  j["runs_in_shard"] = runs_in_shard;
  return j;
}
}  // namespace

void writeOutputs(const fs::path& dir, const Sweep& sweep, const Shard& shard, const std::vector<RunRecord>& records) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create '" + dir.string() + "': " + ec.message());
  const std::string csv = runsCsv(sweep, records);
  const std::vector<RunRecord> parsed = parseRunsCsv(sweep, csv, (dir / "runs.csv").string());
  const bool complete = shard.whole() && static_cast<long>(records.size()) == sweep.totalRuns();
  writeFileAtomically(dir / "sweep.json", sweepJson(sweep, shard, records.size()).dump(2) + "\n");
  writeFileAtomically(dir / "runs.csv", csv);
  writeFileAtomically(dir / "aggregate.json", aggregate(sweep, parsed, shard, complete).dump(2) + "\n");
}

std::pair<Sweep, Shard> readSweepJson(const fs::path& dir) {
  const fs::path p = dir / "sweep.json";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InvalidArgument("'" + dir.string() + "' is not a folder");
  if (!fs::is_regular_file(p, ec))
    throw InvalidArgument("'" + dir.string() + "': no sweep.json (not the output of vservo sweep)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(readText(p));
  } catch (const nlohmann::json::parse_error& e) {
    throw InvalidArgument(p.string() + ": malformed JSON: " + e.what());
  }
  if (!j.is_object() || j.value("format", std::string()) != kFormat)
    throw InvalidArgument(p.string() + ": format is not " + std::string(kFormat));
  Shard shard;
  std::string stored_hash;
  try {
    shard.k = j.at("shard").at("k").get<long>();
    shard.n = j.at("shard").at("n").get<long>();
    stored_hash = j.at("spec_hash").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw InvalidArgument(p.string() + ": " + e.what());
  }
  if (shard.n < 1 || shard.k < 1 || shard.k > shard.n) throw InvalidArgument(p.string() + ": shard: K must be in 1..N");
  SweepSpec spec;
  try {
    spec = SweepSpec::fromJson(j.at("spec"));
  } catch (const std::exception& e) {
    throw InvalidArgument(p.string() + ": " + e.what());
  }
  if (spec.hash() != stored_hash)
    throw InvalidArgument(p.string() + ": spec_hash " + stored_hash + " does not match its spec (" + spec.hash() +
                          "): the file was edited or written by another vservo version than " + std::string(kVersion));
  try {
    return {Sweep(std::move(spec)), shard};
  } catch (const std::exception& e) {
    throw InvalidArgument(p.string() + ": spec: " + e.what());
  }
}

MergedSweep merge(const std::vector<fs::path>& dirs) {
  if (dirs.empty()) throw InvalidArgument("no shard folders given");
  MergedSweep m;
  std::map<long, fs::path> by_k;
  std::vector<std::pair<Shard, fs::path>> found;
  std::string hash;
  for (const fs::path& dir : dirs) {
    // The first folder's sweep is parsed in full; the others only have to carry the same spec.
    std::optional<std::pair<Sweep, Shard>> read;
    read.emplace(readSweepJson(dir));
    const Sweep& sw = read->first;
    const Shard sh = read->second;
    std::error_code ec;
    if (!fs::is_regular_file(dir / "aggregate.json", ec))
      throw InvalidArgument("'" + dir.string() + "': no aggregate.json: shard " + shardText(sh) +
                            " did not finish (run it again)");
    if (!m.sweep) {
      m.sweep.emplace(sw);
      hash = sw.hash();
    } else {
      if (sw.hash() != hash)
        throw InvalidArgument("'" + dir.string() + "' belongs to another sweep (spec " + sw.hash() + ") than '" +
                              dirs.front().string() + "' (spec " + hash +
                              "): same scenario text, runs, seed, parameters and grid are needed");
      if (sh.n != found.front().first.n)
        throw InvalidArgument("'" + dir.string() + "' is shard " + shardText(sh) + " but '" +
                              found.front().second.string() + "' is shard " + shardText(found.front().first) +
                              ": the folders come from different splits");
    }
    if (const auto it = by_k.find(sh.k); it != by_k.end())
      throw InvalidArgument("'" + it->second.string() + "' and '" + dir.string() + "' are both shard " +
                            shardText(sh) + " (overlapping shards)");
    by_k[sh.k] = dir;
    found.emplace_back(sh, dir);
    m.shards.push_back(sh);
  }
  const long n = found.front().first.n;
  std::string missing;
  for (long k = 1; k <= n; ++k)
    if (!by_k.count(k)) missing += (missing.empty() ? "" : ", ") + std::to_string(k) + "/" + std::to_string(n);
  if (!missing.empty()) throw InvalidArgument("missing shard(s) " + missing + " of this sweep");
  const Sweep& sw = *m.sweep;
  std::vector<const RunRecord*> slot(static_cast<std::size_t>(sw.totalRuns()), nullptr);
  std::vector<std::vector<RunRecord>> all;
  all.reserve(found.size());
  for (const auto& [sh, dir] : found) {
    const fs::path csv = dir / "runs.csv";
    std::error_code ec;
    if (!fs::is_regular_file(csv, ec)) throw InvalidArgument("'" + dir.string() + "': no runs.csv");
    all.push_back(parseRunsCsv(sw, readText(csv), csv.string()));
    long expected = 0;
    for (long i = 0; i < sw.totalRuns(); ++i) expected += sh.contains(i) ? 1 : 0;
    for (const RunRecord& r : all.back()) {
      if (!sh.contains(r.index))
        throw InvalidArgument(csv.string() + ": run " + std::to_string(r.index) + " does not belong to shard " +
                              shardText(sh));
      if (slot[static_cast<std::size_t>(r.index)])
        throw InvalidArgument(csv.string() + ": run " + std::to_string(r.index) + " appears twice");
      slot[static_cast<std::size_t>(r.index)] = &r;
    }
    if (static_cast<long>(all.back().size()) != expected)
      throw InvalidArgument(csv.string() + ": " + std::to_string(all.back().size()) + " runs, shard " +
                            shardText(sh) + " has " + std::to_string(expected));
  }
  m.records.reserve(slot.size());
  for (std::size_t i = 0; i < slot.size(); ++i) {
    if (!slot[i]) throw InvalidArgument("run " + std::to_string(i) + " is in none of the shards");
    m.records.push_back(*slot[i]);
  }
  return m;
}

}  // namespace vservo::sweep
