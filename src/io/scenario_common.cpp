#include "scenario_common.hpp"

#include <cmath>
#include <numbers>

#include "vservo/geometry/se3.hpp"
#include "vservo/core/units.hpp"

namespace vservo::yaml {

namespace {
}

CameraIntrinsics parseCamera(const Field& f) {
  f.expectKeys({"fx_px", "fy_px", "u0_px", "v0_px", "width_px", "height_px", "focal_length_m",
                "pixels_per_m", "distortion"});
  CameraIntrinsics c;
  const bool metric = f.has("focal_length_m") || f.has("pixels_per_m");
  if (metric) {
    if (f.has("fx_px") || f.has("fy_px"))
      f.fail("give either fx_px/fy_px or focal_length_m/pixels_per_m, not both");
    const double focal = f.at("focal_length_m").positive();
    const Field ppm = f.at("pixels_per_m");
    const Vector2d k = ppm.vec2();
    if (!(k.x() > 0.0) || !(k.y() > 0.0)) ppm.fail("both pixel densities must be > 0");
    c.fx = focal * k.x();
    c.fy = focal * k.y();
  } else {
    c.fx = f.at("fx_px").positive();
    c.fy = f.at("fy_px").positive();
  }
  c.u0 = f.at("u0_px").number();
  c.v0 = f.at("v0_px").number();
  c.width = static_cast<int>(f.at("width_px").integerInRange(1, kMaxImageSidePx));
  c.height = static_cast<int>(f.at("height_px").integerInRange(1, kMaxImageSidePx));
  if (const auto d = f.find("distortion")) c.distortion = parseDistortion(*d);
  if (const std::string why = c.validate(); !why.empty()) f.fail(why);
  return c;
}

LensDistortion parseDistortion(const Field& f) {
  f.expectKeys({"k1", "k2", "p1", "p2", "k3"});
  LensDistortion d;
  double* v[5] = {&d.k1, &d.k2, &d.p1, &d.p2, &d.k3};
  const char* names[5] = {"k1", "k2", "p1", "p2", "k3"};
  for (int i = 0; i < 5; ++i)
    if (const auto k = f.find(names[i])) *v[i] = k->inRange(-100.0, 100.0);
  if (const std::string why = d.validate(); !why.empty()) f.fail(why);
  return d;
}

Pose parsePose(const Field& f, const PoseFieldOptions& options) {
  if (options.frame_field) f.expectKeys({"frame", "translation_m", "translation_mm", "rpy_deg", "thetau_deg"});
  else f.expectKeys({"translation_m", "translation_mm", "rpy_deg", "thetau_deg"});
  Pose M = Pose::Identity();
  const bool m = f.has("translation_m"), mm = f.has("translation_mm");
  if (m && mm) f.at("translation_mm").fail("give the translation as translation_m or translation_mm, not both");
  if (m) M.translation() = f.at("translation_m").vec3();
  else if (mm) M.translation() = f.at("translation_mm").vec3() * 1e-3;
  else if (options.translation_required) f.fail("missing required field 'translation_m' (or 'translation_mm')");
  const bool rpy = f.has("rpy_deg"), tu = f.has("thetau_deg");
  if (rpy && tu) f.fail("give the rotation as rpy_deg or thetau_deg, not both");
  if (rpy) {
    const Vector3d a = f.at("rpy_deg").vec3() * kRadPerDeg;
    M.linear() = rotationFromRpy(a.x(), a.y(), a.z());
  } else if (tu) {
    M.linear() = expSO3(f.at("thetau_deg").vec3() * kRadPerDeg);
  }
  return M;
}

StopRule parseStopRule(const Field& f, const StopRule& defaults) {
  f.expectKeys({"feature_error", "pixel_error_px", "hold_s", "run_full_time", "max_time_s", "max_iterations",
                "divergence_error", "max_depth_m"});
  StopRule s = defaults;
  s.feature_error = positiveOr(f, "feature_error", s.feature_error);
  s.pixel_error_px = positiveOr(f, "pixel_error_px", s.pixel_error_px);
  s.hold_s = nonNegativeOr(f, "hold_s", s.hold_s);
  s.run_full_time = booleanOr(f, "run_full_time", s.run_full_time);
  s.max_time_s = positiveOr(f, "max_time_s", s.max_time_s);
  s.max_iterations = integerOr(f, "max_iterations", s.max_iterations, 1, kMaxLoggedSteps);
  s.divergence_error = positiveOr(f, "divergence_error", s.divergence_error);
  s.max_depth_m = positiveOr(f, "max_depth_m", s.max_depth_m);
  if (!(s.divergence_error > s.feature_error))
    (f.has("divergence_error") ? f.at("divergence_error") : f.at("feature_error"))
        .fail("divergence_error (" + formatNumber(s.divergence_error) + ") must be larger than feature_error (" +
              formatNumber(s.feature_error) + ")");
  if (s.run_full_time && !std::isfinite(s.max_time_s))
    f.at("run_full_time").fail("needs a max_time_s (the run goes on until then)");
  if (const std::string why = s.validate(); !why.empty()) failAtPath(f, why);
  return s;
}

StopRule parseStopRule(const Field& root, const char* key, const StopRule& defaults) {
  if (const auto f = root.find(key)) return parseStopRule(*f, defaults);
  return defaults;
}

InverseSettings parseInverse(const Field& f) {
  f.expectKeys({"method", "rank_tolerance", "damping", "max_condition"});
  InverseSettings s;
  if (const auto m = f.find("method")) {
    const std::string v = m->oneOf({"svd", "dls", "normal_equations"});
    s.method = v == "svd" ? InverseMethod::Svd
               : v == "dls" ? InverseMethod::DampedLeastSquares
                            : InverseMethod::NormalEquations;
  }
  if (const auto t = f.find("rank_tolerance")) s.rank_tolerance = t->inRange(0.0, 0.5);
  s.damping = nonNegativeOr(f, "damping", s.damping);
  if (s.method == InverseMethod::DampedLeastSquares && !f.has("damping"))
    f.fail("method dls needs a damping value (field 'damping', > 0)");
  if (s.method != InverseMethod::DampedLeastSquares && f.has("damping"))
    f.at("damping").fail("damping is only used by method dls");
  s.max_condition = positiveOr(f, "max_condition", s.max_condition);
  if (const std::string why = s.validate(); !why.empty()) failAtPath(f, why);
  return s;
}

VelocityLimits parseSaturation(const Field& f) {
  f.expectKeys({"linear_m_s", "angular_rad_s"});
  VelocityLimits v;
  v.linear = nonNegativeOr(f, "linear_m_s", 0.0);
  v.angular = nonNegativeOr(f, "angular_rad_s", 0.0);
  return v;
}

RenderSettings parseRendering(const Field& f, unsigned long seed) {
  f.expectKeys({"blur_sigma_px", "noise_std_grey", "gain", "offset_grey", "light_angle_deg",
                "background_grey", "background_texture_grey", "background_texture_scale_px", "seed"});
  RenderSettings r;
  r.blur_sigma_px = nonNegativeOr(f, "blur_sigma_px", r.blur_sigma_px);
  r.noise_std = nonNegativeOr(f, "noise_std_grey", r.noise_std);
  r.gain = positiveOr(f, "gain", r.gain);
  r.offset = numberOr(f, "offset_grey", r.offset);
  if (const auto a = f.find("light_angle_deg")) r.light_angle_deg = a->inRange(-89.0, 89.0);
  if (const auto b = f.find("background_grey")) r.background_level = b->inRange(0.0, 255.0);
  r.background_texture = nonNegativeOr(f, "background_texture_grey", r.background_texture);
  r.background_texture_scale_px = positiveOr(f, "background_texture_scale_px", r.background_texture_scale_px);
  r.seed = static_cast<unsigned long>(integerOr(f, "seed", static_cast<long>(seed), 0));
  if (const std::string why = r.validate(); !why.empty()) f.fail(why);
  return r;
}

MovingEdgeSettings parseExtraction(const Field& f) {
  f.expectKeys({"sample_step_px", "search_range_px", "end_margin_px", "min_gradient_grey_per_px",
                "min_points", "tukey_c"});
  MovingEdgeSettings m;
  m.sample_step_px = positiveOr(f, "sample_step_px", m.sample_step_px);
  m.search_range_px = positiveOr(f, "search_range_px", m.search_range_px);
  m.end_margin_px = nonNegativeOr(f, "end_margin_px", m.end_margin_px);
  m.min_gradient = positiveOr(f, "min_gradient_grey_per_px", m.min_gradient);
  m.min_points = static_cast<int>(integerOr(f, "min_points", m.min_points, 3, 100000));
  m.tukey_c = positiveOr(f, "tukey_c", m.tukey_c);
  if (const std::string why = m.validate(); !why.empty()) f.fail(why);
  return m;
}

CornerTrackerSettings parseCornerExtraction(const Field& f) {
  f.expectKeys({"harris_block_px", "harris_k", "search_radius_px", "init_radius_px", "subpix_half_window_px",
                "min_response_ratio", "refine_by_edges"});
  CornerTrackerSettings c;
  c.harris_block = static_cast<int>(integerOr(f, "harris_block_px", c.harris_block, 2));
  c.harris_k = positiveOr(f, "harris_k", c.harris_k);
  c.search_radius_px = positiveOr(f, "search_radius_px", c.search_radius_px);
  c.init_radius_px = positiveOr(f, "init_radius_px", c.init_radius_px);
  c.subpix_half_window = static_cast<int>(integerOr(f, "subpix_half_window_px", c.subpix_half_window, 2));
  c.min_response_ratio = positiveOr(f, "min_response_ratio", c.min_response_ratio);
  c.refine_by_edges = booleanOr(f, "refine_by_edges", c.refine_by_edges);
  if (const std::string why = c.validate(); !why.empty()) f.fail(why);
  return c;
}

AdaptiveGain parseGain(const Field& ctl) {
  const bool has_lambda = ctl.has("lambda"), has_gain = ctl.has("gain");
  if (has_lambda && has_gain) ctl.at("gain").fail("give lambda (a constant gain) or gain (adaptive), not both");
  if (!has_lambda && !has_gain) ctl.fail("missing required field 'lambda' (or 'gain')");
  if (has_lambda) return AdaptiveGain::constant(ctl.at("lambda").positive());
  const Field g = ctl.at("gain");
  g.expectKeys({"lambda_0", "lambda_inf", "slope_0"});
  AdaptiveGain a;
  a.lambda_0 = g.at("lambda_0").positive();
  a.lambda_inf = g.at("lambda_inf").positive();
  a.slope_0 = g.at("slope_0").nonNegative();
  if (const std::string why = a.validate(); !why.empty()) {
    const std::size_t colon = why.find(':');
    g.at(why.substr(0, colon)).fail(why.substr(colon + 2));
  }
  return a;
}

SmoothStart parseSmoothStart(const Field& ctl) {
  SmoothStart s;
  s.mu = nonNegativeOr(ctl, "mu", 0.0);
  return s;
}

InteractionAt parseInteraction(const Field& f) {
  const std::string v = f.oneOf({"current", "desired", "mean"});
  return v == "current" ? InteractionAt::Current : v == "desired" ? InteractionAt::Desired : InteractionAt::Mean;
}

void refuseOtherLawFields(const Field& ctl, const std::string& type) {
  const auto only = [&](const char* key, const char* law) {
    if (ctl.has(key) && type != law)
      ctl.at(key).fail(std::string("only used with type: ") + law + " (this controller is type: " + type + ")");
  };
  only("error", "pbvs");
  only("rotation", "2.5d");
  only("reference_point", "2.5d");
  only("features", "task");
  if (type == "pbvs" || type == "2.5d" || type == "task")
    for (const char* key : {"depth", "depth_m"})
      if (ctl.has(key))
        ctl.at(key).fail("only used with type: ibvs (" + type + " takes its depths from the pose or the homography)");
}

void parsePoseLawController(const Field& ctl, const std::string& type, long n_points, PbvsSettings& pbvs,
                            TwoHalfDSettings& two_half_d, TwoHalfDSource& source, int& reference_point,
                            VelocityLimits& saturation) {
  refuseOtherLawFields(ctl, type);
  ctl.expectKeys({"type", "lambda", "gain", "mu", "interaction", "inverse", "saturation", "error", "rotation",
                  "reference_point"});
  const AdaptiveGain gain = parseGain(ctl);
  InteractionAt interaction = InteractionAt::Current;
  if (const auto ia = ctl.find("interaction")) interaction = parseInteraction(*ia);
  InverseSettings inverse;
  if (const auto inv = ctl.find("inverse")) inverse = parseInverse(*inv);
  if (const auto sat = ctl.find("saturation")) saturation = parseSaturation(*sat);
  if (type == "pbvs") {
    pbvs.gain = gain;
    pbvs.interaction = interaction;
    pbvs.inverse = inverse;
    if (const auto e = ctl.find("error")) pbvs.error = e->oneOf({"cdMc", "cMo"}) == "cdMc" ? PbvsError::CdMc : PbvsError::CMo;
    return;
  }
  two_half_d.gain = gain;
  two_half_d.interaction = interaction;
  two_half_d.inverse = inverse;
  if (const auto r = ctl.find("rotation"))
    source = r->oneOf({"homography", "pose"}) == "homography" ? TwoHalfDSource::Homography : TwoHalfDSource::Pose;
  if (const auto r = ctl.find("reference_point")) reference_point = static_cast<int>(r->integerInRange(1, n_points) - 1);
}

void parseTaskController(const Field& ctl, long n_points, TaskSettings& task,
                         std::vector<TaskControllerFeature>& features, VelocityLimits& saturation) {
  refuseOtherLawFields(ctl, "task");
  ctl.expectKeys({"type", "lambda", "gain", "mu", "interaction", "inverse", "saturation", "features"});
  task.gain = parseGain(ctl);
  if (const auto ia = ctl.find("interaction")) task.interaction = parseInteraction(*ia);
  if (const auto inv = ctl.find("inverse")) task.inverse = parseInverse(*inv);
  if (const auto sat = ctl.find("saturation")) saturation = parseSaturation(*sat);
  const Field list = ctl.at("features");
  if (list.size() == 0) list.fail("a task needs at least one feature");
  if (list.size() > 1024) list.fail("at most 1024 features, got " + std::to_string(list.size()));
  features.clear();
  for (std::size_t k = 0; k < list.size(); ++k) {
    const Field f = list[k];
    const std::string kind = f.at("feature").oneOf({"point", "line", "translation", "theta_u", "log_depth"});
    TaskControllerFeature out;
    if (kind == "point" || kind == "log_depth") {
      f.expectKeys({"feature", "point"});
      out.kind = kind == "point" ? TaskFeatureKind::Point : TaskFeatureKind::LogDepth;
      out.point = static_cast<int>(f.at("point").integerInRange(1, n_points) - 1);
    } else if (kind == "line") {
      f.expectKeys({"feature", "points"});
      const Field pts = f.at("points");
      if (pts.size() != 2) pts.fail("a line is given by 2 points of target.points_m, got " + std::to_string(pts.size()));
      out.kind = TaskFeatureKind::Line;
      out.point = static_cast<int>(pts[0].integerInRange(1, n_points) - 1);
      out.point2 = static_cast<int>(pts[1].integerInRange(1, n_points) - 1);
      if (out.point == out.point2) pts[1].fail("a line needs two different points, got point " + std::to_string(out.point + 1) + " twice");
    } else if (kind == "translation") {
      f.expectKeys({"feature", "of"});
      out.kind = f.at("of").oneOf({"cdMc", "cMo"}) == "cdMc" ? TaskFeatureKind::TranslationCdMc : TaskFeatureKind::TranslationCMo;
    } else {
      f.expectKeys({"feature", "of"});
      out.kind = f.at("of").oneOf({"cdRc", "cRcd"}) == "cdRc" ? TaskFeatureKind::ThetaUCdRc : TaskFeatureKind::ThetaUCRcd;
    }
    features.push_back(out);
  }
}

void parsePointIbvsController(const Field& ctl, PointIbvsSettings& settings, DepthSource& depth,
                              double& constant_depth_m, VelocityLimits& saturation) {
  refuseOtherLawFields(ctl, "ibvs");
  ctl.expectKeys({"type", "lambda", "gain", "mu", "interaction", "depth", "depth_m", "inverse", "saturation"});
  const AdaptiveGain gain = parseGain(ctl);
  settings.lambda = gain.lambda_0;
  if (ctl.has("gain")) settings.adaptive = gain;
  if (const auto ia = ctl.find("interaction")) {
    const std::string v = ia->oneOf({"current", "desired", "mean"});
    settings.interaction = v == "current"   ? InteractionAt::Current
                           : v == "desired" ? InteractionAt::Desired
                                            : InteractionAt::Mean;
  }
  if (const auto d = ctl.find("depth")) {
    const std::string v = d->oneOf({"true", "desired", "constant"});
    depth = v == "true" ? DepthSource::Measured : v == "desired" ? DepthSource::Desired : DepthSource::Constant;
  }
  if (depth == DepthSource::Constant) constant_depth_m = ctl.at("depth_m").positive();
  else if (ctl.has("depth_m")) ctl.at("depth_m").fail("depth_m is only used with depth: constant");
  if (const auto inv = ctl.find("inverse")) settings.inverse = parseInverse(*inv);
  if (const auto sat = ctl.find("saturation")) saturation = parseSaturation(*sat);
}

}  // namespace vservo::yaml
