// URDF -> SerialArmParameters (chain form). Parsing by liburdfdom; every check of the chain here.
#include "vservo/io/urdf_arm.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <algorithm>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <vector>

#include "vservo/core/error.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

namespace {

/// Collects console_bridge's messages (urdfdom reports its parse errors there) instead of
/// printing them, so that the exception can carry them.
class CollectingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

std::mutex& parserMutex() {
  static std::mutex m;
  return m;
}

Pose toPose(const urdf::Pose& p) {
  Pose T = Pose::Identity();
  T.translation() = Vector3d(p.position.x, p.position.y, p.position.z);
  const Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  T.linear() = q.normalized().toRotationMatrix();
  return T;
}

bool finitePose(const urdf::Pose& p) {
  return std::isfinite(p.position.x) && std::isfinite(p.position.y) && std::isfinite(p.position.z) &&
         std::isfinite(p.rotation.x) && std::isfinite(p.rotation.y) && std::isfinite(p.rotation.z) &&
         std::isfinite(p.rotation.w);
}

std::string typeName(int t) {
  switch (t) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

}  // namespace

SerialArmParameters parseUrdfArm(const std::string& xml, const std::string& origin,
                                 const std::string& base_link, const std::string& tip_link) {
  auto fail = [&](const std::string& element, const std::string& reason) -> void {
    throw InvalidArgument(origin + ": " + element + ": " + reason);
  };
  urdf::ModelInterfaceSharedPtr model;
  {
    const std::lock_guard<std::mutex> lock(parserMutex());
    CollectingHandler handler;
    console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
    console_bridge::useOutputHandler(&handler);
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      handler.messages += (handler.messages.empty() ? "" : "; ") + std::string(e.what());
      model.reset();
    }
    console_bridge::useOutputHandler(previous);
    if (!model)
      fail("robot", "not a valid URDF (" + (handler.messages.empty() ? std::string("the parser gave no reason")
                                                                      : handler.messages) + ")");
  }
  // URDF describes trees; urdfdom keeps the last parent of a link that has two. Refuse them.
  {
    std::map<std::string, std::string> parent_of;
    for (const auto& [name, joint] : model->joints_) {
      if (!joint) continue;
      const auto [it, inserted] = parent_of.emplace(joint->child_link_name, name);
      if (!inserted)
        fail("link '" + joint->child_link_name + "'", "a closed loop: it is the child of joints '" +
                                                          std::min(it->second, name) + "' and '" +
                                                          std::max(it->second, name) + "' (URDF describes trees only)");
    }
  }
  if (base_link.empty()) fail("base_link", "must name a link");
  if (tip_link.empty()) fail("tip_link", "must name a link");
  if (!model->getLink(base_link)) fail("link '" + base_link + "'", "no such link (base_link)");
  if (!model->getLink(tip_link)) fail("link '" + tip_link + "'", "no such link (tip_link)");

  // Walk up from the tip to the base.
  std::vector<urdf::JointConstSharedPtr> up;
  urdf::LinkConstSharedPtr link = model->getLink(tip_link);
  while (link->name != base_link) {
    const urdf::JointConstSharedPtr j = link->parent_joint;
    if (!j)
      fail("link '" + tip_link + "'", "the chain does not connect: '" + tip_link + "' is not below '" + base_link +
                                          "' (the walk up from the tip ends at the root '" + link->name + "')");
    up.push_back(j);
    link = model->getLink(j->parent_link_name);
    if (!link) fail("joint '" + j->name + "'", "parent link '" + j->parent_link_name + "' is missing");
    if (up.size() > 10000) fail("robot", "the chain does not end (a closed loop)");
  }

  SerialArmParameters p;
  p.name = model->getName();
  p.source = origin + " (" + base_link + " -> " + tip_link + ")";
  Pose pending = Pose::Identity();
  for (auto it = up.rbegin(); it != up.rend(); ++it) {
    const urdf::Joint& j = **it;
    const std::string element = "joint '" + j.name + "'";
    if (!finitePose(j.parent_to_joint_origin_transform)) fail(element, "origin: xyz and rpy must be finite");
    const Pose O = toPose(j.parent_to_joint_origin_transform);
    if (j.type == urdf::Joint::FIXED) {
      pending = pending * O;
      continue;
    }
    if (j.type != urdf::Joint::REVOLUTE && j.type != urdf::Joint::CONTINUOUS && j.type != urdf::Joint::PRISMATIC)
      fail(element, "type " + typeName(j.type) +
                        " is not supported (revolute, continuous, prismatic and fixed joints only)");
    if (j.mimic) fail(element, "mimic joints are not supported (it follows joint '" + j.mimic->joint_name + "')");
    ChainJoint c;
    c.name = j.name;
    c.type = j.type == urdf::Joint::PRISMATIC    ? JointType::Prismatic
             : j.type == urdf::Joint::CONTINUOUS ? JointType::Continuous
                                                 : JointType::Revolute;
    c.origin = pending * O;
    pending = Pose::Identity();
    const Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
    if (!axis.allFinite()) fail(element, "axis: must be finite");
    if (!(axis.norm() > 1e-9)) fail(element, "axis: must not be zero");
    c.axis = axis.normalized();
    if (j.limits) {
      const urdf::JointLimits& L = *j.limits;
      if (c.type != JointType::Continuous) {
        if (!std::isfinite(L.lower)) fail(element, "limit lower: must be finite");
        if (!std::isfinite(L.upper)) fail(element, "limit upper: must be finite");
        if (!(L.lower < L.upper))
          fail(element, "limit: lower (" + std::to_string(L.lower) + ") must be below upper (" +
                            std::to_string(L.upper) + ")");
        c.q_min = L.lower;
        c.q_max = L.upper;
      }
      if (!std::isfinite(L.velocity) || !(L.velocity > 0.0))
        fail(element, "limit velocity: must be finite and > 0");
      c.qdot_max = L.velocity;
      if (std::isnan(L.effort) || !(L.effort > 0.0)) fail(element, "limit effort: must be > 0");
      c.effort_max = L.effort;
    } else if (c.type != JointType::Continuous) {
      fail(element, "limit: a " + typeName(j.type) + " joint needs <limit lower upper velocity effort>");
    } else {
      fail(element, "limit: give <limit velocity effort> (vservo needs a speed limit for every joint)");
    }
    p.chain.push_back(c);
    if (p.chain.size() > static_cast<std::size_t>(kMaxArmJoints))
      fail("robot", "the chain '" + base_link + "' -> '" + tip_link + "' has more than " +
                        std::to_string(kMaxArmJoints) + " moving joints (vservo's kMaxArmJoints)");
  }
  if (p.chain.empty()) fail("robot", "the chain '" + base_link + "' -> '" + tip_link + "' has no moving joint");
  p.tip = pending;
  try {
    const SerialArm check(p);
  } catch (const InvalidArgument& e) {
    fail("robot", e.what());
  }
  return p;
}

SerialArmParameters loadUrdfArm(const std::string& path, const std::string& base_link,
                                const std::string& tip_link) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument(path + ": cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  if (!in.good() && !in.eof()) throw InvalidArgument(path + ": cannot read the file");
  return parseUrdfArm(text.str(), path, base_link, tip_link);
}

}  // namespace vservo
