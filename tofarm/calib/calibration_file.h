#pragma once
/// The calibration file (docs/calibration.md), `format: tofarm-calibration/1`: the
/// camera-to-arm transform X_CB, the arm's geometry and every servo's fitted map with its
/// uncertainty and fit quality, and the validation error. Written atomically.
///
/// In memory lengths are metres and angles radians as everywhere in the library, except
/// for names with a unit suffix; the file uses millimetres and degrees (suffixed keys).

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/common/geometry.h"
#include "tofarm/common/version.h"
#include "tofarm/tof/range_correction.h"

namespace tofarm::calib {

/// The value of the file's `format` key.
inline constexpr const char* kCalibrationFormat = "tofarm-calibration/1";

/// One sweep point the fit did not use, with why.
struct RejectedPoint {
  double pulse_us = 0;
  double residual_deg = 0;  ///< measured − fitted angle at this pulse width
  std::string reason;
};

/// Quality of one servo's calibration.
struct ServoCalibration {
  bool calibrated = false;  ///< false: kept at its nominal map
  double gain_sigma_deg_per_us = 0;  ///< 1σ of the gain (refinement's covariance)
  double offset_sigma_deg = 0;       ///< 1σ of the offset (refinement's covariance)
  double r2 = 0;                     ///< coefficient of determination of the sweep's line fit
  double residual_rms_deg = 0;       ///< RMS of the sweep's residuals about the line
  int points_used = 0;
  std::vector<RejectedPoint> rejected;
};

/// 1σ of the refined geometry, mm; zero for a quantity held fixed.
struct GeometrySigma {
  bool refined = false;  ///< true: the link lengths and target offsets were estimated
  double shoulder_elbow_mm = 0;
  double elbow_wrist_mm = 0;
  double wrist_tool_mm = 0;
  double target_offset_mm = 0;
  double tool_target_mm = 0;
};

/// How the joint refinement (one Ceres problem over every observation) ended.
struct RefinementReport {
  bool converged = false;
  double initial_cost = 0;  ///< Ceres cost, ½ Σ ρ(r²) with r in mm
  double final_cost = 0;
  int iterations = 0;
  int observations = 0;        ///< target positions used (each gives three residuals)
  double residual_rms_mm = 0;  ///< RMS distance measured–predicted over the fit's targets
  double residual_max_mm = 0;
  std::string message;  ///< Ceres' termination message
  /// What the file's 1σ (X_CB_sigma, geometry_sigma, each servo's gain and offset sigma) are
  /// made of (calib::RefinementResult::SigmaSource): kMeasurementNoiseSigma, the targets'
  /// measured 1σ propagated through the fit (the precision: the scatter over repeated
  /// calibrations; systematic errors are not in it), or kResidualScatterSigma, the fit's
  /// covariance scaled by its residuals' variance (files before this key: that).
  std::string sigma_source = kResidualScatterSigma;
  static constexpr const char* kMeasurementNoiseSigma = "measurement_noise";
  static constexpr const char* kResidualScatterSigma = "residual_scatter";
  /// With measurement_noise: Σ (r/σ)² / dof of the fit's residuals with the targets' 1σ, about
  /// 1 when the residuals are noise alone; √variance_factor × a 1σ is what the residuals'
  /// scatter, systematic part included, would give. 0 otherwise.
  double variance_factor = 0;
  /// How the fit weighed the targets (calib::RefinementConfig: "isotropic" or "covariance",
  /// the systematic floor's 1σ in mm and the tool and wrist targets' correlation); files
  /// before these keys: isotropic, 0, 0.
  std::string weighting = "isotropic";
  double bias_floor_mm = 0;
  double tool_wrist_correlation = 0;
};

/// What the procedure did to collect the data (informational).
struct ProcedureReport {
  int moves = 0;
  int captures = 0;
  int frames_per_capture = 0;  ///< the most frames averaged at a pose
  int frames = 0;              ///< frames averaged at all poses together (0: not recorded)
  int poses_missing_targets = 0;  ///< captures in which a needed target was not found
  /// Time the same procedure would take on the real arm by the timing model (each move's
  /// duration from its size and the commanded speed, the settle waits, frames at 30 fps), s.
  double real_hardware_s = 0;
  /// The same per phase, in the order they ran: {name, s} with the names of
  /// kProcedurePhases (a phase the run did not have is absent).
  std::vector<std::pair<std::string, double>> phases_s;
};

/// The phase names a calibration file's `procedure.phases_s` may hold.
inline const std::vector<std::string> kProcedurePhases = {
    "probe", "base_rotation", "shoulder_sweep", "elbow_sweep", "wrist_sweep", "validation"};

struct Calibration {
  /// The arm with the calibrated maps and geometry (servos not calibrated keep nominal maps).
  arm::ArmModel arm;
  /// Pose of the base frame B in the camera frame C.
  common::RigidTransform X_CB = common::RigidTransform::Identity();
  /// 1σ of X_CB: a small rotation about C's x, y, z axes (deg) and the translation (mm).
  common::Vector3 X_CB_rotation_sigma_deg = common::Vector3::Zero();
  common::Vector3 X_CB_translation_sigma_mm = common::Vector3::Zero();
  GeometrySigma geometry_sigma;
  std::array<ServoCalibration, arm::kJointCount> servos;
  RefinementReport refinement;
  ProcedureReport procedure;
  double validation_rms_mm = 0;
  double validation_max_mm = 0;
  int validation_poses = 0;
  /// The camera's range-error model estimated by the refinement, with its 1σ (the optional
  /// `range_error` block; model kNone when the file has none: no correction). Every point the
  /// camera measures is corrected by it before it is compared with the arm or commanded.
  tof::RangeCorrection range_error;
  /// The tofarm version that made the calibration: common::kVersion for a new one, the file's
  /// optional `tofarm_version` key when read (empty when the file has none).
  std::string tofarm_version = common::kVersion;
  std::string created;  ///< ISO 8601 time, informational
  std::string source;   ///< where the data came from (e.g. "simulator, scene X, seed 3")
};

/// Reads and validates a calibration file; throws std::invalid_argument naming the key
/// (wrong `format`, missing or unknown keys, out-of-range values), std::runtime_error when
/// the file cannot be read.
Calibration LoadCalibration(const std::filesystem::path& path);
/// Parses calibration YAML text; `document_name` names it in error messages.
Calibration CalibrationFromYaml(const std::string& text, const std::string& document_name);
/// Serialises to YAML text (millimetres and degrees).
std::string CalibrationToYaml(const Calibration& calibration);
/// Writes atomically (temporary file, then rename). Throws std::runtime_error on failure,
/// leaving any existing file untouched.
void SaveCalibration(const Calibration& calibration, const std::filesystem::path& path);

}  // namespace tofarm::calib
