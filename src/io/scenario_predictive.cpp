// Parser of the predictive controller's blocks of an arm_ibvs scenario (controller.type:
// predictive; planning/predictive.hpp). Schema: docs/scenarios.md, docs/predictive.md.
#include <numbers>

#include "scenario_arm.hpp"
#include "scenario_common.hpp"
#include "vservo/core/units.hpp"

namespace vservo::yaml {

namespace {

Vector6d six(const Field& f, bool positive) {
  const std::vector<double> v = f.numbers(6);
  Vector6d out;
  for (int k = 0; k < 6; ++k) {
    out(k) = v[static_cast<std::size_t>(k)];
    if (positive ? !(out(k) > 0.0) : !(out(k) >= 0.0))
      f[static_cast<std::size_t>(k)].fail(positive ? "must be > 0" : "must be >= 0");
  }
  return out;
}

ConstraintMode modeOf(const Field& f) {
  const std::string m = f.oneOf({"hard", "soft", "off"});
  return m == "hard" ? ConstraintMode::Hard : m == "soft" ? ConstraintMode::Soft : ConstraintMode::Off;
}
}  // namespace

void parsePredictiveController(const Field& ctl, PredictiveSettings& s, DepthSource& depth) {
  ctl.expectKeys({"type", "depth", "horizon_s", "samples", "blocks", "first_block_s", "solve_every", "max_twist", "feature_weights",
                  "terminal_weight", "point_weight", "rate_weight", "effort_weight", "constraints", "solver"});
  depth = DepthSource::Measured;
  if (const auto d = ctl.find("depth"))
    depth = d->oneOf({"true", "estimated"}) == "true" ? DepthSource::Measured : DepthSource::BasePoints;
  s.horizon_s = positiveOr(ctl, "horizon_s", s.horizon_s);
  if (const auto h = ctl.find("horizon_s"); h && s.horizon_s > 600.0) h->fail("must be at most 600 s");
  s.samples = static_cast<int>(integerOr(ctl, "samples", s.samples, 1, 200));
  s.blocks = static_cast<int>(integerOr(ctl, "blocks", s.blocks, 1, kMaxPredictiveBlocks));
  if (s.blocks > s.samples) ctl.at("blocks").fail("must not exceed samples (each block needs a sample)");
  if (const auto fb = ctl.find("first_block_s")) {
    s.first_block_s = fb->nonNegative();
    if (s.first_block_s > 0.0 && s.blocks < 2) fb->fail("needs blocks >= 2");
    if (s.first_block_s >= s.horizon_s) fb->fail("must be less than horizon_s");
  }
  s.solve_every = static_cast<int>(integerOr(ctl, "solve_every", s.solve_every, 1, 100000));
  if (const auto f = ctl.find("max_twist")) s.max_twist = six(*f, true);
  if (const auto f = ctl.find("feature_weights")) s.feature_weights = six(*f, false);
  if (const auto f = ctl.find("rate_weight")) s.rate_weight = six(*f, false);
  s.terminal_weight = nonNegativeOr(ctl, "terminal_weight", s.terminal_weight);
  s.point_weight = nonNegativeOr(ctl, "point_weight", s.point_weight);
  s.effort_weight = nonNegativeOr(ctl, "effort_weight", s.effort_weight);
  if (s.feature_weights.maxCoeff() <= 0.0 && s.point_weight <= 0.0)
    ctl.at(ctl.has("feature_weights") ? "feature_weights" : "point_weight")
        .fail("at least one feature weight (or point_weight) must be > 0");
  if (const auto c = ctl.find("constraints")) {
    c->expectKeys({"visibility", "joint_limits", "joint_speeds", "workspace"});
    if (const auto v = c->find("visibility")) {
      v->expectKeys({"mode", "margin_px", "penalty"});
      if (const auto m = v->find("mode")) s.modes[kVisibility] = modeOf(*m);
      s.visibility_margin_px = nonNegativeOr(*v, "margin_px", s.visibility_margin_px);
      s.penalty[kVisibility] = positiveOr(*v, "penalty", s.penalty[kVisibility]);
    }
    if (const auto j = c->find("joint_limits")) {
      j->expectKeys({"mode", "margin_deg", "penalty"});
      if (const auto m = j->find("mode")) s.modes[kJointLimits] = modeOf(*m);
      if (const auto mg = j->find("margin_deg")) s.joint_margin_rad = mg->inRange(0.0, 57.0) * kRadPerDeg;
      s.penalty[kJointLimits] = positiveOr(*j, "penalty", s.penalty[kJointLimits]);
    }
    if (const auto j = c->find("joint_speeds")) {
      j->expectKeys({"mode", "fraction", "penalty"});
      if (const auto m = j->find("mode")) s.modes[kJointSpeeds] = modeOf(*m);
      if (const auto fr = j->find("fraction")) {
        s.joint_speed_fraction = fr->positiveAtMost(1.0);
      }
      s.penalty[kJointSpeeds] = positiveOr(*j, "penalty", s.penalty[kJointSpeeds]);
    }
    if (const auto w = c->find("workspace")) {
      w->expectKeys({"mode", "margin_m", "penalty"});
      s.workspace_margin_m = nonNegativeOr(*w, "margin_m", s.workspace_margin_m);
      if (const auto m = w->find("mode")) s.modes[kWorkspace] = modeOf(*m);
      s.penalty[kWorkspace] = positiveOr(*w, "penalty", s.penalty[kWorkspace]);
    }
  }
  if (const auto so = ctl.find("solver")) {
    so->expectKeys({"max_iterations", "tolerance", "acceptable_tolerance", "deadline_s", "aggregation", "aggregation_slack",
                    "hessian", "mode"});
    if (const auto h = so->find("hessian")) s.exact_hessian = h->oneOf({"exact", "gauss_newton"}) == "exact";
    s.acceptable_tolerance = positiveOr(*so, "acceptable_tolerance", s.acceptable_tolerance);
    if (const auto a = so->find("aggregation"))
      s.per_sample_constraints = a->oneOf({"smooth_max", "per_sample"}) == "per_sample";
    s.max_iterations = static_cast<int>(integerOr(*so, "max_iterations", s.max_iterations, 1, 100000));
    s.tolerance = positiveOr(*so, "tolerance", s.tolerance);
    s.deadline_s = nonNegativeOr(*so, "deadline_s", s.deadline_s);
    if (const auto a = so->find("aggregation_slack")) s.aggregation_slack = a->positiveAtMost(0.1);
    if (const auto m = so->find("mode"))
      s.solve_mode = m->oneOf({"synchronous", "background"}) == "background" ? PredictiveSolveMode::Background
                                                                            : PredictiveSolveMode::Synchronous;
  }
}

void parseArmDepthEstimate(const Field& d, ArmDepthEstimateSettings& s) {
  d.expectKeys({"baseline_m", "duration_s", "frames"});
  s.frames = static_cast<int>(integerOr(d, "frames", 1, 1, 1000));
  if (const auto b = d.find("baseline_m")) {
    s.baseline_m = b->number();
    if (s.baseline_m == 0.0) b->fail("must not be 0 (the camera must move)");
  }
  s.duration_s = positiveOr(d, "duration_s", s.duration_s);
}

}  // namespace vservo::yaml
