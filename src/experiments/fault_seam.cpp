#include "fault_seam.hpp"

#include <limits>

#include "vservo/core/units.hpp"

namespace vservo::detail {

namespace {
thread_local FaultInjection g_fault;
}  // namespace

void setFaultInjection(const FaultInjection& fault) { g_fault = fault; }
const FaultInjection& faultInjection() { return g_fault; }

void FaultyExtractor::extract(const Frame& frame, Measurements& out) {
  inner_.extract(frame, out);
  if (!armed_) return;
  ++frame_;
  if (frame_ < fault_.step) return;
  using K = FaultInjection::Kind;
  if (fault_.kind == K::NanMeasurement) {
    if (out.pointCount() > 0) out.uv(0, 0) = out.xy(0, 0) = kNaN;
    else if (out.lineCount() > 0) out.lines(0, 0) = kNaN;
  } else if (fault_.kind == K::LostFeature) {
    if (out.pointCount() > 0) out.point_status[0] = FeatureStatus::NotFound;
    else if (out.lineCount() > 0) out.line_status[0] = FeatureStatus::NotFound;
  }
}

StepStatus FaultyController::update(const ControlInput& in, Command& command) {
  const StepStatus st = inner_.update(in, command);
  if (in.measurements) ++frame_;
  if (st == StepStatus::Ok && in.measurements && frame_ >= fault_.step &&
      fault_.kind == FaultInjection::Kind::NanCommand)
    command.value(0) = kNaN;
  return st;
}

bool FaultyDepth::depths(const ControlInput& in, const Measurements& m, Eigen::VectorXd& Z) {
  const bool ok = inner_.depths(in, m, Z);
  ++frame_;
  if (ok && frame_ >= fault_.step && fault_.kind == FaultInjection::Kind::NanDepth && Z.size() > 0) Z(0) = kNaN;
  return ok;
}

}  // namespace vservo::detail
