// tofarm::sim in Python: scenes, simulate (captures, frame and truth) and calibrate on the
// simulator (calibration and report). Both release the GIL while they run.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "python/bindings.h"
#include "tofarm/arm/pulse_check.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/common/iso_time.h"
#include "tofarm/common/units.h"
#include "tofarm/motion/goto.h"
#include "tofarm/sim/scene.h"
#include "tofarm/sim/simulation.h"
#include "tofarm/studies/pick_study.h"
#include "tofarm/studies/simulated_calibration.h"
#include "tofarm/tof/range_correction.h"
#include "tofarm/tof/amcw.h"

namespace tofarm::python {
namespace {

using common::NowIso8601;

// What `tofarm simulate` computes, held until it is turned into Python objects.
struct Simulated {
  tof::RawCaptures captures;
  tof::Frame frame;
  sim::SimTruth truth;
};

// The truth, with the names of `tofarm simulate`'s truth.yaml (transforms as 4 × 4 arrays in m).
py::dict TruthDict(const sim::Scene& scene, const sim::SimTruth& t,
                   const arm::PulseWidths& pulses) {
  py::dict d;
  d["seed"] = scene.seed;
  d["time_s"] = t.time_s;
  d["X_WC"] = TransformArray(t.X_WC);
  d["X_WB"] = TransformArray(t.X_WB);
  d["X_CB"] = TransformArray(t.X_CB());
  if (!t.has_arm) {
    d["arm"] = py::none();
    return d;
  }
  d["pulses_us"] = JointDict(pulses.data(), arm::kJointCount);
  const double deg[] = {common::RadToDeg(t.joints.base), common::RadToDeg(t.joints.shoulder),
                        common::RadToDeg(t.joints.elbow), common::RadToDeg(t.joints.wrist),
                        common::RadToDeg(t.gripper_angle)};
  d["joints_deg"] = JointDict(deg, arm::kJointCount);
  py::dict targets;
  for (const sim::TargetPoint& p : t.targets_C) {
    targets[py::str(std::string(arm::TargetName(p.target)))] = VectorArray(p.p_C, 1e3);
  }
  d["targets_C_mm"] = targets;
  d["tcp_C_mm"] = t.tcp_C ? py::object(VectorArray(*t.tcp_C, 1e3)) : py::none();
  return d;
}

py::dict ServoDict(arm::Joint joint, const arm::ServoMap& map, const calib::ServoCalibration& q) {
  py::list rejected;
  for (const calib::RejectedPoint& p : q.rejected) {
    py::dict r;
    r["pulse_us"] = p.pulse_us;
    r["residual_deg"] = p.residual_deg;
    r["reason"] = p.reason;
    rejected.append(r);
  }
  py::dict d;
  d["joint"] = std::string(arm::JointName(joint));
  d["calibrated"] = q.calibrated;
  d["gain_deg_per_us"] = map.gain_deg_per_us;
  d["offset_deg"] = map.offset_deg;
  d["gain_sigma_deg_per_us"] = q.gain_sigma_deg_per_us;
  d["offset_sigma_deg"] = q.offset_sigma_deg;
  d["r2"] = q.r2;
  d["residual_rms_deg"] = q.residual_rms_deg;
  d["points_used"] = q.points_used;
  d["rejected"] = rejected;
  return d;
}

// The report with the keys of `tofarm calibrate --json` (no `output`: nothing is written).
py::dict ReportDict(const calib::CalibrationRun& run, double wall_s) {
  const calib::Calibration& c = run.estimate.calibration;
  py::list servos;
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    servos.append(ServoDict(static_cast<arm::Joint>(j), c.arm.servos[j], c.servos[j]));
  }
  py::dict refinement, validation, procedure, report;
  refinement["converged"] = c.refinement.converged;
  refinement["iterations"] = c.refinement.iterations;
  refinement["initial_cost"] = c.refinement.initial_cost;
  refinement["final_cost"] = c.refinement.final_cost;
  refinement["observations"] = c.refinement.observations;
  refinement["residual_rms_mm"] = c.refinement.residual_rms_mm;
  refinement["residual_max_mm"] = c.refinement.residual_max_mm;
  refinement["sigma_source"] = c.refinement.sigma_source;
  refinement["variance_factor"] = c.refinement.variance_factor;
  validation["rms_mm"] = c.validation_rms_mm;
  validation["max_mm"] = c.validation_max_mm;
  validation["poses"] = c.validation_poses;
  procedure["moves"] = c.procedure.moves;
  procedure["captures"] = c.procedure.captures;
  procedure["frames_per_capture"] = c.procedure.frames_per_capture;
  procedure["frames"] = c.procedure.frames;
  procedure["poses_missing_targets"] = c.procedure.poses_missing_targets;
  procedure["real_hardware_s"] = c.procedure.real_hardware_s;
  procedure["simulated_s"] = run.procedure.controller_time_s;
  procedure["wall_s"] = wall_s;
  report["tofarm_version"] = c.tofarm_version;
  report["accepted"] = run.estimate.accepted;
  report["refusals"] = run.estimate.refusals;
  report["servos"] = servos;
  report["base_point_mm"] = VectorArray(c.X_CB.translation(), 1e3);
  report["refinement"] = refinement;
  report["validation"] = validation;
  report["procedure"] = procedure;
  // The range-error model (calibrate --range-model, issue #19): None when not estimated.
  const tof::RangeCorrection& e = c.range_error;
  if (e.active()) {
    py::dict range;
    range["model"] = tof::RangeModelName(e.model);
    range["offset_mm"] = e.offset * 1e3;
    range["cyclic_sin_mm"] = e.cyclic_sin * 1e3;
    range["cyclic_cos_mm"] = e.cyclic_cos * 1e3;
    range["cyclic_amplitude_mm"] = e.cyclic_amplitude() * 1e3;
    range["period_mm"] = e.period * 1e3;
    range["sigma_mm"] = py::make_tuple(e.sigma[0] * 1e3, e.sigma[1] * 1e3, e.sigma[2] * 1e3);
    report["range_error"] = range;
  } else {
    report["range_error"] = py::none();
  }
  return report;
}

}  // namespace

void BindSim(py::module_& m) {
  py::class_<PyScene>(m, "Scene", "A simulated scene (sim::Scene, docs/scene.md).")
      .def_static(
          "load",
          [](const std::filesystem::path& path) {
            return PyScene{sim::LoadScene(path), path.string()};
          },
          py::arg("path"), "Loads a scene YAML file; ValueError naming the key.")
      .def_static(
          "default",
          [] {
            return PyScene{sim::DefaultScene(), "embedded default scene"};
          },
          "The embedded default scene (the paper's set-up).")
      .def_static("default_yaml", &sim::DefaultSceneYaml, "The default scene's YAML text.")
      .def_property(
          "seed", [](const PyScene& s) { return s.scene.seed; },
          [](PyScene& s, std::uint64_t seed) { s.scene.seed = seed; }, "The sensor noise's seed.")
      .def_readonly("source", &PyScene::source)
      .def_property_readonly(
          "camera_model", [](const PyScene& s) { return tof::CameraModel(s.scene.camera.model); })
      .def_property_readonly(
          "true_arm", [](const PyScene& s) { return s.scene.arm.model; },
          "The scene's arm with its TRUE servo maps (an ArmModel).")
      .def_property_readonly("initial_pulses_us",
                             [](const PyScene& s) {
                               return JointDict(s.scene.arm.initial_pulses_us.data(),
                                                arm::kJointCount);
                             })
      .def_property_readonly("X_WC",
                             [](const PyScene& s) { return TransformArray(s.scene.camera.X_WC()); })
      .def("__repr__", [](const PyScene& s) {
        return "<tofarm.Scene " + s.source + ", seed " + std::to_string(s.scene.seed) + ">";
      });

  m.def(
      "simulate",
      [](const PyScene& scene_in, py::object pose, std::optional<std::uint64_t> seed, int frames) {
        if (frames < 1) throw std::invalid_argument("simulate: frames: must be at least 1");
        sim::Scene scene = scene_in.scene;
        if (seed) scene.seed = *seed;
        arm::PulseWidths pulses = scene.arm.initial_pulses_us;
        if (!pose.is_none()) {
          if (!scene.arm.present)
            throw std::invalid_argument("simulate: pose: the scene has no arm");
          pulses = PulseWidthsFrom(pose, pulses, "simulate: pose");
          if (const auto why =
                  arm::PulseWidthsViolation(scene.arm.model, pulses, arm::kJointCount)) {
            throw std::invalid_argument("simulate: pose: " + *why);
          }
          scene.arm.initial_pulses_us = pulses;
        }
        auto out = std::make_unique<Simulated>();
        {
          // As `tofarm simulate`: the first frame's raw captures and their processing, then
          // further frames, averaged when there are more than one.
          py::gil_scoped_release release;
          sim::Simulation s(scene);
          out->truth = s.Truth();
          const double t0 = s.clock().now();
          out->captures = s.camera().CaptureRaw();
          std::vector<tof::Frame> all;
          all.push_back(tof::Demodulate(out->captures, s.camera().model()));
          all.front().timestamp_s = t0;
          for (int k = 1; k < frames; ++k) all.push_back(s.camera().Capture());
          out->frame = frames > 1 ? tof::AverageFrames(all) : std::move(all.front());
        }
        py::dict d;
        d["captures"] = py::cast(std::move(out->captures));
        d["frame"] = py::cast(std::move(out->frame));
        d["truth"] = TruthDict(scene, out->truth, pulses);
        return d;
      },
      py::arg("scene"), py::arg("pose") = py::none(), py::kw_only(), py::arg("seed") = py::none(),
      py::arg("frames") = 1,
      "Renders the scene with the arm at `pose` (pulse widths as ArmModel.fk takes them; joints "
      "not named keep the scene's initial pulses; rejected, never clamped, outside a servo's "
      "range or limits). Returns {captures: RawCaptures of the first frame, frame: its Frame "
      "(the average of `frames` frames when frames > 1), truth: as truth.yaml}. GIL released.");

  m.def(
      "calibrate",
      [](const PyScene& scene_in, std::optional<std::uint64_t> seed, std::optional<arm::ArmModel> nominal) {
        sim::Scene scene = scene_in.scene;
        const arm::ArmModel nominal_arm = nominal ? *nominal : arm::Al5dPreset();
        if (seed) scene.seed = *seed;
        std::optional<calib::CalibrationRun> run;
        double wall_s = 0;
        {
          py::gil_scoped_release release;
          const auto start = std::chrono::steady_clock::now();
          sim::Simulation simulation(scene);
          run = studies::CalibrateInSimulation(simulation, nominal_arm);
          wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        }
        calib::Calibration& c = run->estimate.calibration;
        c.created = NowIso8601();
        c.source = "simulator: " + scene_in.source + ", seed " + std::to_string(scene.seed);
        py::dict d;
        d["report"] = ReportDict(*run, wall_s);
        d["calibration"] = py::cast(std::move(c));
        return d;
      },
      py::arg("scene"), py::kw_only(), py::arg("seed") = py::none(), py::arg("arm") = py::none(),
      "Calibrates the simulated rig (base rotations, servo sweeps, refinement, validation) as "
      "`tofarm calibrate` does, starting from the nominal `arm` (an ArmModel; default the AL5D "
      "preset, never the scene's truth). Returns {calibration: Calibration, report: the keys of `tofarm "
      "calibrate --json`}; check report['accepted'] (and 'refusals') before using the "
      "calibration. Nothing is written. GIL released (about 1.5 s on the default scene).");

  m.def(
      "goto",
      [](const PyScene& scene_in, const calib::Calibration& c, const py::handle& target_mm,
         std::optional<double> pitch_deg, const std::string& frame, int correct) {
        if (frame != "camera" && frame != "base") {
          throw std::invalid_argument("goto: frame: '" + frame + "' is not 'camera' or 'base'");
        }
        if (correct < 0 || correct > 20) throw std::invalid_argument("goto: correct: expected 0 to 20 rounds");
        if (pitch_deg && !std::isfinite(*pitch_deg)) throw std::invalid_argument("goto: pitch_deg: expected a finite number");
        const common::Vector3 target = Vector3From(target_mm, "goto: target_mm") * 1e-3;
        const motion::CalibratedArm cal{c.arm, c.X_CB, c.refinement.residual_rms_mm * 1e-3, c.range_error};
        const common::Vector3 p_CE = frame == "camera" ? target : cal.X_CB * target;
        const common::RigidTransform X_out_C =
            frame == "camera" ? common::RigidTransform::Identity() : cal.X_CB.inverse();
        motion::GotoResult r;
        std::optional<common::Vector3> truth_C;
        {
          py::gil_scoped_release release;
          sim::Simulation simulation(scene_in.scene);
          control::JointCommander commander(simulation.controller(), cal.arm);
          motion::GotoConfig config;
          config.correction_rounds = correct;
          std::optional<double> pitch;
          if (pitch_deg) pitch = common::DegToRad(*pitch_deg);
          r = motion::Goto(commander, &simulation.camera(), cal, p_CE, pitch, config);
          if (r.reachable) truth_C = simulation.Truth().tcp_C;
        }
        py::dict d;
        d["reachable"] = r.reachable;
        d["reason"] = r.reachable ? py::none() : py::object(py::str(r.reason));
        d["frame"] = frame;
        d["pitch_deg"] = r.reachable ? py::object(py::float_(common::RadToDeg(r.pitch))) : py::none();
        d["pulse_us"] = r.reachable ? py::object(JointDict(r.pulses.data(), arm::kJointCount)) : py::none();
        py::list iterations;
        for (const motion::GotoIteration& it : r.iterations) {
          py::dict i;
          i["pulse_us"] = JointDict(it.pulses.data(), arm::kJointCount);
          i["measured_tcp_mm"] =
              it.measured_tcp_C ? py::object(VectorArray(X_out_C * *it.measured_tcp_C, 1e3)) : py::none();
          i["correction_mm"] = it.correction ? py::object(py::float_(*it.correction * 1e3)) : py::none();
          i["note"] = it.note.empty() ? py::none() : py::object(py::str(it.note));
          iterations.append(i);
        }
        d["iterations"] = iterations;
        d["predicted_tcp_mm"] = r.reachable ? py::object(VectorArray(X_out_C * r.predicted_tcp_C, 1e3)) : py::none();
        d["moves"] = r.moves;
        d["real_hardware_s"] = r.real_hardware_s;
        d["note"] = r.note.empty() ? py::none() : py::object(py::str(r.note));
        if (truth_C) {
          d["truth_tcp_C_mm"] = VectorArray(*truth_C, 1e3);
          d["landed_error_mm"] = (*truth_C - p_CE).norm() * 1e3;
        }
        return d;
      },
      py::arg("scene"), py::arg("calibration"), py::arg("target_mm"), py::kw_only(),
      py::arg("pitch_deg") = py::none(), py::arg("frame") = "camera", py::arg("correct") = 2,
      "Moves the simulated arm's tool centre point to `target_mm` (in the camera frame, or the "
      "base frame with frame='base') as `tofarm goto` does: IK through the calibration, an "
      "approach from the calibrated side through the joint commander, closed-loop correction. "
      "Returns the keys of `tofarm goto --json`; reachable False with a reason when nothing "
      "moved. A fresh simulated cell each call. GIL released.");

  m.def(
      "pick",
      [](const PyScene& scene_in, const calib::Calibration& c, bool naive) {
        const motion::CalibratedArm cal{c.arm, c.X_CB, c.refinement.residual_rms_mm * 1e-3, c.range_error};
        studies::PickTrial t;
        {
          py::gil_scoped_release release;
          const objects::BackgroundModel background = studies::SceneBackground(scene_in.scene);
          t = studies::RunPickTrial(scene_in.scene, background, cal,
                                    naive ? motion::PickMode::kNaive : motion::PickMode::kGrasp);
        }
        py::dict d;
        d["found"] = t.found;
        d["attempted"] = t.attempted;
        d["grasped"] = t.grasped;
        d["lifted_mm"] = t.lifted * 1e3;
        d["pushed_mm"] = t.pushed * 1e3;
        d["axis_error_mm"] = t.axis_error * 1e3;
        d["surface_error_mm"] = t.surface_error * 1e3;
        d["real_hardware_s"] = t.real_hardware_s;
        d["wall_s"] = t.wall_s;
        return d;
      },
      py::arg("scene"), py::arg("calibration"), py::kw_only(), py::arg("naive") = false,
      "Takes the scene's range background (its dynamic objects left out), finds the largest new "
      "object and picks it up on a fresh simulated cell as `tofarm pick` does (naive=True: the "
      "paper's control, the tool centre point to the surface centroid). Returns {found, attempted, "
      "grasped, lifted_mm, pushed_mm, axis_error_mm, surface_error_mm, real_hardware_s, wall_s}; "
      "grasped means at least 40 mm up and between the fingers after the hold. GIL released.");
}

}  // namespace tofarm::python
