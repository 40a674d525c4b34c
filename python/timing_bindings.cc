// tofarm._tofarm._timing: the C++ side of bench/python_overhead.py, timed in C++ in the same
// process, so the Python call overhead is the difference of two figures from one run.
#include <pybind11/stl.h>

#include <chrono>

#include "python/bindings.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/common/units.h"
#include "tofarm/tof/amcw.h"

namespace tofarm::python {

void BindTiming(py::module_& m) {
  py::module_ t = m.def_submodule("_timing", "C++ timing loops for bench/python_overhead.py");
  t.def(
      "demodulate_s",
      [](const tof::RawCaptures& captures, int calls) {
        const tof::CameraModel& camera = Sr4000Camera();
        tof::Frame frame;
        tof::Demodulate(captures, camera, frame);  // allocate the buffers before timing
        py::gil_scoped_release release;
        const auto start = std::chrono::steady_clock::now();
        for (int i = 0; i < calls; ++i) tof::Demodulate(captures, camera, frame);
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() /
               calls;
      },
      py::arg("captures"), py::arg("calls"),
      "Seconds per tof::Demodulate call into a reused frame, SR4000 camera.");
  t.def(
      "solve_ik_s",
      [](const arm::ArmModel& arm, py::object target_mm, double pitch_deg, int calls) {
        const common::Vector3 p_BE = Vector3From(target_mm, "solve_ik_s: target_mm") * 1e-3;
        const double pitch = common::DegToRad(pitch_deg);
        py::gil_scoped_release release;
        int reachable = 0;
        const auto start = std::chrono::steady_clock::now();
        for (int i = 0; i < calls; ++i) reachable += arm::SolveIk(arm, p_BE, pitch).reachable;
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (reachable != calls)
          throw std::invalid_argument("solve_ik_s: the target is unreachable");
        return s / calls;
      },
      py::arg("arm"), py::arg("target_mm"), py::arg("pitch_deg"), py::arg("calls"),
      "Seconds per arm::SolveIk call (the call ArmModel.ik makes).");
}

}  // namespace tofarm::python
