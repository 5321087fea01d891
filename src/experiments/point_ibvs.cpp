#include "vservo/experiments/point_ibvs.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

#include "fault_seam.hpp"
#include "vservo/control/point_controllers.hpp"
#include "vservo/control/pose_controllers.hpp"
#include "vservo/geometry/homography.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/simulation/free_camera.hpp"
#include "vservo/simulation/point_camera.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {

std::string pointName(Eigen::Index i) { return "target point " + std::to_string(i + 1); }

/// The trajectory rows and the statistics of a run, from the loop's cycles.
class IbvsRecorder final : public LoopObserver {
 public:
  IbvsRecorder(const PointIbvsTask& task, const FreeCameraRobot& robot, const Controller& ctl,
               const Eigen::Matrix2Xd& xy_star)
      : task_(task), robot_(robot), ctl_(ctl), xy_star_(xy_star), n_(task.oP.cols()) {
    std::vector<std::string> cols = {"time_s", "iteration"};
    for (Eigen::Index i = 0; i < n_; ++i) {
      cols.push_back("x" + std::to_string(i + 1));
      cols.push_back("y" + std::to_string(i + 1));
    }
    for (Eigen::Index i = 0; i < n_; ++i) {
      cols.push_back("u" + std::to_string(i + 1) + "_px");
      cols.push_back("v" + std::to_string(i + 1) + "_px");
    }
    for (Eigen::Index i = 0; i < n_; ++i) cols.push_back("Z" + std::to_string(i + 1) + "_m");
    for (const char* c : {"feature_error", "feature_error_px_max", "cam_x_m", "cam_y_m", "cam_z_m", "cam_rx_rad",
                          "cam_ry_rad", "cam_rz_rad", "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s",
                          "wz_rad_s", "condition", "rank"})
      cols.emplace_back(c);
    log_ = TrajectoryLog(cols);
    const double max_rows = std::min(std::min(static_cast<double>(task.stop.max_iterations) + 1.0,
                                              std::ceil(task.stop.max_time_s / task.dt_s) + 1.0),
                                     2000000.0);
    log_.reserve(static_cast<std::size_t>(max_rows));
  }

  void onCycle(const CycleInfo& c) override {
    const Measurements& m = *c.measurements;
    const long k = c.stage_cycle;
    error_norm_ = 0.0;
    error_px_max_ = 0.0;
    for (Eigen::Index i = 0; i < n_; ++i) {
      const Vector2d d = m.xy.col(i) - xy_star_.col(i);
      error_norm_ += d.squaredNorm();
      error_px_max_ = std::max(error_px_max_, (m.uv.col(i) - task_.camera.imagePixel(xy_star_.col(i))).norm());
    }
    error_norm_ = std::sqrt(error_norm_);
    if (k == 0) initial_error_ = error_norm_;
    const StepStatus st = c.control_ran ? c.control : StepStatus::Ok;
    last_ = st;
    const InverseReport* rep = ctl_.inverseReport();
    if (st == StepStatus::Ok) cond_max_ = std::max(cond_max_, rep->condition);
    iterations_ = k;

    double* row = log_.addRow(toString(st));
    std::size_t col = 0;
    row[col++] = static_cast<double>(k) * task_.dt_s;
    row[col++] = static_cast<double>(k);
    for (Eigen::Index i = 0; i < n_; ++i) row[col++] = m.xy(0, i), row[col++] = m.xy(1, i);
    for (Eigen::Index i = 0; i < n_; ++i) row[col++] = m.uv(0, i), row[col++] = m.uv(1, i);
    for (Eigen::Index i = 0; i < n_; ++i) row[col++] = m.depth_m(i);
    row[col++] = error_norm_;
    row[col++] = error_px_max_;
    const Vector3d t = robot_.bMc().translation();
    const Vector3d r = logSO3(robot_.bMc().linear());
    for (int j = 0; j < 3; ++j) row[col++] = t(j);
    for (int j = 0; j < 3; ++j) row[col++] = r(j);
    for (int j = 0; j < 6; ++j) row[col++] = c.command->value(j);
    // The interaction matrix's condition number and rank, also when it was found singular.
    const bool solved = st == StepStatus::Ok || st == StepStatus::Singular;
    row[col++] = solved ? rep->condition : kNaN;
    row[col++] = solved ? rep->rank : kNaN;
  }

  TrajectoryLog log_;
  double error_norm_ = kNaN;
  double error_px_max_ = kNaN;
  double initial_error_ = kNaN;
  double cond_max_ = 0.0;
  long iterations_ = 0;
  StepStatus last_ = StepStatus::Ok;

 private:
  const PointIbvsTask& task_;
  const FreeCameraRobot& robot_;
  const Controller& ctl_;
  Eigen::Matrix2Xd xy_star_;
  Eigen::Index n_;
};

/// The unit normal of the plane of the points (object frame) and the largest distance of a point
/// from it (m), by the SVD of the centred points.
std::pair<Vector3d, double> planeOf(const Eigen::Matrix3Xd& oP) {
  const Vector3d mean = oP.rowwise().mean();
  const Eigen::Matrix3Xd centred = oP.colwise() - mean;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(centred * centred.transpose(), Eigen::ComputeFullU);
  const Vector3d n = svd.matrixU().col(2);
  return {n, (n.transpose() * centred).cwiseAbs().maxCoeff()};
}

/// The desired normalised image of the points seen from cdMo (2 x n).
Eigen::Matrix2Xd desiredImage(const PointIbvsTask& task) {
  Eigen::Matrix2Xd xy(2, task.oP.cols());
  for (Eigen::Index i = 0; i < task.oP.cols(); ++i) {
    const Vector3d P = task.cdMo * Vector3d(task.oP.col(i));
    xy.col(i) = P.head<2>() / P.z();
  }
  return xy;
}

std::string validateLaw(const PointIbvsTask& t) {
  if (std::string why = t.smooth_start.validate(); !why.empty()) return "controller." + why;
  switch (t.law) {
    case FreeCameraLaw::Ibvs:
      if (std::string why = t.controller.validate(); !why.empty()) return "controller." + why;
      return {};
    case FreeCameraLaw::Pbvs:
      if (std::string why = t.pbvs.validate(); !why.empty()) return "controller." + why;
      return {};
    case FreeCameraLaw::Task: {
      if (t.task_features.empty()) return "controller.features: a task needs at least one feature";
      TaskSettings ts = t.task;
      for (const TaskControllerFeature& f : t.task_features) ts.features.push_back(f.kind);
      if (std::string why = ts.validate(); !why.empty()) return "controller." + why;
      try {
        TaskController ctl(t.task, t.task_features, t.oP, Pose::Identity());
        ctl.setDesired(t.cdMo);
        // The task's rows must be independent (Task::step: rank min(rows, 6)): its matrix at the goal.
        const Eigen::Index n = t.oP.cols();
        Measurements m(static_cast<int>(n), 0);
        for (Eigen::Index i = 0; i < n; ++i) {
          const Vector3d P = t.cdMo * Vector3d(t.oP.col(i));
          m.xy.col(i) = P.head<2>() / P.z();
          m.depth_m(i) = P.z();
          m.point_status[static_cast<std::size_t>(i)] = P.z() > 0.0 ? FeatureStatus::Ok : FeatureStatus::BehindCamera;
        }
        RobotState state;
        state.has_camera_pose = true;
        state.bMc = t.cdMo.inverse();
        ControlInput in;
        in.measurements = &m;
        in.robot = &state;
        Command c;
        ctl.start(in);
        if (const StepStatus st = ctl.update(in, c); st == StepStatus::Singular)
          return "controller.features: the stacked interaction matrix at the goal has rank " +
                 std::to_string(ctl.task().inverseReport().rank) + " (" + std::to_string(ctl.task().rows()) +
                 " rows): its rows are not independent (a feature given twice, or features that repeat each other)";
        else if (st != StepStatus::Ok)
          return "controller.features: the task cannot be evaluated at the goal (" + std::string(toString(st)) + ")";
      } catch (const InvalidArgument& e) {
        return std::string("controller.features: ") + e.what();
      }
      return {};
    }
    case FreeCameraLaw::TwoHalfD:
      break;
  }
  if (std::string why = t.two_half_d.validate(); !why.empty()) return "controller." + why;
  if (t.reference_point < 0 || t.reference_point >= t.oP.cols())
    return "controller.reference_point: must be a point of target.points_m, 1 to " + std::to_string(t.oP.cols()) +
           ", not " + std::to_string(t.reference_point + 1);
  if (t.two_half_d_source == TwoHalfDSource::Homography) {
    if (t.oP.cols() < 4)
      return "controller.rotation: homography needs at least 4 target points, got " + std::to_string(t.oP.cols());
    const auto [n, off] = planeOf(t.oP);
    const double extent = (t.oP.colwise() - t.oP.col(0)).colwise().norm().maxCoeff();
    if (off > 1e-6 * std::max(1.0, extent))
      return "controller.rotation: homography needs coplanar target points (one is " + formatNumber(off) +
             " m off their plane); use rotation: pose";
    HomographyEstimator est(t.oP.cols());
    Matrix3d H;
    const Eigen::Matrix2Xd xs = desiredImage(t);
    if (!xs.allFinite() || !est.estimate(xs, xs, H))
      return "controller.rotation: the desired image of the target gives no homography (three points collinear?)";
  }
  return {};
}
}  // namespace

double PointIbvsTask::largestGain() const {
  switch (law) {
    case FreeCameraLaw::Ibvs: return controller.adaptive ? controller.adaptive->lambda_0 : controller.lambda;
    case FreeCameraLaw::Pbvs: return pbvs.gain.lambda_0;
    case FreeCameraLaw::TwoHalfD: return two_half_d.gain.lambda_0;
    case FreeCameraLaw::Task: return task.gain.lambda_0;
  }
  return kNaN;
}

std::string PointIbvsTask::validate() const {
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (oP.cols() < 3) return "target.points_m: at least 3 points are needed to servo 6 DOF";
  if (!oP.allFinite()) return "target.points_m: must be finite";
  if (std::string why = validateLaw(*this); !why.empty()) return why;
  if (std::string why = saturation.validate(); !why.empty()) return "controller.saturation." + why;
  if (std::string why = stop.validate(); !why.empty()) return "stop." + why;
  if (!stop.hasTolerance()) return "stop.feature_error: must be > 0";
  if (!std::isfinite(dt_s) || dt_s <= 0.0) return "simulation.dt_s: must be > 0";
  if (!std::isfinite(pixel_noise_px) || pixel_noise_px < 0.0)
    return "simulation.pixel_noise_px: must be >= 0";
  if (depth == DepthSource::Constant && !(constant_depth_m > 0.0))
    return "controller.depth_m: must be > 0";
  if (depth == DepthSource::BasePoints) return "controller.depth: base_points is not available for the free camera";
  for (Eigen::Index i = 0; i < oP.cols(); ++i) {
    const Projection p0 = project(camera, cMo * Vector3d(oP.col(i)));
    if (p0.visibility == Visibility::BehindCamera)
      return "initial_pose: " + pointName(i) + " is behind the camera (Z = " +
             formatNumber(p0.Z) + " m)";
    if (p0.visibility == Visibility::OutsideImage)
      return "initial_pose: " + pointName(i) + " projects outside the image at (" +
             formatNumber(p0.uv.x()) + ", " + formatNumber(p0.uv.y()) + ") px";
    const Projection pd = project(camera, cdMo * Vector3d(oP.col(i)));
    if (pd.visibility == Visibility::BehindCamera)
      return "desired: " + pointName(i) + " is behind the camera at the desired pose (Z = " +
             formatNumber(pd.Z) + " m)";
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
  PointDepthSettings depth;
  depth.source = task.depth;
  depth.constant_m = task.constant_depth_m;
  PointIbvsController ibvs(task.controller, n, depth, task.saturation);
  ibvs.setDesired(xy_star, Z_star);
  // The other laws see what a real system would: the camera pose the robot reports, the known
  // target pose (the object frame is the world), the target's model, the measured points.
  std::optional<PbvsController> pbvs;
  std::optional<TwoHalfDPoseController> two_half_d_pose;
  std::optional<TwoHalfDController> two_half_d;
  std::optional<TaskController> stacked;
  Controller* law = &ibvs;
  if (task.law == FreeCameraLaw::Pbvs) {
    pbvs.emplace(task.pbvs, Pose::Identity(), task.saturation);
    pbvs->setDesired(task.cdMo);
    law = &*pbvs;
  } else if (task.law == FreeCameraLaw::TwoHalfD && task.two_half_d_source == TwoHalfDSource::Pose) {
    two_half_d_pose.emplace(task.two_half_d, Pose::Identity(), task.cdMo, Vector3d(task.oP.col(task.reference_point)),
                            task.saturation);
    law = &*two_half_d_pose;
  } else if (task.law == FreeCameraLaw::TwoHalfD) {
    // The plane's normal in the desired camera frame and the reference point's depth there, from
    // the desired pose (what the user taught).
    const Vector3d n_star = task.cdMo.linear() * planeOf(task.oP).first;
    two_half_d.emplace(task.two_half_d, n, task.reference_point, n_star, task.saturation);
    two_half_d->setDesired(xy_star, Z_star(task.reference_point));
    law = &*two_half_d;
  }
  if (task.law == FreeCameraLaw::Task) {
    stacked.emplace(task.task, task.task_features, task.oP, Pose::Identity(), task.saturation);
    stacked->setDesired(task.cdMo);
    law = &*stacked;
  }
  if (task.smooth_start.enabled()) {
    ibvs.setSmoothStart(task.smooth_start);
    if (pbvs) pbvs->setSmoothStart(task.smooth_start);
    if (two_half_d_pose) two_half_d_pose->setSmoothStart(task.smooth_start);
    if (two_half_d) two_half_d->setSmoothStart(task.smooth_start);
    if (stacked) stacked->setSmoothStart(task.smooth_start);
  }

  FreeCameraRobot robot(task.cMo.inverse(), task.dt_s);
  PointCameraSettings cs;
  cs.camera = task.camera;
  cs.pixel_noise_px = task.pixel_noise_px;
  cs.seed = task.seed;
  PointCamera camera(cs, task.oP, [&robot] { return robot.bMc(); });
  PassThroughExtractor extractor(static_cast<int>(n), 0);

  // The test seam (src/experiments/fault_seam.hpp): decorated parts when a fault is set.
  const detail::FaultInjection fault = detail::faultInjection();
  detail::FaultyExtractor faulty_extractor(extractor, fault);
  detail::FaultyController faulty_ctl(*law, fault);
  StandardPointDepth standard_depth(depth, n);
  standard_depth.setDesired(Z_star);
  detail::FaultyDepth faulty_depth(standard_depth, fault);
  const bool faulty = fault.kind != detail::FaultInjection::Kind::None;
  if (faulty) ibvs.setDepth(&faulty_depth);

  ServoLoop loop(robot, camera, faulty ? static_cast<FeatureExtractor&>(faulty_extractor) : extractor);
  IbvsRecorder rec(task, robot, *law, xy_star);
  LoopRun run;
  run.controller = faulty ? static_cast<Controller*>(&faulty_ctl) : law;
  run.stop = task.stop;
  run.observer = &rec;
  run.interrupt = control.interrupt;
  const LoopResult lr = loop.run(run);

  const Pose oMcd = task.cdMo.inverse();
  const Pose& oMc = robot.bMc();
  RunResult res;
  res.trajectory = std::move(rec.log_);
  RunSummary& s = res.summary;
  s.scenario = task.name;
  s.kind = "ibvs";
  s.status = lr.status;
  s.last_step = rec.last_;
  s.iterations = rec.iterations_;
  s.sim_time_s = static_cast<double>(rec.iterations_) * task.dt_s;
  s.seed = task.seed;
  s.max_condition = rec.cond_max_;
  s.message = describeFullTimeRun(task.stop, lr);
  if (s.message.empty() && lr.status != RunStatus::Converged) s.message = lr.message;  // what the loop said
  s.initial_feature_error = rec.initial_error_;
  s.final_feature_error = rec.error_norm_;
  s.final_position_error_m = (oMc.translation() - oMcd.translation()).norm();
  s.final_rotation_error_deg = rotationAngle(oMc.linear().transpose() * oMcd.linear()) * kDegPerRad;
  IbvsRunDetails d;
  d.dt_s = task.dt_s;
  d.points = n;
  d.final_feature_error_px_max = rec.error_px_max_;
  d.controller = std::string(toString(task.law));
  d.law_error = law->errorNorm();
  s.ibvs = d;
  return res;
}

}  // namespace vservo
