#pragma once
// Shared pieces of the Python module's bindings: NumPy views and copies, and the Bind*
// functions each bindings file defines.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <string>
#include <vector>

#include "tofarm/arm/kinematics.h"
#include "tofarm/common/geometry.h"
#include "tofarm/sim/scene.h"
#include "tofarm/tof/camera_model.h"

namespace tofarm::python {

namespace py = pybind11;

/// A height × width NumPy view of `image` (row-major, index v·width + u) that shares its
/// memory and keeps `owner` (the Python object holding the vector) alive; None when the
/// vector is empty. The vector must not be resized while the view exists: the module never
/// resizes a frame or captures object it has handed to Python.
template <typename T>
py::object ImageView(std::vector<T>& image, int height, int width, py::handle owner) {
  if (image.empty()) return py::none();
  const std::vector<py::ssize_t> shape = {height, width};
  const std::vector<py::ssize_t> strides = {static_cast<py::ssize_t>(width * sizeof(T)),
                                            static_cast<py::ssize_t>(sizeof(T))};
  return py::array_t<T>(shape, strides, image.data(), owner);
}

/// A length-3 float64 array (a copy), scaled by `scale` (1e3: metres to millimetres).
py::array_t<double> VectorArray(const common::Vector3& v, double scale = 1.0);
/// A 4 × 4 float64 homogeneous matrix (a copy), metres.
py::array_t<double> TransformArray(const common::RigidTransform& X);
/// A point from any 3-element sequence or array; `what` names it in the ValueError.
common::Vector3 Vector3From(const py::handle& value, const std::string& what);

/// Pulse widths from a dict {"base": 1500, ...} (joints not named keep `defaults`), a string
/// "base=1500,shoulder=1400" (as the command line's --pulse) or a sequence of 4 or 5 numbers in
/// joint order. Throws std::invalid_argument prefixed with `what`.
arm::PulseWidths PulseWidthsFrom(const py::handle& value, const arm::PulseWidths& defaults,
                                 const std::string& what);
/// {"base": ..., "shoulder": ..., "elbow": ..., "wrist": ...} (or all five with the gripper).
py::dict JointDict(const double* values, int count);

/// A scene as Python holds it: the scene and where it came from (for a calibration's source).
struct PyScene {
  sim::Scene scene;
  std::string source;  ///< "embedded default scene" or the file's path
};

/// The SR4000 camera model, built once (its rays are computed on construction).
const tof::CameraModel& Sr4000Camera();

void BindTof(py::module_& m);
void BindTargets(py::module_& m);
void BindArm(py::module_& m);
void BindSim(py::module_& m);
void BindTiming(py::module_& m);

}  // namespace tofarm::python
