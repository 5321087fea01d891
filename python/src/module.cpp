// python/src/module.cpp - the extension module vservo._vservo: error translation, the array
// readers of common.hpp, the shared status enums, and the bind functions of each file.
#include <cmath>
#include <sstream>

#include "common.hpp"
#include "enums.hpp"
#include "vservo/core/error.hpp"
#include "vservo/version.hpp"

namespace vservo::python {

std::string shapeText(const py::array& a) {
  std::ostringstream os;
  os << "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) os << (i ? ", " : "") << a.shape(i);
  if (a.ndim() == 1) os << ",";
  os << ")";
  return os.str();
}

void throwValue(const std::string& message) { throw py::value_error(message); }
void throwType(const std::string& message) { throw py::type_error(message); }

py::array_t<double> asFloatArray(py::handle obj, const char* name) {
  if (py::isinstance<py::array>(obj)) {
    py::array a = py::reinterpret_borrow<py::array>(obj);
    if (!a.dtype().is(py::dtype::of<double>()))
      throwType(std::string(name) + ": expected a float64 array, got dtype " + std::string(py::str(a.dtype())) +
                " (convert it with .astype(numpy.float64))");
    return py::reinterpret_borrow<py::array_t<double>>(obj);
  }
  if (py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj) || obj.is_none() ||
      !(py::isinstance<py::sequence>(obj) || py::isinstance<py::float_>(obj) || py::isinstance<py::int_>(obj)))
    throwType(std::string(name) + ": expected a float64 numpy array or a list of numbers, got " +
              std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
  try {
    py::module_ np = py::module_::import("numpy");
    return np.attr("asarray")(obj, py::arg("dtype") = np.attr("float64"));
  } catch (py::error_already_set& e) {
    throwValue(std::string(name) + ": cannot be read as numbers (" + std::string(py::str(e.value())) + ")");
  }
}

Eigen::MatrixXd readMatrix(py::handle obj, const char* name, Eigen::Index rows, Eigen::Index cols) {
  py::array_t<double> a = asFloatArray(obj, name);
  auto expected = [&] {
    std::ostringstream os;
    os << "(" << (rows < 0 ? std::string("n") : std::to_string(rows)) << ", "
       << (cols < 0 ? std::string("n") : std::to_string(cols)) << ")";
    return os.str();
  };
  if (a.ndim() != 2 || (rows >= 0 && a.shape(0) != rows) || (cols >= 0 && a.shape(1) != cols))
    throwValue(std::string(name) + ": expected shape " + expected() + ", got " + shapeText(a));
  auto r = a.unchecked<2>();  // any strides: copied element by element
  Eigen::MatrixXd M(a.shape(0), a.shape(1));
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (py::ssize_t j = 0; j < a.shape(1); ++j) M(i, j) = r(i, j);
  return M;
}

Eigen::VectorXd readVector(py::handle obj, const char* name, Eigen::Index n) {
  py::array_t<double> a = asFloatArray(obj, name);
  if (a.ndim() != 1 || (n >= 0 && a.shape(0) != n))
    throwValue(std::string(name) + ": expected shape (" + (n < 0 ? std::string("n") : std::to_string(n)) +
               ",), got " + shapeText(a));
  auto r = a.unchecked<1>();
  Eigen::VectorXd v(a.shape(0));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) v(i) = r(i);
  return v;
}

JointVector readJoints(py::handle obj, const char* name, int n) {
  const Eigen::VectorXd v = readVector(obj, name, n > 0 ? n : -1);
  if (v.size() < 1 || v.size() > kMaxArmJoints)
    throwValue(std::string(name) + ": expected 1 to " + std::to_string(kMaxArmJoints) + " joint values, got " +
               std::to_string(v.size()));
  return v;
}

int readIndex(py::handle obj, const char* what, const char* name, long n) {
  py::object o = py::reinterpret_borrow<py::object>(obj);
  if (py::isinstance<py::bool_>(o) || !PyIndex_Check(o.ptr()))
    throwType(std::string(what) + ": " + name + ": expected an int, got " +
              std::string(py::str(py::type::handle_of(o).attr("__name__"))));
  py::object i = py::reinterpret_steal<py::object>(PyNumber_Index(o.ptr()));
  if (!i) throw py::error_already_set();
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
  if (overflow != 0 || v < 0 || v >= n) {
    const std::string shown = overflow != 0 ? std::string(py::str(i)) : std::to_string(v);
    throw py::index_error(std::string(what) + ": " + name + " = " + shown + " is not in 0.." + std::to_string(n - 1));
  }
  return static_cast<int>(v);
}

std::string pythonClassName(py::handle self) {
  if (!self) return "?";
  return std::string(py::str(py::type::handle_of(self).attr("__qualname__")));
}

void throwReturnType(const py::object& r, py::handle self, const char* method, const char* expected) {
  std::string shown = py::repr(r).cast<std::string>();
  if (shown.size() > 60) shown = shown.substr(0, 57) + "...";
  const std::string msg = pythonClassName(self) + "." + method + "() returned " + shown + " (" +
                          std::string(py::str(py::type::handle_of(r).attr("__name__"))) + "); expected " + expected;
  PyErr_SetString(PyExc_TypeError, msg.c_str());
  throw py::error_already_set();
}

Pose readPose(py::handle obj, const char* name) {
  const Eigen::MatrixXd M = readMatrix(obj, name, 4, 4);
  if (!M.allFinite()) throwValue(std::string(name) + ": not finite (a NaN or Inf in the 4x4 matrix)");
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    throwValue(std::string(name) + ": the last row of a homogeneous transform must be (0, 0, 0, 1)");
  const Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || R.determinant() < 0)
    throwValue(std::string(name) + ": the upper-left 3x3 block is not a rotation (orthonormal, determinant +1, within 1e-6)");
  Pose p = Pose::Identity();
  p.linear() = R;
  p.translation() = M.topRightCorner<3, 1>();
  return p;
}

}  // namespace vservo::python

using namespace vservo;
using namespace vservo::python;

PYBIND11_MODULE(_vservo, m) {
  m.doc() =
      "vservo: vision-based robot control (image-based visual servoing) in C++20, bound to Python.\n"
      "SI units everywhere (m, rad, s) unless a name says otherwise (_px, _deg, _mm); poses are 4x4\n"
      "homogeneous matrices aMb (p_a = aMb p_b); twists (v, w) with the linear part first.\n"
      "See docs/python.md.";
  m.attr("__version__") = std::string(kVersion);

  // The library's invalid-argument errors are std::invalid_argument: pybind11 turns them into
  // ValueError with the same message. Scenario files: ScenarioError (a ValueError) with the parts.
  static py::exception<ScenarioError> scenario_error(m, "ScenarioError", PyExc_ValueError);
  scenario_error.doc() =
      "A scenario that cannot be used (a ValueError). str() is 'file:line:column: field: reason';\n"
      "the attributes file, line, column, field and reason hold the parts.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ScenarioError& e) {
      py::object err = py::handle(scenario_error.ptr())(py::str(e.what()));
      err.attr("file") = e.file();
      err.attr("line") = e.line();
      err.attr("column") = e.column();
      err.attr("field") = e.field();
      err.attr("reason") = e.reason();
      PyErr_SetObject(scenario_error.ptr(), err.ptr());
    }
  });

  bindEnums(m);
  bindGeometry(m);
  bindControl(m);
  bindRobots(m);
  bindPlanning(m);
  bindLoop(m);
  bindExperiments(m);
  bindVision(m);
  bindRealImages(m);
  bindHexapod(m);
}
