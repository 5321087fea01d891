#include <algorithm>
#include <cmath>

#include "scenario_common.hpp"
#include "scenario_parsers.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/vision/pnp.hpp"

namespace vservo::yaml {

namespace {

/// The `controller:` block of the free camera for every controller.type (docs/tasks.md,
/// "Scenario fields"): ibvs (the classic block), pbvs, 2.5d; each with lambda or gain.
void parseFreeCameraController(const Field& ctl, PointIbvsTask& t) {
  std::string type = "ibvs";
  if (const auto ty = ctl.find("type")) type = ty->oneOf({"ibvs", "pbvs", "2.5d", "task"});
  t.smooth_start = parseSmoothStart(ctl);
  if (type == "ibvs") {
    parsePointIbvsController(ctl, t.controller, t.depth, t.constant_depth_m, t.saturation);
    return;
  }
  if (type == "task") {
    t.law = FreeCameraLaw::Task;
    parseTaskController(ctl, static_cast<long>(t.oP.cols()), t.task, t.task_features, t.saturation);
    return;
  }
  t.law = type == "pbvs" ? FreeCameraLaw::Pbvs : FreeCameraLaw::TwoHalfD;
  parsePoseLawController(ctl, type, static_cast<long>(t.oP.cols()), t.pbvs, t.two_half_d, t.two_half_d_source,
                         t.reference_point, t.saturation);
}

}  // namespace

PointIbvsTask parsePointIbvsScenario(const Field& root, const std::string& name) {
  root.expectKeys({"kind", "name", "description", "seed", "camera", "target", "initial_pose",
                   "desired_pose", "desired_pixels", "controller", "simulation", "stop"});
  PointIbvsTask t;
  t.name = name;
  t.seed = static_cast<unsigned long>(integerOr(root, "seed", 0, 0));
  t.camera = parseCamera(root.at("camera"));

  const Field target = root.at("target");
  target.expectKeys({"points_m"});
  const Field pts = target.at("points_m");
  // Bounded before anything is read into a matrix: every point costs memory and time at every step.
  if (pts.size() > static_cast<std::size_t>(kMaxTargetPoints))
    pts.fail("at most " + std::to_string(kMaxTargetPoints) + " points, got " + std::to_string(pts.size()));
  t.oP = pts.matrixColumns(3, 3, "points");
  // The same point twice makes the interaction matrix singular: the run would fail at its first step.
  for (Eigen::Index i = 0; i < t.oP.cols(); ++i)
    for (Eigen::Index j = i + 1; j < t.oP.cols(); ++j)
      if ((t.oP.col(i) - t.oP.col(j)).norm() < 1e-6)
        pts.fail("points " + std::to_string(i + 1) + " and " + std::to_string(j + 1) + " are the same point (" +
                 formatNumber((t.oP.col(i) - t.oP.col(j)).norm()) + " m apart); IBVS needs distinct points");

  t.cMo = parsePose(root.at("initial_pose"));
  const bool has_pose = root.has("desired_pose"), has_pixels = root.has("desired_pixels");
  if (has_pose && has_pixels) root.at("desired_pixels").fail("give desired_pose or desired_pixels, not both");
  if (!has_pose && !has_pixels) root.fail("missing required field 'desired_pose' (or 'desired_pixels')");
  if (has_pose) {
    t.cdMo = parsePose(root.at("desired_pose"));
  } else {
    const Field dp = root.at("desired_pixels");
    const Eigen::MatrixXd uv = dp.matrixColumnsExactly(
        2, static_cast<std::size_t>(t.oP.cols()), "pixel pairs (one per point of target.points_m)");
    std::optional<PnpResult> pnp;
    try {
      pnp = solvePnp(t.camera, t.oP, uv);
    } catch (const InvalidArgument& e) {
      dp.fail(e.what());
    }
    if (!pnp) dp.fail("no pose of the target reproduces these pixels (PnP failed)");
    if (pnp->rms_reprojection_px > 1.0)
      dp.fail("these pixels are not an image of the target (best pose leaves an RMS error of " +
              formatNumber(pnp->rms_reprojection_px) + " px)");
    t.cdMo = pnp->cMo;
  }

  parseFreeCameraController(root.at("controller"), t);

  const Field sim = root.at("simulation");
  sim.expectKeys({"dt_s", "pixel_noise_px"});
  t.dt_s = sim.at("dt_s").positive();
  // The law is applied once per step: lambda dt >= 2 overshoots the goal at every step.
  if (const double lambda = t.largestGain(); lambda * t.dt_s >= 2.0) {
    const Field ctl = root.at("controller");
    const bool adaptive = ctl.has("gain");
    (adaptive ? ctl.at("gain").at("lambda_0") : ctl.at("lambda"))
        .fail(std::string(adaptive ? "lambda_0" : "lambda") + " dt_s = " + formatNumber(lambda * t.dt_s, 3) +
              " >= 2: each step overshoots the goal and the law diverges; at most " + formatNumber(2.0 / t.dt_s, 4) +
              " 1/s with simulation.dt_s = " + formatNumber(t.dt_s) + " s");
  }
  t.pixel_noise_px = nonNegativeOr(sim, "pixel_noise_px", 0.0);

  StopRule defaults;
  defaults.feature_error = 1e-8;
  defaults.max_iterations = 5000;
  defaults.divergence_error = 100.0;
  defaults.max_depth_m = 100.0;
  t.stop = root.has("stop") ? parseStopRule(root.at("stop"), defaults) : defaults;
  {
    // trajectory.csv: one row per step, 5 columns per point and 17 others (docs/cli.md).
    const double by_time = std::ceil(t.stop.max_time_s / t.dt_s) + 1.0;  // infinite without max_time_s
    const double rows = t.stop.max_iterations > 0 ? std::min(static_cast<double>(t.stop.max_iterations) + 1.0, by_time)
                                                  : by_time;
    const double values = rows * (5.0 * static_cast<double>(t.oP.cols()) + 17.0);
    if (values > kMaxTrajectoryValues)
      pts.fail(std::to_string(t.oP.cols()) + " points over " + std::to_string(static_cast<long long>(rows)) + " steps make " + formatNumber(values, 3) +
               " values in trajectory.csv, more than " + formatNumber(kMaxTrajectoryValues, 3) +
               " (about 1.5 GB): fewer points or a shorter run (stop.max_iterations)");
  }

  if (const std::string why = t.validate(); !why.empty()) {
    // Point the message at the scenario field it names (desired_* reads the desired block).
    std::string msg = why;
    if (msg.rfind("desired:", 0) == 0) msg = (has_pose ? "desired_pose" : "desired_pixels") + msg.substr(7);
    failAtPath(root, msg);
  }
  // A start beyond the divergence depth ends the run at once: most likely millimetres given as
  // metres (translation_m) or points_m.
  for (Eigen::Index i = 0; i < t.oP.cols(); ++i) {
    const double Z = (t.cMo * Vector3d(t.oP.col(i))).z();
    if (Z > t.stop.max_depth_m)
      failAtPath(root, "initial_pose: target point " + std::to_string(i + 1) + " is " + formatNumber(Z) +
                           " m in front of the camera, beyond stop.max_depth_m = " +
                           formatNumber(t.stop.max_depth_m) + " m (lengths are in metres)");
  }
  return t;
}

}  // namespace vservo::yaml
