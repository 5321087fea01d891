// The I4R parallel robot: inverse and forward kinematics, then the leg-edge controller in the servo
// loop, fed by the simulator's rod edges (docs/tutorial.md, step 5).
//
// Frames: b the robot base (centre of the motor plane, z up; the plate hangs below it at z < 0),
// c the camera fixed to the base looking down at the rods (cMb: the base seen from the camera), p
// the pixel frame. The controller's only input is the 16
// rod edges as pixel lines: no joint value enters it (the robot has no joint sensors). SI units:
// metres, radians, seconds.
#include <cstdio>
#include <numbers>

#include <vservo/control/leg_edge_controller.hpp>
#include <vservo/loop/servo_loop.hpp>
#include <vservo/robots/i4r.hpp>
#include <vservo/simulation/i4r_robot.hpp>
#include <vservo/simulation/rod_cameras.hpp>
#include <vservo/vision/feature_extractor.hpp>

using namespace vservo;

int main() {
  const double deg = std::numbers::pi / 180.0;
  const I4rModel robot;  // the documented geometry (docs/i4r.md)
  const I4rPose goal{Vector3d(0.150, 0.050, -1.000), 20 * deg};
  const I4rPose start{Vector3d(0.0, 0.0, -0.950), 0.0};

  // 1 kinematics. IK: one set of motor angles per pose (the working mode of each leg).
  JointVector4 q_goal;
  if (inverseKinematics(robot, goal, q_goal) != IkStatus::Ok) return 1;
  // FK from the motor angles has two assembly modes; the default guess is in the working one
  // (plate below the motors) and the result says which mode it converged to.
  const FkResult fk = forwardKinematics(robot, q_goal);
  std::printf("FK of the goal's joints: E = (%.6f, %.6f, %.6f) m, theta %.3f deg, assembly %s\n", fk.pose.E.x(),
              fk.pose.E.y(), fk.pose.E.z(), fk.pose.theta / deg, std::string(toString(fk.assembly)).c_str());
  if (!fk.working() || (fk.pose.E - goal.E).norm() > 1e-9) return 1;

  // 2 the simulator: a kinematic I4R driven at 100 Hz, a camera at the base's origin looking down
  //   (its z axis along -z of the base), taking a frame every cycle.
  KinematicI4r sim(robot, start, 100.0);
  RodCameraSettings cs;
  cs.camera = CameraIntrinsics{600, 600, 512, 384, 1024, 768};  // fx, fy, u0, v0 (px), width, height
  cs.cMb = Pose::Identity();
  cs.cMb.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();  // c_R_b: x kept, y and z flipped
  cs.cycles_per_frame = 1;
  RodEdgeCamera camera(cs, sim);
  PassThroughExtractor extractor(0, 16);  // the camera already gives lines

  // 3 the controller knows the model, the intrinsics and the camera pose; it is shown the edges of
  //   the robot at the goal (teach by showing).
  LegEdgeModel model;
  model.kinematics = robot;
  model.camera = cs.camera;
  model.cMb = cs.cMb;
  LegEdgeController ctl(model, LegEdgeSettings{});
  Measurements desired(0, 16);
  camera.observe(q_goal, goal, 0.0, desired);
  ctl.setDesired(desired);

  // 4 the loop, stopped when the edge error is below 1e-9 or after 60 s.
  ServoLoop loop(sim, camera, extractor);
  LoopRun run;
  run.controller = &ctl;
  run.stop.feature_error = 1e-9;
  run.stop.max_time_s = 60.0;
  const LoopResult r = loop.run(run);
  const I4rPose& p = sim.pose();
  std::printf("%s after %.2f s: E error %.2e m, theta error %.2e deg\n", std::string(toString(r.status)).c_str(),
              r.time_s, (p.E - goal.E).norm(), std::abs(p.theta - goal.theta) / deg);
  return r.status == RunStatus::Converged && (p.E - goal.E).norm() < 1e-6 ? 0 : 1;
}
