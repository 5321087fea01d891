#include "arm_run_common.hpp"

#include "vservo/features/six_features.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <numbers>

#include "vservo/core/error.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/version.hpp"

namespace vservo {

namespace {
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

// ------------------------------------------------------------------ ArmSetup

std::string ArmSetup::validate() const {
  std::optional<SerialArm> model;
  try {
    model.emplace(arm);
  } catch (const InvalidArgument& e) {
    return std::string("arm: ") + e.what();
  }
  if (model->dof() != 6) return "arm: 6 joints are needed";
  if (!model->ikSupported()) return "arm: " + model->ikSupportReason();
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (std::string why = target.validate(); !why.empty()) return "target." + why;
  if (!eMc.matrix().allFinite()) return "hand_eye: must be finite";
  if (!cdMo.matrix().allFinite()) return "desired: must be finite";
  if (std::string why = workspace.validate(); !why.empty()) return "workspace." + why;
  if (std::string why = sim.validate(); !why.empty()) return "simulation." + why;
  if (q0.size() != 6 || !q0.allFinite()) return "initial: expected 6 finite joint angles";
  if (!model->withinLimits(q0)) {
    const JointVector m = model->limitMargins(q0);
    int j = 0;
    m.minCoeff(&j);
    return "initial: joint " + std::to_string(j + 1) + " is outside its limits (" +
           std::to_string(q0(j) * kRadToDeg) + " deg)";
  }
  const Pose bMc = model->fk(q0) * eMc;
  const PointObservation o0 = observePoints(camera, bMc, target.pointsInBase());
  if (!o0.all_in_front) return "initial: a target point is behind the camera";
  if (!o0.all_in_image) return "initial: a target point projects outside the image";
  const PointObservation od = observePoints(camera, bMcd(), target.pointsInBase());
  if (!od.all_in_front) return "desired: a target point is behind the camera";
  if (!od.all_in_image) return "desired: a target point projects outside the image";
  if (workspaceMargin(workspace, bMc.translation()) < 0.0)
    return "initial: the camera is outside the workspace";
  if (!(pixel_noise_px >= 0.0) || !std::isfinite(pixel_noise_px))
    return "simulation.pixel_noise_px: must be a finite number >= 0";
  if (pixel_noise_px > 0.0 && vision == VisionMode::Images)
    return "simulation.pixel_noise_px: only with vision: geometric (rendered images have rendering.noise_std_grey)";
  if (const std::string why = modelCamera().validate(); !why.empty())
    return "calibration_error.camera: the controller's intrinsics (true + error) are invalid: " + why;
  if (vision == VisionMode::Images) {
    if (std::string why = render.validate(); !why.empty()) return "rendering." + why;
    if (std::string why = corners.validate(); !why.empty()) return "extraction." + why;
  }
  return {};
}

Pose ArmSetup::bMc0() const { return SerialArm(arm).fk(q0) * eMc; }
Pose ArmSetup::bMcd() const { return target.bMo * cdMo.inverse(); }
CameraIntrinsics ArmSetup::modelCamera() const {
  CameraIntrinsics m = camera;
  m.fx += intrinsics_error.fx;
  m.fy += intrinsics_error.fy;
  m.u0 += intrinsics_error.u0;
  m.v0 += intrinsics_error.v0;
  return m;
}

Points4 ArmSetup::desiredPixels() const {
  return observePoints(camera, bMcd(), target.pointsInBase()).uv;
}

std::string ArmStopRule::validate() const {
  if (!std::isfinite(pixel_tolerance_px) || pixel_tolerance_px <= 0.0)
    return "pixel_error_px: must be a finite number > 0";
  if (!std::isfinite(max_time_s) || max_time_s <= 0.0) return "max_time_s: must be a finite number > 0";
  if (!std::isfinite(max_depth_m) || max_depth_m <= 0.0) return "max_depth_m: must be a finite number > 0";
  return {};
}

namespace detail {

nlohmann::json degrees(const JointVector& q) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < q.size(); ++i) a.push_back(q(i) * kRadToDeg);
  return a;
}

nlohmann::json pixelsJson(const Points4& uv) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) a.push_back({uv(0, i), uv(1, i)});
  return a;
}

namespace {
std::vector<std::string> columns() {
  // Names built with append (GCC 12 warns falsely on "literal" + std::string).
  auto named = [](const char* prefix, int i, const char* suffix) {
    std::string n(prefix);
    n += std::to_string(i);
    n += suffix;
    return n;
  };
  std::vector<std::string> c = {"time_s", "stage", "frame"};
  for (int i = 1; i <= 4; ++i) {
    c.push_back(named("u", i, "_px"));
    c.push_back(named("v", i, "_px"));
  }
  for (int i = 1; i <= 4; ++i) c.push_back(named("err", i, "_px"));
  for (const char* s : {"feature_error", "feature_error_px_max"}) c.emplace_back(s);
  for (int i = 1; i <= 4; ++i) c.push_back(named("Z", i, "_m"));
  for (const char* s : {"in_view", "cam_x_m", "cam_y_m", "cam_z_m", "cam_rx_rad", "cam_ry_rad", "cam_rz_rad"})
    c.emplace_back(s);
  for (int i = 1; i <= 6; ++i) c.push_back(named("q", i, "_rad"));
  for (int i = 1; i <= 6; ++i) c.push_back(named("qd", i, "_rad_s"));
  for (const char* s : {"vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s", "ax_m_s2", "ay_m_s2",
                        "az_m_s2", "alx_rad_s2", "aly_rad_s2", "alz_rad_s2", "min_joint_margin_rad",
                        "workspace_margin", "speed_scale", "arm_condition", "condition"})
    c.emplace_back(s);
  // The paper's six features' error s_n - s_n* (x_c, y_c, p_z normalised; angles wrapped).
  for (const char* s : {"e_xc", "e_yc", "e_pz", "e_thx_rad", "e_thy_rad", "e_thz_rad"}) c.emplace_back(s);
  return c;
}
}  // namespace

ArmRun::ArmRun(const ArmSetup& setup, const SerialArm& arm)
    : setup_(setup), arm_(arm), bP_(setup.target.pointsInBase()), log_(columns()) {
  const PointObservation od = observePoints(setup.camera, setup.bMcd(), bP_);
  uv_star_ = od.uv;
  xy_star_ = od.xy;
  Z_star_ = od.Z;
  sn_star_ = sixFeatures(xy_star_);
  min_margin_ = JointVector::Constant(6, std::numeric_limits<double>::infinity());
  start_position_ = last_position_ = (arm.fk(setup.q0) * setup.eMc).translation();
}

void ArmRun::setDesiredPixels(const Points4& uv) {
  uv_star_ = uv;
  const CameraIntrinsics model = setup_.modelCamera();
  for (int i = 0; i < 4; ++i) xy_star_.col(i) = model.toNormalized(uv.col(i));
  sn_star_ = sixFeatures(xy_star_);
}

// ------------------------------------------------------------------ the camera
ArmCamera::ArmCamera(const ArmSetup& setup, const Points3x4& bP, FrameSink* sink)
    : setup_(setup), model_(setup.modelCamera()), bP_(bP), sink_(sink), rng_(setup.seed) {
  const PointObservation od = observePoints(setup.camera, setup.bMcd(), bP_);
  uv_star_ = od.uv;
  if (!images()) return;
  RenderSettings rs = setup.render;
  rs.width = setup.camera.width;
  rs.height = setup.camera.height;
  renderer_.emplace(rs);
  tracker_.emplace(setup.corners);
  // Teach by showing: the desired pixels are extracted from an image taken at the desired pose.
  CornerTracker teach(setup.corners);
  const cv::Mat img = render(setup.bMcd());
  std::array<Vector2d, 4> guess;
  for (int i = 0; i < 4; ++i) guess[i] = od.uv.col(i);
  const CornerMeasurement& m = teach.initialise(img, guess);
  for (int i = 0; i < 4; ++i) {
    if (m.status[i] != CornerStatus::Ok)
      throw InvalidArgument("desired: corner " + std::to_string(i + 1) + " of the target could not be found in the image at the desired pose");
    uv_star_.col(i) = m.uv[i];
  }
  if (sink_) {
    cv::Mat overlay;
    cv::cvtColor(img, overlay, cv::COLOR_GRAY2BGR);
    for (int i = 0; i < 4; ++i)
      cv::drawMarker(overlay, cv::Point(cvRound(m.uv[i].x()), cvRound(m.uv[i].y())), cv::Scalar(40, 80, 240),
                     cv::MARKER_CROSS, 9, 1, cv::LINE_AA);
    sink_->frame(-1, 0.0, img, overlay);
  }
  init_uv_ = observePoints(setup.camera, setup.bMc0(), bP_).uv;
}

cv::Mat ArmCamera::render(const Pose& bMc) {
  const Pose cMo = bMc.inverse() * setup_.target.bMo;
  return renderer_->renderPolygons(cornerTargetPolygons(setup_.camera, cMo, setup_.target.side_m));
}

void ArmCamera::reinitialise(const Points4& uv) {
  init_uv_ = uv;
  initialise_next_ = true;
}

PointObservation ArmCamera::frame(const Pose& bMc, long index, double time) {
  PointObservation truth = observePoints(setup_.camera, bMc, bP_);
  if (!images()) {
    if (setup_.pixel_noise_px == 0.0 && setup_.intrinsics_error.isZero()) return truth;
    PointObservation obs = truth;  // measured: noisy pixels, normalised by the model's intrinsics
    for (int i = 0; i < 4; ++i) {
      if (setup_.pixel_noise_px > 0.0) {
        const double du = noise_(rng_), dv = noise_(rng_);
        obs.uv.col(i) += setup_.pixel_noise_px * Vector2d(du, dv);
      }
      obs.xy.col(i) = model_.toNormalized(obs.uv.col(i));
      if (!setup_.camera.contains(obs.uv.col(i))) obs.all_in_image = false;  // a real camera loses it
    }
    return obs;
  }
  const cv::Mat img = render(bMc);
  const CornerMeasurement* m;
  if (initialise_next_) {
    std::array<Vector2d, 4> guess;
    for (int i = 0; i < 4; ++i) guess[i] = init_uv_.col(i);
    m = &tracker_->initialise(img, guess);
    initialise_next_ = false;
    ++reinitialisations_;
  } else {
    m = &tracker_->track(img);
  }
  PointObservation obs = truth;
  obs.all_in_image = truth.all_in_front;
  for (int i = 0; i < 4; ++i) {
    if (m->status[i] == CornerStatus::Ok) {
      obs.uv.col(i) = m->uv[i];
      obs.xy.col(i) = model_.toNormalized(m->uv[i]);
      if (truth.all_in_front) max_error_ = std::max(max_error_, (m->uv[i] - truth.uv.col(i)).norm());
    } else {
      obs.uv.col(i).setConstant(std::numeric_limits<double>::quiet_NaN());
      obs.xy.col(i).setConstant(std::numeric_limits<double>::quiet_NaN());
      obs.all_in_image = false;
    }
  }
  if (!obs.all_in_image) ++lost_frames_;
  if (sink_) {
    cv::Mat overlay;
    cv::cvtColor(img, overlay, cv::COLOR_GRAY2BGR);
    for (int i = 0; i < 4; ++i)
      if (m->status[i] == CornerStatus::Ok)
        cv::drawMarker(overlay, cv::Point(cvRound(m->uv[i].x()), cvRound(m->uv[i].y())), cv::Scalar(60, 220, 60),
                       cv::MARKER_CROSS, 9, 1, cv::LINE_AA);
    sink_->frame(index, time, img, overlay);
  }
  return obs;
}

bool frameStops(const PointObservation& obs, const Vector4d& pixel_errors, const ArmStopRule& rule,
                std::optional<RunStatus>& stop, StepStatus& last) {
  if (!obs.all_in_image) {
    stop = RunStatus::FeatureLost;
    last = StepStatus::FeatureLost;
  } else if (!obs.xy.allFinite() || !obs.Z.allFinite()) {
    stop = RunStatus::Failed;
    last = StepStatus::NotFinite;
  } else if (pixel_errors.maxCoeff() < rule.pixel_tolerance_px) {
    stop = RunStatus::Converged;
  } else if (obs.Z.maxCoeff() > rule.max_depth_m) {
    stop = RunStatus::Diverged;
  }
  return stop.has_value();
}

Vector4d ArmRun::pixelErrors(const PointObservation& obs) const {
  Vector4d e;
  for (int i = 0; i < 4; ++i) e(i) = (obs.uv.col(i) - uv_star_.col(i)).norm();
  return e;
}

double ArmRun::featureError(const PointObservation& obs) const {
  // The normalised error as the controller computes it: pixels through its own intrinsics.
  if (setup_.intrinsics_error.isZero()) return (obs.xy - xy_star_).norm();
  const CameraIntrinsics model = setup_.modelCamera();
  double sq = 0.0;
  for (int i = 0; i < 4; ++i) sq += (model.toNormalized(obs.uv.col(i)) - xy_star_.col(i)).squaredNorm();
  return std::sqrt(sq);
}

void ArmRun::track(const EyeInHandArm& sim) {
  const JointVector m = arm_.limitMargins(sim.q());
  min_margin_ = min_margin_.cwiseMin(m);
  const Vector3d p = sim.bMc().translation();
  path_length_ += (p - last_position_).norm();
  last_position_ = p;
  max_distance_ = std::max(max_distance_, (p - start_position_).norm());
  min_workspace_margin_ = std::min(min_workspace_margin_, workspaceMargin(setup_.workspace, p));
  ++steps_;
  if (sim.lastSpeedScale() < 1.0) ++speed_limited_steps_;
  if (sim.steps() > 0) max_arm_condition_ = std::max(max_arm_condition_, sim.lastCondition());
}

void ArmRun::trackFrame(double time, const PointObservation& obs, double frame_period) {
  for (int i = 0; i < 4; ++i) {
    if (obs.Z(i) > 0.0) min_depth_ = std::min(min_depth_, obs.Z(i));
    max_depth_ = std::max(max_depth_, obs.Z(i));
  }
  const double mean_Z = obs.Z.mean();
  if (first_frame_) {
    initial_mean_depth_ = mean_Z;
    initial_error_ = featureError(obs);
    first_frame_ = false;
  }
  max_mean_depth_ = std::max(max_mean_depth_, mean_Z);
  if (!obs.all_in_image) {
    out_of_view_time_ += frame_period;
    if (std::isnan(first_out_of_view_)) first_out_of_view_ = time;
  }
}

void ArmRun::row(std::string_view status, const ArmRowData& r) {
  double* row = log_.addRow(status);
  std::size_t c = 0;
  row[c++] = r.time;
  row[c++] = r.stage;
  row[c++] = r.frame >= 0 ? static_cast<double>(r.frame) : kNaN;
  if (r.obs) {
    const Vector4d e = pixelErrors(*r.obs);
    for (int i = 0; i < 4; ++i) row[c++] = r.obs->uv(0, i), row[c++] = r.obs->uv(1, i);
    for (int i = 0; i < 4; ++i) row[c++] = e(i);
    row[c++] = featureError(*r.obs);
    row[c++] = e.maxCoeff();
    for (int i = 0; i < 4; ++i) row[c++] = r.obs->Z(i);
    row[c++] = r.obs->all_in_image ? 1.0 : 0.0;
  } else {
    c += 8 + 4 + 2 + 4 + 1;  // left NaN
  }
  const Vector3d t = r.bMc.translation();
  const Vector3d rv = logSO3(r.bMc.linear());
  for (int j = 0; j < 3; ++j) row[c++] = t(j);
  for (int j = 0; j < 3; ++j) row[c++] = rv(j);
  for (int j = 0; j < 6; ++j) row[c++] = r.q ? (*r.q)(j) : kNaN;
  for (int j = 0; j < 6; ++j) row[c++] = r.q_dot ? (*r.q_dot)(j) : kNaN;
  for (int j = 0; j < 6; ++j) row[c++] = r.cV(j);
  for (int j = 0; j < 6; ++j) row[c++] = r.cA(j);
  row[c++] = r.q ? arm_.limitMargins(*r.q).minCoeff() : kNaN;
  row[c++] = workspaceMargin(setup_.workspace, t);
  row[c++] = r.speed_scale;
  row[c++] = r.condition;
  row[c++] = r.interaction_condition;
  // The six features as the controller sees them: pixels through its intrinsics (a row may hold
  // the true projection, whose xy are the true camera's).
  Points4 xy = r.obs ? r.obs->xy : Points4::Zero();
  if (r.obs && !setup_.intrinsics_error.isZero()) {
    const CameraIntrinsics model = setup_.modelCamera();
    for (int i = 0; i < 4; ++i) xy.col(i) = model.toNormalized(r.obs->uv.col(i));
  }
  if (r.obs && r.obs->all_in_front && minEdgeLength(xy) > 0.0) {
    const Vector6d e6 = sixFeatureError(sixFeatures(xy), sn_star_);
    for (int j = 0; j < 6; ++j) row[c++] = e6(j);
  }
}

namespace {
nlohmann::json poseJson(const Pose& M) {
  nlohmann::json R = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) R.push_back({M.linear()(r, 0), M.linear()(r, 1), M.linear()(r, 2)});
  return {{"R", R}, {"t_m", {M.translation().x(), M.translation().y(), M.translation().z()}}};
}
}  // namespace

void ArmRun::summarize(nlohmann::json& s, const EyeInHandArm& sim, const PointObservation& final_obs) const {
  const Pose bMc = sim.bMc();
  {
    // Everything a viewer needs to draw the arm, the camera, the target and the workspace
    // (docs/report.md), base frame b, SI units.
    nlohmann::json g;
    g["frame"] = "base b, metres, radians";
    nlohmann::json dh = nlohmann::json::array();
    for (const DhJoint& j : setup_.arm.joints)
      dh.push_back({{"theta_offset_rad", j.theta_offset}, {"d_m", j.d}, {"a_m", j.a}, {"alpha_rad", j.alpha},
                    {"q_min_rad", j.q_min}, {"q_max_rad", j.q_max}, {"qdot_max_rad_s", j.qdot_max}});
    g["dh"] = dh;
    g["eMc"] = poseJson(setup_.eMc);
    const CameraIntrinsics& c = setup_.camera;
    g["camera"] = {{"fx_px", c.fx}, {"fy_px", c.fy}, {"u0_px", c.u0}, {"v0_px", c.v0}, {"width_px", c.width},
                   {"height_px", c.height}};
    nlohmann::json pts = nlohmann::json::array();
    for (int i = 0; i < 4; ++i) pts.push_back({bP_(0, i), bP_(1, i), bP_(2, i)});
    g["target_points_m"] = pts;
    g["target_side_m"] = setup_.target.side_m;
    g["bMo"] = poseJson(setup_.target.bMo);
    g["bMc_start"] = poseJson(setup_.bMc0());
    g["bMc_desired"] = poseJson(setup_.bMcd());
    const WorkspaceBounds& w = setup_.workspace;
    g["workspace"] = {{"centre_m", {w.centre.x(), w.centre.y(), w.centre.z()}}, {"radius_max_m", w.radius_max},
                      {"elevation_min_rad", w.elevation_min}, {"elevation_max_rad", w.elevation_max},
                      {"azimuth_min_rad", w.azimuth_min}, {"azimuth_max_rad", w.azimuth_max}};
    nlohmann::json origins = nlohmann::json::array();
    origins.push_back({0.0, 0.0, 0.0});
    for (int k = 1; k <= arm_.dof(); ++k) {
      const Vector3d o = arm_.linkPose(setup_.q0, k).translation();
      origins.push_back({o.x(), o.y(), o.z()});
    }
    nlohmann::json q0 = nlohmann::json::array();
    for (int k = 0; k < arm_.dof(); ++k) q0.push_back(setup_.q0(k));
    g["start_check"] = {{"q_rad", q0}, {"link_origins_m", origins}};
    s["geometry"] = g;
  }
  const Pose bMcd = setup_.bMcd();
  const Vector4d e = pixelErrors(final_obs);
  s["vservo_version"] = std::string(kVersion);
  s["sim_time_s"] = sim.time();
  s["dt_s"] = sim.dt();
  s["joint_rate_hz"] = setup_.sim.joint_rate_hz;
  s["camera_fps"] = setup_.sim.camera_fps;
  s["speed_limit"] = std::string(toString(setup_.sim.speed_limit));
  s["pixel_noise_px"] = setup_.pixel_noise_px;
  s["seed"] = setup_.seed;
  const ArmIntrinsicsError& ie = setup_.intrinsics_error;
  s["intrinsics_error_px"] = {{"fx", ie.fx}, {"fy", ie.fy}, {"u0", ie.u0}, {"v0", ie.v0}};
  s["points"] = 4;
  s["initial_feature_error"] = initial_error_;
  s["final_feature_error"] = featureError(final_obs);
  s["final_feature_error_px_max"] = e.maxCoeff();
  s["final_pixel_error_px"] = {e(0), e(1), e(2), e(3)};
  s["final_position_error_m"] = (bMc.translation() - bMcd.translation()).norm();
  s["final_rotation_error_deg"] = rotationAngle(bMc.linear().transpose() * bMcd.linear()) * kRadToDeg;
  s["initial_pixels"] = pixelsJson(observePoints(setup_.camera, setup_.bMc0(), bP_).uv);
  s["desired_pixels"] = pixelsJson(uv_star_);
  s["final_pixels"] = pixelsJson(final_obs.uv);
  s["final_in_view"] = final_obs.all_in_image;
  const ArmSetupProvenance& pv = setup_.provenance;
  if (pv.initial_from_pixels || pv.desired_from_pixels) {
    nlohmann::json j;
    if (pv.initial_from_pixels) {
      j["initial_pixels"] = pixelsJson(pv.initial_pixels);
      j["initial_pnp_rms_px"] = pv.initial_pnp_rms_px;
    }
    if (pv.desired_from_pixels) {
      j["desired_pixels"] = pixelsJson(pv.desired_pixels);
      j["desired_pnp_rms_px"] = pv.desired_pnp_rms_px;
    }
    s["scenario_pixels"] = j;
  }

  s["q_initial_deg"] = degrees(setup_.q0);
  s["q_final_deg"] = degrees(sim.q());
  JointVector qd;
  const ArmIkStatus ik = arm_.ikNearest(bMcd * setup_.eMc.inverse(), sim.q(), qd, IkLimits::Enforce);
  s["desired_ik_status"] = std::string(toString(ik));
  nlohmann::json margins;
  margins["min_over_run_deg"] = degrees(min_margin_);
  int j = 0;
  const double mmin = min_margin_.minCoeff(&j);
  margins["min_deg"] = mmin * kRadToDeg;
  margins["min_joint"] = j + 1;
  margins["initial_deg"] = degrees(arm_.limitMargins(setup_.q0));
  margins["final_deg"] = degrees(arm_.limitMargins(sim.q()));
  if (ik == ArmIkStatus::Ok) {
    s["q_desired_deg"] = degrees(qd);
    margins["desired_deg"] = degrees(arm_.limitMargins(qd));
  }
  s["joint_limit_margins"] = margins;

  nlohmann::json cam;
  cam["max_distance_from_start_m"] = max_distance_;
  cam["path_length_m"] = path_length_;
  cam["final_distance_from_start_m"] = (bMc.translation() - start_position_).norm();
  cam["initial_mean_depth_m"] = initial_mean_depth_;
  cam["max_mean_depth_m"] = max_mean_depth_;
  cam["max_retreat_m"] = max_mean_depth_ - initial_mean_depth_;
  cam["min_depth_m"] = std::isfinite(min_depth_) ? min_depth_ : kNaN;
  cam["max_depth_m"] = max_depth_;
  cam["min_workspace_margin"] = min_workspace_margin_;
  cam["final_position_b_m"] = {bMc.translation().x(), bMc.translation().y(), bMc.translation().z()};
  s["camera"] = cam;
  s["time_out_of_view_s"] = out_of_view_time_;
  if (!std::isnan(first_out_of_view_)) s["first_out_of_view_s"] = first_out_of_view_;
  s["speed_limited_fraction"] = steps_ > 0 ? static_cast<double>(speed_limited_steps_) / steps_ : 0.0;
  s["max_arm_condition"] = max_arm_condition_;
}

}  // namespace detail
}  // namespace vservo
