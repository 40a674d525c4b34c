// The Python module `tofarm._tofarm` (imported by the `tofarm` package): error translation,
// the shared helpers of bindings.h and the module definition.
#include <pybind11/stl.h>

#include <cmath>
#include <exception>
#include <stdexcept>
#include <string>

#include "python/bindings.h"
#include "tofarm/arm/arm_model.h"
#include "tofarm/common/version.h"

namespace tofarm::python {

py::array_t<double> VectorArray(const common::Vector3& v, double scale) {
  py::array_t<double> a(3);
  auto r = a.mutable_unchecked<1>();
  for (int i = 0; i < 3; ++i) r(i) = v[i] * scale;
  return a;
}

py::array_t<double> TransformArray(const common::RigidTransform& X) {
  py::array_t<double> a({4, 4});
  auto r = a.mutable_unchecked<2>();
  const Eigen::Matrix4d M = X.matrix();
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) r(i, j) = M(i, j);
  }
  return a;
}

common::Vector3 Vector3From(const py::handle& value, const std::string& what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!a || a.size() != 3) {
    throw std::invalid_argument(what + ": expected three numbers (x, y, z)");
  }
  const common::Vector3 p(a.at(0), a.at(1), a.at(2));
  if (!p.allFinite()) throw std::invalid_argument(what + ": expected finite numbers");
  return p;
}

namespace {

const arm::PulseWidths& CheckFinite(const arm::PulseWidths& pulses, const std::string& what) {
  for (int i = 0; i < arm::kJointCount; ++i) {
    if (!std::isfinite(pulses[i])) {
      throw std::invalid_argument(what + ": " +
                                  std::string(arm::JointName(static_cast<arm::Joint>(i))) +
                                  ": expected a finite number of µs");
    }
  }
  return pulses;
}

}  // namespace

arm::PulseWidths PulseWidthsFrom(const py::handle& value, const arm::PulseWidths& defaults,
                                 const std::string& what) {
  arm::PulseWidths pulses = defaults;
  if (py::isinstance<py::str>(value)) {
    try {
      return arm::ParsePulseAssignments(value.cast<std::string>(), defaults);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(what + ": " + e.what());
    }
  }
  if (py::isinstance<py::dict>(value)) {
    for (const auto& [key, v] : value.cast<py::dict>()) {
      const std::string name = py::str(key);
      const std::optional<arm::Joint> joint = arm::JointFromName(name);
      if (!joint) {
        throw std::invalid_argument(what + ": unknown joint '" + name +
                                    "' (expected base, shoulder, elbow, wrist, gripper)");
      }
      try {
        pulses[static_cast<int>(*joint)] = v.cast<double>();
      } catch (const py::cast_error&) {
        throw std::invalid_argument(what + ": " + name + ": expected a number of µs, got " +
                                    std::string(py::str(py::repr(v))));
      }
    }
    return CheckFinite(pulses, what);
  }
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!a || a.ndim() != 1 ||
      (a.size() != arm::kKinematicJointCount && a.size() != arm::kJointCount)) {
    throw std::invalid_argument(what +
                                ": expected a dict {joint: µs}, a string 'base=1500,...' or 4 or "
                                "5 pulse widths in joint order");
  }
  for (py::ssize_t i = 0; i < a.size(); ++i) pulses[static_cast<std::size_t>(i)] = a.at(i);
  return CheckFinite(pulses, what);
}

py::dict JointDict(const double* values, int count) {
  py::dict d;
  for (int i = 0; i < count; ++i) {
    d[py::str(std::string(arm::JointName(static_cast<arm::Joint>(i))))] = values[i];
  }
  return d;
}

const tof::CameraModel& Sr4000Camera() {
  static const tof::CameraModel camera(tof::Sr4000Config());
  return camera;
}

}  // namespace tofarm::python

namespace py = pybind11;

PYBIND11_MODULE(_tofarm, m) {
  namespace tp = tofarm::python;
  m.doc() = "tofarm's C++ core (use the `tofarm` package, which re-exports it)";
  m.attr("__version__") = tofarm::common::kVersion;

  // Bad input (std::invalid_argument, whose message names the file, key or value, as the
  // command line prints it) is a ValueError; every other C++ exception a RuntimeError.
  // pybind11's own exceptions and Python errors passing through keep their types.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const py::error_already_set&) {
      throw;
    } catch (const py::builtin_exception&) {
      throw;
    } catch (const std::invalid_argument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const std::exception& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });

  tp::BindTof(m);
  tp::BindTargets(m);
  tp::BindArm(m);
  tp::BindSim(m);
  tp::BindTiming(m);
}
