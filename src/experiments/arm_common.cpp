#include "arm_common.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <numbers>

#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/experiments/arm_check.hpp"
#include "vservo/features/six_features.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/vision/opencv_image.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {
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
  if (!model->hasIk()) return "arm: " + model->ikSupportReason();
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (std::string why = target.validate(); !why.empty()) return "target." + why;
  if (!eMc.matrix().allFinite()) return "hand_eye: must be finite";
  if (!hand_eye_error.matrix().allFinite()) return "calibration_error.hand_eye: must be finite";
  if (!cdMo.matrix().allFinite()) return "desired: must be finite";
  if (std::string why = workspace.validate(); !why.empty()) return "workspace." + why;
  if (std::string why = sim.validate(); !why.empty()) return "simulation." + why;
  if (plant == ArmPlantKind::Mujoco) {
    if (!model->isDh()) return "simulation.plant: mujoco: the MuJoCo plant is built from a DH arm only";
    if (std::string why = mujoco.validate(); !why.empty()) return "simulation.mujoco." + why;
    if (!mujocoAvailable()) return "simulation.plant: mujoco: this vservo was built without MuJoCo (libmujoco-dev)";
  }
  if (q0.size() != 6 || !q0.allFinite()) return "initial: expected 6 finite joint angles";
  if (!model->withinLimits(q0)) {
    const JointVector m = model->limitMargins(q0);
    int j = 0;
    m.minCoeff(&j);
    return "initial: joint " + std::to_string(j + 1) + " is outside its limits (q = " +
           formatNumber(q0(j) * kDegPerRad, "deg") + ", limits [" + formatNumber(model->lowerLimits()(j) * kDegPerRad) +
           ", " + formatNumber(model->upperLimits()(j) * kDegPerRad) + "] deg)";
  }
  const Pose bMc = model->fk(q0) * eMc;
  const Points3x4 bP = target.pointsInBase();
  if (std::string why = describeViewProblem(camera, viewTarget(camera, bMc, bP)); !why.empty())
    return "initial: " + why;
  if (std::string why = describeViewProblem(camera, viewTarget(camera, bMcd(), bP)); !why.empty())
    return "desired: " + why;
  if (workspaceMargin(workspace, bMc.translation()) < 0.0)
    return "initial: the camera is outside the workspace: " + describeWorkspacePosition(workspace, bMc.translation());
  if (workspaceMargin(workspace, bMcd().translation()) < 0.0)
    return "desired: the desired camera is outside the workspace: " +
           describeWorkspacePosition(workspace, bMcd().translation());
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

bool ArmSetup::hasHandEyeError() const { return hand_eye_error.matrix() != Matrix4d::Identity(); }

Pose ArmSetup::modelHandEye() const { return hasHandEyeError() ? Pose(eMc * hand_eye_error) : eMc; }

Points4 ArmSetup::desiredPixels() const {
  return observePoints(camera, bMcd(), target.pointsInBase()).uv;
}

std::unique_ptr<ArmPlant> makeArmPlant(const ArmSetup& setup) {
  std::unique_ptr<ArmPlant> plant;
  if (setup.plant == ArmPlantKind::Mujoco) {
    if (!mujocoAvailable())
      throw InvalidArgument("simulation.plant: mujoco: this vservo was built without MuJoCo (install libmujoco-dev, "
                            "scripts/install-deps.sh, and build again)");
    plant = std::make_unique<MujocoArm>(SerialArm(setup.arm), setup.eMc, setup.q0, setup.sim, setup.mujoco);
  } else {
    plant = std::make_unique<EyeInHandArm>(SerialArm(setup.arm), setup.eMc, setup.q0, setup.sim);
  }
  plant->setWorkspace(setup.workspace);
  if (setup.hasHandEyeError()) plant->setHandEyeModel(setup.modelHandEye());
  return plant;
}

StopRule defaultArmStopRule() {
  StopRule r;
  r.pixel_error_px = 1.0;
  r.max_time_s = 60.0;
  r.max_depth_m = 100.0;
  return r;
}

namespace detail {

JointVector degrees(const JointVector& q) { return q * kDegPerRad; }

ArmRun::ArmRun(const ArmSetup& setup, double max_time_s, FrameSink* frames, const std::vector<std::string>& extra_columns)
    : arm(setup.arm), plant(makeArmPlant(setup)), sim(*plant), rec(setup, arm, extra_columns), parts(setup, sim, frames) {
  rec.log().reserve(static_cast<std::size_t>(max_time_s * setup.sim.camera_fps) + 64);
  rec.setDesiredPixels(parts.desiredPixels());
}

Pose reportedCameraPose(ArmPlant& sim) {
  RobotState st;
  sim.state(st);
  return st.bMc;
}

bool allInView(const Measurements& m) { return m.allPointsOk(); }
double imageMargin(const CameraIntrinsics& camera, const Measurements& m) {
  double best = kInf;
  for (Eigen::Index i = 0; i < m.uv.cols(); ++i) {
    const double u = m.uv(0, i), v = m.uv(1, i);
    if (m.point_status[static_cast<std::size_t>(i)] == FeatureStatus::BehindCamera || !std::isfinite(u) ||
        !std::isfinite(v))
      return -kInf;
    best = std::min({best, u, v, camera.width - u, camera.height - v});
  }
  return best;
}

bool allInFront(const Measurements& m) {
  for (FeatureStatus s : m.point_status)
    if (s == FeatureStatus::BehindCamera) return false;
  return true;
}

// ------------------------------------------------------------------ the camera

ArmCameraParts::ArmCameraParts(const ArmSetup& setup, const ArmPlant& sim, FrameSink* sink)
    : setup_(setup), sim_(sim), sink_(sink), bP_(setup.target.pointsInBase()) {
  extra_.features.resize(4, 0);
  const PointObservation od = observePoints(setup.camera, setup.bMcd(), bP_);
  uv_star_ = od.uv;
  auto pose = [&sim] { return sim.bMc(); };
  if (!images()) {
    PointCameraSettings cs;
    cs.camera = setup.camera;
    cs.model = setup.modelCamera();
    cs.pixel_noise_px = setup.pixel_noise_px;
    cs.seed = setup.seed;
    cs.exact_normalised = true;
    cs.fps = setup.sim.camera_fps;
    cs.rate_hz = setup.sim.joint_rate_hz;
    points_.emplace(cs, bP_, pose);
    pass_.emplace(4, 0);
    return;
  }
  rendered_.emplace(setup.camera, setup.target, setup.render.atResolutionOf(setup.camera), setup.sim.camera_fps, setup.sim.joint_rate_hz, pose);
  corners_.emplace(setup.corners, setup.modelCamera());
  // Teach by showing: the desired pixels are extracted from an image taken at the desired pose.
  CornerTracker teach(setup.corners);
  rendered_->renderAt(setup.bMcd(), 0.0, extra_);
  const cv::Mat img = toMat(extra_.image);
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
    Image ov;
    fromMat(overlay, ov);
    sink_->frame(-1, 0.0, extra_.image, ov);
  }
  corners_->reinitialise(observePoints(setup.camera, setup.bMc0(), bP_).uv);
}

CameraSource& ArmCameraParts::camera() {
  if (points_) return *points_;
  return *rendered_;
}

void ArmCameraParts::Checked::extract(const Frame& frame, Measurements& out) {
  if (!parts_.images()) {
    parts_.pass_->extract(frame, out);
    return;
  }
  parts_.corners_->extract(frame, out);
  const PointObservation truth = observePoints(parts_.setup_.camera, parts_.sim_.bMc(), parts_.bP_);
  if (!truth.all_in_front) return;
  for (int i = 0; i < 4; ++i)
    if (out.point_status[static_cast<std::size_t>(i)] == FeatureStatus::Ok)
      max_error = std::max(max_error, (out.uv.col(i) - truth.uv.col(i)).norm());
}

void ArmCameraParts::Checked::reinitialise(const Eigen::Matrix2Xd& uv) {
  if (parts_.corners_) parts_.corners_->reinitialise(uv);
}

void ArmCameraParts::extraFrame(double time_s, Measurements& m) {
  if (points_) {
    points_->capture(time_s, extra_);
  } else {
    rendered_->renderAt(sim_.bMc(), time_s, extra_);
  }
  checked_.extract(extra_, m);
}

void ArmCameraParts::truth(Measurements& m) const {
  const PointObservation o = observePoints(setup_.camera, sim_.bMc(), bP_);
  m.uv = o.uv;
  m.xy = o.xy;
  m.depth_m = o.Z;
  const Pose cMb = sim_.bMc().inverse();
  for (int i = 0; i < 4; ++i) {
    const Projection p = project(setup_.camera, cMb * Vector3d(bP_.col(i)));
    m.point_status[static_cast<std::size_t>(i)] =
        p.visibility == Visibility::InView ? FeatureStatus::Ok
                                           : p.visibility == Visibility::NotFinite ? FeatureStatus::NotFound
                                           : (p.visibility == Visibility::BehindCamera ? FeatureStatus::BehindCamera
                                                                                       : FeatureStatus::OutOfView);
  }
}

void ArmCameraParts::sendFrame(const Frame& frame) {
  if (!sink_ || !corners_ || !frame.has_image) return;
  const cv::Mat overlay = corners_->overlay(toMat(frame.image));
  Image ov;
  fromMat(overlay, ov);
  sink_->frame(frame.index, frame.capture_time_s, frame.image, ov);
}

// ------------------------------------------------------------------ the recorder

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

namespace {
std::vector<std::string> withExtras(std::vector<std::string> c, const std::vector<std::string>& extra) {
  c.insert(c.end(), extra.begin(), extra.end());
  return c;
}
}  // namespace

ArmRecorder::ArmRecorder(const ArmSetup& setup, const SerialArm& arm, const std::vector<std::string>& extra_columns)
    : setup_(setup), arm_(arm), bP_(setup.target.pointsInBase()), log_(withExtras(columns(), extra_columns)),
      extra_offset_(columns().size()) {
  const PointObservation od = observePoints(setup.camera, setup.bMcd(), bP_);
  uv_star_ = od.uv;
  xy_star_ = od.xy;
  Z_star_ = od.Z;
  sn_star_ = sixFeatures(xy_star_);
  min_margin_ = JointVector::Constant(6, kInf);
  start_position_ = last_position_ = (arm.fk(setup.q0) * setup.eMc).translation();
}

void ArmRecorder::setDesiredPixels(const Points4& uv) {
  uv_star_ = uv;
  const CameraIntrinsics model = setup_.modelCamera();
  for (int i = 0; i < 4; ++i) xy_star_.col(i) = model.normalizedFromImage(uv.col(i));
  sn_star_ = sixFeatures(xy_star_);
}

Vector4d ArmRecorder::pixelErrors(const Measurements& obs) const {
  Vector4d e;
  for (int i = 0; i < 4; ++i) e(i) = (obs.uv.col(i) - uv_star_.col(i)).norm();
  return e;
}

double ArmRecorder::featureError(const Measurements& obs) const {
  // The normalised error as the controller computes it: pixels through its own intrinsics.
  if (setup_.intrinsics_error.isZero()) {
    const Points4 xy = obs.xy;
    return (xy - xy_star_).norm();
  }
  const CameraIntrinsics model = setup_.modelCamera();
  double sq = 0.0;
  for (int i = 0; i < 4; ++i) sq += (model.normalizedFromImage(obs.uv.col(i)) - xy_star_.col(i)).squaredNorm();
  return std::sqrt(sq);
}

void ArmRecorder::track(const ArmPlant& sim) {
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

void ArmRecorder::trackFrame(double time, const Measurements& obs, double frame_period) {
  for (int i = 0; i < 4; ++i) {
    if (obs.depth_m(i) > 0.0) min_depth_ = std::min(min_depth_, obs.depth_m(i));
    max_depth_ = std::max(max_depth_, obs.depth_m(i));
  }
  const Vector4d Z = obs.depth_m;
  const double mean_Z = Z.mean();
  if (first_frame_) {
    initial_mean_depth_ = mean_Z;
    initial_error_ = featureError(obs);
    first_frame_ = false;
  }
  max_mean_depth_ = std::max(max_mean_depth_, mean_Z);
  min_image_margin_ = std::min(min_image_margin_, imageMargin(setup_.camera, obs));
  if (!allInView(obs)) {
    out_of_view_time_ += frame_period;
    if (std::isnan(first_out_of_view_)) first_out_of_view_ = time;
  }
}

double* ArmRecorder::stateRow(std::string_view status, const ArmPlant& sim, int stage, long frame,
                           const Measurements* obs, const Twist& cV, const Twist* cA, double interaction_condition) {
  const JointVector q = sim.q(), qd = sim.qDot();
  ArmRowData r;
  r.time = sim.time();
  r.stage = stage;
  r.frame = frame;
  r.obs = obs;
  r.bMc = sim.bMc();
  r.q = &q;
  r.q_dot = &qd;
  r.cV = cV;
  if (cA) r.cA = *cA;
  r.speed_scale = sim.lastSpeedScale();
  r.condition = sim.steps() > 0 ? sim.lastCondition() : kNaN;
  r.interaction_condition = interaction_condition;
  return row(status, r);
}

double* ArmRecorder::row(std::string_view status, const ArmRowData& r) {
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
    for (int i = 0; i < 4; ++i) row[c++] = r.obs->depth_m(i);
    row[c++] = allInView(*r.obs) ? 1.0 : 0.0;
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
  Points4 xy = r.obs ? Points4(r.obs->xy) : Points4::Zero();
  if (r.obs && !setup_.intrinsics_error.isZero()) {
    const CameraIntrinsics model = setup_.modelCamera();
    for (int i = 0; i < 4; ++i) xy.col(i) = model.normalizedFromImage(r.obs->uv.col(i));
  }
  if (r.obs && allInFront(*r.obs) && minEdgeLength(xy) > 0.0) {
    const Vector6d e6 = sixFeatureError(sixFeatures(xy), sn_star_);
    for (int j = 0; j < 6; ++j) row[c++] = e6(j);
  }
  return row;
}

void ArmRecorder::summarize(RunSummary& s, ArmRunDetails& d, const ArmPlant& sim, const Measurements& final_obs) const {
  const Pose bMc = sim.bMc();
  const Pose bMcd = setup_.bMcd();
  const Vector4d e = pixelErrors(final_obs);
  s.sim_time_s = sim.time();
  s.seed = setup_.seed;
  s.initial_feature_error = initial_error_;
  s.final_feature_error = featureError(final_obs);
  s.final_position_error_m = (bMc.translation() - bMcd.translation()).norm();
  s.final_rotation_error_deg = rotationAngle(bMc.linear().transpose() * bMcd.linear()) * kDegPerRad;
  d.dt_s = sim.dt();
  d.joint_rate_hz = setup_.sim.joint_rate_hz;
  d.camera_fps = setup_.sim.camera_fps;
  d.speed_limit = std::string(toString(setup_.sim.speed_limit));
  d.pixel_noise_px = setup_.pixel_noise_px;
  const ArmIntrinsicsError& ie = setup_.intrinsics_error;
  d.intrinsics_error_px = {ie.fx, ie.fy, ie.u0, ie.v0};
  d.final_feature_error_px_max = e.maxCoeff();
  d.final_pixel_error_px = e;
  d.initial_pixels = observePoints(setup_.camera, setup_.bMc0(), bP_).uv;
  d.desired_pixels = uv_star_;
  d.final_pixels = final_obs.uv;
  d.final_in_view = allInView(final_obs);
  const ArmSetupProvenance& pv = setup_.provenance;
  if (pv.initial_from_pixels) {
    d.scenario_initial_pixels = pv.initial_pixels;
    d.scenario_initial_pnp_rms_px = pv.initial_pnp_rms_px;
  }
  if (pv.desired_from_pixels) {
    d.scenario_desired_pixels = pv.desired_pixels;
    d.scenario_desired_pnp_rms_px = pv.desired_pnp_rms_px;
  }
  d.q_initial_deg = degrees(setup_.q0);
  d.q_final_deg = degrees(sim.q());
  JointVector qd;
  const IkStatus ik = arm_.ikNearest(bMcd * setup_.eMc.inverse(), sim.q(), qd, IkLimits::Enforce);
  d.desired_ik_status = ik;
  ArmJointMargins& mg = d.joint_margins;
  mg.min_over_run_deg = degrees(min_margin_);
  int j = 0;
  const double mmin = min_margin_.minCoeff(&j);
  mg.min_deg = mmin * kDegPerRad;
  mg.min_joint = j + 1;
  mg.initial_deg = degrees(arm_.limitMargins(setup_.q0));
  mg.final_deg = degrees(arm_.limitMargins(sim.q()));
  if (ik == IkStatus::Ok) {
    d.q_desired_deg = degrees(qd);
    mg.desired_deg = degrees(arm_.limitMargins(qd));
  }
  ArmCameraStats& cam = d.camera;
  cam.max_distance_from_start_m = max_distance_;
  cam.path_length_m = path_length_;
  cam.final_distance_from_start_m = (bMc.translation() - start_position_).norm();
  cam.initial_mean_depth_m = initial_mean_depth_;
  cam.max_mean_depth_m = max_mean_depth_;
  cam.max_retreat_m = max_mean_depth_ - initial_mean_depth_;
  cam.min_depth_m = std::isfinite(min_depth_) ? min_depth_ : kNaN;
  cam.max_depth_m = max_depth_;
  cam.min_workspace_margin = min_workspace_margin_;
  cam.final_position_b_m = bMc.translation();
  d.time_out_of_view_s = out_of_view_time_;
  d.first_out_of_view_s = first_out_of_view_;
  d.speed_limited_fraction = steps_ > 0 ? static_cast<double>(speed_limited_steps_) / steps_ : 0.0;
  d.max_arm_condition = max_arm_condition_;
  d.min_image_margin_px = std::isfinite(min_image_margin_) || min_image_margin_ < 0.0 ? min_image_margin_ : kNaN;
}

}  // namespace detail
}  // namespace vservo
