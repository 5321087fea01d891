#include "vservo/io/results.hpp"

#include <cmath>
#include <cstdio>

#include "vservo/core/units.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/version.hpp"
#include "../experiments/overloaded.hpp"

namespace vservo {

namespace {
using detail::Overloaded;

/// A number, or null for NaN (JSON has no NaN).
nlohmann::json jsonOrNull(double v) { return std::isnan(v) ? nlohmann::json() : nlohmann::json(v); }

nlohmann::json vec(const Eigen::Ref<const Eigen::VectorXd>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

/// A 2x4 matrix of pixels as [[u, v], ...].
nlohmann::json pixelsJson(const Eigen::Matrix<double, 2, 4>& uv) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) a.push_back({uv(0, i), uv(1, i)});
  return a;
}

nlohmann::json poseJson(const Pose& M) {
  nlohmann::json R = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) R.push_back({M.linear()(r, 0), M.linear()(r, 1), M.linear()(r, 2)});
  return {{"R", R}, {"t_m", {M.translation().x(), M.translation().y(), M.translation().z()}}};
}

nlohmann::json cameraJson(const CameraIntrinsics& c) {
  return {{"fx_px", c.fx}, {"fy_px", c.fy}, {"u0_px", c.u0}, {"v0_px", c.v0}, {"width_px", c.width},
          {"height_px", c.height}};
}

void common(nlohmann::json& s, const RunSummary& r) {
  s["scenario"] = r.scenario;
  s["kind"] = r.kind;
  s["vservo_version"] = std::string(kVersion);
  s["status"] = std::string(toString(r.status));
  s["converged"] = r.converged();
  s["last_step_status"] = std::string(toString(r.last_step));
  s["iterations"] = r.iterations;
  s["sim_time_s"] = r.sim_time_s;
  s["seed"] = r.seed;
  s["max_condition"] = r.max_condition;
  s["final_feature_error"] = jsonOrNull(r.final_feature_error);
  s["final_position_error_m"] = jsonOrNull(r.final_position_error_m);
  s["final_rotation_error_deg"] = jsonOrNull(r.final_rotation_error_deg);
  // Every summary says in words what ended the run: the run's own message (the bound, the
  // solver, the loop's watchdog) or, when it has none, the line `vservo run` prints.
  s["message"] = r.message.empty() ? describeRun(r) : r.message;
}

// ------------------------------------------------------------------ ibvs

nlohmann::json ibvsJson(const PointIbvsTask& task, const RunSummary& r) {
  nlohmann::json s;
  common(s, r);
  const IbvsRunDetails& d = *r.ibvs;
  s["dt_s"] = d.dt_s;
  s["points"] = d.points;
  s["initial_feature_error"] = jsonOrNull(r.initial_feature_error);
  s["final_feature_error_px_max"] = jsonOrNull(d.final_feature_error_px_max);
  // The other laws of the free camera (controller.type; docs/tasks.md): which one, and |e| of its
  // own error (the summary's feature errors are those of the points for every law).
  if (d.controller != "ibvs") {
    s["controller"] = d.controller;
    s["law_error"] = jsonOrNull(d.law_error);
    if (task.law == FreeCameraLaw::Pbvs) s["pbvs_error"] = std::string(toString(task.pbvs.error));
    if (task.law == FreeCameraLaw::TwoHalfD)
      s["rotation"] = std::string(toString(task.two_half_d_source));
  }
  // Geometry for the report's 3D and image views (docs/report.md): object frame, metres.
  nlohmann::json g = {{"frame", "object o, metres"}};
  for (Eigen::Index i = 0; i < task.oP.cols(); ++i) {
    g["points_m"].push_back({task.oP(0, i), task.oP(1, i), task.oP(2, i)});
    const Projection p = project(task.camera, task.cdMo * Vector3d(task.oP.col(i)));
    const Vector2d uv_star = task.camera.imagePixel(p.xy);
    g["desired_px"].push_back({uv_star.x(), uv_star.y()});
  }
  g["camera"] = cameraJson(task.camera);
  g["oMc_start"] = poseJson(task.cMo.inverse());
  g["oMc_desired"] = poseJson(task.cdMo.inverse());
  s["geometry"] = g;
  return s;
}

// ------------------------------------------------------------------ i4r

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


nlohmann::json i4rJson(const I4rTask& task, const RunSummary& r) {
  nlohmann::json s;
  common(s, r);
  const I4rRunDetails& d = *r.i4r;
  s["camera_rate_hz"] = d.camera_rate_hz;
  s["joint_rate_hz"] = d.joint_rate_hz;
  s["error_frame"] = d.error_frame;
  s["rods_per_leg"] = d.rods_per_leg;
  s["edge_noise_max_deg"] = d.edge_noise_max_deg;
  s["vision"] = d.images ? "images" : "geometric";
  if (d.images) {
    s["max_extraction_error_deg"] = jsonOrNull(d.max_extraction_error_deg);
    s["edge_reinitialisations"] = d.edge_reinitialisations;
  }
  s["first_converged_s"] = jsonOrNull(d.first_converged_s);
  s["final_position_error_mm"] = {d.final_position_error_mm.x(), d.final_position_error_mm.y(),
                                  d.final_position_error_mm.z()};
  s["tail"] = {{"start_s", d.tail.start_s}, {"end_s", d.tail.end_s},   {"tx_mm", d.tail.tx_mm},
               {"ty_mm", d.tail.ty_mm},     {"tz_mm", d.tail.tz_mm}, {"theta_deg", d.tail.theta_deg}};
  s["max_u_reconstruction_error_deg"] = d.max_u_reconstruction_error_deg;
  s["max_B_reconstruction_error_mm"] = d.max_B_reconstruction_error_mm;
  JointVector4 q_start, q_goal;
  inverseKinematics(task.robot, task.start, q_start);
  inverseKinematics(task.robot, task.goal, q_goal);
  s["geometry"] = i4rGeometryJson(task, q_start, q_goal);
  return s;
}

// ------------------------------------------------------------------ hexapod

nlohmann::json hexapodJson(const HexapodTask& task, const RunSummary& r) {
  nlohmann::json s;
  common(s, r);
  const HexapodRunDetails& d = *r.hexapod;
  s["camera_rate_hz"] = d.camera_rate_hz;
  s["joint_rate_hz"] = d.joint_rate_hz;
  s["controller"] = d.controller;
  nlohmann::json legs = nlohmann::json::array();
  for (int i = 0; i < 6; ++i)
    if (d.legs[static_cast<std::size_t>(i)]) legs.push_back(i + 1);
  s["legs_observed"] = legs;
  s["edges_per_leg"] = d.edges_per_leg;
  s["edge_noise_max_deg"] = d.edge_noise_max_deg;
  s["first_converged_s"] = jsonOrNull(d.first_converged_s);
  s["final_position_error_mm"] = vec(d.final_position_error_mm);
  s["tail"] = {{"start_s", d.tail.start_s}, {"end_s", d.tail.end_s},   {"tx_mm", d.tail.tx_mm},
               {"ty_mm", d.tail.ty_mm},     {"tz_mm", d.tail.tz_mm}, {"rotation_deg", d.tail.theta_deg}};
  s["hidden_robot"] = {{"min_sigma", jsonOrNull(d.min_sigma)},
                       {"min_sigma_threshold", task.controller.min_sigma},
                       {"final_sigma", jsonOrNull(d.final_sigma)},
                       {"max_condition", jsonOrNull(d.max_condition)},
                       {"final_leg_length_consistency_mm", jsonOrNull(d.final_leg_length_consistency_mm)},
                       {"final_leg_length_error_mm", jsonOrNull(d.final_leg_length_error_mm)},
                       {"wrong_pose_detected", d.wrong_pose_detected}};
  s["max_u_reconstruction_error_deg"] = d.max_u_reconstruction_error_deg;
  s["speed_limited_fraction"] = d.speed_limited_fraction;
  if (d.base_calibration_poses > 0)
    s["base_calibration"] = {{"poses", d.base_calibration_poses},
                             {"max_error_mm", jsonOrNull(d.base_calibration_max_error_mm)},
                             {"max_rms_mm", jsonOrNull(d.base_calibration_rms_mm)}};
  s["vision"] = d.images ? "images" : "geometric";
  if (d.images) {
    s["max_extraction_error_deg"] = jsonOrNull(d.max_extraction_error_deg);
    s["edge_reinitialisations"] = d.edge_reinitialisations;
  }
  s["q_start_m"] = vec(d.q_start_m);
  s["q_final_m"] = vec(d.q_final_m);
  s["q_goal_m"] = vec(d.q_goal_m);
  // Geometry for a viewer: base frame b, metres.
  nlohmann::json g = {{"frame", "base b (z up), metres, radians"}};
  for (std::size_t i = 0; i < 6; ++i) {
    g["base_points_m"].push_back(vec(task.robot.base_points[i]));
    g["platform_points_m"].push_back(vec(task.robot.platform_points[i]));
  }
  g["leg_radius_m"] = task.robot.leg_radius;
  g["stroke_m"] = {task.robot.q_min, task.robot.q_max};
  g["camera"] = cameraJson(task.camera);
  g["cMb"] = poseJson(task.cMb);
  g["bMp_start"] = poseJson(task.start);
  g["bMp_goal"] = poseJson(task.goal);
  s["geometry"] = g;
  return s;
}

// ------------------------------------------------------------------ arm kinds

nlohmann::json armGeometryJson(const ArmSetup& setup) {
  // Everything a viewer needs to draw the arm, the camera, the target and the workspace
  // (docs/report.md), base frame b, SI units.
  const SerialArm arm(setup.arm);
  nlohmann::json g;
  g["frame"] = "base b, metres, radians";
  nlohmann::json dh = nlohmann::json::array();
  for (const DhJoint& j : setup.arm.joints)
    dh.push_back({{"theta_offset_rad", j.theta_offset}, {"d_m", j.d}, {"a_m", j.a}, {"alpha_rad", j.alpha},
                  {"q_min_rad", j.q_min}, {"q_max_rad", j.q_max}, {"qdot_max_rad_s", j.qdot_max}});
  g["dh"] = dh;  // empty for a general chain (a URDF arm): see "arm_source"
  if (!setup.arm.source.empty()) g["arm_source"] = setup.arm.source;
  g["eMc"] = poseJson(setup.eMc);
  g["camera"] = cameraJson(setup.camera);
  const Points3x4 bP = setup.target.pointsInBase();
  nlohmann::json pts = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) pts.push_back({bP(0, i), bP(1, i), bP(2, i)});
  g["target_points_m"] = pts;
  g["target_side_m"] = setup.target.side_m;
  g["bMo"] = poseJson(setup.target.bMo);
  g["bMc_start"] = poseJson(setup.bMc0());
  g["bMc_desired"] = poseJson(setup.bMcd());
  const WorkspaceBounds& w = setup.workspace;
  g["workspace"] = {{"centre_m", {w.centre.x(), w.centre.y(), w.centre.z()}}, {"radius_max_m", w.radius_max},
                    {"elevation_min_rad", w.elevation_min}, {"elevation_max_rad", w.elevation_max},
                    {"azimuth_min_rad", w.azimuth_min}, {"azimuth_max_rad", w.azimuth_max}};
  nlohmann::json origins = nlohmann::json::array();
  origins.push_back({0.0, 0.0, 0.0});
  if (!arm.isDh()) {  // a chain's frame 0 is its first joint's frame, not the base
    const Vector3d o = arm.linkPose(setup.q0, 0).translation();
    origins.push_back({o.x(), o.y(), o.z()});
  }
  for (int k = 1; k <= arm.dof(); ++k) {
    const Vector3d o = arm.linkPose(setup.q0, k).translation();
    origins.push_back({o.x(), o.y(), o.z()});
  }
  nlohmann::json q0 = nlohmann::json::array();
  for (int k = 0; k < arm.dof(); ++k) q0.push_back(setup.q0(k));
  g["start_check"] = {{"q_rad", q0}, {"link_origins_m", origins}};
  return g;
}

void armJson(nlohmann::json& s, const ArmSetup& setup, const RunSummary& r) {
  const ArmRunDetails& d = *r.arm;
  s["geometry"] = armGeometryJson(setup);
  s["dt_s"] = d.dt_s;
  s["joint_rate_hz"] = d.joint_rate_hz;
  s["camera_fps"] = d.camera_fps;
  s["speed_limit"] = d.speed_limit;
  s["pixel_noise_px"] = d.pixel_noise_px;
  s["intrinsics_error_px"] = {{"fx", d.intrinsics_error_px[0]}, {"fy", d.intrinsics_error_px[1]},
                              {"u0", d.intrinsics_error_px[2]}, {"v0", d.intrinsics_error_px[3]}};
  s["points"] = 4;
  s["initial_feature_error"] = jsonOrNull(r.initial_feature_error);
  s["final_feature_error_px_max"] = jsonOrNull(d.final_feature_error_px_max);
  s["final_pixel_error_px"] = {jsonOrNull(d.final_pixel_error_px(0)), jsonOrNull(d.final_pixel_error_px(1)),
                               jsonOrNull(d.final_pixel_error_px(2)), jsonOrNull(d.final_pixel_error_px(3))};
  s["initial_pixels"] = pixelsJson(d.initial_pixels);
  s["desired_pixels"] = pixelsJson(d.desired_pixels);
  s["final_pixels"] = pixelsJson(d.final_pixels);
  s["final_in_view"] = d.final_in_view;
  if (d.scenario_initial_pixels || d.scenario_desired_pixels) {
    nlohmann::json j;
    if (d.scenario_initial_pixels) {
      j["initial_pixels"] = pixelsJson(*d.scenario_initial_pixels);
      j["initial_pnp_rms_px"] = d.scenario_initial_pnp_rms_px;
    }
    if (d.scenario_desired_pixels) {
      j["desired_pixels"] = pixelsJson(*d.scenario_desired_pixels);
      j["desired_pnp_rms_px"] = d.scenario_desired_pnp_rms_px;
    }
    s["scenario_pixels"] = j;
  }
  s["q_initial_deg"] = vec(d.q_initial_deg);
  s["q_final_deg"] = vec(d.q_final_deg);
  s["desired_ik_status"] = std::string(toString(d.desired_ik_status));
  const ArmJointMargins& mg = d.joint_margins;
  nlohmann::json margins;
  margins["min_over_run_deg"] = vec(mg.min_over_run_deg);
  margins["min_deg"] = mg.min_deg;
  margins["min_joint"] = mg.min_joint;
  margins["initial_deg"] = vec(mg.initial_deg);
  margins["final_deg"] = vec(mg.final_deg);
  if (d.q_desired_deg) s["q_desired_deg"] = vec(*d.q_desired_deg);
  if (mg.desired_deg) margins["desired_deg"] = vec(*mg.desired_deg);
  s["joint_limit_margins"] = margins;
  const ArmCameraStats& c = d.camera;
  nlohmann::json cam;
  cam["max_distance_from_start_m"] = c.max_distance_from_start_m;
  cam["path_length_m"] = c.path_length_m;
  cam["final_distance_from_start_m"] = c.final_distance_from_start_m;
  cam["initial_mean_depth_m"] = jsonOrNull(c.initial_mean_depth_m);
  cam["max_mean_depth_m"] = c.max_mean_depth_m;
  cam["max_retreat_m"] = jsonOrNull(c.max_retreat_m);
  cam["min_depth_m"] = jsonOrNull(c.min_depth_m);
  cam["max_depth_m"] = c.max_depth_m;
  cam["min_workspace_margin"] = c.min_workspace_margin;
  cam["final_position_b_m"] = {c.final_position_b_m.x(), c.final_position_b_m.y(), c.final_position_b_m.z()};
  s["camera"] = cam;
  s["time_out_of_view_s"] = d.time_out_of_view_s;
  if (!std::isnan(d.first_out_of_view_s)) s["first_out_of_view_s"] = d.first_out_of_view_s;
  s["speed_limited_fraction"] = d.speed_limited_fraction;
  s["max_arm_condition"] = d.max_arm_condition;
  s["vision"] = d.images ? "images" : "geometric";
  if (d.images) {
    s["max_corner_extraction_error_px"] = d.max_corner_extraction_error_px;
    s["frames_with_a_lost_corner"] = d.frames_with_a_lost_corner;
  }
}

nlohmann::json depthEstimateJson(const DepthEstimateReport& de) {
  nlohmann::json jd;
  jd["baseline_m"] = de.baseline_m;
  jd["duration_s"] = de.duration_s;
  jd["frames"] = de.frames;
  jd["Z_true_m"] = vec(de.Z_true_m);
  if (de.attempted) {
    jd["status"] = de.ok ? "ok" : "failed";
    jd["Z_estimated_m"] = vec(de.Z_estimated_m);
    jd["mean_Z_m"] = de.mean_Z_m;
    jd["max_abs_error_m"] = de.max_abs_error_m;
  }
  return jd;
}

/// The predictive controller's block (controller.type: predictive; docs/predictive.md).
void predictiveJson(nlohmann::json& s, const ArmIbvsTask& task, const RunSummary& r) {
  const PredictiveRunDetails& p = *r.predictive;
  s["controller"] = "predictive";
  s["min_image_margin_px"] = jsonOrNull(r.arm->min_image_margin_px);
  nlohmann::json j;
  j["depth"] = p.depth;
  if (p.depth_estimate) j["depth_estimate"] = depthEstimateJson(*p.depth_estimate);
  j["control_start_s"] = p.control_start_s;
  j["horizon_s"] = p.horizon_s;
  j["samples"] = p.samples;
  j["blocks"] = p.blocks;
  j["solve_every"] = p.solve_every;
  j["solve_mode"] = p.solve_mode;
  const PredictiveSettings& ps = task.predictive;
  j["max_twist"] = vec(ps.max_twist);
  j["visibility_margin_px"] = ps.visibility_margin_px;
  j["joint_margin_deg"] = ps.joint_margin_rad * kDegPerRad;
  j["joint_speed_fraction"] = ps.joint_speed_fraction;
  nlohmann::json cons = nlohmann::json::object();
  for (int c = 0; c < kPredictiveConstraints; ++c) {
    const std::size_t k = static_cast<std::size_t>(c);
    nlohmann::json jc = {{"mode", p.modes[k]}};
    if (p.modes[k] == "soft") {
      jc["max_slack"] = p.max_slack[k];
      jc["solves_with_slack"] = p.solves_with_slack[k];
      jc["penalty"] = ps.penalty[k];
    }
    cons[std::string(predictiveConstraintName(c))] = jc;
  }
  j["constraints"] = cons;
  j["frames"] = p.frames;
  j["solves"] = p.solves;
  j["solved"] = p.solved;
  j["held"] = p.held;
  j["late"] = p.late;
  j["failed"] = p.failed;
  j["exhausted_cycles"] = p.exhausted_cycles;
  j["max_consecutive_unsolved"] = p.max_consecutive_unsolved;
  j["iterations_mean"] = p.iterations_mean;
  j["iterations_max"] = p.iterations_max;
  // Machine-dependent (wall clock): the shipped-results test ignores keys named wall_time_s.
  j["wall_time_s"] = {{"mean", p.solve_time_mean_s}, {"p50", jsonOrNull(p.solve_time_p50_s)},
                      {"p99", jsonOrNull(p.solve_time_p99_s)}, {"max", p.solve_time_max_s}};
  s["predictive"] = j;
}

nlohmann::json armIbvsJson(const ArmIbvsTask& task, const RunSummary& r) {
  nlohmann::json s;
  common(s, r);
  armJson(s, task.setup, r);
  s["final_twist_norm"] = jsonOrNull(r.arm->final_twist_norm);
  if (r.predictive) predictiveJson(s, task, r);
  // PBVS and 2 1/2 D on the arm (controller.type; docs/tasks.md): which law.
  if (task.type == ArmControllerType::Pbvs) {
    s["controller"] = "pbvs";
    s["pbvs_error"] = std::string(toString(task.pbvs.error));
  }
  if (task.type == ArmControllerType::TwoHalfD) {
    s["controller"] = "2.5d";
    s["rotation"] = std::string(toString(task.two_half_d_source));
  }
  return s;
}

nlohmann::json planningJson(const PlanningArmTask& task, const RunSummary& r) {
  nlohmann::json s;
  common(s, r);
  armJson(s, task.setup, r);
  const ArmRunDetails& a = *r.arm;
  if (a.images) s["tracker_initialisations"] = a.tracker_initialisations;
  const PlanningRunDetails& p = *r.planning;
  const DepthEstimateReport& de = p.depth_estimate;
  nlohmann::json jd;
  jd["baseline_m"] = de.baseline_m;
  jd["duration_s"] = de.duration_s;
  jd["frames"] = de.frames;
  jd["Z_true_m"] = vec(de.Z_true_m);
  if (de.attempted) {
    jd["status"] = de.ok ? "ok" : "failed";
    jd["Z_estimated_m"] = vec(de.Z_estimated_m);
    jd["mean_Z_m"] = de.mean_Z_m;
    jd["max_abs_error_m"] = de.max_abs_error_m;
  }
  s["depth_estimate"] = jd;
  if (p.planning) {
    const PlanningReport& pl = *p.planning;
    nlohmann::json jp;
    jp["status"] = pl.status;
    jp["message"] = pl.message;
    jp["wall_time_s"] = pl.wall_time_s;
    jp["duration_s"] = pl.duration_s;
    jp["predicted_final_pixel_error_px"] = vec(pl.predicted_final_pixel_error_px);
    jp["predicted_max_pixel_error_px"] = pl.predicted_max_pixel_error_px;
    jp["min_constraint_margin"] = pl.min_constraint_margin;
    jp["constraints"] = pl.constraints;
    jp["stages"] = nlohmann::json::array();
    for (const PlanStageReport& st : pl.stages) {
      nlohmann::json js;
      js["name"] = st.name;
      js["solver_status"] = st.solver_status;
      js["solver_converged"] = st.solver_converged;
      js["iterations"] = st.iterations;
      js["objective"] = st.objective;
      js["wall_time_s"] = st.wall_time_s;
      js["objective_evaluations"] = st.objective_evaluations;
      js["trajectory_evaluations"] = st.trajectory_evaluations;
      js["v_m"] = vec(st.v_m);
      js["initial_guess"] = vec(st.initial_guess);
      js["predicted_feature_error"] = vec(st.predicted_feature_error);
      js["predicted_pixel_error_px"] = vec(st.predicted_pixel_error_px);
      js["min_constraint_margin"] = st.min_constraint_margin;
      js["tightest_constraint"] = st.tightest_constraint;
      if (st.start_s) js["start_s"] = *st.start_s;
      if (st.t_f_s) js["t_f_s"] = *st.t_f_s;
      jp["stages"].push_back(js);
    }
    s["planning"] = jp;
  }
  if (p.execution) {
    const ExecutionReport& e = *p.execution;
    s["execution"] = {{"final_pixel_error_px", vec(e.final_pixel_error_px)},
                      {"final_max_pixel_error_px", e.final_max_pixel_error_px},
                      {"final_in_view", e.final_in_view},
                      {"final_position_error_m", e.final_position_error_m},
                      {"time_out_of_view_s", e.time_out_of_view_s}};
  }
  s["aibvs"] = {{"frames", p.aibvs.frames}, {"time_s", p.aibvs.time_s}, {"kp", p.aibvs.kp}, {"kv", p.aibvs.kv},
                {"depth", p.aibvs.depth}};
  s["stage_times"] = {{"depth_estimate_start_s", p.depth_estimate_start_s},
                      {"depth_estimate_end_s", p.depth_estimate_end_s},
                      {"execution_start_s", p.execution_start_s},
                      {"execution_end_s", p.execution_end_s},
                      {"aibvs_start_s", p.aibvs_start_s},
                      {"end_s", p.end_s}};
  s["total_task_time_s"] = p.total_task_time_s;
  return s;
}
}  // namespace

nlohmann::json summaryJson(const Scenario& scenario, const RunResult& result) {
  const RunSummary& r = result.summary;
  return std::visit(Overloaded{[&](const PointIbvsTask& t) { return ibvsJson(t, r); },
                               [&](const I4rTask& t) { return i4rJson(t, r); },
                               [&](const HexapodTask& t) { return hexapodJson(t, r); },
                               [&](const ArmIbvsTask& t) { return armIbvsJson(t, r); },
                               [&](const PlanningArmTask& t) { return planningJson(t, r); }},
                    scenario.task);
}

std::string trajectoryCsv(const TrajectoryLog& log) {
  std::string out;
  const auto& columns = log.columns();
  out.reserve((log.rows() + 1) * (columns.size() * 14 + 16));
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (c) out += ',';
    out += columns[c];
  }
  if (!log.textColumn().empty()) out += "," + log.textColumn();
  out += '\n';
  char buf[40];
  for (std::size_t r = 0; r < log.rows(); ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (c) out += ',';
      const double v = log.at(r, c);
      if (std::isnan(v)) {
        out += "nan";
      } else {
        std::snprintf(buf, sizeof buf, "%.12g", v);
        out += buf;
      }
    }
    if (!log.textColumn().empty()) {
      out += ',';
      out += log.text(r);
    }
    out += '\n';
  }
  return out;
}

}  // namespace vservo
