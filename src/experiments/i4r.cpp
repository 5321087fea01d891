#include "vservo/experiments/i4r.hpp"

#include <cmath>
#include <numbers>
#include <optional>

#include <opencv2/imgproc.hpp>

#include "fault_seam.hpp"
#include "vservo/control/leg_edge_controller.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/features/cylinder_edge.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/simulation/i4r_robot.hpp"
#include "vservo/simulation/rod_cameras.hpp"
#include "vservo/vision/opencv_image.hpp"
#include "vservo/vision/rod_edge_extractor.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {

std::string edgeName(int idx) {
  const int leg = idx / 4, rodj = (idx / 2) % 2, e = idx % 2;
  return "edge " + std::to_string(e + 1) + " of rod " + std::to_string(rodj + 1) + " of leg " +
         std::to_string(leg + 1);
}

/// Sends a frame and its overlay to the sink.
void sendFrame(FrameSink* sink, long index, double t, const Image& image, const cv::Mat& overlay) {
  if (!sink) return;
  Image ov;
  fromMat(overlay, ov);
  sink->frame(index, t, image, ov);
}

/// The trajectory rows and the run's statistics.
class I4rRecorder final : public LoopObserver {
 public:
  I4rRecorder(const I4rTask& task, const KinematicI4r& robot, const LegEdgeController& ctl,
              const std::array<RodImage, 8>& imgs, const RodEdgeExtractor* extractor, const Frame& frame,
              FrameSink* sink)
      : task_(task), robot_(robot), ctl_(ctl), imgs_(imgs), extractor_(extractor), frame_(frame), sink_(sink),
        rods_(task.controller.rods == RodsUsed::Both ? 2 : 1), n_edges_(task.controller.edgesUsed()) {
    std::vector<std::string> cols = {"time_s", "iteration"};
    for (int k = 0; k < n_edges_; ++k) {
      const int idx = ctl.law().usedEdge(k);
      cols.push_back("eTe_leg" + std::to_string(idx / 4 + 1) + "_rod" + std::to_string((idx / 2) % 2 + 1) +
                     "_edge" + std::to_string(idx % 2 + 1));
    }
    for (const char* c : {"feature_error", "ex_mm", "ey_mm", "ez_mm", "etheta_deg", "E_x_m", "E_y_m",
                          "E_z_m", "theta_rad", "q1_rad", "q2_rad", "q3_rad", "q4_rad", "qd1_rad_s",
                          "qd2_rad_s", "qd3_rad_s", "qd4_rad_s", "Vx_m_s", "Vy_m_s", "Vz_m_s", "wz_rad_s",
                          "condition", "u_error_deg", "B_error_mm", "min_visible_fraction", "edges_lost",
                          "extraction_error_deg_max"})
      cols.emplace_back(c);
    log_ = TrajectoryLog(cols);
    const double frame_dt = static_cast<double>(task.cyclesPerFrame()) / task.joint_rate_hz;
    const long max_frames = static_cast<long>(std::ceil(task.stop.max_time_s / frame_dt));
    log_.reserve(static_cast<std::size_t>(max_frames + 2));
    samples_.reserve(static_cast<std::size_t>(max_frames + 2));
  }

  void onCycle(const CycleInfo& c) override {
    if (!c.new_frame && !c.stop) return;
    const double t = c.new_frame ? frame_.capture_time_s : c.time_s;
    if (c.new_frame) {
      frame_index_ = frame_.index;
      frame_time_ = t;
      frame_cycle_ = c.cycle;
    }
    const Measurements& m = *c.measurements;
    double extraction_err = kNaN, edges_lost = kNaN;
    if (extractor_ && c.new_frame) {
      edges_lost = extractor_->lostEdges();
      extraction_err = 0.0;
      const Matrix3d K_true = task_.camera.K();
      for (int k = 0; k < n_edges_; ++k) {
        const int idx = ctl_.law().usedEdge(k);
        if (m.line_status[static_cast<std::size_t>(idx)] != FeatureStatus::Ok) continue;
        const RodImage& truth = imgs_[static_cast<std::size_t>(idx / 2)];
        if (!truth.exists) continue;
        const Vector3d a = truth.n[idx % 2], b = cameraNormal(K_true, m.lines.col(idx));
        extraction_err = std::max(extraction_err, std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad);
      }
      extraction_max_ = std::max(extraction_max_, extraction_err);
      if (sink_) sendFrame(sink_, frame_.index, t, frame_.image, extractor_->overlay(toMat(frame_.image)));
    }
    const StepStatus st = c.control_ran ? c.control : StepStatus::Ok;
    last_ = st;
    const bool law_ok = c.control_ran && ctl_.lawOk();
    error_norm_ = law_ok ? ctl_.law().error().norm() : kNaN;
    const Vector4d V = c.stop ? Vector4d::Zero() : ctl_.reducedTwist();
    const JointVector4& q = robot_.q();
    const I4rPose& pose = robot_.pose();

    // Diagnostics against the truth (never given to the controller).
    double u_err = kNaN, B_err = kNaN, min_vis = 1.0;
    if (law_ok) {
      cond_max_ = std::max(cond_max_, ctl_.law().inverseReport().condition);
      u_err = 0.0;
      B_err = 0.0;
      const Matrix3d cRb = task_.cMb.linear();
      for (int i = 0; i < 4; ++i) {
        const Rod r = rod(task_.robot, i, 0, q(i), pose);
        const Vector3d u_true = cRb * (r.B - r.A).normalized();
        const Vector3d B_true = task_.cMb * r.B;
        u_err = std::max(u_err, std::atan2(u_true.cross(ctl_.law().reconstruction().u[i]).norm(),
                                           u_true.dot(ctl_.law().reconstruction().u[i])) * kDegPerRad);
        B_err = std::max(B_err, (B_true - ctl_.law().reconstruction().B1[i]).norm() * 1e3);
      }
      u_err_max_ = std::max(u_err_max_, u_err);
      B_err_max_ = std::max(B_err_max_, B_err);
    }
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < rods_; ++j) min_vis = std::min(min_vis, imgs_[static_cast<std::size_t>(2 * i + j)].visible_fraction);

    const Vector3d dE = (pose.E - task_.goal.E) * 1e3;
    const double dth = (pose.theta - task_.goal.theta) * kDegPerRad;
    samples_.push_back({t, dE.x(), dE.y(), dE.z(), dth});
    double* row = log_.addRow(toString(st));
    std::size_t col = 0;
    row[col++] = t;
    row[col++] = static_cast<double>(frame_index_);
    for (int k = 0; k < n_edges_; ++k) row[col++] = law_ok ? ctl_.law().edgeError(k) : kNaN;
    row[col++] = error_norm_;
    row[col++] = dE.x(), row[col++] = dE.y(), row[col++] = dE.z(), row[col++] = dth;
    row[col++] = pose.E.x(), row[col++] = pose.E.y(), row[col++] = pose.E.z(), row[col++] = pose.theta;
    for (int i = 0; i < 4; ++i) row[col++] = q(i);
    for (int i = 0; i < 4; ++i) row[col++] = c.command->value(i);
    for (int i = 0; i < 4; ++i) row[col++] = V(i);
    row[col++] = law_ok ? ctl_.law().inverseReport().condition : kNaN;
    row[col++] = u_err;
    row[col++] = B_err;
    row[col++] = min_vis;
    row[col++] = edges_lost;
    row[col++] = extraction_err;
  }

  void onRobotStep(const CycleInfo& c) override {
    if (c.robot_status == StepStatus::Ok) return;
    // The final row: the state where the robot stopped, a zero command, nothing measured.
    last_ = c.robot_status;
    const I4rPose& pose = robot_.pose();
    const JointVector4& q = robot_.q();
    double* r2 = log_.addRow(toString(c.robot_status));
    for (std::size_t k = 0; k < log_.columns().size(); ++k) r2[k] = kNaN;
    r2[0] = frame_time_ + static_cast<double>(c.cycle - frame_cycle_) * robot_.dt();
    r2[1] = static_cast<double>(frame_index_ + 1);
    const Vector3d dE2 = (pose.E - task_.goal.E) * 1e3;
    std::size_t c2 = log_.columnIndex("ex_mm");
    r2[c2++] = dE2.x(), r2[c2++] = dE2.y(), r2[c2++] = dE2.z(), r2[c2++] = (pose.theta - task_.goal.theta) * kDegPerRad;
    r2[c2++] = pose.E.x(), r2[c2++] = pose.E.y(), r2[c2++] = pose.E.z(), r2[c2++] = pose.theta;
    for (int i = 0; i < 4; ++i) r2[c2++] = q(i);
    for (int i = 0; i < 4; ++i) r2[c2++] = 0.0;  // qd
    for (int i = 0; i < 4; ++i) r2[c2++] = 0.0;  // V
  }

  struct TailSample {
    double t, ex, ey, ez, eth;
  };
  TrajectoryLog log_;
  std::vector<TailSample> samples_;
  double error_norm_ = kNaN;
  double cond_max_ = 0.0, u_err_max_ = 0.0, B_err_max_ = 0.0, extraction_max_ = 0.0;
  long frame_index_ = 0;
  double frame_time_ = 0.0;
  long frame_cycle_ = 0;
  StepStatus last_ = StepStatus::Ok;

 private:
  const I4rTask& task_;
  const KinematicI4r& robot_;
  const LegEdgeController& ctl_;
  const std::array<RodImage, 8>& imgs_;
  const RodEdgeExtractor* extractor_;
  const Frame& frame_;
  FrameSink* sink_;
  int rods_;
  int n_edges_;
};
}  // namespace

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
  if (std::string why = stop.validate(); !why.empty()) return "stop." + why;
  if (!stop.hasTolerance()) return "stop.feature_error: must be > 0";
  if (!std::isfinite(stop.max_time_s)) return "stop.max_time_s: must be finite";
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
    if (ik == IkStatus::OutsideJointLimits) {
      for (int i = 0; i < 4; ++i)
        if (q(i) < robot.q_min || q(i) > robot.q_max)
          return field + ": joint " + std::to_string(i + 1) + " would be at " + formatNumber(q(i) * kDegPerRad) +
                 " deg, outside the joint range [" + formatNumber(robot.q_min * kDegPerRad) + ", " +
                 formatNumber(robot.q_max * kDegPerRad) + "] deg";
    }
    const int rods = controller.rods == RodsUsed::Both ? 2 : 1;
    // No rod in view at all is the camera's fault (its pose, its frame or its units), not the
    // start's or the goal's.
    int visible = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 2; ++j) {
        const RodImage img = imageRod(robot, camera, cMb, i, j, q(i), *which);
        visible += img.exists && img.visible_px >= min_visible_px;
      }
    if (visible == 0) {
      const Pose bMc = cMb.inverse();
      const Vector3d z_b = bMc.linear().col(2);
      return "camera_pose: no rod is visible from this camera at the " + field + " (the camera is at (" +
             formatNumber(bMc.translation().x() * 1e3) + ", " + formatNumber(bMc.translation().y() * 1e3) + ", " +
             formatNumber(bMc.translation().z() * 1e3) + ") mm in the base frame, looking along (" +
             formatNumber(z_b.x(), 3) + ", " + formatNumber(z_b.y(), 3) + ", " + formatNumber(z_b.z(), 3) +
             "); camera_pose is cMb, the base in the camera frame, unless it says frame: bMc)";
    }
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < rods; ++j) {
        const RodImage img = imageRod(robot, camera, cMb, i, j, q(i), *which);
        const std::string rodname = "rod " + std::to_string(j + 1) + " of leg " + std::to_string(i + 1);
        if (!img.exists) return field + ": the camera is inside " + rodname + " (no edges)";
        if (img.visible_px < min_visible_px)
          return field + ": " + rodname + " is not visible (" + formatNumber(img.visible_px) +
                 " px of it in the image, at least simulation.min_visible_px = " + formatNumber(min_visible_px) +
                 " needed)";
      }
  }
  return {};
}

long I4rTask::cyclesPerFrame() const { return std::max(1L, std::lround(joint_rate_hz / camera_rate_hz)); }

std::string checkI4rGoalImage(const I4rTask& task) {
  if (task.vision != VisionMode::Images) return {};
  if (const std::string why = task.validate(); !why.empty()) return why;
  const LegEdgeModel model = task.calibration_error.apply(task.robot, task.camera, task.cMb);
  const LegEdgeController ctl(model, task.controller, task.max_joint_speed, task.speed_limit);
  const int rods = task.controller.rods == RodsUsed::Both ? 2 : 1;
  JointVector4 q_goal;
  inverseKinematics(task.robot, task.goal, q_goal);
  KinematicI4r robot(task.robot, task.start, task.joint_rate_hz);
  RodCameraSettings cs;
  cs.camera = task.camera;
  cs.cMb = task.cMb;
  cs.cycles_per_frame = task.cyclesPerFrame();
  cs.min_visible_px = task.min_visible_px;
  cs.noise_max_rad = task.edge_noise_max_rad;
  cs.rods_with_noise = rods;
  cs.seed = task.seed;
  // As runI4r teaches the goal: the same image, the same extractor.
  RenderedRodCamera teach_camera(cs, task.render.atResolutionOf(cs.camera), robot);
  RodEdgeExtractor teach(model, task.extraction, rods);
  Frame goal_frame;
  Measurements desired(0, 16);
  teach_camera.renderAt(q_goal, task.goal, 0.0, goal_frame);
  teach.initialiseAt(task.goal);
  teach.extract(goal_frame, desired);
  for (int k = 0; k < task.controller.edgesUsed(); ++k) {
    const int idx = ctl.law().usedEdge(k);
    if (desired.line_status[static_cast<std::size_t>(idx)] != FeatureStatus::Ok)
      return "goal: " + edgeName(idx) + " could not be found in the goal image (rendered at " +
             std::to_string(task.camera.width) + " x " + std::to_string(task.camera.height) +
             " px: move the goal, the camera, or loosen extraction)";
  }
  return {};
}

RunResult runI4r(const I4rTask& task, const RunControl& control) {
  if (const std::string why = task.validate(); !why.empty()) throw InvalidArgument(why);
  const LegEdgeModel model = task.calibration_error.apply(task.robot, task.camera, task.cMb);
  LegEdgeController ctl(model, task.controller, task.max_joint_speed, task.speed_limit);
  const int rods = task.controller.rods == RodsUsed::Both ? 2 : 1;
  const int n_edges = task.controller.edgesUsed();
  const bool images = task.vision == VisionMode::Images;

  JointVector4 q_goal;
  inverseKinematics(task.robot, task.goal, q_goal);
  KinematicI4r robot(task.robot, task.start, task.joint_rate_hz);
  RodCameraSettings cs;
  cs.camera = task.camera;
  cs.cMb = task.cMb;
  cs.cycles_per_frame = task.cyclesPerFrame();
  cs.min_visible_px = task.min_visible_px;
  cs.noise_max_rad = task.edge_noise_max_rad;
  cs.rods_with_noise = rods;
  cs.seed = task.seed;

  // The desired edges: those of the true robot at the goal (teach by showing).
  Measurements desired(0, 16);
  std::optional<RodEdgeCamera> edge_camera;
  std::optional<RenderedRodCamera> rendered;
  std::optional<RodEdgeExtractor> tracker;
  std::optional<PassThroughExtractor> pass;
  if (images) {
    // Extracted from an image of the robot at the goal.
    RenderedRodCamera teach_camera(cs, task.render.atResolutionOf(cs.camera), robot);
    RodEdgeExtractor teach(model, task.extraction, rods);
    Frame goal_frame;
    teach_camera.renderAt(q_goal, task.goal, 0.0, goal_frame);
    teach.initialiseAt(task.goal);
    teach.extract(goal_frame, desired);
    for (int k = 0; k < n_edges; ++k) {
      const int idx = ctl.law().usedEdge(k);
      if (desired.line_status[static_cast<std::size_t>(idx)] != FeatureStatus::Ok)
        throw InvalidArgument("goal: " + edgeName(idx) + " could not be found in the goal image");
    }
    sendFrame(control.frames, -1, 0.0, goal_frame.image, teach.overlay(toMat(goal_frame.image)));
    rendered.emplace(cs, task.render.atResolutionOf(cs.camera), robot);
    tracker.emplace(model, task.extraction, rods);
    tracker->initialiseAt(task.start);
  } else {
    edge_camera.emplace(cs, robot);
    edge_camera->observe(q_goal, task.goal, 0.0, desired);
    pass.emplace(0, 16);
  }
  ctl.setDesired(desired);
  CameraSource& camera = images ? static_cast<CameraSource&>(*rendered) : *edge_camera;
  FeatureExtractor& extractor = images ? static_cast<FeatureExtractor&>(*tracker) : *pass;
  const std::array<RodImage, 8>& imgs = images ? rendered->rodImages() : edge_camera->rodImages();

  const detail::FaultInjection fault = detail::faultInjection();
  const bool faulty = fault.kind != detail::FaultInjection::Kind::None;
  detail::FaultyExtractor faulty_extractor(extractor, fault);
  detail::FaultyController faulty_ctl(ctl, fault);
  ServoLoop loop(robot, camera, faulty ? static_cast<FeatureExtractor&>(faulty_extractor) : extractor);
  I4rRecorder rec(task, robot, ctl, imgs, images ? &*tracker : nullptr, loop.frame(), control.frames);
  LoopRun run;
  run.controller = faulty ? static_cast<Controller*>(&faulty_ctl) : &ctl;
  run.stop = task.stop;
  run.observer = &rec;
  run.interrupt = control.interrupt;
  const LoopResult lr = loop.run(run);

  // Tail amplitudes (Table II): largest |error| over the last tail_s seconds.
  const double t_end = rec.samples_.empty() ? 0.0 : rec.samples_.back().t;
  I4rTail tail;
  for (const auto& sm : rec.samples_)
    if (sm.t >= t_end - task.tail_s - 1e-12) {
      tail.tx_mm = std::max(tail.tx_mm, std::abs(sm.ex));
      tail.ty_mm = std::max(tail.ty_mm, std::abs(sm.ey));
      tail.tz_mm = std::max(tail.tz_mm, std::abs(sm.ez));
      tail.theta_deg = std::max(tail.theta_deg, std::abs(sm.eth));
    }
  tail.start_s = std::max(0.0, t_end - task.tail_s);
  tail.end_s = t_end;

  const double frame_dt = static_cast<double>(task.cyclesPerFrame()) * robot.dt();
  RunResult res;
  res.trajectory = std::move(rec.log_);
  RunSummary& s = res.summary;
  s.scenario = task.name;
  s.kind = "i4r";
  s.status = lr.status;
  s.last_step = rec.last_;
  s.iterations = rec.frame_index_;
  s.sim_time_s = static_cast<double>(rec.frame_index_) * frame_dt;
  s.seed = task.seed;
  s.max_condition = rec.cond_max_;
  s.final_feature_error = rec.error_norm_;
  if (lr.status != RunStatus::Converged) s.message = lr.message;  // what the loop said (watchdog, a refusal)
  const I4rPose& pose = robot.pose();
  const Vector3d dE = pose.E - task.goal.E;
  s.final_position_error_m = dE.norm();
  s.final_rotation_error_deg = std::abs(pose.theta - task.goal.theta) * kDegPerRad;
  I4rRunDetails d;
  d.camera_rate_hz = 1.0 / frame_dt;
  d.joint_rate_hz = task.joint_rate_hz;
  d.error_frame = task.controller.error_frame == EdgeErrorFrame::Pixel ? "pixel" : "camera";
  d.rods_per_leg = rods;
  d.edge_noise_max_deg = task.edge_noise_max_rad * kDegPerRad;
  d.images = images;
  if (images) {
    d.max_extraction_error_deg = rec.extraction_max_;
    d.edge_reinitialisations = tracker->reinitialisations();
  }
  d.first_converged_s = lr.first_converged_s;
  d.final_position_error_mm = dE * 1e3;
  d.tail = tail;
  d.max_u_reconstruction_error_deg = rec.u_err_max_;
  d.max_B_reconstruction_error_mm = rec.B_err_max_;
  s.i4r = d;
  return res;
}

}  // namespace vservo
