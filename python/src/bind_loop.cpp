// python/src/bind_loop.cpp - the servo loop with parts written in Python: Robot, CameraSource and
// FeatureExtractor subclasses (trampolines), the loop's data (Command, RobotState, Measurements,
// Frame), the simulated robots and point camera of vservo, and ServoLoop.run() without the GIL
// and with Ctrl-C (long_call.hpp).
#include <array>
#include <cstring>
#include <functional>

#include "common.hpp"
#include "long_call.hpp"
#include "vservo/core/command.hpp"
#include "vservo/core/image.hpp"
#include "vservo/core/measurement.hpp"
#include "vservo/loop/servo_loop.hpp"
#include "vservo/robots/robot.hpp"
#include "vservo/simulation/arm_sim.hpp"
#include "vservo/simulation/free_camera.hpp"
#include "vservo/simulation/point_camera.hpp"
#include "vservo/vision/camera_source.hpp"
#include "vservo/vision/feature_extractor.hpp"
#include "vservo/core/format.hpp"

namespace vservo::python {

CallbackContext*& callbackContext() {
  thread_local CallbackContext* ctx = nullptr;
  return ctx;
}

namespace {
py::object g_interrupted;  // vservo.Interrupted
}

void raiseInterrupted(py::error_already_set& signal_error, py::object result) {
  if (!signal_error.matches(PyExc_KeyboardInterrupt)) {
    signal_error.restore();
    throw py::error_already_set();
  }
  py::object err = g_interrupted("interrupted (Ctrl-C): the run stopped at its next cycle; the partial result is in .result");
  err.attr("result") = result;
  PyErr_SetObject(g_interrupted.ptr(), err.ptr());
  throw py::error_already_set();
}

namespace {

/// A Python exception inside a callback: kept, the run stopped (or re-raised outside a run).
template <typename T>
T callbackFailed(py::error_already_set& e, T fault) {
  if (CallbackContext* ctx = callbackContext()) {
    ctx->fail(e);
    return fault;
  }
  throw std::move(e);
}

/// The set of command kinds of a list (CommandKinds is built from an initializer list only).
CommandKinds kindsOf(const std::vector<CommandKind>& list) {
  using K = CommandKind;
  static const std::array<CommandKinds, 16> table = {
      CommandKinds{},
      CommandKinds{K::CameraTwist},
      CommandKinds{K::CameraAcceleration},
      CommandKinds{K::CameraTwist, K::CameraAcceleration},
      CommandKinds{K::JointVelocity},
      CommandKinds{K::CameraTwist, K::JointVelocity},
      CommandKinds{K::CameraAcceleration, K::JointVelocity},
      CommandKinds{K::CameraTwist, K::CameraAcceleration, K::JointVelocity},
      CommandKinds{K::JointAcceleration},
      CommandKinds{K::CameraTwist, K::JointAcceleration},
      CommandKinds{K::CameraAcceleration, K::JointAcceleration},
      CommandKinds{K::CameraTwist, K::CameraAcceleration, K::JointAcceleration},
      CommandKinds{K::JointVelocity, K::JointAcceleration},
      CommandKinds{K::CameraTwist, K::JointVelocity, K::JointAcceleration},
      CommandKinds{K::CameraAcceleration, K::JointVelocity, K::JointAcceleration},
      CommandKinds{K::CameraTwist, K::CameraAcceleration, K::JointVelocity, K::JointAcceleration}};
  unsigned mask = 0;
  for (CommandKind k : list) mask |= 1u << static_cast<unsigned>(k);
  return table[mask & 15u];
}

class PyRobot final : public Robot {
 public:
  using Robot::Robot;
  std::string_view name() const override {
    py::gil_scoped_acquire gil;
    try {
      py::function f = py::get_override(static_cast<const Robot*>(this), "name");
      name_ = f ? py::str(f()).cast<std::string>() : std::string("python_robot");
    } catch (py::error_already_set& e) {
      name_ = callbackFailed<std::string>(e, "python_robot");
    }
    return name_;
  }
  CommandKinds accepts() const override {
    py::gil_scoped_acquire gil;
    py::function f = py::get_override(static_cast<const Robot*>(this), "accepts");
    if (!f) throw py::type_error("Robot.accepts() is not implemented (return a list of CommandKind)");
    return kindsOf(castReturn<std::vector<CommandKind>>(f(), self(), "accepts", "a list of CommandKind"));
  }
  double period_s() const override {
    py::gil_scoped_acquire gil;
    py::function f = py::get_override(static_cast<const Robot*>(this), "period_s");
    if (!f) throw py::type_error("Robot.period_s() is not implemented (return the control period in s)");
    return castReturn<double>(f(), self(), "period_s", "a number (the control period, s)");
  }
  StepStatus send(const Command& command) override {
    py::gil_scoped_acquire gil;
    try {
      py::function f = py::get_override(static_cast<const Robot*>(this), "send");
      if (!f) throw py::type_error("Robot.send(command) is not implemented");
      py::object r = f(command);
      return r.is_none() ? StepStatus::Ok : castReturn<StepStatus>(r, self(), "send", "a StepStatus or None");
    } catch (py::error_already_set& e) {
      return callbackFailed(e, StepStatus::RobotSilent);
    }
  }
  StepStatus state(RobotState& s) override {
    py::gil_scoped_acquire gil;
    try {
      py::function f = py::get_override(static_cast<const Robot*>(this), "state");
      if (!f) throw py::type_error("Robot.state(state) is not implemented");
      py::object r = f(py::cast(&s, py::return_value_policy::reference));
      return r.is_none() ? StepStatus::Ok : castReturn<StepStatus>(r, self(), "state", "a StepStatus or None");
    } catch (py::error_already_set& e) {
      return callbackFailed(e, StepStatus::RobotSilent);
    }
  }
  RobotLimits limits() const override {
    py::gil_scoped_acquire gil;
    py::function f = py::get_override(static_cast<const Robot*>(this), "limits");
    if (!f) return {};
    return castReturn<RobotLimits>(f(), self(), "limits", "a RobotLimits");
  }
  void stop() override {
    py::gil_scoped_acquire gil;
    try {
      py::function f = py::get_override(static_cast<const Robot*>(this), "stop");
      if (f) f();
    } catch (py::error_already_set& e) {
      callbackFailed(e, 0);
    }
  }

 private:
  py::object self() const { return py::cast(static_cast<const Robot*>(this), py::return_value_policy::reference); }
  mutable std::string name_;
};

class PyCameraSource final : public CameraSource {
 public:
  std::string_view name() const override {
    py::gil_scoped_acquire gil;
    try {
      py::function f = py::get_override(static_cast<const CameraSource*>(this), "name");
      name_ = f ? py::str(f()).cast<std::string>() : std::string("python_camera");
    } catch (py::error_already_set& e) {
      name_ = callbackFailed<std::string>(e, "python_camera");
    }
    return name_;
  }
  FrameStatus grab(const FrameRequest& request, Frame& frame) override {
    py::gil_scoped_acquire gil;
    try {
      py::function f = py::get_override(static_cast<const CameraSource*>(this), "grab");
      if (!f) throw py::type_error("CameraSource.grab(request, frame) is not implemented");
      py::object r = f(request, py::cast(&frame, py::return_value_policy::reference));
      return r.is_none() ? FrameStatus::None : castReturn<FrameStatus>(r, self(), "grab", "a FrameStatus or None");
    } catch (py::error_already_set& e) {
      return callbackFailed(e, FrameStatus::Failed);
    }
  }

 private:
  py::object self() const {
    return py::cast(static_cast<const CameraSource*>(this), py::return_value_policy::reference);
  }
  mutable std::string name_;
};

class PyFeatureExtractor final : public FeatureExtractor {
 public:
  std::string_view name() const override { return "python_extractor"; }
  int pointCount() const override {
    py::gil_scoped_acquire gil;
    py::function f = py::get_override(static_cast<const FeatureExtractor*>(this), "point_count");
    return f ? castReturn<int>(f(), self(), "point_count", "an int") : 0;
  }
  int lineCount() const override {
    py::gil_scoped_acquire gil;
    py::function f = py::get_override(static_cast<const FeatureExtractor*>(this), "line_count");
    return f ? castReturn<int>(f(), self(), "line_count", "an int") : 0;
  }
  void extract(const Frame& frame, Measurements& out) override {
    py::gil_scoped_acquire gil;
    try {
      py::function f = py::get_override(static_cast<const FeatureExtractor*>(this), "extract");
      if (!f) throw py::type_error("FeatureExtractor.extract(frame, out) is not implemented");
      f(py::cast(&frame, py::return_value_policy::reference), py::cast(&out, py::return_value_policy::reference));
      out.frame = frame.index;
      out.time_s = frame.capture_time_s;
    } catch (py::error_already_set& e) {
      callbackFailed(e, 0);
    }
  }

 private:
  py::object self() const {
    return py::cast(static_cast<const FeatureExtractor*>(this), py::return_value_policy::reference);
  }
};

class PyObserver final : public LoopObserver {
 public:
  explicit PyObserver(py::object f) : f_(std::move(f)) {}
  void onCycle(const CycleInfo& c) override {
    py::gil_scoped_acquire gil;
    try {
      f_(py::cast(&c, py::return_value_policy::reference));
    } catch (py::error_already_set& e) {
      callbackFailed(e, 0);
    }
  }
  ~PyObserver() override {
    py::gil_scoped_acquire gil;
    f_ = py::object();
  }

 private:
  py::object f_;
};

/// numpy uint8 image -> Image (copied). (H, W) grey or (H, W, 3) BGR, C-contiguous.
void readImage(py::handle obj, const char* name, Image& img) {
  if (!py::isinstance<py::array>(obj)) throwType(std::string(name) + ": expected a numpy uint8 array (H, W) or (H, W, 3)");
  py::array a = py::reinterpret_borrow<py::array>(obj);
  if (!a.dtype().is(py::dtype::of<std::uint8_t>()))
    throwType(std::string(name) + ": expected dtype uint8, got " + std::string(py::str(a.dtype())));
  if (!(a.ndim() == 2 || (a.ndim() == 3 && (a.shape(2) == 3 || a.shape(2) == 1))))
    throwValue(std::string(name) + ": expected shape (H, W) or (H, W, 3), got " + shapeText(a));
  if (!(a.flags() & py::array::c_style))
    throwValue(std::string(name) + ": expected a C-contiguous array (use numpy.ascontiguousarray)");
  if (a.shape(0) < 1 || a.shape(1) < 1) throwValue(std::string(name) + ": empty image " + shapeText(a));
  img.resize(static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0)), a.ndim() == 3 ? static_cast<int>(a.shape(2)) : 1);
  std::memcpy(img.data(), a.data(), img.pixels.size());
}

py::array imageArray(const Image& img) {
  if (img.empty()) return py::array_t<std::uint8_t>(std::vector<py::ssize_t>{0, 0});
  std::vector<py::ssize_t> shape{img.height, img.width};
  if (img.channels > 1) shape.push_back(img.channels);
  py::array_t<std::uint8_t> a(shape);
  std::memcpy(a.mutable_data(), img.data(), img.pixels.size());
  return a;
}

/// A feature count from Python: 0 .. kMaxFeatures (ValueError naming it otherwise).
constexpr int kMaxFeatures = 1000000;
int featureCount(long long n, const char* name) {
  if (n < 0 || n > kMaxFeatures)
    throwValue(std::string(name) + ": expected 0 to " + std::to_string(kMaxFeatures) + ", got " + std::to_string(n));
  return static_cast<int>(n);
}

std::vector<FeatureStatus> statuses(py::handle obj, std::size_t n, const char* name) {
  auto v = obj.cast<std::vector<FeatureStatus>>();
  if (v.size() != n) throwValue(std::string(name) + ": expected " + std::to_string(n) + " statuses, got " + std::to_string(v.size()));
  return v;
}

}  // namespace

void bindLoop(py::module_& m) {
  g_interrupted = py::reinterpret_steal<py::object>(
      PyErr_NewExceptionWithDoc("vservo._vservo.Interrupted",
                                "Ctrl-C during a long call (a KeyboardInterrupt): the run stopped at its next cycle with\n"
                                "status Interrupted, as in the command line; .result holds what it returned.",
                                PyExc_KeyboardInterrupt, nullptr));
  m.attr("Interrupted") = g_interrupted;

  py::class_<Command>(m, "Command",
                      "One command: kind (CommandKind) and value (camera kinds: 6 values (v, w) or their rates in the\n"
                      "camera frame; joint kinds: one value per joint).")
      .def(py::init([](CommandKind kind, Arr value) {
             Command c;
             c.kind = kind;
             const Eigen::VectorXd v = readVector(value, "value", -1);
             if (v.size() < 1 || v.size() > kMaxCommandSize) throwValue("value: 1 to 8 values");
             c.value = v;
             return c;
           }),
           py::arg("kind"), py::arg("value"))
      .def_readwrite("kind", &Command::kind, "CommandKind of the value")
      .def_property("value", [](const Command& c) { return Eigen::VectorXd(c.value); },
                    [](Command& c, Arr v) {
                      const Eigen::VectorXd x = readVector(v, "value", -1);
                      if (x.size() < 1 || x.size() > kMaxCommandSize) throwValue("value: 1 to 8 values");
                      c.value = x;
                    }, "the values: (v, w) m/s and rad/s (camera kinds, camera frame) or one per joint (rad/s, rad/s^2)")
      .def("twist", &Command::twist, "the 6 values of a camera command")
      .def("__repr__", [](const Command& c) { return "Command(" + std::string(toString(c.kind)) + ")"; });

  py::class_<RobotState>(m, "RobotState",
                         "What a robot reports (fields it does not know stay empty / False). q, q_dot: rad (size 0 when\n"
                         "unknown); bMc: camera pose in the robot's base frame (4x4); cV: camera twist (camera frame).")
      .def(py::init<>())
      .def_readwrite("time_s", &RobotState::time_s, "the robot's clock (simulated time, or its driver's timestamp), s")
      .def_property("q", [](const RobotState& s) { return Eigen::VectorXd(s.q); },
                    [](RobotState& s, Arr v) { s.q = readJoints(v, "q"); }, "joint positions, rad (or m); size 0 when unknown")
      .def_property("q_dot", [](const RobotState& s) { return Eigen::VectorXd(s.q_dot); },
                    [](RobotState& s, Arr v) { s.q_dot = readJoints(v, "q_dot"); }, "joint velocities, rad/s; size 0 when unknown")
      .def_readwrite("has_camera_pose", &RobotState::has_camera_pose, "bMc is known")
      .def_property("bMc", [](const RobotState& s) { return poseMatrix(s.bMc); },
                    [](RobotState& s, Arr v) {
                      s.bMc = readPose(v, "bMc");
                      s.has_camera_pose = true;
                    },
                    "camera pose in the base frame (setting it sets has_camera_pose)")
      .def_readwrite("has_camera_twist", &RobotState::has_camera_twist, "cV is known")
      .def_property("cV", [](const RobotState& s) { return s.cV; },
                    [](RobotState& s, Arr v) {
                      s.cV = readFixed<6, 1>(v, "cV");
                      s.has_camera_twist = true;
                    },
                    "camera twist (setting it sets has_camera_twist)");
  py::class_<RobotLimits>(m, "RobotLimits", "Joint limits (rad, rad/s).")
      .def(py::init<>())
      .def_property("q_min", [](const RobotLimits& l) { return Eigen::VectorXd(l.q_min); },
                    [](RobotLimits& l, Arr v) { l.q_min = readJoints(v, "q_min"); }, "lower joint limits, rad (or m)")
      .def_property("q_max", [](const RobotLimits& l) { return Eigen::VectorXd(l.q_max); },
                    [](RobotLimits& l, Arr v) { l.q_max = readJoints(v, "q_max"); }, "upper joint limits, rad (or m)")
      .def_property("qdot_max", [](const RobotLimits& l) { return Eigen::VectorXd(l.qdot_max); },
                    [](RobotLimits& l, Arr v) { l.qdot_max = readJoints(v, "qdot_max"); }, "joint speed limits, rad/s (or m/s)");

  py::class_<Robot, PyRobot>(m, "Robot",
                             "The robot as the servo loop sees it (robots/robot.hpp). Subclass it in Python:\n"
                             "  name() -> str, accepts() -> [CommandKind], period_s() -> float (s),\n"
                             "  send(command) -> StepStatus (None: Ok), state(state: RobotState) -> StepStatus (fill it),\n"
                             "  stop(), optionally limits() -> RobotLimits.\n"
                             "send() refuses what it cannot do safely by returning a status (the loop then stops the robot).\n"
                             "An exception in a method stops the run (stop() is called) and is re-raised by ServoLoop.run().\n"
                             "Objects passed to state() and grab() are valid only during the call.")
      .def(py::init<>())
      .def("name", [](Robot& r) { return std::string(r.name()); }, "a short name for messages")
      .def("accepts", [](Robot& r) {
        std::vector<CommandKind> out;
        const CommandKinds k = r.accepts();
        for (CommandKind c : {CommandKind::CameraTwist, CommandKind::CameraAcceleration, CommandKind::JointVelocity,
                              CommandKind::JointAcceleration})
          if (k.contains(c)) out.push_back(c);
        return out;
      }, "the command kinds send() takes (a list of CommandKind)")
      .def("period_s", &Robot::period_s, "the control period the robot expects, s (> 0)")
      .def("send", &Robot::send, py::arg("command"),
           "applies the Command for one period; returns Ok or why it refused (the robot is then at rest)")
      .def("state", &Robot::state, py::arg("state"),
           "fills the RobotState (q rad, q_dot rad/s, bMc 4x4 in the base frame, cV camera frame); Ok or RobotSilent")
      .def("limits", &Robot::limits, "joint limits (RobotLimits), when the robot has them")
      .def("stop", &Robot::stop, "brings the robot to rest; safe at any time, repeatedly");

  py::class_<FreeCameraRobot, Robot>(m, "FreeCameraRobot",
                                     "A free-flying camera: takes camera twists, integrated exactly over dt_s per send().")
      .def(py::init([](Arr bMc, double dt) { return new FreeCameraRobot(readPose(bMc, "bMc"), dt); }), py::arg("bMc"),
           py::arg("dt_s"))
      .def_property_readonly("bMc", [](const FreeCameraRobot& r) { return poseMatrix(r.bMc()); }, "camera pose in the world/base frame (4x4)")
      .def_property_readonly("steps", &FreeCameraRobot::steps, "send() calls so far");
  py::class_<ArmSimSettings>(m, "ArmSimSettings", "The simulated eye-in-hand arm's rates and limits handling.")
      .def(py::init<>())
      .def_readwrite("joint_rate_hz", &ArmSimSettings::joint_rate_hz, "joint control rate (the paper's 1 kHz)")
      .def_readwrite("camera_fps", &ArmSimSettings::camera_fps, "camera frame rate (the paper's 30 fps)")
      .def_readwrite("inverse", &ArmSimSettings::inverse, "how eJe^+ is computed (SVD by default)")
      .def_readwrite("speed_limit", &ArmSimSettings::speed_limit, "what a joint speed above the data sheet's limit does");
  py::class_<EyeInHandArm, Robot>(m, "EyeInHandArm",
                                  "A simulated 6-joint arm with a camera on the flange (simulation/arm_sim.hpp): takes camera\n"
                                  "twists, camera accelerations or joint velocities, one joint period per send().")
      .def(py::init([](const SerialArm& arm, Arr eMc, Arr q0, const ArmSimSettings& s) {
             return new EyeInHandArm(arm, readPose(eMc, "eMc"), readJoints(q0, "q0", arm.dof()), s);
           }),
           py::arg("arm"), py::arg("eMc"), py::arg("q0"), py::arg("settings") = ArmSimSettings{})
      .def_property_readonly("q", [](const EyeInHandArm& a) { return Eigen::VectorXd(a.q()); }, "joint angles, rad")
      .def_property_readonly("q_dot", [](const EyeInHandArm& a) { return Eigen::VectorXd(a.qDot()); }, "joint velocities, rad/s")
      .def_property_readonly("time", &EyeInHandArm::time, "simulated time, s")
      .def_property_readonly("bMc", [](const EyeInHandArm& a) { return poseMatrix(a.bMc()); }, "camera pose in the base frame, fk(q) eMc (4x4)")
      .def_property_readonly("bMe", [](const EyeInHandArm& a) { return poseMatrix(a.bMe()); }, "flange pose in the base frame (4x4)")
      .def("camera_twist", &EyeInHandArm::cameraTwist, "the camera twist cV (6,), camera frame, m/s and rad/s")
      .def("set_workspace", &EyeInHandArm::setWorkspace, py::arg("bounds"), "the camera must stay inside these WorkspaceBounds (WorkspaceLimit otherwise)");

  // ---- measurements, frames, sources ----
  py::class_<Measurements>(m, "Measurements",
                           "What an extractor measured in one frame (core/measurement.hpp): n points (uv px, xy normalised:\n"
                           "2 x n, status, depth m) and m pixel-frame lines ((m, 3), one line per row) with statuses.")
      .def(py::init([](long long points, long long lines) {
             return Measurements(featureCount(points, "points"), featureCount(lines, "lines"));
           }),
           py::arg("points") = 0, py::arg("lines") = 0, "n points, m lines (0 to 1000000 each; ValueError otherwise)")
      .def("resize",
           [](Measurements& m, long long points, long long lines) {
             m.resize(featureCount(points, "points"), featureCount(lines, "lines"));
           },
           py::arg("points"), py::arg("lines"), "every feature NotFound, values NaN (0 to 1000000 each)")
      .def_readwrite("frame", &Measurements::frame, "index of the frame they come from (-1: none yet)")
      .def_readwrite("time_s", &Measurements::time_s, "capture time of that frame (s)")
      .def_property("uv", [](const Measurements& s) { return Eigen::MatrixXd(s.uv); },
                    [](Measurements& s, Arr v) { s.uv = readMatrix(v, "uv", 2, s.pointCount()); }, "point pixels (2 x n)")
      .def_property("xy", [](const Measurements& s) { return Eigen::MatrixXd(s.xy); },
                    [](Measurements& s, Arr v) { s.xy = readMatrix(v, "xy", 2, s.pointCount()); },
                    "normalised undistorted points (2 x n)")
      .def_property("depth_m", [](const Measurements& s) { return Eigen::VectorXd(s.depth_m); },
                    [](Measurements& s, Arr v) { s.depth_m = readVector(v, "depth_m", s.pointCount()); }, "depth of each point along the optical axis (n,), m; NaN: not measured")
      .def_property("point_status", [](const Measurements& s) { return s.point_status; },
                    [](Measurements& s, Arr v) { s.point_status = statuses(v, s.point_status.size(), "point_status"); }, "FeatureStatus of each point (a list of n)")
      .def_property("lines", [](const Measurements& s) { return Eigen::MatrixXd(s.lines.transpose()); },
                    [](Measurements& s, Arr v) { s.lines = readMatrix(v, "lines", s.lineCount(), 3).transpose(); },
                    "pixel-frame lines, one per row: (m, 3), row k = (a, b, c) with a u + b v + c = 0 and (a, b) unit\n"
                    "(the layout of i4r_edges and LegEdgeIbvs: row edge_index(leg, rod, edge) for the I4R's 16 edges)")
      .def_property("line_status", [](const Measurements& s) { return s.line_status; },
                    [](Measurements& s, Arr v) { s.line_status = statuses(v, s.line_status.size(), "line_status"); }, "FeatureStatus of each line (a list of m)")
      .def("set_points",
           [](Measurements& s, Arr uv, Arr xy, Arr depth, Arr status) {
             const Eigen::MatrixXd u = readMatrix(uv, "uv", 2, -1);
             if (u.cols() != s.pointCount()) {  // the points only: the lines are kept
               s.uv.setConstant(2, u.cols(), kNaN);
               s.xy.setConstant(2, u.cols(), kNaN);
               s.point_status.assign(static_cast<std::size_t>(u.cols()), FeatureStatus::NotFound);
               s.point_sigma_px.setConstant(u.cols(), kNaN);
               s.depth_m.setConstant(u.cols(), kNaN);
             }
             s.uv = u;
             s.xy = readMatrix(xy, "xy", 2, u.cols());
             if (!depth.is_none())
               s.depth_m = readVector(depth, "depth", u.cols());
             else
               s.depth_m.setConstant(u.cols(), kNaN);  // not measured (never the last frame's depths)
             if (status.is_none())
               std::fill(s.point_status.begin(), s.point_status.end(), FeatureStatus::Ok);
             else
               s.point_status = statuses(status, static_cast<std::size_t>(u.cols()), "status");
           },
           py::arg("uv"), py::arg("xy"), py::arg("depth") = py::none(), py::arg("status") = py::none(),
           "Sets the n points: uv (2 x n px), xy (2 x n normalised), depth (n,) m or None (NaN: not measured),\n"
           "status (list) or None (all Ok).\n"
           "The lines are kept.")
      .def("set_lines",
           [](Measurements& s, Arr lines, Arr status) {
             const Eigen::MatrixXd L = readMatrix(lines, "lines", -1, 3);
             if (L.rows() != s.lineCount()) {  // the lines only: the points are kept
               s.lines.setConstant(3, L.rows(), kNaN);
               s.line_status.assign(static_cast<std::size_t>(L.rows()), FeatureStatus::NotFound);
               s.line_sigma_rad.setConstant(L.rows(), kNaN);
             }
             s.lines = L.transpose();
             if (status.is_none())
               std::fill(s.line_status.begin(), s.line_status.end(), FeatureStatus::Ok);
             else
               s.line_status = statuses(status, static_cast<std::size_t>(L.rows()), "status");
           },
           py::arg("lines"), py::arg("status") = py::none(),
           "Sets the m lines: lines (m, 3) pixel-frame lines, one per row (as i4r_edges returns them), status\n"
           "(list of m FeatureStatus) or None (all Ok). The points are kept.")
      .def_property_readonly("point_count", &Measurements::pointCount, "number of points n")
      .def_property_readonly("line_count", &Measurements::lineCount, "number of lines m");
  py::class_<Frame>(m, "Frame", "One capture: index, capture time (s, loop clock), an image and/or features.")
      .def(py::init<>())
      .def_readwrite("index", &Frame::index,
                     "the source's number for this frame, increasing (-1: none yet). Not a count of delivered frames:\n"
                     "failed frames and ImageSourceSettings.step advance it too, so it need not start at 0 (ImageFileSource:\n"
                     "the position in its file list from `first`, missing files included; a video: the frame's number).\n"
                     "Detect the first frame with a flag (or enumerate(vservo.frames(...))), not with index == 0.")
      .def_readwrite("capture_time_s", &Frame::capture_time_s, "on the loop's clock")
      .def_readwrite("has_image", &Frame::has_image, "the frame carries an image (set by assigning .image)")
      .def_readwrite("has_features", &Frame::has_features, "the frame carries measured features (.features)")
      .def_property_readonly("features", [](Frame& f) -> Measurements& { return f.features; },
                             py::return_value_policy::reference_internal, "Measurements (when has_features)")
      .def_property("image", [](const Frame& f) { return imageArray(f.image); },
                    [](Frame& f, Arr img) {
                      readImage(img, "image", f.image);
                      f.has_image = true;
                    },
                    "uint8 (H, W) or (H, W, 3) BGR; setting copies it and sets has_image");
  py::class_<FrameRequest>(m, "FrameRequest", "The loop's cycle counter and clock (s) when it polls the camera.")
      .def(py::init<>())
      .def_readwrite("cycle", &FrameRequest::cycle, "the loop's cycle counter")
      .def_readwrite("time_s", &FrameRequest::time_s, "the loop's clock, s");
  py::class_<CameraSource, PyCameraSource>(m, "CameraSource",
                                           "Where the loop's frames come from. Subclass it in Python: name() -> str,\n"
                                           "grab(request: FrameRequest, frame: Frame) -> FrameStatus (fill frame; None: NoFrame).\n"
                                           "Never block in grab(): return FrameStatus.NoFrame when nothing is new.")
      .def(py::init<>())
      .def("name", [](CameraSource& c) { return std::string(c.name()); }, "a short name for messages")
      .def("grab", &CameraSource::grab, py::arg("request"), py::arg("frame"), "polls for a new frame (never blocks): fills `frame`, returns a FrameStatus");
  py::class_<FeatureExtractor, PyFeatureExtractor>(m, "FeatureExtractor",
                                                   "A frame in, measurements out. Subclass: point_count(), line_count(),\n"
                                                   "extract(frame, out: Measurements).")
      .def(py::init<>())
      .def("point_count", &FeatureExtractor::pointCount, "number of points written into Measurements")
      .def("line_count", &FeatureExtractor::lineCount, "number of lines written into Measurements")
      .def("extract", &FeatureExtractor::extract, py::arg("frame"), py::arg("out"), "measures `frame` into `out` (Measurements)");
  py::class_<PassThroughExtractor, FeatureExtractor>(m, "PassThroughExtractor",
                                                     "For sources that deliver features (Frame.has_features): copies them.")
      .def(py::init([](long long points, long long lines) {
             return new PassThroughExtractor(featureCount(points, "points"), featureCount(lines, "lines"));
           }),
           py::arg("points"), py::arg("lines") = 0, "n points, m lines (0 to 1000000 each; ValueError otherwise)");

  py::class_<PointCameraSettings>(m, "PointCameraSettings", "The simulated point camera (simulation/point_camera.hpp).")
      .def(py::init<>())
      .def_readwrite("camera", &PointCameraSettings::camera, "true intrinsics")
      .def_readwrite("model", &PointCameraSettings::model, "the controller's intrinsics (fx = 0: the true ones)")
      .def_readwrite("pixel_noise_px", &PointCameraSettings::pixel_noise_px, "Gaussian pixel noise std per coordinate, px")
      .def_readwrite("seed", &PointCameraSettings::seed, "seed of the camera's noise generator")
      .def_readwrite("exact_normalised", &PointCameraSettings::exact_normalised, "without noise and model error: the exact projection X/Z, Y/Z as xy")
      .def_readwrite("fps", &PointCameraSettings::fps, "0: a frame at every cycle")
      .def_readwrite("rate_hz", &PointCameraSettings::rate_hz, "the loop's rate (with fps > 0)");
  py::class_<PointCamera, CameraSource>(m, "PointCamera",
                                        "A simulated camera seeing target points bP (3 x n, base frame) from the camera pose of a\n"
                                        "robot: a FreeCameraRobot or EyeInHandArm (read directly), or any callable returning bMc (4x4).")
      .def(py::init([](const PointCameraSettings& s, Arr bP, py::object pose) {
             const Eigen::Matrix3Xd P = readMatrix(bP, "bP", 3, -1);
             std::function<Pose()> f;
             if (py::isinstance<FreeCameraRobot>(pose)) {
               const FreeCameraRobot* r = pose.cast<const FreeCameraRobot*>();
               f = [r] { return r->bMc(); };
             } else if (py::isinstance<EyeInHandArm>(pose)) {
               const EyeInHandArm* r = pose.cast<const EyeInHandArm*>();
               f = [r] { return r->bMc(); };
             } else if (PyCallable_Check(pose.ptr())) {
               auto holder = std::make_shared<py::object>(pose);
               f = [holder, last = Pose(Pose::Identity())]() mutable {
                 py::gil_scoped_acquire gil;
                 try {
                   last = readPose((*holder)(), "camera_pose()");
                 } catch (py::error_already_set& e) {
                   callbackFailed(e, 0);
                 } catch (std::exception& e) {
                   PyErr_SetString(PyExc_ValueError, e.what());
                   py::error_already_set err;
                   callbackFailed(err, 0);
                 }
                 return last;
               };
             } else {
               throwType("camera_pose: expected a FreeCameraRobot, an EyeInHandArm or a callable returning a 4x4 pose");
             }
             return new PointCamera(s, P, f);
           }),
           py::arg("settings"), py::arg("bP"), py::arg("camera_pose"), py::keep_alive<1, 4>())
      .def_property_readonly("points", &PointCamera::points, "number of target points");

  // ---- the loop ----
  py::class_<LoopSettings>(m, "LoopSettings", "Simulated time or the wall clock, and the wall clock's watchdog.")
      .def(py::init<>())
      .def_readwrite("timing", &LoopSettings::timing, "LoopTiming.Simulated (deterministic) or WallClock")
      .def_readwrite("max_image_age_s", &LoopSettings::max_image_age_s, "Wall clock: the newest image may be at most this old (s); 0: no check.")
      .def_readwrite("max_deadline_misses", &LoopSettings::max_deadline_misses, "Wall clock: consecutive late cycles tolerated before DeadlineMissed (>= 0).")
      .def_readwrite("realtime", &LoopSettings::realtime, "Wall clock: try SCHED_FIFO and mlockall.")
      .def_readwrite("realtime_priority", &LoopSettings::realtime_priority, "SCHED_FIFO priority, 1..99")
      .def("validate", &LoopSettings::validate, "\'\' when valid, else \'field: reason\' (the reason setup raises as ValueError)");
  py::class_<CycleInfo>(m, "CycleInfo", "What an observer sees of one cycle (valid during the call only).")
      .def_readonly("cycle", &CycleInfo::cycle, "the loop's cycle counter (across runs)")
      .def_readonly("stage_cycle", &CycleInfo::stage_cycle, "cycles since this run() started")
      .def_readonly("time_s", &CycleInfo::time_s, "the loop's clock")
      .def_readonly("new_frame", &CycleInfo::new_frame, "a new frame was measured at this cycle")
      .def_readonly("control_ran", &CycleInfo::control_ran, "the controller's update() ran at this cycle")
      .def_readonly("control", &CycleInfo::control, "its status")
      .def_property_readonly("command", [](const CycleInfo& c) -> py::object {
        return c.command ? py::cast(Eigen::VectorXd(c.command->value)) : py::none();
      }, "the command about to be sent (zero at a stop), a copy, or None")
      .def_property_readonly("measurements", [](const CycleInfo& c) -> py::object {
        return c.measurements ? py::cast(*c.measurements) : py::none();
      }, "a copy of the newest measurements")
      .def_property_readonly("robot", [](const CycleInfo& c) -> py::object {
        return c.robot ? py::cast(*c.robot) : py::none();
      }, "a copy of the robot's state")
      .def_property_readonly("stopped", [](const CycleInfo& c) { return c.stop.has_value(); }, "True at the cycle that ends the run");
  py::class_<DurationSummary>(m, "DurationSummary",
                              "p50, p99, max and mean of one duration over a wall-clock run (loop/timing_stats.hpp: a histogram\n"
                              "with 1 % bins), in seconds; NaN (count 0) in simulated timing or when nothing was measured.")
      .def_readonly("count", &DurationSummary::count, "number of samples")
      .def_readonly("p50_s", &DurationSummary::p50_s, "median, s")
      .def_readonly("p99_s", &DurationSummary::p99_s, "99th percentile, s")
      .def_readonly("max_s", &DurationSummary::max_s, "largest sample, s")
      .def_readonly("mean_s", &DurationSummary::mean_s, "mean, s")
      .def("__repr__", [](const DurationSummary& d) {
        return "DurationSummary(count=" + std::to_string(d.count) + ", p50_s=" + formatNumber(d.p50_s) +
               ", p99_s=" + formatNumber(d.p99_s) + ", max_s=" + formatNumber(d.max_s) + ")";
      });
  py::class_<LoopTimingReport>(m, "LoopTimingReport",
                               "The wall-clock loop's timing (LoopSettings.timing = WallClock; docs/architecture.md): each a\n"
                               "DurationSummary in seconds. In simulated timing every summary is empty (count 0, NaN).")
      .def_readonly("compute", &LoopTimingReport::compute, "wake-up to the return of send(), per cycle")
      .def_readonly("jitter", &LoopTimingReport::jitter, "wake-up lateness against the cycle's deadline, per cycle")
      .def_readonly("image_age", &LoopTimingReport::image_age, "age of each new frame when measured (loop clock - capture_time_s)")
      .def_readonly("latency", &LoopTimingReport::latency, "capture to the return of send(), per new frame")
      .def_readonly("deadline_misses", &LoopTimingReport::deadline_misses, "cycles that ended after their deadline (or were skipped)")
      .def_readonly("failed_frames", &LoopTimingReport::failed_frames, "grab() returned Failed (both timings)");
  py::class_<LoopResult>(m, "LoopResult", "How one ServoLoop.run() ended.")
      .def_readonly("status", &LoopResult::status, "RunStatus of the run")
      .def_readonly("last_step", &LoopResult::last_step, "the step status that ended the run (Ok for budgets, convergence)")
      .def_readonly("finished", &LoopResult::finished, "Ended because the controller finished (an open-loop stage played to its end): checked at the start of each cycle, before its frame; status is then Converged, meaning \"completed\".")
      .def_readonly("message", &LoopResult::message, "one line when the loop itself decided (watchdog, setup)")
      .def_readonly("cycles", &LoopResult::cycles, "cycles run by this run()")
      .def_readonly("frames", &LoopResult::frames, "new frames measured")
      .def_readonly("updates", &LoopResult::updates, "controller updates that returned Ok at a new frame")
      .def_readonly("duration_s", &LoopResult::duration_s,
                    "this run's length on the loop's clock, s (simulated: cycles x period; wall clock: elapsed time)")
      .def_readonly("end_time_s", &LoopResult::time_s,
                    "the loop's clock at the end, s: simulated time (cycle x period, counted across runs), or the\n"
                    "monotonic clock's reading (time.monotonic()) in wall-clock timing - not the run's duration")
      .def_readonly("time_s", &LoopResult::time_s, "the same as end_time_s (the older name, kept): use duration_s for the run's length")
      .def_readonly("timing", &LoopResult::timing, "LoopTimingReport (wall clock): compute time, jitter, image age, latency, deadline misses")
      .def_readonly("first_converged_s", &LoopResult::first_converged_s, "capture time at which the tolerances first held, s (NaN: never)")
      .def_readonly("realtime", &LoopResult::realtime, "wall clock with realtime: \"SCHED_FIFO 80, memory locked\" or why not")
      .def("__repr__", [](const LoopResult& r) {
        return "LoopResult(status=" + std::string(toString(r.status)) + ", cycles=" + std::to_string(r.cycles) +
               ", duration_s=" + formatNumber(r.duration_s) + ")";
      });

  py::class_<ServoLoop>(m, "ServoLoop",
                        "camera -> features -> control law -> robot (loop/servo_loop.hpp). The parts may be written in\n"
                        "Python (Robot, CameraSource, FeatureExtractor subclasses); the loop keeps them alive.")
      .def(py::init<Robot&, CameraSource&, FeatureExtractor&, const LoopSettings&>(), py::arg("robot"), py::arg("camera"),
           py::arg("extractor"), py::arg("settings") = LoopSettings{}, py::keep_alive<1, 2>(), py::keep_alive<1, 3>(),
           py::keep_alive<1, 4>())
      .def("run",
           [](ServoLoop& loop, Controller& controller, const StopRule& stop, py::object desired_uv, py::object observer) {
             LoopRun run;
             run.controller = &controller;
             run.stop = stop;
             if (!desired_uv.is_none()) run.desired_uv = readMatrix(desired_uv, "desired_uv", 2, -1);
             std::unique_ptr<PyObserver> obs;
             if (!observer.is_none()) {
               if (!PyCallable_Check(observer.ptr())) throwType("observer: expected a callable taking a CycleInfo");
               obs = std::make_unique<PyObserver>(observer);
               run.observer = obs.get();
             }
             auto r = runLongCall<LoopResult>([&](const std::atomic<bool>* interrupt) {
               run.interrupt = interrupt;
               return loop.run(run);
             });
             if (r.callback_error) throw std::move(*r.callback_error);
             if (r.interrupted) raiseInterrupted(*r.signal_error, py::cast(r.value));
             return r.value;
           },
           py::arg("controller"), py::arg("stop"), py::arg("desired_uv") = py::none(), py::arg("observer") = py::none(),
           "Runs the controller to its stop rule, without the GIL. Ctrl-C stops the robot at the next cycle and\n"
           "raises vservo.Interrupted (a KeyboardInterrupt; .result: the LoopResult, status Interrupted).\n"
           "An exception in a Python part or the observer stops the run and is re-raised. ValueError at setup\n"
           "(a command kind the robot does not accept, a bad stop rule).")
      .def_property_readonly("cycle", &ServoLoop::cycle, "the loop's cycle counter (kept across run() calls)")
      .def_property_readonly("period_s", &ServoLoop::period_s, "the robot's period, s")
      .def_property_readonly("measurements", &ServoLoop::measurements, "the newest Measurements (a copy)")
      .def_property_readonly("robot_state", &ServoLoop::robotState, "the robot's last RobotState (a copy)");
}

}  // namespace vservo::python
