// vservo check FILE: a scenario examined before it is run (docs/cli.md). The file is loaded with
// every load-time check (a setup that cannot run is refused there, naming the field); for one
// that loads, the start and the goal are printed with their margins, each with the nearest bound
// named, and anything close to a bound is flagged "near".
#include <cmath>
#include <iostream>
#include <sstream>
#include <variant>

#include "commands.hpp"
#include "vservo/core/error.hpp"
#include "vservo/core/format.hpp"
#include "vservo/core/text.hpp"
#include "vservo/experiments/arm_check.hpp"
#include "vservo/geometry/se3.hpp"
#include "vservo/io/scenario_file.hpp"
#include "vservo/robots/i4r_rod_image.hpp"
#include "vservo/simulation/hexapod_robot.hpp"
#include "vservo/core/units.hpp"

namespace vservo::app {

namespace {

// What "near" means in the printout (a warning, never a refusal).
constexpr double kNearJointDeg = 5.0;
constexpr double kNearWristDeg = 5.0;
constexpr double kNearBorderPx = 10.0;

std::string brief(double v, int sig = 4) { return formatNumber(v, sig); }

std::string vec(const Eigen::VectorXd& v, double scale, int sig = 4) {
  std::string s = "(";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + brief(v(i) * scale, sig);
  return s + ")";
}

std::string poseLine(const Pose& aMb, const char* name) {
  return std::string(name) + ": translation " + vec(aMb.translation(), 1.0) + " m, theta u " +
         vec(logSO3(aMb.linear()), kDegPerRad) + " deg";
}

std::string near(bool is_near) { return is_near ? "  <- near" : ""; }

/// Every point's pixel and depth, and the one nearest a border.
void printPoints(std::ostream& o, const std::vector<TargetPointView>& view, int& nears) {
  int worst = 0;
  for (std::size_t i = 0; i < view.size(); ++i) {
    const TargetPointView& v = view[i];
    o << "    point " << i + 1 << ": ";
    if (!v.inFront())
      o << "behind the camera (Z = " << brief(v.Z) << " m)\n";
    else
      o << "(" << brief(v.uv.x(), 5) << ", " << brief(v.uv.y(), 5) << ") px, Z = " << brief(v.Z) << " m, "
        << (v.inImage() ? brief(v.border_margin_px) + " px inside the " : brief(-v.border_margin_px) + " px beyond the ")
        << v.border << " border\n";
    if (v.border_margin_px < view[static_cast<std::size_t>(worst)].border_margin_px) worst = static_cast<int>(i);
  }
  const TargetPointView& w = view[static_cast<std::size_t>(worst)];
  const bool close = w.border_margin_px < kNearBorderPx;
  nears += close;
  o << "    nearest the image border: point " << worst + 1
    << (w.inFront() ? ", " + brief(w.border_margin_px) + " px from the " + w.border + " border" : ", behind the camera")
    << near(close) << "\n";
}

void printArmPose(std::ostream& o, const SerialArm& arm, const WorkspaceBounds& ws, const ArmPoseCheck& c,
                  int& nears) {
  o << "  " << poseLine(c.bMc, "camera bMc") << "\n";
  o << "  " << poseLine(c.cMo, "target cMo") << "\n";
  o << "  reachable: " << (c.ik == IkStatus::Ok ? "yes" : std::string("no (") + std::string(toString(c.ik)) + ")");
  if (arm.ikNumerical()) {  // a URDF chain: no branch signs, the solutions the multi-start found
    o << (c.ik == IkStatus::Ok ? ", numerical IK" : "") << "; " << c.branches_within_limits
      << " distinct solutions found inside the joint limits (multi-start, docs/arms.md)\n";
  } else {
    if (c.ik == IkStatus::Ok)
      o << ", IK branch (shoulder " << std::showpos << int(c.branch.shoulder) << ", elbow " << int(c.branch.elbow)
        << ", wrist " << int(c.branch.wrist) << std::noshowpos << ")";
    o << "; " << c.branches_within_limits << " of the pose's closed-form branches are inside the joint limits\n";
  }
  if (c.q.size() == arm.dof()) {
    o << "  joints: " << vec(c.q, kDegPerRad) << " deg\n";
    const bool jn = c.joint_margin_rad(c.tightest_joint) * kDegPerRad < kNearJointDeg;
    o << "  joint margin: " << describeJointMargin(arm, c) << near(jn) << "\n";
    const bool wn = c.wrist_singularity_rad * kDegPerRad < kNearWristDeg;  // false for NaN
    if (std::isnan(c.wrist_singularity_rad))
      o << "  wrist: no spherical-wrist closed form for this arm (no wrist singularity distance)\n";
    else
      o << "  wrist: " << brief(c.wrist_singularity_rad * kDegPerRad) << " deg from its singularity (theta_5 = 0 or 180 deg)"
        << near(wn) << "\n";
    nears += jn + wn;
  }
  // Margins are in metres (radius) or radians (angles): 0.01 is 1 cm or 0.57 deg.
  const bool wsn = c.workspace.nearestMargin() < 0.01;
  o << "  workspace: " << describeWorkspacePosition(ws, c.bMc.translation()) << near(wsn) << "\n";
  nears += wsn;
  o << "  target points:\n";
  printPoints(o, std::vector<TargetPointView>(c.view.begin(), c.view.end()), nears);
}

void checkArm(std::ostream& o, const ArmSetup& setup, int& nears) {
  const SerialArm arm(setup.arm);
  const ArmSetupCheck c = checkArmSetup(setup);
  o << "start (initial):\n";
  printArmPose(o, arm, setup.workspace, c.initial, nears);
  o << "goal (desired):\n";
  printArmPose(o, arm, setup.workspace, c.desired, nears);
  if (arm.ikNumerical()) {
    o << "  numerical IK (no branches): "
      << (c.desired_on_initial_branch ? "the goal's joints are the solution found nearest the start's"
                                      : "NO goal solution inside the limits was found by the multi-start")
      << "\n";
    nears += !c.desired_on_initial_branch;
    return;
  }
  o << "  " << (c.desired_on_initial_branch
                    ? "on the start's IK branch (IBVS can reach it without crossing a singularity)"
                    : "NOT on the start's IK branch: the arm would have to cross a singularity to reach it")
    << "\n";
  nears += !c.desired_on_initial_branch;
}

void checkIbvs(std::ostream& o, const PointIbvsTask& t, int& nears) {
  for (const auto* which : {&t.cMo, &t.cdMo}) {
    const bool start = which == &t.cMo;
    o << (start ? "start (initial_pose):\n" : "goal (desired_pose):\n");
    o << "  " << poseLine(*which, "target cMo") << "\n";
    std::vector<TargetPointView> view;
    for (Eigen::Index i = 0; i < t.oP.cols(); ++i) view.push_back(viewPoint(t.camera, *which * Vector3d(t.oP.col(i))));
    printPoints(o, view, nears);
  }
}

void checkI4r(std::ostream& o, const I4rTask& t, int& nears) {
  // Said as the file gave it: camera_pose with frame: bMc is the camera in the base frame.
  const std::string given = t.camera_pose_frame == "bMc"   ? " (camera_pose is bMc, frame: bMc)"
                            : t.camera_pose_frame == "cMb" ? " (camera_pose is cMb, the base in the camera frame)"
                                                           : " (no camera_pose: the default, at the base origin looking down)";
  o << "  " << poseLine(t.cMb.inverse(), "camera bMc") << given << "\n";
  for (const auto* which : {&t.start, &t.goal}) {
    o << (which == &t.start ? "start:\n" : "goal:\n");
    o << "  E = " << vec(which->E, 1e3) << " mm, theta = " << brief(which->theta * kDegPerRad) << " deg\n";
    JointVector4 q;
    const IkStatus ik = inverseKinematics(t.robot, *which, q);
    o << "  reachable: " << (ik == IkStatus::Ok ? "yes" : std::string("no (") + std::string(toString(ik)) + ")") << "\n";
    if (ik == IkStatus::InvalidInput || ik == IkStatus::OutOfReach) continue;
    o << "  joints: " << vec(q, kDegPerRad) << " deg\n";
    int j = 0;
    double m = kInf;
    bool at_max = false;
    for (int i = 0; i < 4; ++i) {
      const double lo = q(i) - t.robot.q_min, hi = t.robot.q_max - q(i);
      if (std::min(lo, hi) < m) {
        m = std::min(lo, hi);
        j = i;
        at_max = hi < lo;
      }
    }
    const bool jn = m * kDegPerRad < kNearJointDeg;
    nears += jn;
    o << "  joint margin: joint " << j + 1 << " has " << brief(m * kDegPerRad, 3) << " deg to its "
      << (at_max ? "maximum " + brief(t.robot.q_max * kDegPerRad) : "minimum " + brief(t.robot.q_min * kDegPerRad)) << " deg"
      << near(jn) << "\n";
    const int rods = t.controller.rods == RodsUsed::Both ? 2 : 1;
    double least = kInf;
    std::string least_name;
    o << "  rods (visible length in the image, at least " << brief(t.min_visible_px) << " px needed):\n";
    for (int i = 0; i < 4; ++i) {
      o << "    leg " << i + 1 << ":";
      for (int r = 0; r < rods; ++r) {
        const RodImage img = imageRod(t.robot, t.camera, t.cMb, i, r, q(i), *which);
        o << " rod " << r + 1 << " " << (img.exists ? brief(img.visible_px) + " px (" + brief(100.0 * img.visible_fraction, 3) + " %)" : "camera inside the rod");
        const double v = img.exists ? img.visible_px : -1.0;
        if (v < least) {
          least = v;
          least_name = "rod " + std::to_string(r + 1) + " of leg " + std::to_string(i + 1);
        }
      }
      o << "\n";
    }
    const bool rn = least < 2.0 * t.min_visible_px;
    nears += rn;
    o << "    least visible: " << least_name << ", " << brief(least) << " px" << near(rn) << "\n";
  }
}

void checkHexapod(std::ostream& o, const HexapodTask& t, const CheckArgs& args, int& nears) {
  o << "  " << poseLine(t.cMb.inverse(), "camera bMc") << " (camera_pose is cMb)\n";
  // The hidden robot's measure is warned about below warn_sigma, or twice min_sigma.
  const double warn = t.warn_sigma > 0.0 ? t.warn_sigma : 2.0 * t.controller.min_sigma;
  for (const Pose* which : {&t.start, &t.goal}) {
    o << (which == &t.start ? "start:\n" : "goal:\n");
    o << "  " << poseLine(*which, "platform bMp") << "\n";
    const HexapodLegs legs = hexapodLegs(t.robot, *which);
    o << "  legs: " << vec(legs.q, 1e3) << " mm\n";
    int j = 0;
    double m = kInf;
    bool at_max = false;
    for (int i = 0; i < 6; ++i) {
      const double lo = legs.q(i) - t.robot.q_min, hi = t.robot.q_max - legs.q(i);
      if (std::min(lo, hi) < m) {
        m = std::min(lo, hi);
        j = i;
        at_max = hi < lo;
      }
    }
    const bool sn = m < 0.05 * (t.robot.q_max - t.robot.q_min);
    nears += sn;
    o << "  stroke margin: leg " << j + 1 << " has " << brief(m * 1e3, 3) << " mm to its "
      << (at_max ? "longest " + brief(t.robot.q_max * 1e3) : "shortest " + brief(t.robot.q_min * 1e3)) << " mm"
      << near(sn) << "\n";
    const double dmin = hexapodMinLegDistance(legs);
    const bool cn = dmin < 4.0 * t.robot.leg_radius;
    nears += cn;
    o << "  closest legs: axes " << brief(dmin * 1e3, 4) << " mm apart (they touch at " << brief(2e3 * t.robot.leg_radius)
      << " mm)" << near(cn) << "\n";
    const std::array<RodImage, 6> imgs = hexapodLegImages(t.robot, t.camera, t.cMb, *which);
    double least = kInf;
    int least_leg = 0;
    o << "  legs in the image (visible length, at least " << brief(t.min_visible_px) << " px needed):";
    for (int i = 0; i < 6; ++i) {
      const RodImage& img = imgs[static_cast<std::size_t>(i)];
      o << " " << i + 1 << ": " << (img.exists ? brief(img.visible_px) + " px" : "camera inside");
      const double v = img.exists ? img.visible_px : -1.0;
      if (v < least) {
        least = v;
        least_leg = i;
      }
    }
    const bool vn = least < 2.0 * t.min_visible_px;
    nears += vn;
    o << "\n    least visible: leg " << least_leg + 1 << ", " << brief(least) << " px" << near(vn) << "\n";
    if (t.control == HexapodControl::LegIbvs) {
      const HexapodConditioning c = hexapodConditioning(t.robot, t.camera, t.cMb, t.controller, *which, t.min_visible_px);
      const bool hn = c.status == StepStatus::Ok && warn > 0.0 && c.sigma_min < warn;
      nears += hn;
      o << "  hidden robot (" << toString(t.controller.feature) << "): sigma_min " << brief(c.sigma_min, 3)
        << ", condition " << brief(c.condition, 3);
      if (warn > 0.0) o << " (warned below " << brief(warn, 3) << ")";
      o << near(hn) << "\n";
    }
  }
  if (args.camera_placement) {
    const long n = std::max(1L, args.samples / 10);
    const std::vector<CameraPlacement> ranked = searchCameraPlacement(t, n, args.seed);
    o << "camera placements (looking at the platform's home position; " << toString(t.controller.feature)
      << " with the file's legs; " << n << " poses, seed " << args.seed << "), best first:\n";
    o << "  position bMc (mm)        every edge visible   workspace min sigma   least visible leg (px)\n";
    for (const CameraPlacement& c : ranked) {
      std::string pos = vec(c.position_b_m, 1e3, 4);
      if (pos.size() < 25) pos += std::string(25 - pos.size(), ' ');
      o << "  " << pos << (c.every_edge_visible ? "yes                  " : "no                   ")
        << (c.every_edge_visible ? brief(c.min_sigma, 3) : std::string("-")) << "                 "
        << brief(c.min_visible_px, 4) << "\n";
    }
  }
  if (!args.hidden_robot) return;
  HiddenRobotSearchSettings hs;
  hs.samples = args.samples;
  hs.seed = args.seed;
  const std::vector<HiddenRobotSearchResult> found = searchHiddenRobotSingularities(t, hs);
  o << "hidden robot of each choice of observed legs (" << toString(t.controller.feature) << ", " << args.samples
    << " poses within +-" << brief(hs.translation_m.x() * 1e3) << " mm and +-(" << brief(hs.rotation_rad.x() * kDegPerRad, 3)
    << ", " << brief(hs.rotation_rad.y() * kDegPerRad, 3) << ", " << brief(hs.rotation_rad.z() * kDegPerRad, 3)
    << ") deg of home, seed " << args.seed << "; then a pattern search):\n";
  o << "  legs    sampled min sigma   refined min sigma   at translation (mm), theta u (deg)\n";
  for (const HiddenRobotSearchResult& r : found) {
    std::string legs;
    for (int i = 0; i < 6; ++i)
      if (r.legs[static_cast<std::size_t>(i)]) legs += std::to_string(i + 1);
    auto padded = [](std::string text, std::size_t width) {
      return text.size() < width ? text + std::string(width - text.size(), ' ') : text + " ";
    };
    o << "  " << padded(legs, 8) << padded(brief(r.sampled_min_sigma, 3), 20) << padded(brief(r.min_sigma, 3), 20) << vec(r.bMp.translation(), 1e3, 4) << ", "
      << vec(logSO3(r.bMp.linear()), kDegPerRad, 3) << (r.min_sigma < 1e-9 ? "  <- singular" : "") << "\n";
  }
}

}  // namespace

int checkCommand(const CheckArgs& args) {
  Scenario sc;
  try {
    sc = loadScenario(args.scenario);
  } catch (const ScenarioError& e) {
    std::cerr << "vservo: " << e.what() << "\n";
    return kBadInput;
  }
  std::ostringstream o;
  int nears = 0;
  o << printableText(sc.file) << ": " << printableText(sc.name) << " (" << sc.kind << ") loads: every load-time check passed\n";
  try {
    if (const auto* t = std::get_if<PointIbvsTask>(&sc.task)) checkIbvs(o, *t, nears);
    else if (const auto* t = std::get_if<I4rTask>(&sc.task)) checkI4r(o, *t, nears);
    else if (const auto* t = std::get_if<HexapodTask>(&sc.task)) checkHexapod(o, *t, args, nears);
    else if (const auto* t = std::get_if<ArmIbvsTask>(&sc.task)) checkArm(o, t->setup, nears);
    else if (const auto* t = std::get_if<PlanningArmTask>(&sc.task)) checkArm(o, t->setup, nears);
  } catch (const InvalidArgument& e) {
    std::cerr << "vservo: " << printableText(sc.file) << ": " << printableText(e.what()) << "\n";
    return kBadInput;
  }
  o << (nears == 0 ? "nothing near a bound\n"
                   : std::to_string(nears) + (nears == 1 ? " quantity is" : " quantities are") +
                         " near a bound (marked '<- near'): the run may stop there\n");
  std::cout << o.str();
  return kConverged;
}

}  // namespace vservo::app
