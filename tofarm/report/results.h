#pragma once
/// What `tofarm report` draws, written by the commands that have it (docs/formats.md,
/// "Report inputs"): `calibrate --results FILE` (tofarm-calibration-results/1), `pick
/// --results FILE` (tofarm-pick-results/1) and `evaluate --json` (its figures and every
/// pose's tool-centre-point error). Images are embedded as PNG data: URIs, so a results file
/// is all the report needs.

#include <optional>
#include <string>
#include <vector>

#include "tofarm/calib/estimator.h"
#include "tofarm/calib/procedure.h"
#include "tofarm/calib/quality_gate.h"
#include "tofarm/common/json.h"
#include "tofarm/objects/object_finder.h"
#include "tofarm/targets/target_finder.h"
#include "tofarm/tof/camera_model.h"
#include "tofarm/tof/frame.h"

namespace tofarm::report {

inline constexpr const char* kCalibrationResultsFormat = "tofarm-calibration-results/1";
inline constexpr const char* kPickResultsFormat = "tofarm-pick-results/1";

/// Where a run came from, as the report's provenance section shows it.
struct Provenance {
  std::string tofarm_version;
  std::string created;       ///< ISO 8601 UTC
  std::string source;        ///< scene or hardware
  std::string command_line;  ///< as typed (arguments quoted where needed)
};

/// "data:image/png;base64,..." of PNG bytes.
std::string PngDataUri(const std::string& png);

/// The gates as the results file's "gates" array (name, value, bar, at_most, unit, pass).
common::Json GatesJson(const std::vector<calib::QualityGate>& gates);
/// Every gate of calib::EstimateCalibration with its value from `estimate` (the same rules as
/// the estimator; the estimator's refusals remain the verdict).
std::vector<calib::QualityGate> QualityGates(const calib::EstimateResult& estimate, const calib::EstimatorConfig& config,
                               const arm::ArmModel& nominal);

/// The capture the report shows by default, 1-based: the base rotation's middle pose of the
/// default plan (probe poses + base poses / 2 + 1), where the discs are turned to face the camera.
int DefaultCaptureNumber();

/// A capture for the report: the amplitude image with the segmented targets tinted, the range
/// image, and each target found (pixel centroid, name, whether trusted). Runs a
/// targets::TargetFinder with `nominal`'s separations on `frame`.
common::Json CalibrationCaptureJson(const tof::Frame& frame, const tof::CameraModel& camera,
                                    const arm::ArmModel& nominal, int pose, const std::string& role);

/// The procedure's figures: `moves`, `captures`, `frames_per_capture` (the cap), `frames` (in
/// all), `poses_missing_targets`, `skipped` (why each pose was), `real_hardware_s` (the timing
/// model), `phases[]` (each phase's poses, moves, move, settle and capture time and frames, and
/// its real-hardware time) and `simulated_s` (the controller clock's time). The same block in
/// `calibrate --json` and the results file.
common::Json ProcedureJson(const calib::CalibrationRun& run);

/// The joint refinement's figures: `converged`, `iterations`, `initial_cost`, `final_cost`,
/// `observations`, `residual_rms_mm`, `residual_max_mm`, `sigma_source` and `variance_factor`
/// (what the 1σ are). The same block in `calibrate --json` and the results file.
common::Json RefinementJson(const calib::RefinementReport& r);

/// How a calibration was made, from its `source` (calib::Calibration::source): "markerless"
/// when it starts with "markerless" (markerless::CalibrateMarkerless's), else "discs".
std::string CalibrationMethod(const std::string& calibration_source);

/// The calibration results file's object (tofarm-calibration-results/1): provenance, `method`
/// (CalibrationMethod), verdict, X_CB (`base_point_C_mm`, `R_CB` by rows),
/// parameters with 1σ, gates, sweeps (every point, its residual and why it was rejected),
/// every pose's measured targets, the base axis and circles, the validation poses' predicted
/// and measured targets, and `capture` (CalibrationCaptureJson, or null).
common::Json CalibrationResultsJson(const calib::CalibrationRun& run, const calib::EstimatorConfig& config,
                                    const arm::ArmModel& nominal, const Provenance& provenance,
                                    common::Json capture);
/// The same with the gates given (the markerless calibration's, which are not the estimator's).
common::Json CalibrationResultsJson(const calib::CalibrationRun& run, const std::vector<calib::QualityGate>& gates,
                                    const arm::ArmModel& nominal, const Provenance& provenance,
                                    common::Json capture);

/// The pick results' capture: the scene's amplitude image with the background-subtraction
/// mask (every found object's pixels) tinted, the mask alone, the range image, and each
/// object's pixels, bounding box and its axis point projected into the image.
common::Json PickCaptureJson(const tof::Frame& scene, const tof::CameraModel& camera,
                             const objects::FindResult& found);

}  // namespace tofarm::report
