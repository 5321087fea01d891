#include <cmath>
#include <cstdio>

#include "vservo/simulation/mujoco_arm.hpp"
#include "vservo/core/format.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

/// Largest 2 pi servo_bandwidth_hz timestep_s of the MuJoCo velocity servo (MujocoArmSettings).
constexpr double kMaxServoBandwidthTimestep = 0.25;


namespace {

std::string exactNumber(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string posQuat(const Pose& T) {
  const Eigen::Quaterniond q(T.linear());
  const Vector3d p = T.translation();
  return "pos=\"" + exactNumber(p.x()) + " " + exactNumber(p.y()) + " " + exactNumber(p.z()) + "\" quat=\"" + exactNumber(q.w()) + " " + exactNumber(q.x()) +
         " " + exactNumber(q.y()) + " " + exactNumber(q.z()) + "\"";
}

Pose dhFixed(const DhJoint& j) {
  Pose T = Pose::Identity();
  T.translate(Vector3d(0, 0, j.d));
  T.translate(Vector3d(j.a, 0, 0));
  T.rotate(Eigen::AngleAxisd(j.alpha, Vector3d::UnitX()));
  return T;
}

Pose rotZ(double a) {
  Pose T = Pose::Identity();
  T.rotate(Eigen::AngleAxisd(a, Vector3d::UnitZ()));
  return T;
}

/// The inertial element of link i: a solid cylinder of mass m, radius r from the body origin to
/// `end` (a sphere of radius r when the segment is shorter than r).
std::string inertialXml(double m, double r, const Vector3d& end) {
  const double L = end.norm();
  Vector3d com = 0.5 * end;
  double Ia, Ip;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  if (L < r) {
    Ia = Ip = 0.4 * m * r * r;
  } else {
    Ia = 0.5 * m * r * r;
    Ip = m * (3.0 * r * r + L * L) / 12.0;
    q = Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), end / L);
  }
  return "<inertial pos=\"" + exactNumber(com.x()) + " " + exactNumber(com.y()) + " " + exactNumber(com.z()) + "\" quat=\"" + exactNumber(q.w()) + " " +
         exactNumber(q.x()) + " " + exactNumber(q.y()) + " " + exactNumber(q.z()) + "\" mass=\"" + exactNumber(m) + "\" diaginertia=\"" + exactNumber(Ip) +
         " " + exactNumber(Ip) + " " + exactNumber(Ia) + "\"/>";
}

}  // namespace

std::string ArmInertia::validate() const {
  for (int i = 0; i < 6; ++i) {
    const std::string j = " of link " + std::to_string(i + 1);
    if (!(link_mass_kg(i) > 0.0) || !std::isfinite(link_mass_kg(i))) return "link_mass_kg" + j + ": must be > 0";
    if (!(link_radius_m(i) > 0.0) || !std::isfinite(link_radius_m(i))) return "link_radius_m" + j + ": must be > 0";
    if (!(armature_kg_m2(i) >= 0.0) || !std::isfinite(armature_kg_m2(i))) return "armature_kg_m2" + j + ": must be >= 0";
  }
  return {};
}

ArmInertia densoVs6556gInertia() {
  ArmInertia a;
  // About 36 kg in all with the fixed base (data sheet); the moving links get 24 kg, the heavy
  // shoulder and upper arm most of it. Radii of the link housings; armature: rotor inertia times
  // the square of a gear ratio of about 100 (axes 1-3) and 50-80 (wrist). Approximations, not an
  // identification (docs/mujoco.md).
  a.link_mass_kg << 7.0, 7.0, 4.5, 3.0, 1.5, 1.0;
  a.link_radius_m << 0.08, 0.06, 0.06, 0.045, 0.04, 0.03;
  a.armature_kg_m2 << 0.3, 0.3, 0.15, 0.03, 0.03, 0.02;
  return a;
}

std::string MujocoArmSettings::validate() const {
  if (!(timestep_s > 0.0) || !std::isfinite(timestep_s)) return "timestep_s: must be a finite number > 0";
  if (!(servo_bandwidth_hz > 0.0) || !std::isfinite(servo_bandwidth_hz)) return "servo_bandwidth_hz: must be > 0";
  // The servo torque K_v (qd_cmd - qd) is integrated once per timestep (explicit Euler): with
  // 2 pi f timestep above kMaxServoBandwidthTimestep the coupled joints overshoot and the plant
  // goes unstable. Measured at 0.5 ms on arm_ibvs_test2_mujoco: 200 Hz (2 pi f dt = 0.63)
  // converges as 25 Hz does, 250 Hz (0.79) ends max_iterations 7.4 px off, 1000 Hz feature_lost
  // at 0.97 s; the bound 0.25 keeps a factor 2.5 below the onset.
  if (const double max_hz = kMaxServoBandwidthTimestep / (kTwoPi * timestep_s); servo_bandwidth_hz > max_hz)
    return "servo_bandwidth_hz: at most " + formatNumber(max_hz, 4) + " Hz with timestep_s = " + formatNumber(timestep_s) +
           " s (2 pi servo_bandwidth_hz timestep_s <= " + formatNumber(kMaxServoBandwidthTimestep) +
           ": the servo is integrated once per timestep, and a faster one makes the arm unstable; a smaller timestep_s "
           "allows more), got " + formatNumber(servo_bandwidth_hz) + " Hz";
  for (int i = 0; i < 6; ++i)
    if (!(torque_limit_nm(i) > 0.0) || !std::isfinite(torque_limit_nm(i)))
      return "torque_limits_nm: joint " + std::to_string(i + 1) + " must be > 0";
  if (std::string why = inertia.validate(); !why.empty()) return "inertia." + why;
  return {};
}

std::string mjcfFromDh(const SerialArm& arm, const Pose& eMc, const ArmInertia& inertia, double timestep_s) {
  std::string x = "<mujoco model=\"" + arm.name() + "\">\n";
  x += "  <compiler angle=\"radian\"/>\n";
  x += "  <option timestep=\"" + exactNumber(timestep_s) + "\" gravity=\"0 0 -9.81\" integrator=\"Euler\"/>\n";
  x += "  <worldbody>\n";
  std::string indent = "    ";
  std::string close;
  for (int i = 0; i < arm.dof(); ++i) {
    const DhJoint& j = arm.joint(i);
    const Pose T = i == 0 ? rotZ(j.theta_offset) : dhFixed(arm.joint(i - 1)) * rotZ(j.theta_offset);
    x += indent + "<body name=\"link" + std::to_string(i + 1) + "\" " + posQuat(T) + ">\n";
    const std::string in = indent + "  ";
    x += in + "<joint name=\"j" + std::to_string(i + 1) + "\" type=\"hinge\" axis=\"0 0 1\" limited=\"true\" range=\"" +
         exactNumber(j.q_min) + " " + exactNumber(j.q_max) + "\" armature=\"" + exactNumber(inertia.armature_kg_m2(i)) + "\"/>\n";
    x += in + inertialXml(inertia.link_mass_kg(i), inertia.link_radius_m(i), Vector3d(j.a, 0.0, j.d)) + "\n";
    close = indent + "</body>\n" + close;
    indent = in;
  }
  const Pose bF = dhFixed(arm.joint(arm.dof() - 1));
  x += indent + "<site name=\"flange\" " + posQuat(bF) + "/>\n";
  x += indent + "<site name=\"camera\" " + posQuat(bF * eMc) + "/>\n";
  x += close;
  x += "  </worldbody>\n</mujoco>\n";
  return x;
}

bool mujocoAvailable() {
#ifdef VSERVO_HAVE_MUJOCO
  return true;
#else
  return false;
#endif
}

}  // namespace vservo
