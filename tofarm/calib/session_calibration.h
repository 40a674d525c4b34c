#pragma once
/// The calibration procedure with a recorded session (tofarm::session, docs/formats.md):
/// recorded while it runs, replayed from a session with no arm or camera, or resumed after an
/// interruption without repeating a capture the session holds. The three give the same
/// calibration from the same captures: the procedure and the estimator see the same frames,
/// and the calibration's `created` and `source` are the session's (its last capture's time,
/// the devices it was recorded with).

#include <filesystem>
#include <functional>

#include "tofarm/calib/procedure.h"
#include "tofarm/session/manifest.h"
#include "tofarm/session/session_writer.h"

namespace tofarm::calib {

/// The value of a calibration session's manifest `command`.
inline constexpr const char* kCalibrateCommand = "calibrate";

/// Called with each capture's 1-based number in the session just before it is taken.
using BeforeCaptureFn = std::function<void(int index)>;

/// A manifest header for a calibration of `nominal` with `config`: the command, its plan's
/// identity (PlanId) and `camera`'s geometry; the caller fills in the source, the camera's
/// spec, description and settings, the arm's description and the invocation.
session::Manifest CalibrationHeader(const arm::ArmModel& nominal, const ProcedureConfig& config,
                                    const tof::CameraModel& camera);

/// Runs Calibrate on `controller` and `camera`, recording every command and capture into
/// `writer` (and the target finder's rim background, invocation.two_surface_background, which
/// a replay and a resume find the captures with; absent, as in sessions recorded before
/// 2026-12-25: the one level of then); the writer is finished, or marked interrupted (with the exception's message)
/// when the procedure throws, and the exception goes on.
CalibrationRun CalibrateRecorded(session::SessionWriter& writer, control::ServoController& controller,
                                 tof::Camera& camera, const arm::ArmModel& nominal,
                                 const ProcedureConfig& procedure_config = {},
                                 const EstimatorConfig& estimator_config = {}, const ProgressFn& progress = {},
                                 const BeforeCaptureFn& before_capture = {});

/// The nominal arm a calibration session was recorded with: its copy (`arm.yaml`) or the
/// AL5D preset.
arm::ArmModel SessionNominalArm(const std::filesystem::path& dir, const session::Manifest& manifest);

/// Reads the session in `dir` and checks that it is a calibration of this plan (`config`
/// with its nominal arm): throws std::runtime_error naming the folder when it was recorded by
/// another command or for another plan, and as session::ReadManifest.
session::Manifest ReadCalibrationSession(const std::filesystem::path& dir, const ProcedureConfig& config = {});

/// Replays the calibration session in `dir` (no arm, no camera): the recorded captures, the
/// commands checked against the recorded ones. Throws std::runtime_error naming the session
/// when the replay runs out of captures or departs from the recorded commands.
CalibrationRun CalibrateReplayed(const std::filesystem::path& dir, const ProcedureConfig& procedure_config = {},
                                 const EstimatorConfig& estimator_config = {}, const ProgressFn& progress = {});

/// Continues the interrupted calibration session in `dir` on `controller` and `camera` (the
/// ones it was recorded with, reopened): its captures are replayed without moving the arm,
/// then the procedure goes on live from the first capture it lacks, recording. Throws as
/// ReadCalibrationSession, std::runtime_error when the session finished already or `camera`
/// is not the recorded one, and as CalibrateRecorded.
CalibrationRun CalibrateResumed(const std::filesystem::path& dir, control::ServoController& controller,
                                tof::Camera& camera, const ProcedureConfig& procedure_config = {},
                                const EstimatorConfig& estimator_config = {}, const ProgressFn& progress = {},
                                const BeforeCaptureFn& before_capture = {});

}  // namespace tofarm::calib
