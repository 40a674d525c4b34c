// tofarm calibrate: run the calibration procedure (docs/calibration.md) on the simulated rig
// and write the calibration file, or refuse it with the reasons.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "apps/tofarm/camera_source.h"
#include "apps/tofarm/command_line.h"
#include "apps/tofarm/commands.h"
#include "apps/tofarm/predict_visibility.h"
#include "apps/tofarm/progress_line.h"
#include "apps/tofarm/rig.h"
#include "tofarm/arm/arm_shape.h"
#include "tofarm/calib/calibration_file.h"
#include "tofarm/calib/procedure.h"
#include "tofarm/calib/session_calibration.h"
#include "tofarm/common/file_io.h"
#include "tofarm/common/iso_time.h"
#include "tofarm/common/json.h"
#include "tofarm/common/number_format.h"
#include "tofarm/common/units.h"
#include "tofarm/markerless/markerless_calibration.h"
#include "tofarm/report/results.h"
#include "tofarm/session/manifest.h"
#include "tofarm/session/session_writer.h"
#include "tofarm/studies/simulated_calibration.h"

namespace tofarm::apps {
namespace {

using common::Json;

struct CalibrateFlags {
  RigFlags rig;
  std::string resume;
  std::string arm_file;
  std::optional<std::uint64_t> seed;
  std::string out = "calibration.yaml";
  std::string results;
  std::string plan = calib::PlanName(calib::ProcedureConfig{}.plan);
  bool json = false;
  bool quiet = false;
  std::string range_model = "none";  ///< --range-model (issue #19)
  /// --weighting, --bias-floor-mm, --tool-wrist-correlation (issue #16: calib::RefinementConfig)
  struct Weighting {
    std::string weighting = calib::WeightingName(calib::RefinementConfig{}.weighting);
    double bias_floor_mm = calib::RefinementConfig{}.bias_floor_mm;
    double tool_wrist_correlation = calib::RefinementConfig{}.tool_wrist_correlation;
  } weighting;
  /// --markerless: the shape fit (tofarm/markerless) instead of the discs; the prior's camera
  /// position and the point it looks at, in B, mm.
  bool markerless = false;
  /// --both: the disc-based calibration (to `out`, `results`), then the markerless one of the
  /// same arm (to `markerless_out`, `markerless_results`).
  bool both = false;
  std::string markerless_out = "calibration_markerless.yaml";
  std::string markerless_results;
  std::vector<double> prior_camera_mm, prior_look_at_mm;  ///< X Y Z, mm (three each)
  double finger_opening_mm = 15.9;
  int frames = 5;
  /// --predict-visibility: leave out the discs the arm's own shape is predicted to hide
  /// partly (calib::ProcedureConfig::arm_shape); a session keeps the setting
  /// (apps/tofarm/predict_visibility.h).
  bool predict_visibility = false;
};

// The estimator's settings: the range-error model `range_model` names (--range-model, or a
// session's invocation.range_model) with the cyclic term's period from `camera`'s
// modulation frequency, and the refinement's weighting (--weighting and its two numbers, or a
// session's invocation keys of the same names). Throws std::invalid_argument naming the bad value.
calib::EstimatorConfig EstimatorFor(const std::string& range_model, const CalibrateFlags::Weighting& weighting,
                                    const tof::CameraConfig& camera) {
  calib::EstimatorConfig config;
  config.refinement.range_model = tof::ParseRangeModel(range_model);
  config.refinement.cyclic_period = tof::CyclicPeriod(camera.modulation_frequency_hz);
  const auto kind = calib::WeightingFromName(weighting.weighting);
  if (!kind) throw std::invalid_argument("unknown weighting '" + weighting.weighting + "' (expected isotropic or covariance)");
  config.refinement.weighting = *kind;
  config.refinement.bias_floor_mm = weighting.bias_floor_mm;
  config.refinement.tool_wrist_correlation = weighting.tool_wrist_correlation;
  config.Validate();
  return config;
}

using common::NowIso8601;

// The procedure of `plan` ("paper" or "designed", as --plan and a session's invocation.plan
// name it); `where` names the source for the error.
calib::ProcedureConfig ProcedureFor(const std::string& plan, const std::string& where) {
  calib::ProcedureConfig config;
  const std::optional<calib::PlanKind> kind = calib::PlanFromName(plan);
  if (!kind) throw std::invalid_argument(where + ": unknown plan '" + plan + "' (expected paper or designed)");
  config.plan = *kind;
  return config;
}

// What a recorded calibration session ran with, from its manifest (read once): its plan
// (invocation.plan; the paper plan for sessions recorded before --plan), its estimator
// (invocation.range_model, "none" for sessions recorded before it was kept, with the recorded
// camera's modulation frequency) and the prediction of the discs the arm hides
// (invocation.predict_visibility...; off for sessions recorded before it was kept). A replay or
// a resume runs the same, whatever --plan or --range-model say.
struct SessionSettings {
  calib::ProcedureConfig procedure;
  calib::EstimatorConfig estimator;
  std::optional<VisibilitySetting> visibility;  ///< nullopt: no prediction
};

SessionSettings SettingsOfSession(const std::string& dir) {
  const session::Manifest m = session::ReadManifest(dir);
  auto noted = [&](const std::string& key, const std::string& otherwise) { return m.Noted(key).value_or(otherwise); };
  SessionSettings s;
  s.procedure = ProcedureFor(noted("plan", "paper"), dir + "/manifest.json: invocation.plan");
  // The plan's centre step, the designed plan's base span and wrist excursion, as recorded; a
  // session recorded before they were kept planned to the µs over ±300 µs, the wrist at the
  // others' fraction (0.5).
  s.procedure.centre_step_us = 1;
  s.procedure.designed_base_half_span_us = 300;
  s.procedure.designed_wrist_fraction = 0.5;
  // The weighting as recorded; a session recorded before it was kept weighted every target
  // alike (isotropic, floor 0.1 mm, no tool–wrist correlation).
  CalibrateFlags::Weighting weighting;
  weighting.weighting = noted("weighting", "isotropic");
  weighting.bias_floor_mm = 0.1;
  weighting.tool_wrist_correlation = 0;
  for (auto [key, value] : {std::pair{"bias_floor_mm", &weighting.bias_floor_mm},
                            std::pair{"tool_wrist_correlation", &weighting.tool_wrist_correlation},
                            std::pair{"centre_step_us", &s.procedure.centre_step_us},
                            std::pair{"designed_base_half_span_us", &s.procedure.designed_base_half_span_us},
                            std::pair{"designed_wrist_fraction", &s.procedure.designed_wrist_fraction}}) {
    const std::string text = noted(key, "");
    if (text.empty()) continue;
    const std::optional<double> v = common::ParseWholeNumber(text);
    if (!v) throw std::invalid_argument(dir + "/manifest.json: invocation." + key + ": '" + text + "' is not a number");
    *value = *v;
  }
  try {
    s.estimator = EstimatorFor(noted("range_model", "none"), weighting, m.camera);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(dir + "/manifest.json: invocation (range_model, weighting): " + e.what());
  }
  s.visibility = NotedVisibility([&](const std::string& key) { return m.Noted(key); },
                                 calib::ProcedureConfig{}.min_predicted_visible, dir + "/manifest.json");
  if (s.visibility) ApplyVisibility(s.visibility, calib::SessionNominalArm(dir, m), s.procedure);
  return s;
}

const char* RoleName(calib::PoseRole role) {
  switch (role) {
    case calib::PoseRole::kProbe:
      return "probe";
    case calib::PoseRole::kBase:
      return "base rotation";
    case calib::PoseRole::kSweep:
      return "sweep";
    case calib::PoseRole::kValidation:
      return "validation";
  }
  return "?";
}

// The estimated range-error model (null when none was estimated), mm.
Json RangeErrorJson(const tof::RangeCorrection& e) {
  if (!e.active()) return Json(nullptr);
  return Json::MakeObject()
      .Set("model", tof::RangeModelName(e.model))
      .Set("offset_mm", e.offset * 1e3)
      .Set("cyclic_sin_mm", e.cyclic_sin * 1e3)
      .Set("cyclic_cos_mm", e.cyclic_cos * 1e3)
      .Set("cyclic_amplitude_mm", e.cyclic_amplitude() * 1e3)
      .Set("period_mm", e.period * 1e3)
      .Set("sigma_mm", Json(Json::Array{e.sigma[0] * 1e3, e.sigma[1] * 1e3, e.sigma[2] * 1e3}));
}

Json ServoJson(arm::Joint joint, const arm::ServoMap& map, const calib::ServoCalibration& q) {
  Json rejected = Json::MakeArray();
  for (const calib::RejectedPoint& p : q.rejected) {
    rejected.Push(Json::MakeObject()
                      .Set("pulse_us", p.pulse_us)
                      .Set("residual_deg", p.residual_deg)
                      .Set("reason", p.reason));
  }
  return Json::MakeObject()
      .Set("joint", std::string(arm::JointName(joint)))
      .Set("calibrated", q.calibrated)
      .Set("gain_deg_per_us", map.gain_deg_per_us)
      .Set("offset_deg", map.offset_deg)
      .Set("gain_sigma_deg_per_us", q.gain_sigma_deg_per_us)
      .Set("offset_sigma_deg", q.offset_sigma_deg)
      .Set("r2", q.r2)
      .Set("residual_rms_deg", q.residual_rms_deg)
      .Set("points_used", q.points_used)
      .Set("rejected", rejected);
}

void PrintSummary(const calib::CalibrationRun& run, const CalibrateFlags& flags, double wall_s) {
  const calib::Calibration& c = run.estimate.calibration;
  std::printf("%-9s %-10s %18s %12s %10s %9s %9s\n", "servo", "status", "gain deg/us", "offset deg",
              "r2", "rms deg", "rejected");
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    const auto joint = static_cast<arm::Joint>(j);
    const calib::ServoCalibration& q = c.servos[j];
    const arm::ServoMap& m = c.arm.servos[j];
    if (!q.calibrated) {
      std::printf("%-9s %-10s %18.5f %12.3f   (kept at its nominal map: %s)\n",
                  std::string(arm::JointName(joint)).c_str(), "nominal", m.gain_deg_per_us,
                  m.offset_deg,
                  c.arm.geometry.tool_target ? "its sweep failed"
                                             : "no tool target, the wrist cannot be seen to turn");
      continue;
    }
    std::printf("%-9s %-10s %9.5f+-%-7.1e %7.3f+-%.3f %10.6f %9.3f %9zu\n",
                std::string(arm::JointName(joint)).c_str(), "calibrated", m.gain_deg_per_us,
                q.gain_sigma_deg_per_us, m.offset_deg, q.offset_sigma_deg, q.r2, q.residual_rms_deg,
                q.rejected.size());
    for (const calib::RejectedPoint& p : q.rejected) {
      std::printf("          rejected %.0f us: %s\n", p.pulse_us, p.reason.c_str());
    }
  }
  std::printf("base point in C: [%.2f, %.2f, %.2f] mm (1 sigma [%.2f, %.2f, %.2f] mm)\n",
              c.X_CB.translation().x() * 1e3, c.X_CB.translation().y() * 1e3,
              c.X_CB.translation().z() * 1e3, c.X_CB_translation_sigma_mm.x(),
              c.X_CB_translation_sigma_mm.y(), c.X_CB_translation_sigma_mm.z());
  std::printf("refinement: %s after %d iterations, cost %.4g -> %.4g, residual RMS %.3f mm, max %.3f mm over %d targets\n",
              c.refinement.converged ? "converged" : "NOT converged", c.refinement.iterations,
              c.refinement.initial_cost, c.refinement.final_cost, c.refinement.residual_rms_mm,
              c.refinement.residual_max_mm, c.refinement.observations);
  if (c.refinement.sigma_source == calib::RefinementReport::kMeasurementNoiseSigma &&
      c.refinement.variance_factor > 0) {
    std::printf("1 sigma: the targets' measured noise propagated (precision); the residuals are %.1fx that "
                "noise (systematic errors: sqrt(refinement.variance_factor) x 1 sigma allows for them)\n",
                std::sqrt(c.refinement.variance_factor));
  }
  std::printf("validation: RMS %.3f mm, max %.3f mm over %d held-out poses\n", c.validation_rms_mm,
              c.validation_max_mm, c.validation_poses);
  if (c.range_error.active()) {
    const tof::RangeCorrection& e = c.range_error;
    std::printf("range error (%s): offset %.2f +- %.2f mm", tof::RangeModelName(e.model), e.offset * 1e3,
                e.sigma[0] * 1e3);
    if (e.model == tof::RangeModel::kCyclic) {
      std::printf(", cyclic sin %.2f +- %.2f mm, cos %.2f +- %.2f mm (amplitude %.2f mm, period %.1f mm)",
                  e.cyclic_sin * 1e3, e.sigma[1] * 1e3, e.cyclic_cos * 1e3, e.sigma[2] * 1e3,
                  e.cyclic_amplitude() * 1e3, e.period * 1e3);
    }
    std::printf("\n");
  }
  std::printf("procedure: %d moves, %d captures averaging %d frames in all (at most %d a pose), %d poses "
              "missing a target; %.1f s on real hardware (timing model), %.1f s simulated, %.1f s wall\n",
              c.procedure.moves, c.procedure.captures, c.procedure.frames, c.procedure.frames_per_capture,
              c.procedure.poses_missing_targets, c.procedure.real_hardware_s,
              run.procedure.controller_time_s, wall_s);
  for (const calib::PhaseTiming& p : run.procedure.phases) {
    std::printf("  %-15s %2d poses %3d moves %5.1f s, settle %5.1f s, %4d frames %5.1f s: %5.1f s\n",
                p.name.c_str(), p.poses, p.moves, p.move_s, p.settle_s, p.frames, p.capture_s, p.total_s());
  }
  if (flags.predict_visibility) {
    std::printf("predicted partly hidden by the arm's shape, left out: %zu target(s)%s\n",
                run.procedure.predicted_hidden.size(), run.procedure.predicted_hidden.empty() ? "" : ":");
    for (const std::string& what : run.procedure.predicted_hidden) std::printf("  - %s\n", what.c_str());
  }
  if (std::isfinite(run.procedure.min_integration_time_ms)) {
    std::printf("integration time %.1f-%.1f ms, chosen before each capture (%d frames)\n",
                run.procedure.min_integration_time_ms, run.procedure.max_integration_time_ms,
                run.procedure.exposure_frames);
  }
  if (run.estimate.accepted) {
    std::printf("calibration accepted, written to %s\n", flags.out.c_str());
  } else {
    std::printf("calibration REFUSED (nothing written to %s):\n", flags.out.c_str());
    for (const std::string& why : run.estimate.refusals) std::printf("  - %s\n", why.c_str());
  }
}

std::string PhaseName(const calib::ProcedureProgress& p) {
  std::string phase = RoleName(p.role);
  if (p.role == calib::PoseRole::kSweep) phase += " " + std::string(arm::JointName(p.swept));
  return phase;
}

// Progress on standard error (ProgressLine): pose k of n with its phase; none with --quiet or --json.
calib::ProgressFn Progress(const CalibrateFlags& flags) {
  const ProgressLine::Mode mode = ProgressLine::ModeFor(flags.quiet || flags.json, stderr);
  if (mode == ProgressLine::Mode::kOff) return {};
  auto line = std::make_shared<ProgressLine>("calibrate", mode);
  return [line](const calib::ProcedureProgress& p) {
    if (!p.skipped.empty()) {
      line->Note("pose " + std::to_string(p.pose) + "/" + std::to_string(p.total) + " skipped: " + p.skipped);
    } else {
      line->Update(PhaseName(p), p.pose, p.total);
    }
    if (p.pose == p.total) line->Finish();
  };
}

std::string SimSource(const std::string& scene_file, std::uint64_t seed) {
  return "simulator: " + (scene_file.empty() ? std::string("embedded default scene") : scene_file) + ", seed " +
         std::to_string(seed);
}

// The session header of a calibration about to be recorded with `rig`'s camera.
session::Manifest CalibrationSessionHeader(const CalibrateFlags& flags, const CameraSpec& camera,
                                           const arm::ArmModel& nominal, const tof::Camera& device,
                                           const std::string& camera_description, const std::string& source,
                                           const std::optional<VisibilitySetting>& visibility) {
  session::Manifest m = SessionHeader(calib::kCalibrateCommand, source, camera, flags.rig.sr4000, camera_description,
                                      device.model());
  const session::Manifest plan =
      calib::CalibrationHeader(nominal, ProcedureFor(flags.plan, "--plan"), device.model());
  m.plan_id = plan.plan_id;
  m.invocation["plan"] = flags.plan;
  m.invocation["range_model"] = flags.range_model;
  m.invocation["weighting"] = flags.weighting.weighting;
  auto number = [](double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.12g", v);
    return std::string(text);
  };
  m.invocation["bias_floor_mm"] = number(flags.weighting.bias_floor_mm);
  m.invocation["tool_wrist_correlation"] = number(flags.weighting.tool_wrist_correlation);
  m.invocation["centre_step_us"] = number(calib::ProcedureConfig{}.centre_step_us);
  m.invocation["designed_base_half_span_us"] = number(calib::ProcedureConfig{}.designed_base_half_span_us);
  m.invocation["designed_wrist_fraction"] = number(calib::ProcedureConfig{}.designed_wrist_fraction);
  NoteVisibility(visibility, [&](const std::string& key, const std::string& value) { m.invocation[key] = value; });
  m.arm_description = flags.arm_file.empty() ? "AL5D preset" : flags.arm_file;
  return m;
}

// Ctrl-C, a disconnect or a time-out during a recorded calibration: how to continue it.
template <typename F>
calib::CalibrationRun TellHowToResume(const std::string& dir, F run) {
  try {
    return run();
  } catch (const std::exception&) {
    std::fprintf(stderr, "\nthe session in %s keeps every capture taken; continue it with: tofarm calibrate "
                         "--resume %s\n", dir.c_str(), dir.c_str());
    throw;
  }
}

// --resume DIR: the devices the session was recorded with, reopened; the rest from the session.
calib::CalibrationRun Resume(const CalibrateFlags& flags, const SessionSettings& settings,
                             const calib::ProgressFn& progress, std::string& source) {
  const std::string& dir = flags.resume;
  const session::Manifest m = calib::ReadCalibrationSession(dir, settings.procedure);
  if (m.finished) {
    throw std::runtime_error("--resume " + dir + ": the session finished already (" +
                             std::to_string(m.captures.size()) + " captures); replay it with --camera replay:" + dir);
  }
  const CameraSpec camera = ParseCameraSpec(m.camera_spec);
  source = m.source;
  auto noted = [&](const std::string& key) { return m.Noted(key).value_or(std::string()); };
  // A whole number the manifest's invocation holds as text.
  auto Whole = [&](const std::string& text, const std::string& key) -> std::uint64_t {
    std::size_t used = 0;
    try {
      const std::uint64_t v = std::stoull(text, &used);
      if (used == text.size()) return v;
    } catch (const std::exception&) {
    }
    throw std::invalid_argument(dir + "/manifest.json: invocation." + key + ": expected a whole number, got '" +
                                text + "'");
  };
  if (camera.live()) {
    RigFlags rig = flags.rig;
    // The recorded board unless --port names it anew (then with --baud as given).
    if (rig.port.empty()) {
      rig.port = noted("port");
      if (!noted("baud").empty()) rig.baud = static_cast<int>(Whole(noted("baud"), "baud"));
    }
    rig.camera = m.camera_spec;
    rig.sr4000 = Sr4000FlagsFromSettings(m.camera_settings,
                                         flags.rig.sr4000.library.empty() ? noted("mesasr_library")
                                                                          : flags.rig.sr4000.library);
    const std::unique_ptr<Rig> opened = Rig::Open(rig, calib::SessionNominalArm(dir, m), calib::kCalibrateCommand);
    return TellHowToResume(dir, [&] { return calib::CalibrateResumed(dir, opened->controller(), *opened->camera(), settings.procedure,
                                                                  settings.estimator, progress); });
  }
  if (!flags.rig.port.empty()) {
    throw std::invalid_argument("--resume " + dir + ": the session was recorded on the simulator; no --port");
  }
  const std::string scene_file = noted("scene");
  sim::Scene scene = scene_file.empty() ? sim::DefaultScene() : sim::LoadScene(scene_file);
  scene.seed = Whole(noted("seed"), "seed");
  sim::Simulation simulation(scene);
  return TellHowToResume(dir, [&] {
    return calib::CalibrateResumed(dir, simulation.controller(), simulation.camera(), settings.procedure,
                                   settings.estimator, progress, studies::SeedByCaptureNumber(simulation, scene.seed));
  });
}

// The frame the report shows (`--results`): capture `wanted` (1-based), by default
// report::DefaultCaptureNumber().
struct KeptFrame {
  std::optional<tof::Frame> frame;
  int pose = 0;
};
calib::FindTargetsFn KeepingFrame(calib::FindTargetsFn find, const std::shared_ptr<KeptFrame>& kept,
                                  int wanted = report::DefaultCaptureNumber()) {
  return [find = std::move(find), kept, wanted, calls = 0](
             const tof::Frame& frame, const std::optional<std::vector<common::Vector3>>& predicted) mutable {
    if (++calls == wanted) {
      kept->frame = frame;
      kept->pose = calls;
    }
    return find(frame, predicted);
  };
}

// calibrate --json's object (both modes; docs/formats.md).
Json SummaryJson(const calib::CalibrationRun& run, const CalibrateFlags& flags, double wall_s) {
  const calib::Calibration& c = run.estimate.calibration;
  Json servos = Json::MakeArray();
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    servos.Push(ServoJson(static_cast<arm::Joint>(j), c.arm.servos[j], c.servos[j]));
  }
  Json refusals = Json::MakeArray();
  for (const std::string& why : run.estimate.refusals) refusals.Push(why);
  Json out = Json::MakeObject();
  out.Set("tofarm_version", c.tofarm_version)
      .Set("accepted", run.estimate.accepted)
      .Set("refusals", refusals)
      .Set("output", run.estimate.accepted ? Json(flags.out) : Json(nullptr))
      .Set("servos", servos)
      .Set("base_point_mm", Json(Json::Array{c.X_CB.translation().x() * 1e3, c.X_CB.translation().y() * 1e3,
                                             c.X_CB.translation().z() * 1e3}))
      .Set("refinement", report::RefinementJson(c.refinement))
      .Set("validation", Json::MakeObject()
                             .Set("rms_mm", c.validation_rms_mm)
                             .Set("max_mm", c.validation_max_mm)
                             .Set("poses", c.validation_poses))
      .Set("range_error", RangeErrorJson(c.range_error))
      .Set("procedure", report::ProcedureJson(run).Set("wall_s", wall_s));
  if (flags.predict_visibility) {
    Json hidden = Json::MakeArray();
    for (const std::string& what : run.procedure.predicted_hidden) hidden.Push(what);
    out.Set("predicted_hidden", hidden);
  }
  return out;
}

// calibrate --markerless: the procedure through RunProcedure, the clouds fitted by the arm's
// shape (docs/calibration.md, "Markerless calibration"). Simulator or live rig; no session.
void RunMarkerless(const CalibrateFlags& flags, int& exit_code) {
  if (flags.prior_camera_mm.empty() || flags.prior_look_at_mm.empty()) {
    throw std::invalid_argument("calibrate --markerless needs --prior-camera-mm and --prior-look-at-mm: where the "
                                "camera roughly is and what it looks at, in the arm's base frame B, mm");
  }
  if (!(flags.finger_opening_mm >= 0 && flags.finger_opening_mm <= 200)) {
    throw std::invalid_argument("calibrate --finger-opening-mm " + std::to_string(flags.finger_opening_mm) +
                                ": expected [0, 200]");
  }
  if (flags.frames < 1 || flags.frames > 1000) {
    throw std::invalid_argument("calibrate --frames " + std::to_string(flags.frames) + ": expected [1, 1000]");
  }
  const auto& c_mm = flags.prior_camera_mm;
  const auto& l_mm = flags.prior_look_at_mm;
  const common::Vector3 camera_B = common::Vector3(c_mm[0], c_mm[1], c_mm[2]) * 1e-3;
  const common::Vector3 look_B = common::Vector3(l_mm[0], l_mm[1], l_mm[2]) * 1e-3;
  if ((camera_B - look_B).norm() < 0.05) {
    throw std::invalid_argument("calibrate --prior-look-at-mm must be at least 50 mm from --prior-camera-mm");
  }
  const common::Vector3 up_B = (camera_B - look_B).normalized().cross(common::Vector3::UnitZ()).norm() < 1e-3
                                   ? common::Vector3::UnitX()
                                   : common::Vector3::UnitZ();
  const common::RigidTransform prior = sim::CameraPoseFromLookAt(camera_B, look_B, up_B, 0).inverse();
  const CameraSpec camera = ParseCameraSpec(flags.rig.camera);
  if (camera.kind == CameraSpec::Kind::kReplay) {
    throw std::invalid_argument("calibrate --markerless does not replay sessions (--camera " + camera.text + ")");
  }
  if (!flags.rig.port.empty() && !camera.live()) {
    throw std::invalid_argument("calibrate --port needs a camera: --camera sr4000:eth:ADDRESS or "
                                "sr4000:usb[:SERIAL]. Nothing was sent to " + flags.rig.port);
  }
  const arm::ArmModel nominal = flags.arm_file.empty() ? arm::Al5dPreset() : arm::LoadArmModel(flags.arm_file);
  markerless::MarkerlessConfig config;
  config.fit.table_below_base = nominal.workspace.table_below_base.value_or(config.fit.table_below_base);
  const arm::ArmShape shape =
      arm::Al5dShape(nominal.geometry, config.fit.table_below_base, common::MmToM(flags.finger_opening_mm));
  const calib::ProcedureConfig procedure = markerless::MarkerlessProcedure(flags.frames);
  const calib::ProgressFn progress = Progress(flags);
  const auto start = std::chrono::steady_clock::now();
  // The report's capture (--results): the base rotation's middle pose (this plan has no probe).
  const auto kept = std::make_shared<KeptFrame>();
  const int wanted = static_cast<int>(procedure.base_offsets_us.size() / 2) + 1;
  const calib::FindTargetsFn keep = KeepingFrame(
      [](const tof::Frame&, const std::optional<std::vector<common::Vector3>>&) { return calib::TargetPositions{}; },
      kept, wanted);
  std::optional<tof::CameraModel> kept_camera;
  markerless::MarkerlessRun run;
  std::string source;
  if (camera.live()) {
    const std::unique_ptr<Rig> rig = Rig::Open(flags.rig, nominal, calib::kCalibrateCommand);
    source = rig->description();
    kept_camera = rig->camera()->model();
    run = markerless::CalibrateMarkerless(rig->controller(), *rig->camera(), nominal, shape, prior, procedure, config,
                                          keep, progress);
  } else {
    const std::string& scene_file = flags.rig.scene_file;
    sim::Scene scene = scene_file.empty() ? sim::DefaultScene() : sim::LoadScene(scene_file);
    if (flags.seed) scene.seed = *flags.seed;
    if (!scene.arm.present) throw std::invalid_argument("calibrate: the scene has no arm");
    sim::Simulation simulation(scene);
    source = SimSource(scene_file, scene.seed);
    kept_camera = simulation.camera().model();
    run = markerless::CalibrateMarkerless(simulation.controller(), simulation.camera(), nominal, shape, prior,
                                          procedure, config, keep, progress);
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  calib::Calibration& c = run.calibration;
  c.created = NowIso8601();
  c.source = "markerless shape fit, " + source;
  if (run.accepted) calib::SaveCalibration(c, flags.out);
  exit_code = run.accepted ? kExitOk : kExitNoAnswer;
  // The same results file and JSON as the disc-based run's: no sweeps, base axis or targets;
  // the gates are the shape fit's.
  const calib::CalibrationRun as_run = markerless::AsCalibrationRun(run);
  if (!flags.results.empty()) {
    common::Json capture;
    if (kept->frame && kept_camera) {
      capture = report::CalibrationCaptureJson(*kept->frame, *kept_camera, nominal, kept->pose, "base rotation");
    }
    const report::Provenance provenance{c.tofarm_version, c.created, c.source, CommandLine()};
    const Json results = report::CalibrationResultsJson(as_run, markerless::QualityGates(run, config), nominal,
                                                        provenance, std::move(capture));
    common::WriteFileAtomically(flags.results, results.Dump(1) + "\n");
  }
  if (flags.json) {
    Json out = SummaryJson(as_run, flags, wall_s);
    out.Set("markerless", Json::MakeObject()
                              .Set("start_yaw_deg", run.fit.start_yaw_deg)
                              .Set("validation_points", run.validation.points));
    std::cout << out.Dump(2) << "\n";
    return;
  }
  std::printf("markerless calibration %s: shape fit %.2f mm RMS over %d points (%s), held-out poses %.2f mm RMS "
              "(%d poses), start yaw %+.1f deg; %d moves, %d captures, %.1f s by the timing model, %.1f s wall\n",
              run.accepted ? "accepted" : "refused", run.fit.residual_rms_mm, run.fit.points_used,
              run.fit.converged ? "converged" : "not converged", run.validation.rms_mm, c.validation_poses,
              run.fit.start_yaw_deg, run.procedure.moves, run.procedure.captures, run.procedure.real_hardware_s,
              wall_s);
  for (int j = 0; j < arm::kKinematicJointCount; ++j) {
    const arm::ServoMap& m = c.arm.servos[j];
    std::printf("  %-8s gain %.5f ± %.5f deg/us, offset %+8.3f ± %.3f deg\n",
                std::string(arm::JointName(static_cast<arm::Joint>(j))).c_str(), m.gain_deg_per_us,
                c.servos[j].gain_sigma_deg_per_us, m.offset_deg, c.servos[j].offset_sigma_deg);
  }
  for (const std::string& why : run.refusals) std::printf("  refused: %s\n", why.c_str());
  if (run.accepted) std::printf("wrote %s\n", flags.out.c_str());
}

void RunDiscs(const CalibrateFlags& flags, int& exit_code);

// calibrate --both: the disc-based run, then the markerless run of the same arm (the same
// scene and seed, or the same rig opened again), each with its own files; exit 0 when both
// are accepted, else 3. Everything both need is checked before the first move.
void RunBoth(const CalibrateFlags& flags, int& exit_code) {
  if (flags.prior_camera_mm.empty() || flags.prior_look_at_mm.empty()) {
    throw std::invalid_argument("calibrate --both needs --prior-camera-mm and --prior-look-at-mm for its markerless "
                                "run: where the camera roughly is and what it looks at, in the arm's base frame B, mm");
  }
  if (ParseCameraSpec(flags.rig.camera).kind == CameraSpec::Kind::kReplay) {
    throw std::invalid_argument("calibrate --both does not replay sessions (--camera " + flags.rig.camera + ")");
  }
  if (std::filesystem::absolute(flags.markerless_out) == std::filesystem::absolute(flags.out)) {
    throw std::invalid_argument("calibrate --both: --markerless-out " + flags.markerless_out +
                                " must differ from --out " + flags.out);
  }
  if (!flags.results.empty() && !flags.markerless_results.empty() &&
      std::filesystem::absolute(flags.markerless_results) == std::filesystem::absolute(flags.results)) {
    throw std::invalid_argument("calibrate --both: --markerless-results " + flags.markerless_results +
                                " must differ from --results " + flags.results);
  }
  int discs_exit = kExitOk, markerless_exit = kExitOk;
  RunDiscs(flags, discs_exit);
  CalibrateFlags m = flags;
  m.markerless = true;
  m.predict_visibility = false;  // the disc-based run's alone: the markerless fit has no discs
  m.out = flags.markerless_out;
  m.results = flags.markerless_results;
  RunMarkerless(m, markerless_exit);
  exit_code = discs_exit == kExitOk && markerless_exit == kExitOk ? kExitOk : kExitNoAnswer;
  if (!flags.results.empty() && !flags.markerless_results.empty()) {
    std::printf("compare them: tofarm report --calibration %s --compare %s --out report.html\n", flags.results.c_str(),
                flags.markerless_results.c_str());
  }
}

void Run(const CalibrateFlags& flags, int& exit_code) {
  if (flags.both) {
    RunBoth(flags, exit_code);
    return;
  }
  if (flags.markerless) {
    RunMarkerless(flags, exit_code);
    return;
  }
  RunDiscs(flags, exit_code);
}

// The disc-based calibration (the paper's).
void RunDiscs(const CalibrateFlags& flags, int& exit_code) {
  const CameraSpec camera = ParseCameraSpec(flags.rig.camera);
  const bool replay = camera.kind == CameraSpec::Kind::kReplay;
  // Checked before anything is opened: nothing reaches a board the calibration cannot watch.
  if (!flags.rig.port.empty() && !camera.live() && !replay) {
    throw std::invalid_argument("calibrate --port needs a camera: --camera sr4000:eth:ADDRESS or "
                                "sr4000:usb[:SERIAL]; the simulated camera cannot see a real arm. Nothing "
                                "was sent to " + flags.rig.port);
  }
  if (replay && (!flags.rig.port.empty() || !flags.rig.scene_file.empty() || !flags.arm_file.empty() ||
                 flags.seed || !flags.rig.record.empty())) {
    throw std::invalid_argument("calibrate --camera " + camera.text +
                                " replays the session with the arm it was recorded with: no --port, --scene, --arm, "
                                "--seed or --record");
  }
  const auto start = std::chrono::steady_clock::now();
  const calib::ProgressFn progress = Progress(flags);
  const auto kept = std::make_shared<KeptFrame>();
  std::optional<tof::CameraModel> kept_camera;
  calib::CalibrationRun run;
  std::string source;
  bool from_session = !flags.rig.record.empty();
  // Whether the run predicts the discs the arm hides: --predict-visibility, or a session's own
  // setting (a replay or a resume decides as the recording did).
  bool predicting = flags.predict_visibility;
  if (!flags.resume.empty()) {
    const SessionSettings settings = SettingsOfSession(flags.resume);
    CheckAgainstRecorded(flags.predict_visibility, settings.visibility, "calibrate --resume", flags.resume);
    predicting = settings.visibility.has_value();
    run = Resume(flags, settings, progress, source);
    from_session = true;
  } else if (replay) {
    const SessionSettings settings = SettingsOfSession(camera.directory);
    CheckAgainstRecorded(flags.predict_visibility, settings.visibility, "calibrate", camera.directory);
    predicting = settings.visibility.has_value();
    run = calib::CalibrateReplayed(camera.directory, settings.procedure, settings.estimator, progress);
    source = "replay of " + camera.directory;
    from_session = true;
  } else {
    // The nominal arm is what the user knows about their arm (the preset or --arm), never the
    // simulator's truth.
    const arm::ArmModel nominal = flags.arm_file.empty() ? arm::Al5dPreset() : arm::LoadArmModel(flags.arm_file);
    calib::ProcedureConfig procedure = ProcedureFor(flags.plan, "--plan");
    // The arm's shape for the prediction: a real arm is an AL5D; a simulated one is the
    // scene's kind of shape (set below).
    std::optional<VisibilitySetting> visibility;
    auto predict_with = [&](arm::ShapeKind kind) {
      if (!flags.predict_visibility) return;
      visibility = VisibilitySetting{kind, procedure.min_predicted_visible, procedure.visibility.edge_margin};
      ApplyVisibility(visibility, nominal, procedure);
    };
    const std::string arm_text = flags.arm_file.empty() ? std::string() : common::ReadFile(flags.arm_file);
    if (camera.live()) {
      RigFlags live = flags.rig;
      live.record.clear();  // recorded below, by the calibration
      const std::unique_ptr<Rig> rig = Rig::Open(live, nominal, calib::kCalibrateCommand);
      source = rig->description();
      predict_with(arm::ShapeKind::kAl5d);
      if (flags.rig.record.empty()) {
        kept_camera = rig->camera()->model();
        run = calib::Calibrate(rig->controller(), *rig->camera(), nominal,
                               KeepingFrame(calib::MakeTargetFinder(rig->camera()->model(), nominal), kept), procedure,
                               EstimatorFor(flags.range_model, flags.weighting, rig->camera()->model().config()), progress);
      } else {
        session::Manifest header =
            CalibrationSessionHeader(flags, camera, nominal, *rig->camera(), source, source, visibility);
        header.invocation["port"] = flags.rig.port;
        header.invocation["baud"] = std::to_string(flags.rig.baud);
        const auto writer = session::SessionWriter::Create(flags.rig.record, header, arm_text);
        run = TellHowToResume(flags.rig.record, [&] {
          return calib::CalibrateRecorded(*writer, rig->controller(), *rig->camera(), nominal, procedure,
                                          EstimatorFor(flags.range_model, flags.weighting, rig->camera()->model().config()), progress);
        });
      }
    } else {
      const std::string& scene_file = flags.rig.scene_file;
      sim::Scene scene = scene_file.empty() ? sim::DefaultScene() : sim::LoadScene(scene_file);
      if (flags.seed) scene.seed = *flags.seed;
      sim::Simulation simulation(scene);
      source = SimSource(scene_file, scene.seed);
      predict_with(scene.arm.shape);
      if (flags.rig.record.empty()) {
        // studies::CalibrateInSimulation's run, with the report's frame kept.
        if (!scene.arm.present) throw std::invalid_argument("calibrate: the scene has no arm");
        kept_camera = simulation.camera().model();
        run = calib::Calibrate(simulation.controller(), simulation.camera(), nominal,
                               KeepingFrame(studies::SimulatedTargetFinder(simulation, nominal), kept),
                               procedure, EstimatorFor(flags.range_model, flags.weighting, simulation.camera().model().config()),
                               progress);
      } else {
        session::Manifest header =
            CalibrationSessionHeader(flags, camera, nominal, simulation.camera(), "simulated SR4000", source, visibility);
        header.invocation["scene"] = scene_file.empty() ? "" : std::filesystem::absolute(scene_file).string();
        header.invocation["seed"] = std::to_string(scene.seed);
        const auto writer = session::SessionWriter::Create(flags.rig.record, header, arm_text);
        run = TellHowToResume(flags.rig.record, [&] {
          return calib::CalibrateRecorded(*writer, simulation.controller(), simulation.camera(), nominal, procedure,
                                          EstimatorFor(flags.range_model, flags.weighting, simulation.camera().model().config()),
                                          progress, studies::SeedByCaptureNumber(simulation, scene.seed));
        });
      }
    }
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  calib::Calibration& c = run.estimate.calibration;
  if (!from_session) {
    // A session's calibration carries the session's time and source (calib::CalibrateRecorded),
    // so that its replay writes the same file.
    c.created = NowIso8601();
    c.source = source;
  }
  if (run.estimate.accepted) calib::SaveCalibration(c, flags.out);
  if (!flags.results.empty()) {
    // The nominal arm the run started from: a session's own (resume, replay) or --arm / the preset.
    const std::string session_dir = !flags.resume.empty() ? flags.resume : replay ? camera.directory : std::string();
    const arm::ArmModel nominal =
        !session_dir.empty() ? calib::SessionNominalArm(session_dir, session::ReadManifest(session_dir))
        : flags.arm_file.empty() ? arm::Al5dPreset()
                                 : arm::LoadArmModel(flags.arm_file);
    common::Json capture;
    if (kept->frame && kept_camera) {
      capture = report::CalibrationCaptureJson(*kept->frame, *kept_camera, nominal, kept->pose, "base rotation");
    }
    const report::Provenance provenance{c.tofarm_version, c.created, c.source, CommandLine()};
    common::WriteFileAtomically(
        flags.results,
        report::CalibrationResultsJson(run, calib::EstimatorConfig{}, nominal, provenance, std::move(capture)).Dump(1) +
            "\n");
  }
  exit_code = run.estimate.accepted ? kExitOk : kExitNoAnswer;

  CalibrateFlags shown = flags;
  shown.predict_visibility = predicting;
  if (!flags.json) {
    PrintSummary(run, shown, wall_s);
    return;
  }
  std::cout << SummaryJson(run, shown, wall_s).Dump(2) << "\n";
}

}  // namespace

void AddCalibrateCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<CalibrateFlags>();
  CLI::App* sub = app.add_subcommand(
      "calibrate",
      "Calibrate the simulated rig, or a real arm and SR4000 (--port, --camera sr4000:...): base rotation, "
      "servo sweeps, joint refinement, validation (docs/calibration.md); --record DIR keeps the session, "
      "--camera replay:DIR replays one, --resume DIR continues one. Exit 3 when the calibration is refused "
      "(nothing is written).");
  AddCapturingRigOptions(sub, flags->rig);
  sub->add_option("--arm", flags->arm_file,
                  "Nominal arm file (docs/arm.md) the calibration starts from: its geometry, "
                  "channels, limits and workspace; omitted: the AL5D preset");
  sub->add_option("--seed", flags->seed, "Override the scene's seed (sensor noise)");
  sub->add_option("--out", flags->out, "Calibration file to write (atomically)")
      ->capture_default_str();
  sub->add_option("--results", flags->results,
                  "Also write the run's results for `tofarm report` (docs/formats.md: every observation, fit, "
                  "gate and a capture), accepted or refused");
  sub->add_option("--plan", flags->plan,
                  "The fit poses: paper (the paper's sweeps, one servo at a time) or designed (poses chosen "
                  "for what they tell the refinement, fewer captures; docs/calibration.md). A recorded session "
                  "keeps its plan for --resume and replay")
      ->check(CLI::IsMember({"paper", "designed"}))
      ->capture_default_str();
  sub->add_flag("--json", flags->json, "Print the summary as JSON on stdout (no progress display)");
  sub->add_flag("--quiet", flags->quiet, "No progress display");
  sub->add_option("--range-model", flags->range_model,
                  "Estimate the camera's range-error model with the arm (docs/calibration.md, \"Range-error "
                  "model\"): none, offset, or cyclic (offset and the cyclic term at a quarter of the "
                  "unambiguous range); written to the file's range_error block and applied by goto and pick")
      ->check(CLI::IsMember({"none", "offset", "cyclic"}))
      ->capture_default_str();
  sub->add_option("--weighting", flags->weighting.weighting,
                  "How the joint refinement weighs each target (docs/calibration.md, \"Weighting\"): isotropic "
                  "(every target alike) or covariance (by the target's own covariance plus an isotropic "
                  "systematic floor, --bias-floor-mm)")
      ->check(CLI::IsMember({"isotropic", "covariance"}))
      ->capture_default_str();
  sub->add_option("--bias-floor-mm", flags->weighting.bias_floor_mm,
                  "With --weighting covariance: the 1 sigma of the targets' systematic error added to each "
                  "target's covariance, mm (> 0)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--tool-wrist-correlation", flags->weighting.tool_wrist_correlation,
                  "The correlation (0-1) of the tool and wrist targets' systematic errors within a capture: "
                  "> 0 measures the tool target partly from the wrist target (docs/calibration.md, \"Weighting\")")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  CLI::Option* predict = sub->add_flag(
      "--predict-visibility", flags->predict_visibility,
      "Leave out of each pose the discs that the arm's own shape (the AL5D's; a simulated arm: the scene's) is "
      "predicted to hide partly, by the current estimate once the base frame is known (docs/targets.md, \"What "
      "the pose predicts\"); a recorded session keeps the setting for --resume and replay; with --both, the "
      "disc-based run's; not with --markerless");
  CLI::Option* resume =
      sub->add_option("--resume", flags->resume,
                      "Continue the interrupted calibration recorded in DIR (--record DIR): its captures are "
                      "kept, the arm and camera it was recorded with are reopened (--port may name the board's "
                      "device anew) and the procedure goes on from the first capture it lacks");
  for (const char* other : {"--camera", "--scene", "--record", "--arm", "--seed", "--plan", "--weighting",
                            "--bias-floor-mm", "--tool-wrist-correlation", "--integration-time-ms",
                            "--modulation-frequency-mhz", "--amplitude-threshold-counts"}) {
    if (CLI::Option* o = sub->get_option_no_throw(other)) resume->excludes(o);
  }
  CLI::Option* markerless = sub->add_flag(
      "--markerless", flags->markerless,
      "Calibrate without discs: fit the AL5D's shape to the point clouds of the procedure's poses "
      "(docs/calibration.md, \"Markerless calibration\"); needs --prior-camera-mm and --prior-look-at-mm; "
      "writes the same calibration file");
  sub->add_option("--prior-camera-mm", flags->prior_camera_mm,
                  "--markerless: X Y Z of where the camera roughly is in the arm's base frame B, mm (a few cm)")
      ->expected(3);
  sub->add_option("--prior-look-at-mm", flags->prior_look_at_mm,
                  "--markerless: X Y Z of the point in B the camera roughly looks at, mm (its turn about the base "
                  "axis is searched)")
      ->expected(3);
  sub->add_option("--finger-opening-mm", flags->finger_opening_mm,
                  "--markerless: the gap between the finger pads at the gripper's 1500 us, mm")
      ->capture_default_str();
  sub->add_option("--frames", flags->frames, "--markerless: frames averaged a pose")->capture_default_str();
  for (const char* other : {"--resume", "--record", "--range-model"}) {
    if (CLI::Option* o = sub->get_option_no_throw(other)) markerless->excludes(o);
  }
  CLI::Option* both = sub->add_flag(
      "--both", flags->both,
      "On an arm with discs: the disc-based calibration (--out, --results), then the markerless one of the same "
      "arm (--markerless-out, --markerless-results; needs --prior-camera-mm and --prior-look-at-mm); exit 0 when "
      "both are accepted, else 3; compare them with tofarm report --calibration R1 --compare R2");
  sub->add_option("--markerless-out", flags->markerless_out, "--both: the markerless run's calibration file")
      ->capture_default_str()
      ->needs(both);
  sub->add_option("--markerless-results", flags->markerless_results,
                  "--both: the markerless run's results file for tofarm report")
      ->needs(both);
  for (const char* other : {"--markerless", "--json", "--resume", "--record", "--range-model"}) {
    if (CLI::Option* o = sub->get_option_no_throw(other)) both->excludes(o);
  }
  predict->excludes(markerless);
  sub->callback([flags, &exit_code] { Run(*flags, exit_code); });
}

}  // namespace tofarm::apps
