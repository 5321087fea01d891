#include "vservo/simulation/point_ibvs_sim.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/simulation/free_camera.hpp"
#include "vservo/version.hpp"

namespace vservo {

namespace {
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::string pointName(Eigen::Index i) { return "target point " + std::to_string(i + 1); }
}  // namespace

std::string PointIbvsTask::validate() const {
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (oP.cols() < 3) return "target.points_m: at least 3 points are needed to servo 6 DOF";
  if (!oP.allFinite()) return "target.points_m: must be finite";
  if (std::string why = controller.validate(); !why.empty()) return "controller." + why;
  if (std::string why = saturation.validate(); !why.empty()) return "controller.saturation." + why;
  if (std::string why = stop.validate(); !why.empty()) return "stop." + why;
  if (!std::isfinite(dt_s) || dt_s <= 0.0) return "simulation.dt_s: must be > 0";
  if (!std::isfinite(pixel_noise_px) || pixel_noise_px < 0.0)
    return "simulation.pixel_noise_px: must be >= 0";
  if (depth == DepthSource::Constant && !(constant_depth_m > 0.0))
    return "controller.depth_m: must be > 0";
  for (Eigen::Index i = 0; i < oP.cols(); ++i) {
    const Projection p0 = project(camera, cMo * Vector3d(oP.col(i)));
    if (p0.visibility == Visibility::BehindCamera)
      return "initial_pose: " + pointName(i) + " is behind the camera (Z = " +
             std::to_string(p0.Z) + " m)";
    if (p0.visibility == Visibility::OutsideImage)
      return "initial_pose: " + pointName(i) + " projects outside the image at (" +
             std::to_string(p0.uv.x()) + ", " + std::to_string(p0.uv.y()) + ") px";
    const Projection pd = project(camera, cdMo * Vector3d(oP.col(i)));
    if (pd.visibility == Visibility::BehindCamera)
      return "desired: " + pointName(i) + " is behind the camera at the desired pose (Z = " +
             std::to_string(pd.Z) + " m)";
  }
  return {};
}

RunResult runPointIbvs(const PointIbvsTask& task, const RunControl& control) {
  if (const std::string why = task.validate(); !why.empty()) throw InvalidArgument(why);
  const Eigen::Index n = task.oP.cols();

  // Desired features from the desired pose.
  Eigen::Matrix2Xd xy_star(2, n);
  Eigen::VectorXd Z_star(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Projection p = project(task.camera, task.cdMo * Vector3d(task.oP.col(i)));
    xy_star.col(i) = p.xy;
    Z_star(i) = p.Z;
  }
  PointIbvs ibvs(task.controller, n);
  ibvs.setDesired(xy_star, Z_star);

  const Pose oMcd = task.cdMo.inverse();
  FreeFlyingCamera camera(task.cMo.inverse());
  std::mt19937_64 rng(task.seed);
  std::normal_distribution<double> noise(0.0, 1.0);

  std::vector<std::string> cols = {"time_s", "iteration"};
  for (Eigen::Index i = 0; i < n; ++i) {
    cols.push_back("x" + std::to_string(i + 1));
    cols.push_back("y" + std::to_string(i + 1));
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    cols.push_back("u" + std::to_string(i + 1) + "_px");
    cols.push_back("v" + std::to_string(i + 1) + "_px");
  }
  for (Eigen::Index i = 0; i < n; ++i) cols.push_back("Z" + std::to_string(i + 1) + "_m");
  for (const char* c : {"feature_error", "feature_error_px_max", "cam_x_m", "cam_y_m", "cam_z_m",
                        "cam_rx_rad", "cam_ry_rad", "cam_rz_rad", "vx_m_s", "vy_m_s", "vz_m_s",
                        "wx_rad_s", "wy_rad_s", "wz_rad_s", "condition", "rank"})
    cols.emplace_back(c);
  TrajectoryLog log(cols);
  log.reserve(static_cast<std::size_t>(std::min<long>(task.stop.max_iterations + 1, 2000000)));

  Eigen::Matrix2Xd xy(2, n), uv(2, n), xy_true(2, n);
  Eigen::VectorXd Z(n), Z_used(n);
  Twist cV = Twist::Zero();
  RunStatus status = RunStatus::MaxIterations;
  long k = 0;
  double error_norm = std::numeric_limits<double>::quiet_NaN();
  double error_px_max = error_norm;
  double initial_error = error_norm;
  double cond_max = 0.0;
  std::string_view step_text = "ok";

  for (;; ++k) {
    const Pose cMo = camera.wMc().inverse();
    bool lost = false;
    double max_depth = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Projection p = project(task.camera, cMo * Vector3d(task.oP.col(i)));
      Z(i) = p.Z;
      max_depth = std::max(max_depth, p.Z);
      if (p.visibility != Visibility::InView) lost = true;
      Vector2d meas = p.uv;
      if (task.pixel_noise_px > 0.0)
        meas += task.pixel_noise_px * Vector2d(noise(rng), noise(rng));
      uv.col(i) = meas;
      xy.col(i) = task.camera.toNormalized(meas);
      xy_true.col(i) = p.xy;
    }
    using Fault = FaultInjection::Kind;  // test hook (run_control.hpp)
    if (control.injects(Fault::NanMeasurement, k)) uv(0, 0) = xy(0, 0) = std::numeric_limits<double>::quiet_NaN();
    if (control.injects(Fault::LostFeature, k)) lost = true;
    switch (task.depth) {
      case DepthSource::True: Z_used = Z; break;
      case DepthSource::Desired: Z_used = Z_star; break;
      case DepthSource::Constant: Z_used.setConstant(task.constant_depth_m); break;
    }
    if (control.injects(Fault::NanDepth, k)) Z_used(0) = std::numeric_limits<double>::quiet_NaN();

    StepStatus st = lost ? StepStatus::FeatureLost : ibvs.computeControlLaw(xy, Z_used, cV);
    if (lost) cV.setZero();
    if (st == StepStatus::Ok && control.injects(Fault::NanCommand, k)) cV(0) = std::numeric_limits<double>::quiet_NaN();
    if (st == StepStatus::Ok && !cV.allFinite()) st = StepStatus::NotFinite;  // never sent
    // Error from the measurement (what the controller sees).
    error_norm = 0.0;
    error_px_max = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Vector2d d = xy.col(i) - xy_star.col(i);
      error_norm += d.squaredNorm();
      error_px_max = std::max(error_px_max, (uv.col(i) - task.camera.toPixel(xy_star.col(i))).norm());
    }
    error_norm = std::sqrt(error_norm);
    if (k == 0) initial_error = error_norm;

    std::optional<RunStatus> stop;
    if (st != StepStatus::Ok) {
      stop = runStatusFor(st);
    } else {
      stop = evaluateStop(task.stop, k, error_norm, max_depth);
      if (!stop && control.interrupted()) stop = RunStatus::Interrupted;
    }
    if (stop) cV.setZero();
    else saturateTwist(cV, task.saturation);
    step_text = toString(st);
    if (st == StepStatus::Ok) cond_max = std::max(cond_max, ibvs.inverseReport().condition);

    double* row = log.addRow(step_text);
    std::size_t c = 0;
    row[c++] = k * task.dt_s;
    row[c++] = static_cast<double>(k);
    for (Eigen::Index i = 0; i < n; ++i) row[c++] = xy(0, i), row[c++] = xy(1, i);
    for (Eigen::Index i = 0; i < n; ++i) row[c++] = uv(0, i), row[c++] = uv(1, i);
    for (Eigen::Index i = 0; i < n; ++i) row[c++] = Z(i);
    row[c++] = error_norm;
    row[c++] = error_px_max;
    const Vector3d t = camera.wMc().translation();
    const Vector3d r = logSO3(camera.wMc().linear());
    for (int j = 0; j < 3; ++j) row[c++] = t(j);
    for (int j = 0; j < 3; ++j) row[c++] = r(j);
    for (int j = 0; j < 6; ++j) row[c++] = cV(j);
    // The interaction matrix's condition number and rank, also when it was found singular.
    const bool solved = st == StepStatus::Ok || st == StepStatus::Singular;
    row[c++] = solved ? ibvs.inverseReport().condition : std::nan("");
    row[c++] = solved ? ibvs.inverseReport().rank : std::nan("");

    if (stop) {
      status = *stop;
      break;
    }
    camera.step(cV, task.dt_s);
  }

  const Pose& oMc = camera.wMc();
  RunResult res{nlohmann::json::object(), std::move(log)};
  auto& s = res.summary;
  s["scenario"] = task.name;
  s["kind"] = "ibvs";
  s["vservo_version"] = std::string(kVersion);
  s["status"] = std::string(toString(status));
  s["converged"] = status == RunStatus::Converged;
  s["last_step_status"] = std::string(step_text);
  s["iterations"] = k;
  s["sim_time_s"] = k * task.dt_s;
  s["dt_s"] = task.dt_s;
  s["points"] = n;
  s["initial_feature_error"] = initial_error;
  s["final_feature_error"] = error_norm;
  s["final_feature_error_px_max"] = error_px_max;
  s["final_position_error_m"] = (oMc.translation() - oMcd.translation()).norm();
  s["final_rotation_error_deg"] = rotationAngle(oMc.linear().transpose() * oMcd.linear()) * kRadToDeg;
  s["max_condition"] = cond_max;
  s["seed"] = task.seed;
  // Geometry for the report's 3D and image views (docs/report.md): object frame, metres.
  auto poseJson = [](const Pose& M) {
    nlohmann::json R;
    for (int r = 0; r < 3; ++r) R.push_back({M.linear()(r, 0), M.linear()(r, 1), M.linear()(r, 2)});
    return nlohmann::json{{"R", R}, {"t_m", {M.translation().x(), M.translation().y(), M.translation().z()}}};
  };
  nlohmann::json g = {{"frame", "object o, metres"}};
  for (Eigen::Index i = 0; i < n; ++i) {
    g["points_m"].push_back({task.oP(0, i), task.oP(1, i), task.oP(2, i)});
    const Vector2d uv_star = task.camera.toPixel(xy_star.col(i));
    g["desired_px"].push_back({uv_star.x(), uv_star.y()});
  }
  g["camera"] = {{"fx_px", task.camera.fx}, {"fy_px", task.camera.fy}, {"u0_px", task.camera.u0},
                 {"v0_px", task.camera.v0}, {"width_px", task.camera.width}, {"height_px", task.camera.height}};
  g["oMc_start"] = poseJson(task.cMo.inverse());
  g["oMc_desired"] = poseJson(oMcd);
  s["geometry"] = g;
  return res;
}

}  // namespace vservo
