// python/src/common.hpp - what every binding file of the vservo._vservo module shares: strict
// numpy readers (dtype, shape and layout checked, with a message naming the argument), writers,
// and the bind functions of each file.
//
// Inputs are read by readMatrix/readVector/readPose: a numpy array must be float64 (any strides:
// it is copied into a fixed-size Eigen value); a list or tuple of numbers is converted to float64
// first. Anything else (another dtype, a wrong number of dimensions or size, a ragged list) raises
// TypeError or ValueError naming the argument, what was expected and what was given. Outputs are
// numpy arrays (copies of small fixed-size values). Poses are 4x4 homogeneous matrices aMb.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>

#include "vservo/core/types.hpp"

namespace py = pybind11;

namespace vservo::python {

/// An array argument as the bindings take it: any Python object, checked by the readers below
/// (so that the message names the argument); shown as numpy.ndarray in signatures and help().
struct Arr {
  py::object obj;
  operator py::handle() const { return obj; }
  bool is_none() const { return obj.is_none(); }
  PyObject* ptr() const { return obj.ptr(); }
};

/// Shape as text, e.g. "(2, 4)".
std::string shapeText(const py::array& a);

/// The float64 array behind `obj` (a numpy array of dtype float64, or a list/tuple of numbers).
/// Throws TypeError for another dtype or a non-numeric object.
py::array_t<double> asFloatArray(py::handle obj, const char* name);

/// A rows x cols float64 matrix (-1: any size). A 1-D array is accepted for a vector expected as
/// (n, 1) only through readVector.
Eigen::MatrixXd readMatrix(py::handle obj, const char* name, Eigen::Index rows, Eigen::Index cols);

/// A 1-D float64 array of n values (-1: any length).
Eigen::VectorXd readVector(py::handle obj, const char* name, Eigen::Index n);

template <int R, int C>
Eigen::Matrix<double, R, C> readFixed(py::handle obj, const char* name) {
  if constexpr (C == 1) {
    return readVector(obj, name, R);
  } else {
    return readMatrix(obj, name, R, C);
  }
}

/// Applies f (a 2-vector to a 2-vector) to every column of a 2 x n float64 array `obj`.
template <typename F>
Eigen::MatrixXd mapPoints(py::handle obj, const char* name, F&& f) {
  const Eigen::MatrixXd p = readMatrix(obj, name, 2, -1);
  Eigen::MatrixXd out(2, p.cols());
  for (Eigen::Index i = 0; i < p.cols(); ++i) out.col(i) = f(Vector2d(p.col(i)));
  return out;
}

/// A joint vector (1-D, 1..kMaxArmJoints values, or exactly n when n > 0).
JointVector readJoints(py::handle obj, const char* name, int n = -1);

/// An index argument checked against [0, n): a Python int (any size) or a numpy integer.
/// IndexError "<what>: <name> = <i> is not in 0..<n - 1>" outside the range (also for ints beyond
/// 64 bits), TypeError for anything else. Returns the index.
int readIndex(py::handle obj, const char* what, const char* name, long n);

/// The Python object behind a C++ object created from Python (a subclass instance), for messages.
std::string pythonClassName(py::handle self);

/// Casts what a Python override returned to T, or raises TypeError (as an error_already_set)
/// saying which method of which class returned what, and what was expected:
/// "MyRobot.send() returned 'ok' (str); expected a StepStatus or None".
template <typename T>
T castReturn(const py::object& r, py::handle self, const char* method, const char* expected);

/// A rigid transform aMb from a 4x4 homogeneous matrix: finite, last row (0, 0, 0, 1), an
/// orthonormal rotation with determinant +1 (within 1e-6). ValueError otherwise.
Pose readPose(py::handle obj, const char* name);

/// 4x4 homogeneous matrix of a pose.
inline Matrix4d poseMatrix(const Pose& p) { return p.matrix(); }

/// ValueError with the message (the library's InvalidArgument style: "field: reason").
[[noreturn]] void throwValue(const std::string& message);
[[noreturn]] void throwType(const std::string& message);

/// Checks the library's validate() result: empty, or ValueError "<what>: <reason>".
inline void checkValid(const std::string& why, const char* what) {
  if (!why.empty()) throwValue(std::string(what) + ": " + why);
}

/// ValueError "<name>: not finite (a NaN or Inf)" unless every coefficient of m is finite.
template <typename M>
const M& requireFinite(const M& m, const char* name) {
  if (!m.allFinite()) throwValue(std::string(name) + ": not finite (a NaN or Inf)");
  return m;
}

/// A 3- or 6-vector argument: ValueError naming `name` for a wrong shape (readFixed), and with
/// finite3 / finite6 also for a NaN or an infinity.
inline Vector3d v3(py::handle o, const char* name) { return readFixed<3, 1>(o, name); }
inline Vector6d v6(py::handle o, const char* name) { return readFixed<6, 1>(o, name); }
inline Vector3d finite3(py::handle o, const char* name) { return requireFinite(v3(o, name), name); }
inline Vector6d finite6(py::handle o, const char* name) { return requireFinite(v6(o, name), name); }

[[noreturn]] void throwReturnType(const py::object& r, py::handle self, const char* method, const char* expected);

template <typename T>
T castReturn(const py::object& r, py::handle self, const char* method, const char* expected) {
  try {
    return r.cast<T>();
  } catch (const py::cast_error&) {
    throwReturnType(r, self, method, expected);
  }
}

void bindGeometry(py::module_& m);
void bindControl(py::module_& m);
void bindRobots(py::module_& m);
void bindPlanning(py::module_& m);
void bindLoop(py::module_& m);
void bindExperiments(py::module_& m);
void bindVision(py::module_& m);
void bindRealImages(py::module_& m);
void bindHexapod(py::module_& m);

}  // namespace vservo::python

namespace pybind11::detail {
template <>
struct type_caster<vservo::python::Arr> {
  PYBIND11_TYPE_CASTER(vservo::python::Arr, const_name("numpy.ndarray"));
  bool load(handle src, bool) {
    value.obj = reinterpret_borrow<object>(src);
    return true;
  }
  static handle cast(const vservo::python::Arr& a, return_value_policy, handle) { return a.obj.inc_ref(); }
};
}  // namespace pybind11::detail
