// The trajectory planner (Keshmiri & Xie) on a 4-point task: plan the rotation then the
// translation with half-sine velocity profiles under twist bounds (docs/tutorial.md, step 6).
//
// Frames: c0 the initial camera frame; the plan's twists are in the (moving) camera frame, m/s and
// rad/s; image points normalised. Constraints along the trajectory (joint limits through the IK,
// the workspace) are optional TrajectoryConstraints: see planning/arm_constraints.hpp.
#include <cstdio>

#include <vservo/features/six_features.hpp>
#include <vservo/geometry/se3.hpp>
#include <vservo/planning/planner.hpp>

using namespace vservo;

int main() {
  // A 4 cm square seen from 0.4 m, to be seen rotated by 30 deg and from 0.3 m.
  Points3x4 oP;
  oP << -0.02, 0.02, 0.02, -0.02,
        -0.02, -0.02, 0.02, 0.02,
         0.0, 0.0, 0.0, 0.0;
  const Pose c0Mo = poseFromTranslationRotationVector({0.01, -0.005, 0.4}, {0.05, -0.04, 0.1});
  const Pose cdMo = poseFromTranslationRotationVector({0.0, 0.0, 0.3}, {0.0, 0.0, 0.5236});
  const Points3x4 c0P = c0Mo * oP;
  const Points4 s_star = projectPoints(cdMo * oP);

  PlannerSettings settings;
  settings.camera = CameraIntrinsics{440, 440, 120, 187, 320, 240};
  settings.profile.t_f = 10.0;  // s per stage
  PlanningProblem problem;
  problem.c0P = c0P;
  problem.s_star = s_star;
  const TrajectoryPlanner planner(settings);
  const PlanResult plan = planner.plan(problem, PlanMode::Decoupled);
  std::printf("plan %s in %.1f ms: %s\n", std::string(toString(plan.status)).c_str(), plan.wall_time_s * 1e3,
              plan.message.c_str());
  for (const StageReport& st : plan.stages)
    std::printf("  stage %-11s %-22s %2d iterations, v_m = [%.4f %.4f %.4f %.4f %.4f %.4f]\n", st.name.c_str(),
                st.solver_status.c_str(), st.iterations, st.v_m(0), st.v_m(1), st.v_m(2), st.v_m(3), st.v_m(4),
                st.v_m(5));
  std::printf("predicted final error: %.3f px (largest point)\n", plan.max_pixel_error);
  // Play the plan: the camera pose at the end is the plan's prediction.
  const Pose c0Mc = plan.plan.displacementAt(plan.plan.duration());
  const Points4 s_end = projectPoints(c0Mc.inverse() * c0P);
  std::printf("image at the end vs desired: %.2e (normalised)\n", (s_end - s_star).cwiseAbs().maxCoeff());
  return plan.status == PlanStatus::Reached ? 0 : 1;
}
