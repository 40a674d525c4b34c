// tofarm::arm and the calibration file in Python: ArmModel and Calibration with fk and ik,
// whose results carry the names of `tofarm fk --json` and `tofarm ik --json`.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <optional>
#include <stdexcept>
#include <string>

#include "python/bindings.h"
#include "tofarm/arm/arm_model.h"
#include "tofarm/arm/kinematics.h"
#include "tofarm/arm/pulse_check.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/common/units.h"

namespace tofarm::python {
namespace {

using common::RigidTransform;

// The frame a point is given or wanted in: B, or C through X_CB (a calibration's only).
bool InCamera(const std::string& command, const std::string& frame,
              const std::optional<RigidTransform>& X_CB) {
  if (frame != "base" && frame != "camera") {
    throw std::invalid_argument(command + ": frame: '" + frame + "' is not base or camera");
  }
  if (frame == "camera" && !X_CB) {
    throw std::invalid_argument(command +
                                ": frame='camera' needs a Calibration (the camera-to-base "
                                "transform X_CB); an ArmModel has only frame B");
  }
  return frame == "camera";
}

py::dict Fk(const arm::ArmModel& arm, const std::optional<RigidTransform>& X_CB,
            const py::handle& pulse_us, const std::string& frame) {
  const bool camera = InCamera("fk", frame, X_CB);
  const arm::PulseWidths pulses =
      PulseWidthsFrom(pulse_us, {1500, 1500, 1500, 1500, 1500}, "fk: pulse_us");
  if (const auto why = arm::PulseWidthsViolation(arm, pulses)) {
    throw std::invalid_argument("fk: pulse_us: " + *why);
  }
  const arm::ArmPoints p_B =
      arm::ForwardKinematics(arm.geometry, arm::AnglesFromPulses(arm, pulses));
  const arm::ArmPoints p = camera ? arm::TransformPoints(*X_CB, p_B) : p_B;
  py::dict targets;
  targets["shoulder"] = VectorArray(p.shoulder_target, 1e3);
  targets["elbow"] = VectorArray(p.elbow_target, 1e3);
  targets["wrist"] = VectorArray(p.wrist_target, 1e3);
  targets["tool"] = p.tool_target ? py::object(VectorArray(*p.tool_target, 1e3)) : py::none();
  py::dict out;
  out["frame"] = frame;
  out["tcp_mm"] = VectorArray(p.tcp, 1e3);
  out["targets_mm"] = targets;
  return out;
}

py::dict Ik(const arm::ArmModel& arm, const std::optional<RigidTransform>& X_CB,
            const py::handle& target_mm, double pitch_deg, const std::string& frame,
            const std::optional<std::string>& branch, bool reach_back) {
  const bool camera = InCamera("ik", frame, X_CB);
  const common::Vector3 p = Vector3From(target_mm, "ik: target_mm") * 1e-3;
  if (!std::isfinite(pitch_deg))
    throw std::invalid_argument("ik: pitch_deg: expected a finite number");
  arm::IkOptions options;
  if (branch) {
    if (*branch != "elbow_up" && *branch != "elbow_down") {
      throw std::invalid_argument("ik: branch: '" + *branch + "' is not elbow_up or elbow_down");
    }
    options.branch = *branch == "elbow_up" ? arm::ElbowBranch::kUp : arm::ElbowBranch::kDown;
  }
  options.allow_reach_back = reach_back;
  const common::Vector3 p_BE = camera ? X_CB->inverse() * p : p;
  const arm::IkResult result = arm::SolveIk(arm, p_BE, common::DegToRad(pitch_deg), options);
  py::dict out;
  out["reachable"] = result.reachable;
  if (result.reachable) {
    const arm::IkSolution& s = *result.solution;
    const double deg[4] = {common::RadToDeg(s.angles.base), common::RadToDeg(s.angles.shoulder),
                           common::RadToDeg(s.angles.elbow), common::RadToDeg(s.angles.wrist)};
    out["joints_deg"] = JointDict(deg, arm::kKinematicJointCount);
    out["pulse_us"] = JointDict(s.pulses->data(), arm::kKinematicJointCount);
    out["branch"] = s.branch == arm::ElbowBranch::kUp ? "elbow_up" : "elbow_down";
    out["reach_back"] = s.reach_back;
    out["reason"] = py::none();
  } else {
    out["joints_deg"] = py::none();
    out["pulse_us"] = py::none();
    out["branch"] = py::none();
    out["reach_back"] = py::none();
    out["reason"] = result.reason;
  }
  out["note"] = result.note.empty() ? py::object(py::none()) : py::object(py::str(result.note));
  return out;
}

constexpr const char* kFkDoc =
    "Forward kinematics for pulse widths (µs: a dict {joint: µs}, a string "
    "'base=1500,shoulder=1400' or 4–5 numbers in joint order; joints not named stay at 1500). "
    "Returns {frame, tcp_mm, targets_mm: {shoulder, elbow, wrist, tool}} as `tofarm fk --json`; "
    "ValueError (as the command line's) for a pulse width outside a servo's range or limits.";
constexpr const char* kIkDoc =
    "Inverse kinematics of the tool centre point target_mm (x, y, z in mm, in frame B or C) at "
    "gripper pitch pitch_deg. Returns {reachable, joints_deg, pulse_us, branch, reach_back, "
    "reason, note} as `tofarm ik --json`; an unreachable target is reachable=False with the "
    "reason, not an exception.";

}  // namespace

void BindArm(py::module_& m) {
  py::class_<arm::ArmModel>(m, "ArmModel",
                            "The arm's geometry and servo maps (arm::ArmModel), frame B.")
      .def_static("load", &arm::LoadArmModel, py::arg("path"),
                  "Loads an arm YAML file (docs/arm.md); ValueError naming the key.")
      .def_static("al5d", &arm::Al5dPreset, "The AL5D preset.")
      .def_readonly("name", &arm::ArmModel::name)
      .def_property_readonly("links_mm",
                             [](const arm::ArmModel& a) {
                               py::dict d;
                               d["shoulder_elbow"] = common::MToMm(a.geometry.shoulder_elbow);
                               d["elbow_wrist"] = common::MToMm(a.geometry.elbow_wrist);
                               d["wrist_tool"] = common::MToMm(a.geometry.wrist_tool);
                               return d;
                             })
      .def_property_readonly(
          "servos",
          [](const arm::ArmModel& a) {
            py::dict d;
            for (const arm::Joint j : arm::kAllJoints) {
              const arm::ServoMap& s = a.servo(j);
              py::dict sd;
              sd["channel"] = s.channel;
              sd["gain_deg_per_us"] = s.gain_deg_per_us;
              sd["offset_deg"] = s.offset_deg;
              sd["min_us"] = s.min_us;
              sd["max_us"] = s.max_us;
              sd["min_angle_deg"] = s.min_angle_deg;
              sd["max_angle_deg"] = s.max_angle_deg;
              d[py::str(std::string(arm::JointName(j)))] = sd;
            }
            return d;
          },
          "Per joint: channel, gain_deg_per_us, offset_deg, pulse and angle limits.")
      .def(
          "fk",
          [](const arm::ArmModel& a, py::object pulse_us, const std::string& frame) {
            return Fk(a, std::nullopt, pulse_us, frame);
          },
          py::arg("pulse_us"), py::arg("frame") = "base", kFkDoc)
      .def(
          "ik",
          [](const arm::ArmModel& a, py::object target_mm, double pitch_deg,
             const std::string& frame, std::optional<std::string> branch, bool reach_back) {
            return Ik(a, std::nullopt, target_mm, pitch_deg, frame, branch, reach_back);
          },
          py::arg("target_mm"), py::arg("pitch_deg"), py::arg("frame") = "base",
          py::arg("branch") = py::none(), py::arg("reach_back") = true, kIkDoc);

  py::class_<calib::Calibration>(m, "Calibration",
                                 "A calibration (calib::Calibration): the calibrated arm and X_CB.")
      .def_static("load", &calib::LoadCalibration, py::arg("path"),
                  "Reads and validates a calibration file; ValueError naming the key, "
                  "RuntimeError when it cannot be read.")
      .def_static("from_yaml", &calib::CalibrationFromYaml, py::arg("text"),
                  py::arg("document_name") = "<string>")
      .def("to_yaml", &calib::CalibrationToYaml)
      .def("save", &calib::SaveCalibration, py::arg("path"), "Writes atomically.")
      .def_readonly("arm", &calib::Calibration::arm,
                    "The calibrated ArmModel (refers to this calibration's).")
      .def_property_readonly(
          "X_CB", [](const calib::Calibration& c) { return TransformArray(c.X_CB); },
          "Pose of the base frame B in the camera frame C: a 4 × 4 float64 "
          "matrix (a copy), metres.")
      .def_readonly("validation_rms_mm", &calib::Calibration::validation_rms_mm)
      .def_readonly("validation_max_mm", &calib::Calibration::validation_max_mm)
      .def_readonly("validation_poses", &calib::Calibration::validation_poses)
      .def_readonly("created", &calib::Calibration::created)
      .def_readonly("source", &calib::Calibration::source)
      .def(
          "fk",
          [](const calib::Calibration& c, py::object pulse_us, const std::string& frame) {
            return Fk(c.arm, c.X_CB, pulse_us, frame);
          },
          py::arg("pulse_us"), py::arg("frame") = "base", kFkDoc)
      .def(
          "ik",
          [](const calib::Calibration& c, py::object target_mm, double pitch_deg,
             const std::string& frame, std::optional<std::string> branch, bool reach_back) {
            return Ik(c.arm, c.X_CB, target_mm, pitch_deg, frame, branch, reach_back);
          },
          py::arg("target_mm"), py::arg("pitch_deg"), py::arg("frame") = "base",
          py::arg("branch") = py::none(), py::arg("reach_back") = true, kIkDoc);
}

}  // namespace tofarm::python
