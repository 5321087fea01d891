#include <algorithm>
#include <cmath>
#include <numbers>

#include "scenario_common.hpp"
#include "scenario_parsers.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

namespace vservo::yaml {

namespace {
constexpr double kMm = 1e-3;

I4rPose parseI4rPose(const Field& f) {
  f.expectKeys({"E_mm", "theta_deg"});
  I4rPose p;
  p.E = f.at("E_mm").vec3() * kMm;
  p.theta = f.at("theta_deg").number() * kRadPerDeg;
  return p;
}

Vector3d unitVector(const Field& f) {
  const Vector3d v = f.vec3();
  if (!(v.norm() > 0.0)) f.fail("must be a non-zero vector");
  return v.normalized();
}

I4rModel parseRobot(const Field& f) {
  f.expectKeys({"legs", "l_mm", "L_mm", "H_mm", "R_mm", "K_mm_per_rad", "gamma_mm", "joint_range_deg"});
  I4rModel m = I4rModel::defaultGeometry();
  if (const auto legs = f.find("legs")) {
    if (legs->size() != 4) legs->fail("the I4R has exactly 4 legs, got " + std::to_string(legs->size()));
    for (std::size_t i = 0; i < 4; ++i) {
      const Field g = (*legs)[i];
      g.expectKeys({"P_mm", "z_p", "x0", "EB_mm", "eps"});
      I4rLeg& leg = m.legs[i];
      leg.P = g.at("P_mm").vec3() * kMm;
      leg.z_p = unitVector(g.at("z_p"));
      leg.e1 = unitVector(g.at("x0"));
      leg.EB = g.at("EB_mm").vec3() * kMm;
      const Field eps = g.at("eps");
      leg.eps = eps.number();
      if (leg.eps != 0.0 && leg.eps != 1.0) eps.fail("must be 0 or 1");
    }
  }
  m.l = positiveOr(f, "l_mm", m.l / kMm) * kMm;
  m.L = positiveOr(f, "L_mm", m.L / kMm) * kMm;
  m.H = positiveOr(f, "H_mm", m.H / kMm) * kMm;
  m.R = positiveOr(f, "R_mm", m.R / kMm) * kMm;
  m.K = positiveOr(f, "K_mm_per_rad", m.K / kMm) * kMm;
  m.gamma = positiveOr(f, "gamma_mm", m.gamma / kMm) * kMm;
  if (const auto jr = f.find("joint_range_deg")) {
    const Vector2d r = jr->vec2();
    if (!(r.x() < r.y())) jr->fail("must be [min, max] with min < max");
    m.q_min = r.x() * kRadPerDeg;
    m.q_max = r.y() * kRadPerDeg;
  }
  return m;
}

I4rCalibrationError parseCalibration(const Field& f) {
  f.expectKeys({"l_mm", "L_mm", "H_mm", "R_mm", "K_mm_per_rad", "gamma_mm", "motor_points_mm",
                "motor_axes_deg", "camera", "camera_pose"});
  I4rCalibrationError c;
  c.l = numberOr(f, "l_mm", 0.0) * kMm;
  c.L = numberOr(f, "L_mm", 0.0) * kMm;
  c.H = numberOr(f, "H_mm", 0.0) * kMm;
  c.R = numberOr(f, "R_mm", 0.0) * kMm;
  c.K = numberOr(f, "K_mm_per_rad", 0.0) * kMm;
  c.gamma = numberOr(f, "gamma_mm", 0.0) * kMm;
  if (const auto mp = f.find("motor_points_mm")) {
    const Eigen::MatrixXd P = mp->matrixColumnsExactly(3, 4, "offsets (one per motor)");
    for (int i = 0; i < 4; ++i) c.motor_points[i] = P.col(i) * kMm;
  }
  if (const auto ma = f.find("motor_axes_deg")) {
    const Eigen::MatrixXd A =
        ma->matrixColumnsExactly(3, 2, "rotation vectors (legs 1-2, legs 3-4; their axes stay opposite)");
    for (int k = 0; k < 2; ++k) c.motor_axis_rotation[k] = A.col(k) * kRadPerDeg;
  }
  if (const auto cam = f.find("camera")) {
    cam->expectKeys({"fx_px", "fy_px", "u0_px", "v0_px"});
    c.fx = numberOr(*cam, "fx_px", 0.0);
    c.fy = numberOr(*cam, "fy_px", 0.0);
    c.u0 = numberOr(*cam, "u0_px", 0.0);
    c.v0 = numberOr(*cam, "v0_px", 0.0);
  }
  if (const auto cp = f.find("camera_pose")) c.camera_pose = parsePose(*cp, {.translation_required = false});
  return c;
}
}  // namespace

I4rTask parseI4rScenario(const Field& root, const std::string& name) {
  root.expectKeys({"kind", "name", "description", "seed", "robot", "camera", "camera_pose", "start",
                   "goal", "controller", "simulation", "calibration_error", "stop", "report", "vision",
                   "rendering", "extraction"});
  I4rTask t;
  t.name = name;
  t.seed = static_cast<unsigned long>(integerOr(root, "seed", 0, 0));
  t.robot = root.has("robot") ? parseRobot(root.at("robot")) : I4rModel::defaultGeometry();
  if (const std::string why = t.robot.validate(); !why.empty())
    failAtPath(root, "robot." + why);
  t.camera = parseCamera(root.at("camera"));
  if (const auto cp = root.find("camera_pose")) {
    // cMb (the base in the camera frame, the default) or bMc (the camera in the base frame).
    const bool bMc = cp->has("frame") && cp->at("frame").oneOf({"cMb", "bMc"}) == "bMc";
    t.cMb = parsePose(*cp, {.frame_field = true});
    if (bMc) t.cMb = t.cMb.inverse();
    t.camera_pose_frame = bMc ? "bMc" : "cMb";
  } else {
    t.cMb = Pose::Identity();
    t.cMb.linear() = Vector3d(1.0, -1.0, -1.0).asDiagonal();  // at the base origin, looking down
  }
  t.start = parseI4rPose(root.at("start"));
  t.goal = parseI4rPose(root.at("goal"));

  const Field ctl = root.at("controller");
  ctl.expectKeys({"type", "lambda", "error_frame", "rods", "inverse", "max_joint_speed_deg_s", "speed_limit",
                  "max_reconstruction_condition"});
  if (const auto ty = ctl.find("type")) ty->oneOf({"leg_edge_ibvs"});
  t.controller.lambda = ctl.at("lambda").positive();
  if (const auto ef = ctl.find("error_frame"))
    t.controller.error_frame = ef->oneOf({"camera", "pixel"}) == "pixel" ? EdgeErrorFrame::Pixel
                                                                          : EdgeErrorFrame::Camera;
  if (const auto rods = ctl.find("rods"))
    t.controller.rods = rods->oneOf({"one", "both"}) == "one" ? RodsUsed::One : RodsUsed::Both;
  if (const auto inv = ctl.find("inverse")) t.controller.inverse = parseInverse(*inv);
  t.max_joint_speed = nonNegativeOr(ctl, "max_joint_speed_deg_s", 0.0) * kRadPerDeg;
  if (const auto sl = ctl.find("speed_limit")) {
    t.speed_limit = sl->oneOf({"scale", "stop"}) == "stop" ? SpeedLimitAction::Stop : SpeedLimitAction::Scale;
    if (!(t.max_joint_speed > 0.0)) sl->fail("only used with controller.max_joint_speed_deg_s > 0");
  }
  if (const auto mc = ctl.find("max_reconstruction_condition"))
    t.controller.max_reconstruction_condition = mc->inRange(1.0 + 1e-9, 1e15);

  if (const auto sim = root.find("simulation")) {
    sim->expectKeys({"joint_rate_hz", "camera_rate_hz", "edge_noise_deg", "min_visible_px"});
    if (const auto r = sim->find("joint_rate_hz")) t.joint_rate_hz = r->positiveAtMost(kMaxRateHz);
    if (const auto r = sim->find("camera_rate_hz")) t.camera_rate_hz = r->positiveAtMost(kMaxRateHz);
    t.edge_noise_max_rad = nonNegativeOr(*sim, "edge_noise_deg", 0.0) * kRadPerDeg;
    t.min_visible_px = nonNegativeOr(*sim, "min_visible_px", t.min_visible_px);
  }
  if (const auto ce = root.find("calibration_error")) t.calibration_error = parseCalibration(*ce);
  t.stop = parseStopRule(root, "stop", t.stop);
  if (const auto rp = root.find("report")) {
    rp->expectKeys({"tail_s"});
    t.tail_s = positiveOr(*rp, "tail_s", t.tail_s);
  }
  if (const auto v = root.find("vision"))
    t.vision = v->oneOf({"geometric", "images"}) == "images" ? VisionMode::Images : VisionMode::Geometric;
  if (const auto r = root.find("rendering")) t.render = parseRendering(*r, t.seed);
  else t.render.seed = t.seed;
  if (const auto e = root.find("extraction")) t.extraction = parseExtraction(*e);
  if (t.vision == VisionMode::Geometric && (root.has("rendering") || root.has("extraction")))
    root.at(root.has("rendering") ? "rendering" : "extraction").fail("only used with vision: images");
  // Sizes a run could not hold: frames logged, pixels rendered per image.
  if (t.stop.max_time_s * std::min(t.camera_rate_hz, t.joint_rate_hz) > static_cast<double>(kMaxLoggedSteps))
    failAtPath(root, "stop.max_time_s: " + formatNumber(t.stop.max_time_s) + " s at " +
                         formatNumber(t.camera_rate_hz) + " images per second is more than " +
                         std::to_string(kMaxLoggedSteps) + " camera frames (rows of trajectory.csv)");
  if (t.vision == VisionMode::Images && static_cast<double>(t.camera.width) * t.camera.height > 4096.0 * 4096.0)
    root.at("camera").fail("vision: images renders every frame: at most 4096 x 4096 pixels (16.8 Mpx), got " +
                           std::to_string(t.camera.width) + " x " + std::to_string(t.camera.height));
  // Model-level checks (reachability, joint range, visibility at start and goal) name the field.
  if (std::string why = t.validate(); !why.empty()) {
    // A pose a few millimetres from the base is most likely metres given as E_mm.
    for (const auto* which : {&t.start, &t.goal})
      if (why.rfind(which == &t.start ? "start:" : "goal:", 0) == 0 && which->E.norm() < 10.0 * kMm)
        why += " (E_mm is in millimetres)";
    failAtPath(root, why);
  }
  // With rendered images the goal's edges must be found in the goal image (the run's teach step).
  if (const std::string why = checkI4rGoalImage(t); !why.empty()) failAtPath(root, why);
  return t;
}

}  // namespace vservo::yaml
