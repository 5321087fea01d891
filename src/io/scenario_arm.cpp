// Parsers of the eye-in-hand arm scenario kinds (arm_ibvs; the shared blocks are used by
// planning too). Schema: docs/scenarios.md.
#include <cmath>
#include <filesystem>
#include <numbers>

#include "scenario_arm.hpp"
#include "scenario_common.hpp"
#include "scenario_parsers.hpp"
#include "vservo/core/error.hpp"
#include "vservo/vision/pnp.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/experiments/arm.hpp"
#include "vservo/experiments/arm_check.hpp"
#include "vservo/core/units.hpp"
#include "vservo/io/urdf_arm.hpp"

namespace vservo::yaml {

namespace {

JointVector jointsDeg(const Field& f) {
  const std::vector<double> v = f.numbers(6);
  JointVector q(6);
  for (int i = 0; i < 6; ++i) q(i) = v[static_cast<std::size_t>(i)] * kRadPerDeg;
  return q;
}

Points4 pixels4(const Field& f) {
  return f.matrixColumnsExactly(2, 4, "pixel pairs (points 1-4 of the square)");
}

/// cMo of the square from four pixels (PnP); fails at `f` when the residual is above `max_rms`.
Pose poseFromPixels(const Field& f, const CameraIntrinsics& cam, const PlanarSquareTarget& target,
                    const Points4& uv, double max_rms, double* rms_out) {
  const Eigen::Matrix3Xd oP = target.pointsInObject();
  std::optional<PnpResult> pnp;
  try {
    pnp = solvePnp(cam, oP, Eigen::Matrix2Xd(uv));
  } catch (const InvalidArgument& e) {
    f.fail(e.what());
  }
  if (!pnp) f.fail("no pose of the square target reproduces these pixels (PnP failed)");
  if (pnp->rms_reprojection_px > max_rms)
    f.fail("these pixels are not an image of the square target within max_pnp_rms_px = " +
           formatNumber(max_rms) + " (best pose leaves an RMS error of " +
           formatNumber(pnp->rms_reprojection_px, "px") + ")");
  if (rms_out) *rms_out = pnp->rms_reprojection_px;
  return pnp->cMo;
}

WorkspaceBounds parseWorkspace(const Field& f, const WorkspaceBounds& defaults) {
  f.expectKeys({"centre_m", "radius_max_m", "elevation_deg", "azimuth_deg"});
  WorkspaceBounds w = defaults;
  if (const auto c = f.find("centre_m")) w.centre = c->vec3();
  w.radius_max = positiveOr(f, "radius_max_m", w.radius_max);
  if (const auto e = f.find("elevation_deg")) {
    const Vector2d r = e->vec2();
    if (!(r.x() < r.y())) e->fail("must be [min, max] with min < max");
    w.elevation_min = r.x() * kRadPerDeg;
    w.elevation_max = r.y() * kRadPerDeg;
  }
  if (const auto a = f.find("azimuth_deg")) {
    const Vector2d r = a->vec2();
    if (!(r.x() < r.y())) a->fail("must be [min, max] with min < max");
    w.azimuth_min = r.x() * kRadPerDeg;
    w.azimuth_max = r.y() * kRadPerDeg;
  }
  if (const std::string why = w.validate(); !why.empty()) failAtPath(f, why);
  return w;
}
}  // namespace

ArmSetup parseArmSetup(const Field& root) {
  ArmSetup s;
  ArmSetupProvenance& inf = s.provenance;
  s.camera = parseCamera(root.at("camera"));
  s.arm = densoVs6556gParameters();
  if (const auto a = root.find("arm")) {
    a->expectKeys({"model", "urdf", "base_link", "tip_link"});
    if (const auto m = a->find("model")) m->oneOf({"denso_vs6556g"});
    if (const auto u = a->find("urdf")) {
      if (a->has("model")) a->fail("give model or urdf, not both");
      const std::string base = a->at("base_link").text(), tip = a->at("tip_link").text();
      namespace fs = std::filesystem;
      fs::path file = u->text();
      if (file.is_relative()) file = fs::path(root.file()).parent_path() / file;
      try {
        s.arm = loadUrdfArm(file.string(), base, tip);
      } catch (const InvalidArgument& e) {
        u->fail(e.what());
      }
      // The results name the file as the scenario writes it (relative to the scenario file), so
      // that a summary does not depend on where the scenario was loaded from.
      s.arm.source = u->text() + " (" + base + " -> " + tip + ")";
      const int n = static_cast<int>(s.arm.chain.size());
      if (n != 6)
        u->fail("the arm kinds need a 6-joint arm (the camera's 6 velocities); the chain '" + base + "' -> '" + tip +
                "' has " + std::to_string(n) + " moving joints");
    } else {
      for (const char* k : {"base_link", "tip_link"})
        if (a->has(k)) a->at(k).fail(std::string(k) + " is only used with urdf");
    }
  }
  const SerialArm arm(s.arm);
  s.eMc = parsePose(root.at("hand_eye"));

  const Field tg = root.at("target");
  tg.expectKeys({"side_m", "pose_in_base"});
  s.target.side_m = tg.at("side_m").positive();
  // A square under a millimetre is a dot in any image: its corners coincide and the interaction
  // matrix is singular from the first frame (the run would fail at t = 0).
  if (s.target.side_m < 1e-3)
    tg.at("side_m").fail("must be at least 0.001 m (1 mm): a smaller square's corners fall on the same pixels, got " +
                         tg.at("side_m").node().Scalar() + " (side_m is in metres)");
  s.target.bMo = parsePose(tg.at("pose_in_base"));

  if (const auto sim = root.find("simulation")) {
    sim->expectKeys({"joint_rate_hz", "camera_fps", "inverse", "speed_limit", "pixel_noise_px", "plant", "mujoco"});
    if (const auto p = sim->find("plant"))
      s.plant = p->oneOf({"kinematic", "mujoco"}) == "mujoco" ? ArmPlantKind::Mujoco : ArmPlantKind::Kinematic;
    if (const auto mj = sim->find("mujoco")) {
      if (s.plant != ArmPlantKind::Mujoco) mj->fail("only with simulation.plant: mujoco");
      mj->expectKeys({"timestep_s", "servo_bandwidth_hz", "torque_limits_nm", "gravity_compensation"});
      s.mujoco.timestep_s = positiveOr(*mj, "timestep_s", s.mujoco.timestep_s);
      s.mujoco.servo_bandwidth_hz = positiveOr(*mj, "servo_bandwidth_hz", s.mujoco.servo_bandwidth_hz);
      if (const auto t = mj->find("torque_limits_nm")) {
        const std::vector<double> v = t->numbers(6);
        for (int i = 0; i < 6; ++i) {
          if (!(v[static_cast<std::size_t>(i)] > 0.0)) t->fail("joint " + std::to_string(i + 1) + ": must be > 0 (N m)");
          s.mujoco.torque_limit_nm(i) = v[static_cast<std::size_t>(i)];
        }
      }
      s.mujoco.gravity_compensation = booleanOr(*mj, "gravity_compensation", s.mujoco.gravity_compensation);
      if (const std::string why = s.mujoco.validate(); !why.empty()) failAtPath(*mj, why);
    }
    if (s.plant == ArmPlantKind::Mujoco && !s.arm.chain.empty())
      sim->at("plant").fail("mujoco: the MuJoCo plant is built from a DH arm only (arm.model); a URDF arm runs "
                            "with plant: kinematic");
    if (s.plant == ArmPlantKind::Mujoco && !mujocoAvailable())
      sim->at("plant").fail("mujoco: this vservo was built without MuJoCo (install libmujoco-dev with "
                            "scripts/install-deps.sh and build again)");
    s.pixel_noise_px = nonNegativeOr(*sim, "pixel_noise_px", 0.0);
    if (const auto sl = sim->find("speed_limit"))
      s.sim.speed_limit = sl->oneOf({"scale", "stop"}) == "stop" ? SpeedLimitAction::Stop : SpeedLimitAction::Scale;
    if (const auto r = sim->find("joint_rate_hz")) s.sim.joint_rate_hz = r->positiveAtMost(kMaxRateHz);
    if (const auto r = sim->find("camera_fps")) s.sim.camera_fps = r->positiveAtMost(kMaxRateHz);
    if (const auto inv = sim->find("inverse")) s.sim.inverse = parseInverse(*inv);
    if (const std::string why = s.sim.validate(); !why.empty()) failAtPath(*sim, why);
    if (const auto mj = sim->find("mujoco")) {
      // The checks the MuJoCo plant makes when it is built, made here so that `vservo check`
      // refuses the file too, with the field's line.
      const double dt = 1.0 / s.sim.joint_rate_hz, ratio = dt / s.mujoco.timestep_s;
      const double substeps = std::round(ratio);
      if (substeps < 1.0 || std::abs(ratio - substeps) > 1e-9 * ratio)
        failAtPath(*mj, "timestep_s: must divide the joint period " + formatNumber(dt) + " s (1 / simulation.joint_rate_hz), got " +
                            formatNumber(s.mujoco.timestep_s) + " s (" + formatNumber(ratio, 4) + " steps per period)");
    }
  }
  const WorkspaceBounds defaults = defaultWorkspace(arm, s.eMc);
  s.workspace = root.has("workspace") ? parseWorkspace(root.at("workspace"), defaults) : defaults;

  // The goal's pose first (the start's IK branch is chosen with it; the goal is checked after the
  // start): a pose cdMo, or pixels of the square solved by PnP.
  const Field des = root.at("desired");
  des.expectKeys({"pose", "pixels", "max_pnp_rms_px"});
  if (des.has("pose") == des.has("pixels"))
    des.fail(des.has("pose") ? "give pose or pixels, not both" : "missing required field 'pixels' (or 'pose')");
  const Field des_src = des.at(des.has("pose") ? "pose" : "pixels");
  if (des.has("pose")) {
    if (des.has("max_pnp_rms_px")) des.at("max_pnp_rms_px").fail("max_pnp_rms_px is only used with pixels");
    s.cdMo = parsePose(des_src);
  } else {
    inf.desired_pixels = pixels4(des_src);
    inf.desired_from_pixels = true;
    const double max_rms = positiveOr(des, "max_pnp_rms_px", 1.0);
    s.cdMo = poseFromPixels(des_src, s.camera, s.target, inf.desired_pixels, max_rms, &inf.desired_pnp_rms_px);
  }
  const Points3x4 bP = s.target.pointsInBase();
  const Pose bMcd = s.target.bMo * s.cdMo.inverse();
  const Pose bMed = bMcd * s.eMc.inverse();

  // The start: joint angles, or a camera pose (initial.pose: cMo, the target seen from the
  // camera) or pixels of the square (PnP), turned into joint angles by the IK: the branch nearest
  // ik_reference_deg when given, else the one chooseStartConfiguration picks
  // (experiments/arm_check.hpp: the largest clearance to the joint limits and the wrist
  // singularity, at the start and at the goal on the same branch).
  const Field ini = root.at("initial");
  ini.expectKeys({"joints_deg", "pose", "pixels", "ik_reference_deg", "max_pnp_rms_px"});
  const int given = static_cast<int>(ini.has("joints_deg")) + static_cast<int>(ini.has("pose")) +
                    static_cast<int>(ini.has("pixels"));
  if (given != 1)
    ini.fail(given == 0 ? "missing required field: one of 'joints_deg', 'pose' (cMo) or 'pixels'"
                        : "give one of joints_deg, pose or pixels, not several");
  if (ini.has("joints_deg")) {
    for (const char* k : {"ik_reference_deg", "max_pnp_rms_px"})
      if (ini.has(k)) ini.at(k).fail(std::string(k) + " is only used with pose or pixels");
    const Field jf = ini.at("joints_deg");
    s.q0 = jointsDeg(jf);
    if (arm.withinLimits(s.q0)) {  // outside: ArmSetup::validate names the joint and its limits
      const Pose bMc0 = arm.fk(s.q0) * s.eMc;
      if (const std::string why = describeViewProblem(s.camera, viewTarget(s.camera, bMc0, bP)); !why.empty())
        jf.fail(why);
      if (workspaceMargin(s.workspace, bMc0.translation()) < 0.0)
        jf.fail("the camera is outside the workspace: " + describeWorkspacePosition(s.workspace, bMc0.translation()));
    }
  } else {
    const Field src = ini.at(ini.has("pose") ? "pose" : "pixels");
    Pose cMo;
    if (ini.has("pose")) {
      if (ini.has("max_pnp_rms_px")) ini.at("max_pnp_rms_px").fail("max_pnp_rms_px is only used with pixels");
      cMo = parsePose(src);
    } else {
      inf.initial_pixels = pixels4(src);
      inf.initial_from_pixels = true;
      const double max_rms = positiveOr(ini, "max_pnp_rms_px", 1.0);
      cMo = poseFromPixels(src, s.camera, s.target, inf.initial_pixels, max_rms, &inf.initial_pnp_rms_px);
    }
    const Pose bMc0 = s.target.bMo * cMo.inverse();
    if (const std::string why = describeViewProblem(s.camera, viewTarget(s.camera, bMc0, bP)); !why.empty())
      src.fail(why);
    if (workspaceMargin(s.workspace, bMc0.translation()) < 0.0)
      src.fail("the camera is outside the workspace: " + describeWorkspacePosition(s.workspace, bMc0.translation()));
    const Pose bMe = bMc0 * s.eMc.inverse();
    JointVector q;
    IkStatus st;
    if (const auto ref = ini.find("ik_reference_deg"))
      st = arm.ikNearest(bMe, jointsDeg(*ref), q, IkLimits::Enforce);
    else
      st = chooseStartConfiguration(arm, bMe, bMed, q);
    if (st != IkStatus::Ok)
      src.fail("the arm cannot reach this camera pose (inverse kinematics: " + std::string(toString(st)) +
               "; the camera would be " + formatNumber(bMc0.translation().norm(), "m", 4) +
               " from the base origin, the target " + formatNumber(cMo.translation().norm(), "m", 4) +
               " from the camera)");
    s.q0 = q;
  }
  // What the desired camera sees, then where it is, then whether the arm gets there: each failure
  // with its own cause (a target behind the camera is not "out of reach").
  if (const std::string why = describeViewProblem(s.camera, viewTarget(s.camera, bMcd, bP)); !why.empty())
    des_src.fail(why);
  if (workspaceMargin(s.workspace, bMcd.translation()) < 0.0)
    des_src.fail("the desired camera is outside the workspace: " +
                 describeWorkspacePosition(s.workspace, bMcd.translation()));
  {  // A goal the arm cannot reach within its joint limits can only end in a joint limit.
    JointVector qd;
    const IkStatus st = arm.ikNearest(bMed, s.q0, qd, IkLimits::Enforce);
    if (st != IkStatus::Ok)
      des_src.fail("the arm cannot reach the desired camera pose (inverse kinematics: " + std::string(toString(st)) +
                   "; the camera would be " + formatNumber(bMcd.translation().norm(), "m", 4) +
                   " from the base origin, the target " + formatNumber(s.cdMo.translation().norm(), "m", 4) +
                   " from the camera)");
  }
  // vision: images (rendered target, extracted corners; docs/vision.md)
  if (const auto v = root.find("vision"))
    s.vision = v->oneOf({"geometric", "images"}) == "images" ? VisionMode::Images : VisionMode::Geometric;
  const unsigned long seed = static_cast<unsigned long>(integerOr(root, "seed", 0, 0));
  s.seed = seed;
  if (const auto ce = root.find("calibration_error")) {
    ce->expectKeys({"camera", "hand_eye"});
    if (!ce->has("camera") && !ce->has("hand_eye")) ce->fail("give camera, hand_eye or both");
    if (const auto cam = ce->find("camera")) {
      cam->expectKeys({"fx_px", "fy_px", "u0_px", "v0_px"});
      s.intrinsics_error = {numberOr(*cam, "fx_px", 0.0), numberOr(*cam, "fy_px", 0.0), numberOr(*cam, "u0_px", 0.0),
                            numberOr(*cam, "v0_px", 0.0)};
    }
    if (const auto he = ce->find("hand_eye")) {
      // The controller's hand-eye transform is eMc * dT (dT in the camera frame).
      he->expectKeys({"translation_mm", "thetau_deg"});
      Vector3d t = Vector3d::Zero(), r = Vector3d::Zero();
      if (const auto f = he->find("translation_mm")) t = f->vec3() * 1e-3;
      if (const auto f = he->find("thetau_deg")) {
        r = f->vec3() * kRadPerDeg;
        if (r.norm() >= kPi) f->fail("the rotation must be less than 180 deg");
      }
      if (t.norm() > 0.5) he->at("translation_mm").fail("more than 500 mm: a typo, not a calibration error");
      s.hand_eye_error = poseFromTranslationRotationVector(t, r);
    }
  }
  if (s.pixel_noise_px > 0.0 && s.vision == VisionMode::Images)
    root.at("simulation").at("pixel_noise_px").fail("only with vision: geometric (rendered images have rendering.noise_std_grey)");
  s.render.background_level = 90.0;  // the target's face is light, its marks dark
  s.render.seed = seed;
  if (const auto r = root.find("rendering")) {
    const double level = s.render.background_level;
    s.render = parseRendering(*r, seed);
    if (!r->has("background_grey")) s.render.background_level = level;
  }
  if (const auto e = root.find("extraction")) s.corners = parseCornerExtraction(*e);
  if (s.vision == VisionMode::Geometric && (root.has("rendering") || root.has("extraction")))
    root.at(root.has("rendering") ? "rendering" : "extraction").fail("only used with vision: images");
  if (s.vision == VisionMode::Images && static_cast<double>(s.camera.width) * s.camera.height > 4096.0 * 4096.0)
    root.at("camera").fail("vision: images renders every frame: at most 4096 x 4096 pixels (16.8 Mpx), got " +
                           std::to_string(s.camera.width) + " x " + std::to_string(s.camera.height));
  return s;
}

StopRule parseArmStop(const Field& root, const StopRule& defaults) {
  const StopRule r = parseStopRule(root, "stop", defaults);
  // The run logs a row per camera frame: a longer run is a typo in a time or a rate.
  const double fps = root.has("simulation") ? numberOr(root.at("simulation"), "camera_fps", ArmSimSettings{}.camera_fps)
                                            : ArmSimSettings{}.camera_fps;
  if (r.max_time_s * fps > static_cast<double>(kMaxLoggedSteps))
    failAtPath(root, "stop.max_time_s: " + formatNumber(r.max_time_s) + " s at " + formatNumber(fps) +
                         " frames per second is more than " + std::to_string(kMaxLoggedSteps) +
                         " camera frames (rows of trajectory.csv)");
  return r;
}

ArmIbvsTask parseArmIbvsScenario(const Field& root, const std::string& name) {
  root.expectKeys({"kind", "name", "description", "camera", "arm", "hand_eye", "target", "initial",
                   "desired", "workspace", "controller", "simulation", "stop", "seed", "vision",
                   "rendering", "extraction", "calibration_error", "depth_estimate"});
  ArmIbvsTask t;
  t.name = name;
  t.setup = parseArmSetup(root);

  const Field ctl = root.at("controller");
  const auto type = ctl.find("type");
  if (type && type->oneOf({"ibvs", "predictive", "pbvs", "2.5d"}) == "predictive") {
    t.type = ArmControllerType::Predictive;
    if (!t.setup.arm.chain.empty())
      type->fail("predictive: the predictive controller needs a DH arm with its closed-form IK (arm.model); a URDF "
                 "arm runs with type: ibvs or kind: planning (docs/arms.md)");
    parsePredictiveController(ctl, t.predictive, t.depth);
    if (const auto d = root.find("depth_estimate")) {
      if (t.depth != DepthSource::BasePoints) d->fail("only used with controller.depth: estimated");
      parseArmDepthEstimate(*d, t.depth_estimate);
    }
  } else {
    if (const auto d = root.find("depth_estimate")) d->fail("only used with controller.type: predictive");
    const std::string kind = type ? type->text() : "ibvs";
    t.smooth_start = parseSmoothStart(ctl);
    double lambda = 0.0;
    if (kind == "ibvs") {
      parsePointIbvsController(ctl, t.controller, t.depth, t.constant_depth_m, t.saturation);
      lambda = t.controller.lambda;  // lambda_0 of an adaptive gain
    } else {
      t.type = kind == "pbvs" ? ArmControllerType::Pbvs : ArmControllerType::TwoHalfD;
      parsePoseLawController(ctl, kind, 4, t.pbvs, t.two_half_d, t.two_half_d_source, t.reference_point, t.saturation);
      lambda = kind == "pbvs" ? t.pbvs.gain.lambda_0 : t.two_half_d.gain.lambda_0;
    }
    // The law is applied once per camera frame: lambda T >= 2 overshoots the goal at every frame.
    const double period = 1.0 / t.setup.sim.camera_fps;
    if (lambda * period >= 2.0) {
      const bool adaptive = ctl.has("gain");
      (adaptive ? ctl.at("gain").at("lambda_0") : ctl.at("lambda"))
          .fail(std::string(adaptive ? "lambda_0" : "lambda") + " / camera_fps = " + formatNumber(lambda * period, 3) +
                " >= 2: each frame's step overshoots the goal and the law diverges; at most " +
                formatNumber(2.0 / period, 4) + " 1/s at " + formatNumber(t.setup.sim.camera_fps) + " frames per second");
    }
  }
  t.stop = parseArmStop(root, defaultArmStopRule());
  if (const std::string why = t.validate(); !why.empty()) failAtPath(root, why);
  return t;
}

PlanningArmTask parsePlanningScenario(const Field& root, const std::string& name) {
  root.expectKeys({"kind", "name", "description", "camera", "arm", "hand_eye", "target", "initial",
                   "desired", "workspace", "simulation", "depth_estimate", "planner", "aibvs", "stop",
                   "seed", "vision", "rendering", "extraction", "calibration_error"});
  PlanningArmTask t;
  t.name = name;
  t.setup = parseArmSetup(root);

  if (const auto d = root.find("depth_estimate")) {
    d->expectKeys({"baseline_m", "duration_s", "frames"});
    t.depth_frames = static_cast<int>(integerOr(*d, "frames", 1, 1, 1000));
    if (const auto b = d->find("baseline_m")) {
      t.depth_baseline_m = b->number();
      if (t.depth_baseline_m == 0.0) b->fail("must not be 0 (the camera must move)");
    }
    t.depth_duration_s = positiveOr(*d, "duration_s", t.depth_duration_s);
  }

  if (const auto p = root.find("planner")) {
    p->expectKeys({"mode", "model", "profile", "max_twist", "feature_weights", "samples_per_stage",
                   "reach_tolerance_px", "max_iterations", "solver_tolerance", "constraint_tolerance",
                   "joint_margin_deg", "constraints", "hessian", "constraint_aggregation"});
    PlannerSettings& ps = t.planner;
    if (const auto h = p->find("hessian"))
      ps.hessian = h->oneOf({"gauss_newton", "limited_memory"}) == "gauss_newton" ? PlannerHessian::GaussNewton
                                                                                  : PlannerHessian::LimitedMemory;
    if (const auto a = p->find("constraint_aggregation"))
      ps.constraint_aggregation = a->oneOf({"smooth_max", "per_sample"}) == "smooth_max"
                                      ? ConstraintAggregation::SmoothMax
                                      : ConstraintAggregation::PerSample;
    if (const auto m = p->find("mode"))
      t.mode = m->oneOf({"decoupled", "coupled"}) == "decoupled" ? PlanMode::Decoupled : PlanMode::Coupled;
    if (const auto m = p->find("model"))
      ps.model = m->oneOf({"exact", "fixed_interaction"}) == "exact" ? PredictionModel::Exact
                                                                       : PredictionModel::FixedInteraction;
    if (const auto pr = p->find("profile")) {
      pr->expectKeys({"shape", "t_f_s", "ramp_fraction"});
      if (const auto sh = pr->find("shape"))
        ps.profile.shape = profileShapeFromString(sh->oneOf({"half_sine", "trapezoid", "minimum_jerk"}));
      ps.profile.t_f = positiveOr(*pr, "t_f_s", ps.profile.t_f);
      if (const auto rf = pr->find("ramp_fraction")) {
        if (ps.profile.shape != ProfileShape::Trapezoid) rf->fail("ramp_fraction is only used by shape: trapezoid");
        ps.profile.ramp_fraction = rf->inRange(1e-6, 0.5);
      }
    }
    if (const auto mt = p->find("max_twist")) {
      const std::vector<double> v = mt->numbers(6);
      for (int k = 0; k < 6; ++k) {
        ps.max_twist(k) = v[static_cast<std::size_t>(k)];
        if (!(ps.max_twist(k) > 0.0)) (*mt)[static_cast<std::size_t>(k)].fail("must be > 0 (m/s or rad/s)");
      }
    }
    if (const auto fw = p->find("feature_weights")) {
      const std::vector<double> v = fw->numbers(6);
      for (int k = 0; k < 6; ++k) {
        ps.feature_weights(k) = v[static_cast<std::size_t>(k)];
        if (!(ps.feature_weights(k) >= 0.0)) (*fw)[static_cast<std::size_t>(k)].fail("must be >= 0");
      }
    }
    ps.samples_per_stage = static_cast<int>(integerOr(*p, "samples_per_stage", ps.samples_per_stage, 1, 100000));
    ps.reach_tolerance_px = positiveOr(*p, "reach_tolerance_px", ps.reach_tolerance_px);
    ps.max_iterations = static_cast<int>(integerOr(*p, "max_iterations", ps.max_iterations, 1, 1000000));
    ps.solver_tolerance = positiveOr(*p, "solver_tolerance", ps.solver_tolerance);
    ps.constraint_tolerance = positiveOr(*p, "constraint_tolerance", ps.constraint_tolerance);
    t.joint_margin_rad = nonNegativeOr(*p, "joint_margin_deg", 0.0) * kRadPerDeg;
    if (const auto c = p->find("constraints")) {
      c->expectKeys({"joint_limits", "workspace"});
      t.joint_limit_constraint = booleanOr(*c, "joint_limits", true);
      t.workspace_constraint = booleanOr(*c, "workspace", true);
    }
  }

  if (const auto a = root.find("aibvs")) {
    a->expectKeys({"kp", "kv", "depth", "max_time_s", "inverse"});
    t.aibvs.kp = positiveOr(*a, "kp", t.aibvs.kp);
    if (const auto kv = a->find("kv")) t.aibvs.kv = kv->nonNegative();
    if (const auto d = a->find("depth"))
      t.aibvs_depth = d->oneOf({"estimated", "true"}) == "true" ? DepthSource::Measured : DepthSource::BasePoints;
    t.aibvs_max_time_s = positiveOr(*a, "max_time_s", t.aibvs_max_time_s);
    if (const auto inv = a->find("inverse")) t.aibvs.inverse = parseInverse(*inv);
  }
  StopRule defaults = defaultArmStopRule();
  defaults.max_time_s = 120.0;
  t.stop = parseArmStop(root, defaults);
  if (const std::string why = t.validate(); !why.empty()) failAtPath(root, why);
  return t;
}

}  // namespace vservo::yaml
