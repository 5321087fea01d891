// The scenario kind hexapod (docs/scenarios.md, "kind: hexapod").
#include <algorithm>
#include <cmath>

#include "scenario_common.hpp"
#include "scenario_parsers.hpp"
#include "vservo/core/units.hpp"
#include "vservo/geometry/se3.hpp"

namespace vservo::yaml {

namespace {
constexpr double kMmPerM = 1e3;

/// Six points, one per leg, in millimetres: [[x, y, z], ... x 6].
std::array<Vector3d, 6> sixPointsMm(const Field& f, const char* what) {
  const Eigen::MatrixXd P = f.matrixColumnsExactly(3, 6, what);
  std::array<Vector3d, 6> out;
  for (int i = 0; i < 6; ++i) out[static_cast<std::size_t>(i)] = P.col(i) / kMmPerM;
  return out;
}

HexapodModel parseHexapodRobot(const Field& f) {
  f.expectKeys({"base_points_mm", "platform_points_mm", "leg_radius_mm", "stroke_mm", "base_joint_max_deg",
                "platform_joint_max_deg", "max_leg_speed_mm_s", "home"});
  HexapodModel m;
  if (const auto b = f.find("base_points_mm")) m.base_points = sixPointsMm(*b, "points (one per leg, base frame)");
  if (const auto p = f.find("platform_points_mm"))
    m.platform_points = sixPointsMm(*p, "points (one per leg, platform frame)");
  m.leg_radius = positiveOr(f, "leg_radius_mm", m.leg_radius * kMmPerM) / kMmPerM;
  if (const auto s = f.find("stroke_mm")) {
    const Vector2d r = s->vec2();
    if (!(r.x() > 0.0 && r.x() < r.y())) s->fail("must be [shortest, longest] leg length with 0 < shortest < longest");
    m.q_min = r.x() / kMmPerM;
    m.q_max = r.y() / kMmPerM;
  }
  if (const auto a = f.find("base_joint_max_deg")) m.base_joint_max = a->inRange(1e-9, 90.0) * kRadPerDeg;
  if (const auto a = f.find("platform_joint_max_deg")) m.platform_joint_max = a->inRange(1e-9, 90.0) * kRadPerDeg;
  m.qdot_max = positiveOr(f, "max_leg_speed_mm_s", m.qdot_max * kMmPerM) / kMmPerM;
  if (const auto h = f.find("home")) m.home = parsePose(*h);
  return m;
}

HexapodCalibrationError parseHexapodCalibration(const Field& f) {
  f.expectKeys({"base_points_mm", "platform_points_mm", "leg_radius_mm", "camera", "camera_pose"});
  HexapodCalibrationError c;
  if (const auto b = f.find("base_points_mm")) c.base_points = sixPointsMm(*b, "offsets (one per leg)");
  if (const auto p = f.find("platform_points_mm")) c.platform_points = sixPointsMm(*p, "offsets (one per leg)");
  c.leg_radius = numberOr(f, "leg_radius_mm", 0.0) / kMmPerM;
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

HexapodTask parseHexapodScenario(const Field& root, const std::string& name) {
  root.expectKeys({"kind", "name", "description", "seed", "robot", "camera", "camera_pose", "start", "goal",
                   "controller", "simulation", "calibration_error", "stop", "report", "vision", "rendering",
                   "extraction"});
  HexapodTask t;
  t.name = name;
  t.seed = static_cast<unsigned long>(integerOr(root, "seed", 0, 0));
  if (const auto r = root.find("robot")) {
    t.robot = parseHexapodRobot(*r);
    if (const std::string why = t.robot.validate(); !why.empty()) failAtPath(root, "robot." + why);
  }
  t.camera = parseCamera(root.at("camera"));
  if (const auto cp = root.find("camera_pose")) {
    // cMb (the base in the camera frame, the default) or bMc (the camera in the base frame).
    const bool bMc = cp->has("frame") && cp->at("frame").oneOf({"cMb", "bMc"}) == "bMc";
    t.cMb = parsePose(*cp, {.frame_field = true});
    if (bMc) t.cMb = t.cMb.inverse();
  } else {
    // The shipped placement (docs/hexapod.md, "Camera placement"): bMc at (-200, 200, 100) mm looking
    // at the platform's home position, the camera's x axis horizontal.
    Pose bMc = Pose::Identity();
    bMc.translation() = Vector3d(-0.2, 0.2, 0.1);
    const Vector3d z = (Vector3d(0.0, 0.0, 0.9) - bMc.translation()).normalized();
    const Vector3d x = Vector3d::UnitY().cross(z).normalized();
    bMc.linear().col(0) = x;
    bMc.linear().col(1) = z.cross(x);
    bMc.linear().col(2) = z;
    t.cMb = bMc.inverse();
  }
  t.start = parsePose(root.at("start"));
  t.goal = parsePose(root.at("goal"));

  const Field ctl = root.at("controller");
  ctl.expectKeys({"type", "lambda", "legs", "edges_per_leg", "inverse", "max_leg_speed_mm_s", "speed_limit",
                  "min_sigma", "warn_sigma", "calibrate_base_poses"});
  const std::string type = ctl.at("type").oneOf({"leg_direction", "edge_normal", "joint_space"});
  t.control = type == "joint_space" ? HexapodControl::JointSpace : HexapodControl::LegIbvs;
  t.controller.feature = type == "edge_normal" ? HexapodFeature::EdgeNormal : HexapodFeature::LegDirection;
  t.controller.lambda = ctl.at("lambda").positive();
  if (const auto legs = ctl.find("legs")) {
    if (t.control == HexapodControl::JointSpace) legs->fail("only used by leg_direction and edge_normal");
    const std::size_t n = legs->size();
    if (n < 3 || n > 6) legs->fail("3 to 6 leg numbers (1..6) expected, got " + std::to_string(n));
    t.controller.legs.fill(false);
    for (std::size_t k = 0; k < n; ++k) {
      const Field leg = (*legs)[k];
      const auto i = static_cast<std::size_t>(leg.integerInRange(1, 6) - 1);
      if (t.controller.legs[i]) leg.fail("leg " + std::to_string(i + 1) + " is listed twice");
      t.controller.legs[i] = true;
    }
  }
  if (const auto e = ctl.find("edges_per_leg")) {
    if (t.controller.feature != HexapodFeature::EdgeNormal) e->fail("only used by edge_normal (1 or 2)");
    t.controller.edges_per_leg = static_cast<int>(e->integerInRange(1, 2));
  }
  if (const auto inv = ctl.find("inverse")) t.controller.inverse = parseInverse(*inv);
  t.max_leg_speed = nonNegativeOr(ctl, "max_leg_speed_mm_s", 0.0) / kMmPerM;
  if (const auto sl = ctl.find("speed_limit"))
    t.speed_limit = sl->oneOf({"scale", "stop"}) == "stop" ? SpeedLimitAction::Stop : SpeedLimitAction::Scale;
  if (const auto ms = ctl.find("min_sigma")) {
    if (t.control == HexapodControl::JointSpace) ms->fail("only used by leg_direction and edge_normal");
    t.controller.min_sigma = ms->nonNegative();
  }
  if (const auto cb = ctl.find("calibrate_base_poses")) {
    if (t.control == HexapodControl::JointSpace) cb->fail("only used by leg_direction and edge_normal");
    t.calibrate_base_poses = cb->integerInRange(2, 10000);
  }
  if (const auto ws = ctl.find("warn_sigma")) {
    if (t.control == HexapodControl::JointSpace) ws->fail("only used by leg_direction and edge_normal");
    t.warn_sigma = ws->nonNegative();
  }

  if (const auto sim = root.find("simulation")) {
    sim->expectKeys({"joint_rate_hz", "camera_rate_hz", "edge_noise_deg", "min_visible_px"});
    if (const auto r = sim->find("joint_rate_hz")) t.joint_rate_hz = r->positiveAtMost(kMaxRateHz);
    if (const auto r = sim->find("camera_rate_hz")) t.camera_rate_hz = r->positiveAtMost(kMaxRateHz);
    t.edge_noise_max_rad = nonNegativeOr(*sim, "edge_noise_deg", 0.0) * kRadPerDeg;
    t.min_visible_px = nonNegativeOr(*sim, "min_visible_px", t.min_visible_px);
  }
  if (const auto ce = root.find("calibration_error")) t.calibration_error = parseHexapodCalibration(*ce);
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
  if (t.vision == VisionMode::Images && static_cast<double>(t.camera.width) * t.camera.height > 4096.0 * 4096.0)
    root.at("camera").fail("vision: images renders every frame: at most 4096 x 4096 pixels (16.8 Mpx), got " +
                           std::to_string(t.camera.width) + " x " + std::to_string(t.camera.height));
  if (t.stop.max_time_s * std::min(t.camera_rate_hz, t.joint_rate_hz) > static_cast<double>(kMaxLoggedSteps))
    failAtPath(root, "stop.max_time_s: " + formatNumber(t.stop.max_time_s) + " s at " +
                         formatNumber(t.camera_rate_hz) + " images per second is more than " +
                         std::to_string(kMaxLoggedSteps) + " camera frames (rows of trajectory.csv)");
  if (std::string why = t.validate(); !why.empty()) failAtPath(root, why);
  return t;
}

}  // namespace vservo::yaml
