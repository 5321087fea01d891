#include "vservo/experiments/hexapod.hpp"

#include <bit>
#include <cmath>
#include <optional>
#include <random>

#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/core/units.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/simulation/hexapod_images.hpp"
#include "vservo/simulation/hexapod_robot.hpp"
#include "vservo/vision/feature_extractor.hpp"
#include "vservo/vision/hexapod_edge_extractor.hpp"
#include "vservo/vision/opencv_image.hpp"

namespace vservo {

namespace {

std::string hexapodControllerName(const HexapodTask& t) {
  if (t.control == HexapodControl::JointSpace) return "joint_space";
  return std::string(toString(t.controller.feature));
}

/// The trajectory rows and the run's statistics. Reads the plant's truth for the reported errors
/// only; the controller never sees it.
class HexapodRecorder final : public LoopObserver {
 public:
  HexapodRecorder(const HexapodTask& task, const KinematicHexapod& robot, const HexapodController* leg_ctl,
                  const HexapodJointController* joint_ctl, const HexapodModel& model_robot, const Pose& model_cMb,
                  const Frame& frame)
      : task_(task), robot_(robot), leg_ctl_(leg_ctl), joint_ctl_(joint_ctl), model_robot_(model_robot),
        model_bMc_(model_cMb.inverse()), frame_(frame) {
    std::vector<std::string> cols = {"time_s", "iteration", "feature_error", "ex_mm", "ey_mm", "ez_mm", "erot_deg",
                                     "x_m", "y_m", "z_m", "rx_deg", "ry_deg", "rz_deg"};
    for (int i = 1; i <= 6; ++i) cols.push_back("q" + std::to_string(i) + "_m");
    for (int i = 1; i <= 6; ++i) cols.push_back("qd" + std::to_string(i) + "_m_s");
    for (const char* c : {"Vx_m_s", "Vy_m_s", "Vz_m_s", "Wx_rad_s", "Wy_rad_s", "Wz_rad_s", "sigma_min", "condition",
                          "u_error_deg", "min_visible_fraction"})
      cols.emplace_back(c);
    log_ = TrajectoryLog(cols);
    const double frame_dt = static_cast<double>(task.cyclesPerFrame()) / task.joint_rate_hz;
    const long max_frames = static_cast<long>(std::ceil(task.stop.max_time_s / frame_dt));
    log_.reserve(static_cast<std::size_t>(max_frames + 2));
    samples_.reserve(static_cast<std::size_t>(max_frames + 2));
  }

  /// Images: the extractor whose lines are compared with the true edges, and where frames go.
  void watchExtraction(const HexapodEdgeExtractor* extractor, FrameSink* sink) {
    extractor_ = extractor;
    sink_ = sink;
  }

  void onCycle(const CycleInfo& c) override {
    if (!c.new_frame && !c.stop) return;
    const double t = c.new_frame ? frame_.capture_time_s : c.time_s;
    if (extractor_ && c.new_frame && c.measurements) {
      // Tracked lines against the true edges of this frame (diagnostics only).
      const std::array<RodImage, 6> truth = hexapodLegImages(task_.robot, task_.camera, task_.cMb, robot_.bMp());
      const Matrix3d K_true = task_.camera.K();
      double worst = 0.0;
      for (int k = 0; k < kHexapodEdges; ++k) {
        if (c.measurements->line_status[static_cast<std::size_t>(k)] != FeatureStatus::Ok) continue;
        const RodImage& img = truth[static_cast<std::size_t>(k / 2)];
        if (!img.exists) continue;
        const Vector3d a = img.n[k % 2], b = cameraNormal(K_true, c.measurements->lines.col(k));
        worst = std::max(worst, std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad);
      }
      extraction_max_ = std::max(extraction_max_, worst);
      if (sink_) {
        Image ov;
        fromMat(extractor_->overlay(toMat(frame_.image)), ov);
        sink_->frame(frame_.index, t, frame_.image, ov);
      }
    }
    if (c.new_frame) {
      frame_index_ = frame_.index;
      frame_cycle_ = c.cycle;
      frame_time_ = t;
    }
    const StepStatus st = c.control_ran ? c.control : StepStatus::Ok;
    last_ = st;
    const bool law_ok = c.control_ran && (leg_ctl_ ? leg_ctl_->lawOk() : st == StepStatus::Ok);
    error_norm_ = law_ok ? (leg_ctl_ ? leg_ctl_->law().error().norm() : joint_ctl_->errorNorm()) : kNaN;
    if (c.new_frame && law_ok && leg_ctl_) {
      ++updates_;
      speed_limited_ += leg_ctl_->speedLimited();
    }
    double sigma = kNaN, cond = kNaN, u_err = kNaN;
    // sigma_min and the condition also at a step refused for them (the value that stopped the run).
    const bool conditioned = c.control_ran && c.new_frame && leg_ctl_ &&
                             (law_ok || (leg_ctl_->law().lastStatus() == StepStatus::Singular &&
                                         std::isfinite(leg_ctl_->law().sigmaMin())));
    if (conditioned) {
      const HexapodLegIbvs& law = leg_ctl_->law();
      sigma = law.sigmaMin();
      cond = law.condition();
      min_sigma_ = std::isnan(min_sigma_) ? sigma : std::min(min_sigma_, sigma);
      max_cond_ = std::isnan(max_cond_) ? cond : std::max(max_cond_, cond);
      final_sigma_ = sigma;
    }
    if (law_ok && leg_ctl_) {
      const HexapodLegIbvs& law = leg_ctl_->law();
      // Diagnostics against the truth (never given to the controller).
      const HexapodLegs truth = hexapodLegs(task_.robot, robot_.bMp());
      u_err = 0.0;
      for (std::size_t i = 0; i < 6; ++i) {
        const Vector3d u_true = task_.cMb.linear() * truth.u[i];
        const Vector3d& u = law.lines()[i].u;
        u_err = std::max(u_err, std::atan2(u_true.cross(u).norm(), u_true.dot(u)) * kDegPerRad);
      }
      u_err_max_ = std::max(u_err_max_, u_err);
      lines_ = law.lines();
      have_lines_ = true;
    }
    double min_vis = 1.0;
    if (c.frame && c.new_frame) {
      const std::array<RodImage, 6> imgs = hexapodLegImages(task_.robot, task_.camera, task_.cMb, robot_.bMp());
      for (const RodImage& img : imgs) min_vis = std::min(min_vis, img.visible_fraction);
    }
    const Pose& bMp = robot_.bMp();
    const Vector3d dp = (bMp.translation() - task_.goal.translation()) * 1e3;
    const double drot = rotationAngle(task_.goal.linear().transpose() * bMp.linear()) * kDegPerRad;
    samples_.push_back({t, dp.x(), dp.y(), dp.z(), drot});
    const Vector3d rv = logSO3(bMp.linear()) * kDegPerRad;
    double* row = log_.addRow(toString(st));
    std::size_t col = 0;
    row[col++] = t;
    row[col++] = static_cast<double>(frame_index_);
    row[col++] = error_norm_;
    row[col++] = dp.x(), row[col++] = dp.y(), row[col++] = dp.z(), row[col++] = drot;
    for (int k = 0; k < 3; ++k) row[col++] = bMp.translation()(k);
    for (int k = 0; k < 3; ++k) row[col++] = rv(k);
    for (int i = 0; i < 6; ++i) row[col++] = robot_.q()(i);
    for (int i = 0; i < 6; ++i) row[col++] = c.command->value(i);
    const Twist tau = leg_ctl_ && !c.stop ? leg_ctl_->twist() : Twist::Constant(leg_ctl_ ? 0.0 : kNaN);
    for (int k = 0; k < 6; ++k) row[col++] = tau(k);
    row[col++] = sigma;
    row[col++] = cond;
    row[col++] = u_err;
    row[col++] = min_vis;
  }

  void onRobotStep(const CycleInfo& c) override {
    if (c.robot_status == StepStatus::Ok) return;
    // The final row: the state where the robot stopped, a zero command, nothing measured.
    last_ = c.robot_status;
    const Pose& bMp = robot_.bMp();
    double* r2 = log_.addRow(toString(c.robot_status));
    for (std::size_t k = 0; k < log_.columns().size(); ++k) r2[k] = kNaN;
    r2[0] = frame_time_ + static_cast<double>(c.cycle - frame_cycle_) * robot_.dt();
    r2[1] = static_cast<double>(frame_index_ + 1);
    const Vector3d dp = (bMp.translation() - task_.goal.translation()) * 1e3;
    std::size_t c2 = log_.columnIndex("ex_mm");
    r2[c2++] = dp.x(), r2[c2++] = dp.y(), r2[c2++] = dp.z();
    r2[c2++] = rotationAngle(task_.goal.linear().transpose() * bMp.linear()) * kDegPerRad;
    for (int k = 0; k < 3; ++k) r2[c2++] = bMp.translation()(k);
    const Vector3d rv = logSO3(bMp.linear()) * kDegPerRad;
    for (int k = 0; k < 3; ++k) r2[c2++] = rv(k);
    for (int i = 0; i < 6; ++i) r2[c2++] = robot_.q()(i);
    for (int i = 0; i < 6; ++i) r2[c2++] = 0.0;
  }

  /// The leg lengths the actuators report against those of the pose rebuilt from the last
  /// observed lines with the controller's model (mm; NaN without lines or a rebuilt pose).
  double legLengthConsistencyMm() const {
    if (!have_lines_) return kNaN;
    std::array<LegLine, 6> b_lines;
    for (std::size_t i = 0; i < 6; ++i) {
      b_lines[i].u = model_bMc_.linear() * lines_[i].u;
      b_lines[i].B0 = model_bMc_ * lines_[i].B0;
    }
    const HexapodPoseFromLines rebuilt =
        hexapodPoseFromLines(model_robot_, b_lines, {true, true, true, true, true, true}, task_.goal);
    if (rebuilt.status != StepStatus::Ok) return kNaN;
    return (hexapodLegs(model_robot_, rebuilt.bMp).q - robot_.q()).cwiseAbs().maxCoeff() * 1e3;
  }

  struct HexapodTailSample {
    double t, ex, ey, ez, erot;
  };
  TrajectoryLog log_;
  std::vector<HexapodTailSample> samples_;
  double error_norm_ = kNaN;
  double min_sigma_ = kNaN, max_cond_ = kNaN, final_sigma_ = kNaN, u_err_max_ = 0.0, extraction_max_ = 0.0;
  long frame_index_ = 0, frame_cycle_ = 0, updates_ = 0, speed_limited_ = 0;
  double frame_time_ = 0.0;
  StepStatus last_ = StepStatus::Ok;

 private:
  const HexapodTask& task_;
  const KinematicHexapod& robot_;
  const HexapodController* leg_ctl_;
  const HexapodJointController* joint_ctl_;
  const HexapodModel& model_robot_;
  Pose model_bMc_;
  const Frame& frame_;
  const HexapodEdgeExtractor* extractor_ = nullptr;
  FrameSink* sink_ = nullptr;
  std::array<LegLine, 6> lines_;
  bool have_lines_ = false;
};

std::string legList(const std::array<bool, 6>& legs) {
  std::string s;
  for (int i = 0; i < 6; ++i)
    if (legs[static_cast<std::size_t>(i)]) s += (s.empty() ? "" : ", ") + std::to_string(i + 1);
  return s;
}

}  // namespace

HexapodModel HexapodCalibrationError::robotModel(const HexapodModel& robot) const {
  HexapodModel m = robot;
  for (std::size_t i = 0; i < 6; ++i) {
    m.base_points[i] += base_points[i];
    m.platform_points[i] += platform_points[i];
  }
  m.leg_radius += leg_radius;
  return m;
}

HexapodLawModel HexapodCalibrationError::lawModel(const HexapodModel& robot, const CameraIntrinsics& camera,
                                                  const Pose& cMb) const {
  CameraIntrinsics k = camera;
  k.fx += fx;
  k.fy += fy;
  k.u0 += u0;
  k.v0 += v0;
  return HexapodLawModel::from(robotModel(robot), k, cMb * camera_pose);
}

long HexapodTask::cyclesPerFrame() const { return std::max(1L, std::lround(joint_rate_hz / camera_rate_hz)); }

HexapodConditioning hexapodConditioning(const HexapodModel& robot, const CameraIntrinsics& camera, const Pose& cMb,
                                        const HexapodLawSettings& settings, const Pose& bMp, double min_visible_px) {
  HexapodConditioning out;
  KinematicHexapod sim(robot, bMp, 1000.0);
  HexapodCameraSettings cs;
  cs.camera = camera;
  cs.cMb = cMb;
  cs.min_visible_px = min_visible_px;
  HexapodEdgeCamera cam(cs, sim);
  Measurements m(0, kHexapodEdges);
  cam.observe(bMp, 0.0, m);
  for (int k = 0; k < kHexapodEdges; ++k)
    if (m.line_status[static_cast<std::size_t>(k)] != FeatureStatus::Ok) {
      out.status = StepStatus::FeatureLost;
      return out;
    }
  HexapodLawSettings s = settings;
  s.min_sigma = 0.0;
  HexapodLegIbvs law(HexapodLawModel::from(robot, camera, cMb), s);
  law.setDesired(m);
  Twist tau;
  LegVector qd;
  out.status = law.step(m, hexapodLegs(robot, bMp).q, tau, qd);
  out.sigma_min = law.sigmaMin();
  out.condition = law.condition();
  if (out.status == StepStatus::Singular && std::isfinite(out.sigma_min)) out.status = StepStatus::Ok;  // measured
  return out;
}

std::string HexapodTask::validate() const {
  if (std::string why = robot.validate(); !why.empty()) return "robot." + why;
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (!cMb.matrix().allFinite()) return "camera_pose: must be finite";
  if (std::string why = calibration_error.robotModel(robot).validate(); !why.empty())
    return "calibration_error: the controller's model is invalid: robot." + why;
  if (std::string why = calibration_error.lawModel(robot, camera, cMb).validate(); !why.empty())
    return "calibration_error: the controller's model is invalid: " + why;
  if (std::string why = controller.validate(); !why.empty()) return "controller." + why;
  if (!(joint_rate_hz > 0.0) || !std::isfinite(joint_rate_hz)) return "simulation.joint_rate_hz: must be > 0";
  if (!(camera_rate_hz > 0.0) || camera_rate_hz > joint_rate_hz)
    return "simulation.camera_rate_hz: must be > 0 and at most joint_rate_hz";
  if (!(edge_noise_max_rad >= 0.0) || !std::isfinite(edge_noise_max_rad))
    return "simulation.edge_noise_deg: must be >= 0";
  if (!(min_visible_px >= 0.0) || !std::isfinite(min_visible_px)) return "simulation.min_visible_px: must be >= 0";
  if (!(max_leg_speed >= 0.0) || !std::isfinite(max_leg_speed))
    return "controller.max_leg_speed_mm_s: must be >= 0";
  if (max_leg_speed > robot.qdot_max * (1.0 + 1e-12))
    return "controller.max_leg_speed_mm_s: " + formatNumber(max_leg_speed * 1e3) +
           " mm/s is above the actuators' limit robot.max_leg_speed_mm_s = " + formatNumber(robot.qdot_max * 1e3) +
           " (the robot would refuse the command)";
  if (!(warn_sigma >= 0.0) || !std::isfinite(warn_sigma)) return "controller.warn_sigma: must be >= 0";
  if (calibrate_base_poses < 0 || calibrate_base_poses == 1 || calibrate_base_poses > 10000)
    return "controller.calibrate_base_poses: must be 0 (off) or 2 to 10000";
  if (calibrate_base_poses > 0 && control == HexapodControl::JointSpace)
    return "controller.calibrate_base_poses: only used by leg_direction and edge_normal";
  if (std::string why = stop.validate(); !why.empty()) return "stop." + why;
  if (!stop.hasTolerance()) return "stop.feature_error: must be > 0";
  if (!std::isfinite(stop.max_time_s)) return "stop.max_time_s: must be finite";
  if (!(tail_s > 0.0)) return "report.tail_s: must be > 0";
  if (vision == VisionMode::Images) {
    if (edge_noise_max_rad > 0.0)
      return "simulation.edge_noise_deg: the rotation noise model is for vision: geometric; with vision: images "
             "the noise comes from the image (rendering.noise_std_grey)";
    if (control == HexapodControl::JointSpace) return "vision: images: the joint-space controller reads no image";
    if (std::string why = render.validate(); !why.empty()) return "rendering." + why;
    if (std::string why = extraction.validate(); !why.empty()) return "extraction." + why;
  }
  for (const Pose* which : {&start, &goal}) {
    const std::string field = which == &start ? "start" : "goal";
    if (!which->matrix().allFinite()) return field + ": must be finite";
    std::string why;
    if (hexapodReach(robot, *which, nullptr, &why) != HexapodReach::Ok) return field + ": not reachable: " + why;
    const std::array<RodImage, 6> imgs = hexapodLegImages(robot, camera, cMb, *which);
    int visible = 0;
    for (const RodImage& img : imgs) visible += img.exists && img.visible_px >= min_visible_px;
    if (visible == 0) {
      const Pose bMc = cMb.inverse();
      const Vector3d z = bMc.linear().col(2);
      return "camera_pose: no leg is visible from this camera at the " + field + " (the camera is at (" +
             formatNumber(bMc.translation().x() * 1e3) + ", " + formatNumber(bMc.translation().y() * 1e3) + ", " +
             formatNumber(bMc.translation().z() * 1e3) + ") mm in the base frame, looking along (" +
             formatNumber(z.x(), 3) + ", " + formatNumber(z.y(), 3) + ", " + formatNumber(z.z(), 3) +
             "); camera_pose is cMb, the base in the camera frame, unless it says frame: bMc)";
    }
    if (control == HexapodControl::LegIbvs)
      for (int i = 0; i < 6; ++i) {
        const RodImage& img = imgs[static_cast<std::size_t>(i)];
        const std::string leg = "leg " + std::to_string(i + 1);
        if (!img.exists) return field + ": the camera is inside " + leg + " (no edges)";
        if (img.visible_px < min_visible_px)
          return field + ": " + leg + " is not visible (" + formatNumber(img.visible_px) +
                 " px of it in the image, at least simulation.min_visible_px = " + formatNumber(min_visible_px) +
                 " needed; the law needs every leg's direction, also of legs its error does not use)";
      }
  }
  if (control == HexapodControl::LegIbvs && controller.min_sigma > 0.0)
    for (const Pose* which : {&start, &goal}) {
      const HexapodConditioning c = hexapodConditioning(robot, camera, cMb, controller, *which, min_visible_px);
      if (c.status == StepStatus::Ok && c.sigma_min < controller.min_sigma)
        return std::string(which == &start ? "start" : "goal") +
               ": at a singularity of the hidden robot of the observed legs (" + legList(controller.legs) +
               "): sigma_min of the stacked matrix is " + formatNumber(c.sigma_min, 3) +
               ", below controller.min_sigma = " + formatNumber(controller.min_sigma, 3);
    }
  return {};
}

std::vector<HiddenRobotSearchResult> searchHiddenRobotSingularities(const HexapodTask& task,
                                                                     const HiddenRobotSearchSettings& settings) {
  if (const std::string why = task.validate(); !why.empty()) throw InvalidArgument(why);
  if (settings.samples < 1 || settings.samples > 10000000)
    throw InvalidArgument("hidden-robot search: samples must be in 1..1e7");
  if (!settings.translation_m.allFinite() || (settings.translation_m.array() < 0.0).any() ||
      !settings.rotation_rad.allFinite() || (settings.rotation_rad.array() < 0.0).any())
    throw InvalidArgument("hidden-robot search: the sampling box must be finite and >= 0");
  // The samples: reachable poses around home with every edge visible (shared by all choices).
  std::mt19937_64 rng(settings.seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<Pose> poses;
  poses.reserve(static_cast<std::size_t>(settings.samples));
  const HexapodLawSettings all_legs = [&] {
    HexapodLawSettings s = task.controller;
    s.legs.fill(true);
    return s;
  }();
  long attempts = 0;
  while (static_cast<long>(poses.size()) < settings.samples && attempts < 100 * settings.samples) {
    ++attempts;
    const Vector3d dt(U(rng) * settings.translation_m.x(), U(rng) * settings.translation_m.y(),
                      U(rng) * settings.translation_m.z());
    const Vector3d dr(U(rng) * settings.rotation_rad.x(), U(rng) * settings.rotation_rad.y(),
                      U(rng) * settings.rotation_rad.z());
    Pose bMp = task.robot.home;
    bMp.translation() += dt;
    bMp.linear() = expSO3(dr) * task.robot.home.linear();
    if (hexapodReach(task.robot, bMp) != HexapodReach::Ok) continue;
    if (hexapodConditioning(task.robot, task.camera, task.cMb, all_legs, bMp, task.min_visible_px).status ==
        StepStatus::FeatureLost)
      continue;
    poses.push_back(bMp);
  }
  std::vector<HiddenRobotSearchResult> out;
  for (int mask = 0; mask < 64; ++mask) {
    if (std::popcount(static_cast<unsigned>(mask)) < 3) continue;
    HexapodLawSettings s = task.controller;
    for (int i = 0; i < 6; ++i) s.legs[static_cast<std::size_t>(i)] = ((mask >> i) & 1) != 0;
    HiddenRobotSearchResult r;
    r.legs = s.legs;
    auto sigmaAt = [&](const Pose& bMp) {
      const HexapodConditioning c = hexapodConditioning(task.robot, task.camera, task.cMb, s, bMp, task.min_visible_px);
      return c.status == StepStatus::Ok ? c.sigma_min : kInf;
    };
    for (const Pose& bMp : poses) {
      const double sg = sigmaAt(bMp);
      if (!(sg >= r.sampled_min_sigma)) {  // also the first (NaN)
        r.sampled_min_sigma = sg;
        r.bMp = bMp;
      }
    }
    // Pattern search: steps of 20 mm and 60 mrad along each axis of the base-frame twist, halved
    // when no step lowers sigma_min, staying reachable and in view.
    r.min_sigma = r.sampled_min_sigma;
    double step = 0.02;
    for (int it = 0; it < settings.refine_iterations && step > 1e-7 && r.min_sigma > 0.0; ++it) {
      bool improved = false;
      for (int d = 0; d < 6; ++d)
        for (int sign = -1; sign <= 1; sign += 2) {
          Vector6d xi = Vector6d::Zero();
          xi(d) = sign * step * (d < 3 ? 1.0 : 3.0);
          Pose trial = r.bMp;
          trial.translation() += xi.head<3>();
          trial.linear() = expSO3(xi.tail<3>()) * r.bMp.linear();
          if (hexapodReach(task.robot, trial) != HexapodReach::Ok) continue;
          const double sg = sigmaAt(trial);
          if (sg < r.min_sigma) {
            r.min_sigma = sg;
            r.bMp = trial;
            improved = true;
          }
        }
      if (!improved) step *= 0.5;
    }
    if (!poses.empty())
      r.condition = hexapodConditioning(task.robot, task.camera, task.cMb, s, r.bMp, task.min_visible_px).condition;
    out.push_back(r);
  }
  return out;
}

namespace {
/// Reachable poses around home with every edge visible from (camera, cMb), deterministic.
std::vector<Pose> sampleWorkspace(const HexapodTask& task, const HiddenRobotSearchSettings& settings) {
  std::mt19937_64 rng(settings.seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<Pose> poses;
  poses.reserve(static_cast<std::size_t>(settings.samples));
  long attempts = 0;
  while (static_cast<long>(poses.size()) < settings.samples && attempts < 100 * settings.samples) {
    ++attempts;
    const Vector3d dt(U(rng) * settings.translation_m.x(), U(rng) * settings.translation_m.y(),
                      U(rng) * settings.translation_m.z());
    const Vector3d dr(U(rng) * settings.rotation_rad.x(), U(rng) * settings.rotation_rad.y(),
                      U(rng) * settings.rotation_rad.z());
    Pose bMp = task.robot.home;
    bMp.translation() += dt;
    bMp.linear() = expSO3(dr) * task.robot.home.linear();
    if (hexapodReach(task.robot, bMp) == HexapodReach::Ok) poses.push_back(bMp);
  }
  return poses;
}

/// The camera at position (base frame) looking at `target`, its x axis horizontal.
Pose lookAt(const Vector3d& position, const Vector3d& target) {
  const Vector3d z = (target - position).normalized();
  Vector3d x = Vector3d::UnitY().cross(z);
  if (x.norm() < 1e-9) x = Vector3d::UnitX();
  x.normalize();
  const Vector3d y = z.cross(x);
  Pose bMc = Pose::Identity();
  bMc.linear().col(0) = x;
  bMc.linear().col(1) = y;
  bMc.linear().col(2) = z;
  bMc.translation() = position;
  return bMc.inverse();
}
}  // namespace

std::vector<CameraPlacement> searchCameraPlacement(const HexapodTask& task, long samples, unsigned long seed) {
  if (const std::string why = task.validate(); !why.empty()) throw InvalidArgument(why);
  if (samples < 1 || samples > 1000000) throw InvalidArgument("camera placement: samples must be in 1..1e6");
  HiddenRobotSearchSettings hs;
  hs.samples = samples;
  hs.seed = seed;
  const std::vector<Pose> poses = sampleWorkspace(task, hs);
  std::vector<CameraPlacement> out;
  for (int iz = -4; iz <= 3; ++iz)
    for (double x : {-0.2, 0.0, 0.2})
      for (double y : {-0.2, 0.0, 0.2}) {
        CameraPlacement c;
        c.position_b_m = Vector3d(x, y, 0.1 * iz);
        c.cMb = lookAt(c.position_b_m, task.robot.home.translation());
        c.min_sigma = kInf;
        c.min_visible_px = kInf;
        for (const Pose& bMp : poses) {
          for (const RodImage& img : hexapodLegImages(task.robot, task.camera, c.cMb, bMp))
            c.min_visible_px = std::min(c.min_visible_px, img.exists ? img.visible_px : 0.0);
          const HexapodConditioning k =
              hexapodConditioning(task.robot, task.camera, c.cMb, task.controller, bMp, task.min_visible_px);
          if (k.status != StepStatus::Ok) {
            c.every_edge_visible = false;
            break;
          }
          c.min_sigma = std::min(c.min_sigma, k.sigma_min);
        }
        // Eligible: every edge visible at every sample, with a margin of 3 min_visible_px (room for an
        // image tracker's window).
        if (c.min_visible_px < 3.0 * task.min_visible_px) c.every_edge_visible = false;
        if (!c.every_edge_visible) c.min_sigma = kNaN;
        out.push_back(c);
      }
  std::stable_sort(out.begin(), out.end(), [](const CameraPlacement& a, const CameraPlacement& b) {
    if (a.every_edge_visible != b.every_edge_visible) return a.every_edge_visible;
    return a.every_edge_visible && a.min_sigma > b.min_sigma;
  });
  return out;
}

namespace {
/// The base joints calibrated from noisy images of the legs at `poses` random reachable poses with
/// every edge visible (the true robot, observed by the true camera; nothing else is read).
BaseJointCalibration calibrateFromLegImages(const HexapodTask& task, const HexapodLawModel& law_model) {
  HiddenRobotSearchSettings hs;
  hs.samples = 4 * task.calibrate_base_poses;
  hs.seed = task.seed ^ 0xCA11B7A7EULL;
  const std::vector<Pose> candidates = sampleWorkspace(task, hs);
  KinematicHexapod at(task.robot, task.robot.home, task.joint_rate_hz);
  HexapodCameraSettings cs;
  cs.camera = task.camera;
  cs.cMb = task.cMb;
  cs.min_visible_px = task.min_visible_px;
  cs.noise_max_rad = task.edge_noise_max_rad;
  cs.seed = task.seed ^ 0x5EED0CA1ULL;
  HexapodEdgeCamera camera(cs, at);
  const Matrix3d K = law_model.camera.K();
  std::vector<std::array<LegLine, 6>> lines;
  Measurements m(0, kHexapodEdges);
  for (const Pose& bMp : candidates) {
    if (static_cast<long>(lines.size()) == task.calibrate_base_poses) break;
    camera.observe(bMp, task.edge_noise_max_rad, m);
    std::array<LegLine, 6> pose;
    bool ok = true;
    for (int i = 0; i < 6 && ok; ++i) {
      const auto a = static_cast<std::size_t>(2 * i), b = a + 1;
      ok = m.line_status[a] == FeatureStatus::Ok && m.line_status[b] == FeatureStatus::Ok &&
           legLineFromEdges(cameraNormal(K, m.lines.col(static_cast<Eigen::Index>(a))),
                            cameraNormal(K, m.lines.col(static_cast<Eigen::Index>(b))), law_model.leg_radius, 1e-6,
                            pose[static_cast<std::size_t>(i)]) == StepStatus::Ok;
    }
    if (ok) lines.push_back(pose);
  }
  if (static_cast<long>(lines.size()) < task.calibrate_base_poses)
    throw InvalidArgument("controller.calibrate_base_poses: only " + std::to_string(lines.size()) + " of " +
                          std::to_string(task.calibrate_base_poses) +
                          " calibration poses with every edge visible were found around home");
  const BaseJointCalibration cal = calibrateBaseJoints(lines);
  if (cal.status != StepStatus::Ok)
    throw InvalidArgument("controller.calibrate_base_poses: the base joints cannot be calibrated from these poses (" +
                          std::string(toString(cal.status)) + ")");
  return cal;
}
}  // namespace

RunResult runHexapod(const HexapodTask& task, const RunControl& control) {
  if (const std::string why = task.validate(); !why.empty()) throw InvalidArgument(why);
  const HexapodModel model_robot = task.calibration_error.robotModel(task.robot);
  HexapodLawModel law_model = task.calibration_error.lawModel(task.robot, task.camera, task.cMb);
  // The model's camera pose (for the tracker's prediction and the diagnostics), whatever the law
  // is given.
  const Pose model_cMb = law_model.cMb;
  std::optional<BaseJointCalibration> base_cal;
  if (task.calibrate_base_poses > 0) {
    // The law's base joints from the images: in the camera frame, so its cMb is the identity.
    base_cal = calibrateFromLegImages(task, law_model);
    law_model.base_points = base_cal->c_b;
    law_model.cMb = Pose::Identity();
  }
  const bool joint_space = task.control == HexapodControl::JointSpace;

  KinematicHexapod robot(task.robot, task.start, task.joint_rate_hz);
  HexapodCameraSettings cs;
  cs.camera = task.camera;
  cs.cMb = task.cMb;
  cs.cycles_per_frame = task.cyclesPerFrame();
  cs.min_visible_px = task.min_visible_px;
  cs.noise_max_rad = task.edge_noise_max_rad;
  cs.seed = task.seed;
  const bool images = task.vision == VisionMode::Images;
  std::optional<HexapodEdgeCamera> edge_camera;
  std::optional<RenderedHexapodCamera> rendered;
  std::optional<HexapodEdgeExtractor> tracker;
  PassThroughExtractor pass(0, kHexapodEdges);
  // Where the operator believes the platform is: the model's forward kinematics of the leg lengths
  // the actuators report (no oracle), from the model's home.
  auto believedPose = [&](const LegVector& q) {
    const HexapodFkResult fk = hexapodForwardKinematics(model_robot, q, model_robot.home);
    if (fk.status != HexapodFkStatus::Converged)
      throw InvalidArgument("vision: images: the model's forward kinematics of the reported leg lengths " +
                            std::string(toString(fk.status)) + ": the tracker cannot be initialised");
    return fk.bMp;
  };
  if (images) {
    rendered.emplace(cs, task.render.atResolutionOf(cs.camera), robot);
    tracker.emplace(model_robot, law_model.camera, model_cMb, task.extraction);
    tracker->initialiseAt(believedPose(robot.q()));
  } else {
    edge_camera.emplace(cs, robot);
  }
  CameraSource& camera = images ? static_cast<CameraSource&>(*rendered) : *edge_camera;
  FeatureExtractor& extractor = images ? static_cast<FeatureExtractor&>(*tracker) : pass;

  std::optional<HexapodController> leg_ctl;
  std::optional<HexapodJointController> joint_ctl;
  const LegVector q_goal_true = hexapodLegs(task.robot, task.goal).q;
  if (joint_space) {
    // The goal's leg lengths from the MODEL (its platform points included).
    joint_ctl.emplace(hexapodLegs(model_robot, task.goal).q, task.controller.lambda, task.legSpeedLimit(),
                      task.speed_limit);
  } else {
    leg_ctl.emplace(law_model, task.controller, task.legSpeedLimit(), task.speed_limit);
    // The desired edges: the true robot at the goal, noise-free (teach by showing); with images,
    // extracted from an image taken there, the tracker initialised where the model puts the
    // platform for the leg lengths the actuators reported at the goal.
    KinematicHexapod at_goal(task.robot, task.goal, task.joint_rate_hz);
    HexapodCameraSettings gs = cs;
    gs.noise_max_rad = 0.0;
    Measurements desired(0, kHexapodEdges);
    if (images) {
      RenderedHexapodCamera teach_camera(gs, task.render.atResolutionOf(cs.camera), at_goal);
      HexapodEdgeExtractor teach(model_robot, law_model.camera, model_cMb, task.extraction);
      Frame goal_frame;
      teach_camera.renderAt(task.goal, 0.0, goal_frame);
      teach.initialiseAt(believedPose(at_goal.q()));
      teach.extract(goal_frame, desired);
      for (int k = 0; k < kHexapodEdges; ++k)
        if (desired.line_status[static_cast<std::size_t>(k)] != FeatureStatus::Ok)
          throw InvalidArgument("goal: edge " + std::to_string(k % 2 + 1) + " of leg " + std::to_string(k / 2 + 1) +
                                " could not be found in the goal image");
      if (control.frames) {
        Image ov;
        fromMat(teach.overlay(toMat(goal_frame.image)), ov);
        control.frames->frame(-1, 0.0, goal_frame.image, ov);
      }
    } else {
      HexapodEdgeCamera goal_camera(gs, at_goal);
      goal_camera.observe(task.goal, 0.0, desired);
    }
    leg_ctl->setDesired(desired);
  }
  Controller& ctl = joint_space ? static_cast<Controller&>(*joint_ctl) : *leg_ctl;
  ServoLoop loop(robot, camera, extractor);
  HexapodRecorder rec(task, robot, leg_ctl ? &*leg_ctl : nullptr, joint_ctl ? &*joint_ctl : nullptr, model_robot,
                      model_cMb, loop.frame());
  if (images) rec.watchExtraction(&*tracker, control.frames);
  LoopRun run;
  run.controller = &ctl;
  run.stop = task.stop;
  run.observer = &rec;
  run.interrupt = control.interrupt;
  const LegVector q_start = robot.q();
  const LoopResult lr = loop.run(run);

  const double t_end = rec.samples_.empty() ? 0.0 : rec.samples_.back().t;
  I4rTail tail;
  for (const auto& sm : rec.samples_)
    if (sm.t >= t_end - task.tail_s - 1e-12) {
      tail.tx_mm = std::max(tail.tx_mm, std::abs(sm.ex));
      tail.ty_mm = std::max(tail.ty_mm, std::abs(sm.ey));
      tail.tz_mm = std::max(tail.tz_mm, std::abs(sm.ez));
      tail.theta_deg = std::max(tail.theta_deg, std::abs(sm.erot));
    }
  tail.start_s = std::max(0.0, t_end - task.tail_s);
  tail.end_s = t_end;

  const double frame_dt = static_cast<double>(task.cyclesPerFrame()) * robot.dt();
  RunResult res;
  res.trajectory = std::move(rec.log_);
  RunSummary& s = res.summary;
  s.scenario = task.name;
  s.kind = "hexapod";
  s.status = lr.status;
  s.last_step = rec.last_;
  s.iterations = rec.frame_index_;
  s.sim_time_s = static_cast<double>(rec.frame_index_) * frame_dt;
  s.seed = task.seed;
  s.max_condition = std::isnan(rec.max_cond_) ? 0.0 : rec.max_cond_;
  s.final_feature_error = rec.error_norm_;
  if (lr.status != RunStatus::Converged) {
    s.message = lr.message;
    if (!robot.lastRefusal().empty()) s.message += ": " + robot.lastRefusal();
    if (leg_ctl && leg_ctl->law().lastStatus() == StepStatus::Singular && task.controller.min_sigma > 0.0 &&
        leg_ctl->law().sigmaMin() < task.controller.min_sigma)
      s.message += ": near a singularity of the hidden robot of the observed legs (" + legList(task.controller.legs) +
                   "): sigma_min of the stacked matrix " + formatNumber(leg_ctl->law().sigmaMin(), 3) +
                   " < controller.min_sigma = " + formatNumber(task.controller.min_sigma, 3);
  }
  const Pose& bMp = robot.bMp();
  const Vector3d dp = bMp.translation() - task.goal.translation();
  s.final_position_error_m = dp.norm();
  s.final_rotation_error_deg = rotationAngle(task.goal.linear().transpose() * bMp.linear()) * kDegPerRad;
  HexapodRunDetails d;
  d.camera_rate_hz = 1.0 / frame_dt;
  d.joint_rate_hz = task.joint_rate_hz;
  d.controller = hexapodControllerName(task);
  d.legs = task.controller.legs;
  d.edges_per_leg = task.controller.edges_per_leg;
  d.edge_noise_max_deg = task.edge_noise_max_rad * kDegPerRad;
  d.first_converged_s = lr.first_converged_s;
  d.final_position_error_mm = dp * 1e3;
  d.tail = tail;
  d.min_sigma = rec.min_sigma_;
  d.final_sigma = rec.final_sigma_;
  d.max_condition = rec.max_cond_;
  d.max_u_reconstruction_error_deg = rec.u_err_max_;
  if (!joint_space) d.final_leg_length_consistency_mm = rec.legLengthConsistencyMm();
  d.final_leg_length_error_mm = (robot.q() - q_goal_true).cwiseAbs().maxCoeff() * 1e3;
  d.wrong_pose_detected = !joint_space && lr.status == RunStatus::Converged &&
                          d.final_leg_length_error_mm > HexapodRunDetails::wrong_pose_tolerance_mm;
  if (d.wrong_pose_detected)
    s.message = "the leg errors vanished but the actuators report leg lengths up to " +
                formatNumber(d.final_leg_length_error_mm, 4) + " mm from those taught at the goal: the platform is in " +
                "another assembly mode of the hidden robot of the observed legs (" + legList(task.controller.legs) + ")";
  d.base_calibration_poses = task.calibrate_base_poses;
  if (base_cal) {
    d.base_calibration_max_error_mm = 0.0;
    d.base_calibration_rms_mm = 0.0;
    for (std::size_t i = 0; i < 6; ++i) {
      d.base_calibration_max_error_mm =
          std::max(d.base_calibration_max_error_mm, (base_cal->c_b[i] - task.cMb * task.robot.base_points[i]).norm() * 1e3);
      d.base_calibration_rms_mm = std::max(d.base_calibration_rms_mm, base_cal->rms_m[i] * 1e3);
    }
  }
  d.images = images;
  if (images) {
    d.max_extraction_error_deg = rec.extraction_max_;
    d.edge_reinitialisations = tracker->reinitialisations();
  }
  d.q_start_m = q_start;
  d.q_final_m = robot.q();
  d.q_goal_m = q_goal_true;
  d.speed_limited_fraction = rec.updates_ > 0 ? static_cast<double>(rec.speed_limited_) / static_cast<double>(rec.updates_) : 0.0;
  s.hexapod = d;
  return res;
}

}  // namespace vservo
