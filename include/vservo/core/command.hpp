// vservo/core/command.hpp - what a controller sends to a robot.
//
// A command is one of four kinds, each a vector in SI units:
//   CameraTwist          cV = (v, w): the camera's twist in the camera frame c (m/s, rad/s), 6 values
//   CameraAcceleration   cA = d(cV)/dt, the rate of the twist components in the moving camera frame
//                        (m/s^2, rad/s^2), 6 values
//   JointVelocity        q_dot (rad/s or m/s per joint), one value per joint
//   JointAcceleration    q_ddot (rad/s^2 or m/s^2 per joint), one value per joint
// A robot declares which kinds it accepts (robots/robot.hpp); a controller declares which kinds it
// produces (control/controller.hpp); the servo loop checks at setup that they agree.
// Storage is inline (at most kMaxCommandSize values): a command never allocates. Its size must
// match its kind (sizeValid(): 6 for the camera kinds, 1..kMaxCommandSize for the joint kinds; the
// servo loop refuses a command of another size with InvalidInput and never sends it).
#pragma once

#include <limits>
#include <string_view>

#include "vservo/core/types.hpp"
#include "vservo/core/units.hpp"

namespace vservo {

constexpr int kMaxCommandSize = 8;

enum class CommandKind { CameraTwist, CameraAcceleration, JointVelocity, JointAcceleration };

constexpr std::string_view toString(CommandKind k) {
  switch (k) {
    case CommandKind::CameraTwist: return "camera_twist";
    case CommandKind::CameraAcceleration: return "camera_acceleration";
    case CommandKind::JointVelocity: return "joint_velocity";
    case CommandKind::JointAcceleration: return "joint_acceleration";
  }
  return "camera_twist";
}

/// A set of command kinds (a robot's accepted kinds, a controller's produced kinds).
class CommandKinds {
 public:
  constexpr CommandKinds() = default;
  constexpr CommandKinds(std::initializer_list<CommandKind> kinds) {
    for (CommandKind k : kinds) bits_ |= bit(k);
  }
  constexpr bool contains(CommandKind k) const { return (bits_ & bit(k)) != 0; }
  /// True when every kind of `other` is in this set.
  constexpr bool containsAll(const CommandKinds& other) const { return (other.bits_ & ~bits_) == 0; }
  constexpr bool empty() const { return bits_ == 0; }

 private:
  static constexpr unsigned bit(CommandKind k) { return 1u << static_cast<unsigned>(k); }
  unsigned bits_ = 0;
};

/// Vector of a command, inline storage (never allocates).
using CommandVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxCommandSize, 1>;

struct Command {
  CommandKind kind = CommandKind::CameraTwist;
  CommandVector value = CommandVector::Zero(6);

  /// A zero command of the given kind and size (6 for the camera kinds).
  static Command zero(CommandKind kind, int size = 6) {
    Command c;
    c.kind = kind;
    c.value = CommandVector::Zero(size);
    return c;
  }
  static Command cameraTwist(const Twist& cV) {
    Command c;
    c.kind = CommandKind::CameraTwist;
    c.value = cV;
    return c;
  }
  static Command cameraAcceleration(const Twist& cA) {
    Command c;
    c.kind = CommandKind::CameraAcceleration;
    c.value = cA;
    return c;
  }
  /// The 6 values of a camera command as a twist; all NaN when the command does not hold 6
  /// values (never values left over from a longer command).
  Twist twist() const {
    if (value.size() != 6) return Twist::Constant(kNaN);
    return value.head<6>();
  }
  /// The size matches the kind: 6 values for CameraTwist and CameraAcceleration, 1 to
  /// kMaxCommandSize for the joint kinds (one per joint: the robot checks its joint count).
  bool sizeValid() const {
    const bool camera = kind == CommandKind::CameraTwist || kind == CommandKind::CameraAcceleration;
    return camera ? value.size() == 6 : value.size() >= 1 && value.size() <= kMaxCommandSize;
  }
  bool allFinite() const { return value.allFinite(); }
  void setZero() { value.setZero(); }
};

}  // namespace vservo
