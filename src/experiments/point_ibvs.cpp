#include "vservo/experiments/point_ibvs.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "fault_seam.hpp"
#include "vservo/control/point_controllers.hpp"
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
}  // namespace

std::string PointIbvsTask::validate() const {
  if (std::string why = camera.validate(); !why.empty()) return "camera." + why;
  if (oP.cols() < 3) return "target.points_m: at least 3 points are needed to servo 6 DOF";
  if (!oP.allFinite()) return "target.points_m: must be finite";
  if (std::string why = controller.validate(); !why.empty()) return "controller." + why;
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
  detail::FaultyController faulty_ctl(ibvs, fault);
  StandardPointDepth standard_depth(depth, n);
  standard_depth.setDesired(Z_star);
  detail::FaultyDepth faulty_depth(standard_depth, fault);
  const bool faulty = fault.kind != detail::FaultInjection::Kind::None;
  if (faulty) ibvs.setDepth(&faulty_depth);

  ServoLoop loop(robot, camera, faulty ? static_cast<FeatureExtractor&>(faulty_extractor) : extractor);
  IbvsRecorder rec(task, robot, ibvs, xy_star);
  LoopRun run;
  run.controller = faulty ? static_cast<Controller*>(&faulty_ctl) : &ibvs;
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
  s.ibvs = d;
  return res;
}

}  // namespace vservo
