#pragma once
/// The calibration file (docs/calibration.md), `format: tofarm-calibration/1`: the
/// camera-to-arm transform X_CB, the arm's geometry and every servo's fitted map with its
/// uncertainty and fit quality, and the validation error. Written atomically.

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tofarm/arm/arm_model.h"
#include "tofarm/common/geometry.h"

namespace tofarm::calib {

/// One sweep point the fit did not use, with why.
struct RejectedPoint {
  double pulse_us = 0;
  double residual_deg = 0;
  std::string reason;
};

/// Quality of one servo's calibration.
struct ServoCalibration {
  bool calibrated = false;  ///< false: kept at its nominal map
  double gain_sigma_deg_per_us = 0;
  double offset_sigma_deg = 0;
  double r2 = 0;
  double residual_rms_deg = 0;
  int points_used = 0;
  std::vector<RejectedPoint> rejected;
};

struct Calibration {
  /// The arm with the calibrated maps and geometry (servos not calibrated keep nominal maps).
  arm::ArmModel arm;
  /// Pose of the base frame B in the camera frame C.
  common::RigidTransform X_CB = common::RigidTransform::Identity();
  std::array<ServoCalibration, arm::kJointCount> servos;
  double validation_rms_mm = 0;
  double validation_max_mm = 0;
  int validation_poses = 0;
  std::string created;  ///< ISO 8601 time, informational
};

/// Reads and validates a calibration file; throws std::invalid_argument naming the key.
Calibration LoadCalibration(const std::filesystem::path& path);
/// Serialises to YAML text.
std::string CalibrationToYaml(const Calibration& calibration);
/// Writes atomically (temporary file, then rename).
void SaveCalibration(const Calibration& calibration, const std::filesystem::path& path);

}  // namespace tofarm::calib
