// describeRun / describeFullTimeRun: one line per run for people (experiments/run_result.hpp).
#include <cmath>
#include <sstream>

#include "vservo/core/format.hpp"
#include "vservo/experiments/run_result.hpp"

namespace vservo {

namespace {
std::string seconds(double t) { return formatNumber(t, 4) + " s"; }

std::string frames(long n) { return std::to_string(n) + (n == 1 ? " frame" : " frames"); }

/// "converged at t = 12.38 s" / "joint_limit at t = 1.52 s": when the run ended with its status,
/// or (a converged run that went on to the end) when it first converged.
std::string whenLine(const RunSummary& s, double first_converged_s) {
  std::ostringstream m;
  m << toString(s.status);
  if (s.converged() && std::isfinite(first_converged_s) && first_converged_s < s.sim_time_s - 1e-9)
    m << " at t = " << seconds(first_converged_s) << " (ran on to the end, " << seconds(s.sim_time_s) << ", "
      << frames(s.iterations) << ")";
  else
    m << " at t = " << seconds(s.sim_time_s) << " (" << frames(s.iterations) << ")";
  return m.str();
}

std::string planningLine(const RunSummary& s) {
  const PlanningRunDetails& p = *s.planning;
  std::ostringstream m;
  m << toString(s.status) << " at t = " << seconds(s.sim_time_s) << ": ";
  if (!p.depth_estimate.attempted) {
    m << "stopped before the depth estimate";
  } else {
    m << "depth estimate " << (p.depth_estimate.ok ? "" : "failed ") << seconds(p.depth_estimate.duration_s);
    if (!p.planning) {
      m << ", no plan";
    } else {
      const PlanningReport& r = *p.planning;
      m << ", plan " << r.status << " (" << r.stages.size() << (r.stages.size() == 1 ? " stage" : " stages");
      bool first = true;
      for (const PlanStageReport& st : r.stages) {
        m << (first ? ": " : ", ") << st.name;
        if (st.t_f_s) m << " " << seconds(*st.t_f_s);
        first = false;
      }
      m << ")";
      if (p.execution && std::isfinite(p.execution->final_max_pixel_error_px))
        m << ", executed to " << formatNumber(p.execution->final_max_pixel_error_px, 3) << " px";
      if (p.aibvs.frames > 0)
        m << ", AIBVS " << frames(p.aibvs.frames) << " (" << seconds(p.aibvs.time_s) << ")";
    }
  }
  if (s.arm && std::isfinite(s.arm->final_feature_error_px_max))
    m << "; final error " << formatNumber(s.arm->final_feature_error_px_max, 3) << " px";
  return m.str();
}
}  // namespace

std::string describeRun(const RunSummary& s) {
  if (s.planning) {
    std::string line = planningLine(s);
    if (!s.message.empty() && !s.converged()) line += ": " + s.message;
    return line;
  }
  // A converged ibvs / arm_ibvs run's message is describeFullTimeRun's (when it ran on).
  const bool full_time_message = s.converged() && !s.i4r && !s.hexapod && !s.message.empty();
  const double first = s.i4r ? s.i4r->first_converged_s : s.hexapod ? s.hexapod->first_converged_s : kNoValue;
  std::string line = full_time_message ? s.message + " (" + frames(s.iterations) + ")" : whenLine(s, first);
  if (s.arm && std::isfinite(s.arm->final_feature_error_px_max))
    line += ", final error " + formatNumber(s.arm->final_feature_error_px_max, 3) + " px";
  else if (s.ibvs && std::isfinite(s.ibvs->final_feature_error_px_max))
    line += ", final error " + formatNumber(s.ibvs->final_feature_error_px_max, 3) + " px";
  else if (s.i4r)
    line += ", final position error " + formatNumber(s.i4r->final_position_error_mm.norm(), 3) + " mm";
  else if (s.hexapod)
    line += ", final platform error " + formatNumber(s.hexapod->final_position_error_mm.norm(), 3) + " mm, " +
            formatNumber(s.final_rotation_error_deg, 3) + " deg";
  if (std::isfinite(s.final_feature_error)) line += ", |e| = " + formatNumber(s.final_feature_error, 3);
  // Why a run stopped (the arm's bound, the loop's watchdog) is in the message.
  if (!s.message.empty() && !s.converged()) line += ": " + s.message;
  // A hexapod whose image error converged at a wrong pose (the hidden robot's other mode).
  if (s.hexapod && s.hexapod->wrong_pose_detected) line += "; WRONG POSE: " + s.message;
  return line;
}

std::string describeFullTimeRun(const StopRule& stop, const LoopResult& r) {
  if (!stop.run_full_time || r.status != RunStatus::Converged || !std::isfinite(r.first_converged_s) ||
      !(r.first_converged_s < r.time_s - 1e-9))
    return {};
  return "converged at t = " + seconds(r.first_converged_s) + " and held to the end (" + seconds(r.time_s) + ")";
}

}  // namespace vservo
