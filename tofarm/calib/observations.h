#pragma once
/// What the calibration procedure records: for every pose, the pulse widths sent and the
/// identified target positions measured in the camera frame C. The estimators work on
/// this record alone, so they run the same on simulated, synthetic and real data.

#include <array>
#include <optional>
#include <string_view>
#include <vector>

#include "tofarm/arm/kinematics.h"
#include "tofarm/common/geometry.h"

namespace tofarm::calib {

/// Identified target centres of one capture, C, metres, indexed by arm::Target; nullopt: not
/// found (the tool target exists only on four-target arms).
using TargetPositions = std::array<std::optional<common::Vector3>, arm::kTargetCount>;
/// The covariance of each identified target centre in C (targets::TargetObservation::
/// covariance_C: the sensor's noise propagated through the centroid estimator), m², indexed by
/// arm::Target; nullopt: not known (a finder that does not estimate it).
using TargetCovariances = std::array<std::optional<common::Matrix3>, arm::kTargetCount>;

/// The model's target positions (FK) as TargetPositions, in the frame of `points`.
TargetPositions TargetsOf(const arm::ArmPoints& points);

/// Why a pose was captured.
enum class PoseRole {
  kProbe,       ///< first look, to find which base yaw faces the targets to the camera;
                ///< not used by the estimators
  kBase,        ///< base rotation (also the base servo's sweep)
  kSweep,       ///< sweep of one servo (`swept`), the servos below it held
  kValidation,  ///< held out of every fit, used only to measure the error
};

struct PoseObservation {
  PoseRole role = PoseRole::kBase;
  arm::Joint swept = arm::Joint::kBase;  ///< for kBase and kSweep
  arm::PulseWidths pulses{};             ///< commanded, µs, indexed by Joint
  TargetPositions p_CT;                  ///< measured, C, metres
  TargetCovariances covariance_CT;       ///< their covariances, C, m²
  /// The variance of the range offset every pixel of the capture shares (the camera's
  /// common-mode jitter over the frames averaged), m²: it moves every target of the pose along
  /// its own ray by the same amount, so it correlates them (each covariance_CT holds its own
  /// share). 0: none or not known.
  double common_mode_range_variance = 0;
};

struct CalibrationData {
  std::vector<PoseObservation> poses;
};

}  // namespace tofarm::calib
