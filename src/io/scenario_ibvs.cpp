#include <cmath>

#include "scenario_common.hpp"
#include "scenario_parsers.hpp"
#include "vservo/core/error.hpp"
#include "vservo/vision/pnp.hpp"

namespace vservo::yaml {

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
  t.oP = pts.matrixColumns(3, 3);

  t.cMo = parsePose(root.at("initial_pose"));
  const bool has_pose = root.has("desired_pose"), has_pixels = root.has("desired_pixels");
  if (has_pose && has_pixels) root.at("desired_pixels").fail("give desired_pose or desired_pixels, not both");
  if (!has_pose && !has_pixels) root.fail("missing required field 'desired_pose' (or 'desired_pixels')");
  if (has_pose) {
    t.cdMo = parsePose(root.at("desired_pose"));
  } else {
    const Field dp = root.at("desired_pixels");
    const Eigen::MatrixXd uv = dp.matrixColumns(2, 4);
    if (uv.cols() != t.oP.cols())
      dp.fail("expected one pixel pair per target point (" + std::to_string(t.oP.cols()) +
              "), got " + std::to_string(uv.cols()));
    std::optional<PnpResult> pnp;
    try {
      pnp = solvePnp(t.camera, t.oP, uv);
    } catch (const InvalidArgument& e) {
      dp.fail(e.what());
    }
    if (!pnp) dp.fail("no pose of the target reproduces these pixels (PnP failed)");
    if (pnp->rms_reprojection_px > 1.0)
      dp.fail("these pixels are not an image of the target (best pose leaves an RMS error of " +
              std::to_string(pnp->rms_reprojection_px) + " px)");
    t.cdMo = pnp->cMo;
  }

  parsePointIbvsController(root.at("controller"), t.controller, t.depth, t.constant_depth_m, t.saturation);

  const Field sim = root.at("simulation");
  sim.expectKeys({"dt_s", "pixel_noise_px"});
  t.dt_s = sim.at("dt_s").positive();
  t.pixel_noise_px = nonNegativeOr(sim, "pixel_noise_px", 0.0);

  StopRule defaults;
  defaults.feature_error = 1e-8;
  defaults.max_iterations = 5000;
  defaults.divergence_error = 100.0;
  defaults.max_depth_m = 100.0;
  t.stop = root.has("stop") ? parseStopRule(root.at("stop"), defaults) : defaults;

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
