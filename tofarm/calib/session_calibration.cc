#include "tofarm/calib/session_calibration.h"

#include <stdexcept>

#include "tofarm/session/playback.h"
#include "tofarm/session/recording.h"

namespace tofarm::calib {
namespace {

// The session's time and source on the calibration, so that every way of running the same
// session writes the same file.
void StampFromSession(CalibrationRun& run, const session::Manifest& m) {
  run.estimate.calibration.created = m.captures.empty() ? m.created : m.captures.back().time;
  run.estimate.calibration.source = m.source;
}

// Runs `body`; marks `writer` finished when it returns and interrupted when it throws.
CalibrationRun Finishing(session::SessionWriter& writer, const std::function<CalibrationRun()>& body) {
  CalibrationRun run;
  try {
    run = body();
  } catch (const std::exception& e) {
    writer.Interrupted(e.what());
    throw;
  }
  writer.Finish();
  StampFromSession(run, writer.manifest());
  return run;
}

// The rim background the session's captures are found with (CentroidConfig::
// two_surface_background), as the manifest notes it (invocation.two_surface_background, which
// CalibrateRecorded writes); a session recorded before it was kept (before 2026-12-25, when the
// rim had one background level) replays and resumes with one level, as it was found.
constexpr const char* kTwoSurfaceKey = "two_surface_background";

FindTargetsFn SessionTargetFinder(const std::filesystem::path& dir, const session::Manifest& m,
                                  const tof::CameraModel& camera, const arm::ArmModel& nominal) {
  targets::TargetFinderConfig config;
  try {
    config.centroid.two_surface_background = m.NotedFlag(kTwoSurfaceKey).value_or(false);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error((dir / "manifest.json").string() + ": " + e.what());
  }
  return MakeTargetFinder(camera, nominal, config);
}

}  // namespace

session::Manifest CalibrationHeader(const arm::ArmModel& nominal, const ProcedureConfig& config,
                                    const tof::CameraModel& camera) {
  session::Manifest m;
  m.command = kCalibrateCommand;
  m.plan_id = PlanId(nominal, config);
  m.camera = camera.config();
  return m;
}

CalibrationRun CalibrateRecorded(session::SessionWriter& writer, control::ServoController& controller,
                                 tof::Camera& camera, const arm::ArmModel& nominal,
                                 const ProcedureConfig& procedure_config, const EstimatorConfig& estimator_config,
                                 const ProgressFn& progress, const BeforeCaptureFn& before_capture) {
  session::RecordingController recording_controller(controller, writer);
  session::RecordingCamera recording_camera(camera, writer, &recording_controller);
  recording_camera.set_before_capture(before_capture);
  const FindTargetsFn find = MakeTargetFinder(camera.model(), nominal);
  writer.Note(kTwoSurfaceKey, targets::TargetFinderConfig{}.centroid.two_surface_background ? "true" : "false");
  return Finishing(writer, [&] {
    return Calibrate(recording_controller, recording_camera, nominal, find, procedure_config, estimator_config,
                     progress);
  });
}

arm::ArmModel SessionNominalArm(const std::filesystem::path& dir, const session::Manifest& manifest) {
  if (manifest.arm_file.empty()) return arm::Al5dPreset();
  const std::filesystem::path path = dir / manifest.arm_file;
  if (!std::filesystem::exists(path)) {
    throw std::runtime_error("session " + dir.string() + ": its arm file " + manifest.arm_file +
                             " is missing (the manifest names it)");
  }
  return arm::LoadArmModel(path);
}

session::Manifest ReadCalibrationSession(const std::filesystem::path& dir, const ProcedureConfig& config) {
  session::Manifest m = session::ReadManifest(dir);
  if (m.command != kCalibrateCommand) {
    throw std::runtime_error("session " + dir.string() + " was recorded by tofarm " + m.command +
                             ", not by tofarm calibrate");
  }
  const std::string plan = PlanId(SessionNominalArm(dir, m), config);
  if (m.plan_id != plan) {
    throw std::runtime_error("session " + dir.string() + " was recorded for another calibration plan (" +
                             m.plan_id + ", recorded by tofarm " + m.tofarm_version + "); this tofarm plans " +
                             plan + " for its arm: the session cannot be continued or replayed by this version");
  }
  return m;
}

CalibrationRun CalibrateReplayed(const std::filesystem::path& dir, const ProcedureConfig& procedure_config,
                                 const EstimatorConfig& estimator_config, const ProgressFn& progress) {
  session::Playback playback(dir, ReadCalibrationSession(dir, procedure_config));
  const arm::ArmModel nominal = SessionNominalArm(dir, playback.manifest());
  session::PlaybackCamera camera(playback);
  session::PlaybackController controller(playback);
  CalibrationRun run = Calibrate(controller, camera, nominal,
                                 SessionTargetFinder(dir, playback.manifest(), camera.model(), nominal),
                                 procedure_config, estimator_config, progress);
  if (playback.captures_left() > 0 || playback.commands_left() > 0) {
    throw std::runtime_error("replay " + dir.string() + ": the calibration ended with " +
                             std::to_string(playback.captures_left()) + " captures and " +
                             std::to_string(playback.commands_left()) +
                             " commands of the session unused (the run is not the one recorded)");
  }
  StampFromSession(run, playback.manifest());
  return run;
}

CalibrationRun CalibrateResumed(const std::filesystem::path& dir, control::ServoController& controller,
                                tof::Camera& camera, const ProcedureConfig& procedure_config,
                                const EstimatorConfig& estimator_config, const ProgressFn& progress,
                                const BeforeCaptureFn& before_capture) {
  ReadCalibrationSession(dir, procedure_config);
  const std::unique_ptr<session::SessionWriter> writer = session::SessionWriter::Resume(dir);
  session::Playback playback(dir, writer->manifest());
  session::CheckSameCamera(playback, camera.model());
  const arm::ArmModel nominal = SessionNominalArm(dir, playback.manifest());
  session::RecordingController recording_controller(controller, *writer);
  session::RecordingCamera recording_camera(camera, *writer, &recording_controller);
  recording_camera.set_before_capture(before_capture);
  session::PlaybackCamera resumed_camera(playback, &recording_camera);
  session::PlaybackController resumed_controller(playback, &recording_controller);
  const FindTargetsFn find = SessionTargetFinder(dir, playback.manifest(), camera.model(), nominal);
  return Finishing(*writer, [&] {
    return Calibrate(resumed_controller, resumed_camera, nominal, find, procedure_config, estimator_config, progress);
  });
}

}  // namespace tofarm::calib
