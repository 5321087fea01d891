// vservo/io/urdf_arm.hpp - a serial arm from a URDF file (Debian's liburdfdom parses the XML).
//
// Frames: the chain runs from the base link's frame b to the tip link's frame (the flange e of
// SerialArm); each moving joint becomes a ChainJoint whose origin is its URDF <origin> with the
// origins of the fixed joints before it (since the previous moving joint) folded in, and whose
// axis is its URDF <axis> (joint frame); the fixed joints after the last moving joint become the
// tip transform. Units: the URDF's own, SI (metres, radians; limits in rad, rad/s, N m for revolute
// joints, m, m/s, N for prismatic ones). Conventions and limits of the support: docs/arms.md.
#pragma once

#include <string>

#include "vservo/robots/serial_arm.hpp"

namespace vservo {

/// The chain base_link -> tip_link of the URDF file `path` as SerialArmParameters (the `chain`
/// form; name = the robot's name, source = "path (base_link -> tip_link)"). Revolute, continuous
/// and prismatic joints move; fixed joints are folded in. Throws InvalidArgument with a message
/// "<path>: <element>: <reason>" when the file cannot be read or parsed (the parser's own message
/// included), a link is missing, the tip is not below the base (the chain does not connect), a
/// joint of the chain is a mimic, floating or planar joint, a number is not finite, a limit has
/// lower above upper or a velocity limit <= 0, the axis is zero, the chain has no moving joint or
/// more than kMaxArmJoints.
SerialArmParameters loadUrdfArm(const std::string& path, const std::string& base_link,
                                const std::string& tip_link);

/// The same from the XML text (`origin` names it in the messages, e.g. a file name).
SerialArmParameters parseUrdfArm(const std::string& xml, const std::string& origin,
                                 const std::string& base_link, const std::string& tip_link);

}  // namespace vservo
