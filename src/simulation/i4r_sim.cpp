#include "vservo/simulation/i4r_sim.hpp"

#include <cmath>
#include <numbers>

#include "vservo/core/error.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/simulation/i4r_vision.hpp"
#include "vservo/version.hpp"

namespace vservo {

namespace {
constexpr double kDeg = 180.0 / std::numbers::pi;

/// Liang-Barsky clip of the segment [a, b] to [0, w] x [0, h]; false when nothing is left.
bool clipToImage(Vector2d& a, Vector2d& b, double w, double h) {
  double t0 = 0.0, t1 = 1.0;
  const Vector2d d = b - a;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a.x(), w - a.x(), a.y(), h - a.y()};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0.0) t0 = std::max(t0, t);
    else t1 = std::min(t1, t);
    if (t0 > t1) return false;
  }
  const Vector2d a0 = a;
  a = a0 + t0 * d;
  b = a0 + t1 * d;
  return true;
}

// Geometry for the report's 3D and image views (docs/report.md): base frame, metres, radians.
nlohmann::json vec3Json(const Vector3d& v) { return {v.x(), v.y(), v.z()}; }
nlohmann::json i4rGeometryJson(const I4rTask& task, const JointVector4& q_start, const JointVector4& q_goal) {
  const I4rModel& m = task.robot;
  nlohmann::json g = {{"frame", "base b (z up), metres, radians"},
                      {"l_m", m.l}, {"L_m", m.L}, {"H_m", m.H}, {"R_m", m.R}, {"K_m_per_rad", m.K},
                      {"gamma_m", m.gamma}, {"joint_range_rad", {m.q_min, m.q_max}}};
  for (const I4rLeg& leg : m.legs)
    g["legs"].push_back({{"P_m", vec3Json(leg.P)}, {"z_p", vec3Json(leg.z_p)}, {"x0", vec3Json(leg.e1)},
                         {"EB_m", vec3Json(leg.EB)}, {"eps", leg.eps}});
  const CameraIntrinsics& k = task.camera;
  g["camera"] = {{"fx_px", k.fx}, {"fy_px", k.fy}, {"u0_px", k.u0}, {"v0_px", k.v0},
                 {"width_px", k.width}, {"height_px", k.height}};
  const Matrix3d R = task.cMb.linear();
  g["cMb"] = {{"R", {vec3Json(R.row(0)), vec3Json(R.row(1)), vec3Json(R.row(2))}},
              {"t_m", vec3Json(task.cMb.translation())}};
  g["start"] = {{"E_m", vec3Json(task.start.E)}, {"theta_rad", task.start.theta},
                {"q_rad", {q_start(0), q_start(1), q_start(2), q_start(3)}}};
  g["goal"] = {{"E_m", vec3Json(task.goal.E)}, {"theta_rad", task.goal.theta},
               {"q_rad", {q_goal(0), q_goal(1), q_goal(2), q_goal(3)}}};
  // Reference values at the start, to check a re-implementation of rod() and the projection.
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 2; ++j) {
      const Rod r = rod(m, i, j, q_start(i), task.start);
      const RodImage img = imageRod(m, k, task.cMb, i, j, q_start(i), task.start);
      g["start_rods"].push_back({{"leg", i + 1}, {"rod", j + 1}, {"A_m", vec3Json(r.A)}, {"B_m", vec3Json(r.B)},
                                 {"a_px", {img.a_px.x(), img.a_px.y()}}, {"b_px", {img.b_px.x(), img.b_px.y()}}});
    }
  return g;
}

std::string edgeName(int idx) {
  const int leg = idx / 4, rodj = (idx / 2) % 2, e = idx % 2;
  return "edge " + std::to_string(e + 1) + " of rod " + std::to_string(rodj + 1) + " of leg " +
         std::to_string(leg + 1);
}
}  // namespace

RodImage imageRod(const I4rModel& robot, const CameraIntrinsics& camera, const Pose& cMb, int leg,
                  int rodj, double q, const I4rPose& pose) {
  RodImage img;
  const Rod r = rod(robot, leg, rodj, q, pose);
  Vector3d A = cMb * r.A, B = cMb * r.B;
  const Vector3d u = (B - A).normalized();
  img.exists = cylinderEdges(B, u, robot.R, img.n[0], img.n[1]);
  if (!img.exists) return img;
  const Matrix3d K = camera.K();
  for (int k = 0; k < 2; ++k) img.p[k] = pixelLine(K, img.n[k]);
  // Visible part of the projected axis: clip in front of the camera, project, clip to the image.
  constexpr double z_near = 1e-3;
  if (A.z() < z_near && B.z() < z_near) return img;
  if (A.z() < z_near) A = A + (B - A) * ((z_near - A.z()) / (B.z() - A.z()));
  if (B.z() < z_near) B = B + (A - B) * ((z_near - B.z()) / (A.z() - B.z()));
  Vector2d a = camera.toPixel(A.head<2>() / A.z()), b = camera.toPixel(B.head<2>() / B.z());
  const double full = (b - a).norm();
  if (clipToImage(a, b, camera.width, camera.height)) {
    img.a_px = a;
    img.b_px = b;
    img.visible_px = (b - a).norm();
    img.visible_fraction = full > 0.0 ? img.visible_px / full : 0.0;
  }
  return img;
}

Vector3d perturbEdgeNormal(const Vector3d& n, double max_rad, std::mt19937_64& rng) {
  if (max_rad <= 0.0) return n;
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, max_rad);
  Vector3d axis(g(rng), g(rng), g(rng));
  const double an = axis.norm();
  axis = an > 0.0 ? Vector3d(axis / an) : Vector3d::UnitX();
  return rotateUnit(n, axis * angle(rng));
}

LegEdgeModel I4rCalibrationError::apply(const I4rModel& robot, const CameraIntrinsics& camera,
                                        const Pose& cMb) const {
  LegEdgeModel m;
  m.kinematics = robot;
  m.kinematics.l += l;
  m.kinematics.L += L;
  m.kinematics.H += H;
  m.kinematics.R += R;
  m.kinematics.K += K;
  m.kinematics.gamma += gamma;
  for (int i = 0; i < 4; ++i) {
    I4rLeg& leg = m.kinematics.legs[i];
    leg.P += motor_points[i];
    if (!motor_axis_rotation[i / 2].isZero(0.0)) {
      const Matrix3d Rp = expSO3(motor_axis_rotation[i / 2]);
      leg.z_p = Rp * leg.z_p;
      leg.e1 = Rp * leg.e1;
    }
  }
  // Keep eq 24's rigid-plate relation consistent with the perturbed gamma.
  for (int i : {0, 2}) {
    const Vector3d mid = 0.5 * (m.kinematics.legs[i].EB + m.kinematics.legs[i + 1].EB);
    m.kinematics.legs[i].EB = mid + 0.5 * m.kinematics.gamma * Vector3d::UnitX();
    m.kinematics.legs[i + 1].EB = mid - 0.5 * m.kinematics.gamma * Vector3d::UnitX();
  }
  m.camera = camera;
  m.camera.fx += fx;
  m.camera.fy += fy;
  m.camera.u0 += u0;
  m.camera.v0 += v0;
  m.cMb = cMb * camera_pose;
  return m;
}

std::string I4rTask::validate() const {
  if (std::string why = robot.validate(); !why.empty()) return "robot." + why;
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (!cMb.matrix().allFinite()) return "camera_pose: must be finite";
  if (std::string why = calibration_error.apply(robot, camera, cMb).validate(); !why.empty())
    return "calibration_error: the controller's model is invalid: " + why;
  if (std::string why = controller.validate(); !why.empty()) return "controller." + why;
  if (!(joint_rate_hz > 0.0) || !std::isfinite(joint_rate_hz)) return "simulation.joint_rate_hz: must be > 0";
  if (!(camera_rate_hz > 0.0) || camera_rate_hz > joint_rate_hz)
    return "simulation.camera_rate_hz: must be > 0 and at most joint_rate_hz";
  if (!(edge_noise_max_rad >= 0.0) || !std::isfinite(edge_noise_max_rad))
    return "simulation.edge_noise_deg: must be >= 0";
  if (!(max_joint_speed >= 0.0) || !std::isfinite(max_joint_speed))
    return "controller.max_joint_speed_deg_s: must be >= 0";
  if (!(stop.feature_error > 0.0)) return "stop.feature_error: must be > 0";
  if (!(stop.max_time_s > 0.0)) return "stop.max_time_s: must be > 0";
  if (!(tail_s > 0.0)) return "report.tail_s: must be > 0";
  if (vision == VisionMode::Images) {
    if (edge_noise_max_rad > 0.0)
      return "simulation.edge_noise_deg: the rotation noise model is for vision: geometric; with "
             "vision: images the noise comes from the image (rendering.noise_std_grey)";
    if (std::string why = render.validate(); !why.empty()) return "rendering." + why;
    if (std::string why = extraction.validate(); !why.empty()) return "extraction." + why;
  }
  for (const auto* which : {&start, &goal}) {
    const std::string field = which == &start ? "start" : "goal";
    if (!which->E.allFinite() || !std::isfinite(which->theta)) return field + ": must be finite";
    JointVector4 q;
    const IkStatus ik = inverseKinematics(robot, *which, q);
    if (ik == IkStatus::OutOfReach) return field + ": the pose is out of reach (a forearm cannot close)";
    if (ik == IkStatus::JointLimit) {
      for (int i = 0; i < 4; ++i)
        if (q(i) < robot.q_min || q(i) > robot.q_max)
          return field + ": joint " + std::to_string(i + 1) + " would be at " +
                 std::to_string(q(i) * kDeg) + " deg, outside the joint range";
    }
    const int rods = controller.rods == RodsUsed::Both ? 2 : 1;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < rods; ++j) {
        const RodImage img = imageRod(robot, camera, cMb, i, j, q(i), *which);
        const std::string rodname = "rod " + std::to_string(j + 1) + " of leg " + std::to_string(i + 1);
        if (!img.exists) return field + ": the camera is inside " + rodname + " (no edges)";
        if (img.visible_px < min_visible_px)
          return field + ": " + rodname + " is not visible (" + std::to_string(img.visible_px) +
                 " px of it in the image, at least simulation.min_visible_px = " +
                 std::to_string(min_visible_px) + " needed)";
      }
  }
  return {};
}

RunResult runI4r(const I4rTask& task, const RunControl& control) {
  if (const std::string why = task.validate(); !why.empty()) throw InvalidArgument(why);
  const LegEdgeModel model = task.calibration_error.apply(task.robot, task.camera, task.cMb);
  LegEdgeIbvs ctl(model, task.controller);
  const int rods = task.controller.rods == RodsUsed::Both ? 2 : 1;
  const int n_edges = task.controller.edgesUsed();

  std::mt19937_64 rng(task.seed);
  auto measure = [&](const JointVector4& q, const I4rPose& pose, double noise, LegEdgeMeasurement& m,
                     std::array<RodImage, 8>& imgs) {
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 2; ++j) {
        RodImage& img = imgs[2 * i + j];
        img = imageRod(task.robot, task.camera, task.cMb, i, j, q(i), pose);
        for (int e = 0; e < 2; ++e) {
          const int idx = LegEdgeMeasurement::index(i, j, e);
          m.valid[idx] = img.exists && img.visible_px >= task.min_visible_px;
          if (!img.exists) continue;
          const Vector3d n = j < rods ? perturbEdgeNormal(img.n[e], noise, rng) : img.n[e];
          m.pixel_lines[idx] = pixelLine(task.camera.K(), n);
        }
      }
  };

  JointVector4 q_goal, q;
  inverseKinematics(task.robot, task.goal, q_goal);
  inverseKinematics(task.robot, task.start, q);
  std::array<RodImage, 8> imgs;
  LegEdgeMeasurement desired, meas;
  const bool images = task.vision == VisionMode::Images;
  std::optional<I4rImageMeasurer> camera;
  if (images) {
    // The desired edges are extracted from an image of the robot at the goal (teach by showing).
    I4rImageMeasurer teach(task, model);
    teach.measure(q_goal, task.goal, desired, &task.goal);
    for (int k = 0; k < n_edges; ++k)
      if (!desired.valid[ctl.usedEdge(k)])
        throw InvalidArgument("goal: " + edgeName(ctl.usedEdge(k)) + " could not be found in the goal image");
    if (control.frames) control.frames->frame(-1, 0.0, teach.image(), teach.overlay());
    camera.emplace(task, model);
  } else {
    measure(q_goal, task.goal, 0.0, desired, imgs);
  }
  ctl.setDesired(desired);

  std::vector<std::string> cols = {"time_s", "iteration"};
  for (int k = 0; k < n_edges; ++k) {
    const int idx = ctl.usedEdge(k);
    cols.push_back("eTe_leg" + std::to_string(idx / 4 + 1) + "_rod" + std::to_string((idx / 2) % 2 + 1) +
                   "_edge" + std::to_string(idx % 2 + 1));
  }
  for (const char* c : {"feature_error", "ex_mm", "ey_mm", "ez_mm", "etheta_deg", "E_x_m", "E_y_m",
                        "E_z_m", "theta_rad", "q1_rad", "q2_rad", "q3_rad", "q4_rad", "qd1_rad_s",
                        "qd2_rad_s", "qd3_rad_s", "qd4_rad_s", "Vx_m_s", "Vy_m_s", "Vz_m_s", "wz_rad_s",
                        "condition", "u_error_deg", "B_error_mm", "min_visible_fraction", "edges_lost",
                        "extraction_error_deg_max"})
    cols.emplace_back(c);
  TrajectoryLog log(cols);
  const double dt = 1.0 / task.joint_rate_hz;
  const long steps_per_frame = std::max(1L, std::lround(task.joint_rate_hz / task.camera_rate_hz));
  const double frame_dt = steps_per_frame * dt;
  const long max_frames = static_cast<long>(std::ceil(task.stop.max_time_s / frame_dt));
  log.reserve(static_cast<std::size_t>(max_frames + 2));

  I4rPose pose = task.start;
  Vector4d V = Vector4d::Zero();
  JointVector4 q_dot = JointVector4::Zero();
  RunStatus status = RunStatus::MaxIterations;
  std::string_view step_text = "ok";
  double below_since = -1.0, first_converged = -1.0;
  bool converged_now = false;
  double error_norm = std::nan(""), cond_max = 0.0, u_err_max = 0.0, B_err_max = 0.0;
  double extraction_max = 0.0;
  long frame = 0;
  struct TailSample {
    double t, ex, ey, ez, eth;
  };
  std::vector<TailSample> samples;
  samples.reserve(static_cast<std::size_t>(max_frames + 2));
  const Matrix3d cRb = task.cMb.linear();

  for (;; ++frame) {
    const double t = frame * frame_dt;
    double extraction_err = std::nan(""), edges_lost = std::nan("");
    if (images) {
      camera->measure(q, pose, meas, frame == 0 ? &task.start : nullptr);
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 2; ++j)
          imgs[2 * i + j] = imageRod(task.robot, task.camera, task.cMb, i, j, q(i), pose);
      edges_lost = camera->lostEdges();
      extraction_err = 0.0;
      for (int k = 0; k < n_edges; ++k)
        if (std::isfinite(camera->normalError(ctl.usedEdge(k))))
          extraction_err = std::max(extraction_err, camera->normalError(ctl.usedEdge(k)) * kDeg);
      extraction_max = std::max(extraction_max, extraction_err);
      if (control.frames) control.frames->frame(frame, t, camera->image(), camera->overlay());
    } else {
      measure(q, pose, task.edge_noise_max_rad, meas, imgs);
    }
    using Fault = FaultInjection::Kind;  // test hook (run_control.hpp)
    if (control.injects(Fault::NanMeasurement, frame)) meas.pixel_lines[ctl.usedEdge(0)](0) = std::nan("");
    if (control.injects(Fault::LostFeature, frame)) meas.valid[ctl.usedEdge(0)] = false;
    StepStatus st = ctl.computeControl(meas, V, q_dot);
    const bool law_ok = st == StepStatus::Ok;  // the error and its diagnostics are valid
    if (law_ok && task.max_joint_speed > 0.0) {
      const double m = q_dot.cwiseAbs().maxCoeff();
      if (m > task.max_joint_speed) {
        if (task.speed_limit == SpeedLimitAction::Stop) {
          st = StepStatus::JointSpeedLimit;  // refused: a zero command below
        } else {
          const double s = task.max_joint_speed / m;
          q_dot *= s;
          V *= s;
        }
      }
    }
    if (st == StepStatus::Ok && control.injects(Fault::NanCommand, frame)) q_dot(0) = std::nan("");
    if (st == StepStatus::Ok && !(q_dot.allFinite() && V.allFinite())) st = StepStatus::NotFinite;  // never sent
    error_norm = law_ok ? ctl.error().norm() : std::nan("");
    // Convergence: |e| below the tolerance, held for hold_s.
    if (st == StepStatus::Ok && error_norm < task.stop.feature_error) {
      if (below_since < 0.0) below_since = t;
    } else {
      below_since = -1.0;
    }
    converged_now = below_since >= 0.0 && t - below_since >= task.stop.hold_s - 1e-12;
    if (converged_now && first_converged < 0.0) first_converged = t;

    std::optional<RunStatus> stop;
    if (st != StepStatus::Ok) stop = runStatusFor(st);
    else if (converged_now && !task.stop.run_full_time) stop = RunStatus::Converged;
    else if (t >= task.stop.max_time_s - 1e-12)
      stop = (task.stop.run_full_time && converged_now) ? RunStatus::Converged : RunStatus::MaxIterations;
    else if (control.interrupted()) stop = RunStatus::Interrupted;
    if (stop) {
      V.setZero();
      q_dot.setZero();
    }
    step_text = toString(st);

    // Diagnostics against the truth (never given to the controller).
    double u_err = std::nan(""), B_err = std::nan(""), min_vis = 1.0;
    if (law_ok) {
      cond_max = std::max(cond_max, ctl.inverseReport().condition);
      u_err = 0.0;
      B_err = 0.0;
      for (int i = 0; i < 4; ++i) {
        const Rod r = rod(task.robot, i, 0, q(i), pose);
        const Vector3d u_true = cRb * (r.B - r.A).normalized();
        const Vector3d B_true = task.cMb * r.B;
        u_err = std::max(u_err, std::atan2(u_true.cross(ctl.reconstruction().u[i]).norm(),
                                           u_true.dot(ctl.reconstruction().u[i])) * kDeg);
        B_err = std::max(B_err, (B_true - ctl.reconstruction().B1[i]).norm() * 1e3);
      }
      u_err_max = std::max(u_err_max, u_err);
      B_err_max = std::max(B_err_max, B_err);
    }
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < rods; ++j) min_vis = std::min(min_vis, imgs[2 * i + j].visible_fraction);

    const Vector3d dE = (pose.E - task.goal.E) * 1e3;
    const double dth = (pose.theta - task.goal.theta) * kDeg;
    samples.push_back({t, dE.x(), dE.y(), dE.z(), dth});
    double* row = log.addRow(step_text);
    std::size_t c = 0;
    row[c++] = t;
    row[c++] = static_cast<double>(frame);
    for (int k = 0; k < n_edges; ++k) row[c++] = law_ok ? ctl.edgeError(k) : std::nan("");
    row[c++] = error_norm;
    row[c++] = dE.x(), row[c++] = dE.y(), row[c++] = dE.z(), row[c++] = dth;
    row[c++] = pose.E.x(), row[c++] = pose.E.y(), row[c++] = pose.E.z(), row[c++] = pose.theta;
    for (int i = 0; i < 4; ++i) row[c++] = q(i);
    for (int i = 0; i < 4; ++i) row[c++] = q_dot(i);
    for (int i = 0; i < 4; ++i) row[c++] = V(i);
    row[c++] = law_ok ? ctl.inverseReport().condition : std::nan("");
    row[c++] = u_err;
    row[c++] = B_err;
    row[c++] = min_vis;
    row[c++] = edges_lost;
    row[c++] = extraction_err;
    if (stop) {
      status = *stop;
      break;
    }

    // Joint loop at the joint rate with the command held over the camera period. A step that
    // would leave the joint range, or whose forward kinematics fails, is refused: the robot
    // stays where it is (inside the range) and the run ends with a zero command.
    bool joint_fault = false;
    long sub = 0;
    for (; sub < steps_per_frame; ++sub) {
      const JointVector4 q_next = q + q_dot * dt;
      if ((q_next.array() < task.robot.q_min).any() || (q_next.array() > task.robot.q_max).any()) {
        joint_fault = true;
        status = RunStatus::JointLimit;
        step_text = toString(StepStatus::JointLimit);
        break;
      }
      const FkResult fk = forwardKinematics(task.robot, q_next, pose);
      if (!fk.converged || !fk.pose.E.allFinite() || !std::isfinite(fk.pose.theta)) {
        joint_fault = true;
        status = RunStatus::Failed;
        step_text = toString(StepStatus::KinematicsFailed);
        break;
      }
      q = q_next;
      pose = fk.pose;
    }
    if (joint_fault) {
      // The final row: the state where the robot stopped, a zero command, nothing measured.
      q_dot.setZero();
      V.setZero();
      double* r2 = log.addRow(step_text);
      for (std::size_t k = 0; k < cols.size(); ++k) r2[k] = std::nan("");
      r2[0] = t + static_cast<double>(sub) * dt;
      r2[1] = static_cast<double>(frame + 1);
      const Vector3d dE2 = (pose.E - task.goal.E) * 1e3;
      std::size_t c2 = log.columnIndex("ex_mm");
      r2[c2++] = dE2.x(), r2[c2++] = dE2.y(), r2[c2++] = dE2.z(), r2[c2++] = (pose.theta - task.goal.theta) * kDeg;
      r2[c2++] = pose.E.x(), r2[c2++] = pose.E.y(), r2[c2++] = pose.E.z(), r2[c2++] = pose.theta;
      for (int i = 0; i < 4; ++i) r2[c2++] = q(i);
      for (int i = 0; i < 4; ++i) r2[c2++] = 0.0;  // qd
      for (int i = 0; i < 4; ++i) r2[c2++] = 0.0;  // V
      break;
    }
  }

  // Tail amplitudes (Table II): largest |error| over the last tail_s seconds.
  const double t_end = samples.empty() ? 0.0 : samples.back().t;
  double ax = 0, ay = 0, az = 0, ath = 0;
  for (const auto& sm : samples)
    if (sm.t >= t_end - task.tail_s - 1e-12) {
      ax = std::max(ax, std::abs(sm.ex));
      ay = std::max(ay, std::abs(sm.ey));
      az = std::max(az, std::abs(sm.ez));
      ath = std::max(ath, std::abs(sm.eth));
    }

  RunResult res{nlohmann::json::object(), std::move(log)};
  auto& s = res.summary;
  s["scenario"] = task.name;
  s["kind"] = "i4r";
  s["vservo_version"] = std::string(kVersion);
  s["status"] = std::string(toString(status));
  s["converged"] = status == RunStatus::Converged;
  s["last_step_status"] = std::string(step_text);
  s["iterations"] = frame;
  s["sim_time_s"] = frame * frame_dt;
  s["camera_rate_hz"] = 1.0 / frame_dt;
  s["joint_rate_hz"] = task.joint_rate_hz;
  s["error_frame"] = task.controller.error_frame == EdgeErrorFrame::Pixel ? "pixel" : "camera";
  s["rods_per_leg"] = rods;
  s["edge_noise_max_deg"] = task.edge_noise_max_rad * kDeg;
  s["vision"] = images ? "images" : "geometric";
  if (images) {
    s["max_extraction_error_deg"] = extraction_max;
    s["edge_reinitialisations"] = camera->reinitialisations();
  }
  s["final_feature_error"] = error_norm;
  s["first_converged_s"] = first_converged >= 0.0 ? nlohmann::json(first_converged) : nlohmann::json();
  const Vector3d dE = pose.E - task.goal.E;
  s["final_position_error_m"] = dE.norm();
  s["final_position_error_mm"] = {dE.x() * 1e3, dE.y() * 1e3, dE.z() * 1e3};
  s["final_rotation_error_deg"] = std::abs(pose.theta - task.goal.theta) * kDeg;
  s["tail"] = {{"start_s", std::max(0.0, t_end - task.tail_s)},
               {"end_s", t_end},
               {"tx_mm", ax},
               {"ty_mm", ay},
               {"tz_mm", az},
               {"theta_deg", ath}};
  s["max_condition"] = cond_max;
  s["max_u_reconstruction_error_deg"] = u_err_max;
  s["max_B_reconstruction_error_mm"] = B_err_max;
  s["seed"] = task.seed;
  JointVector4 q_start;
  inverseKinematics(task.robot, task.start, q_start);
  s["geometry"] = i4rGeometryJson(task, q_start, q_goal);
  return res;
}

}  // namespace vservo
