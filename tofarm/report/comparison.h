#pragma once
/// `tofarm report --compare FILE`: two calibrations of one arm side by side (issue #20: the
/// disc-based and the markerless calibration of an arm with discs, docs/calibration.md
/// "Markerless calibration"). Each is a `tofarm-calibration-results/1` file (read strictly, as
/// ReadCalibrationResults does), optionally with `evaluate --json`'s truth comparison of it.
/// The differences are the compared one's minus the first's ("b − a"); lengths mm, angles
/// degrees.

#include <optional>
#include <string>
#include <vector>

#include "tofarm/common/geometry.h"
#include "tofarm/common/json.h"
#include "tofarm/report/results.h"

namespace tofarm::report {

/// What `evaluate --json` says of a calibration against the simulator's truth.
struct TruthFigures {
  int poses = 0;
  double tcp_rms_mm = 0;
  double tcp_max_mm = 0;
  double base_point_error_mm = 0;
  double base_axis_error_deg = 0;
};

/// The figures of one calibration results file the comparison shows.
struct CalibrationSummary {
  std::string name;    ///< the file, as given
  std::string method;  ///< "discs" or "markerless" (the file's `method`; older files: from its source)
  std::string source;  ///< provenance.source
  std::string created;
  bool accepted = false;
  std::vector<std::string> refusals;
  common::Vector3 p_CB_mm = common::Vector3::Zero();  ///< base_point_C_mm
  common::Vector3 p_CB_sigma_mm = common::Vector3::Zero();
  std::optional<common::Matrix3> R_CB;  ///< absent in results files written before it was
  struct Servo {
    std::string joint;
    bool calibrated = false;
    double gain_deg_per_us = 0, gain_sigma_deg_per_us = 0;
    double offset_deg = 0, offset_sigma_deg = 0;
  };
  std::vector<Servo> servos;
  std::vector<calib::QualityGate> gates;
  double fit_residual_rms_mm = 0;  ///< refinement.residual_rms_mm (targets' or points' residual)
  int fit_observations = 0;
  double validation_rms_mm = 0, validation_max_mm = 0;
  int captures = 0;
  double real_hardware_s = 0;
  std::optional<TruthFigures> truth;
};

/// Reads a results file's text (strictly: ParseCalibrationResults's errors) into a summary.
/// Also throws std::invalid_argument naming `name` when `R_CB` is not a 3 × 3 rotation.
CalibrationSummary SummarizeCalibrationResults(const std::string& text, const std::string& name);
/// Reads `evaluate --json`'s text (strictly: ParseEvaluation's errors).
TruthFigures SummarizeEvaluation(const std::string& text, const std::string& name);

/// The comparison the page draws (docs/formats.md, "Report inputs"): `a` and `b` (each's
/// name, method, source, created, verdict, refusals, base point, fit residual and
/// observations, validation RMS / max, captures, real-hardware time, gates, and `truth` or
/// null), `X_CB` (`translation_difference_mm` b − a in C, `translation_distance_mm`,
/// `rotation_difference_deg`: the angle of R_CB,a⁻¹ R_CB,b, null when a file has no R_CB),
/// `servos[]` (per joint both maps, their 1σ, `gain_difference_deg_per_us`,
/// `gain_difference_percent` of a's gain and `offset_difference_deg`) and `tcp_rms_difference_mm`
/// (null unless both have truth). Throws std::invalid_argument when the two files' servos are
/// not the same joints.
common::Json CompareCalibrations(const CalibrationSummary& a, const CalibrationSummary& b);

}  // namespace tofarm::report
